"""Sealed regions: a wing drawn without its doors is an error naming its rooms; a shaft is a warning.

Real IFC models have lift shafts, risers and voids between walls that no door opens into, so a
sealed region cannot simply be an error; but a wing of offices with no door to the rest of the
building would run with nobody in it and look safe. The line between them (docs/usage.md, "One
check before anything is simulated"): a room of 4 m2 or more of floor cells whose minimum rotated
rectangle has both sides over 1.2 m makes its sealed region an error (W302), unless the plan
closes the region's door itself (a security door: W301, named).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import shapely
import yaml

from asi_design.io.registry import load_plan
from asi_design.plan.floorplan import MAIN_ENTRANCE, Exit, FloorPlan, HidingPlace, Spawn, Wall
from asi_design.world.building import named_rooms
from asi_design.world.check import design_check, reachability_issues
from asi_design.world.raster import rasterize

OFFICE = Path(__file__).resolve().parents[2] / "layouts" / "office.yaml"

# A wing east of the office's south wing, x 45..63, y 0..20.5 (369 m2 outline): a corridor along
# y 9.25..11.25, three rooms south of it and four north, each with a door to the corridor, and no
# door through the old facade at x = 45 (now an interior wall).
WING_OUTLINE = [[15, 0], [63, 0], [63, 20.5], [45, 20.5], [45, 44], [60, 44], [60, 62], [0, 62], [0, 44], [15, 44]]
WING_WALLS = [
    [[45, 0], [45, 20.5]],
    [[45, 9.25], [63, 9.25]],
    [[45, 11.25], [63, 11.25]],
    [[51, 0], [51, 9.25]],
    [[57, 0], [57, 9.25]],
    [[49.5, 11.25], [49.5, 20.5]],
    [[54, 11.25], [54, 20.5]],
    [[58.5, 11.25], [58.5, 20.5]],
]
WING_DOORS = [{"at": [x, 9.25], "width": 0.9} for x in (48, 54, 60)] + [
    {"at": [x, 11.25], "width": 0.9} for x in (47, 52, 56, 61)
]
# one point inside each of the wing's seven rooms and its corridor
WING_ROOMS = [(48, 4), (54, 4), (60, 4), (47, 16), (52, 16), (56, 16), (61, 16), (55, 10.25)]


def _office(tmp_path: Path, name: str, *, outline=None, walls=(), doors=()) -> Path:
    doc = yaml.safe_load(OFFICE.read_text(encoding="utf-8"))
    if outline is not None:
        doc["footprint"]["outline"] = outline
    doc["walls"] += list(walls)
    doc["doors"] += list(doors)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


def test_a_wing_without_a_door_is_rejected_naming_its_rooms(tmp_path, run_cli):
    path = _office(tmp_path, "wing", outline=WING_OUTLINE, walls=WING_WALLS, doors=WING_DOORS)
    plan = load_plan(path)
    assert plan.area - load_plan(OFFICE).area == pytest.approx(369.0)
    res = run_cli("validate", path, "--json")
    assert res.code == 2
    doc = json.loads(res.out)
    (err,) = [i for i in doc["issues"] if i["level"] == "error"]
    assert (err["code"], err["where"]) == ("W302", "walls") and doc["ok"] is False
    x, y = err["at"]
    assert 45 < x < 63 and 0 < y < 20.5
    area = float(re.match(r"sealed region of ([\d.]+) m2 around", err["message"]).group(1))
    assert 250 < area < 369  # the wing's floor, less its walls
    # every room of the wing and its corridor, by the building graph's names and extents
    grid = rasterize(plan)
    label, names = named_rooms(grid)
    wing = {names[label[tuple(grid.world_to_cell(np.asarray(p, float)))]] for p in WING_ROOMS}
    assert len(wing) == 8 and sum(n.startswith("corridor ") for n in wing) == 1
    for name in wing:
        assert re.search(rf"\b{name} \([\d.]+ x [\d.]+ m\)", err["message"]), (name, err["message"])
    assert "with no door out: people would occupy them" in err["message"]
    # the office's own rooms are not named
    lobby = names[label[tuple(grid.world_to_cell(np.asarray((21.0, 58.0))))]]
    assert lobby not in wing and not re.search(rf"\b{lobby} \(", err["message"])
    # the text report and the refusal say the same; every simulating command refuses it
    text = run_cli("validate", path)
    assert text.code == 2 and "  [W302] walls: sealed region of" in text.out
    assert len(text.err_lines) == 1 and "holds room " in text.err_lines[0]
    # ... but not under --force: nobody is placed in sealed cells, so the simulator can run it
    check = design_check(plan)
    assert [i.code for i in check.errors] == ["W302"] and check.fatal == ()
    assert check.error() is not None and check.error(force=True) is None


def test_the_same_wing_with_a_door_validates(tmp_path, run_cli):
    door = {"at": [45, 10.25], "width": 1.0}  # the corridor's end, through the old facade
    path = _office(tmp_path, "wing-door", outline=WING_OUTLINE, walls=WING_WALLS, doors=WING_DOORS + [door])
    res = run_cli("validate", path, "--json")
    assert res.code == 0, res.out
    assert not [i for i in json.loads(res.out)["issues"] if i["code"] in ("W301", "W302")]


def test_a_one_metre_shaft_still_validates_with_a_warning(tmp_path, run_cli):
    shaft = [[[25, 16], [26, 16], [26, 17], [25, 17], [25, 16]]]  # a riser in the break room
    path = _office(tmp_path, "shaft", walls=shaft)
    res = run_cli("validate", path, "--json")
    assert res.code == 0, res.out
    doc = json.loads(res.out)
    assert doc["ok"] is True
    (sealed,) = [i for i in doc["issues"] if "sealed region" in i["message"]]
    assert (sealed["code"], sealed["level"]) == ("W301", "warning")
    x, y = sealed["at"]
    assert 25 < x < 26 and 16 < y < 17
    assert run_cli("validate", path).out.rstrip().endswith("OK")


def _box(x0: float, y0: float, w: float, h: float, angle: float = 0.0) -> tuple[tuple[float, float], ...]:
    """A closed wall path round a w x h rectangle (centre lines), turned ``angle`` degrees about (x0, y0)."""
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    return tuple(
        (round(x0 + c * x - s * y, 4), round(y0 + s * x + c * y, 4))
        for x, y in ((0, 0), (w, 0), (w, h), (0, h), (0, 0))
    )


def _hall(enclosure) -> FloorPlan:
    return FloorPlan(
        name="hall",
        outline=shapely.box(0, 0, 20, 14),
        walls=(Wall(path=enclosure),),
        exits=(Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 7), width=2.0),),
        hiding_places=(HidingPlace(id="hide-1", area=shapely.box(1, 1, 3, 3)),),
        shooter_spawn=Spawn(center=(2.5, 7)),
        occupant_count=10,
    )


@pytest.mark.parametrize(
    "enclosure, code",
    [
        (_box(10, 5, 3, 3), "W302"),  # a 3 x 3 m store room: 2.5 x 2.5 m of floor cells
        (_box(10, 5, 2, 2), "W301"),  # a 2 x 2 m lift shaft: 1.5 x 1.5 m, 2.25 m2
        (_box(8, 4, 8, 1.75), "W302"),  # 1.25 m of floor across: wide enough to use
        (_box(8, 4, 8, 1.4), "W301"),  # 7.5 m2 but 1 m across: a void between walls
        (_box(8, 1.5, 10, 1.1, 45), "W301"),  # the same void at 45 degrees: 7 x 7 m of extent, still thin
        (_box(10, 2, 6, 2, 45), "W302"),  # a room at 45 degrees
    ],
    ids=["room-3m", "shaft-2m", "wide-strip", "void", "diagonal-void", "diagonal-room"],
)
def test_the_threshold_is_area_and_both_sides_of_the_rotated_rectangle(enclosure, code):
    (sealed,) = [i for i in reachability_issues(_hall(enclosure)) if i.message.startswith("sealed region")]
    assert sealed.code == code and sealed.level == ("error" if code == "W302" else "warning")
    assert shapely.Polygon(enclosure).contains(shapely.Point(sealed.at))
    if code == "W301":
        assert "no occupants are placed there" in sealed.message and "people would occupy" not in sealed.message


def test_a_door_the_plan_closes_keeps_a_sealed_room_a_warning(tmp_path):
    """A room behind a security door closed to occupants from the start: the plan says why it is
    shut, so it is a warning naming the door (as in test_navigation); the same room with its door
    simply missing is the error."""
    text = """\
