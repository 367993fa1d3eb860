"""``build_world``: a plan's :class:`Grid` and :class:`NavFields`, cached per configuration.

A study rasterises the same plan with many sets of blocked exits, and many runs reuse each;
an in-memory LRU keyed by the plan's fingerprint, the blocked set and the cell size means every
configuration is rasterised and solved once per process. Cached arrays are read-only, so a
caller cannot corrupt what the next caller gets.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from collections.abc import Iterable

import numpy as np
from scipy.sparse.csgraph import dijkstra

from asi_design.core.defaults import CELL
from asi_design.elements.apply import apply_elements
from asi_design.plan.floorplan import FloorPlan
from asi_design.world.building import with_building
from asi_design.world.grid import Grid, NavFields
from asi_design.world.navigation import cell_index, compute_fields, walk_csr
from asi_design.world.raster import check_blocked_exits, rasterize

__all__ = ["CACHE_SIZE", "build_world", "cached_grid", "clear_world_cache", "walking_distance", "world_cache_info"]

CACHE_SIZE = 32  # an exits study holds ~22 configurations of one plan
_cache: OrderedDict[tuple, tuple[Grid, NavFields]] = OrderedDict()
_lock = threading.Lock()
_stats = {"hits": 0, "misses": 0}


def _key(plan: FloorPlan, cell: float, blocked: tuple[str, ...]) -> tuple:
    # The fingerprint leaves out a few things the grid depends on (name, lock times, protection).
    extras = (
        plan.name,
        tuple(float(o.active_after) for o in plan.obstacles),
        tuple(bool(h.protected) for h in plan.hiding_places),
    )
    return (plan.fingerprint(), extras, blocked, round(float(cell), 9))


def _freeze(obj) -> None:
    for v in vars(obj).values() if hasattr(obj, "__dict__") else ():
        if isinstance(v, np.ndarray):
            v.flags.writeable = False


def build_world(plan: FloorPlan, *, cell: float = CELL, blocked_exits: Iterable[str] = ()) -> tuple[Grid, NavFields]:
    """Rasterise ``plan`` and solve its navigation fields, or return the cached pair.

    The fields carry the building graph's cell labels and routes
    (:func:`~asi_design.world.building.with_building`), which the simulator's occupants reason over.

    Raises the same errors as :func:`asi_design.world.raster.rasterize` (unknown or entrance exit ids).
    """
    plan = apply_elements(plan)  # design elements become geometry first; a no-op once applied
    blocked = check_blocked_exits(plan, blocked_exits)
    key = _key(plan, cell, blocked)
    with _lock:
        hit = _cache.get(key)
        if hit is not None:
            _cache.move_to_end(key)
            _stats["hits"] += 1
            return hit
        _stats["misses"] += 1
    grid = rasterize(plan, cell=cell, blocked_exits=blocked)
    nav = with_building(grid, compute_fields(grid))
    _freeze(grid)
    _freeze(nav)
    pair = (grid, nav)
    with _lock:
        pair = _cache.setdefault(key, pair)  # another thread may have built it meanwhile
        _cache.move_to_end(key)
        while len(_cache) > CACHE_SIZE:
            _cache.popitem(last=False)
    return pair


def cached_grid(plan: FloorPlan, *, cell: float = CELL) -> Grid | None:
    """The grid of ``plan`` with no exit blocked, if :func:`build_world` already made it."""
    key = _key(plan, cell, ())
    with _lock:
        hit = _cache.get(key)
    return None if hit is None else hit[0]


def clear_world_cache() -> None:
    with _lock:
        _cache.clear()
        _stats.update(hits=0, misses=0)


def world_cache_info() -> dict[str, int]:
    with _lock:
        return {"hits": _stats["hits"], "misses": _stats["misses"], "size": len(_cache), "maxsize": CACHE_SIZE}


def walking_distance(world, a_xy, b_xy, *, cell: float = CELL, blocked_exits=()) -> float:
    """Walking distance in metres between two world points on the grid of ``world``.

    Args:
        world: a :class:`~asi_design.plan.floorplan.FloorPlan` (rasterised through the world cache
            at ``cell`` with ``blocked_exits``) or a :class:`Grid`.
        a_xy, b_xy: world points; ``inf`` if either is off the walkable floor or they are not
            connected.
    """
    if isinstance(world, Grid):
        grid = world
    else:
        grid, _ = build_world(world, cell=cell, blocked_exits=blocked_exits)
    wg = walk_csr(grid)
    a, b = cell_index(grid, a_xy), cell_index(grid, b_xy)
    if a < 0 or b < 0 or wg.cell_node[a] < 0 or wg.cell_node[b] < 0:
        return math.inf
    d = dijkstra(wg.matrix, directed=True, indices=int(wg.cell_node[a]))
    return float(d[wg.cell_node[b]])
