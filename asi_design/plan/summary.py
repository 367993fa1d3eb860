"""A plan's key facts as JSON-ready data: what ``asi-design validate`` prints about a plan."""

from __future__ import annotations

from typing import Any

from asi_design.plan.checks import ibc_occupant_limit
from asi_design.plan.floorplan import FloorPlan

__all__ = ["summary"]


def summary(plan: FloorPlan) -> dict[str, Any]:
    """The plan's key facts as JSON-ready data (what ``asi-design validate`` prints)."""
    entrance = plan.entrance
    return {
        "name": plan.name,
        "source": plan.source,
        "area_m2": round(plan.area, 3),
        "perimeter_m": round(float(plan.outline.length), 3),
        "courtyards": len(plan.outline.interiors),
        "wall_thickness": {"exterior": plan.exterior_thickness, "interior": plan.interior_thickness},
        "walls": len(plan.walls),
        "doors": len(plan.doors),
        "entrance": None if entrance is None else entrance.id,
        "exits": [
            {"id": e.id, "width_m": round(e.width, 3), "entrance": e.is_entrance, "at": list(e.at)} for e in plan.exits
        ],
        "hiding_places": [
            {"id": h.id, "area_m2": round(float(h.area.area), 3), "capacity": h.capacity, "protected": h.protected}
            for h in plan.hiding_places
        ],
        "obstacles": len(plan.obstacles),
        "elements": [el.kind for el in plan.elements],
        "occupants": plan.occupant_count,
        "ibc_occupant_limit": ibc_occupant_limit(plan),
        "shooter_spawn": None
        if plan.shooter_spawn is None
        else {"center": list(plan.shooter_spawn.center), "size": list(plan.shooter_spawn.size)},
        "fingerprint": plan.fingerprint(),
    }