asi_layout: 1
name: security door
footprint: {outline: [[0, 0], [30, 0], [30, 10], [0, 10]]}
walls:
  - [[20, 0], [20, 10]]
doors:
  - {id: office-door, at: [20, 5], width: 1.0}
exits:
  - {id: entrance, role: main_entrance, at: [0, 5], width: 2}
hiding_places:
  - {id: hide-1, area: [[12, 6], [16, 6], [16, 9], [12, 9]]}
obstacles:
  - {kind: security_door, area: [[19.5, 4.2], [20.5, 4.2], [20.5, 5.8], [19.5, 5.8]], blocks_shooter: false,
     blocks_sight: false}
occupants: {count: 20}
"""
    path = tmp_path / "security.yaml"
    path.write_text(text, encoding="utf-8")
    (closed,) = [i for i in reachability_issues(load_plan(path)) if i.message.startswith("sealed region")]
    assert closed.code == "W301" and "'office-door', closed by security_door" in closed.message
    path.write_text(text.replace("doors:\n  - {id: office-door, at: [20, 5], width: 1.0}\n", ""), encoding="utf-8")
    (missing,) = [i for i in reachability_issues(load_plan(path)) if i.message.startswith("sealed region")]
    assert missing.code == "W302" and "with no door out" in missing.message
