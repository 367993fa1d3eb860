"""Rasterise a :class:`~asi_design.plan.floorplan.FloorPlan` into a :class:`~asi_design.world.grid.Grid`.

Two cell tests, both vectorised over the whole grid:

- *centre-in* (:func:`cells_inside`): an even-odd scanline fill of every ring at the cell-centre
  rows. Used for floor, hiding places, the spawn square and for carving openings.
- *touched* (:func:`cells_touched`): centre-in plus every cell whose open interior a ring edge
  crosses (an exact supercover traversal). Exactly the cells a polygon overlaps with positive
  area, so a wall thinner than a cell still leaves a 4-connected chain of blocked cells at any
  angle: no gap, and no diagonal leak for 8-connected movement that may not cut corners. Walls
  and obstacles use it.

Openings are carved after the walls: a door's cells (those the removed wall slab touches whose
centre lies within the door's clear width) are opened again, so a door narrower than two cells
still gets at least one open cell. Exits are carved the same way out of the exterior band.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import shapely
from scipy import ndimage
from shapely import affinity
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from asi_design.core.defaults import CELL, check_cell
from asi_design.core.errors import PlanError, UnknownNameError
from asi_design.core.registry import suggest
from asi_design.plan.floorplan import FloorPlan
from asi_design.world.grid import WALL_EXTERIOR, WALL_INTERIOR, WALL_NONE, Grid

__all__ = ["GridFrame", "cells_inside", "cells_touched", "check_blocked_exits", "rasterize"]

_EPS = 1e-9


class GridFrame:
    """Where a grid lies: ``origin`` (x0, y0) of cell (0, 0), square ``cell`` size, ``shape``."""

    __slots__ = ("cell", "origin", "shape")

    def __init__(self, origin: tuple[float, float], cell: float, shape: tuple[int, int]):
        self.origin = (float(origin[0]), float(origin[1]))
        self.cell = float(cell)
        self.shape = (int(shape[0]), int(shape[1]))

    @classmethod
    def around(cls, geom: BaseGeometry, cell: float) -> GridFrame:
        """A frame covering ``geom``'s bounds with a one-cell margin on every side."""
        minx, miny, maxx, maxy = geom.bounds
        nx = int(math.ceil((maxx - minx) / cell - _EPS)) + 2
        ny = int(math.ceil((maxy - miny) / cell - _EPS)) + 2
        return cls((minx - cell, miny - cell), cell, (ny, nx))


# ---------------------------------------------------------------------- cell tests
def _polygons(geom: BaseGeometry | None) -> list[Polygon]:
    """The polygonal parts of any geometry (collections from set operations included)."""
    if geom is None or geom.is_empty:
        return []
    if geom.geom_type == "Polygon":
        return [geom]
    if hasattr(geom, "geoms"):
        return [p for g in geom.geoms for p in _polygons(g)]
    return []


def _segments(geoms: BaseGeometry | Iterable[BaseGeometry] | None) -> np.ndarray:
    """Every ring edge of every polygon as rows ``x0, y0, x1, y1``."""
    if isinstance(geoms, BaseGeometry) or geoms is None:
        geoms = [geoms]
    polys = [p for g in geoms for p in _polygons(g)]
    if not polys:
        return np.zeros((0, 4))
    rings = shapely.get_rings(np.asarray(polys, dtype=object))
    xy, ring = shapely.get_coordinates(rings, return_index=True)
    same = ring[1:] == ring[:-1]
    return np.column_stack([xy[:-1][same], xy[1:][same]])


def cells_inside(geom: BaseGeometry | Iterable[BaseGeometry] | None, frame: GridFrame) -> np.ndarray:
    """Cells whose centre lies inside ``geom`` (even-odd over all rings), as a bool ``(ny, nx)``."""
    out = np.zeros(frame.shape, dtype=bool)
    seg = _segments(geom)
    if len(seg):
        _fill(seg, frame, out)
    return out


