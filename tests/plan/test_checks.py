"""Plan checks, the summary, require_valid, the checker extension point and ``asi-design validate``."""

from __future__ import annotations

import json

import pytest
from shapely.geometry import Polygon

from asi_design.core.diagnostics import Issue
from asi_design.core.errors import GeometryError
from asi_design.io.yaml_plan import read_yaml
from asi_design.plan.checks import (
    check_plan,
    deferred_validation,
    ibc_occupant_limit,
    register_checker,
    require_valid,
    unregister_checker,
)
from asi_design.plan.floorplan import MAIN_ENTRANCE, Door, Exit, HidingPlace, Spawn
from asi_design.plan.summary import summary
from asi_design.world.check import design_check
from tests.conftest import SMALL_PLAN_YAML


def _by_where(issues):
    return {i.where: i for i in issues}


def test_small_plan_has_no_issues(small_plan):
    assert check_plan(small_plan) == []
    assert require_valid(small_plan, "x.yaml") is small_plan


def test_summary_numbers(small_plan):
    s = summary(small_plan)
    assert s["area_m2"] == 200.0 and s["perimeter_m"] == 60.0
    assert s["walls"] == 1 and s["doors"] == 1 and s["obstacles"] == 0 and s["elements"] == []
    assert s["entrance"] == "entrance"
    assert [(e["id"], e["width_m"], e["entrance"]) for e in s["exits"]] == [
        ("entrance", 2.0, True),
        ("exit-1", 1.0, False),
    ]
    assert s["hiding_places"] == [{"id": "hide-1", "area_m2": 12.0, "capacity": 5, "protected": False}]
    assert s["occupants"] == 10
    assert s["ibc_occupant_limit"] == 14  # floor(200 / 13.94) = floor(14.35)
    assert s["fingerprint"] == small_plan.fingerprint() and len(s["fingerprint"]) == 16
    json.dumps(s)  # JSON-ready


def test_ibc_limit_of_the_reference_office(small_plan):
    office = small_plan.replace(outline=Polygon([(0, 0), (60, 0), (60, 40), (0, 40)]))
    assert ibc_occupant_limit(office) == 172  # 2400 m2 / 13.94


def test_exit_off_the_wall(small_plan):
    plan = small_plan.replace(exits=(small_plan.exits[0], Exit(id="exit-1", at=(15, 2), width=1.0)))
    issues = check_plan(plan)
    assert [i.level for i in issues] == ["error"]
    assert issues[0].where == "exits[1].at" and issues[0].at == (15.0, 2.0)
    assert "2 m from the exterior wall" in issues[0].message and "within 0.35 m" in issues[0].message


def test_exit_within_the_wall_band_is_on_the_wall(small_plan):
    plan = small_plan.replace(exits=(small_plan.exits[0], Exit(id="exit-1", at=(15, 0.34), width=1.0)))
    assert check_plan(plan) == []


def test_entrance_count(small_plan):
    none = small_plan.replace(exits=(Exit(id="a", at=(0, 5), width=2.0), small_plan.exits[1]))
    assert [(i.level, i.where) for i in check_plan(none)] == [("error", "exits")]
    two = small_plan.replace(exits=small_plan.exits + (Exit(id="b", role=MAIN_ENTRANCE, at=(20, 5), width=2.0),))
    issues = check_plan(two)
    assert [(i.level, i.where) for i in issues] == [("error", "exits[2].role")]
    assert "second main entrance" in issues[0].message


def test_duplicate_ids_across_kinds(small_plan):
    plan = small_plan.replace(hiding_places=(HidingPlace(id="exit-1", area=small_plan.hiding_places[0].area),))
    issues = check_plan(plan)
    assert [(i.level, i.where) for i in issues] == [("error", "hiding_places[0].id")]
    assert "also used at exits[1].id" in issues[0].message


def test_outline_errors(small_plan):
    bow = small_plan.replace(outline=Polygon([(0, 0), (20, 10), (20, 0), (0, 10)]))
    issues = check_plan(bow)
    assert issues[0].where == "footprint.outline" and "crosses itself near (10, 5)" in issues[0].message
    assert issues[0].at == (10.0, 5.0)
    flat = small_plan.replace(outline=Polygon([(0, 0), (10, 0), (20, 0)]))
    assert "encloses no area" in check_plan(flat)[0].message
    huge = small_plan.replace(outline=Polygon([(0, 0), (2500, 0), (2500, 10), (0, 10)]))
    assert "spans 2,500 m" in _by_where(check_plan(huge))["footprint.outline"].message


