"""USD from another tool: an IFC export with ``ifc:class`` and IFC attributes, no ``asi`` labels.

Such a stage names its elements in ``ifc:Name``/``ifc:Tag`` on Xforms whose meshes are called
``Panel``, its rooms are ``IfcSpace`` prims, and it has no shooter spawn and no occupant count.
The reader must give readable ids, let hiding places be chosen among the rooms, and fall back
for the rest with a warning that shows the value used; evaluate must then run it.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from pxr import Gf, Sdf, Usd, UsdGeom

from asi_design.io.registry import load_plan

# (ifc class, Xform name, attributes, lo, hi) in metres, z-up: a 30 x 20 m office, 0.3 m walls,
# a partition at x = 10 with a door, the lobby west of it, an office east of it.
_REVIT_FRONT = "M_Double-Flush:1830 x 2134mm:183872"
_ELEMENTS = [
    ("IfcWallStandardCase", "Wall_101", {"Name": "Basic Wall:Exterior:101"}, (0, 0, 0), (19.5, 0.3, 3)),
    ("IfcWallStandardCase", "Wall_102", {"Name": "Basic Wall:Exterior:102"}, (20.5, 0, 0), (30, 0.3, 3)),
    ("IfcWallStandardCase", "Wall_103", {"Name": "Basic Wall:Exterior:103"}, (0, 19.7, 0), (30, 20, 3)),
    ("IfcWallStandardCase", "Wall_104", {"Name": "Basic Wall:Exterior:104"}, (0, 0.3, 0), (0.3, 9, 3)),
    ("IfcWallStandardCase", "Wall_105", {"Name": "Basic Wall:Exterior:105"}, (0, 11, 0), (0.3, 19.7, 3)),
    ("IfcWallStandardCase", "Wall_106", {"Name": "Basic Wall:Exterior:106"}, (29.7, 0.3, 0), (30, 19.7, 3)),
    ("IfcWall", "Wall_201", {"Name": "Basic Wall:Partition:201"}, (10, 0.3, 0), (10.15, 4.5, 3)),
    ("IfcWall", "Wall_202", {"Name": "Basic Wall:Partition:202"}, (10, 5.5, 0), (10.15, 19.7, 3)),
    ("IfcDoor", "Door_301", {"Name": _REVIT_FRONT, "Tag": "183872"}, (0, 9, 0), (0.3, 11, 2.1)),
    ("IfcDoor", "Door_302", {"Name": "Fire Exit South"}, (19.5, 0, 0), (20.5, 0.3, 2.1)),
    (
        "IfcDoor",
        "Door_303",
        {"Name": "M_Single-Flush:0915 x 2134mm:303", "Tag": "D-12"},
        (10, 4.5, 0),
        (10.15, 5.5, 2.1),
    ),
    ("IfcSpace", "Space_401", {"Name": "101", "LongName": "Lobby"}, (0.3, 0.3, 0), (10, 19.7, 2.8)),
    (
        "IfcSpace",
        "Space_402",
        {"Name": "102", "LongName": "Open Office", "ObjectType": "Office"},
        (10.15, 0.3, 0),
        (29.7, 19.7, 2.8),
    ),
]


def _panel(stage, path, lo, hi):
    cube = UsdGeom.Cube.Define(stage, path)
    cube.CreateSizeAttr(1.0)
    cube.AddTranslateOp().Set(Gf.Vec3d(*((a + b) / 2 for a, b in zip(lo, hi))))
    cube.AddScaleOp().Set(Gf.Vec3f(*(b - a for a, b in zip(lo, hi))))


def foreign_stage(path: Path, elements=_ELEMENTS) -> Path:
    """The office as an IFC-to-USD exporter writes it: Xforms with ifc:* attributes, meshes named Panel."""
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())
    UsdGeom.Xform.Define(stage, "/World/Level_1")
    for cls, name, attrs, lo, hi in elements:
        x = UsdGeom.Xform.Define(stage, f"/World/Level_1/{name}").GetPrim()
        x.CreateAttribute("ifc:class", Sdf.ValueTypeNames.String).Set(cls)
        for key, value in attrs.items():
            x.CreateAttribute(f"ifc:{key}", Sdf.ValueTypeNames.String).Set(value)
        if cls.startswith("IfcWall"):
            x.CreateAttribute("ifc:Pset_WallCommon:IsExternal", Sdf.ValueTypeNames.Bool).Set(
                cls == "IfcWallStandardCase"
            )
        _panel(stage, f"/World/Level_1/{name}/Panel", lo, hi)
    stage.GetRootLayer().Save()
    return path


@pytest.fixture
def foreign(tmp_path) -> Path:
    return foreign_stage(tmp_path / "office_export.usda")


def test_ids_come_from_ifc_names_tags_and_rooms_not_panel(foreign):
    """Revit's type name says nothing: the front door is named after the Lobby it opens into (and is
    the entrance for it), a real Name is used as is, a door mark (Tag) beats a type name."""
    plan = load_plan(foreign)
    assert [(e.id, e.role) for e in plan.exits] == [("lobby", "main_entrance"), ("fire-exit-south", "exit")]
    assert [d.id for d in plan.doors] == ["d-12"]
    assert not any("Panel" in e.id for e in plan.exits)


def test_missing_count_and_spawn_fall_back_with_warnings_showing_the_values(foreign):
    plan = load_plan(foreign)
    assert plan.occupant_count == 43  # floor(600 m2 / 13.94 m2): the IBC limit, not a silent 100
    assert "warning: occupants: 43 (IBC limit; not in the file)" in [str(n) for n in plan.provenance]
    assert plan.shooter_spawn.center == pytest.approx((2.35, 10.0)) and plan.shooter_spawn.size == (4.0, 4.0)
    assert (
        "warning: shooter_spawn: not in the file; 4 x 4 m just inside the main entrance 'lobby', centre (2.35, 10)"
    ) in [str(n) for n in plan.provenance]


def test_validate_shows_the_fallbacks_and_evaluate_runs(foreign, tmp_path, run_cli):
    res = run_cli("validate", foreign)
    assert res.code == 0, res.err
    assert "occupants: 43 (IBC limit; not in the file)" in res.out
    assert "shooter_spawn: not in the file; 4 x 4 m" in res.out
    assert "no hiding places" in res.out and res.out.rstrip().endswith("OK")
    out = tmp_path / "report"
    res = run_cli("evaluate", foreign, "--runs", "3", "--shooter", "greedy", "--out", out, "--json")
    assert res.code == 0, res.err
    doc = json.loads(res.out)
    assert doc["ok"] is True and doc["summary"]["runs"] == 3
    assert set(doc["summary"]["exits_used"]) == {"lobby", "fire-exit-south"}
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "`occupants`: 43 (IBC limit; not in the file)" in report and "Design check: 3 warnings." in report


def test_hiding_places_by_room_name_or_usage(foreign, tmp_path):
    (h,) = load_plan(foreign, hiding_usage=("office",)).hiding_places
    assert h.id == "hide-open-office" and h.area.area == pytest.approx(19.55 * 19.4, rel=1e-3)
    (h,) = load_plan(foreign, hiding_spaces=("101",)).hiding_places
    assert h.id == "hide-lobby"
    car = tmp_path / "car.yaml"
    car.write_text("occupants: 12\nhiding_places: [{usage: office, capacity: 20, protected: true}]\n", encoding="utf-8")
    plan = load_plan(foreign, sidecar=car)
    (h,) = plan.hiding_places
    assert (h.id, h.capacity, h.protected) == ("hide-open-office", 20, True)
    assert plan.occupant_count == 12 and not any(str(n).startswith("warning: occupants") for n in plan.provenance)
    from asi_design.core.errors import PlanError

    with pytest.raises(PlanError, match=r"no space used as 'kitchen'.*spaces: Lobby \(101\), Open Office \(102\)"):
        load_plan(foreign, hiding_usage=("kitchen",))
    car.write_text("storey: Level 2\n", encoding="utf-8")
    with pytest.raises(PlanError, match=r"car\.yaml: storey: storey is for IFC models"):
        load_plan(foreign, sidecar=car)
