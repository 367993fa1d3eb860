"""Procedural buildings of several storeys: offices and schools with stairs, for training and benchmarks.

A building here is a generated floor (:func:`asi_design.world.generate.generate_plan`) stacked
two to four times: the ground floor keeps its exits, main entrance and shooter spawn; the upper
floors are the same walls, doors, hiding places and desks with no way out but the stairs. One or
two of the floor's rooms become stair enclosures (rooms of 10-60 m2 that hold no hiding place
and are not the lobby, the two farthest apart when there are two): the stair's footprint is the
room less 0.3 m, so people reach it through the room's door, as through a stair enclosure's.
Schools are the same with the room sizes, corridors and densities of a school
(:data:`SCHOOL_FLOOR`). Every building passes :func:`asi_design.plan.checks.check_plan` (the
generator tries the next floor until one does) and stays within ``max_area`` in all.

>>> plan = generate_building(3)
>>> 2 <= plan.storeys <= 4 and 1 <= len({f.stair for f in plan.flights}) <= 2
True
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import MultiPoint, Polygon

from asi_design.core.errors import AsiDesignError
from asi_design.plan.building import Building, Stair, Storey, compose
from asi_design.plan.checks import check_plan
from asi_design.plan.floorplan import FloorPlan
from asi_design.world.building import named_rooms
from asi_design.world.generate import GeneratorConfig, generate_plan
from asi_design.world.raster import rasterize

__all__ = ["SCHOOL_FLOOR", "BuildingConfig", "generate_building", "generate_buildings"]

SCHOOL_FLOOR = GeneratorConfig(
    shapes=("rect", "L", "T", "U"),
    bar_length=(40.0, 90.0),
    room_depth=(7.0, 9.0),
    corridor_width=(2.4, 3.6),
    room_width=(7.0, 10.0),
    exits=(2, 6),
    hiding_places=(2, 5),
    occupants=(60, 250),
    m2_per_occupant=(6.0, 12.0),
)
"""A school's floor: classrooms of about 50-90 m2 off wide corridors, denser than an office."""


@dataclass(frozen=True, kw_only=True)
class BuildingConfig:
    """Ranges the building generator samples from.

    Attributes:
        kind: ``office`` (the office generator's floor) or ``school`` (:data:`SCHOOL_FLOOR`).
        storeys, stairs: inclusive ranges of how many.
        storey_height: metres from floor to floor.
        stair_width: clear width of each stair (m).
        max_area: the most floor area in all (m2): fewer storeys when the floor is large.
    """

    kind: str = "office"
    storeys: tuple[int, int] = (2, 4)
    stairs: tuple[int, int] = (1, 2)
    storey_height: tuple[float, float] = (3.3, 4.2)
    stair_width: tuple[float, float] = (1.1, 1.8)
    max_area: float = 10_000.0
    max_tries: int = 20


