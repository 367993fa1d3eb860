"""DXF buildings (issue 30, item 2): storeys by layer prefix or a file each, stairs on a stair layer.

Two storeys of 24 x 12 m (as docs/formats.md's two-storey clinic): a stair enclosure east of a
wall at x 18 with a 1.2 m door, the stair's footprint a closed polyline on ``A-FLOR-STRS`` with
its id as a TEXT inside; the ground floor has a 2 m entrance (a LINE on ``A-DOOR-ENTR``) and a
1 m exit from the enclosure; the upper floor has no exit. Read back: two levels, one flight, each
storey's area (1 %), exits and doors (exact), occupants per storey, and people upstairs leave by
the stair.
"""

from __future__ import annotations

from pathlib import Path

import pytest

ezdxf = pytest.importorskip("ezdxf")

from asi_design.core.errors import PlanError  # noqa: E402
from asi_design.io.registry import load_plan  # noqa: E402

M, MM = 6, 4  # $INSUNITS codes


def _door_block(doc, k: float):
    if "DOOR-1200" not in doc.blocks:
        blk = doc.blocks.new("DOOR-1200")
        blk.add_line((0, 0), (0, 1.2 * k))
        blk.add_arc((0, 0), 1.2 * k, 0, 90)


def _storey(doc, pre: str, *, ground: bool, k: float = 1.0, stair_label: str | None = "stair"):
    """One storey on layers ``pre + A-...`` (``k`` drawing units per metre)."""
    msp = doc.modelspace()
    ring = [(0, 0), (24 * k, 0), (24 * k, 12 * k), (0, 12 * k)]
    msp.add_lwpolyline(ring, close=True, dxfattribs={"layer": pre + "A-WALL-EXTR"})
    msp.add_lwpolyline([(18 * k, 0), (18 * k, 12 * k)], dxfattribs={"layer": pre + "A-WALL"})
    _door_block(doc, k)
    msp.add_blockref("DOOR-1200", (18 * k, 5.4 * k), dxfattribs={"layer": pre + "A-DOOR", "rotation": 90})
    stair = [(18.5 * k, 1 * k), (23.5 * k, 1 * k), (23.5 * k, 11 * k), (18.5 * k, 11 * k)]
    msp.add_lwpolyline(stair, close=True, dxfattribs={"layer": pre + "A-FLOR-STRS"})
    if stair_label:
        msp.add_text(stair_label, dxfattribs={"layer": pre + "A-FLOR-STRS", "insert": (20 * k, 6 * k)})
    if ground:
        msp.add_line((0, 5 * k), (0, 7 * k), dxfattribs={"layer": pre + "A-DOOR-ENTR"})
        msp.add_line((20.5 * k, 0), (21.5 * k, 0), dxfattribs={"layer": pre + "A-DOOR-EXIT"})


def _by_prefix(tmp_path: Path, sidecar: str | None = None) -> Path:
    doc = ezdxf.new("R2013", setup=False)
    doc.header["$INSUNITS"] = M
    _storey(doc, "L0-", ground=True)
    _storey(doc, "L1-", ground=False)
    doc.modelspace().add_line((0, -5), (24, -5), dxfattribs={"layer": "TITLE"})  # nobody's
    path = tmp_path / "clinic.dxf"
    doc.saveas(path)
    (tmp_path / "clinic.dxf.yaml").write_text(
        sidecar
        or "name: Clinic\n"
        "storeys:\n"
        "  - {id: ground, name: Ground floor, elevation: 0, prefix: L0-, occupants: 20}\n"
        "  - {id: first, elevation: 3.5, prefix: L1-, occupants: 30}\n"
        "stairs:\n"
        "  - {id: stair, storeys: [ground, first], width: 1.2}\n",
        encoding="utf-8",
    )
    return path


