"""YAML format 2, a building of storeys and stairs: reading, units, writing, round trips, errors.

A building file is read into :class:`~asi_design.plan.building.Building` and composed into the
one plan the simulator reads; format 1 files read as they always did. Every mistake is one line
naming the file and the key path in it, including those only ``compose`` can find.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from shapely.geometry import box

from asi_design.core.errors import GeometryError, PlanError, PlanFormatError
from asi_design.io._yaml_safe import load_yaml_data
from asi_design.io.registry import load_plan, save_plan
from asi_design.io.yaml_plan import parse_plan, read_yaml
from asi_design.plan.building import RISER, TREAD, Building, Stair, Storey, compose
from asi_design.plan.floorplan import MAIN_ENTRANCE, Door, Exit, FloorPlan, Spawn, Wall
from tests.conftest import SMALL_PLAN_YAML, build_small_plan

ROOT = Path(__file__).resolve().parents[2]
OFFICE = ROOT / "examples" / "three_storey_office.yaml"

# A two-storey building: the ground floor has both exits, the first floor is left by the stair.
TWO = """\
asi_layout: 2
name: Two
units: m
wall_thickness: {exterior: 0.3, interior: 0.15}
storeys:
  - id: ground
    elevation: 0
    footprint: {outline: [[0, 0], [24, 0], [24, 12], [0, 12]]}
    walls: [[[18, 0], [18, 12]]]
    doors: [{at: [18, 6], width: 1.2}]
    exits:
      - {id: entrance, role: main_entrance, at: [0, 6], width: 2.0}
      - {id: stair-door, at: [21, 0], width: 1.0}
    occupants: {count: 20}
  - id: first
    name: First floor
    elevation: 3.5
    footprint: {outline: [[0, 0], [24, 0], [24, 12], [0, 12]]}
    walls: [[[18, 0], [18, 12]]]
    doors: [{at: [18, 6], width: 1.2}]
    occupants: {count: 15}
stairs:
  - id: stair
    storeys: [ground, first]
    footprint: [[18.5, 1], [23.5, 1], [23.5, 11], [18.5, 11]]
    width: 1.2
"""


def _write(tmp_path: Path, text: str, name: str = "b.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _two(tmp_path: Path, *edits: str) -> Path:
    """:data:`TWO` written with each ``old, new`` pair of ``edits`` replaced once."""
    text = TWO
    for old, new in zip(edits[::2], edits[1::2]):
        assert old in text, old
        text = text.replace(old, new, 1)
    return _write(tmp_path, text)


def _flight_length(rise: float, riser: float = RISER, tread: float = TREAD) -> float:
    return math.hypot(rise * tread / riser, rise)


# ---------------------------------------------------------------------- reading
def test_the_three_storey_example_reads_into_a_composed_building():
    plan = read_yaml(OFFICE)
    assert plan.source == str(OFFICE) and plan.building is not None and plan.building.source == str(OFFICE)
    assert plan.name == "Three-storey office" and plan.storeys == 3
    assert [(lv.id, lv.name, lv.elevation) for lv in plan.levels] == [
        ("0", "Ground floor", 0.0),
        ("1", "First floor", 3.5),
        ("2", "Second floor", 7.0),
    ]
    # side by side on the sheet, 4 m apart: x offsets 0, 34, 68
    assert [lv.offset for lv in plan.levels] == [(0.0, 0.0), (34.0, 0.0), (68.0, 0.0)]
    assert [f.id for f in plan.flights] == ["west:0-1", "west:1-2", "east:0-1", "east:1-2"]
    assert all(f.width == 1.2 and f.rise == 3.5 for f in plan.flights)
    assert plan.flights[0].length == pytest.approx(6.5074, abs=1e-4)
    assert plan.flights[0].length == pytest.approx(_flight_length(3.5))
    assert [e.id for e in plan.exits] == ["main", "e-west", "e-east"]
    assert plan.entrance is not None and plan.entrance.id == "main"
    assert plan.occupant_count == 300 and [lv.occupant_count for lv in plan.levels] == [100, 100, 100]
    assert plan.area == pytest.approx(1800.0)
    assert plan.shooter_spawn == Spawn(center=(15.0, 2.5), size=(4.0, 4.0))
    ground, first, _ = plan.building.storeys
    assert ground.plan.exterior_thickness == 0.3 and ground.plan.interior_thickness == 0.15
    assert first.plan.exits == () and [d.id for d in first.plan.doors] == ["west-1", "east-1"]
    assert plan.building.stairs[0].footprint.equals(box(0.3, 6, 3.9, 14))
    assert (plan.building.stairs[0].riser, plan.building.stairs[0].tread) == (RISER, TREAD)


def test_storey_ids_may_be_whole_numbers_and_stairs_name_them_so():
    plan = read_yaml(OFFICE)
    assert plan.building is not None
    assert [s.id for s in plan.building.storeys] == ["0", "1", "2"]
    assert plan.building.stairs[1].storeys == ("0", "1", "2")


def test_units_apply_to_every_length_of_a_building(tmp_path):
    cm = """\
