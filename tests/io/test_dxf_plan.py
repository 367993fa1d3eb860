"""DXF drawings read as plans: walls, doors, exits, areas and units as CAD users draw them (issue 30).

Every drawing is written with ezdxf into tmp_path and read back through ``load_plan``; the
numbers checked are the ones a wrong reader gets wrong: area (1 %), exit count (exact), exit
widths (2 cm), door count (exact).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

ezdxf = pytest.importorskip("ezdxf")

from asi_design.core.errors import PlanError  # noqa: E402
from asi_design.io.registry import load_plan, save_plan  # noqa: E402
from asi_design.testing import reference_plan  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
MM, FT = 4, 2  # $INSUNITS codes


def _door_block(doc, name="DOOR-900", width=900.0):
    """A swing-door block drawn from its hinge at the origin, the opening along +x (CAD's usual)."""
    blk = doc.blocks.new(name)
    blk.add_line((0, 0), (0, width))
    blk.add_arc((0, 0), width, 0, 90)
    return blk


def _office_box(units=MM, k=1000.0, *, outline_as_lines=False, gap_doors=False, nudge=0.0):
    """A 20 x 10 m box (in units of ``k`` per metre): a wall at x 10 with a door, two exits.

    The outline is the outer face on A-WALL-EXTR; the partition is on A-WALL; exits are door
    blocks on A-DOOR-EXIT (the west one with an ID attribute) and the entrance a line across the
    opening on A-DOOR-ENTR.
    """
    doc = ezdxf.new("R2013", setup=False)
    doc.header["$INSUNITS"] = units
    msp = doc.modelspace()
    w, h = 20 * k, 10 * k
    ring = [(0, 0), (w, 0), (w, h), (0, h)]
    if outline_as_lines:  # four lines whose ends miss each other by ``nudge``
        for a, b in zip(ring, ring[1:] + ring[:1], strict=True):
            msp.add_line(a, (b[0] + nudge * k, b[1] - nudge * k), dxfattribs={"layer": "A-WALL-EXTR"})
    else:
        msp.add_lwpolyline(ring, close=True, dxfattribs={"layer": "A-WALL-EXTR"})
    if gap_doors:  # the partition drawn in two pieces with a 0.9 m gap at y 5
        msp.add_line((10 * k, 0), (10 * k, 4.55 * k), dxfattribs={"layer": "A-WALL"})
        msp.add_lwpolyline([(10 * k, 5.45 * k), (10 * k, h)], dxfattribs={"layer": "A-WALL"})
    else:
        msp.add_lwpolyline([(10 * k, 0), (10 * k, h)], dxfattribs={"layer": "A-WALL"})
        _door_block(doc, width=0.9 * k)
        # hinge at (10, 4.55), the opening running north along the wall
        msp.add_blockref("DOOR-900", (10 * k, 4.55 * k), dxfattribs={"layer": "A-DOOR", "rotation": 90})
    _door_block(doc, "EXIT-1200", 1.2 * k)
    ref = msp.add_blockref("EXIT-1200", (0, 5.6 * k), dxfattribs={"layer": "A-DOOR-EXIT", "rotation": -90})
    ref.add_attrib("ID", "west", (0, 5 * k))
    msp.add_blockref("EXIT-1200", (w, 4.4 * k), dxfattribs={"layer": "A-DOOR-EXIT", "rotation": 90})
    msp.add_line((4 * k, h), (6 * k, h), dxfattribs={"layer": "A-DOOR-ENTR"})  # a 2 m entrance
    msp.add_lwpolyline(
        [(14 * k, 6 * k), (18 * k, 6 * k), (18 * k, 9 * k), (14 * k, 9 * k)],
        close=True,
        dxfattribs={"layer": "A-AREA-HIDE"},
    )
    msp.add_text("closet 6", dxfattribs={"layer": "A-AREA-HIDE", "insert": (15 * k, 7 * k)})
    msp.add_lwpolyline(
        [(2 * k, 2 * k), (3 * k, 2 * k), (3 * k, 3 * k), (2 * k, 3 * k)], close=True, dxfattribs={"layer": "A-FURN"}
    )
    msp.add_circle((15 * k, 2 * k), 0.2 * k, dxfattribs={"layer": "A-COLS"})
    msp.add_lwpolyline(
        [(4 * k, 7 * k), (6 * k, 7 * k), (6 * k, 9 * k), (4 * k, 9 * k)], close=True, dxfattribs={"layer": "A-SPAWN"}
    )
    return doc


def _save(doc, tmp_path: Path, name="plan.dxf") -> Path:
    p = tmp_path / name
    doc.saveas(p)
    return p


def _check_box(plan):
    assert plan.area == pytest.approx(200.0, rel=0.01)
    assert len(plan.exits) == 3
    widths = {e.id: e.width for e in plan.exits}
    assert widths["west"] == pytest.approx(1.2, abs=0.02)
    assert sorted(round(w, 2) for w in widths.values()) == [1.2, 1.2, 2.0]
    assert plan.entrance is not None and plan.entrance.width == pytest.approx(2.0, abs=0.02)
    assert len(plan.doors) == 1
    assert plan.doors[0].width == pytest.approx(0.9, abs=0.02)
    assert math.dist(plan.doors[0].at, (10.0, 5.0)) < 0.02
    assert [(h.id, h.capacity) for h in plan.hiding_places] == [("closet", 6)]
    assert len(plan.obstacles) == 2 and sorted(o.blocks_sight for o in plan.obstacles) == [False, True]
    assert plan.shooter_spawn is not None and plan.shooter_spawn.center == pytest.approx((5.0, 8.0))


def test_walls_as_polylines_doors_as_blocks_in_mm(tmp_path):
    plan = load_plan(_save(_office_box(), tmp_path))
    _check_box(plan)
    assert plan.exterior_thickness == 0.3  # no inner face drawn: the default


def test_feet_and_walls_as_lines_with_gaps_healed(tmp_path):
    # the outline's four lines miss each other by 3 cm (within the 5 cm tolerance)
    doc = _office_box(FT, 1 / 0.3048, outline_as_lines=True, nudge=0.03)
    plan = load_plan(_save(doc, tmp_path))
    _check_box(plan)
    assert "F150" in {getattr(n, "code", "") for n in plan.provenance}


def test_doors_drawn_as_gaps_become_doors_and_validate_reports_them(tmp_path, run_cli):
    path = _save(_office_box(gap_doors=True), tmp_path)
    plan = load_plan(path)
    _check_box(plan)
    res = run_cli("validate", path)
    assert res.code == 0, res.err
    assert "F151" in res.out + res.err


def test_wall_pairs_are_one_wall_of_their_spacing(tmp_path):
    doc = _office_box()
    msp = doc.modelspace()
    # a second partition at x 5 drawn as its two faces 200 mm apart
    msp.add_line((4900, 0), (4900, 10000), dxfattribs={"layer": "A-WALL"})
    msp.add_line((5100, 0), (5100, 10000), dxfattribs={"layer": "A-WALL"})
    plan = load_plan(_save(doc, tmp_path))
    thick = [w for w in plan.walls if w.thickness]
    assert len(thick) == 1 and thick[0].thickness == pytest.approx(0.2)
    assert {round(x, 3) for x, _ in thick[0].path} == {5.0}


def test_door_swing_arcs_and_width_attributes(tmp_path):
    doc = _office_box()
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 7000), (10000, 7000)], dxfattribs={"layer": "A-WALL"})
    msp.add_arc((3000, 7000), 800, 0, 90, dxfattribs={"layer": "A-DOOR"})  # a swing: hinge, 0.8 m leaf
    blk = doc.blocks.new("SLIDING")  # a block with nothing to measure but its WIDTH attribute
    blk.add_attdef("WIDTH", (0, 0))
    ref = msp.add_blockref("SLIDING", (7000, 7000), dxfattribs={"layer": "A-DOOR"})
    ref.add_attrib("WIDTH", "1000", (7000, 7000))
    plan = load_plan(_save(doc, tmp_path))
    widths = sorted(round(d.width, 3) for d in plan.doors)
    assert widths == [0.8, 0.9, 1.0]
    swing = next(d for d in plan.doors if round(d.width, 3) == 0.8)
    assert math.dist(swing.at, (3.4, 7.0)) < 0.02


