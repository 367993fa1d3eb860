"""OpenUSD plans: real stages written to tmp_path, read back through the public loader.

The hand-built stages use plain pxr calls (Cubes and Meshes with xform ops, LabelsAPI), so the
reader is checked against files it did not write: Y-up centimetre stages and foreign files
tagged only by ``class`` labels, ``ifc:class`` attributes, legacy semantic data or prim names.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import shapely
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSemantics
from shapely.geometry import MultiPolygon, Polygon

from asi_design.core.errors import PlanFormatError
from asi_design.io.registry import load_plan, save_plan
from asi_design.io.usd_plan import LOADER
from asi_design.plan.diff import plan_differences
from asi_design.plan.floorplan import (
    MAIN_ENTRANCE,
    Door,
    ElementSpec,
    Exit,
    FloorPlan,
    HidingPlace,
    Obstacle,
    Spawn,
    Wall,
)
from asi_design.plan.spawn import with_default_spawn


def box_plan() -> FloorPlan:
    """30 x 20 m: two interior walls with a door each, entrance + 2 exits, hiding place, obstacle, spawn."""
    return FloorPlan(
        name="Box office",
        outline=shapely.box(0, 0, 30, 20),
        exterior_thickness=0.3,
        interior_thickness=0.15,
        walls=(Wall(path=[(10, 0), (10, 20)]), Wall(path=[(10, 12), (30, 12)], thickness=0.2)),
        doors=(Door(at=(10, 5), width=1.0), Door(at=(20, 12), width=1.2, id="d-north")),
        exits=(
            Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 10), width=2.0),
            Exit(id="exit-1", at=(20, 0), width=1.0),
            Exit(id="exit-2", at=(30, 16), width=1.5, meta={"ifc_guid": "3x9"}),
        ),
        hiding_places=(HidingPlace(id="hide-1", area=shapely.box(22, 14, 28, 19), capacity=10, protected=True),),
        obstacles=(Obstacle(area=shapely.box(4, 4, 6, 5), blocks_sight=False, kind="desk", active_after=2.5),),
        shooter_spawn=Spawn(center=(2.5, 10), size=(4, 4)),
        occupant_count=80,
    )


# ---------------------------------------------------------------------------- writer round trips
def test_loader_contract():
    assert LOADER.name == "usd" and LOADER.suffixes == (".usda", ".usd", ".usdc")
    assert LOADER.options == ("entrance", "hiding_spaces", "hiding_usage", "sidecar")


@pytest.mark.parametrize("suffix", [".usda", ".usdc", ".usd"])
def test_plan_round_trips_through_usd(tmp_path, suffix):
    plan = box_plan()
    path = save_plan(plan, tmp_path / f"box{suffix}")
    back = load_plan(path)
    assert plan_differences(plan, back) == []
    assert back.name == "Box office" and back.occupant_count == 80
    assert [(e.id, e.role, e.at, e.width) for e in back.exits] == [(e.id, e.role, e.at, e.width) for e in plan.exits]
    assert dict(back.exits[2].meta) == {"ifc_guid": "3x9"}
    assert back.exterior_thickness == pytest.approx(0.3) and back.interior_thickness == pytest.approx(0.15)
    h = back.hiding_places[0]
    assert (h.id, h.capacity, h.protected, h.area.area) == ("hide-1", 10, True, pytest.approx(30.0))
    o = back.obstacles[0]
    assert (o.blocks_sight, o.blocks_shooter, o.kind, o.active_after) == (False, True, "desk", 2.5)
    assert back.shooter_spawn == plan.shooter_spawn
    # rectangles come back as editable centre-line walls, running through their doors as drawn
    assert [(w.path, w.thickness) for w in back.walls] == [(((10, 0), (10, 20)), None), (((10, 12), (30, 12)), 0.2)]
    # everything was asi-labelled: one note per labelled prim, none for the prims inheriting the label
    assert back.provenance[:3] == (
        "/Plan/Walls/Exterior: exterior_wall (asi label, 3 prims)",
        "/Plan/Walls/Interior: interior_wall (asi label, 4 prims)",  # 2 walls x 2 pieces
        "/Plan/Exits/entrance: main_entrance (asi label)",
    )
    assert len(back.provenance) == 10 and not any(str(n).startswith("warning") for n in back.provenance)
    head = path.read_bytes()[:8]
    assert head.startswith(b"#usda") if suffix == ".usda" else head.startswith(b"PXR-USDC")


@pytest.mark.parametrize("courtyard", [(15, 10, 25, 20), (15, 0.5, 25, 20)], ids=["free", "near-facade"])
def test_courtyard_polygon_walls_and_elements_round_trip(tmp_path, courtyard):
    """A courtyard (its wall band apart from or merged with the facade's), an L wall, elements."""
    outline = Polygon(shapely.box(0, 0, 40, 30).exterior, [shapely.box(*courtyard).exterior])
    plan = FloorPlan(
        name="Courtyard",
        outline=outline,
        walls=(Wall(path=[(5, 0), (5, 25), (12, 25)], thickness=0.2),),
        doors=(Door(at=(5, 12), width=0.9),),
        exits=(
            Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 15), width=2.0),
            Exit(id="to-court", at=(20, 20), width=1.2),
        ),
        obstacles=(
            Obstacle(area=MultiPolygon([shapely.box(30, 5, 31, 6), shapely.box(33, 5, 34, 6)]), blocks_occupants=False),
        ),
        elements=(ElementSpec(kind="wing_wall", params={"at": [30, 25], "length": 2.0, "angle": 90}),),
    )
    back = load_plan(save_plan(plan, tmp_path / "court.usdc"))
    # the plan has no spawn: the stage has none, so the reader places the default one, and says so
    assert plan_differences(plan, back) == ["shooter_spawn: none vs set"]
    assert plan_differences(with_default_spawn(plan), back) == []
    assert str(back.provenance[-1]).startswith("warning: shooter_spawn: not in the file; 4 x 4 m")
    assert back.outline.interiors[0].bounds == courtyard
    assert back.area == pytest.approx(1200 - shapely.box(*courtyard).area)
    (wall,) = back.walls  # the L is no rectangle: it stays a polygon, with its door closed again
    assert wall.area is not None and wall.area.area == pytest.approx(0.2 * (25 + 7), abs=0.05)
    assert back.exit("to-court").at == (20, 20)
    assert back.obstacles[0].area.geom_type == "MultiPolygon" and back.obstacles[0].blocks_occupants is False
    assert back.elements == plan.elements