def _fill(seg: np.ndarray, frame: GridFrame, out: np.ndarray) -> None:
    """Scanline even-odd fill of cell centres, restricted to the segments' bounding window."""
    ny, nx = frame.shape
    x0, y0 = frame.origin
    c = frame.cell
    # Centre coordinates: cell (i, j) has its centre at (u, v) = (j, i).
    u0 = (seg[:, 0] - x0) / c - 0.5
    v0 = (seg[:, 1] - y0) / c - 0.5
    u1 = (seg[:, 2] - x0) / c - 0.5
    v1 = (seg[:, 3] - y0) / c - 0.5
    lo = np.clip(np.ceil(np.minimum(v0, v1)), 0, ny).astype(np.int64)
    hi = np.clip(np.ceil(np.maximum(v0, v1)), 0, ny).astype(np.int64)  # rows lo..hi-1 (half-open)
    n = np.maximum(hi - lo, 0)
    if not n.sum():
        return
    # Work in the window of columns the geometry spans: small polygons stay cheap on big grids.
    ca = int(np.clip(np.floor(min(u0.min(), u1.min())), 0, nx))
    cb = int(np.clip(np.floor(max(u0.max(), u1.max())) + 1, 0, nx))
    ra, rb = int(lo.min()), int(hi.max())
    w = cb - ca
    k = np.repeat(np.arange(len(seg)), n)
    row = lo[k] + (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n))
    u = u0[k] + (row - v0[k]) * (u1[k] - u0[k]) / (v1[k] - v0[k])
    col = np.clip(np.floor(u).astype(np.int64) + 1 - ca, 0, w)  # first centre strictly right of the crossing
    toggles = np.bincount((row - ra) * (w + 1) + col, minlength=(rb - ra) * (w + 1)).reshape(rb - ra, w + 1)
    out[ra:rb, ca:cb] ^= (np.cumsum(toggles, axis=1)[:, :w] & 1).astype(bool)


def _supercover(seg: np.ndarray, frame: GridFrame, out: np.ndarray) -> None:
    """Mark every cell whose open interior one of the segments passes through.

    Each segment is cut at its crossings with grid lines; the midpoint of every non-degenerate
    piece lies in the interior of exactly one cell. A piece running along a grid line touches no
    cell interior and is skipped, so an edge that lies on a cell boundary does not thicken a wall.
    """
    if not len(seg):
        return
    ny, nx = frame.shape
    x0, y0 = frame.origin
    c = frame.cell
    p0 = np.column_stack([(seg[:, 0] - x0) / c, (seg[:, 1] - y0) / c])
    d = np.column_stack([(seg[:, 2] - x0) / c, (seg[:, 3] - y0) / c]) - p0
    ids, ts = [np.arange(len(seg)), np.arange(len(seg))], [np.zeros(len(seg)), np.ones(len(seg))]
    for ax in (0, 1):
        a, b = p0[:, ax], p0[:, ax] + d[:, ax]
        lo = np.floor(np.minimum(a, b)).astype(np.int64) + 1
        hi = np.ceil(np.maximum(a, b)).astype(np.int64) - 1
        n = np.maximum(hi - lo + 1, 0)
        k = np.repeat(np.arange(len(seg)), n)
        line = lo[k] + (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n))
        ids.append(k)
        ts.append((line - a[k]) / d[k, ax])
    k = np.concatenate(ids)
    t = np.concatenate(ts)
    order = np.lexsort((t, k))
    k, t = k[order], t[order]
    keep = (k[1:] == k[:-1]) & (t[1:] - t[:-1] > 1e-12)
    kk = k[1:][keep]
    tm = 0.5 * (t[1:][keep] + t[:-1][keep])
    m = p0[kk] + tm[:, None] * d[kk]
    on_line = (np.abs(m - np.round(m)) < _EPS).any(axis=1)
    col = np.floor(m[:, 0]).astype(np.int64)
    row = np.floor(m[:, 1]).astype(np.int64)
    ok = ~on_line & (row >= 0) & (row < ny) & (col >= 0) & (col < nx)
    out[row[ok], col[ok]] = True