def generate_building(seed: int, *, config: BuildingConfig = BuildingConfig()) -> FloorPlan:
    """One valid composed building; the same seed always gives the same building."""
    if config.kind not in ("office", "school"):
        raise AsiDesignError(f"unknown building kind {config.kind!r} (known: office, school)")
    floor_cfg = SCHOOL_FLOOR if config.kind == "school" else GeneratorConfig()
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0xB1D]))
    last = ""
    for attempt in range(config.max_tries):
        floor = generate_plan(int(seed) * 1000 + attempt, config=floor_cfg)
        n_max = min(config.storeys[1], int(config.max_area // max(floor.area, 1.0)))
        if n_max < config.storeys[0]:
            last = f"a floor of {floor.area:.0f} m2 leaves no room for {config.storeys[0]} storeys"
            continue
        n = int(rng.integers(config.storeys[0], n_max + 1))
        k = int(rng.integers(config.stairs[0], config.stairs[1] + 1))
        footprints = _stair_rooms(floor, k)
        if len(footprints) < config.stairs[0]:
            last = "no room to make a stair enclosure of"
            continue
        height = float(rng.uniform(*config.storey_height))
        storeys = tuple(
            Storey(
                id=str(s),
                name="Ground floor" if s == 0 else f"Floor {s}",
                plan=floor if s == 0 else _upper(floor, s),
                elevation=round(s * height, 3),
            )
            for s in range(n)
        )
        stairs = tuple(
            Stair(
                id=f"stair-{j + 1}",
                storeys=tuple(st.id for st in storeys),
                footprint=fp,
                width=round(min(float(rng.uniform(*config.stair_width)), _short_side(fp) - 0.2), 2),
            )
            for j, fp in enumerate(footprints)
        )
        name = f"generated {config.kind} {seed} ({n} storeys)"
        try:
            plan = compose(Building(name=name, storeys=storeys, stairs=stairs))
        except AsiDesignError as exc:
            last = str(exc)
            continue
        errors = [i for i in check_plan(plan) if i.level == "error"]
        if not errors:
            return plan.replace(provenance=(f"asi_design.generate_building seed={seed} kind={config.kind}",))
        last = f"{errors[0].where}: {errors[0].message}"
    raise AsiDesignError(f"building generator could not make a valid building for seed {seed} ({last})")


def generate_buildings(n: int, *, seed: int = 0, config: BuildingConfig = BuildingConfig()) -> list[FloorPlan]:
    """``n`` buildings with seeds ``seed .. seed + n - 1``."""
    return [generate_building(seed + i, config=config) for i in range(n)]


def _stair_rooms(floor: FloorPlan, k: int) -> list[Polygon]:
    """Up to ``k`` stair footprints: rooms of 10-60 m2 with no hiding place, not the lobby."""
    grid = rasterize(floor)
    label, names = named_rooms(grid)
    spawn = floor.shooter_spawn.polygon if floor.shooter_spawn is not None else Polygon()
    hides = shapely.union_all([h.area for h in floor.hiding_places]) if floor.hiding_places else Polygon()
    cands = []
    for r, name in enumerate(names):
        if not name.startswith("room"):
            continue
        rows, cols = np.nonzero(label == r)
        if not len(rows):
            continue
        area = len(rows) * grid.cell**2
        if not 10.0 <= area <= 60.0:
            continue
        xy = grid.cell_to_world(np.column_stack([rows, cols]))
        room = MultiPoint([tuple(p) for p in xy]).convex_hull.buffer(grid.cell / 2, join_style="mitre")
        if room.intersects(spawn) or room.intersects(hides):
            continue
        fp = room.minimum_rotated_rectangle.intersection(room).buffer(-0.3, join_style="mitre")
        if fp.geom_type != "Polygon" or _short_side(fp) < 1.6:
            continue
        cands.append(shapely.set_precision(fp.minimum_rotated_rectangle, 0.01))
    if not cands:
        return []
    first = max(cands, key=lambda p: p.area)
    chosen = [first]
    if k > 1 and len(cands) > 1:
        chosen.append(max(cands, key=lambda p: p.centroid.distance(first.centroid)))
    return chosen


def _short_side(p: Polygon) -> float:
    x = list(p.minimum_rotated_rectangle.exterior.coords)
    return min(
        float(np.hypot(x[1][0] - x[0][0], x[1][1] - x[0][1])), float(np.hypot(x[2][0] - x[1][0], x[2][1] - x[1][1]))
    )


def _upper(floor: FloorPlan, s: int) -> FloorPlan:
    """Storey ``s`` above the ground: the same floor with no exits, no spawn, hiding places renamed."""
    return floor.replace(
        name=f"{floor.name} floor {s}",
        exits=(),
        shooter_spawn=None,
        hiding_places=tuple(dataclasses.replace(h, id=f"{h.id}@{s}") for h in floor.hiding_places),
        provenance=(),
    )