def test_unset_units_and_axis_are_warned(tmp_path):
    path = tmp_path / "bare.usda"
    stage = Usd.Stage.CreateNew(str(path))
    for role, name, lo, hi in _PARTS:
        prim = _cube(
            stage, f"/World/{name}", tuple(100 * v for v in lo), tuple(100 * v for v in hi), cm=False, y_up=True
        )
        _asi(prim, role)
    stage.GetRootLayer().Save()
    plan = load_plan(path)  # USD's fallbacks: centimetres, Y up
    assert plan.area == pytest.approx(600.0)
    lines = [str(n) for n in plan.provenance]
    assert "warning: metersPerUnit: not set; USD's default 0.01 m per unit is used" in lines
    assert "warning: upAxis: not set; USD's default Y is used" in lines


def test_written_stage_is_labelled_and_viewable(tmp_path):
    path = save_plan(box_plan(), tmp_path / "box.usda")
    stage = Usd.Stage.Open(str(path))
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0 and UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z
    assert stage.GetDefaultPrim().GetPath() == Sdf.Path("/Plan")
    q = UsdSemantics.LabelsQuery("asi", Usd.TimeCode.Default())
    walls = stage.GetPrimAtPath("/Plan/Walls/Exterior")
    assert list(q.ComputeUniqueDirectLabels(walls)) == ["exterior_wall"]
    meshes = [p for p in Usd.PrimRange(walls) if p.IsA(UsdGeom.Mesh)]
    assert len(meshes) == 3  # the band cut by three exits
    for m in meshes:
        assert list(q.ComputeUniqueInheritedLabels(m)) == ["exterior_wall"]
        lo, hi = UsdGeom.Mesh(m).GetExtentAttr().Get()
        assert hi[2] - lo[2] == pytest.approx(3.0)
        assert UsdGeom.Mesh(m).GetSubdivisionSchemeAttr().Get() == "none"
        assert UsdGeom.Mesh(m).GetDisplayColorAttr().Get()
    exit1 = stage.GetPrimAtPath("/Plan/Exits/exit_1")
    assert exit1.GetAttribute("asi:id").Get() == "exit-1" and exit1.GetAttribute("asi:width").Get() == 1.0
    assert list(q.ComputeUniqueDirectLabels(stage.GetPrimAtPath("/Plan/Exits/entrance"))) == ["main_entrance"]
    lo, hi = UsdGeom.Mesh(exit1).GetExtentAttr().Get()
    assert (hi[0] - lo[0], hi[1] - lo[1]) == pytest.approx((1.0, 0.3), abs=1e-5)  # fills the opening