def cells_touched(geom: BaseGeometry | Iterable[BaseGeometry] | None, frame: GridFrame) -> np.ndarray:
    """Cells ``geom`` overlaps with positive area (centre inside, or an edge crossing the cell)."""
    out = cells_inside(geom, frame)
    _supercover(_segments(geom), frame, out)
    return out


def _close_diagonals(wall: np.ndarray, frame: GridFrame, geoms: list[BaseGeometry], limit: int = 8) -> None:
    """Block one free cell of every 2 x 2 block whose only blocked cells are diagonal.

    The touched test already yields 4-connected walls; this closes what remains where two
    separate wall pieces meet corner to corner (sight rays and shooter moves must not slip
    between them). The cell nearer the wall geometry is the one blocked.
    """
    for _ in range(limit):
        a, b, cc, d = wall[:-1, :-1], wall[:-1, 1:], wall[1:, :-1], wall[1:, 1:]
        p1 = a & d & ~b & ~cc  # fill (i, j+1) or (i+1, j)
        p2 = b & cc & ~a & ~d  # fill (i, j) or (i+1, j+1)
        if not (p1.any() or p2.any()):
            return
        i1, j1 = np.nonzero(p1)
        i2, j2 = np.nonzero(p2)
        cand_a = np.concatenate([np.column_stack([i1, j1 + 1]), np.column_stack([i2, j2])])
        cand_b = np.concatenate([np.column_stack([i1 + 1, j1]), np.column_stack([i2 + 1, j2 + 1])])
        pa = _centres(cand_a, frame)
        pb = _centres(cand_b, frame)
        da = np.min([shapely.distance(g, shapely.points(pa)) for g in geoms], axis=0)
        db = np.min([shapely.distance(g, shapely.points(pb)) for g in geoms], axis=0)
        pick = np.where((da <= db)[:, None], cand_a, cand_b)
        wall[pick[:, 0], pick[:, 1]] = True


def _centres(rc: np.ndarray, frame: GridFrame) -> np.ndarray:
    x0, y0 = frame.origin
    return np.column_stack([x0 + (rc[:, 1] + 0.5) * frame.cell, y0 + (rc[:, 0] + 0.5) * frame.cell])


# ---------------------------------------------------------------------- openings
def _carve_rect(opening: Polygon, extra_depth: float) -> Polygon:
    """The opening rectangle (from ``opening_rectangle``) made ``extra_depth`` deeper each side.

    Its width along the wall stays the opening's clear width, so centre-in on it selects the
    cells within the opening, whatever the wall thickness relative to the cell.
    """
    p = np.asarray(opening.exterior.coords)[:4]  # corners 0, 1 on one face, 2, 3 on the other
    v = p[3] - p[0]
    v = v / (np.linalg.norm(v) or 1.0) * extra_depth
    return Polygon([p[0] - v, p[1] - v, p[2] + v, p[3] + v])


def check_blocked_exits(plan: FloorPlan, blocked_exits: Iterable[str]) -> tuple[str, ...]:
    """Normalise a set of exit ids to block (sorted, unique), refusing unknown ids and the entrance."""
    blocked = tuple(sorted(set(blocked_exits)))
    ids = [e.id for e in plan.exits]
    for b in blocked:
        if b not in ids:
            raise UnknownNameError(f"{plan.name!r} has no exit {b!r} to block{suggest(str(b), list(plan.exit_ids))}")
        if plan.exit(b).is_entrance:
            raise PlanError(f"the main entrance {b!r} cannot be blocked", path=plan.source, where="blocked_exits")
    return blocked