asi_layout: 2
name: In centimetres
units: cm
wall_thickness: 30
storeys:
  - id: g
    elevation: 0
    footprint: {outline: [[0, 0], [2400, 0], [2400, 1200], [0, 1200]]}
    exits: [{id: entrance, role: main_entrance, at: [0, 600], width: 200}]
    shooter_spawn: {center: [300, 600], size: 400}
  - id: u
    elevation: 320
    wall_thickness: {interior: 10}
    footprint: {outline: [[0, 0], [2400, 0], [2400, 1200], [0, 1200]]}
stairs:
  - {id: s, storeys: [g, u], footprint: [[1850, 100], [2350, 100], [2350, 1100], [1850, 1100]], width: 110,
     riser: 16, tread: 30, landing: 120}
"""
    plan = read_yaml(_write(tmp_path, cm))
    assert plan.building is not None
    g, u = plan.building.storeys
    assert u.elevation == 3.2
    assert (g.plan.exterior_thickness, g.plan.interior_thickness) == (0.3, 0.3)
    # a storey's own wall_thickness replaces only what it gives; the rest is the building's
    assert (u.plan.exterior_thickness, u.plan.interior_thickness) == (0.3, 0.1)
    st = plan.building.stairs[0]
    assert (st.width, st.riser, st.tread, st.landing) == (1.1, 0.16, 0.3, 1.2)
    assert st.footprint.equals(box(18.5, 1, 23.5, 11))
    (f,) = plan.flights
    assert f.length == pytest.approx(_flight_length(3.2, 0.16, 0.3) + 1.2)
    assert plan.shooter_spawn == Spawn(center=(3.0, 6.0), size=(4.0, 4.0))
    assert g.plan.occupant_count == 100 and u.plan.occupant_count == 100  # format 1's default, per storey


def test_a_ramp(tmp_path):
    plan = read_yaml(_two(tmp_path, "    width: 1.2\n", "    width: 1.5\n    slope: 0.0833\n"))
    (f,) = plan.flights
    assert f.kind == "ramp" and f.width == 1.5
    assert f.length == pytest.approx(math.hypot(3.5 / 0.0833, 3.5))


def test_without_a_spawn_the_default_square_goes_on_the_storey_of_the_main_entrance(tmp_path):
    plan = read_yaml(_two(tmp_path))
    assert plan.building is not None
    ground, first = plan.building.storeys
    assert first.plan.shooter_spawn is None
    assert ground.plan.shooter_spawn is not None and plan.shooter_spawn == ground.plan.shooter_spawn
    # the 4 x 4 m square against the west wall's inner face, centred on the entrance at (0, 6)
    assert plan.shooter_spawn.center == pytest.approx((0.3 + 0.05 + 2.0, 6.0))
    assert plan.shooter_spawn.size == (4.0, 4.0)


def test_load_plan_reads_a_building_too():
    assert load_plan(OFFICE).to_dict() == read_yaml(OFFICE).to_dict()


# ---------------------------------------------------------------------- one storey, format 1
def test_format_1_reads_as_before(small_yaml):
    plan = read_yaml(small_yaml)
    assert plan == build_small_plan()
    assert plan.levels == () and plan.flights == () and plan.building is None
    assert plan.to_dict()["asi_layout"] == 1


def _as_format_2(text: str, *, name: str | None = "Small box") -> str:
    """A format-1 plan's body as the one storey of a format-2 file."""
    body = text.split("footprint:", 1)[1]
    storey = "footprint:" + body
    indented = "".join(f"    {ln}\n" if ln else "\n" for ln in storey.splitlines())
    head = "asi_layout: 2\n" + (f"name: {name}\n" if name else "") + "units: m\n"
    return head + "storeys:\n  - id: only\n    elevation: 0\n" + indented