def test_geometry_wins_over_a_stale_at(tmp_path):
    """Moving an exit box in a USD editor moves the exit, although ``asi:at`` still says where it was."""
    path = save_plan(box_plan(), tmp_path / "box.usda")
    stage = Usd.Stage.Open(str(path))
    UsdGeom.Xformable(stage.GetPrimAtPath("/Plan/Exits/exit_1")).AddTranslateOp().Set(Gf.Vec3d(-5, 0, 0))
    stage.GetRootLayer().Save()
    back = load_plan(path)
    assert back.exit("exit-1").at == pytest.approx((15.0, 0.0))
    assert any(str(n).startswith("warning: exterior wall: closed gaps") for n in back.provenance)  # the old opening


def test_rewritten_file_reads_fresh_while_its_layer_is_open(tmp_path):
    path = save_plan(box_plan(), tmp_path / "box.usda")
    held = Usd.Stage.Open(str(path))  # a viewer or an earlier read keeps the layer in memory
    assert load_plan(path).occupant_count == 80
    save_plan(box_plan().replace(occupant_count=7), path)
    assert load_plan(path).occupant_count == 7
    del held


# ---------------------------------------------------------------------------- hand-built stages
def _cube(stage, path, lo, hi, *, cm: bool, y_up: bool):
    """An axis-aligned box from plan-space corners (metres, z-up) as a unit Cube with translate + scale."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    k = 100.0 if cm else 1.0
    centre = ((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2)
    size = (x1 - x0, y1 - y0, z1 - z0)
    if y_up:  # plan (x, y, z) is stage (x, z, -y)
        centre = (centre[0], centre[2], -centre[1])
        size = (size[0], size[2], size[1])
    cube = UsdGeom.Cube.Define(stage, path)
    cube.CreateSizeAttr(1.0)
    cube.AddTranslateOp().Set(Gf.Vec3d(*(c * k for c in centre)))
    cube.AddScaleOp().Set(Gf.Vec3f(*(s * k for s in size)))
    return cube.GetPrim()


def _mesh_box(stage, path, lo, hi, *, cm: bool, y_up: bool):
    """The same box as an explicit 8-point Mesh with quad faces."""
    k = 100.0 if cm else 1.0
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    pts = [(x, y, z) for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)]
    if y_up:
        pts = [(x, z, -y) for x, y, z in pts]
    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreatePointsAttr([Gf.Vec3f(*(c * k for c in p)) for p in pts])
    quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    mesh.CreateFaceVertexCountsAttr([4] * 6)
    mesh.CreateFaceVertexIndicesAttr([i for q in quads for i in q])
    return mesh.GetPrim()


# role, name, lo (x, y, z), hi (x, y, z), in plan metres: a 30 x 20 box, 0.3 m walls, one partition
_PARTS = [
    ("exterior_wall", "WallSouthA", (0, 0, 0), (19.5, 0.3, 3)),
    ("exterior_wall", "WallSouthB", (20.5, 0, 0), (30, 0.3, 3)),
    ("exterior_wall", "WallNorth", (0, 19.7, 0), (30, 20, 3)),
    ("exterior_wall", "WallWestA", (0, 0.3, 0), (0.3, 9, 3)),
    ("exterior_wall", "WallWestB", (0, 11, 0), (0.3, 19.7, 3)),
    ("exterior_wall", "WallEast", (29.7, 0.3, 0), (30, 19.7, 3)),
    ("interior_wall", "WallMidA", (10, 0.3, 0), (10.15, 4.5, 3)),
    ("interior_wall", "WallMidB", (10, 5.5, 0), (10.15, 19.7, 3)),
    ("exit", "ExitSouth", (19.5, 0, 0), (20.5, 0.3, 2.1)),
    ("main_entrance", "EntranceWest", (0, 9, 0), (0.3, 11, 2.1)),
    ("door", "DoorMid", (10, 4.5, 0), (10.15, 5.5, 2.1)),
    ("hiding_place", "HideNE", (22, 14, 0), (28, 19, 0.05)),
    ("shooter_spawn", "SpawnWest", (1, 8, 0), (5, 12, 0.05)),
]


def _build(path: Path, tag, *, cm=False, y_up=False, offset=(0.0, 0.0), names=None, parts=_PARTS) -> Path:
    """Write a stage of ``parts`` under /World/Building (translated by ``offset`` m); ``tag(prim, role)`` tags."""
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageMetersPerUnit(stage, 0.01 if cm else 1.0)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y if y_up else UsdGeom.Tokens.z)
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())
    building = UsdGeom.Xform.Define(stage, "/World/Building")
    k = 100.0 if cm else 1.0
    dx, dy = offset
    building.AddTranslateOp().Set(Gf.Vec3d(dx * k, 0, -dy * k) if y_up else Gf.Vec3d(dx * k, dy * k, 0))
    for i, (role, name, lo, hi) in enumerate(parts):
        make = _mesh_box if i % 3 == 0 else _cube  # both gprim kinds in every stage
        prim_name = (names or {}).get(name, name)
        prim = make(stage, f"/World/Building/{prim_name}", lo, hi, cm=cm, y_up=y_up)
        tag(prim, role)
    stage.GetRootLayer().Save()
    return path


def _asi(prim, role):
    UsdSemantics.LabelsAPI.Apply(prim, "asi").CreateLabelsAttr([role])
    if role in ("exit", "main_entrance", "hiding_place"):
        prim.CreateAttribute("asi:id", Sdf.ValueTypeNames.String).Set(prim.GetName().lower())


def test_y_up_centimetre_stage_reads_in_metres_z_up(tmp_path):
    path = _build(tmp_path / "yup.usda", _asi, cm=True, y_up=True, offset=(100.0, 50.0))
    plan = load_plan(path)
    assert plan.area == pytest.approx(600.0, abs=0.01)
    assert plan.outline.bounds == pytest.approx((100, 50, 130, 70), abs=1e-3)
    assert plan.exterior_thickness == pytest.approx(0.3, abs=1e-3)
    ex = {e.id: e for e in plan.exits}
    assert ex["exitsouth"].at == pytest.approx((120, 50), abs=1e-3) and ex["exitsouth"].width == pytest.approx(1.0)
    assert ex["entrancewest"].is_entrance and ex["entrancewest"].at == pytest.approx((100, 60), abs=1e-3)
    assert ex["entrancewest"].width == pytest.approx(2.0)
    # handedness: the hiding place is in the north-east (plan y = -stage z), not mirrored south
    assert plan.hiding_places[0].area.centroid.coords[0] == pytest.approx((125, 66.5), abs=1e-3)
    assert plan.doors[0].at == pytest.approx((110.075, 55), abs=1e-3) and plan.doors[0].width == pytest.approx(1.0)
    (wall,) = plan.walls  # both pieces and the door between them: one wall through the door
    assert wall.path == ((110.075, 50.3), (110.075, 69.7))  # on the 0.1 mm grid
    assert wall.thickness is None and plan.interior_thickness == 0.15  # measured, and the plan default
    assert plan.shooter_spawn.center == pytest.approx((103, 60)) and plan.shooter_spawn.size == pytest.approx((4, 4))


def test_z_up_metre_stage_gives_the_same_plan(tmp_path):
    a = load_plan(_build(tmp_path / "yup.usda", _asi, cm=True, y_up=True))
    b = load_plan(_build(tmp_path / "zup.usdc", _asi))
    assert plan_differences(a, b) == []


# ---------------------------------------------------------------------------- foreign fallbacks
def _class_tag(prim, role):
    word = {
        "exterior_wall": "wall",
        "interior_wall": "wall",
        "exit": "door",
        "main_entrance": "door",
        "door": "door",
        "hiding_place": "shelter",
        "shooter_spawn": "spawn",
    }[role]
    UsdSemantics.LabelsAPI.Apply(prim, "class").CreateLabelsAttr([word])


def _ifc_tag(prim, role):
    cls = {
        "exterior_wall": "IfcWallStandardCase",
        "interior_wall": "IfcWall",
        "exit": "IfcDoor",
        "main_entrance": "IfcDoor",
        "door": "IfcDoor",
        "hiding_place": "IfcFurniture",
        "shooter_spawn": "IfcSpace",
    }[role]
    prim.CreateAttribute("ifc:class", Sdf.ValueTypeNames.String).Set(cls)
    if role.endswith("wall"):  # doors: no IsExternal, so their position decides
        prim.CreateAttribute("ifc:Pset_WallCommon:IsExternal", Sdf.ValueTypeNames.Bool).Set(role == "exterior_wall")


def _legacy_tag(prim, role):
    word = {
        "exterior_wall": "exterior_wall",
        "interior_wall": "partition",
        "exit": "exit",
        "main_entrance": "entrance",
        "door": "door",
        "hiding_place": "hiding_place",
        "shooter_spawn": "spawn",
    }[role]
    prim.CreateAttribute("semantic:Semantics:params:semanticType", Sdf.ValueTypeNames.String).Set("class")
    prim.CreateAttribute("semantic:Semantics:params:semanticData", Sdf.ValueTypeNames.String).Set(word)


_NAMES = {
    "WallSouthA": "Wall_0",
    "WallSouthB": "Wall_1",
    "WallNorth": "Wall_2",
    "WallWestA": "Wall_3",
    "WallWestB": "Wall_4",
    "WallEast": "Wall_5",
    "WallMidA": "Wall_6",
    "WallMidB": "Wall_7",
    "ExitSouth": "Door_1",
    "EntranceWest": "Door_2",
    "DoorMid": "Door_3",
    "HideNE": "Hide_1",
    "SpawnWest": "Spawn",
}


@pytest.mark.parametrize("style", ["class", "ifc", "legacy", "names"])
def test_foreign_stage_is_read_by_fallbacks_with_provenance(tmp_path, style):
    tag = {"class": _class_tag, "ifc": _ifc_tag, "legacy": _legacy_tag, "names": lambda prim, role: None}[style]
    path = _build(tmp_path / f"{style}.usda", tag, names=_NAMES if style == "names" else None)
    plan = load_plan(path)
    rule = {"class": "class label", "ifc": "ifc:class", "legacy": "semantic data", "names": "prim name"}[style]
    notes = "\n".join(map(str, plan.provenance))
    assert plan.area == pytest.approx(600.0) and plan.exterior_thickness == pytest.approx(0.3, abs=1e-3)
    assert len(plan.exits) == 2 and len(plan.doors) == 1
    ent = plan.entrance
    assert ent.width == pytest.approx(2.0) and ent.at == pytest.approx((0, 10), abs=1e-3)
    south = next(e for e in plan.exits if not e.is_entrance)
    assert south.at == pytest.approx((20, 0), abs=1e-3) and south.width == pytest.approx(1.0)
    assert plan.doors[0].at == pytest.approx((10.075, 5), abs=1e-3)
    assert [w.path for w in plan.walls] == [((10.075, 0.3), (10.075, 19.7))]
    assert plan.interior_thickness == 0.15
    mid = "Wall_6" if style == "names" else "WallMidA"
    assert f"/World/Building/{mid}: interior_wall ({rule}" in notes
    south_prim = "Door_1" if style == "names" else "ExitSouth"
    assert f"/World/Building/{south_prim}: exit ({rule}" in notes
    if style in ("class", "ifc"):  # doors only: the one named like an entrance is the entrance
        assert "/World/Building/EntranceWest: main_entrance (none tagged; chosen as its name)" in notes
    if style == "names":  # ... or else the widest
        assert "/World/Building/Door_2: main_entrance (none tagged; chosen as the widest exit)" in notes
    if style != "ifc":  # IfcSpace is not a spawn and IfcFurniture is an obstacle
        assert plan.hiding_places[0].area.area == pytest.approx(30.0)
        assert plan.shooter_spawn.center == pytest.approx((3, 10))
    else:
        # IfcSpace is a room, not a spawn: the default square inside the entrance, with a warning
        assert plan.shooter_spawn.center == pytest.approx((2.35, 10)) and len(plan.obstacles) == 1
        assert (
            "warning: shooter_spawn: not in the file; 4 x 4 m just inside the main entrance 'EntranceWest', "
            "centre (2.35, 10)"
        ) in [str(n) for n in plan.provenance]
    if style in ("class", "names"):  # plain "wall": the side comes from the geometry
        assert f"/World/Building/{mid}: interior_wall ({rule}" in notes and "inside" in notes
        assert "on the outer face" in notes


def test_asi_label_beats_a_misleading_prim_name(tmp_path):
    def tag(prim, role):  # every prim named like a door, but asi-labelled correctly
        _asi(prim, role)

    plan = load_plan(_build(tmp_path / "a.usda", tag, names={n: f"Door_{i}" for i, (_, n, _, _) in enumerate(_PARTS)}))
    assert len(plan.walls) == 1 and len(plan.doors) == 1 and len(plan.exits) == 2
    assert not any("prim name" in str(n) for n in plan.provenance)


# ---------------------------------------------------------------------------- errors
def _cli_error(path, capsys) -> tuple[int, str]:
    from asi_design.cli import main

    rc = main(["validate", str(path)])
    return rc, capsys.readouterr().err


def test_stage_without_walls_is_refused_in_one_line(tmp_path, capsys):
    parts = [p for p in _PARTS if not p[0].endswith("wall")]
    path = _build(
        tmp_path / "nowalls.usda",
        lambda prim, role: None,
        parts=parts,
        names={n: f"Thing_{i}" for i, (_, n, _, _) in enumerate(parts)},
    )
    with pytest.raises(PlanFormatError) as exc:
        load_plan(path)
    msg = str(exc.value)
    assert msg.startswith(str(path)) and "no walls" in msg and "\n" not in msg
    rc, err = _cli_error(path, capsys)
    assert rc == 2 and "no walls" in err and "Traceback" not in err and err.count("\n") == 1


def test_broken_usda_is_refused_in_one_line(tmp_path, capsys):
    path = tmp_path / "broken.usda"
    path.write_text('#usda 1.0\ndef Xform "Plan" {\n    def Mesh "Wall" (\n')
    with pytest.raises(PlanFormatError) as exc:
        load_plan(path)
    msg = str(exc.value)
    assert msg.startswith(str(path)) and "not a readable USD stage" in msg and "\n" not in msg
    assert "pxrInternal" not in msg
    rc, err = _cli_error(path, capsys)
    assert rc == 2 and "broken.usda" in err and "Traceback" not in err and err.count("\n") == 1


def test_unknown_asi_label_names_prim_and_suggests(tmp_path):
    def tag(prim, role):
        UsdSemantics.LabelsAPI.Apply(prim, "asi").CreateLabelsAttr(
            ["exterior_wal" if role == "exterior_wall" else role]
        )

    with pytest.raises(
        PlanFormatError,
        match=r"/World/Building/WallSouthA\.semantics:labels:asi: unknown asi label "
        r"'exterior_wal'.*exterior_wall",
    ):
        load_plan(_build(tmp_path / "typo.usda", tag))


def test_bad_attribute_type_names_the_attribute(tmp_path):
    path = _build(tmp_path / "bad.usda", _asi)
    stage = Usd.Stage.Open(str(path))
    stage.GetPrimAtPath("/World/Building/ExitSouth").CreateAttribute("asi:width", Sdf.ValueTypeNames.String).Set("wide")
    stage.GetRootLayer().Save()
    with pytest.raises(PlanFormatError, match=r"ExitSouth\.asi:width: expected a number, got 'wide'"):
        load_plan(path)


# ---------------------------------------------------------------------------- with the YAML format
def test_yaml_to_usda_to_yaml(tmp_path):
    plan = box_plan()
    y1 = load_plan(save_plan(plan, tmp_path / "a.yaml"))
    u = load_plan(save_plan(y1, tmp_path / "b.usda"))
    y2 = load_plan(save_plan(u, tmp_path / "c.yaml"))
    assert plan_differences(y1, u) == [] and plan_differences(y1, y2) == [] and plan_differences(plan, y2) == []
    assert y2.to_dict()["exits"] == y1.to_dict()["exits"]


def test_hand_written_yaml_survives_usd_byte_for_byte(tmp_path):
    """Canonical rings, walls through their doors, default thicknesses left out: the same YAML."""
    from tests.conftest import SMALL_PLAN_YAML

    src = tmp_path / "small.yaml"
    src.write_text(SMALL_PLAN_YAML)
    a = load_plan(src)
    b = load_plan(save_plan(a, tmp_path / "small.usdc"))
    assert b.fingerprint() == a.fingerprint()
    assert save_plan(b, tmp_path / "b.yaml").read_text() == save_plan(a, tmp_path / "a.yaml").read_text()


def test_usda_to_yaml_to_usda(tmp_path):
    u1 = load_plan(_build(tmp_path / "a.usda", _asi, cm=True, y_up=True))
    y = load_plan(save_plan(u1, tmp_path / "b.yaml"))
    u2 = load_plan(save_plan(y, tmp_path / "c.usda"))
    assert plan_differences(u1, y) == [] and plan_differences(u1, u2) == []
    assert u2.to_dict()["walls"] == y.to_dict()["walls"]  # centre-line walls survive both ways
