"""IFC import on small models built with ``ifcopenshell.api`` (tests/io/ifc_models.py), so every
rule runs on a clean clone: storeys, exterior walls (IsExternal, EXTERNAL space boundaries,
geometry), which doors become exits, the entrance, units, the convert round trip, errors.

The real public models are an extra layer on top (test_ifc_samples.py, collected only where
``../shared/data/ifc`` or ``$ASI_DESIGN_IFC_DIR`` holds them); each rule they check is checked
here too, on a model shaped after the sample it stands in for.
"""

from __future__ import annotations

import time

import ifcopenshell
import ifcopenshell.util.element as ifc_element
import pytest

from asi_design.core.errors import GeometryError, PlanError, PlanFormatError
from asi_design.io._ifc_model import open_model, storeys
from asi_design.io.ifc_plan import LOADER, read_ifc
from asi_design.io.registry import load_plan
from asi_design.plan.diff import plan_differences
from tests.io.ifc_models import (
    DUPLEX_FRONT,
    ModelBuilder,
    box_model,
    duplex_model,
    fzk_model,
    openhouse_model,
)


def _notes(plan, prefix: str) -> list[str]:
    """The provenance lines starting with ``prefix``: notes as they are, issues as ``str()`` gives them."""
    return [str(n) for n in plan.provenance if str(n).startswith(prefix)]


def _space_area(plan) -> float:
    return sum(float(n.rsplit(": ", 1)[1].split()[0]) for n in _notes(plan, "space "))


