"""IFC models read as whole buildings: every storey with walls, joined by the model's stairs.

Built with ``ifcopenshell.api`` (:func:`tests.io.ifc_models.stair_model`), so they run on a clean
clone: two storeys and an IfcStair in an enclosure with an exit at grade and a balcony upstairs.
The Revit duplex sample (two units, a stair in each) is read too where the public samples are
(``tests/io/ifc_data.py``), and skipped where they are not.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from asi_design.core.errors import PlanError
from asi_design.io.ifc_plan import read_ifc
from asi_design.io.registry import load_plan
from asi_design.plan.diff import plan_differences
from asi_design.shooters import get_shooter
from asi_design.sim.config import SimConfig
from asi_design.sim.simulator import run_episodes
from asi_design.world.build import build_world
from tests.io.ifc_data import sample_dir
from tests.io.ifc_models import STAIR_FLIGHT, ModelBuilder, stair_model

CFG = SimConfig.preset("default", awareness=False, freeze_time=0.0, time_cap=600)


def _notes(plan, prefix: str) -> list[str]:
    return [str(n) for n in plan.provenance if str(n).startswith(prefix)]


@pytest.fixture(scope="module")
def stairs_ifc(tmp_path_factory):
    return stair_model(tmp_path_factory.mktemp("ifc") / "stairs.ifc")


@pytest.fixture(scope="module")
def building(stairs_ifc):
    return read_ifc(stairs_ifc)


@pytest.fixture(scope="module")
def world(building):
    return build_world(building)


# ---------------------------------------------------------------------- the built two-storey model
def test_both_storeys_and_the_stair_as_one_flight(building):
    """Two levels; the stair contained in Ground whose top (3.3 m) stops 0.2 m under First joins
    the two; its width is the flight's 1.3 m less 0.1 m; its length the slope of a 0.175 / 0.28 m
    stair climbing 3.5 m."""
    assert [(lv.id, lv.name, lv.elevation) for lv in building.levels] == [
        ("Ground", "Ground", 0.0),
        ("First", "First", 3.5),
    ]
    (flight,) = building.flights
    assert (flight.stair, flight.lower, flight.upper) == ("egress-stair", "Ground", "First")
    assert flight.width == pytest.approx(1.2)
    assert flight.rise == pytest.approx(3.5)
    assert flight.length == pytest.approx(math.hypot(3.5 * 0.28 / 0.175, 3.5), abs=1e-3)
    (stair,) = building.building.stairs
    assert (stair.riser, stair.tread, stair.slope) == (0.175, 0.28, None)
    x, y, _, length, width = STAIR_FLIGHT  # the flight runs north from (x, y), its width to the west
    assert stair.footprint.bounds == pytest.approx((x - width, y, x, y + length), abs=1e-3)
    (note,) = _notes(building, "stair 'egress-stair' from IfcStair 'Egress Stair': z 0.00 to 3.30 m joins Ground")
    assert "width 1.20 m (flight 1.30 m wide less 0.1 m" in note and "Pset_StairFlightCommon.RiserHeight" in note
    assert _notes(building, "building: 2 storeys (Ground (0 m), First (3.5 m)), 1 stair; exits on 'Ground'")


def test_the_enclosure_doors_are_doors_and_its_door_at_grade_an_exit(building):
    """The enclosure's inner doors (one a storey) stay doors; its door to the outside at grade is
    an exit beside the main entrance; the balcony door upstairs is no exit (a note says so)."""
    assert {d.id for d in building.doors} == {"stair-door-g", "stair-door-1"}
    assert [(e.id, e.role) for e in building.exits] == [("main-entrance", "main_entrance"), ("stair-exit", "exit")]
    ground, first = building.building.storeys
    assert [e.id for e in ground.plan.exits] == ["main-entrance", "stair-exit"] and first.plan.exits == ()
    assert _notes(building, "door 'balcony' to the outside on storey 'First' is not an exit (a balcony")
    assert ground.plan.shooter_spawn is not None and first.plan.shooter_spawn is None
    assert [s.plan.occupant_count for s in building.building.storeys] == [11, 11]  # 160 m2 / 13.94 each


def test_the_world_links_the_storeys_and_seals_none(world):
    grid, nav = world
    assert (grid.link >= 0).any()
    assert grid.sealed.sum() == 0
    reach = np.isfinite(nav.dist.min(axis=0))
    assert reach[grid.level_id == 1].any() and reach[grid.level_id == 0].any()


def test_people_upstairs_leave_by_the_stair(world):
    recs = run_episodes(world, get_shooter("none"), n_runs=2, seed=0, config=CFG)
    for rec in recs:
        assert rec.end_reason == "nobody_left"
        assert rec.storey_outcomes["First"]["evacuated"] == 11


def test_storey_option_still_reads_one_floor(stairs_ifc, building):
    """``storey=`` is the old reading: that storey alone, no levels, no flights; the ground floor
    read alone is the building's ground storey."""
    ground = read_ifc(stairs_ifc, storey="ground")
    assert ground.levels == () and ground.flights == () and ground.building is None
    assert ground.name == "stairs: Ground" and {e.id for e in ground.exits} == {"main-entrance", "stair-exit"}
    assert plan_differences(ground, building.building.storeys[0].plan) == []
    car = stairs_ifc.parent / "one.yaml"
    car.write_text("storey: First\nentrance: balcony\n", encoding="utf-8")
    first = read_ifc(stairs_ifc, sidecar=car)
    assert first.levels == () and [e.id for e in first.exits] == ["balcony"]


