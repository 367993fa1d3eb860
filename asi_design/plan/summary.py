"""A plan's key facts as JSON-ready data: what ``asi-design validate`` prints about a plan.

A plan composed from a building (``plan.levels``) also has ``storeys`` (each one's elevation,
floor area, occupants and exits) and ``stairs``; its ``area_m2``, ``perimeter_m`` and
``courtyards`` are its storeys' together, not the composed sheet's (whose outline also holds
the stair flights laid out beside them). A one-storey plan's summary has neither key.

A plan read from IFC also has ``spaces`` (per storey in a building): how many ``IfcSpace``
footprints the reader cut, their total area beside the storey's floor, and what the model
itself records for them, so a room read at a fraction of its size shows at a glance. The reader
leaves them in the plan's provenance as a :class:`SpaceTotals` note.
"""

from __future__ import annotations

from typing import Any

from asi_design.plan.checks import ibc_occupant_limit
from asi_design.plan.floorplan import FloorPlan

__all__ = ["SpaceTotals", "summary"]


class SpaceTotals(str):
    """A provenance note that carries its numbers: a storey's ``IfcSpace`` footprints at the cut.

    It is the note's text (a ``str``, as every provenance note), with the figures that
    :func:`summary` puts beside the storey's floor area.

    >>> t = SpaceTotals(spaces=2, footprint_m2=40.0, recorded_spaces=1, recorded_m2=30.0, recorded_footprint_m2=25.0)
    >>> str(t)
    'IfcSpace footprints: 2 spaces, 40.0 m2 at the cut; the model records 30.0 m2 for the 1 with an area (their footprints 25.0 m2)'
    """

    spaces: int
    footprint_m2: float
    recorded_spaces: int
    recorded_m2: float
    recorded_footprint_m2: float

    def __new__(
        cls,
        *,
        spaces: int,
        footprint_m2: float,
        recorded_spaces: int = 0,
        recorded_m2: float = 0.0,
        recorded_footprint_m2: float = 0.0,
    ) -> SpaceTotals:
        text = f"IfcSpace footprints: {spaces} spaces, {footprint_m2:.1f} m2 at the cut"
        if recorded_spaces:
            text += (
                f"; the model records {recorded_m2:.1f} m2 for the {recorded_spaces} with an area"
                f" (their footprints {recorded_footprint_m2:.1f} m2)"
            )
        obj = super().__new__(cls, text)
        obj.spaces, obj.footprint_m2 = int(spaces), float(footprint_m2)
        obj.recorded_spaces, obj.recorded_m2 = int(recorded_spaces), float(recorded_m2)
        obj.recorded_footprint_m2 = float(recorded_footprint_m2)
        return obj

    def to_dict(self, floor_m2: float) -> dict[str, Any]:
        """JSON-ready, beside ``floor_m2``, the storey's floor area."""
        return {
            "count": self.spaces,
            "footprint_m2": round(self.footprint_m2, 3),
            "floor_m2": round(float(floor_m2), 3),
            "recorded_count": self.recorded_spaces,
            "recorded_m2": round(self.recorded_m2, 3) if self.recorded_spaces else None,
            "recorded_footprint_m2": round(self.recorded_footprint_m2, 3) if self.recorded_spaces else None,
        }


def _spaces(plan: FloorPlan) -> dict[str, Any] | None:
    totals = next((n for n in plan.provenance if isinstance(n, SpaceTotals)), None)
    return None if totals is None else totals.to_dict(plan.area)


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
    if building is None and (spaces := _spaces(plan)) is not None:
        info["spaces"] = spaces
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
                **({"spaces": sp} if (sp := _spaces(s.plan)) is not None else {}),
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