# ---------------------------------------------------------------------- rasterise
def rasterize(plan: FloorPlan, *, cell: float = CELL, blocked_exits: Iterable[str] = ()) -> Grid:
    """Draw ``plan`` onto square cells of ``cell`` metres.

    Args:
        plan: the floor plan.
        cell: cell edge length in metres.
        blocked_exits: ids of exits that are closed (they become exterior wall); the main
            entrance cannot be blocked.

    Returns:
        The :class:`Grid`. Obstacles that only start blocking the shooter later
        (``active_after > 0``, a door that locks) set neither ``blocks_shooter`` nor
        ``blocks_sight`` (the door is open until it locks); their cells carry the time in
        ``lock_time`` instead and the simulator combines the two. Those that block occupants
        from ``active_after > 0`` on (a security door that closes) likewise leave
        ``blocks_occupants`` unset and carry the time in ``occupant_lock_time``. A protected hiding place that
        such a lock touches protects from the lock on (``hiding_protect_time``).

    Raises:
        UnknownNameError: a blocked id is not an exit of the plan (with "did you mean").
        PlanError: the main entrance was asked to be blocked.
        ConfigError: ``cell`` is outside :data:`~asi_design.core.defaults.CELL_RANGE`.
    """
    cell = check_cell(cell)
    blocked = check_blocked_exits(plan, blocked_exits)
    frame = GridFrame.around(plan.outline, float(cell))
    shape = frame.shape
    c = frame.cell
    # Geometry beyond the outline draws nothing, and far beyond it (a stray obstacle at 1e20 m)
    # would overflow the cell arithmetic: everything below is clipped to the outline first.
    site = plan.outline.buffer(2 * c, join_style="mitre")

    # Exterior: everything that is not inner floor, plus every cell the band's edges cross.
    floor = cells_inside(plan.inner_floor, frame)
    ext = ~floor
    _supercover(_segments([plan.inner_floor, plan.outline]), frame, ext)
    interior = cells_touched(plan.interior_walls, frame) & ~ext
    wall = ext | interior
    if wall.any():
        before = wall.copy()
        _close_diagonals(
            wall,
            frame,
            [g for g in (plan.exterior_walls, plan.interior_walls) if not g.is_empty] or [plan.outline.boundary],
        )
        interior |= wall & ~before & floor
        ext |= wall & ~before & ~floor

    # Doors: reopen the cells of the removed wall slab within the clear width.
    solid = plan.interior_wall_solid
    door_id = np.full(shape, -1, dtype=np.int16)
    if plan.doors and not solid.is_empty:
        # All doors at once: the removed slabs are what the cuts took out of the solid walls.
        slabs = solid.difference(plan.interior_walls)
        if not slabs.is_empty:
            carves = [_carve_rect(o, c) for o in plan.door_openings]
            carve = shapely.union_all(carves).intersection(site)
            open_ = cells_touched(slabs, frame) & cells_inside(carve, frame) & ~cells_inside(plan.interior_walls, frame)
            interior &= ~open_
            # which door each reopened cell belongs to (the congestion model's openings; first wins)
            for k, rect in enumerate(carves):
                door_id[open_ & (door_id < 0) & cells_inside(rect.intersection(site), frame)] = k

    # Exits: carve open ones out of the exterior band; blocked ones stay wall.
    exit_id = np.full(shape, -1, dtype=np.int16)
    open_exits = [e for e in plan.exits if e.id not in blocked]
    band = plan.exterior_wall_solid
    shut = np.zeros(shape, bool)  # cells of blocked exits: wall here, but they say which regions are sealed
    k = 0
    for e in plan.exits:
        opening = plan.exit_opening(e)
        slab = opening.intersection(band)
        cells = ext & cells_touched(slab, frame) & cells_inside(_carve_rect(opening, c), frame) & (exit_id < 0) & ~shut
        if e.id in blocked:
            shut |= cells
        else:
            exit_id[cells] = k
            k += 1
    is_exit = exit_id >= 0

    # Obstacles: each of the three flags on its own; a later lock goes to lock_time.
    obs_shooter = np.zeros(shape, bool)
    obs_occ = np.zeros(shape, bool)
    obs_sight = np.zeros(shape, bool)
    lock_time = np.full(shape, np.inf, dtype=np.float32)
    occ_lock = np.full(shape, np.inf, dtype=np.float32)
    for o in plan.obstacles:
        if not (o.blocks_shooter or o.blocks_occupants or o.blocks_sight):
            continue
        cells = cells_touched(o.area.intersection(site), frame) & ~ext
        if o.blocks_shooter:
            if o.active_after > 0:
                lock_time[cells] = np.minimum(lock_time[cells], np.float32(o.active_after))
            else:
                obs_shooter |= cells
        if o.blocks_occupants:
            if o.active_after > 0:  # a door that closes: walkable until then (navigation phases)
                occ_lock[cells] = np.minimum(occ_lock[cells], np.float32(o.active_after))
            else:
                obs_occ |= cells
        if o.blocks_sight and not (o.active_after > 0 and o.blocks_shooter):
            obs_sight |= cells  # a door that locks blocks sight from lock_time, like the shooter

    wall_kind = np.full(shape, WALL_NONE, dtype=np.uint8)
    wall_kind[(obs_shooter | obs_sight | np.isfinite(lock_time)) & ~interior] = WALL_INTERIOR
    wall_kind[interior] = WALL_INTERIOR
    wall_kind[ext] = WALL_EXTERIOR
    blocks_shooter = ext | interior | obs_shooter
    blocks_sight = ext | interior | obs_sight
    blocks_occupants = (ext & ~is_exit) | interior | obs_occ
    occ_lock[blocks_occupants] = np.inf  # closing what is already closed changes nothing
    door_id[blocks_occupants] = -1

    hiding_id = np.full(shape, -1, dtype=np.int16)
    free = ~blocks_occupants & ~is_exit
    for k, h in enumerate(plan.hiding_places):
        area = h.area.intersection(site)
        cells = cells_inside(area, frame)
        if not (cells & free).any():  # smaller than a cell: take what it overlaps
            cells = cells_touched(area, frame)
        hiding_id[cells & free] = k

    flights = None
    if plan.flights:
        from asi_design.world.stairs import rasterize_flights

        corridors = [cells_inside(fl.corridor, frame) for fl in plan.flights]
        flights = rasterize_flights(plan, frame, ~blocks_occupants & ~is_exit, floor, corridors)
    sealed = (
        _sealed(~blocks_occupants | shut, is_exit | shut | (hiding_id >= 0), None if flights is None else flights.link)
        & ~shut
    )

    spawn = np.zeros(shape, bool)
    if plan.shooter_spawn is not None:
        spawn = cells_inside(plan.shooter_spawn.polygon.intersection(site), frame) & ~blocks_shooter

    return Grid(
        cell=c,
        origin=frame.origin,
        blocks_shooter=blocks_shooter,
        blocks_occupants=blocks_occupants,
        blocks_sight=blocks_sight,
        wall_kind=wall_kind,
        exit_id=exit_id,
        hiding_id=hiding_id,
        spawn=spawn,
        inside=floor,
        exit_names=tuple(e.id for e in open_exits),
        exit_is_entrance=tuple(e.is_entrance for e in open_exits),
        hiding_names=tuple(h.id for h in plan.hiding_places),
        hiding_capacity=tuple(-1 if h.capacity is None else int(h.capacity) for h in plan.hiding_places),
        hiding_protected=tuple(bool(h.protected) for h in plan.hiding_places),
        hiding_protect_time=_protect_times(plan),
        lock_time=lock_time,
        sealed=sealed,
        occupant_lock_time=occ_lock if np.isfinite(occ_lock).any() else None,
        door_id=door_id,
        door_names=tuple(d.id or f"door-{k + 1}" for k, d in enumerate(plan.doors)),
        door_width=tuple(float(d.width) for d in plan.doors),
        exit_width=tuple(float(e.width) for e in open_exits),
        blocked_exits=blocked,
        plan_name=plan.name,
        plan_fingerprint=plan.fingerprint(),
        meta={"occupant_count": int(plan.occupant_count)}
        | ({"level_occupants": tuple(lv.occupant_count for lv in plan.levels)} if plan.levels else {}),
        link=None if flights is None else flights.link,
        flight_id=None if flights is None else flights.flight_id,
        flight_end=None if flights is None else flights.flight_end,
        level_id=None if flights is None else flights.level_id,
        well=None if flights is None else _open_wells(plan, frame, flights.level_id),
        flight_names=tuple(f.id for f in plan.flights),
        flight_width=tuple(float(f.width) for f in plan.flights),
        level_names=tuple(lv.id for lv in plan.levels),
        level_elevation=tuple(float(lv.elevation) for lv in plan.levels),
        level_offset=tuple(float(lv.offset[0]) for lv in plan.levels),
    )


