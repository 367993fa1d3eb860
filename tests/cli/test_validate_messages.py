"""What ``validate`` says where: no YAML key path for a plugin format's file; the door that traps, and when.

A plugin's file has no ``occupants.count``: the plan checks' key paths are of the plan's YAML
form, so for a file a plugin's loader read they name no place (its own findings keep theirs).
A room cut off once a door closes names the obstacle that closes the door and the time it does,
not a piece of the element that touches the opening from the start.
"""

from __future__ import annotations

import dataclasses
import json

import pytest
from shapely.geometry import box

from asi_design.core.diagnostics import issue
from asi_design.elements import ElementResult, ElementType, Param
from asi_design.elements.registry import ELEMENT_TYPES
from asi_design.io.registry import LOADERS, Loader, register_loader
from asi_design.plan import Obstacle
from tests.conftest import SMALL_PLAN_YAML, build_small_plan


@pytest.fixture
def crowded_format():
    """A format no built-in reads (``.crowd``): the small box with 50 occupants (IBC: 14) and a finding of its own."""

    def read(path, **options):
        plan = build_small_plan()
        note = issue("F120", "header line 1", "no occupant count in the file; 50 assumed")
        return dataclasses.replace(plan, occupant_count=50, source=str(path), provenance=(note,))

    register_loader(Loader(name="crowd", suffixes=(".crowd",), read=read))
    yield
    LOADERS.unregister("crowd")


def test_a_plugin_format_gets_no_yaml_key_paths(run_cli, tmp_path, crowded_format):
    path = tmp_path / "box.crowd"
    path.write_text("crowd 1\n", encoding="utf-8")
    res = run_cli("validate", path, "--json")
    assert res.code == 0, res.err
    by_code = {i["code"]: i for i in json.loads(res.out)["issues"]}
    assert by_code["P192"]["where"] == "" and "50 occupants exceed" in by_code["P192"]["message"]
    assert by_code["F120"]["where"] == "header line 1"  # the loader's own place stays
    text = run_cli("validate", path, "--quiet")
    assert "  [P192] 50 occupants exceed" in text.out and "occupants.count" not in text.out


def test_a_yaml_plan_keeps_its_key_paths(run_cli, tmp_path):
    path = tmp_path / "box.yaml"
    path.write_text(SMALL_PLAN_YAML.replace("occupants: {count: 10}", "occupants: {count: 50}"), encoding="utf-8")
    res = run_cli("validate", path, "--quiet")
    assert res.code == 0 and "  [P192] occupants.count: 50 occupants exceed" in res.out, res.out


def _security_door(plan, p):
    """A 1.2 m leaf across the door that shuts at ``close_at``, and a frame piece beside it there from the start."""
    x, y = p["at"]
    frame = Obstacle(
        area=box(x - 0.2, y - 0.9, x + 0.2, y - 0.45),  # overlaps the opening's edge by 5 cm
        kind="door frame",
        blocks_shooter=True,
        blocks_occupants=True,
        blocks_sight=True,
    )
    leaf = Obstacle(
        area=box(x - 0.2, y - 0.6, x + 0.2, y + 0.6),
        kind="security door",
        blocks_shooter=True,
        blocks_occupants=True,
        blocks_sight=True,
        active_after=p["close_at"],
    )
    return ElementResult(obstacles=(frame, leaf))


@pytest.fixture
def security_door():
    etype = ElementType(
        kind="security_door",
        description="a door that shuts at a set time",
        build=_security_door,
        params=(Param(name="at", type="point"), Param(name="close_at", default=30.0, min=0.0, max=300.0, unit="s")),
        blocks_shooter=True,
        blocks_occupants=True,
        blocks_sight=True,
    )
    ELEMENT_TYPES.register("security_door", etype)
    yield
    ELEMENT_TYPES.unregister("security_door")


_TWO_ROOMS = """\
asi_layout: 1
name: Two rooms, one way out
footprint:
  outline: [[0, 0], [20, 0], [20, 10], [0, 10]]
walls:
  - [[10, 0], [10, 10]]
doors:
  - {at: [10, 5], width: 1.0}
exits:
  - {id: entrance, role: main_entrance, at: [0, 5], width: 2.0}
hiding_places:
  - {id: hide-1, area: [[2, 8], [4, 8], [4, 9.5], [2, 9.5]], capacity: 5}
occupants: {count: 10}
elements:
  - {kind: security_door, at: [10, 5], close_at: 30}
"""


def test_the_trapped_room_warning_names_the_leaf_and_its_time(run_cli, tmp_path, security_door):
    """The east room's one door shuts at 30 s: whoever is still in there is trapped from then."""
    plan = _TWO_ROOMS
    path = tmp_path / "door.yaml"
    path.write_text(plan, encoding="utf-8")
    res = run_cli("validate", path, "--json")
    assert res.code == 0, res.err
    (trapped,) = [i for i in json.loads(res.out)["issues"] if i["code"] == "W311"]
    assert "from 30 s" in trapped["message"] and "is still inside then is trapped" in trapped["message"]
    assert "closed by security door from 30 s" in trapped["message"], trapped["message"]
    assert "door frame" not in trapped["message"]


def test_a_hiding_room_read_as_a_speck_says_so_not_no_door(run_cli, tmp_path):
    """An IFC room whose footprint came in as a 10 x 10 cm speck (inside a wall) where the model
    records 220.8 m2: validate names the footprint and the recorded area, twice (the reader's F132
    and the W211 of the hiding place), not a missing door."""
    import ifcopenshell.api.pset

    from tests.io.ifc_models import ModelBuilder

    b = ModelBuilder()
    st = b.storey("Ground", 0.0)
    south, *_ = b.box_walls(st, 0, 0, 10, 8)
    inner = b.wall(st, (5, 0.25), (5, 7.75), name="Inner", thickness=0.3)
    b.door(st, wall=south, offset=2.0, width=1.0, name="Front")
    b.door(st, wall=inner, offset=6.0, width=0.9, name="Inner door")
    speck = b.space(st, "140", (4.8, 3.95, 4.9, 4.05), long_name="Open Office")
    pset = ifcopenshell.api.pset.add_pset(b.f, product=speck, name="PSet_Revit_Dimensions")
    ifcopenshell.api.pset.edit_pset(b.f, pset=pset, properties={"Area": 220.8})
    res = run_cli("validate", b.write(tmp_path / "speck.ifc"), "--hiding-space", "Open Office", "--quiet")
    assert res.code == 2, res.out + res.err
    f132 = next(line for line in res.out.splitlines() if "[F132]" in line)
    w211 = next(line for line in res.out.splitlines() if "[W211]" in line)
    assert (
        f"[F132] IfcSpace {speck.GlobalId}: room 'Open Office' (140) has a footprint of 0.01 m2 (the model "
        "records 220.8 m2 in PSet_Revit_Dimensions.Area), 100% less; read from IfcExtrudedAreaSolid of " in f132
    )
    assert "[W211] hiding_places[0]: hiding place 'hide-open-office' near (4.85, 4.00) cannot be reached" in w211
    assert "its footprint, 0.01 m2, holds no cell of the 0.25 m grid; room 'Open Office' (140) has a " in w211
    assert "no door into it" not in res.out