def test_sidecar_maps_layers_blocks_and_units(tmp_path):
    doc = ezdxf.new("R2013", setup=False)  # no $INSUNITS: the sidecar says cm
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (1200, 0), (1200, 800), (0, 800)], close=True, dxfattribs={"layer": "AUSSENWAND"})
    msp.add_lwpolyline([(600, 0), (600, 800)], dxfattribs={"layer": "WAENDE"})
    doc.blocks.new("TUER")
    msp.add_blockref("TUER", (600, 400), dxfattribs={"layer": "0"})
    msp.add_line((0, 300), (0, 450), dxfattribs={"layer": "NOTAUSGANG"})
    path = _save(doc, tmp_path)
    (tmp_path / "plan.dxf.yaml").write_text(
        "units: cm\nlayers: {AUSSENWAND: outline, WAENDE: wall, NOTAUSGANG: exit}\n"
        "blocks: {TUER: {kind: door, width: 0.9}}\noccupants: 12\nname: Schule\n",
        encoding="utf-8",
    )
    plan = load_plan(path)
    assert plan.area == pytest.approx(96.0, rel=0.01)
    assert plan.name == "Schule" and plan.occupant_count == 12
    assert len(plan.doors) == 1 and plan.doors[0].width == pytest.approx(0.9)
    assert len(plan.exits) == 1 and plan.exits[0].width == pytest.approx(1.5, abs=0.02)
    assert plan.entrance is not None  # the only exit, with an F152 warning
    assert "F152" in {getattr(n, "code", "") for n in plan.provenance}