def _open_wells(plan: FloorPlan, frame: GridFrame, level_id: np.ndarray) -> np.ndarray | None:
    """Per cell, the open stair whose footprint holds it on one of the storeys it joins, else -1;
    ``None`` where no stair is open (``Grid.well``).

    Sight crosses between two storeys only there, and only between the footprint's copies on
    storeys next to each other (the simulator's occupant pass and sensor).
    """
    b = plan.building
    if b is None or not any(st.open for st in b.stairs):
        return None
    well = np.full(level_id.shape, -1, dtype=np.int16)
    offsets = {lv.id: lv.offset for lv in plan.levels}
    for k, st in enumerate(b.stairs):
        if st.open:
            for sid in st.storeys:
                dx, dy = offsets[sid]
                well[cells_inside(affinity.translate(st.footprint, dx, dy), frame) & (level_id >= 0)] = k
    return well


def _sealed(walkable: np.ndarray, goals: np.ndarray, link: np.ndarray | None = None) -> np.ndarray:
    """Walkable cells whose region holds no goal cell.

    Regions are 4-connected: occupants step diagonally only where both orthogonal neighbours are
    free (no corner cutting), so their 8-connected walk graph has exactly these components. A
    stair's links join the regions at their two cells (a storey reached by a stair is not sealed).
    """
    label, n = ndimage.label(walkable)
    if not n:
        return np.zeros(walkable.shape, bool)
    if link is not None and (link >= 0).any():
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        a = np.flatnonzero(link.ravel() >= 0)
        la, lb = label.ravel()[a], label.ravel()[link.ravel()[a]]
        keep = (la > 0) & (lb > 0)
        joined = coo_matrix((np.ones(int(keep.sum())), (la[keep], lb[keep])), shape=(n + 1, n + 1))
        _, comp = connected_components(joined, directed=False)
        label = np.where(label > 0, comp[label] + 1, 0)
        n = int(label.max())
    has_goal = np.zeros(n + 1, bool)
    has_goal[np.unique(label[goals & walkable])] = True
    has_goal[0] = True  # the background is not a region
    return ~has_goal[label]


_LOCK_REACH = 0.5  # m around a hiding place within which a timed lock counts as its door


def _protect_times(plan: FloorPlan) -> tuple[float, ...]:
    """Per hiding place, the time its sheltered occupants become safe: inf if not protected, the
    earliest lock on its outline if one locks it (a locked room is safe only once locked), else 0."""
    locks = [o for o in plan.obstacles if o.active_after > 0 and o.blocks_shooter]
    out = []
    for h in plan.hiding_places:
        if not h.protected:
            out.append(math.inf)
            continue
        near = h.area.buffer(_LOCK_REACH)
        times = [float(o.active_after) for o in locks if o.area.intersects(near)]
        out.append(min(times) if times else 0.0)
    return tuple(out)
