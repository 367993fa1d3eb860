"""Healing CAD linework: ends that nearly meet, wall pairs, doors drawn as gaps (docs/formats.md, "DXF").

CAD walls are drawn by hand and snapped by eye. Before lines become walls or an outline:

1. **Wall pairs**: two parallel straight lines 0.08 to 0.5 m apart that overlap along at least
   half the shorter one are the two faces of one wall; they become its centre line with that
   thickness.
2. **Snapping**: line ends within ``tol`` of each other are moved to their mean; an end within
   ``tol`` of another line (a T that stops short or runs past) is moved onto it.
3. **Gaps**: two loose ends facing each other on one line (within 5 degrees), more than ``tol``
   and at most :data:`MAX_GAP` apart, are a gap. One with a door in it is bridged (the door cuts
   it open again, exactly its width); one without is a door drawn as a gap when it is at least
   :data:`MIN_GAP_DOOR` wide: the wall is bridged and a door of the gap's width put in it.
   Narrower gaps are left as drawn.

Every fix is counted, so the loader can report them as issues ``validate`` lists.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import shapely
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

__all__ = ["MAX_GAP", "MIN_GAP_DOOR", "Healed", "Strand", "heal", "loose_ends", "pair_walls"]

MAX_GAP = 2.4
"""Metres: the widest gap read as a doorway (a double door is 1.8 m)."""
MIN_GAP_DOOR = 0.6
"""Metres: a gap narrower than this, with no door in it, is left open rather than called a door."""
PAIR_GAP = (0.08, 0.5)
"""Metres: how far apart two parallel lines may be to be the faces of one wall."""
_COS_ALIGNED = math.cos(math.radians(5.0))
_SIN_PARALLEL = math.sin(math.radians(3.0))

Pt = tuple[float, float]


@dataclass(kw_only=True)
class Strand:
    """A polyline being healed; ``width`` is its wall thickness (0: the plan's default)."""

    points: list[Pt]
    closed: bool = False
    handle: str = ""
    width: float = 0.0

    def line(self) -> LineString:
        return LineString(self.points + ([self.points[0]] if self.closed else []))


@dataclass(kw_only=True)
class Healed:
    """The strands after healing, the bridges added, and how many of each fix were made."""

    strands: list[Strand]
    bridges: list[tuple[Pt, Pt, float]] = field(default_factory=list)  # a, b, width of the wall bridged
    gap_doors: list[tuple[Pt, float]] = field(default_factory=list)  # at, width
    snapped: int = 0
    narrow: list[tuple[Pt, float]] = field(default_factory=list)  # gaps left open: midpoint, width


def pair_walls(strands: list[Strand]) -> tuple[list[Strand], int]:
    """Replace each pair of parallel face lines by one centre line with the pair's thickness."""
    straight = [i for i, s in enumerate(strands) if len(s.points) == 2 and not s.closed and s.width == 0]
    used: set[int] = set()
    pairs: list[tuple[float, int, int]] = []
    for k, i in enumerate(straight):
        for j in straight[k + 1 :]:
            d = _face_distance(strands[i], strands[j])
            if d is not None:
                pairs.append((d, i, j))
    out: dict[int, Strand] = {}
    for _d, i, j in sorted(pairs):
        if i in used or j in used:
            continue
        used |= {i, j}
        out[i] = _centre(strands[i], strands[j])
    kept = [out.get(i, s) for i, s in enumerate(strands) if i not in used or i in out]
    return kept, len(out)


def _axis(s: Strand) -> tuple[Pt, Pt, float]:
    (x0, y0), (x1, y1) = s.points
    n = math.hypot(x1 - x0, y1 - y0)
    return (x0, y0), ((x1 - x0) / n, (y1 - y0) / n) if n > 0 else (1.0, 0.0), n


def _face_distance(a: Strand, b: Strand) -> float | None:
    """How far apart ``a`` and ``b`` are if they are the two faces of one wall, else ``None``."""
    (ox, oy), (ux, uy), la = _axis(a)
    _, (vx, vy), lb = _axis(b)
    if la < 1e-6 or lb < 1e-6 or abs(ux * vy - uy * vx) > _SIN_PARALLEL:
        return None
    ts = [(px - ox) * ux + (py - oy) * uy for px, py in b.points]
    ds = [-(px - ox) * uy + (py - oy) * ux for px, py in b.points]
    d = abs(sum(ds) / 2)
    if not PAIR_GAP[0] <= d <= PAIR_GAP[1]:
        return None
    overlap = min(la, max(ts)) - max(0.0, min(ts))
    return d if overlap >= 0.5 * min(la, lb) else None


def _centre(a: Strand, b: Strand) -> Strand:
    (ox, oy), (ux, uy), la = _axis(a)
    ts = [0.0, la] + [(px - ox) * ux + (py - oy) * uy for px, py in b.points]
    off = sum(-(px - ox) * uy + (py - oy) * ux for px, py in b.points) / 2
    nx, ny = -uy * off / 2, ux * off / 2
    lo, hi = min(ts), max(ts)
    pts = [(ox + ux * t + nx, oy + uy * t + ny) for t in (lo, hi)]
    return Strand(points=pts, handle=f"{a.handle}+{b.handle}", width=abs(off))


def heal(
    strands: list[Strand],
    tol: float,
    *,
    anchors: BaseGeometry | None = None,
    doors: Sequence[Pt] = (),
    gap_doors: bool = True,
) -> Healed:
    """Snap ends, move loose ends onto nearby lines, bridge gaps (see the module's steps 2 and 3).

    Args:
        anchors: geometry an end may touch without being loose (the exterior wall band).
        doors: door (or exit) positions; a gap with one in it is bridged without a new door.
        gap_doors: make doors of door-wide gaps with none (interior walls), or bridge every gap
            (the outline, whose exits come from their own layer).
    """
    out = Healed(strands=strands)
    out.snapped = _snap_ends(strands, tol)
    out.snapped += _snap_onto(strands, tol, anchors)
    ends = loose_ends(strands, tol, anchors)
    candidates: list[tuple[float, int, int]] = []
    for p, (i, a) in enumerate(ends):
        for q in range(p + 1, len(ends)):
            j, b = ends[q]
            d = _gap(strands[i], a, strands[j], b, tol)
            if d is not None:
                candidates.append((d, p, q))
    taken: set[int] = set()
    door_points = [Point(d) for d in doors]
    for d, p, q in sorted(candidates):
        if p in taken or q in taken:
            continue
        (i, a), (j, b) = ends[p], ends[q]
        pa, pb = strands[i].points[a], strands[j].points[b]
        gap = LineString([pa, pb])
        has_door = any(gap.distance(dp) <= 0.6 for dp in door_points)
        mid = ((pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2)
        if not has_door and gap_doors and d < MIN_GAP_DOOR:
            out.narrow.append((mid, d))
            continue
        taken |= {p, q}
        out.bridges.append((pa, pb, strands[i].width))
        if not has_door and gap_doors:
            out.gap_doors.append((mid, d))
    return out


def _ends(strands: list[Strand]) -> list[tuple[int, int]]:
    return [(i, k) for i, s in enumerate(strands) if not s.closed for k in (0, len(s.points) - 1)]


def _snap_ends(strands: list[Strand], tol: float) -> int:
    """Move ends within ``tol`` of each other to their mean; returns how many groups moved."""
    ends = _ends(strands)
    if not ends or tol <= 0:
        return 0
    pts = shapely.points([strands[i].points[k] for i, k in ends])
    tree = shapely.STRtree(pts)
    left, right = tree.query(pts, predicate="dwithin", distance=tol)
    parent = list(range(len(ends)))

    def root(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for p, q in zip(left.tolist(), right.tolist(), strict=True):
        parent[root(p)] = root(q)
    groups: dict[int, list[int]] = {}
    for p in range(len(ends)):
        groups.setdefault(root(p), []).append(p)
    moved = 0
    for members in groups.values():
        coords = [strands[ends[p][0]].points[ends[p][1]] for p in members]
        if len(set(coords)) <= 1:
            continue
        mx = sum(c[0] for c in coords) / len(coords)
        my = sum(c[1] for c in coords) / len(coords)
        for p in members:
            i, k = ends[p]
            strands[i].points[k] = (mx, my)
        moved += 1
    return moved


def _snap_onto(strands: list[Strand], tol: float, anchors: BaseGeometry | None) -> int:
    """Move a loose end within ``tol`` of another line onto it (a T that stops short or overshoots)."""
    moved = 0
    lines = [s.line() for s in strands]
    tree = shapely.STRtree(lines)
    for i, k in loose_ends(strands, 1e-9, anchors):
        p = Point(strands[i].points[k])
        best: tuple[float, int] | None = None
        for j in tree.query(p, predicate="dwithin", distance=tol).tolist():
            if j != i:
                d = lines[j].distance(p)
                if d > 1e-9 and (best is None or d < best[0]):
                    best = (d, j)
        if best is not None:
            q = lines[best[1]].interpolate(lines[best[1]].project(p))
            strands[i].points[k] = (q.x, q.y)
            moved += 1
    return moved


def loose_ends(strands: list[Strand], tol: float, anchors: BaseGeometry | None = None) -> list[tuple[int, int]]:
    """Ends that touch no other line (within ``tol`` plus the walls' half thicknesses) and no anchor."""
    lines = [s.line() for s in strands]
    if not lines:
        return []
    tree = shapely.STRtree(lines)
    widest = max(s.width for s in strands)
    out = []
    for i, k in _ends(strands):
        p = Point(strands[i].points[k])
        if anchors is not None and anchors.distance(p) <= tol:
            continue
        reach = tol + 0.5 * (strands[i].width + widest)
        near = [j for j in tree.query(p, predicate="dwithin", distance=reach).tolist() if j != i]
        touching = any(lines[j].distance(p) <= tol + 0.5 * (strands[i].width + strands[j].width) + 1e-9 for j in near)
        if not touching and not _touches_self(strands[i], k, tol):
            out.append((i, k))
    return out


def _touches_self(s: Strand, k: int, tol: float) -> bool:
    """An end that meets its own polyline elsewhere (a ring drawn open, a P-shape)."""
    if len(s.points) < 4:
        return False
    rest = s.points[2:] if k == 0 else s.points[:-2]
    return LineString(rest).distance(Point(s.points[k])) <= tol if len(rest) >= 2 else False


def _direction(s: Strand, k: int) -> Pt:
    """Unit vector pointing out of the polyline at end ``k``."""
    a, b = (s.points[1], s.points[0]) if k == 0 else (s.points[-2], s.points[-1])
    n = math.hypot(b[0] - a[0], b[1] - a[1]) or 1.0
    return ((b[0] - a[0]) / n, (b[1] - a[1]) / n)


def _gap(si: Strand, a: int, sj: Strand, b: int, tol: float) -> float | None:
    """The gap's width if ends ``a`` of ``si`` and ``b`` of ``sj`` face each other on one line."""
    pa, pb = si.points[a], sj.points[b]
    d = math.hypot(pb[0] - pa[0], pb[1] - pa[1])
    if not tol < d <= MAX_GAP:
        return None
    u, v = _direction(si, a), _direction(sj, b)
    w = ((pb[0] - pa[0]) / d, (pb[1] - pa[1]) / d)
    if u[0] * v[0] + u[1] * v[1] > -_COS_ALIGNED or u[0] * w[0] + u[1] * w[1] < _COS_ALIGNED:
        return None
    return d