def test_a_one_storey_building_is_the_format_1_plan(tmp_path, small_yaml):
    text = _as_format_2(SMALL_PLAN_YAML)
    plan = read_yaml(_write(tmp_path, text))
    assert plan == read_yaml(small_yaml) == build_small_plan()
    assert plan.levels == () and plan.to_dict() == build_small_plan().to_dict()
    assert plan.fingerprint() == build_small_plan().fingerprint()
    # and it is written back as format 1
    out = save_plan(plan, tmp_path / "again.yaml")
    assert out.read_text().splitlines()[:2] == [
        "# Small box: asi-design floor plan, format 1, lengths in metres",
        "asi_layout: 1",
    ]


def test_a_one_storey_building_without_a_name_takes_the_file_name(tmp_path):
    plan = read_yaml(_write(tmp_path, _as_format_2(SMALL_PLAN_YAML, name=None), "annex.yaml"))
    assert plan.name == "annex"


# ---------------------------------------------------------------------- writing
def _hand_built() -> FloorPlan:
    """A building made in code, the way a generator would: a ramp with a landing, a stair of other steps."""

    def storey(k: int, *, exits: tuple[Exit, ...] = (), spawn: Spawn | None = None) -> FloorPlan:
        return FloorPlan(
            name=f"s{k}",
            outline=box(0, 0, 20, 10),
            walls=(Wall(path=((15, 0), (15, 10)), thickness=0.2),),
            doors=(Door(at=(15, 5), width=1.0, id=f"door-{k}"),),
            exits=exits,
            occupant_count=10 * (k + 1),
            shooter_spawn=spawn,
        )

    ground = storey(
        0,
        exits=(Exit(id="front", role=MAIN_ENTRANCE, at=(0, 5), width=2.0), Exit(id="back", at=(17, 0), width=1.0)),
        spawn=Spawn(center=(3, 5), size=(4, 3)),
    )
    return compose(
        Building(
            name="Hand built",
            storeys=(
                Storey(id="g", plan=ground, name="Ground"),
                Storey(id="m", plan=storey(1), elevation=2.75),
                Storey(id="t", plan=storey(2), elevation=6.0, name="Top"),
            ),
            stairs=(
                Stair(
                    id="ramp", storeys=("g", "m"), footprint=box(15.5, 1, 19.5, 9), width=1.5, slope=0.1, landing=2.0
                ),
                Stair(
                    id="steps", storeys=("m", "t"), footprint=box(15.5, 1, 19.5, 9), width=1.1, riser=0.15, tread=0.3
                ),
            ),
        )
    )


