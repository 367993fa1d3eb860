"""``lockable_room``: a hiding place whose door is locked some seconds into the incident.

Lockdown guidance (run, hide, fight) sends people who cannot get out into rooms that lock.
This element turns a plan's hiding place into such a room: from ``delay`` seconds on, its
openings block the shooter and sight (a closed, solid door), while occupants inside stay put
and the hiding place is marked ``protected`` so people sheltering there cannot be harmed once
the door is locked. Until then the door is open: the shooter may walk in, sees through it, and
harms whoever sheltered there within reach. Occupants are never blocked: the room is theirs to
reach until it locks, and the simulator decides who made it in.

The lock covers every opening of the hiding place's outline: the doors of the plan within
reach of it and, where the outline is not walled, the outline itself, so a hiding place drawn
without walls becomes a closed room too.

    elements:
      - {kind: lockable_room, hiding_place: hide-1, delay: 10}
"""

from __future__ import annotations

import dataclasses

import shapely
from shapely.geometry import Point

from asi_design.core.errors import PlanError
from asi_design.elements.types import ElementResult, ElementType, Param
from asi_design.plan.floorplan import FloorPlan, Obstacle

from ._geometry import clip_to_floor

__all__ = ["LOCKABLE_ROOM"]

_DOOR_REACH = 0.5  # m beyond the wall thickness within which a door counts as the room's door


def _build(plan: FloorPlan, p: dict) -> ElementResult:
    hp = next(h for h in plan.hiding_places if h.id == p["hiding_place"])
    ring = hp.area.exterior
    ring_band = ring.buffer(p["thickness"] / 2.0, join_style="mitre")
    reach = max(plan.interior_thickness, p["thickness"]) + _DOOR_REACH
    doors = [d for d in plan.doors if ring.distance(Point(d.at)) <= reach]
    lock = shapely.union_all([ring_band] + [plan.door_opening(d) for d in doors])
    lock = lock.difference(shapely.union_all([plan.interior_walls, plan.exterior_walls]))
    area = clip_to_floor(plan, lock)
    if area.is_empty:
        raise PlanError(f"hiding place {hp.id!r} has no opening to lock", where="hiding_place")
    return ElementResult(
        obstacles=(
            Obstacle(
                area=area,
                blocks_shooter=True,
                blocks_occupants=False,
                blocks_sight=True,
                kind="lock",
                active_after=p["delay"],
            ),
        ),
        hiding_places=(dataclasses.replace(hp, protected=True),),
        notes=(f"lockable_room {hp.id}: locks {len(doors)} door(s) and the open outline after {p['delay']:g} s",),
    )


LOCKABLE_ROOM = ElementType(
    kind="lockable_room",
    description="hiding place whose openings lock after a delay: blocks shooter and sight, not occupants",
    doc=__doc__,
    build=_build,
    params=(
        Param(name="hiding_place", type="hiding_place", doc="id of the hiding place that becomes lockable"),
        Param(
            name="delay",
            type="float",
            default=10.0,
            min=0.0,
            max=3600.0,
            doc="seconds into the incident when the door is locked",
            unit="s",
        ),
        Param(
            name="thickness",
            type="float",
            default=0.3,
            min=0.05,
            max=2.0,
            doc="depth of the locked band along the outline (at least one grid cell)",
            unit="m",
        ),
    ),
    blocks_shooter=True,
    blocks_occupants=False,
    blocks_sight=True,
)
