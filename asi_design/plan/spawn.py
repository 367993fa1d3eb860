"""The default shooter spawn: the 4 x 4 m square just inside the main entrance.

The reference study starts the shooter in a 4 m x 4 m square at the entrance. A plan that names
no ``shooter_spawn`` (most hand-written YAML, every IFC model, USD from other tools) gets that
square, on whichever wall the entrance lies, found in this order:

1. the :data:`~asi_design.core.defaults.SPAWN_SIZE` square against the inner face of the
   exterior wall, centred on the entrance, clipped to the walkable floor of the room the
   entrance opens into (interior walls count as closed at their doors, so the square never
   reaches through a door into the next room): when that part is a rectangle (the square fits,
   or a corner, a corridor or a column cuts it straight) the rectangle is the spawn;
2. else (a jog or an obstacle cuts it crooked) the largest rectangle, sides from 4 m down to
   0.5 m in 0.25 m steps, against the wall just inside the entrance on the floor of that room,
   slid along the wall if need be;
3. else a 0.5 x 0.5 m square at the walkable point nearest the door, with a warning (``F122``).

Loaders call :func:`with_default_spawn` when their file has no spawn; what it leaves in the
plan's provenance says which square was used: a plain note, or an ``F121`` warning for files
that usually carry a spawn (foreign USD), which ``validate`` lists.
"""

from __future__ import annotations

import math

import shapely
import shapely.ops
from shapely.errors import GEOSException
from shapely.geometry import Point, Polygon

from asi_design.core.defaults import SPAWN_SIZE
from asi_design.core.diagnostics import Issue, issue
from asi_design.plan.floorplan import Exit, FloorPlan, Spawn
from asi_design.plan.geometry import local_direction

__all__ = ["default_spawn", "with_default_spawn"]

_STEP = 0.25  # m: the fallback search's step in size and in sliding
_GAP = 0.05  # m between the wall's inner face and the square, so the square is not in the wall
_MIN_SIDE = 0.5  # m: a clipped rectangle narrower than this is no spawn area
_FALLBACK = 0.5  # m: side of the last-resort square
_WHERE = "shooter_spawn"  # the key path of every note here


def _r(v: float) -> float:
    return round(float(v), 4) + 0.0


def _inward(plan: FloorPlan, e: Exit) -> tuple[tuple[float, float], tuple[float, float]]:
    """Unit vectors along the wall at the entrance and into the building."""
    p = Point(e.at)
    ux, uy = local_direction(plan.outline.boundary, p)
    nx, ny = -uy, ux
    probe = plan.exterior_thickness + 0.1
    inside = plan.inner_floor
    if inside.distance(Point(e.at[0] - nx * probe, e.at[1] - ny * probe)) < inside.distance(
        Point(e.at[0] + nx * probe, e.at[1] + ny * probe)
    ):
        nx, ny = -nx, -ny
    return (ux, uy), (nx, ny)


def _rect(e: Exit, t: float, n, u, along: float, deep: float, slide: float) -> Polygon:
    """An axis-aligned rectangle ``along`` m wide on the wall's side and ``deep`` m into the room.

    For a slanted wall the sides go to the nearer axes.
    """
    if abs(n[0]) >= abs(n[1]):  # the wall runs north-south: along = y, deep = x
        w, h = deep, along
    else:
        w, h = along, deep
    reach = t + _GAP + (w / 2 * abs(n[0]) + h / 2 * abs(n[1]))
    cx = e.at[0] + n[0] * reach + u[0] * slide
    cy = e.at[1] + n[1] * reach + u[1] * slide
    return shapely.box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)


def _as_spawn(g) -> Spawn:
    x0, y0, x1, y1 = g.bounds
    return Spawn(center=(_r((x0 + x1) / 2), _r((y0 + y1) / 2)), size=(_r(x1 - x0), _r(y1 - y0)))


def _rooms(plan: FloorPlan):
    """Walkable floor with interior walls closed at their doors: each room its own part."""
    blocked = [plan.interior_wall_solid] + [o.area for o in plan.obstacles if o.blocks_occupants]
    return plan.inner_floor.difference(shapely.union_all(blocked))