def test_thick_exterior_wall_leaves_no_floor(small_plan):
    plan = small_plan.replace(exterior_thickness=6.0)
    errors = [i for i in check_plan(plan) if i.level == "error"]
    assert errors[0].where == "wall_thickness.exterior" and "leaves no floor" in errors[0].message


def test_spawn_and_hiding_place_outside(small_plan):
    plan = small_plan.replace(shooter_spawn=Spawn(center=(0.1, 5)))
    assert [(i.level, i.where) for i in check_plan(plan)] == [("error", "shooter_spawn.center")]
    edge = small_plan.replace(shooter_spawn=Spawn(center=(1, 5)))
    assert [(i.level, i.where) for i in check_plan(edge)] == [("warning", "shooter_spawn.size")]
    out = small_plan.replace(hiding_places=(HidingPlace(id="h", area=Polygon([(18, 8), (22, 8), (22, 9), (18, 9)])),))
    issues = check_plan(out)
    assert [(i.level, i.where) for i in issues] == [("error", "hiding_places[0].area")]
    assert "50% outside the building" in issues[0].message


def test_plausibility_warnings(small_plan):
    plan = small_plan.replace(
        doors=(Door(at=(10, 5), width=0.3),),
        exits=(small_plan.exits[0], Exit(id="exit-1", at=(15, 0), width=12.0)),
        hiding_places=(HidingPlace(id="hide-1", area=small_plan.hiding_places[0].area, capacity=60),),
        occupant_count=15,
        interior_thickness=2.0,
    )
    issues = _by_where(check_plan(plan))
    assert {i.level for i in issues.values()} == {"warning"}
    assert set(issues) == {
        "doors[0].width",
        "exits[1].width",
        "hiding_places[0].capacity",
        "occupants.count",
        "wall_thickness.interior",
    }
    assert "0.3 m wide; expected 0.6-10.0 m" in issues["doors[0].width"].message
    assert "(5.0/m2)" in issues["hiding_places[0].capacity"].message
    assert "IBC business occupant load of 14" in issues["occupants.count"].message


def test_door_away_from_walls_is_a_warning(small_plan):
    plan = small_plan.replace(doors=(Door(at=(5, 5), width=1.0),))
    (issue,) = check_plan(plan, extra=False)
    assert (
        issue.level == "warning"
        and issue.where == "doors[0].at"
        and "5 m from the nearest interior wall" in issue.message
    )
    # With the world's reachability checks (design_check, what validate runs), the now cut-off
    # east room is also reported: its exit and its hiding place still serve the room's own
    # floor, which has a way out, like the second unit of a duplex, so both are warnings.
    extra = [(i.level, i.where) for i in design_check(plan).issues[1:]]
    assert ("warning", "exits[1]") in extra and ("warning", "hiding_places[0]") in extra
    # without its exit the room is walled in, and its hiding place an error
    walled = plan.replace(exits=plan.exits[:1])
    assert ("error", "hiding_places[0]") in [(i.level, i.where) for i in design_check(walled).issues]


def test_require_valid_raises_the_first_error_and_counts_the_rest(small_plan):
    plan = small_plan.replace(exits=(Exit(id="a", at=(0, 5), width=2.0), Exit(id="a", at=(15, 3), width=1.0)))
    with pytest.raises(GeometryError) as ei:
        require_valid(plan, "p.yaml")
    e = ei.value
    assert e.path == "p.yaml" and e.where == "exits"
    assert str(e).startswith("p.yaml: exits: no exit has role: main_entrance")
    assert "(and 2 more errors; run asi-design validate)" in str(e)