def _gid(path, storey_name: str) -> str:
    return next(s.global_id for s in storeys(open_model(path)) if s.name == storey_name)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The three sample stand-ins, written once for the module: name -> path."""
    d = tmp_path_factory.mktemp("ifc")
    return {
        "duplex": duplex_model(d / "duplex.ifc"),
        "fzk": fzk_model(d / "fzk.ifc"),
        "openhouse": openhouse_model(d / "openhouse.ifc"),
    }


@pytest.fixture(scope="module")
def duplex(built):
    return read_ifc(built["duplex"])


@pytest.fixture(scope="module")
def fzk(built):
    return read_ifc(built["fzk"])


@pytest.fixture(scope="module")
def openhouse(built):
    return read_ifc(built["openhouse"])


@pytest.fixture
def box_ifc(tmp_path):
    return box_model(tmp_path / "box.ifc", doors=((4.0, 0.0, 0.0, 1.0), (10.0, 3.0, 90.0, 1.8)))


def _shell(b: ModelBuilder, storey=None, *, size=(10.0, 8.0), **walls):
    """A storey (Ground, 0 m unless given) boxed in by four walls S, E, N, W from (0, 0)."""
    st = storey if storey is not None else b.storey("Ground", 0.0)
    return st, b.box_walls(st, 0, 0, *size, **walls)


# ---------------------------------------------------------------------- loader and the plain box
def test_loader_contract():
    assert LOADER.name == "ifc" and LOADER.suffixes == (".ifc",) and LOADER.write is None
    assert set(LOADER.options) == {"storey", "entrance", "hiding_spaces", "hiding_usage", "sidecar"}


def test_built_model_geometry_and_lobby_entrance(box_ifc):
    """No psets and no boundaries: geometry finds the walls; the narrower door is the entrance
    because it opens into the Lobby."""
    plan = load_plan(box_ifc)
    assert plan.outline.bounds == pytest.approx((0, 0, 10, 8), abs=1e-6)
    assert plan.exterior_thickness == pytest.approx(0.25, abs=0.005)
    assert {e.id for e in plan.exits} == {"d1", "d2"}
    assert plan.entrance.id == "d1" and plan.entrance.at == pytest.approx((4.5, 0.0), abs=1e-6)
    assert plan.exit("d2").at == pytest.approx((10.0, 3.9), abs=1e-6) and plan.exit("d2").width == 1.8
    (wall,) = plan.walls
    assert wall.thickness == pytest.approx(0.1) and [p[0] for p in wall.path] == pytest.approx([5.95, 5.95])
    assert _notes(plan, "4 exterior walls by touching the outer ring: S, E, N, W")
    assert plan.occupant_count == 5  # floor(80 / 13.94)
    sp = plan.shooter_spawn.polygon
    assert plan.walkable.buffer(1e-6).contains(sp) and sp.distance(plan.exit_opening(plan.entrance)) < 0.1


# ---------------------------------------------------------------------- storeys
def test_storeys_listed_lowest_first_in_metres(built, tmp_path):
    """Storeys sort by elevation whatever order the file has them in, in metres in a millimetre
    file, and an unnamed storey without Elevation is listed as such (IfcOpenHouse)."""
    got = {name: [(s.name, s.elevation) for s in storeys(open_model(p))] for name, p in built.items()}
    assert got["duplex"] == [("T/FDN", -1.25), ("Level 1", 0.0), ("Level 2", 3.1), ("Roof", 6.0)]
    assert got["fzk"] == [("Erdgeschoss", 0.0), ("Dachgeschoss", 2.7)]
    assert got["openhouse"] == [("", None)]
    mm = storeys(open_model(box_model(tmp_path / "mm.ifc", unit="MILLIMETRE")))
    assert [(s.name, s.elevation, s.placement_z) for s in mm] == [("Ground", 0.0, 0.0), ("Empty", 3.0, 3.0)]


def test_ground_floor_is_picked_by_default(built, duplex):
    """Of T/FDN (-1.25 m), Level 1 (0 m) and Level 2 (3.1 m), all with walls, Level 1 is the ground
    floor; the model has no stair, so the building read is that floor alone (the others are left
    out with a note: nobody could leave them) and the plan is the one ``storey=`` gives."""
    path = built["duplex"]
    assert duplex.name == "duplex: Level 1"
    assert duplex.provenance[0] == f"storey Level 1 [{_gid(path, 'Level 1')}, 0 m] of 4: T/FDN, Level 1, Level 2, Roof"
    assert duplex.outline.bounds == pytest.approx((0, 0, 8, 12), abs=1e-6) and duplex.area == pytest.approx(96.0)
    assert duplex.levels == () and duplex.fingerprint() == read_ifc(path, storey="Level 1").fingerprint()
    assert _notes(duplex, "storey 'Level 2' left out: no stair read joins it to the ground floor 'Level 1'")


def test_ground_floor_prefers_storeys_at_or_above_zero(tmp_path):
    """A basement at -0.5 m is closer to 0 than Level 1 at 2 m, but the rule prefers >= 0."""
    b = ModelBuilder()
    _shell(b, b.storey("Basement", -0.5), size=(6, 5))
    level1, (south, *_) = _shell(b, b.storey("Level 1", 2.0), size=(6, 5))
    b.door(level1, wall=south, offset=2.0, width=1.0, name="Front")
    plan = read_ifc(b.write(tmp_path / "split.ifc"))
    assert plan.name == "split: Level 1" and _notes(plan, "cut at z = 3.20 m: 4 of 4 walls")
    assert plan.area == pytest.approx(30.0) and plan.entrance.at == pytest.approx((2.5, 0.0))


def test_storey_by_name_any_case_by_global_id_or_sidecar(built, duplex, tmp_path):
    """``storey=`` matches Name in any case or the GlobalId; the sidecar's ``storey:`` works too."""
    path = built["duplex"]
    assert read_ifc(path, storey="LEVEL 1").fingerprint() == duplex.fingerprint()
    assert read_ifc(path, storey=_gid(path, "Level 1")).fingerprint() == duplex.fingerprint()
    with pytest.raises(GeometryError, match=r"no exterior doors on storey 'T/FDN'"):
        read_ifc(path, storey=_gid(path, "T/FDN"))
    car = tmp_path / "car.yaml"
    car.write_text("storey: level 2\n", encoding="utf-8")
    with pytest.raises(GeometryError, match=r"no exterior doors on storey 'Level 2'"):
        read_ifc(path, sidecar=car)


def test_storey_without_exterior_doors_is_one_line_error(built, run_cli):
    """Level 2 has walls and an interior door but no exterior door: one line naming the storey,
    from the reader and from the CLI (exit code 2)."""
    path = built["duplex"]
    msg = f"{path}: no exterior doors on storey 'Level 2': give --entrance or a sidecar"
    with pytest.raises(GeometryError) as exc:
        read_ifc(path, storey="level 2")
    assert str(exc.value) == msg
    res = run_cli("validate", path, "--storey", "Level 2")
    assert res.code == 2 and res.err_lines == [f"asi-design: error: {msg}"]


def test_unknown_storey_lists_every_storey(built):
    """The error names every storey, lowest first, with GlobalId and elevation, on one line."""
    path = built["duplex"]
    g = {n: _gid(path, n) for n in ("T/FDN", "Level 1", "Level 2", "Roof")}
    with pytest.raises(PlanError) as exc:
        read_ifc(path, storey="Level 7")
    assert str(exc.value) == (
        f"{path}: no storey 'Level 7' (did you mean 'Level 2' or 'Level 1'?); storeys: "
        f"T/FDN [{g['T/FDN']}, -1.25 m], Level 1 [{g['Level 1']}, 0 m], Level 2 [{g['Level 2']}, 3.1 m], "
        f"Roof [{g['Roof']}, 6 m]"
    )
    with pytest.raises(
        GeometryError, match=r"storey 'Roof' has no walls; storeys with walls: T/FDN, Level 1, Level 2$"
    ):
        read_ifc(path, storey="roof")


