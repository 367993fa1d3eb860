"""``wing_wall``: a short wall stub that breaks a line of sight.

The classic wing wall stands beside a door or at a corridor junction, so someone in the
corridor cannot see (or shoot) into the room or down the next corridor until they turn the
corner; occupants get a moment of cover on their way out. It blocks movement and sight for
everyone, exactly like a wall.

    elements:
      - {kind: wing_wall, at: [30, 20], length: 2.0, angle: 90}
"""

from __future__ import annotations

from asi_design.core.errors import PlanError
from asi_design.elements.types import ElementResult, ElementType, Param
from asi_design.plan.floorplan import FloorPlan, Obstacle

from ._geometry import clip_to_floor, fmt_point, require_inside, stub

__all__ = ["WING_WALL"]


def _build(plan: FloorPlan, p: dict) -> ElementResult:
    require_inside(plan, p["at"], "at")
    if p["length"] == 0:  # a sweep's "no wing wall" variant
        return ElementResult(notes=(f"wing_wall at {fmt_point(p['at'])}: length 0, nothing added",))
    area = clip_to_floor(plan, stub(p["at"], p["angle"], p["length"], p["thickness"], anchor=p["anchor"]))
    if area.is_empty:
        raise PlanError(f"the wing wall from {fmt_point(p['at'])} lies entirely in the exterior wall", where="at")
    return ElementResult(
        obstacles=(
            Obstacle(area=area, blocks_shooter=True, blocks_occupants=True, blocks_sight=True, kind="wing_wall"),
        ),
        notes=(f"wing_wall at {fmt_point(p['at'])}: {p['length']:g} m at {p['angle']:g} deg",),
    )


WING_WALL = ElementType(
    kind="wing_wall",
    description="short wall stub beside a door or corridor that breaks the shooter's line of sight",
    doc=__doc__,
    build=_build,
    params=(
        Param(name="at", type="point", doc="where the stub starts (or its centre, see anchor)", unit="m"),
        Param(
            name="length",
            type="float",
            default=1.5,
            min=0.0,
            max=20.0,
            doc="length of the stub; 0 adds nothing",
            unit="m",
        ),
        Param(
            name="angle",
            type="float",
            default=90.0,
            min=-360.0,
            max=360.0,
            doc="direction of the stub, counter-clockwise from +x",
            unit="deg",
        ),
        Param(name="thickness", type="float", default=0.15, min=0.05, max=1.0, doc="wall thickness", unit="m"),
        Param(
            name="anchor",
            type="str",
            default="start",
            choices=("start", "center"),
            doc="whether 'at' is the stub's start or its centre",
        ),
    ),
    blocks_shooter=True,
    blocks_occupants=True,
    blocks_sight=True,
)