@pytest.mark.parametrize("make", [_hand_built, lambda: read_yaml(OFFICE)], ids=["hand-built", "example"])
def test_a_building_round_trips_through_format_2(tmp_path, make):
    plan = make()
    out = save_plan(plan, tmp_path / "written.yaml")
    lines = out.read_text(encoding="utf-8").splitlines()
    assert lines[0] == f"# {plan.name}: asi-design building of 3 storeys, format 2, lengths in metres"
    assert lines[1] == "asi_layout: 2"
    back = load_plan(out)
    assert back.to_dict() == plan.to_dict()
    assert back.fingerprint() == plan.fingerprint()
    assert back.levels == plan.levels
    assert [(f.id, f.length, f.width) for f in back.flights] == [(f.id, f.length, f.width) for f in plan.flights]


def test_what_the_writer_writes_for_stairs_and_ramps(tmp_path):
    data = _hand_built().to_dict()
    assert data["stairs"] == [
        {
            "id": "ramp",
            "storeys": ["g", "m"],
            "footprint": [[19.5, 1.0], [19.5, 9.0], [15.5, 9.0], [15.5, 1.0]],
            "width": 1.5,
            "slope": 0.1,
            "landing": 2.0,
        },
        {
            "id": "steps",
            "storeys": ["m", "t"],
            "footprint": [[19.5, 1.0], [19.5, 9.0], [15.5, 9.0], [15.5, 1.0]],
            "width": 1.1,
            "riser": 0.15,
            "tread": 0.3,
        },
    ]
    assert [(s["id"], s.get("name"), s["elevation"]) for s in data["storeys"]] == [
        ("g", "Ground", 0.0),
        ("m", None, 2.75),
        ("t", "Top", 6.0),
    ]


def test_a_building_written_as_usd_reads_back_the_same(tmp_path):
    plan = read_yaml(OFFICE)
    back = load_plan(save_plan(plan, tmp_path / "office.usda"))
    assert back.fingerprint() == plan.fingerprint() and back.to_dict() == plan.to_dict()
    assert [lv.id for lv in back.levels] == ["0", "1", "2"] and len(back.flights) == 4


def test_convert_writes_a_building_to_usd_and_back(run_cli, tmp_path):
    usd = tmp_path / "office.usda"
    assert run_cli("convert", OFFICE, usd).code == 0
    again = tmp_path / "again.yaml"
    assert run_cli("convert", usd, again).code == 0
    assert read_yaml(again).fingerprint() == read_yaml(OFFICE).fingerprint()