def test_storeys_without_a_way_out_are_left_out(tmp_path):
    """A basement no stair reaches and a roof of two gables (no ring) are left out, with notes:
    nobody could leave the one, the other is no floor."""
    plan = read_ifc(stair_model(tmp_path / "extra.ifc", extra_storeys=True))
    assert [lv.id for lv in plan.levels] == ["Ground", "First"]
    assert _notes(plan, "storey 'Basement' left out: no stair read joins it to the ground floor 'Ground'")
    assert _notes(plan, "storey 'Roof' left out: exterior walls of storey 'Roof' do not close a ring")


def test_a_model_without_stairs_reads_its_ground_floor_as_before(tmp_path):
    """Two storeys with walls but no stair: the ground floor alone, as ``storey=`` gives it, and
    a note on the storey left out."""
    b = ModelBuilder()
    g, u = b.storey("G", 0.0), b.storey("U", 3.0)
    south, *_ = b.box_walls(g, 0, 0, 8, 6, external=True)
    b.box_walls(u, 0, 0, 8, 6, names=("US", "UE", "UN", "UW"), external=True)
    b.door(g, wall=south, offset=3.0, width=1.0, name="Front", external=True)
    path = b.write(tmp_path / "nostair.ifc")
    plan = read_ifc(path)
    assert plan.levels == () and plan.fingerprint() == read_ifc(path, storey="G").fingerprint()
    assert _notes(plan, "storey 'U' left out: no stair read joins it to the ground floor 'G'")


def test_a_footprint_in_the_wall_is_clipped_to_the_floor(tmp_path):
    """A flight drawn 0.2 m into the exterior wall: its footprint is clipped to the walkable
    floor of both storeys (compose lays it there), and the width to what is left."""
    _, y, angle, length, _ = STAIR_FLIGHT
    plan = read_ifc(stair_model(tmp_path / "clip.ifc", flight=(15.9, y, angle, length, 1.3)))
    (stair,) = plan.building.stairs
    assert stair.footprint.bounds == pytest.approx((14.6, y, 15.7, y + length), abs=1e-3)
    assert stair.width == pytest.approx(1.1)
    (note,) = _notes(plan, "stair 'egress-stair'")
    assert "m2 off the storeys' walkable floor clipped" in note and "narrowed to its footprint" in note