def test_storey_errors(box_ifc):
    with pytest.raises(GeometryError, match=r"storey 'Empty' has no walls; storeys with walls: Ground"):
        read_ifc(box_ifc, storey="empty")
    with pytest.raises(PlanError) as exc:
        read_ifc(box_ifc, storey="Basement")
    msg = str(exc.value)
    assert msg.startswith(f"{box_ifc}: no storey 'Basement'") and "Ground [" in msg and "Empty [" in msg
    assert "\n" not in msg


def test_elements_filed_under_the_storey_above_the_cut_are_skipped(duplex):
    """A wall and a door filed under Level 1 but standing at Level 2's height (Revit does this)
    are left out, and the wall is named."""
    assert _notes(duplex, "cut at z = 1.20 m: 7 of 8 walls")
    assert _notes(duplex, "1 walls filed under the storey do not reach the cut, skipped: Stray wall")
    assert [(d.id, d.at, d.width) for d in duplex.doors] == [
        ("inner-a", (2.95, 2.7), 0.8),
        ("inner-b", (4.95, 9.5), 0.8),
    ]


def test_storey_without_elevation(built, openhouse, tmp_path):
    """No Elevation: the cut is 1.2 m above the storey's placement (0 m, or 3 m when it is placed
    there); the unnamed storey's plan takes the file's name."""
    path = built["openhouse"]
    assert openhouse.name == "openhouse"
    assert (
        openhouse.provenance[0] == f"storey (unnamed) [{storeys(open_model(path))[0].global_id}, no elevation] of 1: "
        f"{storeys(open_model(path))[0].global_id}"
    )
    assert _notes(openhouse, "cut at z = 1.20 m: 4 of 4 walls")
    high = read_ifc(openhouse_model(tmp_path / "high.ifc", placement_z=3.0))
    assert _notes(high, "cut at z = 4.20 m: 4 of 4 walls")
    assert plan_differences(high, openhouse) == []


def test_elevation_that_disagrees_with_the_geometry(tmp_path):
    """Elevation 10 m over walls standing at 0 m: the cut moves to 1.2 m above the lowest wall."""
    b = ModelBuilder()
    st, (south, *_) = _shell(b, b.storey("Ground", 10.0, placement_z=0.0), size=(6, 5))
    b.door(st, wall=south, offset=2.0, width=1.0, name="Front")
    plan = read_ifc(b.write(tmp_path / "off.ifc"))
    assert _notes(plan, "no wall crosses elevation + 1.2 m; cut 1.2 m above the lowest wall instead")
    assert _notes(plan, "cut at z = 1.20 m: 4 of 4 walls") and plan.area == pytest.approx(30.0)


# ---------------------------------------------------------------------- exterior walls
def test_exterior_walls_by_pset_and_party_wall_stays_interior(duplex):
    """IsExternal = TRUE on the four outer walls and the party wall; the party wall is off the
    outer ring, so it stays in the plan as a 0.2 m interior wall, between the 0.1 m partitions."""
    assert _notes(duplex, "5 exterior walls by Pset IsExternal: Ext-S, Ext-E, Ext-N, Ext-W, Party")
    assert not [n for n in duplex.provenance if "touching the outer ring" in n]
    walls = sorted((w.path, w.thickness) for w in duplex.walls)
    # the party wall runs from exterior wall to exterior wall (no 2 cm gap at its ends)
    assert walls == [
        (((0.3, 6.0), (7.7, 6.0)), 0.2),
        (((2.95, 5.9), (2.95, 0.3)), 0.1),
        (((4.95, 11.7), (4.95, 6.1)), 0.1),
    ]
    assert duplex.interior_thickness == 0.1  # median of 0.1, 0.1, 0.2
    # the outer walls' 0.30 m: the party wall joining the band changes no distance from the
    # outer ring to the inner ones (the old band area / mean perimeter counted it: 13.12 / 46 = 0.2852)
    assert duplex.exterior_thickness == 0.3


