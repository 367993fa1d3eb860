"""The design check names the cause: an opening's width, the obstacle across it, the wall under the spawn.

And a plan of many short walls checks as the office does (issue 32): 2,000 walls laid on the
office's own centre lines change no finding. Behaviour only; the timing is benchmarks/bench_validate.py's.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import shapely

from asi_design.core.diagnostics import issue
from asi_design.io.registry import load_plan
from asi_design.plan.floorplan import HidingPlace, Obstacle, Spawn
from asi_design.world.check import MIN_PASSABLE_M, design_check

ROOT = Path(__file__).resolve().parents[2]
OFFICE = load_plan(ROOT / "layouts" / "office.yaml")


def _with_exit_width(exit_id: str, width: float):
    exits = tuple(dataclasses.replace(e, width=width) if e.id == exit_id else e for e in OFFICE.exits)
    return OFFICE.replace(exits=exits)


def _found(plan, code: str, *, cell: float = 0.25):
    return [i for i in design_check(plan, cell=cell).issues if i.code == code]


def test_an_exit_too_narrow_for_a_person_says_its_width():
    (w201,) = _found(_with_exit_width("exit-3", 0.05), "W201")
    assert w201.where == "exits[3]"
    assert "0.05 m wide" in w201.message
    assert f"narrower than a person can pass ({MIN_PASSABLE_M:g} m clear)" in w201.message
    assert "walled in" not in w201.message


def test_an_exit_narrower_than_a_cell_says_so():
    (w201,) = [i for i in _found(_with_exit_width("exit-3", 0.6), "W201", cell=1.0) if i.where == "exits[3]"]
    assert "0.6 m wide: narrower than one grid cell (1 m)" in w201.message


def test_a_door_blocked_by_an_obstacle_names_the_obstacle():
    d = OFFICE.doors[14]  # the copy room's
    desk = Obstacle(area=shapely.box(d.at[0] - 0.8, d.at[1] - 0.6, d.at[0] + 0.8, d.at[1] + 0.6), kind="obstacle")
    plan = OFFICE.replace(obstacles=OFFICE.obstacles + (desk,))
    (w205,) = _found(plan, "W205")
    assert w205.where == "doors[14]"
    assert f"blocked by obstacles[{len(OFFICE.obstacles)}] (obstacle)" in w205.message


def test_an_exit_blocked_by_an_obstacle_names_the_obstacle():
    e = OFFICE.exit("exit-6")
    crate = Obstacle(area=shapely.box(e.at[0] - 1.2, e.at[1] + 0.2, e.at[0] + 1.2, e.at[1] + 1.0))
    (w201,) = _found(OFFICE.replace(obstacles=OFFICE.obstacles + (crate,)), "W201")
    assert f"its opening is blocked by obstacles[{len(OFFICE.obstacles)}] (obstacle)" in w201.message


def test_a_narrow_door_gets_a_warning_with_its_width():
    doors = list(OFFICE.doors)
    doors[0] = dataclasses.replace(doors[0], width=0.3)
    (w204,) = _found(OFFICE.replace(doors=tuple(doors)), "W204")
    assert w204.where == "doors[0].width" and "0.3 m wide" in w204.message


def test_a_spawn_inside_a_wall_names_the_wall():
    (w101,) = _found(OFFICE.replace(shooter_spawn=Spawn(center=(21, 46), size=(0.1, 0.1))), "W101")
    assert "lies on walls[4]" in w101.message


def test_the_office_has_none_of_these():
    assert not [i for i in design_check(OFFICE).issues if i.code in {"W101", "W201", "W204", "W205"}]


def test_two_thousand_short_walls_on_the_office_change_no_finding():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        from bench_validate import office_with_walls
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    big = office_with_walls(2_000, office=OFFICE)
    assert len(big.walls) == len(OFFICE.walls) + 2_000

    def key(check):
        return [(i.code, i.level, i.where, i.message) for i in check.issues]

    plain, many = design_check(OFFICE), design_check(big)
    assert key(many) == key(plain)
    assert [o.wkb for o in big.door_openings] == [o.wkb for o in OFFICE.door_openings]
    assert big.interior_walls.symmetric_difference(OFFICE.interior_walls).area < 1e-6


def test_a_hiding_place_the_grid_holds_nothing_of_says_its_footprint():
    """A hiding place whose room came in as a speck (10 x 10 cm, inside a wall) is not "no door
    into it?": its footprint is the cause, with the loader's F132 on that room where one lies in it."""
    speck = HidingPlace(id="hide-open-office-140", area=shapely.box(7.95, 52.95, 8.05, 53.05))
    plan = OFFICE.replace(hiding_places=OFFICE.hiding_places + (speck,))
    (w211,) = _found(plan, "W211")
    assert w211.where == f"hiding_places[{len(OFFICE.hiding_places)}]"
    assert w211.message.endswith(
        "cannot be reached from the floor where the shooter starts: its footprint, 0.01 m2, holds no cell "
        "of the 0.25 m grid (is the room's outline read right?)"
    )
    said = issue(
        "F132",
        "IfcSpace 3vB2YO$MX4xv5uCqZZG05x",
        "room 'Open Office' (140) has a footprint of 0.01 m2 (the model records 220.8 m2 in "
        "PSet_Revit_Dimensions.Area), 100% less; read from IfcExtrudedAreaSolid of IfcRectangleProfileDef",
        at=(8.0, 53.0),
    )
    elsewhere = dataclasses.replace(said, at=(30.0, 20.0))  # another room's: not this one's cause
    (w211,) = _found(plan.replace(provenance=(elsewhere, said)), "W211")
    assert "holds no cell of the 0.25 m grid; room 'Open Office' (140) has a footprint of 0.01 m2 (the model " in (
        w211.message
    )
    assert "no door into it" not in w211.message and "(the model records 220.8 m2" in w211.message