def test_width_and_steps_from_the_model_where_given(tmp_path):
    """A clear width in the flight's property set wins over the geometry; a riser from
    NumberOfRiser where no RiserHeight is given; no tread: the 7/11 default."""
    psets = {"Pset_StairFlightCommon": {"ClearWidth": 1.0, "NumberOfRiser": 20}}
    plan = read_ifc(stair_model(tmp_path / "given.ifc", psets=psets))
    (stair,) = plan.building.stairs
    assert stair.width == 1.0 and stair.riser == 0.175 and stair.tread == 0.279
    (note,) = _notes(plan, "stair 'egress-stair'")
    assert "width 1.00 m (Pset_StairFlightCommon.ClearWidth)" in note
    assert "(rise / Pset_StairFlightCommon.NumberOfRiser; the rest the 7/11 stair)" in note


def test_a_ramp_joins_a_split_level(tmp_path):
    """An IfcRamp of one IfcRampFlight (12 m rising 1 m, ClearWidth 1.4 m) between storeys at 0 and
    1 m: a ramp of slope 1/12 and that width."""
    b = ModelBuilder()
    low, high = b.storey("Low", 0.0), b.storey("High", 1.0)
    south, *_ = b.box_walls(low, 0, 0, 20, 8, external=True)
    b.box_walls(high, 0, 0, 20, 8, names=("HS", "HE", "HN", "HW"), external=True)
    b.door(low, wall=south, offset=2.0, width=1.2, name="Front", external=True)
    b.stair(
        low,
        at=(4.0, 2.0),
        length=12.0,
        width=1.5,
        rise=1.0,
        name="Ramp",
        ramp=True,
        psets={"Pset_RampFlightCommon": {"ClearWidth": 1.4}},
    )
    plan = read_ifc(b.write(tmp_path / "ramp.ifc"))
    (flight,) = plan.flights
    assert (flight.kind, flight.lower, flight.upper, flight.width) == ("ramp", "Low", "High", 1.4)
    assert plan.building.stairs[0].slope == pytest.approx(1 / 12, abs=1e-3)
    assert flight.length == pytest.approx(math.hypot(12.0, 1.0), abs=0.01)


def test_the_sidecar_across_storeys(stairs_ifc, tmp_path):
    """The sidecar's exit names its storey (the balcony made an exit), its occupants are the
    building's, shared by floor area, a hiding place by usage is found on the storey that has
    it; a storey it names that is not read is a located error."""
    car = tmp_path / "car.yaml"
    car.write_text(
        "occupants: 31\n"
        "exits:\n  - {id: balcony-exit, at: [12.5, 10], width: 0.9, storey: First}\n"
        "hiding_places:\n  - {usage: office}\n",
        encoding="utf-8",
    )
    plan = read_ifc(stairs_ifc, sidecar=car)
    ground, first = plan.building.storeys
    assert [e.id for e in first.plan.exits] == ["balcony-exit"] and first.plan.exits[0].at == (12.5, 10.0)
    assert [s.plan.occupant_count for s in plan.building.storeys] == [16, 15]
    assert ground.plan.hiding_places == () and [h.id for h in first.plan.hiding_places] == ["hide-office"]
    car.write_text("exits:\n  - {id: x, at: [12.5, 10], width: 0.9, storey: Attic}\n", encoding="utf-8")
    with pytest.raises(PlanError) as exc:
        read_ifc(stairs_ifc, sidecar=car)
    assert str(exc.value).startswith(f"{car}: exits[0].storey: no storey 'Attic' in the building read")
    assert "\n" not in str(exc.value)


def test_hiding_names_are_looked_for_on_every_storey(stairs_ifc):
    plan = read_ifc(stairs_ifc, hiding_spaces=("Office", "Lobby"))
    assert [[h.id for h in s.plan.hiding_places] for s in plan.building.storeys] == [["hide-lobby"], ["hide-office"]]
    with pytest.raises(PlanError, match=r"stairs.ifc: no IfcSpace 'Ofice' \(did you mean 'Office'\?\) on any storey"):
        read_ifc(stairs_ifc, hiding_spaces="Ofice")


def test_validate_and_simulate_from_the_cli(stairs_ifc, run_cli):
    res = run_cli("validate", stairs_ifc)
    assert res.code == 0, res.out + res.err
    assert "on 2 storeys" in res.out and "egress-stair" in res.out and res.out.rstrip().endswith("OK")
    res = run_cli("validate", stairs_ifc, "--storey", "Ground")
    assert res.code == 0 and "storeys" not in res.out and res.out.rstrip().endswith("OK")


