"""``build_world``: a plan's :class:`Grid` and :class:`NavFields`, cached per configuration.

A study rasterises the same plan with many sets of blocked exits, and many runs reuse each;
an in-memory LRU keyed by the plan's fingerprint, the blocked set and the cell size means every
configuration is rasterised and solved once per process. Cached arrays are read-only, so a
caller cannot corrupt what the next caller gets.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Iterable

import numpy as np

from asi_design.floorplan import FloorPlan
from asi_design.grid import Grid, NavFields
from asi_design.navigation import compute_fields
from asi_design.raster import check_blocked_exits, rasterize

__all__ = ["build_world", "clear_world_cache", "world_cache_info", "reachability_issues", "CACHE_SIZE", "SEALED_ERROR_M2"]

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


def build_world(plan: FloorPlan, *, cell: float = 0.25, blocked_exits: Iterable[str] = ()) -> tuple[Grid, NavFields]:
    """Rasterise ``plan`` and solve its navigation fields, or return the cached pair.

    Raises the same errors as :func:`asi_design.raster.rasterize` (unknown or entrance exit ids).
    """
    from asi_design.elements import apply_elements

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
    nav = compute_fields(grid)
    _freeze(grid)
    _freeze(nav)
    pair = (grid, nav)
    with _lock:
        pair = _cache.setdefault(key, pair)  # another thread may have built it meanwhile
        _cache.move_to_end(key)
        while len(_cache) > CACHE_SIZE:
            _cache.popitem(last=False)
    return pair


def clear_world_cache() -> None:
    with _lock:
        _cache.clear()
        _stats.update(hits=0, misses=0)


def world_cache_info() -> dict[str, int]:
    with _lock:
        return {"hits": _stats["hits"], "misses": _stats["misses"], "size": len(_cache), "maxsize": CACHE_SIZE}


# ---------------------------------------------------------------------- validation
SEALED_ERROR_M2 = 1.0  # smaller sealed pockets (between furniture, say) are warnings


def reachability_issues(plan: FloorPlan, *, cell: float = 0.25) -> list:
    """Unreachable exits and hiding places and sealed rooms, as ``validate.Issue`` with coordinates.

    Registered with :func:`asi_design.validate.register_checker`, so ``asi-design validate``
    reports them. "Unreachable" means from the floor where the shooter spawns (where occupants
    mingle with the shooter); a sealed region is walkable floor from which no exit, entrance
    or hiding place can be reached (a room without a door). Pockets under
    :data:`SEALED_ERROR_M2` are warnings: they are usually furniture, not rooms. Needs only the
    raster and connected components, not the distance fields (a cached world is reused).
    """
    from asi_design.navigation import reachability
    from asi_design.validate import Issue

    key = _key(plan, cell, ())
    with _lock:
        hit = _cache.get(key)
    grid = hit[0] if hit is not None else rasterize(plan, cell=cell)
    reach = reachability(grid)
    issues: list = []
    exits = {e.id: (i, e) for i, e in enumerate(plan.exits)}
    hides = {h.id: (i, h) for i, h in enumerate(plan.hiding_places)}
    for name in reach.unreachable_goals:
        if name in exits:
            i, e = exits[name]
            what = "main entrance" if e.is_entrance else "exit"
            if name in reach.separate_goals and not e.is_entrance:
                issues.append(Issue(level="warning", where=f"exits[{i}]", at=e.at,
                                    message=f"{what} {name!r} at ({e.at[0]:g}, {e.at[1]:g}) serves a part of the building "
                                            "with no way to where the shooter starts (a separate unit?)"))
                continue
            issues.append(Issue(level="error", where=f"exits[{i}]", at=e.at,
                                message=f"{what} {name!r} at ({e.at[0]:g}, {e.at[1]:g}) cannot be reached from the "
                                        "floor where the shooter starts (walled in, or its opening is blocked)"))
        elif name in hides:
            i, h = hides[name]
            p = h.area.representative_point()
            issues.append(Issue(level="error", where=f"hiding_places[{i}]", at=(p.x, p.y),
                                message=f"hiding place {name!r} near ({p.x:.2f}, {p.y:.2f}) cannot be reached from the "
                                        "floor where the shooter starts (no door into it?)"))
    for (x, y), n in zip(reach.sealed_regions, reach.sealed_sizes):
        area = n * grid.cell**2
        level = "error" if area >= SEALED_ERROR_M2 else "warning"
        issues.append(Issue(level=level, where="walls", at=(x, y),
                            message=f"sealed region of {area:.1f} m2 around ({x:.2f}, {y:.2f}) reaches no exit, "
                                    "entrance or hiding place (a room without a door?)"))
    return issues
