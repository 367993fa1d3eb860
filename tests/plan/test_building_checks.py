"""The plan checks and ``validate`` on a building: storey by storey, and the building as a whole.

Each storey is checked on its own plan, its findings under ``storeys[k].`` and their points on
the composed sheet; the main entrance, a way out from every storey, ids and the occupant load
are judged on the building (an upper storey needs no exit of its own).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from shapely.geometry import box

from asi_design.core.diagnostics import issue
from asi_design.core.errors import GeometryError
from asi_design.plan.building import Building, Stair, Storey, compose
from asi_design.plan.checks import check_plan, require_valid
from asi_design.plan.floorplan import MAIN_ENTRANCE, Door, Exit, FloorPlan, HidingPlace, Spawn, Wall
from asi_design.plan.summary import summary

ROOT = Path(__file__).resolve().parents[2]
OFFICE = ROOT / "examples" / "three_storey_office.yaml"

MAIN = Exit(id="main", role=MAIN_ENTRANCE, at=(15.0, 0.0), width=2.0)
WEST = Exit(id="e-west", at=(0.0, 3.0), width=1.8)


def _storey(k: int, *, n: int = 40, exits: tuple[Exit, ...] = (), **changes) -> FloorPlan:
    """A 30 x 20 m floor with a stair enclosure walled off at the west end (a door into it)."""
    plan = FloorPlan(
        name=f"s{k}",
        outline=box(0, 0, 30, 20),
        walls=(Wall(path=((4.0, 0.0), (4.0, 20.0))),),
        doors=(Door(at=(4.0, 10.0), width=1.5, id=f"door-{k}"),),
        exits=exits,
        occupant_count=n,
        shooter_spawn=Spawn(center=(15.0, 2.5), size=(4.0, 4.0)) if MAIN in exits else None,
    )
    return plan.replace(**changes) if changes else plan


def _building(*plans: FloorPlan, stairs: tuple[tuple[str, ...], ...] | None = None) -> FloorPlan:
    """Storeys ``0, 1, ...`` 3.5 m apart, joined by one stair through them all unless ``stairs`` says."""
    storeys = tuple(Storey(id=str(k), plan=p, elevation=3.5 * k) for k, p in enumerate(plans))
    chains = stairs if stairs is not None else (tuple(s.id for s in storeys),)
    return compose(
        Building(
            name="b",
            storeys=storeys,
            stairs=tuple(
                Stair(id=f"stair-{j}", storeys=c, footprint=box(0.5, 6, 3.8, 14), width=1.2)
                for j, c in enumerate(chains)
            ),
        )
    )


def _found(plan: FloorPlan) -> list[tuple[str, str, str]]:
    return [(i.level, i.code, i.where) for i in check_plan(plan, extra=False)]


def test_a_clean_building_has_no_issue():
    plan = _building(_storey(0, exits=(MAIN, WEST)), _storey(1), _storey(2))
    assert check_plan(plan, extra=False) == []
    assert require_valid(plan) is plan
    # the sheet's outline is several polygons; the storeys' own outlines are what is checked
    assert plan.outline.geom_type == "MultiPolygon"


def test_the_example_has_only_the_occupant_load_warning():
    from asi_design.io.yaml_plan import read_yaml

    issues = check_plan(read_yaml(OFFICE), extra=False)
    assert [(i.level, i.code, i.where, i.message) for i in issues] == [
        (
            "warning",
            "P192",
            "storeys",
            "300 occupants exceed the IBC business occupant load of 129 (1800 m2 on 3 storeys / 13.94 m2 per person)",
        )
    ]


def test_a_storeys_problem_is_reported_under_its_index_at_its_point_on_the_sheet():
    stray = _storey(1, doors=(Door(at=(15.0, 10.0), width=1.0, id="stray"),))  # no wall near it
    off = _storey(2, exits=(Exit(id="balcony", at=(15.0, 5.0), width=1.0),))  # not on the outline
    plan = _building(_storey(0, exits=(MAIN, WEST)), stray, off)
    issues = check_plan(plan, extra=False)
    assert [(i.level, i.code, i.where) for i in issues] == [
        ("warning", "P141", "storeys[1].doors[0].at"),
        ("error", "P122", "storeys[2].exits[0].at"),
    ]
    door, balcony = issues
    assert door.message == "door at (15, 10) is 11 m from the nearest interior wall; it cuts nothing"
    assert (
        balcony.message
        == "exit 'balcony' at (15, 5) is 5 m from the exterior wall; expected on the outline (within 0.35 m)"
    )
    # storey 1 lies 34 m east on the sheet (30 m and the 4 m gap), storey 2 68 m
    assert (door.at, balcony.at) == ((49.0, 10.0), (83.0, 5.0))
    with pytest.raises(GeometryError) as ei:
        require_valid(plan, "b.yaml")
    assert str(ei.value) == (
        "b.yaml: storeys[2].exits[0].at: exit 'balcony' at (15, 5) is 5 m from the exterior wall; "
        "expected on the outline (within 0.35 m)"
    )


def test_upper_storeys_need_no_exit_but_the_building_needs_a_main_entrance():
    plan = _building(_storey(0, exits=(WEST,)), _storey(1))
    issues = check_plan(plan, extra=False)
    assert [(i.level, i.code, i.where, i.message) for i in issues] == [
        (
            "error",
            "P120",
            "storeys",
            "no exit on any storey has role: main_entrance; expected exactly one main entrance in the building",
        )
    ]


def test_no_exit_anywhere_is_an_error_on_the_building_and_on_every_storey():
    plan = _building(_storey(0), _storey(1), _storey(2))
    assert _found(plan) == [
        ("error", "P120", "storeys"),
        ("error", "P123", "storeys[0]"),
        ("error", "P123", "storeys[1]"),
        ("error", "P123", "storeys[2]"),
    ]
    assert check_plan(plan, extra=False)[1].message == (
        "storey '0' has no exit and no stair leads from it to a storey with one: nobody on it can leave"
    )
    assert all(i.fatal for i in check_plan(plan, extra=False))


def test_a_storey_no_stair_reaches_from_one_with_an_exit_cannot_be_left():
    ground = _storey(0, exits=(MAIN, WEST))
    # stair 0 joins storeys 0 and 1; stair 1 joins 2 and 3 only: 2 and 3 have no way out
    plan = _building(ground, _storey(1), _storey(2), _storey(3), stairs=(("0", "1"), ("2", "3")))
    assert _found(plan) == [("error", "P123", "storeys[2]"), ("error", "P123", "storeys[3]")]
    # a storey of its own with an exit of its own is a separate unit, not a trap
    annex = _storey(2, exits=(Exit(id="annex", at=(30.0, 10.0), width=1.2),))
    assert _found(_building(ground, _storey(1), annex, stairs=(("0", "1"),))) == []


def test_the_occupant_load_is_judged_on_the_whole_building():
    # 100 on the ground floor is more than its 600 m2 allow (43), but 120 in 1,800 m2 is not (129)
    light = _building(_storey(0, n=100, exits=(MAIN, WEST)), _storey(1, n=10), _storey(2, n=10))
    assert _found(light) == []
    heavy = _building(_storey(0, n=100, exits=(MAIN, WEST)), _storey(1, n=20), _storey(2, n=10))
    issues = check_plan(heavy, extra=False)
    assert [(i.code, i.where, i.message) for i in issues] == [
        (
            "P192",
            "storeys",
            "130 occupants exceed the IBC business occupant load of 129 (1800 m2 on 3 storeys / 13.94 m2 per person)",
        )
    ]


def test_an_empty_upper_storey_is_fine_an_empty_building_is_not():
    assert _found(_building(_storey(0, exits=(MAIN, WEST)), _storey(1, n=0))) == []
    empty = _building(_storey(0, n=0, exits=(MAIN, WEST)), _storey(1, n=0))
    assert [(i.code, i.where, i.message) for i in check_plan(empty, extra=False)] == [
        ("P191", "storeys", "no occupants on any storey: nothing to simulate")
    ]


def test_ids_are_unique_across_the_building_whatever_they_name():
    shelter = HidingPlace(id="e-west", area=box(10, 10, 14, 14), capacity=5)
    plan = _building(_storey(0, exits=(MAIN, WEST)), _storey(1, hiding_places=(shelter,)))
    issues = check_plan(plan, extra=False)
    assert [(i.code, i.where, i.message) for i in issues] == [
        (
            "P150",
            "storeys[1].hiding_places[0].id",
            "duplicate id 'e-west' (also used at storeys[0].exits[1].id); ids must be unique",
        )
    ]


def test_a_storey_without_a_floor_is_checked_no_further():
    # the separate annex (no stair) has an exterior wall thicker than half the storey: no floor
    annex = _storey(2, exits=(Exit(id="annex", at=(30.0, 10.0), width=1.2),), exterior_thickness=11.0)
    plan = _building(_storey(0, exits=(MAIN, WEST)), _storey(1), annex, stairs=(("0", "1"),))
    issues = check_plan(plan, extra=False)
    assert [(i.level, i.code, i.where) for i in issues] == [
        ("warning", "P111", "storeys[2].wall_thickness.exterior"),
        ("error", "P112", "storeys[2].wall_thickness.exterior"),
    ]
    assert issues[1].message == "an exterior wall 11 m thick leaves no floor inside the outline"


def test_a_storeys_loader_findings_are_its_own_and_the_sheets_are_the_buildings():
    note = issue("F120", "occupants", "43 (IBC limit; not in the file)")
    upper = _storey(1, provenance=("read from a test", note))
    plan = _building(_storey(0, exits=(MAIN, WEST)), upper)
    assert note in plan.provenance  # compose keeps the storeys' notes on the sheet too
    later = issue("F117", "shooter_spawn", "several shooter spawns; the first is used")
    plan = plan.replace(provenance=(*plan.provenance, later))
    assert [(i.code, i.where, i.message) for i in check_plan(plan, extra=False)] == [
        ("F120", "storeys[1].occupants", "43 (IBC limit; not in the file)"),  # once, under its storey
        ("F117", "shooter_spawn", "several shooter spawns; the first is used"),
    ]


def test_a_one_storey_plan_is_checked_as_before(small_plan):
    lone = compose(Building(name="x", storeys=(Storey(id="g", plan=small_plan),)))
    assert lone is small_plan and lone.levels == ()
    broken = small_plan.replace(outline=box(0, 0, 20, 10).union(box(30, 0, 40, 10)))
    first = check_plan(broken, extra=False)[0]
    assert (first.code, first.where, first.message) == ("P101", "footprint.outline", "the outline must be one polygon")


# ---------------------------------------------------------------------- what validate prints
def test_the_summary_of_a_building():
    plan = _building(_storey(0, n=30, exits=(MAIN, WEST)), _storey(1, n=20), _storey(2, n=10))
    info = summary(plan)
    assert (info["area_m2"], info["perimeter_m"], info["courtyards"], info["occupants"]) == (1800.0, 300.0, 0, 60)
    assert info["ibc_occupant_limit"] == 129
    assert [(s["id"], s["elevation_m"], s["area_m2"], s["occupants"], s["exits"]) for s in info["storeys"]] == [
        ("0", 0.0, 600.0, 30, ["main", "e-west"]),
        ("1", 3.5, 600.0, 20, []),
        ("2", 7.0, 600.0, 10, []),
    ]
    (stair,) = info["stairs"]
    assert (stair["id"], stair["kind"], stair["storeys"], stair["width_m"]) == (
        "stair-0",
        "stair",
        ["0", "1", "2"],
        1.2,
    )
    assert [(f["id"], f["rise_m"], f["length_m"]) for f in stair["flights"]] == [
        ("stair-0:0-1", 3.5, 6.507),
        ("stair-0:1-2", 3.5, 6.507),
    ]
    json.dumps(info)  # JSON-ready


def test_a_one_storey_summary_has_no_storeys(small_plan):
    info = summary(small_plan)
    assert "storeys" not in info and "stairs" not in info
    assert (info["area_m2"], info["perimeter_m"]) == (200.0, 60.0)


def test_validate_on_the_example(run_cli):
    r = run_cli("validate", OFFICE)
    assert r.code == 0, r.err
    lines = r.out.splitlines()
    assert lines[:9] == [
        f"Three-storey office  ({OFFICE})",
        "  area            1800.0 m2, perimeter 300.0 m, on 3 storeys",
        "  storeys         3:",
        "    0 (Ground floor): elevation 0 m, 600.0 m2, 100 occupants, 3 exit(s), shooter spawn",
        "    1 (First floor): elevation 3.5 m, 600.0 m2, 100 occupants, no exits",
        "    2 (Second floor): elevation 7 m, 600.0 m2, 100 occupants, no exits",
        "  stairs          2:",
        "    west: stair 1.2 m wide, storeys 0 - 1 - 2, 2 flight(s), 13.0 m of flights",
        "    east: stair 1.2 m wide, storeys 0 - 1 - 2, 2 flight(s), 13.0 m of flights",
    ]
    assert "  occupants       300 (IBC limit 129)" in lines
    assert "  exits           3: main (entrance) 2 m, e-west 1.8 m, e-east 1.8 m" in lines
    assert lines[-1] == "OK" and not any("[P1" in ln and "error" in ln for ln in lines)


def test_validate_json_on_a_building(run_cli):
    r = run_cli("validate", OFFICE, "--json")
    assert r.code == 0
    doc = json.loads(r.out)
    assert doc["ok"] is True and len(doc["summary"]["storeys"]) == 3 and len(doc["summary"]["stairs"]) == 2
    assert [i["code"] for i in doc["issues"] if i["level"] == "error"] == []
    assert ("P192", "storeys") in [(i["code"], i["where"]) for i in doc["issues"]]


def test_validate_names_the_storey_of_an_error(run_cli, tmp_path):
    text = OFFICE.read_text(encoding="utf-8").replace(
        "      - {id: east-2, at: [26, 10], width: 1.5}\n",
        "      - {id: east-2, at: [26, 10], width: 1.5}\n    exits: [{id: roof, at: [15, 10], width: 1.0}]\n",
    )
    assert "roof" in text
    p = tmp_path / "office.yaml"
    p.write_text(text, encoding="utf-8")
    r = run_cli("validate", p, "--quiet")
    assert r.code == 2
    assert (
        "  [P122] storeys[2].exits[0].at: exit 'roof' at (15, 10) is 10 m from the exterior wall; "
        "expected on the outline (within 0.35 m)"
    ) in r.out.splitlines()
