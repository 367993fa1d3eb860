"""Buildings as OpenUSD stages: one prim per storey, one per stair, read back as the same building.

A composed plan is written as its building (``/Plan/Storeys/<id>`` labelled ``storey``,
``/Plan/Stairs/<id>`` labelled ``stair``), never as the sheet the simulator lays it out on, so the
round trip is checked on what a study sees: the fingerprint and ``to_dict()`` of the plan, the
storeys' elevations and the stairs. The stages are opened with plain pxr calls to check the
layout itself, and spoiled with them to check that a broken building names its file and prim.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import shapely
from pxr import Usd, UsdGeom, UsdSemantics, Vt
from shapely.geometry import Polygon

from asi_design.core.errors import PlanError, PlanFormatError
from asi_design.io.registry import load_plan, save_plan
from asi_design.plan.building import Building, Stair, Storey, compose
from asi_design.plan.diff import plan_differences
from asi_design.plan.floorplan import MAIN_ENTRANCE, Exit, FloorPlan, Spawn

ROOT = Path(__file__).resolve().parents[2]
SCHOOL = ROOT / "layouts" / "school.yaml"
OFFICE3 = ROOT / "examples" / "three_storey_office.yaml"
OFFICE = ROOT / "layouts" / "office.yaml"


def _labels(prim: Usd.Prim) -> list[str]:
    attr = prim.GetAttribute("semantics:labels:asi")
    return list(attr.Get()) if attr and attr.HasAuthoredValue() else []


def _labelled(stage: Usd.Stage, label: str) -> list[Usd.Prim]:
    return [p for p in stage.Traverse() if label in _labels(p)]


@pytest.fixture(scope="module")
def office3_usda(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("office3") / "office3.usda"
    save_plan(load_plan(OFFICE3), out)
    return out


def _spoiled(src: Path, dst: Path, edit) -> Path:
    """A copy of the stage at ``src`` with ``edit(stage)`` applied, saved at ``dst``."""
    stage = Usd.Stage.Open(str(src))
    stage.GetRootLayer().Export(str(dst))
    stage = Usd.Stage.Open(str(dst))
    edit(stage)
    stage.GetRootLayer().Save()
    return dst


# ---------------------------------------------------------------------- round trips
@pytest.mark.parametrize("src", [SCHOOL, OFFICE3], ids=["school", "three-storey-office"])
def test_a_building_round_trips_through_usd(src, tmp_path):
    plan = load_plan(src)
    back = load_plan(save_plan(plan, tmp_path / "b.usda"))
    assert back.fingerprint() == plan.fingerprint()
    assert back.to_dict() == plan.to_dict()  # exactly, not only after the fingerprint's rounding
    assert back.levels == plan.levels and back.flights == plan.flights
    a, b = plan.building, back.building
    assert b.name == a.name and b.source == str(tmp_path / "b.usda")
    assert [(s.id, s.name, s.elevation, s.plan.name) for s in b.storeys] == [
        (s.id, s.name, s.elevation, s.plan.name) for s in a.storeys
    ]
    assert b.stairs == a.stairs
    for sa, sb in zip(a.storeys, b.storeys):
        assert plan_differences(sa.plan, sb.plan) == [], sa.id


def test_crate_files_round_trip_too(tmp_path):
    plan = load_plan(OFFICE3)
    assert load_plan(save_plan(plan, tmp_path / "b.usdc")).fingerprint() == plan.fingerprint()


def _rect(x0: float, y0: float, x1: float, y1: float) -> Polygon:
    """A rectangle as people write one, counter-clockwise from its lower-left corner.

    The USD reader gives rings that way (``_usd_assemble._clean``); ``shapely.box`` starts
    elsewhere, which would change the fingerprint though not the plan.
    """
    return Polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])


def _ramp_building() -> FloorPlan:
    """Two storeys 1.5 m apart joined by a ramp with a landing, features on both, ids not prim names."""
    ground = FloorPlan(
        name="g",
        outline=_rect(0, 0, 30, 12),
        exits=(Exit(id="front door", at=(0, 6), width=2.0, role=MAIN_ENTRANCE),),
        shooter_spawn=Spawn(center=(3, 6), size=(4, 4)),
        occupant_count=12,
    )
    upper = FloorPlan(name="u", outline=_rect(0, 0, 30, 12), exterior_thickness=0.25, occupant_count=7)
    ramp = Stair(id="ramp 1", storeys=("g 0", "1"), footprint=_rect(10, 1, 28, 4), width=1.8, slope=1 / 12, landing=1.5)
    return compose(
        Building(
            name="Split level",
            storeys=(Storey(id="g 0", plan=ground), Storey(id="1", plan=upper, elevation=1.5, name="Mezzanine")),
            stairs=(ramp,),
        )
    )


def test_a_ramp_and_ids_that_are_not_prim_names_round_trip(tmp_path):
    plan = _ramp_building()
    out = save_plan(plan, tmp_path / "ramp.usda")
    back = load_plan(out)
    assert back.fingerprint() == plan.fingerprint()
    assert back.building.stairs == plan.building.stairs
    assert back.building.stairs[0].slope == pytest.approx(1 / 12, abs=0) and back.building.stairs[0].landing == 1.5
    stage = Usd.Stage.Open(str(out))
    assert [str(p.GetPath()) for p in _labelled(stage, "storey")] == [
        "/Plan/Storeys/Storey_g_0",
        "/Plan/Storeys/Storey_1",
    ]
    (st,) = _labelled(stage, "stair")
    assert str(st.GetPath()) == "/Plan/Stairs/Stair_ramp_1" and st.GetAttribute("asi:id").Get() == "ramp 1"
    assert not st.HasAttribute("asi:riser") and st.GetAttribute("asi:slope").Get() == pytest.approx(1 / 12)


# ---------------------------------------------------------------------- the stage itself
def test_the_stage_has_a_prim_per_storey_and_per_stair(office3_usda):
    plan = load_plan(OFFICE3)
    stage = Usd.Stage.Open(str(office3_usda))
    assert stage.GetDefaultPrim().GetPath() == "/Plan"
    assert stage.GetDefaultPrim().GetAttribute("asi:name").Get() == "Three-storey office"
    storeys = _labelled(stage, "storey")
    assert [str(p.GetPath()) for p in storeys] == [f"/Plan/Storeys/Storey_{i}" for i in "012"]
    cache = UsdGeom.XformCache()
    for prim, s in zip(storeys, plan.building.storeys):
        assert _labels(prim) == ["storey"]
        assert prim.GetAttribute("asi:storey").Get() == s.id
        assert prim.GetAttribute("asi:name").Get() == s.name
        assert prim.GetAttribute("asi:elevation").Get() == s.elevation
        assert prim.GetAttribute("asi:occupants").Get() == s.plan.occupant_count
        assert cache.GetLocalToWorldTransform(prim).ExtractTranslation()[2] == s.elevation
        # the storey holds what a one-storey stage's /Plan holds, its walls standing on its floor
        walls = [p for p in Usd.PrimRange(prim.GetChild("Walls")) if p.IsA(UsdGeom.Mesh)]
        assert walls
        lows = [UsdGeom.Mesh(w).ComputeWorldBound(0, "default").ComputeAlignedRange().GetMin()[2] for w in walls]
        assert min(lows) == pytest.approx(s.elevation)
        assert prim.GetChild("Doors").IsValid() and prim.GetChild("Floor").IsValid()
        doors = prim.GetChild("Doors").GetChildren()
        assert [tuple(d.GetAttribute("asi:at").Get()) for d in doors] == [(*d.at, s.elevation) for d in s.plan.doors]
        assert prim.GetChild("Exits").IsValid() == bool(s.plan.exits)
        assert prim.GetChild("ShooterSpawn").IsValid() == (s.plan.shooter_spawn is not None)
    stairs = _labelled(stage, "stair")
    assert [str(p.GetPath()) for p in stairs] == ["/Plan/Stairs/west", "/Plan/Stairs/east"]
    for prim, st in zip(stairs, plan.building.stairs):
        assert prim.IsA(UsdGeom.Mesh) and _labels(prim) == ["stair"]
        assert prim.GetAttribute("asi:id").Get() == st.id
        assert list(prim.GetAttribute("asi:storeys").Get()) == list(st.storeys)
        assert prim.GetAttribute("asi:width").Get() == st.width
        assert prim.GetAttribute("asi:riser").Get() == st.riser and prim.GetAttribute("asi:tread").Get() == st.tread
        assert prim.GetAttribute("asi:landing").Get() == 0.0
        lo, hi = UsdGeom.Mesh(prim).GetExtentAttr().Get()
        assert (lo[2], hi[2]) == (0.0, 7.0)  # from the lowest storey it joins to the highest
        assert shapely.box(lo[0], lo[1], hi[0], hi[1]).symmetric_difference(st.footprint).area < 1e-5
    # nothing of the composed sheet (flights, storeys side by side) is in the stage
    assert not any("Flight" in str(p.GetPath()) for p in stage.Traverse())


def test_a_one_storey_plan_is_written_as_before(tmp_path):
    """office.usda is what the one-storey writer gives, byte for byte (layouts/README.md)."""
    out = save_plan(load_plan(OFFICE), tmp_path / "office.usda")
    assert out.read_bytes() == (ROOT / "layouts" / "office.usda").read_bytes()
    stage = Usd.Stage.Open(str(out))
    assert not _labelled(stage, "storey") and not _labelled(stage, "stair")


def test_a_building_of_one_storey_is_a_one_storey_stage(tmp_path):
    plan = load_plan(OFFICE3)
    ground = plan.building.storeys[0]
    alone = compose(Building(name="Ground only", storeys=(ground,)))
    assert not alone.levels
    out = save_plan(alone, tmp_path / "g.usda")
    assert not _labelled(Usd.Stage.Open(str(out)), "storey")
    assert load_plan(out).fingerprint() == alone.fingerprint()


def test_elevation_defaults_to_the_floor_the_walls_stand_on(office3_usda, tmp_path):
    def edit(stage):
        for prim in _labelled(stage, "storey"):
            prim.RemoveProperty("asi:elevation")

    plan = load_plan(_spoiled(office3_usda, tmp_path / "no-elevation.usda", edit))
    assert [s.elevation for s in plan.building.storeys] == [0.0, 3.5, 7.0]
    assert plan.fingerprint() == load_plan(OFFICE3).fingerprint()


def test_a_storey_moved_in_an_editor_is_cut_at_its_new_floor(office3_usda, tmp_path):
    """Walls are cut 1.2 m above the storey's own floor, wherever its prim now stands."""

    def edit(stage):
        prim = stage.GetPrimAtPath("/Plan/Storeys/Storey_2")
        prim.GetAttribute("xformOp:translate").Set((0.0, 0.0, 9.0))
        prim.RemoveProperty("asi:elevation")

    plan = load_plan(_spoiled(office3_usda, tmp_path / "moved.usda", edit))
    assert [s.elevation for s in plan.building.storeys] == [0.0, 3.5, 9.0]
    assert plan.building.storeys[2].plan.to_dict() == load_plan(OFFICE3).building.storeys[2].plan.to_dict()