def test_exterior_flag_false_is_respected(tmp_path):
    """An outer wall marked IsExternal = FALSE is not exterior, even on the ring: the remaining
    three do not close, and the error says so."""
    b = ModelBuilder()
    st = b.storey("G", 0.0)
    for (p, q), name, ext in (
        (((0, 0), (6, 0)), "S", True),
        (((6, 0), (6, 5)), "E", True),
        (((6, 5), (0, 5)), "N", True),
        (((0, 5), (0, 0)), "W", False),
    ):
        b.wall(st, p, q, name=name, external=ext)
    path = b.write(tmp_path / "open.ifc")
    with pytest.raises(GeometryError) as exc:
        read_ifc(path)
    assert str(exc.value) == (
        f"{path}: exterior walls of storey 'G' do not close a ring (3 found); check IsExternal on its walls"
    )


def test_type_pset_is_inherited_and_unflagged_walls_fall_back_to_geometry(tmp_path):
    """IsExternal on the IfcWallType counts for its walls; walls with no flag at all are decided
    by touching the outer ring, wall by wall."""
    b = ModelBuilder()
    st = b.storey("G", 0.0)
    _, (south, *_) = _shell(b, st, size=(6, 5), wall_type=b.wall_type("Ext 250", external=True))
    b.door(st, wall=south, offset=2.0, width=1.0, name="Front")
    typed = read_ifc(b.write(tmp_path / "typed.ifc"))
    assert _notes(typed, "4 exterior walls by Pset IsExternal: S, E, N, W") and typed.area == pytest.approx(30.0)

    b = ModelBuilder()
    st = b.storey("G", 0.0)
    south = b.wall(st, (0, 0), (6, 0), name="S", external=True)
    b.wall(st, (6, 0), (6, 5), name="E", external=True)
    b.wall(st, (6, 5), (0, 5), name="N")
    b.wall(st, (0, 5), (0, 0), name="W")
    b.wall(st, (3, 0.25), (3, 4.75), name="Inner", thickness=0.1)
    b.door(st, wall=south, offset=1.0, width=1.0, name="Front")
    mixed = read_ifc(b.write(tmp_path / "mixed.ifc"))
    assert mixed.provenance[2:4] == (
        "2 exterior walls by Pset IsExternal: S, E",
        "2 exterior walls by touching the outer ring: N, W",
    )
    assert [w.path for w in mixed.walls] == [((2.95, 4.75), (2.95, 0.25))]


def test_exterior_walls_by_external_space_boundaries(fzk):
    """No psets (ArchiCAD): the walls with an EXTERNAL boundary are the exterior, those with
    INTERNAL ones stay interior; the plan matches the model's rooms."""
    assert fzk.name == "fzk: Erdgeschoss"
    assert _notes(
        fzk,
        "4 exterior walls by EXTERNAL space boundaries: "
        "Wand-Ext-ERDG-1, Wand-Ext-ERDG-2, Wand-Ext-ERDG-3, Wand-Ext-ERDG-4",
    )
    assert not [n for n in fzk.provenance if "touching the outer ring" in n]
    assert fzk.outline.bounds == pytest.approx((0, 0, 12, 10), abs=1e-6) and fzk.exterior_thickness == 0.3
    assert sorted((w.path, w.thickness) for w in fzk.walls) == [
        (((3.95, 9.7), (3.95, 0.3)), 0.1),
        (((4.0, 6.55), (11.7, 6.55)), 0.1),
    ]
    assert [(d.id, d.at) for d in fzk.doors] == [("innentuer", (3.95, 4.7)), ("schlafzimmertuer", (7.4, 6.55))]
    assert [n.split(": ")[0] for n in _notes(fzk, "space ")] == [
        "space 'Flur' (1)",
        "space 'Wohnen' (2)",
        "space 'Kueche' (3)",
        "space 'Schlafzimmer' (4)",
    ]
    assert _space_area(fzk) == pytest.approx(7.6 + 39.5 + 33.8 + 23.6)  # 104.5 of the 120 m2
    assert fzk.occupant_count == 8  # floor(120 / 13.94)


def test_internal_boundary_beats_geometry(tmp_path):
    """A wall on the outer ring whose only boundary is INTERNAL is not exterior: the ring of the
    other three stays open (geometry alone would have closed it)."""
    b = ModelBuilder()
    st, walls = _shell(b, size=(6, 5))
    room = b.space(st, "R1", (0.25, 0.25, 5.75, 4.75))
    for w, kind in zip(walls, ("EXTERNAL", "EXTERNAL", "EXTERNAL", "INTERNAL")):
        b.boundary(room, w, kind)
    with pytest.raises(GeometryError, match=r"storey 'Ground' do not close a ring \(3 found\)"):
        read_ifc(b.write(tmp_path / "internal.ifc"))