def _by_file(tmp_path: Path) -> Path:
    """ground.dxf in metres, first.dxf in millimetres (its own units), the stair unlabelled."""
    g = ezdxf.new("R2013", setup=False)
    g.header["$INSUNITS"] = M
    _storey(g, "", ground=True, stair_label=None)
    g.saveas(tmp_path / "ground.dxf")
    f = ezdxf.new("R2013", setup=False)
    f.header["$INSUNITS"] = MM
    f.header.custom_vars.append("ASI_OCCUPANTS", "30")
    _storey(f, "", ground=False, k=1000.0, stair_label=None)
    (tmp_path / "floors").mkdir()
    f.saveas(tmp_path / "floors" / "first.dxf")
    (tmp_path / "ground.dxf.yaml").write_text(
        "name: Clinic\n"
        "storeys:\n"
        "  - {id: ground, name: Ground floor, elevation: 0, file: ground.dxf, occupants: 20}\n"
        "  - {id: first, elevation: 3.5, file: floors/first.dxf}\n"
        "stairs:\n"
        "  - {id: stair, storeys: [ground, first], width: 1.2}\n",
        encoding="utf-8",
    )
    return tmp_path / "ground.dxf"


def _check(plan):
    assert [lv.id for lv in plan.levels] == ["ground", "first"]
    assert [(f.stair, f.lower, f.upper) for f in plan.flights] == [("stair", "ground", "first")]
    assert plan.flights[0].width == pytest.approx(1.2) and plan.flights[0].length == pytest.approx(6.51, abs=0.01)
    ground, first = plan.building.storeys
    assert ground.name == "Ground floor" and first.elevation == pytest.approx(3.5)
    for s in (ground, first):
        assert s.plan.outline.area == pytest.approx(288.0, rel=0.01)
        assert len(s.plan.doors) == 1 and s.plan.doors[0].width == pytest.approx(1.2, abs=0.02)
    assert sorted((e.role, round(e.width, 2)) for e in ground.plan.exits) == [("exit", 1.0), ("main_entrance", 2.0)]
    assert sorted(e.id for e in ground.plan.exits) == ["ground-exit-1", "ground-exit-2"]  # unique in the building
    assert first.plan.exits == ()
    assert [s.plan.occupant_count for s in (ground, first)] == [20, 30]
    assert plan.occupant_count == 50
    st = plan.building.stairs[0]
    assert st.footprint.area == pytest.approx(50.0, rel=1e-6)
    assert plan.name == "Clinic" and first.plan.name == "Clinic: first"


def test_storeys_by_layer_prefix(tmp_path):
    _check(load_plan(_by_prefix(tmp_path)))


def test_a_file_per_storey_each_in_its_own_units(tmp_path):
    plan = load_plan(_by_file(tmp_path))
    _check(plan)
    assert "units mm ($INSUNITS 4)" in plan.building.storeys[1].plan.provenance


def test_people_upstairs_leave_by_the_stair(tmp_path):
    """A greedy shooter on the ground floor, 60 s incidents: in runs where upstairs people hear a
    shot through the slab they come down the stair and leave by the enclosure's exit (in the
    others they wait for the alarm, 60 s after the first harm: past the cap)."""
    from asi_design.shooters import get_shooter
    from asi_design.sim import run_episodes
    from asi_design.sim.config import SimConfig
    from asi_design.world.build import build_world

    plan = load_plan(_by_prefix(tmp_path))
    grid, nav = build_world(plan)
    assert (grid.link >= 0).any() and grid.sealed.sum() == 0
    cfg = SimConfig(time_cap=60.0)
    recs = run_episodes((grid, nav), get_shooter("greedy"), n_runs=4, seed=1, config=cfg)
    assert len(recs) == 4
    for r in recs:
        assert [sum(v.values()) for v in r.storey_outcomes.values()] == [20, 30]
    assert sum(r.storey_outcomes["first"]["evacuated"] for r in recs) >= 10  # 40 with seed 1
    assert max(r.evacuated for r in recs) > 20  # more than the ground floor holds


def test_convert_writes_format_2_that_reads_back_the_same(tmp_path, run_cli):
    path = _by_prefix(tmp_path)
    res = run_cli("convert", path, tmp_path / "clinic.yaml")
    assert res.code == 0, res.err
    assert "asi_layout: 2" in (tmp_path / "clinic.yaml").read_text(encoding="utf-8")
    a, b = load_plan(path), load_plan(tmp_path / "clinic.yaml")
    assert [lv.id for lv in b.levels] == [lv.id for lv in a.levels]
    assert [(f.id, round(f.length, 6)) for f in b.flights] == [(f.id, round(f.length, 6)) for f in a.flights]
    for x, y in zip(a.building.storeys, b.building.storeys, strict=True):
        assert (x.id, x.name, x.elevation, x.plan.occupant_count) == (y.id, y.name, y.elevation, y.plan.occupant_count)
        assert x.plan.outline.symmetric_difference(y.plan.outline).area < 1e-6
        assert [(e.id, e.role, e.width) for e in x.plan.exits] == [(e.id, e.role, e.width) for e in y.plan.exits]
        assert len(x.plan.doors) == len(y.plan.doors)
    assert a.walkable.symmetric_difference(b.walkable).area < 0.01
    res = run_cli("convert", path, tmp_path / "back.dxf")
    assert res.code == 2 and "several storeys" in res.err and not (tmp_path / "back.dxf").exists()


