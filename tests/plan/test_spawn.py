"""The default shooter spawn: 4 x 4 m just inside the main entrance, on whichever wall, clipped to the room."""

from __future__ import annotations

import pytest
import shapely
from shapely.geometry import Polygon

from asi_design.plan.checks import check_plan
from asi_design.plan.floorplan import MAIN_ENTRANCE, Door, Exit, FloorPlan, Obstacle, Spawn, Wall
from asi_design.plan.spawn import default_spawn, with_default_spawn


def _room(at, *, walls=(), doors=(), obstacles=(), outline=((0, 0), (30, 0), (30, 20), (0, 20))):
    return FloorPlan(
        name="room",
        outline=Polygon(outline),
        walls=walls,
        doors=doors,
        obstacles=obstacles,
        exits=(Exit(id="front", role=MAIN_ENTRANCE, at=at, width=2.0),),
    )


@pytest.mark.parametrize(
    "at, centre",
    [((15, 0), (15, 2.35)), ((30, 10), (27.65, 10)), ((15, 20), (15, 17.65)), ((0, 10), (2.35, 10))],
    ids=["south", "east", "north", "west"],
)
def test_full_square_against_the_wall_on_every_side(at, centre):
    spawn, note = default_spawn(_room(at))
    assert spawn == Spawn(center=centre, size=(4.0, 4.0))
    assert (
        note
        == f"shooter_spawn: not in the file; 4 x 4 m just inside the main entrance 'front', centre ({centre[0]:g}, {centre[1]:g})"
    )


def test_a_corner_and_a_corridor_clip_it_to_a_rectangle():
    spawn, note = default_spawn(_room((1, 0)))  # 1 m from the west wall
    assert spawn == Spawn(center=(1.65, 2.35), size=(2.7, 4.0)) and "clipped to the walkable floor: 2.7 x 4 m" in note
    corridor = (Wall(path=((0, 9), (30, 9))), Wall(path=((0, 11), (30, 11))))
    # a door off the corridor within the square does not let it reach into the room beyond
    spawn, _ = default_spawn(_room((0, 10), walls=corridor, doors=(Door(at=(2, 11), width=1.0),)))
    assert spawn == Spawn(center=(2.35, 10.0), size=(4.0, 1.85))


def test_a_crooked_cut_gives_the_largest_rectangle_on_the_floor():
    # a column 1 x 1 m in the middle of where the square would be, and off centre
    plan = _room((15, 0), obstacles=(Obstacle(area=shapely.box(15.5, 1.5, 16.5, 2.5)),))
    spawn, note = default_spawn(plan)
    assert "the largest rectangle" in note
    assert plan.walkable.buffer(1e-6).contains(spawn.polygon)
    assert spawn.size[0] * spawn.size[1] >= 6.0 and spawn.polygon.distance(shapely.Point(15, 0.3)) < 0.1


def test_slanted_wall():
    diamond = ((0, 0), (20, -20), (40, 0), (20, 20))
    spawn, _ = default_spawn(_room((10, -10), outline=diamond))
    assert spawn.size == (4.0, 4.0) and _room((10, -10), outline=diamond).walkable.contains(spawn.polygon)


def test_nothing_fits_a_half_metre_square_with_a_warning():
    plan = _room((15, 0), obstacles=(Obstacle(area=shapely.box(10, 0.6, 20, 20)),))  # 0.3 m of floor left
    spawn, note = default_spawn(plan)
    assert spawn.size == (0.5, 0.5) and (note.code, note.level, note.where) == ("F122", "warning", "shooter_spawn")
    assert str(note).startswith("warning: shooter_spawn: not in the file and no square fits")
    # a finding of the plan: validate lists it
    assert note in check_plan(with_default_spawn(plan))


def test_with_default_spawn_keeps_a_given_one_and_survives_broken_geometry():
    given = _room((15, 0)).replace(shooter_spawn=Spawn(center=(5, 5)))
    assert with_default_spawn(given) is given
    foreign = with_default_spawn(_room((15, 0)), warn=True)
    note = foreign.provenance[-1]
    assert note.code == "F121" and str(note).startswith("warning: shooter_spawn: not in the file; 4 x 4 m")
    assert "F121" in [i.code for i in check_plan(foreign)]
    # without warn it is a plain note, which no check lists
    plain = with_default_spawn(_room((15, 0)))
    assert plain.provenance[-1].startswith("shooter_spawn: not in the file; 4 x 4 m")
    assert "F121" not in [i.code for i in check_plan(plain)]
    bowtie = _room((15, 0), outline=((0, 0), (30, 20), (30, 0), (0, 20)))  # self-intersecting
    # no exception from the geometry: the plan's checks still report the real problem
    assert ("error", "footprint.outline") in [(i.level, i.where) for i in check_plan(with_default_spawn(bowtie))]
    no_entrance = _room((15, 0)).replace(exits=(Exit(id="x", at=(15, 0), width=1.0),))
    assert with_default_spawn(no_entrance).shooter_spawn is None