def test_convert_dxf_to_yaml_and_usda(tmp_path, run_cli):
    path = _save(_office_box(), tmp_path)
    for out in ("plan.yaml", "plan.usda"):
        res = run_cli("convert", path, tmp_path / out)
        assert res.code == 0, res.err
        _check_box(load_plan(tmp_path / out))


# ---------------------------------------------------------------------- bad drawings
def _no_walls(doc):
    for e in list(doc.modelspace().query("*[layer=='A-WALL-EXTR' | layer=='A-WALL']")):
        doc.modelspace().delete_entity(e)


def _open_outline(doc):
    msp = doc.modelspace()
    for e in list(msp.query("*[layer=='A-WALL-EXTR']")):
        msp.delete_entity(e)
    msp.add_lwpolyline([(0, 0), (20000, 0), (20000, 10000), (0, 10000), (0, 3000)], dxfattribs={"layer": "A-WALL-EXTR"})


def _no_units(doc):
    doc.header["$INSUNITS"] = 0


def _widthless_door(doc):
    doc.blocks.new("DOOR-EMPTY")
    doc.modelspace().add_blockref("DOOR-EMPTY", (10000, 8000), dxfattribs={"layer": "A-DOOR"})


def _nan_wall(doc):
    doc.modelspace().add_line((5000, 0), (float("nan"), 10000), dxfattribs={"layer": "A-WALL"})


def _infinite_column(doc):
    doc.layers.add("A-FURN")
    doc.modelspace().add_circle((8000, 5000), float("inf"), dxfattribs={"layer": "A-FURN"})


@pytest.mark.parametrize(
    ("spoil", "words"),
    [
        (_nan_wall, "layer A-WALL, LINE #"),  # a NaN parses as a number; it must not reach the healing
        (_infinite_column, "layer A-FURN, CIRCLE #"),
        (_no_walls, "layers: no wall layer"),
        (_open_outline, "entity #"),
        (_no_units, "$INSUNITS: $INSUNITS is not set"),
        (_widthless_door, "layer A-DOOR, INSERT #"),
    ],
)
def test_bad_drawings_are_one_line_naming_file_and_entity(tmp_path, run_cli, spoil, words):
    doc = _office_box()
    spoil(doc)
    path = _save(doc, tmp_path)
    with pytest.raises(PlanError):
        load_plan(path)
    res = run_cli("convert", path, tmp_path / "out.yaml")
    assert res.code == 2
    line = res.err.strip()
    assert len(line.splitlines()) == 1, res.err
    assert str(path) in line and words in line, line
    assert not (tmp_path / "out.yaml").exists()