def test_stage_findings_are_the_composed_plans(office3_usda, tmp_path):
    """A stage without upAxis (Y by default) says so once, not once per storey; turned to Y-up, it reads the same."""

    def edit(stage):
        stage.GetRootLayer().pseudoRoot.ClearInfo("upAxis")
        UsdGeom.Xformable(stage.GetPrimAtPath("/Plan")).AddRotateXOp().Set(-90.0)  # z-up contents in a Y-up stage
        stage.GetRootLayer().ClearDefaultPrim()

    plan = load_plan(_spoiled(office3_usda, tmp_path / "y-up.usda", edit))
    assert [str(n) for n in plan.provenance if getattr(n, "code", None) == "F110"] == [
        "warning: upAxis: not set; USD's default Y is used"
    ]
    assert plan.fingerprint() == load_plan(OFFICE3).fingerprint()
    assert plan.building.name == "Three-storey office"  # the first root prim stands in for the default prim


# ---------------------------------------------------------------------- broken buildings
def _one_line(exc: PlanError, path: Path, where: str) -> str:
    text = str(exc)
    assert "\n" not in text
    assert text.startswith(f"{path}: {where}"), text
    return text


def test_a_stair_naming_a_storey_that_is_not_there(office3_usda, tmp_path):
    def edit(stage):
        stage.GetPrimAtPath("/Plan/Stairs/east").GetAttribute("asi:storeys").Set(Vt.StringArray(["0", "1", "3"]))

    bad = _spoiled(office3_usda, tmp_path / "bad.usda", edit)
    with pytest.raises(PlanFormatError) as ei:
        load_plan(bad)
    text = _one_line(ei.value, bad, "/Plan/Stairs/east.asi:storeys")
    assert text.endswith("no storey '3' (known: 0, 1, 2)")