def test_upper_storey_with_two_gable_walls_does_not_close(built):
    """Dachgeschoss: two walls with EXTERNAL boundaries under a roof never make a ring."""
    path = built["fzk"]
    with pytest.raises(GeometryError) as exc:
        read_ifc(path, storey="Dachgeschoss")
    assert str(exc.value) == (
        f"{path}: exterior walls of storey 'Dachgeschoss' do not close a ring (2 found); check IsExternal on its walls"
    )


# ---------------------------------------------------------------------- doors and exits
def test_duplex_exits_are_the_external_doors(built, duplex):
    """Exactly the doors with Pset_DoorCommon.IsExternal on Level 1 become exits, each at its
    centre on the outline with its OverallWidth; IsExternal = FALSE doors stay interior."""
    model = ifcopenshell.open(str(built["duplex"]))
    level1 = next(s for s in model.by_type("IfcBuildingStorey") if s.Name == "Level 1")
    external = {
        d.GlobalId
        for d in ifc_element.get_decomposition(level1)
        if d.is_a("IfcDoor") and ifc_element.get_pset(d, "Pset_DoorCommon", "IsExternal")
    }
    assert len(external) == 3 and {e.meta["GlobalId"] for e in duplex.exits} == external
    # Revit's type name says nothing of this door: the front door is named after the Foyer it opens into
    assert [(e.id, e.at, e.width) for e in duplex.exits] == [
        ("foyer", (8.0, 2.625), 1.25),
        ("back-a", (5.405, 0.0), 0.81),
        ("front-b", (0.0, 9.3), 1.4),
    ]
    assert duplex.entrance.meta["name"] == DUPLEX_FRONT
    assert len(_notes(duplex, "exit ")) == 3 and all("(IsExternal, " in n for n in _notes(duplex, "exit "))


def test_door_rules_flag_host_wall_and_outline(tmp_path):
    """Doors set 0.6 m into the building are exits only when said to be external (the pset, or an
    exterior host wall through IfcRelFillsElement); unmarked they are interior doors; marked but
    1.5 m in, they stay interior with a warning."""
    b = ModelBuilder()
    st, (s, e, n, w) = _shell(b)
    b.door(st, wall=s, offset=1.0, inset=0.6, width=1.0, name="Pset", external=True)
    b.door(st, wall=e, offset=1.0, inset=0.6, width=1.0, name="Host", fill=True)
    b.door(st, wall=n, offset=1.0, inset=0.6, width=1.0, name="Plain")
    deep = b.door(st, wall=w, offset=1.0, inset=1.5, width=1.0, name="Deep", external=True)
    b.door(st, wall=w, offset=5.0, width=1.2, name="Flush")  # in the wall, nothing said: on the outline
    plan = read_ifc(b.write(tmp_path / "doors.ifc"))
    assert [(x.id, x.at, x.width) for x in plan.exits] == [
        ("flush", (0.0, 2.4), 1.2),
        ("pset", (1.5, 0.0), 1.0),
        ("host", (10.0, 1.5), 1.0),
    ]
    assert _notes(plan, "exit ") == [
        "exit 'pset' from door 'Pset' (IsExternal, 1.00 m)",
        "exit 'host' from door 'Host' (exterior host wall, 1.00 m)",
        "exit 'flush' from door 'Flush' (on the outline, 1.20 m)",
    ]
    assert [(d.id, d.at) for d in plan.doors] == [("plain", (8.5, 7.275)), ("deep", (1.625, 6.5))]
    warning = (
        f"warning: IfcDoor {deep.GlobalId}: marked external but 1.50 m inside the outline; kept as an interior door"
    )
    assert _notes(plan, "warning: ") == [warning]
    assert [n.code for n in plan.provenance if not isinstance(n, str)] == ["F131"]


def test_exit_ids_from_names_tags_and_revit(tmp_path):
    """Ids: Revit's Family:Type:ElementId -> family-id, else Name, else Tag, else 'door'; ASCII,
    lower case, made unique."""
    b = ModelBuilder()
    st, (south, *_) = _shell(b, size=(14, 6))
    for i, (name, tag) in enumerate(
        ((DUPLEX_FRONT, None), (None, "T-12"), ("Front", None), ("Front", None), (None, None), ("Haustür", "X"))
    ):
        b.door(st, wall=south, offset=1.0 + 2.0 * i, width=1.5 if i == 0 else 1.0, name=name, tag=tag)
    plan = read_ifc(b.write(tmp_path / "ids.ifc"))
    assert [(e.id, e.at[0], e.meta["name"]) for e in plan.exits] == [
        ("m-single-flush-146596", 1.75, DUPLEX_FRONT),
        ("t-12", 3.5, "T-12"),
        ("front", 5.5, "Front"),
        ("front-2", 7.5, "Front"),
        ("door", 9.5, ""),
        ("haustur", 11.5, "Haustür"),
    ]