# ---------------------------------------------------------------------- the office, both ways
def test_the_same_plan_writes_the_same_bytes(tmp_path):
    """No clock and no random GUID in the file (ezdxf stamps both unless told otherwise), and the
    option that says so is left as it was found."""
    before = ezdxf.options.write_fixed_meta_data_for_testing
    save_plan(reference_plan(), tmp_path / "a.dxf")
    time.sleep(0.01)
    save_plan(reference_plan(), tmp_path / "b.dxf")
    a, b = (tmp_path / "a.dxf").read_bytes(), (tmp_path / "b.dxf").read_bytes()
    assert a == b and len(a) > 10_000
    assert ezdxf.options.write_fixed_meta_data_for_testing == before


def test_office_round_trip_keeps_the_plan(tmp_path):
    office = load_plan(ROOT / "layouts" / "office.yaml")
    back = load_plan(save_plan(office, tmp_path / "office.dxf"))
    assert back.area == pytest.approx(office.area, rel=1e-6)
    assert [(e.id, e.role, round(e.width, 3)) for e in back.exits] == [
        (e.id, e.role, round(e.width, 3)) for e in office.exits
    ]
    assert len(back.doors) == len(office.doors)
    assert [(h.id, h.capacity) for h in back.hiding_places] == [(h.id, h.capacity) for h in office.hiding_places]
    assert back.occupant_count == office.occupant_count and back.exterior_thickness == pytest.approx(0.3)
    assert back.walkable.symmetric_difference(office.walkable).area < 0.01


def test_office_from_dxf_evaluates_to_the_office_rates(tmp_path):
    from asi_design.shooters import get_shooter
    from asi_design.sim import run_episodes
    from asi_design.world.build import build_world

    office = load_plan(ROOT / "layouts" / "office.yaml")
    back = load_plan(save_plan(office, tmp_path / "office.dxf"))
    n = 60
    rates = {}
    for label, plan in (("yaml", office), ("dxf", back)):
        recs = run_episodes(build_world(plan), get_shooter("ppo"), n_runs=n, seed=11)  # evaluate's shooter
        rates[label] = {
            k: np.array([getattr(r, k) for r in recs]) for k in ("evacuation_rate", "harm_rate", "sheltered_rate")
        }
    for k, yaml_rates in rates["yaml"].items():
        mean, half = yaml_rates.mean(), 1.96 * yaml_rates.std(ddof=1) / math.sqrt(n) + 1e-9
        assert abs(rates["dxf"][k].mean() - mean) <= half, (k, rates["dxf"][k].mean(), mean, half)


@pytest.mark.parametrize(
    "content, words",
    [
        (b"0\nSECTION\n", "StopIteration"),  # a file cut off after its first tag
        (b"\x00\x01\x02 binary junk", "not a DXF file"),
        (b"hello, this is a letter\n", "not a readable DXF file"),
    ],
)
def test_files_that_are_no_drawing_are_one_line(tmp_path, run_cli, content, words):
    path = tmp_path / "plan.dxf"
    path.write_bytes(content)
    r = run_cli("convert", path, tmp_path / "out.yaml")
    assert r.code == 2 and len(r.err_lines) == 1 and str(path) in r.err_lines[0] and words in r.err_lines[0]
    assert "Traceback" not in r.err and not (tmp_path / "out.yaml").exists()
    # and a drawing cut in half, as a failed copy leaves it
    whole = _save(_office_box(), tmp_path, "whole.dxf").read_bytes()
    path.write_bytes(whole[: len(whole) // 2])
    r = run_cli("validate", path)
    assert r.code == 2 and len(r.err_lines) == 1 and str(path) in r.err_lines[0]


def test_a_drawing_larger_than_a_plan_is_refused_before_it_is_read(tmp_path, run_cli, monkeypatch):
    from asi_design.io import _dxf_entities

    path = _save(_office_box(), tmp_path)
    monkeypatch.setattr(_dxf_entities, "MAX_DXF_BYTES", 1000)
    r = run_cli("validate", path)
    assert r.code == 2 and "MiB is more than a floor plan's drawing" in r.err_lines[0], r.err
