"""A real office floor from IFC: shafts without doors, many rooms, Revit door names.

Real floors have lift shafts, risers and ducts that no door opens into. They must not make a
building invalid: each sealed region is a warning, and the simulator places nobody in it. The
model is built with ifcopenshell.api (``tests/io/ifc_models.office_model``), so this runs on
every machine.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely

from asi_design.io.ifc_plan import read_ifc
from asi_design.sim import SimConfig, Simulator
from asi_design.world.build import build_world
from asi_design.world.check import design_check
from tests.io.ifc_models import SHAFTS, office_model


@pytest.fixture(scope="module")
def office_ifc(tmp_path_factory):
    return office_model(tmp_path_factory.mktemp("office") / "office.ifc")


@pytest.fixture(scope="module")
def office(office_ifc):
    return read_ifc(office_ifc)


def test_shafts_are_warnings_and_the_office_validates(office_ifc, run_cli):
    res = run_cli("validate", office_ifc, "--json")
    assert res.code == 0, res.err
    doc = json.loads(res.out)
    assert doc["ok"] is True and not [i for i in doc["issues"] if i["level"] == "error"]
    sealed = [i for i in doc["issues"] if "sealed region" in i["message"]]
    assert len(sealed) == len(SHAFTS) and all(i["level"] == "warning" for i in sealed)
    assert all("no occupants are placed there" in i["message"] for i in sealed)
    # each warning points inside its shaft
    for i in sealed:
        x, y = i["at"]
        assert any(x0 < x < x0 + w and y0 < y < y0 + h for x0, y0, w, h in SHAFTS), i


def test_exits_carry_names_an_architect_reads(office):
    """Name when it is one; the room for Revit's type name (its Tag is only the element id)."""
    assert [(e.id, e.role) for e in office.exits] == [
        ("main-entrance", "main_entrance"),
        ("fire-exit-east", "exit"),
        ("office-2", "exit"),
    ]
    assert office.exit("fire-exit-east").meta["fire_exit"] is True
    assert office.exit("office-2").meta["space"] == "Office 2"
    assert "entrance 'main-entrance': opens into space 'Lobby'" in office.provenance


def test_hiding_places_by_usage_share_a_long_name(office_ifc):
    plan = read_ifc(office_ifc, hiding_usage=("open office",))
    assert [h.id for h in plan.hiding_places] == ["hide-open-office-104", "hide-open-office-105"]
    assert design_check(plan).ok


def test_nobody_is_placed_in_a_shaft(office):
    grid, nav = build_world(office)
    assert grid.sealed.sum() == nav.sealed_cells > 0
    shafts = shapely.union_all([shapely.box(x0, y0, x0 + w, y0 + h) for x0, y0, w, h in SHAFTS])
    sealed_xy = grid.cell_to_world(np.argwhere(grid.sealed))
    assert all(shafts.contains(shapely.Point(p)) for p in sealed_xy)
    # 64 incidents x 200 occupants: placed uniformly over all walkable floor, about
    # 200 * 64 * sealed / floor (some 80) would stand in the shafts; none may.
    floor = (~grid.blocks_occupants & grid.inside & (grid.exit_id < 0)).sum()
    assert 200 * 64 * grid.sealed.sum() / floor > 40
    sim = Simulator((grid, nav), config=SimConfig(occupants=200), n_envs=64, seed=3)
    sim.reset()
    for i in range(64):
        rc = grid.world_to_cell(sim.occupants(i)["xy"])
        assert not grid.sealed[rc[:, 0], rc[:, 1]].any()
        assert grid.walkable[rc[:, 0], rc[:, 1]].all()


def test_the_office_evaluates(office_ifc, tmp_path, run_cli):
    out = tmp_path / "report"
    res = run_cli(
        "evaluate",
        office_ifc,
        "--runs",
        "4",
        "--shooter",
        "greedy",
        "--out",
        out,
        "--quiet",
        "--hiding-usage",
        "meeting",
    )
    assert res.code == 0, res.err
    summary = json.loads((out / "results.json").read_text())["variants"][0]
    assert set(summary["exits_used"]) <= {"main-entrance", "fire-exit-east", "office-2"}
    assert summary["metrics"]["sheltered_rate"]["mean"] >= 0.0
    report = (out / "report.md").read_text()
    assert "sealed region" in report and "This plan failed" not in report