def test_deferred_validation_lets_validate_see_every_issue(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text(SMALL_PLAN_YAML.replace("at: [15, 0]", "at: [15, 4]").replace("id: hide-1", "id: exit-1"))
    with pytest.raises(GeometryError):
        read_yaml(p)
    with deferred_validation():
        plan = read_yaml(p)
    assert [i.where for i in check_plan(plan) if i.level == "error"] == ["exits[1].at", "hiding_places[0].id"]
    with pytest.raises(GeometryError):  # the context is gone again
        read_yaml(p)


def test_extension_point(small_plan):
    calls = []

    def sealed_rooms(plan):
        calls.append(plan.name)
        return [Issue(level="warning", where="walls[0]", message="room east of x=10 is sealed", at=(15.0, 5.0))]

    def on_load(plan):
        return [Issue(level="error", where="exits[1]", message="unreachable exit")]

    register_checker(sealed_rooms)
    register_checker(sealed_rooms)  # idempotent
    try:
        issues = check_plan(small_plan)
        assert [i.message for i in issues] == ["room east of x=10 is sealed"] and calls == ["Small box"]
        assert check_plan(small_plan, extra=False) == []
        broken = small_plan.replace(shooter_spawn=Spawn(center=(50, 50)))
        assert [i.where for i in check_plan(broken)] == ["shooter_spawn.center"]  # extras skipped on errors
        require_valid(small_plan)  # not an on-load checker
        assert calls == ["Small box"]
        register_checker(on_load, on_load=True)
        with pytest.raises(GeometryError, match="exits\\[1\\]: unreachable exit"):
            require_valid(small_plan, "p.yaml")
    finally:
        unregister_checker(sealed_rooms)
        unregister_checker(on_load)
    assert check_plan(small_plan) == []


# ---------------------------------------------------------------------- the command
def test_validate_command_on_a_good_plan(run_cli, small_yaml):
    r = run_cli("validate", small_yaml)
    assert r.code == 0, r.err
    assert r.err == ""
    assert "Small box" in r.out and "200.0 m2" in r.out and "IBC limit 14" in r.out
    assert "entrance (entrance) 2 m" in r.out and r.out.rstrip().endswith("OK")


def test_validate_json(run_cli, small_yaml):
    small_yaml.write_text(small_yaml.read_text().replace("count: 10", "count: 15"))
    r = run_cli("validate", small_yaml, "--json")
    assert r.code == 0
    doc = json.loads(r.out)
    assert set(doc) == {"summary", "issues", "ok"} and doc["ok"] is True
    assert doc["summary"]["ibc_occupant_limit"] == 14 and doc["summary"]["source"] == str(small_yaml)
    assert doc["issues"] == [
        {
            "level": "warning",
            "code": "P192",
            "where": "occupants.count",
            "at": None,
            "message": "15 occupants exceed the IBC business occupant load of 14 (200 m2 / 13.94 m2 per person)",
        }
    ]


def test_validate_lists_every_error(run_cli, tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text(SMALL_PLAN_YAML.replace("at: [15, 0]", "at: [15, 4]").replace("id: hide-1", "id: exit-1"))
    r = run_cli("validate", p)
    assert r.code == 2
    assert "2 errors:" in r.out and "exits[1].at:" in r.out and "hiding_places[0].id:" in r.out
    line = (
        f"asi-design: error: {p}: exits[1].at: exit 'exit-1' at (15, 4) is 4 m from the exterior "
        "wall; expected on the outline (within 0.35 m) (and 1 more error; asi-design validate lists them)"
    )
    assert r.err_lines == [line]
    # every simulating command refuses it with the very same line, before writing anything
    out = tmp_path / "out"
    assert run_cli("evaluate", p, "--runs", "2", "--out", out).err_lines == [line] and not out.exists()
    assert run_cli("simulate", p, "--runs", "2").err_lines == [line]
    r = run_cli("validate", p, "--json")
    doc = json.loads(r.out)
    assert r.code == 2 and doc["ok"] is False
    assert [(i["level"], i["code"], i["where"]) for i in doc["issues"]] == [
        ("error", "P122", "exits[1].at"),
        ("error", "P150", "hiding_places[0].id"),
    ]
    assert doc["issues"][0]["at"] == [15.0, 4.0]
    # the text report shows the same codes
    assert "  [P122] exits[1].at: exit 'exit-1' at (15, 4)" in run_cli("validate", p, "--quiet").out


def test_validate_json_on_an_unreadable_plan(run_cli, tmp_path):
    p = tmp_path / "v2.yaml"
    p.write_text(SMALL_PLAN_YAML.replace("asi_layout: 1", "asi_layout: 3"))
    r = run_cli("validate", p, "--json")
    assert r.code == 2 and len(r.err_lines) == 1
    doc = json.loads(r.out)
    assert doc["summary"] is None and doc["ok"] is False
    assert (doc["issues"][0]["where"], doc["issues"][0]["code"], doc["issues"][0]["level"]) == (
        "asi_layout",
        "F001",
        "error",
    )
    assert doc["issues"][0]["message"] == "format version 3 is newer than this asi-design supports (2)"