def test_sidecar_exit_rescues_a_model_without_doors(tmp_path):
    path = box_model(tmp_path / "nodoor.ifc", doors=())
    with pytest.raises(GeometryError) as exc:
        read_ifc(path)
    assert str(exc.value) == f"{path}: no exterior doors on storey 'Ground': give --entrance or a sidecar"
    car = tmp_path / "car.yaml"
    car.write_text("exits: [{id: front, at: [2, -0.1], width: 1.2}]\n", encoding="utf-8")
    plan = read_ifc(path, sidecar=car)
    assert plan.entrance.id == "front" and plan.entrance.at == pytest.approx((2.0, 0.0))


# ---------------------------------------------------------------------- the entrance
def test_entrance_into_an_entry_space_beats_a_wider_door(fzk, duplex):
    """FZK: Haustuer (1.01 m, measured: no OverallWidth) opens into the Flur, the terrace door is
    2.01 m; duplex: the 1.25 m Foyer door wins over unit B's 1.4 m front door into a Living."""
    assert [(e.id, e.role, e.at, e.width) for e in fzk.exits] == [
        ("haustuer", "main_entrance", (12.0, 6.005), 1.01),
        ("terrassentuer", "exit", (7.005, 0.0), 2.01),
    ]
    assert _notes(fzk, "entrance ") == ["entrance 'haustuer': opens into space 'Flur'"]
    assert duplex.entrance.id == "foyer" and duplex.entrance.width == 1.25
    assert duplex.exit("front-b").width == 1.4
    assert _notes(duplex, "entrance ") == ["entrance 'foyer': opens into space 'Foyer'"]


def test_entrance_is_the_widest_door_when_no_space_is_an_entry(tmp_path):
    plan = read_ifc(
        box_model(tmp_path / "nolobby.ifc", doors=((4.0, 0.0, 0.0, 1.0), (10.0, 3.0, 90.0, 1.8)), space="Office")
    )
    assert plan.entrance.id == "d2" and plan.entrance.at == pytest.approx((10.0, 3.9))
    assert _notes(plan, "entrance ") == ["entrance 'd2': widest exterior door"]


def test_entrance_is_the_widest_of_the_doors_into_entry_spaces(tmp_path):
    """Doors of 1.2 m into a Lobby, 1.5 m into a space whose LongName is Vestibule and 2.0 m into
    an Office: the 1.5 m one; the others keep their order behind it."""
    b = ModelBuilder()
    st, (s, e, n, _) = _shell(b, size=(12, 8))
    b.door(st, wall=s, offset=1.0, width=1.2, name="A")
    b.door(st, wall=n, offset=2.0, width=1.5, name="B")
    b.door(st, wall=e, offset=3.0, width=2.0, name="C")
    b.space(st, "Lobby", (0.25, 0.25, 3.0, 3.0))
    b.space(st, "V1", (8.0, 5.0, 11.75, 7.75), long_name="Vestibule")
    b.space(st, "Office", (9.0, 0.25, 11.75, 4.9))
    plan = read_ifc(b.write(tmp_path / "entries.ifc"))
    assert [(x.id, x.width, x.at) for x in plan.exits] == [
        ("b", 1.5, (9.25, 8.0)),
        ("a", 1.2, (1.6, 0.0)),
        ("c", 2.0, (12.0, 4.0)),
    ]
    assert plan.entrance.id == "b" and _notes(plan, "entrance ") == ["entrance 'b': opens into space 'Vestibule'"]


def test_entrance_by_space_boundary_alone(tmp_path):
    """A space named Main Entry 4 m from every door counts only through its IfcRelSpaceBoundary
    with a door: with it, that door is the entrance; without it, the wider door is."""

    def build(path, linked):
        b = ModelBuilder()
        st, (s, e, *_) = _shell(b)
        south = b.door(st, wall=s, offset=2.0, width=1.0, name="South")
        b.door(st, wall=e, offset=1.0, width=1.6, name="East")
        entry = b.space(st, "A100", (5.0, 4.0, 9.0, 7.0), long_name="Main Entry")
        if linked:
            b.boundary(entry, south, "EXTERNAL")
        return read_ifc(b.write(path))

    linked = build(tmp_path / "linked.ifc", True)
    assert (linked.entrance.id, linked.entrance.at) == ("south", (2.5, 0.0))
    assert _notes(linked, "entrance ") == ["entrance 'south': opens into space 'Main Entry'"]
    alone = build(tmp_path / "alone.ifc", False)
    assert (alone.entrance.id, alone.entrance.at) == ("east", (10.0, 1.8))
    assert _notes(alone, "entrance ") == ["entrance 'east': widest exterior door"]