_STOREYS = "storeys:\n  - {id: ground, elevation: 0, prefix: L0-}\n  - {id: first, elevation: 3.5, prefix: %s}\n"


@pytest.mark.parametrize(
    ("sidecar", "where", "words"),
    [
        (_STOREYS % "L2-", "storeys[1].prefix", "prefix 'L2-' matches no layer"),
        (
            _STOREYS % "L1-" + "stairs:\n  - {id: stair, storeys: [ground, frist], width: 1.2}\n",
            "stairs[0].storeys[1]",
            "no storey 'frist' (did you mean 'first'?)",
        ),
        (
            _STOREYS % "L1-" + "stairs:\n  - {id: lift, storeys: [ground, first], width: 1.2}\n",
            "layer L0-A-FLOR-STRS, LWPOLYLINE #",
            "stair footprint named 'stair' has no entry",
        ),
        (
            _STOREYS % "L1-"
            + "stairs:\n  - {id: stair, storeys: [ground, first], width: 1.2}\n"
            + "  - {id: west, storeys: [ground, first], width: 1.2}\n",
            "stairs[1]",
            "stair 'west' has no footprint",
        ),
    ],
)
def test_bad_buildings_are_one_line(tmp_path, run_cli, sidecar, where, words):
    path = _by_prefix(tmp_path, sidecar)
    with pytest.raises(PlanError):
        load_plan(path)
    res = run_cli("convert", path, tmp_path / "out.yaml")
    assert res.code == 2
    line = res.err.strip()
    assert len(line.splitlines()) == 1, res.err
    assert where in line and words in line, line
    assert str(tmp_path) in line
    assert not (tmp_path / "out.yaml").exists()


def test_unnamed_footprints_are_matched_by_where_they_lie(tmp_path):
    """Two stairs named on the ground floor only: upstairs each unnamed footprint is the stair whose
    ground-floor footprint it lies on; with no names at all, two footprints are one line asking for them."""
    doc = ezdxf.new("R2013", setup=False)
    doc.header["$INSUNITS"] = M
    _storey(doc, "L0-", ground=True)
    _storey(doc, "L1-", ground=False, stair_label=None)
    msp = doc.modelspace()
    west = [(8, 1), (12, 1), (12, 4), (8, 4)]
    for pre in ("L0-", "L1-"):
        msp.add_lwpolyline(west, close=True, dxfattribs={"layer": pre + "A-FLOR-STRS"})
    msp.add_text("west", dxfattribs={"layer": "L0-A-FLOR-STRS", "insert": (9, 2)})
    doc.saveas(tmp_path / "clinic.dxf")
    sidecar = (
        _STOREYS % "L1-" + "stairs:\n  - {id: west, storeys: [ground, first], width: 1.0}\n"
        "  - {id: stair, storeys: [ground, first], width: 1.2}\n"
    )
    (tmp_path / "clinic.dxf.yaml").write_text(sidecar, encoding="utf-8")
    plan = load_plan(tmp_path / "clinic.dxf")
    assert [(st.id, round(st.footprint.area, 6)) for st in plan.building.stairs] == [("west", 12.0), ("stair", 50.0)]
    assert sorted(f.stair for f in plan.flights) == ["stair", "west"]
    for e in list(msp.query("TEXT")):
        msp.delete_entity(e)
    doc.saveas(tmp_path / "clinic.dxf")
    with pytest.raises(
        PlanError, match=r"LWPOLYLINE #.*put a TEXT with the stair's id inside it; it could be west, stair"
    ):
        load_plan(tmp_path / "clinic.dxf")
