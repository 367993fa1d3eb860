"""A plan's key facts as JSON-ready data: what ``asi-design validate`` prints about a plan.

A plan composed from a building (``plan.levels``) also has ``storeys`` (each one's elevation,
floor area, occupants and exits) and ``stairs``; its ``area_m2``, ``perimeter_m`` and
``courtyards`` are its storeys' together, not the composed sheet's (whose outline also holds
the stair flights laid out beside them). A one-storey plan's summary has neither key.
"""

from __future__ import annotations

from typing import Any

from asi_design.plan.checks import ibc_occupant_limit
from asi_design.plan.floorplan import FloorPlan

__all__ = ["summary"]


def summary(plan: FloorPlan) -> dict[str, Any]:
    """The plan's key facts as JSON-ready data (what ``asi-design validate`` prints)."""
    entrance = plan.entrance
    building = plan.building if plan.levels else None
    outlines = [plan.outline] if building is None else [s.plan.outline for s in building.storeys]
    info = {
        "name": plan.name,
        "source": plan.source,
        "area_m2": round(plan.area, 3),
        "perimeter_m": round(float(sum(o.length for o in outlines)), 3),
        "courtyards": sum(len(o.interiors) for o in outlines),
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
    if building is not None:
        info["storeys"] = [
            {
                "id": s.id,
                "name": s.label,
                "elevation_m": round(float(s.elevation), 3),
                "area_m2": round(float(s.plan.area), 3),
                "occupants": s.plan.occupant_count,
                "exits": [e.id for e in s.plan.exits],
                "hiding_places": len(s.plan.hiding_places),
                "shooter_spawn": s.plan.shooter_spawn is not None,
            }
            for s in sorted(building.storeys, key=lambda s: (s.elevation, s.id))
        ]
        info["stairs"] = [
            {
                "id": st.id,
                "kind": st.kind,
                "storeys": list(st.storeys),
                "width_m": round(float(st.width), 3),
                "flights": [
                    {"id": f.id, "length_m": round(f.length, 3), "rise_m": round(f.rise, 3)}
                    for f in plan.flights
                    if f.stair == st.id
                ],
            }
            for st in building.stairs
        ]
    return info