# ---------------------------------------------------------------------- errors
ERRORS = [
    # the same mistakes as in format 1, with the storey's index in front
    (
        "exit-width",
        "{id: stair-door, at: [21, 0], width: 1.0}",
        "{id: stair-door, at: [21, 0], width: -1.0}",
        "storeys[0].exits[1].width",
        "expected a positive width, got -1.0",
    ),
    (
        "unknown-storey-key",
        "    name: First floor\n",
        "    name: First floor\n    elevaton: 3\n",
        "storeys[1].elevaton",
        "unknown key 'elevaton' (did you mean 'elevation'?)",
    ),
    (
        "unknown-top-key",
        "units: m\n",
        "units: m\nstorys: []\n",
        "storys",
        "unknown key 'storys' (did you mean 'storeys' or 'stairs'?)",
    ),
    (
        "unknown-stair-key",
        "    width: 1.2\n",
        "    width: 1.2\n    widht: 1.2\n",
        "stairs[0].widht",
        "unknown key 'widht' (did you mean 'width'?)",
    ),
    (
        "missing-elevation",
        "    elevation: 3.5\n",
        "",
        "storeys[1].elevation",
        "missing required key (the floor's height above the building's datum, e.g. 0 or 3.5)",
    ),
    (
        "elevation-string",
        "    elevation: 3.5\n",
        "    elevation: high\n",
        "storeys[1].elevation",
        "expected an elevation (a number), got a string ('high')",
    ),
    (
        "missing-storey-id",
        "  - id: first\n",
        "  -\n",
        "storeys[1].id",
        "missing required key (the storey's id, e.g. ground or 1)",
    ),
    (
        "no-storeys",
        None,
        "asi_layout: 2\nstoreys: []\n",
        "storeys",
        "expected a list of storeys (one or more), got a list of 0",
    ),
    ("storeys-missing", None, "asi_layout: 2\nname: x\n", "storeys", "missing required key (a list of storeys)"),
    (
        "stairs-not-a-list",
        "stairs:\n",
        "stairs: 5\nxstairs:\n",
        "stairs",
        "expected a list of stairs, got a number (5)",
    ),
    (
        "stair-width",
        "    width: 1.2\n",
        "    width: 0\n",
        "stairs[0].width",
        "expected a positive width, got 0",
    ),
    (
        "stair-footprint-points",
        "[[18.5, 1], [23.5, 1], [23.5, 11], [18.5, 11]]",
        "[[18.5, 1], [23.5, 1]]",
        "stairs[0].footprint",
        "needs at least 3 distinct corners, got 2",
    ),
    (
        "stair-footprint-crosses-itself",
        "[[18.5, 1], [23.5, 1], [23.5, 11], [18.5, 11]]",
        "[[18.5, 1], [23.5, 11], [23.5, 1], [18.5, 11]]",
        "stairs[0].footprint",
        "the footprint crosses itself or encloses no area; expected a simple polygon",
    ),
    (
        "slope-too-steep",
        "    width: 1.2\n",
        "    width: 1.2\n    slope: 1.5\n",
        "stairs[0].slope",
        "expected a ramp's rise over run, above 0 and at most 1, got 1.5",
    ),
    (
        "ramp-with-riser",
        "    width: 1.2\n",
        "    width: 1.2\n    slope: 0.08\n    riser: 0.17\n",
        "stairs[0].riser",
        "a ramp (slope:) has no steps; give slope for a ramp, or riser and tread for a stair",
    ),
    (
        "negative-landing",
        "    width: 1.2\n",
        "    width: 1.2\n    landing: -1\n",
        "stairs[0].landing",
        "expected a length >= 0, got -1",
    ),
    # what only the building as a whole can get wrong
    (
        "stair-names-no-storey",
        "storeys: [ground, first]",
        "storeys: [ground, frist]",
        "stairs[0].storeys[1]",
        "no storey 'frist' (did you mean 'first'?)",
    ),
    (
        "stair-joins-one-storey",
        "storeys: [ground, first]",
        "storeys: [ground]",
        "stairs[0].storeys",
        "joins 1 storey; a stair joins two or more",
    ),
    (
        "stair-repeats-a-storey",
        "storeys: [ground, first]",
        "storeys: [ground, first, ground]",
        "stairs[0].storeys[2]",
        "storey 'ground' is listed twice; a stair joins different storeys",
    ),
    (
        "storey-id-repeats",
        "  - id: first\n",
        "  - id: ground\n",
        "storeys[1].id",
        "storey id 'ground' is also storeys[0]'s; storey ids are unique in a building",
    ),
    (
        "stair-id-repeats",
        "    width: 1.2\n",
        "    width: 1.2\n  - {id: stair, storeys: [ground, first], footprint: [[1, 1], [3, 1], [3, 5]], width: 1}\n",
        "stairs[1].id",
        "stair id 'stair' is also stairs[0]'s; stair ids are unique in a building",
    ),
    (
        "no-main-entrance",
        "role: main_entrance, ",
        "",
        "storeys",
        "no exit on any storey has role: main_entrance; expected exactly one main entrance in the building",
    ),
    (
        "elements-not-in-metres",
        "units: m\n",
        "units: cm\n",
        "storeys[1].elements",
        "design element parameters are read as metres, but this plan is in cm; convert the plan to units: m "
        "to use elements",
    ),
    (
        "element-without-kind",
        "    occupants: {count: 15}\n",
        "    occupants: {count: 15}\n    elements: [{at: [1, 1]}]\n",
        "storeys[1].elements[0].kind",
        "missing required key (the element type, e.g. wing_wall)",
    ),
    (
        "format-1-keys-under-format-2",
        None,
        "asi_layout: 2\nfootprint: {outline: [[0, 0], [9, 0], [9, 9]]}\nexits: []\n",
        "asi_layout",
        "format 2 is a building: its storeys: list holds each storey's footprint, exits, ...; this file has "
        "them at the top level (write asi_layout: 1 for one storey)",
    ),
    (
        "newer-version",
        "asi_layout: 2",
        "asi_layout: 3",
        "asi_layout",
        "format version 3 is newer than this asi-design supports (2)",
    ),
    ("older-version", "asi_layout: 2", "asi_layout: 0", "asi_layout", "unknown format version 0; expected 1"),
]


