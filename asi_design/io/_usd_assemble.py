"""From tagged USD features to a :class:`FloorPlan`: sections, footprints, openings.

Walls are cut :data:`CUT_HEIGHT` above the storey floor; the exterior-wall sections plus the
openings the exits fill give the outline (outer ring), the courtyards and the thickness.
Interior-wall sections that are rectangles become centre-line walls, so a converted YAML stays
editable. Everything else is its footprint. Coordinates are rounded to 0.1 mm: USD points are
32-bit floats, and 29.700000762939453 helps nobody editing the YAML.

A building stage (:func:`assemble_building`) is read storey by storey: each ``storey`` prim's
subtree is assembled as a one-storey stage would be, cut 1.2 m above that storey's own floor;
each ``stair`` prim gives a :class:`~asi_design.plan.building.Stair` whose footprint is its
meshes' shadow; and the :class:`~asi_design.plan.building.Building` is composed as a YAML
building is, so both formats give the simulator the same plan.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
from collections.abc import Sequence
from functools import reduce
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from pxr import Usd
from shapely.geometry import LineString, MultiPolygon, Point, Polygon
from shapely.geometry.base import BaseGeometry

from asi_design.core.diagnostics import Issue, issue
from asi_design.core.errors import PlanError, PlanFormatError
from asi_design.core.registry import suggest
from asi_design.io._mesh import mesh_plane, to_trimesh, unique_rows
from asi_design.io._spaces import Space, shared_labels
from asi_design.io._usd_foreign import feature_id, space_of
from asi_design.io._usd_read import (
    CUT_HEIGHT,
    OPENING,
    RULE_ASI,
    SPACE,
    WALL,
    Feature,
    StageReader,
    collect,
    gprims,
)
from asi_design.plan.building import RISER, TREAD, Building, Elevator, Stair, Storey, compose
from asi_design.plan.checks import IBC_M2_PER_OCCUPANT
from asi_design.plan.floorplan import (
    EXIT,
    MAIN_ENTRANCE,
    Door,
    ElementSpec,
    Exit,
    FloorPlan,
    HidingPlace,
    Obstacle,
    Spawn,
    Wall,
)
from asi_design.plan.geometry import line_parts, local_direction
from asi_design.plan.spawn import with_default_spawn

__all__ = ["assemble", "assemble_building", "footprint", "section"]

_DECIMALS = 4
_GRID = 1e-6  # snapping for unions, so touching pieces merge without slivers
_MIN_COURTYARD = 0.05  # m2
_PATH_MERGE_DIGITS = 5  # trimesh.constants.tol_path.merge (1e-5 m): how section ends are merged
_WALL_ROLES = ("exterior_wall", "interior_wall", WALL)


def _clean(g: BaseGeometry) -> BaseGeometry:
    """Valid, on a 0.1 mm grid, no collinear vertices, rings as people write them.

    Exteriors run counter-clockwise from their lowest-left corner, so a plan that went through
    USD writes the same YAML (and has the same fingerprint) as the one that went in.
    """
    g = shapely.set_precision(shapely.make_valid(g), 10.0**-_DECIMALS)
    g = shapely.transform(g, lambda c: np.round(c, _DECIMALS) + 0.0)  # + 0.0: no -0.0 (a Y-up stage gives them)
    if g.is_empty:
        return g
    g = shapely.orient_polygons(g.simplify(0))
    parts = [Polygon(_from_lowest(p.exterior), [_from_lowest(r) for r in p.interiors]) for p in _polys(g)]
    return parts[0] if isinstance(g, Polygon) and len(parts) == 1 else MultiPolygon(parts)


def _from_lowest(ring) -> list[tuple[float, float]]:
    xy = [tuple(c[:2]) for c in ring.coords[:-1]]
    k = min(range(len(xy)), key=lambda i: xy[i])
    return xy[k:] + xy[:k]


def _polys(g: BaseGeometry) -> list[Polygon]:
    if isinstance(g, Polygon):
        return [] if g.is_empty else [g]
    return [p for part in getattr(g, "geoms", []) for p in _polys(part)]


def _r(v: float) -> float:
    return round(float(v), _DECIMALS) + 0.0


def section(mesh, z: float) -> BaseGeometry | None:
    """The mesh cut at height ``z``: material inside closed section loops (even-odd), else None.

    A mesh that spans ``z`` but is not closed (a single quad, an open box) falls back to its
    footprint, since that is the best guess of what it blocks.
    """
    zmin, zmax = mesh.bounds[:, 2]
    if not zmin < z < zmax:
        return None
    try:
        segments = mesh_plane(mesh, z)
        rings = _section_rings(segments)
        if rings is None:  # not simple closed loops: trimesh's path machinery sorts them out
            rings = _path_rings(mesh, z)
    except ValueError:  # degenerate meshes (absurd coordinates): trimesh cannot cut them; use the footprint
        rings = []
    loops = [shapely.make_valid(p) for p in rings if p is not None and p.area > 1e-9]
    if not loops:
        return footprint(mesh)
    return reduce(lambda a, b: a.symmetric_difference(b, grid_size=_GRID), loops)


def _section_rings(segments: np.ndarray) -> list[Polygon] | None:
    """The cut segments' closed loops as polygons (no holes), or None unless every loop is simple.

    The segments' ends are merged as trimesh merges them (5 decimals, the first occurrence
    keeps its coordinates), so the loops are the ones trimesh's ``section`` finds, for about an
    eighth of its cost (the office's 80 walls: 0.03 s instead of 0.2 s per read).
    ``shapely.polygonize`` finds them; each face it returns gives its outer ring, so a loop
    inside another (the inside of a hollow wall) is a loop of its own, as :func:`section`'s
    even-odd rule reads them. Anything else returns None: an end shared by more than two
    segments, or linework that polygonize cannot close into valid rings (a loop that crosses
    itself).
    """
    if len(segments) == 0:
        return []
    points = segments.reshape(-1, 3)
    unique, inverse = unique_rows(points, digits=_PATH_MERGE_DIGITS)
    edges = inverse.reshape(-1, 2)
    if np.any(edges[:, 0] == edges[:, 1]) or np.any(np.bincount(edges.ravel(), minlength=len(unique)) != 2):
        return None
    pairs, count = np.unique(np.sort(edges, axis=1), axis=0, return_counts=True)
    pairs = pairs[count == 1]  # a segment there and back again is a loop of two points, with no area
    if len(pairs) == 0:
        return []
    faces, cuts, dangles, invalid = shapely.polygonize_full(shapely.linestrings(points[unique][:, :2][pairs]))
    if not (cuts.is_empty and dangles.is_empty and invalid.is_empty):
        return None
    rings = [Polygon(face.exterior) for face in shapely.get_parts(faces)]
    return rings if all(r.is_valid for r in rings) else None


def _path_rings(mesh, z: float) -> list[Polygon]:
    """The closed loops of trimesh's section path at ``z`` (for cuts that are not simple rings)."""
    sec = to_trimesh(mesh).section(plane_origin=[0, 0, z], plane_normal=[0, 0, 1])
    if sec is None:
        return []
    to_2d = np.eye(4)
    to_2d[2, 3] = -z
    planar, _ = sec.to_2D(to_2D=to_2d)
    return [p for p in planar.polygons_closed if p is not None]


def footprint(mesh) -> BaseGeometry:
    """The mesh projected onto the floor: union of its triangles' shadows (a thin strip for a panel)."""
    tri = mesh.triangles[:, :, :2]
    cross = (tri[:, 1, 0] - tri[:, 0, 0]) * (tri[:, 2, 1] - tri[:, 0, 1]) - (tri[:, 1, 1] - tri[:, 0, 1]) * (
        tri[:, 2, 0] - tri[:, 0, 0]
    )
    keep = np.abs(cross) > 1e-10
    if keep.any():
        g = shapely.union_all(shapely.polygons(tri[keep]), grid_size=_GRID)
        if g.area > 1e-8:
            return g
    hull = shapely.MultiPoint(tri.reshape(-1, 2)).convex_hull  # a vertical panel: a line
    return hull.buffer(0.01, cap_style="flat") if hull.length > 0 else hull.buffer(0.01)


def _direction(guide: BaseGeometry, p: Point) -> tuple[float, float]:
    return local_direction(guide, p)


def _extent(g: BaseGeometry, u: tuple[float, float]) -> tuple[float, float]:
    xy = np.asarray(shapely.get_coordinates(g))
    s = xy @ np.asarray(u)
    return float(s.min()), float(s.max())


def _strip(center, u, lo: float, hi: float, half_depth: float) -> Polygon:
    """A rectangle running ``lo..hi`` along ``u`` (measured from the origin) and +-half_depth across."""
    ux, uy = u
    vx, vy = -uy, ux
    c = np.asarray(center) @ np.array([vx, vy])
    pts = [
        (s * ux + d * vx, s * uy + d * vy)
        for s, d in ((lo, c - half_depth), (hi, c - half_depth), (hi, c + half_depth), (lo, c + half_depth))
    ]
    return Polygon(pts)


def _wall_direction(walls: BaseGeometry, c: Point, radius: float = 2.0) -> tuple[float, float] | None:
    """The direction most wall faces near ``c`` run in (the faces of a gap's ends are short)."""
    weight: dict[int, float] = {}
    exact: dict[int, tuple[float, float, float]] = {}  # bucket -> (length, ux, uy) of its longest segment
    for line in line_parts(walls.boundary.intersection(c.buffer(radius))):
        xy = np.asarray(line.coords)
        for (x0, y0), (x1, y1) in zip(xy, xy[1:]):
            n = math.hypot(x1 - x0, y1 - y0)
            if n < 1e-9:
                continue
            k = int(round(math.degrees(math.atan2(y1 - y0, x1 - x0)))) % 180
            weight[k] = weight.get(k, 0.0) + n
            if n > exact.get(k, (0.0,))[0]:
                exact[k] = (n, (x1 - x0) / n, (y1 - y0) / n)
    if not weight:
        return None
    _, ux, uy = exact[max(weight, key=lambda k: weight[k])]
    return (ux, uy)


def _bridge(walls: BaseGeometry, fp: BaseGeometry) -> tuple[BaseGeometry, tuple[float, float] | None]:
    """The part of the wall band an opening occupies, across the full wall thickness.

    Closing (dilate, erode) the wall pieces either side of the gap bridges it exactly; doing it
    only near the opening keeps recesses elsewhere. Falls back to the footprint. Also returns
    the direction the wall runs in there (None if no wall is near).
    """
    c = fp.centroid
    u = _wall_direction(walls, c)
    if u is None:
        return fp, None
    lo, hi = _extent(fp, u)
    r = (hi - lo) / 2 + 0.05
    near = walls.intersection(_strip((c.x, c.y), u, lo - r - 0.2, hi + r + 0.2, 2.0))
    closed = near.buffer(r, join_style="mitre").buffer(-r, join_style="mitre")
    fill = closed.intersection(_strip((c.x, c.y), u, lo, hi, 1.5))
    return (fill if fill.area > 1e-6 else fp), u


class _Builder:
    def __init__(self, reader: StageReader, features: list[Feature], notes: list[str | Issue]):
        self.reader, self.features, self.notes = reader, features, list(notes)
        self.root = reader.root
        self.spaces: list[tuple[Feature, Space]] = []
        self.shared: set[str] = set()
        self.door_ids: set[str] = set()

    def fail(self, message: str) -> PlanFormatError:
        return PlanFormatError(message, path=self.reader.path)

    def attr(self, f: Feature, name: str, **kw):
        return self.reader.number(f.prim, name, **kw)

    # ------------------------------------------------------------------ walls
    def walls(self) -> tuple[list[tuple[Feature, BaseGeometry]], list[tuple[Feature, BaseGeometry]]]:
        walls = [f for f in self.features if f.tag.role in _WALL_ROLES]
        if not walls:
            raise self.fail(
                "no walls: no prim is labelled exterior_wall or interior_wall (UsdSemantics taxonomy "
                "'asi') or recognisable as a wall (class labels, ifc:class, semantic data, prim names Wall*)"
            )
        floor = self.reader.number(self.root, "asi:floor_elevation", length=True, inherit=False)
        if floor is None:
            floor = min(float(m.bounds[0, 2]) for f in walls for m in f.meshes)
        self.cut = floor + CUT_HEIGHT
        cut = []
        for f in walls:
            parts = [s for m in f.meshes if (s := section(m, self.cut)) is not None]
            if parts:
                cut.append((f, shapely.union_all(parts, grid_size=_GRID)))
            else:
                self.notes.append(
                    issue("F113", f.where, f"{f.tag.role} does not reach the cut at z = {self.cut:g} m, ignored")
                )
        if not cut:
            raise self.fail(f"no wall crosses the cut plane {CUT_HEIGHT} m above the floor (z = {self.cut:g} m)")
        outer = None
        ext: list[BaseGeometry] = []
        inn: list[BaseGeometry] = []
        for f, g in cut:
            role = f.tag.role
            if role == WALL:  # foreign: exterior if it forms the outer face of all walls
                if outer is None:  # openings fill the gaps, so the outer face is one ring
                    every = shapely.union_all([g for _, g in cut] + self._opening_footprints(), grid_size=_GRID)
                    closed, _ = _enclosing(every)
                    outer = _polys(closed)[0].exterior.buffer(1e-3)
                touch = g.boundary.intersection(outer).length
                role = "exterior_wall" if touch >= min(0.5, 0.15 * g.length) else "interior_wall"
                self.notes.append(f.note(role, "on the outer face" if role == "exterior_wall" else "inside"))
            elif f.tag.rule != RULE_ASI:
                self.notes.append(f.note())
            (ext if role == "exterior_wall" else inn).append((f, g))
        if not ext:
            raise self.fail("no exterior walls: none is labelled exterior_wall or forms the outer face")
        return ext, inn

    def _opening_footprints(self) -> list[BaseGeometry]:
        return [self.fp(f) for f in self.features if f.tag.role in (EXIT, MAIN_ENTRANCE, OPENING)]

    def fp(self, f: Feature) -> BaseGeometry:
        if not hasattr(f, "_fp"):  # cached on the feature: several stages ask for it
            f._fp = shapely.union_all([footprint(m) for m in f.meshes], grid_size=_GRID)  # type: ignore[attr-defined]
        return f._fp  # type: ignore[attr-defined]

    # ------------------------------------------------------------------ outline
    def outline(self, ext_walls: BaseGeometry, exits: list[Feature], inner_hint: list[Point]) -> tuple[Polygon, float]:
        fills = [_bridge(ext_walls, self.fp(f))[0] for f in exits]
        band, r = _enclosing(shapely.union_all([ext_walls] + fills, grid_size=_GRID))
        if r is None:
            raise self.fail("the exterior walls do not enclose any floor (no closed ring at the cut height)")
        if r:
            self.notes.append(issue("F114", "exterior wall", f"closed gaps up to {2 * r:g} m that no exit fills"))
        main, *others = _polys(band)
        filled = Polygon(main.exterior)
        inner = [p for p in others if filled.contains(p.representative_point())]
        for p in others:
            if not filled.contains(p.representative_point()):
                self.notes.append(
                    issue("F115", f"exterior wall near {_fmt(p.centroid)}", "lies outside the building, ignored")
                )
        # the largest hole is floor, as is any hole holding a feature; the others are courtyards
        # (slivers under _MIN_COURTYARD m2 are numerical noise and are filled)
        floors = sorted(
            (r for r in main.interiors if Polygon(r).area >= _MIN_COURTYARD), key=lambda r: -Polygon(r).area
        )
        courtyards = [r for i, r in enumerate(floors) if i and not any(Polygon(r).contains(h) for h in inner_hint)]
        courtyards += [r for p in inner for r in p.interiors if Polygon(r).area >= _MIN_COURTYARD]
        outline = _clean(Polygon(main.exterior, courtyards))
        used = shapely.union_all([main] + inner)
        thickness = self.reader.number(self.root, "asi:exterior_thickness", length=True, positive=True, inherit=False)
        if thickness is None:  # band area / mean face length: exact for a mitred uniform band
            outer_len = outline.boundary.length
            inner_len = used.boundary.length - outer_len
            thickness = used.area / ((outer_len + inner_len) / 2)
            self.notes.append(f"exterior wall thickness {thickness:.3f} m estimated from the band")
        return outline, _r(thickness)

    # ------------------------------------------------------------------ assemble
    def plan(self) -> FloorPlan:
        ext, inn = self.walls()
        ext_u = shapely.union_all([g for _, g in ext], grid_size=_GRID)
        int_u = shapely.union_all([g for _, g in inn], grid_size=_GRID) if inn else Polygon()
        by_role: dict[str, list[Feature]] = {}
        for f in self.features:
            role = f.tag.role
            if role == OPENING:  # foreign door: an exit where it sits in an exterior wall
                b = self.fp(f).buffer(0.05)
                role = EXIT if b.intersection(ext_u).area > b.intersection(int_u).area else "door"
                self.notes.append(f.note(role, "in an exterior wall" if role == EXIT else "in an interior wall"))
                f.tag.role = role
            elif role not in _WALL_ROLES and f.tag.rule != RULE_ASI:
                self.notes.append(f.note())
            by_role.setdefault(role, []).append(f)
        exits = by_role.get(EXIT, []) + by_role.get(MAIN_ENTRANCE, [])
        order = {id(f): i for i, f in enumerate(self.features)}
        exits.sort(key=lambda f: order[id(f)])
        hints = [
            self.fp(f).representative_point()
            for r in ("hiding_place", "shooter_spawn", "door", SPACE)
            for f in by_role.get(r, [])
        ] + [g.representative_point() for _, g in inn]
        outline, ext_t = self.outline(ext_u, exits, hints)
        self.spaces = [
            (f, space_of(f.prim, self.root, p))
            for f in by_role.get(SPACE, [])
            for p in [max(_polys(_clean(self.fp(f))), key=lambda q: q.area, default=None)]
            if p is not None
        ]
        self.shared = shared_labels([s for _, s in self.spaces])
        doors = [self._door(f) for f in by_role.get("door", [])]
        hide_ids: set[str] = set()
        pieces = _close_doors(
            [p for _, g in inn for p in _polys(_clean(g))], [self.fp(f) for f in by_role.get("door", [])]
        )
        walls = [_wall(p) for p in pieces]
        int_t = self.reader.number(self.root, "asi:interior_thickness", length=True, positive=True, inherit=False)
        if int_t is None:
            ts = [w.thickness for w in walls if w.thickness is not None]
            int_t = _r(statistics.median(ts)) if ts else 0.15
        # walls of the default thickness say so by leaving it out, as in a hand-written YAML
        walls = [Wall(path=w.path) if w.path is not None and w.thickness == int_t else w for w in walls]
        return FloorPlan(
            name=self.reader.text(self.root, "asi:name", inherit=False) or _stem(self.reader.path),
            outline=outline,
            exterior_thickness=ext_t,
            interior_thickness=int_t,
            walls=tuple(walls),
            doors=tuple(doors),
            exits=self._exits(exits, outline, ext_t),
            hiding_places=tuple(self._hiding(f, hide_ids) for f in by_role.get("hiding_place", [])),
            obstacles=tuple(self._obstacle(f) for f in by_role.get("obstacle", [])),
            shooter_spawn=self._spawn(by_role.get("shooter_spawn", [])),
            occupant_count=self._occupants(outline),
            elements=self._elements(),
            source=self.reader.path,
            provenance=tuple(self.notes),
        )

    def _at(self, f: Feature, fallback: Point) -> tuple[float, float]:
        """``asi:at`` while it still lies on the prim's footprint (it goes stale if the prim is moved)."""
        at = self.reader.point(f.prim, "asi:at")
        if at is not None and self.fp(f).buffer(0.05).contains(Point(at)):
            return (_r(at[0]), _r(at[1]))
        return (_r(fallback.x), _r(fallback.y))

    def _occupants(self, outline: Polygon) -> int:
        """``asi:occupants``; else the IBC business load of the floor, with a warning saying so."""
        n = self.reader.number(self.root, "asi:occupants", integer=True, inherit=False)
        if n is not None:
            return n
        n = max(1, int(outline.area / IBC_M2_PER_OCCUPANT + 1e-9))
        self.notes.append(issue("F120", "occupants", f"{n} (IBC limit; not in the file)"))
        return n

    def _room_of(self, at: tuple[float, float], reach: float) -> str | None:
        """The ident of the room nearest ``at`` within ``reach`` metres (the room an exit opens into)."""
        p = Point(at)
        near = [(s.area.distance(p), s) for _, s in self.spaces if s.area.distance(p) <= reach]
        return min(near, key=lambda x: x[0])[1].ident(self.shared) if near else None

    def _id(self, f: Feature, taken: set[str], *, room: str | None = None) -> str:
        given = self.reader.text(f.prim, "asi:id")
        name = given or feature_id(f.prim, self.root, opening=f.tag.role in (EXIT, MAIN_ENTRANCE, "door"), room=room)
        if not given:
            base, i = name, 2
            while name in taken:
                name, i = f"{base}-{i}", i + 1
        taken.add(name)
        return name

    def _exits(self, features: list[Feature], outline: Polygon, thickness: float) -> tuple[Exit, ...]:
        ring = outline.boundary
        taken: set[str] = set()
        out = []
        for f in features:
            fp = self.fp(f)
            at = self._at(f, ring.interpolate(ring.project(fp.centroid)))
            width = self.attr(f, "asi:width", length=True, positive=True)
            if width is None:
                lo, hi = _extent(fp, _direction(ring, Point(at)))
                width = hi - lo
            meta = self.reader.json_attr(f.prim, "asi:meta") or {}
            ident = self._id(f, taken, room=self._room_of(at, thickness + 0.3))
            out.append(Exit(id=ident, at=at, width=_r(width), role=f.tag.role, meta=meta))
        if out and not any(e.is_entrance for e in out) and any(f.tag.rule != RULE_ASI for f in features):
            named = [i for i, e in enumerate(out) if any(k in e.id.lower() for k in ("entr", "lobby", "main"))]
            pick = named[0] if named else max(range(len(out)), key=lambda i: (out[i].width, -i))
            e = out[pick]
            out[pick] = Exit(id=e.id, at=e.at, width=e.width, role=MAIN_ENTRANCE, meta=e.meta)
            why = "its name" if named else "the widest exit"
            self.notes.append(f"{features[pick].where}: main_entrance (none tagged; chosen as {why})")
        return tuple(out)

    def _door(self, f: Feature) -> Door:
        rect = shapely.oriented_envelope(self.fp(f))
        c = list(rect.exterior.coords) if isinstance(rect, Polygon) else list(rect.coords) * 2
        sides = [math.dist(c[0], c[1]), math.dist(c[1], c[2])]
        width = self.attr(f, "asi:width", length=True, positive=True) or max(sides)
        ident = self.reader.text(f.prim, "asi:id")
        if ident is None and f.tag.rule != RULE_ASI:  # a foreign door: name it as its exits are named
            ident = self._id(f, self.door_ids)
        return Door(at=self._at(f, rect.centroid), width=_r(width), id=ident)

    def _hiding(self, f: Feature, taken: set[str]) -> HidingPlace:
        parts = _polys(_clean(self.fp(f)))
        if len(parts) > 1:
            self.notes.append(issue("F116", f.where, f"hiding place has {len(parts)} parts; the largest is used"))
        capacity = self.attr(f, "asi:capacity", integer=True)
        return HidingPlace(
            id=self._id(f, taken),
            area=max(parts, key=lambda p: p.area),
            capacity=None if capacity is None or capacity < 0 else capacity,
            protected=self.reader.flag(f.prim, "asi:protected", False),
        )

    def _obstacle(self, f: Feature) -> Obstacle:
        parts = _polys(_clean(self.fp(f)))
        area = parts[0] if len(parts) == 1 else MultiPolygon(parts)
        return Obstacle(
            area=area,
            blocks_shooter=self.reader.flag(f.prim, "asi:blocks_shooter", True),
            blocks_occupants=self.reader.flag(f.prim, "asi:blocks_occupants", True),
            blocks_sight=self.reader.flag(f.prim, "asi:blocks_sight", True),
            kind=self.reader.text(f.prim, "asi:kind") or "obstacle",
            active_after=self.attr(f, "asi:active_after") or 0.0,
        )

    def _spawn(self, features: list[Feature]) -> Spawn | None:
        if not features:
            return None
        if len(features) > 1:
            self.notes.append(issue("F117", features[0].where, f"{len(features)} shooter spawns; this one is used"))
        x0, y0, x1, y1 = self.fp(features[0]).bounds
        return Spawn(center=(_r((x0 + x1) / 2), _r((y0 + y1) / 2)), size=(_r(x1 - x0), _r(y1 - y0)))

    def _elements(self) -> tuple[ElementSpec, ...]:
        data = self.reader.json_attr(self.root, "asi:elements") if self.root is not None else None
        if data is None:
            return ()
        if not isinstance(data, list) or not all(isinstance(d, dict) and isinstance(d.get("kind"), str) for d in data):
            raise self.reader.error("expected a JSON list of objects with a 'kind'", self.root, "asi:elements")
        return tuple(ElementSpec(kind=d["kind"], params={k: v for k, v in d.items() if k != "kind"}) for d in data)


def _close_doors(pieces: list[Polygon], door_fps: list[BaseGeometry]) -> list[Polygon]:
    """Undo the door cuts: wall pieces either side of a door become one wall through it.

    A door then sits in its wall as an author would draw it (and ``validate`` finds it there);
    the door's own cut recreates the gap, so the effective geometry is unchanged. Only pieces
    that end on the door's end faces join, so a crossing wall nearby stays separate.
    """
    pieces = list(pieces)
    for fp in door_fps:
        reach = fp.buffer(max(3.0, fp.length))  # the bridge looks about 2 m + a door width around
        near = [i for i, p in enumerate(pieces) if p.intersects(reach)]
        if not near:
            continue
        fill, u = _bridge(shapely.union_all([pieces[i] for i in near], grid_size=_GRID), fp)
        faces = _end_faces(fill, u)
        touching = [
            i for i in near if any(pieces[i].buffer(1e-3).intersection(f).length >= 0.5 * f.length for f in faces)
        ]
        if not touching:
            continue
        merged = _clean(shapely.union_all([pieces[i] for i in touching] + [fill], grid_size=_GRID))
        if isinstance(merged, Polygon):
            pieces = [p for i, p in enumerate(pieces) if i not in touching]
            pieces.insert(touching[0], merged)
    return pieces


def _end_faces(fill: BaseGeometry, u: tuple[float, float] | None) -> list[LineString]:
    """The two sides of ``fill``'s bounding rectangle that run across the wall."""
    rect = shapely.oriented_envelope(fill)
    if not isinstance(rect, Polygon):
        return []
    c = list(rect.exterior.coords)[:4]
    sides = [LineString([c[k], c[(k + 1) % 4]]) for k in range(4)]
    if u is None:  # across = the short sides
        return sorted(sides, key=lambda s: s.length)[:2]

    def along(s: LineString) -> float:
        (x0, y0), (x1, y1) = s.coords
        return abs((x1 - x0) * u[0] + (y1 - y0) * u[1]) / max(s.length, 1e-12)

    return sorted(sides, key=along)[:2]


def _enclosing(g: BaseGeometry) -> tuple[BaseGeometry, float | None]:
    """``g`` closed just enough that its largest part encloses something; largest part first.

    Returns the closed geometry and the closing radius (0 if none was needed, None if even the
    widest closing encloses nothing).
    """
    for r in (0.0, 0.05, 0.25, 0.5, 1.0, 1.5):
        closed = g if r == 0 else g.buffer(r, join_style="mitre").buffer(-r, join_style="mitre")
        parts = sorted(_polys(closed), key=lambda p: -Polygon(p.exterior).area)
        if parts and parts[0].interiors:
            return MultiPolygon(parts) if len(parts) > 1 else parts[0], r
    parts = sorted(_polys(g), key=lambda p: -Polygon(p.exterior).area)
    return (MultiPolygon(parts) if len(parts) > 1 else parts[0]) if parts else g, None


def _wall(p: Polygon) -> Wall:
    """A rectangle becomes a centre line plus thickness; anything else stays a polygon."""
    rect = shapely.oriented_envelope(p)
    if not p.interiors and isinstance(rect, Polygon) and abs(rect.area - p.area) <= 1e-3 * rect.area:
        c = np.asarray(rect.exterior.coords)[:4]
        a, b = np.linalg.norm(c[1] - c[0]), np.linalg.norm(c[2] - c[1])
        if a >= b:
            path, t = [(c[0] + c[3]) / 2, (c[1] + c[2]) / 2], b
        else:
            path, t = [(c[0] + c[1]) / 2, (c[3] + c[2]) / 2], a
        ends = sorted((_r(x), _r(y)) for x, y in path)  # start at the lower-left end, as people draw
        return Wall(path=tuple(ends), thickness=_r(float(t)))
    return Wall(area=p)


def _fmt(p: Point) -> str:
    return f"({p.x:.2f}, {p.y:.2f})"


def _stem(path: str) -> str:
    return Path(path).stem


def assemble(reader: StageReader, features: list[Feature], notes: list[str | Issue]) -> tuple[FloorPlan, list[Space]]:
    """The floor plan the tagged features describe, and the rooms the stage has (to choose hiding places).

    Raises :class:`PlanFormatError` if the features describe no plan.
    """
    builder = _Builder(reader, features, notes)
    return builder.plan(), [s for _, s in builder.spaces]


def assemble_building(
    reader: StageReader, storeys: list[Usd.Prim], stairs: list[Usd.Prim], elevators: Sequence[Usd.Prim] = ()
) -> FloorPlan:
    """The composed plan of a building stage: its ``storey`` and ``stair`` prims (:func:`~._usd_read.structure`).

    Each storey prim holds ``asi:storey`` (its id; default the prim's name), ``asi:name`` (for
    people), ``asi:elevation`` (stage units; default the floor its walls stand on) and the
    plan-level attributes of a one-storey stage's default prim; each stair prim ``asi:id``,
    ``asi:storeys`` (the ids it joins), ``asi:width`` and optionally ``asi:riser``, ``asi:tread``,
    ``asi:slope``, ``asi:landing``, ``asi:open``; each elevator prim ``asi:id`` and ``asi:storeys`` (the storeys
    it serves), its footprint the shadow of its meshes. As in a YAML building, a storey is named
    ``<building>: <storey>`` and, where no storey has a shooter spawn, the one holding the main
    entrance gets the default square (with a warning, as a one-storey stage does).

    Raises:
        PlanFormatError: a storey id that repeats, a stair naming a storey that is not there (or
            fewer than two), a stair without a width or any geometry, naming the prim.
        PlanError: what :func:`~asi_design.plan.building.compose` refuses, located on the file
            and, where one stair is to blame, on its prim.
    """
    ids: dict[str, Usd.Prim] = {}
    for prim in storeys:  # cheap checks first: a repeated id is found before any wall is cut
        ident = reader.text(prim, "asi:storey", inherit=False) or prim.GetName()
        if ident in ids:
            raise reader.error(
                f"storey id {ident!r} repeats (also {ids[ident].GetPath()}); storey ids are unique in a building",
                prim,
                "asi:storey" if prim.HasAttribute("asi:storey") else None,
            )
        ids[ident] = prim
    name = reader.text(reader.root, "asi:name", inherit=False) or _stem(reader.path)
    alone = len(storeys) == 1 and not stairs  # the storey is the plan: it takes the building's name
    out = [_storey(reader, prim, ident, name, alone) for ident, prim in ids.items()]
    if all(s.plan.shooter_spawn is None for s in out):
        for k, s in enumerate(out):
            if s.plan.entrance is not None:
                out[k] = dataclasses.replace(s, plan=with_default_spawn(s.plan, warn=True))
                break
    parts = _read_each(reader, stairs, lambda prim: _stair(reader, prim, list(ids)), "stair")
    shafts = _read_each(reader, elevators, lambda prim: _elevator(reader, prim, list(ids)), "elevator")
    building = Building(name=name, storeys=tuple(out), stairs=tuple(parts), elevators=tuple(shafts), source=reader.path)
    try:
        return compose(building)
    except PlanError as exc:
        raise exc.located(path=reader.path, where=_stair_to_blame(building, stairs, elevators)) from None


def _storey(reader: StageReader, prim: Usd.Prim, ident: str, building: str, alone: bool) -> Storey:
    sub = reader.within(prim)
    features, notes = collect(sub)
    builder = _Builder(sub, features, notes)
    plan = builder.plan()
    label = reader.text(prim, "asi:name", inherit=False)
    given = reader.number(prim, "asi:elevation", length=True, inherit=False)
    elevation = _r(builder.cut - CUT_HEIGHT) if given is None else _exact(reader, given)
    plan = plan.replace(name=building if alone else f"{building}: {label or ident}")
    return Storey(id=ident, plan=plan, elevation=elevation, name=label)


def _stair(reader: StageReader, prim: Usd.Prim, ids: list[str]) -> Stair:
    ident = reader.text(prim, "asi:id", inherit=False) or prim.GetName()
    given, _ = reader.lookup(prim, "asi:storeys", inherit=False)
    joins = _strings(given)
    if joins is None or len(joins) < 2:
        raise reader.error(
            f"expected the ids of the two or more storeys the stair joins (a string array), got {given!r}",
            prim,
            "asi:storeys",
        )
    for s in joins:
        if s not in ids:
            raise reader.error(f"no storey {s!r}{suggest(s, ids)}", prim, "asi:storeys")
    width = _stair_number(reader, prim, "asi:width")
    if width is None:
        raise reader.error("no asi:width; give the stair's clear width (stage units)", prim)
    meshes = [m for g in gprims(prim) if (m := reader.mesh(g)) is not None]
    shadow = _polys(_clean(shapely.union_all([footprint(m) for m in meshes], grid_size=_GRID))) if meshes else []
    if not shadow:
        raise reader.error("the stair has no surface geometry to take its footprint from", prim)
    riser, tread = _stair_number(reader, prim, "asi:riser"), _stair_number(reader, prim, "asi:tread")
    landing = reader.number(prim, "asi:landing", length=True, inherit=False)
    if landing is not None and landing < 0:
        raise reader.error(f"must be 0 or more, got {landing!r}", prim, "asi:landing")
    return Stair(
        id=ident,
        storeys=tuple(joins),
        footprint=Polygon(max(shadow, key=lambda p: p.area).exterior),
        width=width,
        riser=RISER if riser is None else riser,
        tread=TREAD if tread is None else tread,
        slope=_stair_number(reader, prim, "asi:slope", length=False),
        landing=0.0 if landing is None else _exact(reader, landing),
        open=reader.flag(prim, "asi:open", False),
    )


def _read_each(reader: StageReader, prims: Sequence[Usd.Prim], read, what: str) -> list:
    """``read(prim)`` for each of ``prims`` (stairs or elevators), refusing an id that repeats."""
    seen: dict[str, Usd.Prim] = {}
    out = []
    for prim in prims:
        item = read(prim)
        if item.id in seen:
            raise reader.error(
                f"{what} id {item.id!r} repeats (also {seen[item.id].GetPath()}); {what} ids are unique in a building",
                prim,
                "asi:id" if prim.HasAttribute("asi:id") else None,
            )
        seen[item.id] = prim
        out.append(item)
    return out


def _elevator(reader: StageReader, prim: Usd.Prim, ids: list[str]) -> Elevator:
    ident = reader.text(prim, "asi:id", inherit=False) or prim.GetName()
    given, _ = reader.lookup(prim, "asi:storeys", inherit=False)
    serves = _strings(given)
    if not serves:
        raise reader.error(
            f"expected the ids of the storeys the elevator serves (a string array), got {given!r}", prim, "asi:storeys"
        )
    for s in serves:
        if s not in ids:
            raise reader.error(f"no storey {s!r}{suggest(s, ids)}", prim, "asi:storeys")
    meshes = [m for g in gprims(prim) if (m := reader.mesh(g)) is not None]
    shadow = _polys(_clean(shapely.union_all([footprint(m) for m in meshes], grid_size=_GRID))) if meshes else []
    if not shadow:
        raise reader.error("the elevator has no surface geometry to take its footprint from", prim)
    return Elevator(id=ident, storeys=tuple(serves), footprint=Polygon(max(shadow, key=lambda p: p.area).exterior))


def _stair_number(reader: StageReader, prim: Usd.Prim, attr: str, *, length: bool = True) -> float | None:
    v = reader.number(prim, attr, length=length, positive=True, inherit=False)
    return None if v is None else _exact(reader, v) if length else v


def _exact(reader: StageReader, v: float) -> float:
    """A length attribute in metres, without the noise of a unit conversion (120 cm * 0.01 = 1.2000000000000002 m).

    Attributes are doubles, so in a metre stage what was written comes back exactly (unlike
    coordinates, 32-bit floats rounded to 0.1 mm); in any other unit 1 nm is precision enough.
    """
    return float(v) if reader.mpu == 1.0 else round(float(v), 9) + 0.0


def _strings(value: Any) -> list[str] | None:
    """A USD string array as a list of stripped, non-empty strings; None for anything else."""
    if value is None or isinstance(value, str):
        return None
    try:
        items = list(value)
    except TypeError:
        return None
    if not all(isinstance(v, str) and v.strip() for v in items):
        return None
    return [v.strip() for v in items]


def _stair_to_blame(building: Building, prims: list[Usd.Prim], lift_prims: Sequence[Usd.Prim] = ()) -> str | None:
    """The prim path of the stair (or elevator) :func:`compose` refuses ``building`` for, else ``None``.

    compose's messages name the stair by id, not by prim; composing the storeys alone, then with
    each stair alone, finds it without reading the message's words (as the YAML reader does).
    """
    for el, prim in zip(building.elevators, lift_prims):
        try:
            compose(dataclasses.replace(building, stairs=(), elevators=(el,)))
        except PlanError:
            return str(prim.GetPath())
    try:
        compose(dataclasses.replace(building, stairs=(), elevators=()))
    except PlanError:
        return None  # the storeys themselves: two spawns, a repeated exit id, elements
    for st, prim in zip(building.stairs, prims):
        try:
            compose(dataclasses.replace(building, stairs=(st,)))
        except PlanError:
            return str(prim.GetPath())
    return None
