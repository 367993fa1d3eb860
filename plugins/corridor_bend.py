"""``corridor_bend``: a chicane that breaks a corridor's long sight line.

A straight corridor gives a shooter a long, clear line of fire. Two wall stubs from opposite
sides, offset along the corridor (``style: chicane``), or two smooth bulges approximating a
curved corridor with a polyline (``style: curve``), make the corridor bend: it stays passable
(at least 0.6 m is left beside every stub) but no longer straight.

The element is placed on a corridor the plan already has: ``at`` is a point on its centre line,
``angle`` its direction and ``width`` its clear width between the walls.

    elements:
      - {kind: corridor_bend, at: [30, 20], width: 2.0, angle: 0, depth: 1.2}
"""

from __future__ import annotations

import math

import shapely
from shapely.geometry import Polygon

from asi_design.core.errors import PlanError
from asi_design.elements.types import ElementResult, ElementType, Param
from asi_design.plan.floorplan import FloorPlan, Obstacle

from ._geometry import clip_to_floor, fmt_point, local_to_world, require_inside

__all__ = ["CORRIDOR_BEND"]

_MIN_PASSAGE = 0.6  # m: one person walking sideways
_INTO_WALL = 0.1  # m: the stubs start inside the corridor walls so no gap is left at their root


def _side(p: dict, sign: float, u_centre: float) -> Polygon:
    """The stub (or bulge) on side ``sign`` (+1 left, -1 right) centred at ``u_centre`` along."""
    root = sign * (p["width"] / 2.0 + _INTO_WALL)
    tip = sign * (p["width"] / 2.0 - p["depth"])
    if p["style"] == "chicane":
        h = p["thickness"] / 2.0
        local = [(u_centre - h, root), (u_centre + h, root), (u_centre + h, tip), (u_centre - h, tip)]
    else:
        half = p["spacing"] / 2.0
        n = p["segments"]
        arc = [
            (
                u_centre - half + 2 * half * k / n,
                sign * (p["width"] / 2.0) - sign * p["depth"] * math.sin(math.pi * k / n),
            )
            for k in range(n + 1)
        ]
        local = [(u_centre - half, root)] + arc + [(u_centre + half, root)]
    return Polygon(local_to_world(p["at"], p["angle"], local))


def _build(plan: FloorPlan, p: dict) -> ElementResult:
    require_inside(plan, p["at"], "at")
    if p["depth"] > p["width"] - _MIN_PASSAGE:
        raise PlanError(
            f"must leave {_MIN_PASSAGE:g} m of the {p['width']:g} m corridor free "
            f"(<= {p['width'] - _MIN_PASSAGE:g}, got {p['depth']:g})",
            where="depth",
        )
    s = p["spacing"] / 2.0
    area = clip_to_floor(plan, shapely.union_all([_side(p, +1.0, -s), _side(p, -1.0, +s)]))
    if area.is_empty:
        raise PlanError(f"the bend at {fmt_point(p['at'])} lies entirely in the exterior wall", where="at")
    return ElementResult(
        obstacles=(
            Obstacle(area=area, blocks_shooter=True, blocks_occupants=True, blocks_sight=True, kind="corridor_bend"),
        ),
        notes=(f"corridor_bend ({p['style']}) at {fmt_point(p['at'])}: depth {p['depth']:g} m in {p['width']:g} m",),
    )


CORRIDOR_BEND = ElementType(
    kind="corridor_bend",
    description="chicane or curve in a corridor (two offset stubs or bulges) that breaks its sight line",
    doc=__doc__,
    build=_build,
    params=(
        Param(name="at", type="point", doc="a point on the corridor's centre line", unit="m"),
        Param(name="width", type="float", default=2.0, min=1.0, max=10.0, doc="clear width of the corridor", unit="m"),
        Param(
            name="angle",
            type="float",
            default=0.0,
            min=-360.0,
            max=360.0,
            doc="direction of the corridor, counter-clockwise from +x",
            unit="deg",
        ),
        Param(
            name="depth",
            type="float",
            default=1.2,
            min=0.1,
            max=9.4,
            doc="how far each stub reaches into the corridor (leaves >= 0.6 m)",
            unit="m",
        ),
        Param(
            name="spacing",
            type="float",
            default=1.5,
            min=0.3,
            max=20.0,
            doc="distance along the corridor between the two stubs (chord of a bulge)",
            unit="m",
        ),
        Param(
            name="thickness", type="float", default=0.15, min=0.05, max=1.0, doc="stub thickness (chicane)", unit="m"
        ),
        Param(
            name="style",
            type="str",
            default="chicane",
            choices=("chicane", "curve"),
            doc="two straight stubs, or two bulges approximating a curved corridor",
        ),
        Param(name="segments", type="int", default=8, min=2, max=64, doc="polyline segments per bulge (curve)"),
    ),
    blocks_shooter=True,
    blocks_occupants=True,
    blocks_sight=True,
)