GEOMETRY = {"stair-footprint-points", "stair-footprint-crosses-itself"}  # the rest are format errors


@pytest.mark.parametrize(("case", "old", "new", "where", "message"), ERRORS, ids=[e[0] for e in ERRORS])
def test_each_mistake_is_one_line_naming_the_file_and_key_path(tmp_path, case, old, new, where, message):
    if old is None:
        path = _write(tmp_path, new)
    else:
        text = TWO
        if where == "storeys[1].elements":  # give the upper storey an element, then change the units
            text = TWO.replace(
                "    occupants: {count: 15}\n", "    occupants: {count: 15}\n    elements: [{kind: wing_wall}]\n"
            )
        assert old in text, old
        path = _write(tmp_path, text.replace(old, new, 1))
    with pytest.raises(PlanError) as ei:
        read_yaml(path)
    err = ei.value
    assert type(err) is (GeometryError if case in GEOMETRY else PlanFormatError)
    assert (err.path, err.where, err.message) == (str(path), where, message)
    assert str(err) == f"{path}: {where}: {message}" and "\n" not in str(err)


def test_a_storey_whose_outline_crosses_itself_is_named_before_stairs_are_laid_on_it(tmp_path):
    path = _two(
        tmp_path,
        "    elevation: 3.5\n    footprint: {outline: [[0, 0], [24, 0], [24, 12], [0, 12]]}",
        "    elevation: 3.5\n    footprint: {outline: [[0, 0], [24, 12], [24, 0], [0, 12]]}",
    )
    with pytest.raises(GeometryError) as ei:
        read_yaml(path)
    assert (
        str(ei.value)
        == f"{path}: storeys[1].footprint.outline: outline crosses itself near (12, 6); expected a simple polygon"
    )


def test_ids_repeated_across_storeys_are_named_at_their_key_path(tmp_path):
    path = _two(
        tmp_path,
        "    occupants: {count: 15}\n",
        "    occupants: {count: 15}\n    hiding_places: [{id: stair-door, area: [[1, 1], [3, 1], [3, 3]]}]\n",
    )
    with pytest.raises(GeometryError) as ei:
        read_yaml(path)
    assert str(ei.value) == (
        f"{path}: storeys[1].hiding_places[0].id: duplicate id 'stair-door' (also used at storeys[0].exits[1].id); "
        "ids must be unique"
    )