def test_two_storeys_with_one_id(office3_usda, tmp_path):
    def edit(stage):
        stage.GetPrimAtPath("/Plan/Storeys/Storey_2").GetAttribute("asi:storey").Set("1")

    bad = _spoiled(office3_usda, tmp_path / "twice.usda", edit)
    with pytest.raises(PlanFormatError) as ei:
        load_plan(bad)
    text = _one_line(ei.value, bad, "/Plan/Storeys/Storey_2.asi:storey")
    assert "storey id '1' repeats (also /Plan/Storeys/Storey_1)" in text


def _one_storey_stair(stage):
    stage.GetPrimAtPath("/Plan/Stairs/west").GetAttribute("asi:storeys").Set(Vt.StringArray(["0"]))


def _no_width(stage):
    stage.GetPrimAtPath("/Plan/Stairs/west").RemoveProperty("asi:width")


def _negative_width(stage):
    stage.GetPrimAtPath("/Plan/Stairs/west").GetAttribute("asi:width").Set(-1.0)


def _stair_id_twice(stage):
    stage.GetPrimAtPath("/Plan/Stairs/east").GetAttribute("asi:id").Set("west")


def _stair_off_the_floor(stage):
    points = UsdGeom.Mesh(stage.GetPrimAtPath("/Plan/Stairs/east")).GetPointsAttr()
    points.Set(Vt.Vec3fArray([(x + 40, y, z) for x, y, z in points.Get()]))