def test_entrance_option_and_sidecar(box_ifc, tmp_path):
    assert read_ifc(box_ifc, entrance="D2").entrance.id == "d2"
    car = tmp_path / "box.yaml"
    car.write_text(
        "entrance: d2\noccupants: {count: 3}\n"
        "hiding_places:\n  - {space: lobby, capacity: 4, protected: true}\n"
        "  - {id: closet, area: [[7, 6], [9, 6], [9, 7.5], [7, 7.5]], capacity: 2}\n"
        "shooter_spawn: {center: [8, 4], size: [2, 2]}\n",
        encoding="utf-8",
    )
    plan = load_plan(box_ifc, sidecar=str(car))
    assert plan.entrance.id == "d2" and plan.occupant_count == 3
    lobby, closet = plan.hiding_places
    assert (lobby.id, lobby.capacity, lobby.protected) == ("hide-lobby", 4, True)
    assert lobby.area.area == pytest.approx(12.0, abs=0.05)
    assert (closet.id, closet.capacity, closet.area.area) == ("closet", 2, pytest.approx(3.0))
    assert plan.shooter_spawn.center == (8.0, 4.0)


# ---------------------------------------------------------------------- units
def test_millimetre_model_is_read_in_metres(tmp_path, openhouse):
    """A millimetre file comes out in metres: outline, thicknesses, OverallWidth and a width
    measured from the door's box, space areas and storey elevations."""
    b = ModelBuilder(unit="MILLIMETRE")
    st, (south, east, *_) = _shell(b)
    b.storey("Level 1", 3.0)
    b.door(st, wall=south, offset=4.0, width=1.0, name="Given")
    b.door(st, wall=east, offset=3.0, width=1.8, name="Measured", overall_width=False)
    b.space(st, "Lobby", (0.25, 0.25, 4.25, 3.25))
    path = b.write(tmp_path / "mm.ifc")
    plan = read_ifc(path)
    assert _notes(plan, "length unit 0.001 m (geometry converted to metres)")
    assert plan.outline.bounds == pytest.approx((0, 0, 10, 8), abs=1e-6) and plan.area == pytest.approx(80.0, rel=1e-6)
    assert plan.exterior_thickness == 0.25
    assert [(e.id, e.at, e.width) for e in plan.exits] == [("given", (4.5, 0.0), 1.0), ("measured", (10.0, 3.9), 1.8)]
    assert _notes(plan, "space ") == [
        "space 'Lobby' (Lobby): 12.0 m2 (IfcExtrudedAreaSolid of IfcArbitraryClosedProfileDef)"
    ]
    assert [s.elevation for s in storeys(open_model(path))] == [0.0, 3.0]
    # IfcOpenHouse stand-in: millimetres, 0.36 m walls, the host-wall door on the east side.
    assert openhouse.outline.bounds == pytest.approx((-5, -0.18, 5, 5.18), abs=1e-6)
    assert openhouse.exterior_thickness == 0.36 and openhouse.area == pytest.approx(53.6)
    (e,) = openhouse.exits
    assert (e.id, e.at, e.width, e.is_entrance) == ("door", (5.0, 2.5), 1.0, True)
    assert _notes(openhouse, "exit 'door' from door ")[0].endswith("(exterior host wall, 1.00 m)")
    assert _notes(openhouse, "4 exterior walls by touching the outer ring")


# ---------------------------------------------------------------------- hiding places, sidecar
def test_hiding_space_option(box_ifc):
    (h,) = read_ifc(box_ifc, hiding_spaces=("LOBBY",)).hiding_places
    assert h.id == "hide-lobby" and h.capacity is None and h.area.area == pytest.approx(12.0, abs=0.05)
    with pytest.raises(PlanError, match=r"no IfcSpace 'Loby'.*did you mean 'Lobby'"):
        read_ifc(box_ifc, hiding_spaces=("Loby",))