# what compose finds, located on the file (its messages name the building and the stair)
COMPOSE_ERRORS = [
    (
        "footprint-off-the-floor",
        ("[[18.5, 1], [23.5, 1], [23.5, 11], [18.5, 11]]", "[[30, 1], [35, 1], [35, 11], [30, 11]]"),
        "stairs[0]",
        "building 'Two', stair 'stair': its footprint lies outside storey 'ground''s floor",
    ),
    (
        "same-elevation",
        ("    elevation: 3.5\n", "    elevation: 0\n"),
        "stairs[0]",
        "building 'Two', stair 'stair': joins storeys at the same elevation; a stair climbs",
    ),
    (
        "two-spawns",
        ("    occupants: {count: 15}\n", "    occupants: {count: 15}\n    shooter_spawn: {center: [5, 6]}\n")
        + ("    occupants: {count: 20}\n", "    occupants: {count: 20}\n    shooter_spawn: {center: [5, 6]}\n"),
        None,
        "building 'Two': shooter_spawn on storeys ['ground', 'first']; give it on one storey",
    ),
    (
        "riser-too-high",
        ("    width: 1.2\n", "    width: 1.2\n    riser: 0.4\n"),
        "stairs[0]",
        "building 'Two', stair 'stair': riser 0.4 m, tread 0.279 m are not a stair's",
    ),
    (
        "elements-on-a-storey",
        (
            "    occupants: {count: 15}\n",
            "    occupants: {count: 15}\n    elements: [{kind: wing_wall, at: [5, 6], length: 2.0, angle: 90}]\n",
        ),
        None,
        "building 'Two': design elements on storeys ['first']; elements are applied to one-storey plans only so "
        "far (evaluate the storey alone with --storey)",
    ),
]


@pytest.mark.parametrize(
    ("edits", "where", "message"), [e[1:] for e in COMPOSE_ERRORS], ids=[e[0] for e in COMPOSE_ERRORS]
)
def test_what_compose_refuses_names_the_file(tmp_path, edits, where, message):
    path = _two(tmp_path, *edits)
    for read in (read_yaml, load_plan):
        with pytest.raises(PlanError) as ei:
            read(path)
        assert (ei.value.where, ei.value.message) == (where, message)
        assert str(ei.value) == f"{path}: {where + ': ' if where else ''}{message}"
    with pytest.raises(PlanError) as ei:  # parse_plan on data locates it too
        parse_plan(load_yaml_data(path), path=path)
    assert ei.value.path == str(path)


def test_a_building_of_one_storey_may_have_elements(tmp_path):
    text = _as_format_2(SMALL_PLAN_YAML) + "    elements: [{kind: wing_wall, at: [15, 5], length: 2.0, angle: 90}]\n"
    plan = read_yaml(_write(tmp_path, text))
    assert [(el.kind, dict(el.params)) for el in plan.elements] == [
        ("wing_wall", {"at": [15, 5], "length": 2.0, "angle": 90})
    ]


def test_the_messages_docs_formats_md_quotes(tmp_path):
    """docs/formats.md, "Buildings", quotes two messages; they are what the reader says."""
    docs = (ROOT / "docs" / "formats.md").read_text(encoding="utf-8")
    wide = "storeys[1].exits[0].width: expected a positive width, got -1.0"
    typo = "stairs[0].storeys[2]: no storey 'thrid' (did you mean 'third'?)"
    assert f"`{wide}`" in docs and f"`{typo}`" in docs
    upper = "    exits: [{id: balcony, at: [24, 6], width: -1.0}]\n    occupants: {count: 15}\n"
    path = _two(tmp_path, "    occupants: {count: 15}\n", upper)
    with pytest.raises(PlanFormatError) as ei:
        read_yaml(path)
    assert str(ei.value) == f"{path}: {wide}"
    third = TWO.replace("storeys: [ground, first]", "storeys: [ground, first, thrid]").replace(
        "stairs:\n",
        "  - {id: third, elevation: 7, footprint: {outline: [[0, 0], [24, 0], [24, 12], [0, 12]]}}\nstairs:\n",
    )
    path = _write(tmp_path, third, "third.yaml")
    with pytest.raises(PlanFormatError) as ei:
        read_yaml(path)
    assert str(ei.value) == f"{path}: {typo}"


def test_the_stair_to_blame_is_named_by_its_index(tmp_path):
    east = "[[26.1, 6], [29.7, 6], [29.7, 14], [26.1, 14]]"
    text = OFFICE.read_text(encoding="utf-8")
    assert east in text
    path = _write(tmp_path, text.replace(east, "[[40, 6], [45, 6], [45, 14], [40, 14]]"))
    with pytest.raises(PlanError) as ei:
        read_yaml(path)
    assert str(ei.value) == (
        f"{path}: stairs[1]: building 'Three-storey office', stair 'east': its footprint lies outside storey '0''s floor"
    )