def default_spawn(plan: FloorPlan) -> tuple[Spawn, str | Issue] | None:
    """The default spawn of ``plan`` and a note saying how it was placed; ``None`` without an entrance.

    The note is a string (``"shooter_spawn: not in the file; 4 x 4 m just inside ..."``), or an
    ``F122`` warning when only the last-resort square was found.
    """
    e = plan.entrance
    if e is None or plan.inner_floor.is_empty:
        return None
    u, n = _inward(plan, e)
    t = plan.exterior_thickness
    walk = _rooms(plan)
    door = Point(e.at[0] + n[0] * (t + 0.3), e.at[1] + n[1] * (t + 0.3))
    where = f"just inside the main entrance {e.id!r}"

    full = _rect(e, t, n, u, SPAWN_SIZE, SPAWN_SIZE, 0.0)
    parts = [
        g
        for g in getattr(full.intersection(walk), "geoms", [full.intersection(walk)])
        if g.geom_type == "Polygon" and not g.is_empty
    ]
    if parts:
        part = min(parts, key=lambda g: g.distance(door))
        env = part.envelope
        x0, y0, x1, y1 = env.bounds
        if part.distance(door) < 0.5 and part.area >= 0.98 * env.area and min(x1 - x0, y1 - y0) >= _MIN_SIDE:
            spawn = _as_spawn(env)
            w, h = spawn.size
            how = (
                f"{SPAWN_SIZE:g} x {SPAWN_SIZE:g} m"
                if part.area >= full.area - 1e-6
                else f"{SPAWN_SIZE:g} x {SPAWN_SIZE:g} m clipped to the walkable floor: {w:g} x {h:g} m"
            )
            return (
                spawn,
                f"shooter_spawn: not in the file; {how} {where}, centre ({spawn.center[0]:g}, {spawn.center[1]:g})",
            )

    free = walk.buffer(1e-6)
    shapely.prepare(free)
    steps = [SPAWN_SIZE - _STEP * k for k in range(int((SPAWN_SIZE - _MIN_SIDE) / _STEP) + 1)]
    sizes = sorted(((w, d) for w in steps for d in steps), key=lambda wd: (-wd[0] * wd[1], -min(wd)))
    for w, d in sizes:
        slides = [0.0] + [sgn * _STEP * j for j in range(1, int(w / 2 / _STEP) + 1) for sgn in (1, -1)]
        for slide in slides:
            rect = _rect(e, t, n, u, w, d, slide)
            if free.contains(rect):
                spawn = _as_spawn(rect)
                sw, sh = spawn.size
                return spawn, (
                    f"shooter_spawn: not in the file; {sw:g} x {sh:g} m (the largest rectangle of the "
                    f"{SPAWN_SIZE:g} m square on the floor) {where}, centre ({spawn.center[0]:g}, "
                    f"{spawn.center[1]:g})"
                )
    target = door if walk.contains(door) else shapely.ops.nearest_points(walk, Point(e.at))[0]
    h = _FALLBACK / 2
    spawn = _as_spawn(shapely.box(target.x - h, target.y - h, target.x + h, target.y + h))
    return spawn, issue(
        "F122",
        _WHERE,
        f"not in the file and no square fits {where}; "
        f"{_FALLBACK:g} x {_FALLBACK:g} m at ({spawn.center[0]:g}, {spawn.center[1]:g})",
    )


def with_default_spawn(plan: FloorPlan, *, warn: bool = False) -> FloorPlan:
    """``plan`` with the default spawn when it has none (and a provenance note); as is otherwise.

    Args:
        warn: make the note an ``F121`` warning (``validate`` lists it): for files that usually
            carry a spawn, such as USD from another tool.

    A plan whose geometry is too broken to place a square (it fails its checks anyway) is
    returned unchanged, so the checks report the real problem.
    """
    if plan.shooter_spawn is not None:
        return plan
    try:
        found = default_spawn(plan)
    except (GEOSException, ValueError, ZeroDivisionError):
        return plan
    if found is None or not all(math.isfinite(v) for v in (*found[0].center, *found[0].size)):
        return plan
    spawn, note = found
    if warn and not isinstance(note, Issue):
        note = issue("F121", _WHERE, note.removeprefix(f"{_WHERE}: "))
    return plan.replace(shooter_spawn=spawn, provenance=plan.provenance + (note,))