# ---------------------------------------------------------------------- the public duplex sample
DUPLEX = sample_dir() / "duplex.ifc"


@pytest.mark.skipif(not DUPLEX.is_file(), reason=f"public IFC sample {DUPLEX} not found (set ASI_DESIGN_IFC_DIR)")
def test_the_duplex_sample_evaluates_with_both_storeys_and_its_stairs():
    """Revit's duplex: Level 1 and Level 2 joined by the two units' stairs (IfcStair with an
    IfcStairFlight, contained in Level 1, stopping at 3.05 m under Level 2 at 3.1 m); the
    foundation and the roof are left out. People upstairs come down and out."""
    plan = load_plan(DUPLEX)
    assert [lv.id for lv in plan.levels] == ["Level 1", "Level 2"]
    assert len(plan.flights) >= 1 and all((f.lower, f.upper) == ("Level 1", "Level 2") for f in plan.flights)
    assert all(0.8 <= f.width <= 0.95 for f in plan.flights)  # 0.91 m treads less 0.1 m
    assert _notes(plan, "storey 'T/FDN' left out") and _notes(plan, "storey 'Roof' left out")
    assert plan.building.storeys[1].plan.exits == ()
    grid, nav = build_world(plan)
    assert (grid.link >= 0).any() and grid.sealed.sum() == 0
    recs = run_episodes((grid, nav), get_shooter("none"), n_runs=2, seed=0, config=CFG)
    for rec in recs:
        upstairs = rec.storey_outcomes["Level 2"]
        assert upstairs["evacuated"] == sum(upstairs.values()) > 0
    one = load_plan(DUPLEX, storey="Level 1")
    assert one.levels == () and one.name == "duplex: Level 1"


def test_an_ifc_elevator_is_a_shaft_on_every_storey_it_serves_and_an_escalator_is_not(tmp_path):
    """An IfcTransportElement (ELEVATOR) through both storeys: an Elevator of the building, its
    footprint a solid obstacle on each storey, no link; an ESCALATOR is not read; read alone
    (``storey=``) the storey keeps its shaft."""
    lifts = ((2.0, 7.0, 1.6, 1.6, "ELEVATOR"), (6.0, 7.0, 1.0, 2.0, "ESCALATOR"))
    path = stair_model(tmp_path / "lift.ifc", lifts=lifts)
    plan = read_ifc(path)
    (lift,) = plan.building.elevators
    assert sorted(lift.storeys) == sorted(lv.id for lv in plan.levels)
    assert lift.footprint.area == pytest.approx(1.6 * 1.6, rel=1e-6)
    x0, y0, x1, y1 = lift.footprint.bounds
    assert (x0, y0, x1, y1) == pytest.approx((2.0, 7.0, 3.6, 8.6), abs=1e-6)
    shafts = [o for o in plan.obstacles if o.kind == "elevator"]
    assert len(shafts) == 2 and all(o.blocks_occupants and o.blocks_shooter and o.blocks_sight for o in shafts)
    for lv in plan.levels:  # one on each storey, where the lift stands
        assert sum(o.area.centroid.x - lv.offset[0] == pytest.approx(2.8) for o in shafts) == 1
    assert len(plan.flights) == 1  # the stair alone joins the storeys
    assert any(
        "elevator 'lift-1' from IfcTransportElement 'Lift 1'" in n and "geometry only" in n
        for n in _notes(plan, "elevator")
    )
    grid = build_world(plan)[0]
    rc = grid.world_to_cell(np.array([[2.8 + lv.offset[0], 7.8] for lv in plan.levels]))
    assert grid.blocks_occupants[rc[:, 0], rc[:, 1]].all() and (grid.link[rc[:, 0], rc[:, 1]] < 0).all()
    alone = read_ifc(path, storey="First")
    assert [o.kind for o in alone.obstacles] == ["elevator"]
    assert alone.obstacles[0].area.area == pytest.approx(1.6 * 1.6, rel=1e-6)