# ---------------------------------------------------------------------- elevators
LIFT = """elevators:
  - id: lift
    storeys: [ground, first]
    footprint: [[10, 8], [12, 8], [12, 10], [10, 10]]
"""


def test_an_elevator_is_a_solid_shaft_on_each_storey_and_round_trips(tmp_path):
    path = _write(tmp_path, TWO + LIFT)
    plan = read_yaml(path)
    (lift,) = plan.building.elevators
    assert lift.storeys == ("ground", "first") and lift.footprint.area == pytest.approx(4.0)
    shafts = [o for o in plan.obstacles if o.kind == "elevator"]
    assert sorted(round(o.area.bounds[0] - lv.offset[0], 6) for o, lv in zip(shafts, plan.levels)) == [10.0, 10.0]
    assert all(o.blocks_occupants and o.blocks_shooter and o.blocks_sight for o in shafts)
    assert len(plan.flights) == 1  # the stair's only: nobody rides the lift
    plain = read_yaml(_write(tmp_path, TWO, "plain.yaml"))
    assert plan.fingerprint() != plain.fingerprint() and len(plan.obstacles) == len(plain.obstacles) + 2
    again = tmp_path / "again.yaml"
    save_plan(plan, again)
    back = read_yaml(again)
    assert back.fingerprint() == plan.fingerprint() and back.building.elevators == plan.building.elevators


@pytest.mark.parametrize(
    ("old", "new", "where", "message"),
    [
        (
            "storeys: [ground, first]\n    footprint: [[10",
            "storeys: [ground, roof]\n    footprint: [[10",
            "elevators[0].storeys[1]",
            "no storey 'roof'",
        ),
        ("[[10, 8], [12, 8], [12, 10], [10, 10]]", "[[10, 8], [12, 8]]", "elevators[0].footprint", None),
        (
            "[[10, 8], [12, 8], [12, 10], [10, 10]]",
            "[[30, 8], [32, 8], [32, 10], [30, 10]]",
            "elevators[0]",
            "building 'Two', elevator 'lift': its footprint lies outside storey 'ground''s outline",
        ),
    ],
    ids=["unknown-storey", "too-few-corners", "off-the-storey"],
)
def test_a_bad_elevator_is_named_at_its_key_path(tmp_path, old, new, where, message):
    text = TWO + LIFT
    assert old in text
    path = _write(tmp_path, text.replace(old, new, 1))
    with pytest.raises(PlanError) as ei:
        read_yaml(path)
    assert ei.value.path == str(path) and ei.value.where == where, str(ei.value)
    if message is not None:
        assert ei.value.message.startswith(message), ei.value.message
    assert "\n" not in str(ei.value)


def test_an_open_stairwell_round_trips_through_yaml_and_usd(tmp_path):
    path = _write(tmp_path, TWO.replace("    width: 1.2\n", "    width: 1.2\n    open: true\n", 1))
    plan = read_yaml(path)
    assert [st.open for st in plan.building.stairs] == [True]
    assert plan.fingerprint() != read_yaml(_write(tmp_path, TWO, "enclosed.yaml")).fingerprint()
    for name in ("again.yaml", "again.usda"):
        save_plan(plan, tmp_path / name)
        back = load_plan(tmp_path / name)
        assert [st.open for st in back.building.stairs] == [True] and back.fingerprint() == plan.fingerprint()
    bad = _write(tmp_path, TWO.replace("    width: 1.2\n", "    width: 1.2\n    open: 2\n", 1), "bad.yaml")
    with pytest.raises(PlanError) as ei:
        read_yaml(bad)
    assert ei.value.where == "stairs[0].open"