def test_sidecar_errors_name_the_sidecar(box_ifc, tmp_path):
    car = tmp_path / "car.yaml"
    car.write_text("hiding_place: []\n", encoding="utf-8")
    with pytest.raises(PlanFormatError) as exc:
        read_ifc(box_ifc, sidecar=car)
    assert str(exc.value).startswith(f"{car}: hiding_place: unknown key") and "hiding_places" in str(exc.value)
    car.write_text("hiding_places: [{space: Attic}]\n", encoding="utf-8")
    with pytest.raises(PlanError, match=r"car\.yaml: hiding_places\[0\]\.space: no IfcSpace 'Attic'"):
        read_ifc(box_ifc, sidecar=car)
    car.write_text("occupants: -2\n", encoding="utf-8")
    with pytest.raises(PlanFormatError, match="occupants: expected a whole number"):
        read_ifc(box_ifc, sidecar=car)


# ---------------------------------------------------------------------- convert, files, CLI, time
@pytest.mark.parametrize(("model", "space", "area"), [("fzk", "Schlafzimmer", 23.56), ("duplex", "Foyer", 25.575)])
def test_convert_round_trip(built, model, space, area, tmp_path, run_cli):
    """``convert`` IFC -> YAML through the CLI, then reading the YAML gives the same plan: walls,
    exits with their GlobalIds, doors, the hiding place, spawn and occupants."""
    src, out = built[model], tmp_path / f"{model}.yaml"
    res = run_cli("convert", src, out, "--hiding-space", space)
    assert res.code == 0, res.err
    plan = read_ifc(src, hiding_spaces=(space,))
    assert res.out.strip() == (
        f"wrote {out} ({plan.name}: {len(plan.walls)} walls, {len(plan.exits)} exits, 1 hiding places)"
    )
    back = load_plan(out)
    assert plan_differences(plan, back) == []
    assert back.fingerprint() == plan.fingerprint()
    assert [(e.id, e.meta["GlobalId"]) for e in back.exits] == [(e.id, e.meta["GlobalId"]) for e in plan.exits]
    (h,) = back.hiding_places
    assert h.id == f"hide-{space.lower()}" and h.area.area == pytest.approx(area, abs=0.01)


def test_not_ifc_and_truncated(box_ifc, tmp_path):
    junk = tmp_path / "plan.ifc"
    junk.write_text("asi_layout: 1\nname: not an ifc\n", encoding="utf-8")
    with pytest.raises(PlanFormatError, match=r"plan\.ifc: not an IFC file"):
        load_plan(junk)
    cut = tmp_path / "cut.ifc"
    data = box_ifc.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(PlanFormatError, match=r"cut\.ifc: truncated IFC file"):
        load_plan(cut)
    garbled = tmp_path / "garbled.ifc"
    garbled.write_text("ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n#1=IFCWALL(;;\nENDSEC;\nEND-ISO-10303-21;\n")
    with pytest.raises(PlanFormatError, match="not a readable IFC file"):
        load_plan(garbled)
    # a header ifcopenshell's own parser dies on (a segmentation fault): refused before it sees it
    bad_header = tmp_path / "header.ifc"
    bad_header.write_bytes(
        data.replace(b"FILE_SCHEMA(('IFC4'));", b"FILE_SCHEMA(IfcOpenShell 0.8','x');\nFILE_SCHEMA(('IFC4'));", 1)
    )
    with pytest.raises(
        PlanFormatError,
        match=r"header\.ifc: not a readable IFC file: malformed STEP header "
        r"\(unexpected b'IfcOpenShell",
    ):
        load_plan(bad_header)


def test_cli_reports_one_line(box_ifc, run_cli):
    res = run_cli("validate", box_ifc, "--storey", "Attic")
    assert res.code == 2 and len(res.err_lines) == 1 and "no storey 'Attic'" in res.err


def test_import_time_under_5_s(built):
    """Each built model imports (open, triangulate, cut, classify, validate) in well under 5 s."""
    times = {}
    for name, path in built.items():
        t0 = time.perf_counter()
        plan = load_plan(path)
        times[name] = time.perf_counter() - t0
        assert plan.exits
    assert all(t < 5.0 for t in times.values()), times


def test_an_absurdly_large_outline_is_refused_by_its_size(tmp_path):
    """A 1,000 km box (metres for millimetres, say) is one line naming the outline and the limit."""
    b = ModelBuilder()
    ground = b.storey("Ground", 0.0)
    b.box_walls(ground, 0, 0, 1_000_000, 1_000_000)
    b.door(ground, at=(4.0, 0.0), angle=0.0, width=1.0, name="D1")
    path = b.write(tmp_path / "huge.ifc")
    with pytest.raises(
        GeometryError,
        match=r"footprint.outline: outline spans 1,000,000 m; buildings larger "
        r"than 2,000 m are refused \(wrong units\?\)",
    ):
        read_ifc(path)
