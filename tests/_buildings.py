"""Small multi-storey buildings for the tests, built in code (no file format involved).

``three_storeys``: three 30 m x 20 m storeys 3.5 m apart, each with a stair enclosure at either
end (a 4 m wide strip behind an interior wall, reached through a 1.5 m door); two stairs of the
given clear width join all three storeys in the enclosures. Only the ground floor has exits: the
main entrance in the middle of the south facade and each enclosure's door to the outside.
"""

from __future__ import annotations

from shapely.geometry import box

from asi_design.plan.building import Building, Stair, Storey
from asi_design.plan.floorplan import Door, Exit, FloorPlan, Spawn, Wall

__all__ = ["storey_plan", "three_storeys"]


def storey_plan(k: int, *, occupants: int = 100, ground: bool = True) -> FloorPlan:
    """Storey ``k``: the open floor between two stair enclosures; exits only when ``ground``."""
    walls = (
        Wall(path=((4.0, 0.0), (4.0, 20.0)), thickness=0.15),
        Wall(path=((26.0, 0.0), (26.0, 20.0)), thickness=0.15),
    )
    doors = (Door(at=(4.0, 10.0), width=1.5, id=f"d{k}w"), Door(at=(26.0, 10.0), width=1.5, id=f"d{k}e"))
    exits: tuple[Exit, ...] = ()
    if ground:
        exits = (
            Exit(id="main", at=(15.0, 0.0), width=2.0, role="main_entrance"),
            Exit(id="west-door", at=(0.0, 3.0), width=1.8),
            Exit(id="east-door", at=(30.0, 3.0), width=1.8),
        )
    return FloorPlan(
        name=f"storey {k}",
        outline=box(0, 0, 30, 20),
        walls=walls,
        doors=doors,
        exits=exits,
        occupant_count=occupants,
        shooter_spawn=Spawn(center=(15.0, 2.5), size=(4.0, 4.0)) if ground else None,
    )


def three_storeys(*, width: float = 1.8, occupants: int = 100, storeys: int = 3) -> Building:
    """The test building: ``storeys`` storeys of ``occupants`` each, two stairs ``width`` m wide."""
    ids = tuple(str(k) for k in range(storeys))
    return Building(
        name=f"{storeys} storeys",
        storeys=tuple(
            Storey(id=i, plan=storey_plan(k, occupants=occupants, ground=k == 0), elevation=3.5 * k)
            for k, i in enumerate(ids)
        ),
        stairs=(
            Stair(id="west", storeys=ids, footprint=box(0.3, 6, 3.9, 14), width=width),
            Stair(id="east", storeys=ids, footprint=box(26.1, 6, 29.7, 14), width=width),
        ),
    )