def _nested_storey(stage):
    walls = stage.GetPrimAtPath("/Plan/Storeys/Storey_1/Walls")
    UsdSemantics.LabelsAPI.Apply(walls, "asi").CreateLabelsAttr(["storey"])


def _stray_feature(stage):
    cube = UsdGeom.Cube.Define(stage, "/Plan/Stray").GetPrim()
    UsdSemantics.LabelsAPI.Apply(cube, "asi").CreateLabelsAttr(["obstacle"])


@pytest.mark.parametrize(
    ("edit", "where", "words"),
    [
        (_one_storey_stair, "/Plan/Stairs/west.asi:storeys", "expected the ids of the two or more storeys"),
        (_no_width, "/Plan/Stairs/west", "no asi:width"),
        (_negative_width, "/Plan/Stairs/west.asi:width", "must be positive"),
        (_stair_id_twice, "/Plan/Stairs/east.asi:id", "stair id 'west' repeats (also /Plan/Stairs/west)"),
        (_stair_off_the_floor, "/Plan/Stairs/east", "its footprint lies outside storey '0''s floor"),
        (_nested_storey, "/Plan/Storeys/Storey_1/Walls", "a storey inside storey /Plan/Storeys/Storey_1"),
        (_stray_feature, "/Plan/Stray", "obstacle outside every storey prim"),
    ],
    ids=lambda v: v.__name__.strip("_") if callable(v) else None,
)
def test_broken_buildings_name_the_prim(office3_usda, tmp_path, edit, where, words):
    bad = _spoiled(office3_usda, tmp_path / "bad.usda", edit)
    with pytest.raises(PlanError) as ei:
        load_plan(bad)
    assert words in _one_line(ei.value, bad, where)


def test_stairs_without_storeys_are_refused(office3_usda, tmp_path):
    def edit(stage):
        for prim in _labelled(stage, "storey"):
            prim.RemoveProperty("semantics:labels:asi")

    bad = _spoiled(office3_usda, tmp_path / "flat.usda", edit)
    with pytest.raises(PlanFormatError) as ei:
        load_plan(bad)
    assert "a stair, but no prim is labelled storey" in _one_line(ei.value, bad, "/Plan/Stairs/west")


def test_options_for_foreign_stages_are_refused_for_a_building(office3_usda):
    with pytest.raises(PlanFormatError) as ei:
        load_plan(office3_usda, entrance="main")
    assert str(ei.value) == (
        f"{office3_usda}: --entrance is for one-storey stages; this one is a building of 3 storeys "
        "(label its features with asi labels instead)"
    )


def test_an_elevator_round_trips_through_usd_as_a_prim_of_its_own(tmp_path):
    from tests.io.test_yaml_building import LIFT, TWO

    src = tmp_path / "lift.yaml"
    src.write_text(TWO + LIFT, encoding="utf-8")
    plan = load_plan(src)
    usd = tmp_path / "lift.usda"
    save_plan(plan, usd)
    stage = Usd.Stage.Open(str(usd))
    (prim,) = _labelled(stage, "elevator")
    assert prim.GetPath() == "/Plan/Elevators/lift" and list(prim.GetAttribute("asi:storeys").Get()) == [
        "ground",
        "first",
    ]
    back = load_plan(usd)
    assert back.fingerprint() == plan.fingerprint() and back.building.elevators == plan.building.elevators
    assert not plan_differences(plan, back)
