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
