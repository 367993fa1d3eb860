"""YAML format 1: reading, unit conversion, writing, round trips and the safety limits."""

from __future__ import annotations

import math

import pytest
from shapely.geometry import MultiPolygon, Polygon

from asi_design.core.errors import GeometryError, PlanFormatError
from asi_design.io import _yaml_safe
from asi_design.io.registry import load_plan, save_plan
from asi_design.io.yaml_plan import LOADER, parse_plan, read_yaml, write_yaml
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
from tests.conftest import SMALL_PLAN_YAML, build_small_plan


def _rounded(v, nd=9):
    if isinstance(v, float):
        return round(v, nd)
    if isinstance(v, dict):
        return {k: _rounded(x, nd) for k, x in v.items()}
    if isinstance(v, list):
        return [_rounded(x, nd) for x in v]
    return v


def _full_plan() -> FloorPlan:
    """A plan that uses every key of format 1 (and the polygon-wall extension)."""
    courtyard = [(25, 15), (35, 15), (35, 25), (25, 25)]
    return FloorPlan(
        name="Every key",
        outline=Polygon([(0, 0), (60, 0), (60, 40), (0, 40)], [courtyard]),
        exterior_thickness=0.35,
        interior_thickness=0.12,
        walls=(
            Wall(path=((20, 0), (20, 40))),
            Wall(path=((0, 30), (20, 30), (20, 35)), thickness=0.2),
            Wall(area=Polygon([(40, 5), (50, 5), (50, 6), (40, 6)])),
            Wall(area=Polygon([(42, 30), (52, 30), (52, 36), (42, 36)], [[(43, 31), (51, 31), (51, 35), (43, 35)]])),
        ),
        doors=(Door(at=(20, 10), width=1.0), Door(at=(10, 30), width=0.9, id="door-b")),
        exits=(
            Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 20), width=2.0),
            Exit(id="exit-1", at=(30, 0), width=1.0, meta={"ifc": {"GlobalId": "2O2Fr$t4X7Zf8NOew3FLOH"}, "n": 3}),
            Exit(id="exit-2", at=(60, 10.5), width=1.2),
        ),
        hiding_places=(
            HidingPlace(id="hide-1", area=Polygon([(5, 33), (15, 33), (15, 38), (5, 38)]), capacity=25),
            HidingPlace(id="hide-2", area=Polygon([(44, 10), (48, 10), (48, 14), (44, 14)]), protected=True),
        ),
        obstacles=(
            Obstacle(area=Polygon([(10, 10), (12, 10), (12, 11), (10, 11)]), blocks_sight=False),
            Obstacle(
                area=MultiPolygon(
                    [
                        Polygon([(50, 20), (51, 20), (51, 21), (50, 21)]),
                        Polygon([(53, 20), (54, 20), (54, 21), (53, 21)]),
                    ]
                ),
                blocks_occupants=False,
                blocks_shooter=True,
                blocks_sight=True,
                kind="locked_door",
                active_after=30.0,
            ),
        ),
        shooter_spawn=Spawn(center=(3, 20), size=(4, 3)),
        occupant_count=100,
        elements=(
            ElementSpec(
                kind="wing_wall", params={"at": [30, 20], "length": 2.0, "angle": 90, "style": {"glazed": True}}
            ),
        ),
    )


def test_reads_the_hand_written_small_plan(small_yaml):
    plan = read_yaml(small_yaml)
    assert plan == build_small_plan()
    assert plan.source == str(small_yaml)
    assert plan.area == pytest.approx(200.0)
    assert plan.entrance.id == "entrance" and plan.exit_ids == ("exit-1",)
    assert plan.walls[0].path == ((10.0, 0.0), (10.0, 10.0)) and plan.walls[0].thickness is None
    assert plan.hiding_places[0].area.area == pytest.approx(12.0)
    assert plan.provenance == ()


def test_load_plan_dispatches_yaml_and_yml(tmp_path):
    for suffix in (".yaml", ".yml", ".YAML"):
        p = tmp_path / f"plan{suffix}"
        p.write_text(SMALL_PLAN_YAML)
        assert load_plan(p) == build_small_plan()
    assert LOADER.suffixes == (".yaml", ".yml") and LOADER.options == ()


def test_every_key_round_trips(tmp_path):
    plan = _full_plan()
    out = write_yaml(plan, tmp_path / "full.yaml")
    back = read_yaml(out)
    assert back == plan
    assert _rounded(back.to_dict()) == _rounded(plan.to_dict())
    assert back.fingerprint() == plan.fingerprint()
    assert back.hiding_places[1].protected is True and back.hiding_places[1].capacity is None
    assert back.obstacles[1].active_after == 30.0 and back.obstacles[1].kind == "locked_door"
    assert isinstance(back.obstacles[1].area, MultiPolygon) and back.obstacles[1].area.area == pytest.approx(2.0)
    assert back.exits[1].meta["ifc"]["GlobalId"] == "2O2Fr$t4X7Zf8NOew3FLOH"
    assert back.walls[3].area.area == pytest.approx(60 - 32)
    assert back.outline.area == pytest.approx(2400 - 100)
    assert dict(back.elements[0].params) == {"at": [30, 20], "length": 2.0, "angle": 90, "style": {"glazed": True}}
    # Writing the read-back plan gives the same bytes: the writer is deterministic.
    again = write_yaml(back, tmp_path / "again.yaml")
    assert again.read_text().splitlines()[1:] == out.read_text().splitlines()[1:]


def test_save_plan_uses_the_yaml_writer_and_leaves_no_temporaries(tmp_path):
    save_plan(build_small_plan(), tmp_path / "s.yml")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yml"]
    assert read_yaml(tmp_path / "s.yml") == build_small_plan()


def _scaled_yaml(factor: float, unit: str) -> str:
    """SMALL_PLAN_YAML with every length multiplied by ``factor`` and ``units: unit``."""
    import re

    text = SMALL_PLAN_YAML.replace("units: m", f"units: {unit}")

    def scale(m):
        return repr(round(float(m.group(0)) * factor, 9))

    head, _, rest = text.partition("footprint:")
    body, _, tail = rest.partition("occupants:")
    return head + "footprint:" + re.sub(r"(?<![\w.-])(?<!capacity: )\d+(\.\d+)?", scale, body) + "occupants:" + tail


@pytest.mark.parametrize("unit,factor", [("cm", 100.0), ("mm", 1000.0)])
def test_metric_units_convert_to_the_metre_plan(tmp_path, unit, factor):
    p = tmp_path / f"{unit}.yaml"
    p.write_text(_scaled_yaml(factor, unit))
    plan = read_yaml(p)
    assert plan == build_small_plan()  # exact: 15 cm is read as exactly 0.15 m
    assert plan.exterior_thickness == 0.3 and plan.interior_thickness == 0.15
    assert plan.shooter_spawn.size == (4.0, 4.0)


def test_feet_convert_to_metres(tmp_path):
    p = tmp_path / "ft.yaml"
    p.write_text(_scaled_yaml(1 / 0.3048, "ft"))
    plan = read_yaml(p)
    assert _rounded(plan.to_dict(), 6) == _rounded(build_small_plan().to_dict(), 6)
    assert plan.area == pytest.approx(200.0, rel=1e-9)


def test_writer_writes_metres_and_a_cm_file_converts_losslessly(tmp_path):
    p = tmp_path / "cm.yaml"
    p.write_text(_scaled_yaml(100.0, "cm"))
    out = write_yaml(read_yaml(p), tmp_path / "m.yaml")
    text = out.read_text()
    assert "units: m" in text and "[2000" not in text and "[20.0, 10.0]" in text
    assert read_yaml(out) == build_small_plan()


def test_defaults_when_optional_keys_are_absent(tmp_path):
    p = tmp_path / "minimal.yaml"
    p.write_text(
        "asi_layout: 1\nfootprint: {outline: [[0,0],[8,0],[8,6],[0,6],[0,0]]}\n"
        "exits: [{id: door, role: main_entrance, at: [4, 0], width: 1.5}]\n"
    )
    plan = read_yaml(p)
    assert plan.name == "minimal"
    assert plan.exterior_thickness == 0.3 and plan.interior_thickness == 0.15
    # No spawn in the file: the default 4 x 4 m square against the inner face of the wall at the entrance.
    assert plan.occupant_count == 100 and plan.shooter_spawn.center == (4.0, 2.35)
    assert plan.shooter_spawn.size == (4.0, 4.0)
    assert plan.provenance == (
        "shooter_spawn: not in the file; 4 x 4 m just inside the main entrance 'door', centre (4, 2.35)",
    )
    assert len(plan.outline.exterior.coords) == 5  # the repeated closing corner was dropped
    assert plan.walls == plan.doors == plan.hiding_places == plan.obstacles == plan.elements == ()


def test_wall_forms_and_scalar_thickness(tmp_path):
    text = SMALL_PLAN_YAML.replace("wall_thickness: {exterior: 0.3, interior: 0.15}", "wall_thickness: 0.25").replace(
        "  - [[10, 0], [10, 10]]\n",
        "  - [[10, 0], [10, 10]]\n  - {path: [[10, 3], [14, 3]], thickness: 0.1}\n"
        "  - {area: [[17, 1], [18, 1], [18, 2], [17, 2]]}\n",
    )
    p = tmp_path / "walls.yaml"
    p.write_text(text)
    plan = read_yaml(p)
    assert plan.exterior_thickness == plan.interior_thickness == 0.25
    assert [w.thickness for w in plan.walls] == [None, 0.1, None]
    assert plan.walls[1].geometry(0.25).area == pytest.approx(0.4)
    assert plan.walls[2].area.area == pytest.approx(1.0)


def test_unknown_keys_are_errors_with_a_did_you_mean(tmp_path):
    """An unknown key used to be a warning (and the plan read on without it); a misspelt ``widht``
    silently ignored changes a study, so it is an error, as in batch files and sidecars."""
    p = tmp_path / "extra.yaml"
    p.write_text(
        SMALL_PLAN_YAML.replace(
            "{id: exit-1, at: [15, 0], width: 1.0}", "{id: exit-1, at: [15, 0], widht: 1, width: 1.0}"
        ),
        encoding="utf-8",
    )
    with pytest.raises(PlanFormatError) as ei:
        read_yaml(p)
    assert str(ei.value) == f"{p}: exits[1].widht: unknown key 'widht' (did you mean 'width'?)"
    p.write_text(SMALL_PLAN_YAML + "colour: red\n", encoding="utf-8")
    with pytest.raises(PlanFormatError) as ei:
        read_yaml(p)
    assert ei.value.where == "colour" and ei.value.message.startswith("unknown key 'colour' (known: asi_layout, doors,")


def test_parse_plan_on_data_names_the_key_path():
    with pytest.raises(PlanFormatError) as ei:
        parse_plan(
            {"asi_layout": 1, "footprint": {"outline": [[0, 0], [1, 0], [1, "x"]]}, "exits": []}, path="mem.yaml"
        )
    assert str(ei.value) == "mem.yaml: footprint.outline[2][1]: expected a coordinate, got a string ('x')"
    with pytest.raises(PlanFormatError, match=r"^walls\[0\]\.path\[1\]: expected a point \[x, y\]"):
        parse_plan(
            {
                "asi_layout": 1,
                "footprint": {"outline": [[0, 0], [9, 0], [9, 9]]},
                "walls": [{"path": [[1, 1], [2, 2, 2]]}],
                "exits": [],
            }
        )


def test_elements_need_metres(tmp_path):
    p = tmp_path / "cm.yaml"
    p.write_text(_scaled_yaml(100.0, "cm") + "elements:\n  - {kind: wing_wall, at: [1500, 500], length: 200}\n")
    with pytest.raises(PlanFormatError, match="elements: design element parameters are read as metres"):
        read_yaml(p)


def test_reader_runs_the_geometry_checks(tmp_path):
    p = tmp_path / "off.yaml"
    p.write_text(SMALL_PLAN_YAML.replace("at: [15, 0]", "at: [15, 4]"))
    with pytest.raises(GeometryError) as ei:
        read_yaml(p)
    assert ei.value.path == str(p) and ei.value.where == "exits[1].at"
    assert "4 m from the exterior wall" in ei.value.message


# ---------------------------------------------------------------------- safety limits
def test_alias_count_is_capped(tmp_path):
    refs = ", ".join(["*w"] * (_yaml_safe.MAX_ALIASES + 1))
    p = tmp_path / "aliases.yaml"
    p.write_text(SMALL_PLAN_YAML + f"x-width: &w 1.0\nx-list: [{refs}]\n")
    with pytest.raises(PlanFormatError, match=f"more than {_yaml_safe.MAX_ALIASES} YAML aliases"):
        read_yaml(p)


def test_a_few_aliases_are_fine(tmp_path):
    p = tmp_path / "anchors.yaml"
    p.write_text(
        SMALL_PLAN_YAML.replace("width: 1.0}", "width: &one 1.0}", 1).replace(
            "{id: exit-1, at: [15, 0], width: 1.0}", "{id: exit-1, at: [15, 0], width: *one}"
        )
    )
    assert read_yaml(p) == build_small_plan()


def test_expansion_is_capped_even_with_few_aliases(tmp_path):
    lines = ["a0: &a0 [" + ", ".join(["x"] * 50) + "]"]
    for i in range(1, 6):  # 5 levels x 10 aliases = 50 aliases, 50 * 10^5 values when expanded
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    p = tmp_path / "bomb.yaml"
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(PlanFormatError, match="expands to more than 1,000,000 values"):
        read_yaml(p)


def test_recursive_alias_and_duplicate_keys_are_refused(tmp_path):
    p = tmp_path / "rec.yaml"
    p.write_text(SMALL_PLAN_YAML + "loop: &l [*l]\n")
    with pytest.raises(PlanFormatError, match="recursive YAML structure"):
        read_yaml(p)
    p.write_text(SMALL_PLAN_YAML + "exits: []\n")
    with pytest.raises(PlanFormatError, match=r"exits: duplicate key 'exits' at line 18 \(first at line 11\)"):
        read_yaml(p)


def test_file_size_is_capped(tmp_path, monkeypatch):
    monkeypatch.setattr(_yaml_safe, "MAX_BYTES", 100)
    p = tmp_path / "big.yaml"
    p.write_text(SMALL_PLAN_YAML)
    with pytest.raises(PlanFormatError, match="larger than 0 MB are refused"):
        read_yaml(p)


def test_utf8_bom_and_utf16_are_read(tmp_path):
    p = tmp_path / "bom.yaml"
    p.write_bytes(b"\xef\xbb\xbf" + SMALL_PLAN_YAML.replace("Small box", "Bür").encode())
    assert read_yaml(p).name == "Bür"
    p.write_bytes(SMALL_PLAN_YAML.encode("utf-16"))
    assert read_yaml(p) == build_small_plan()


def test_writer_failure_leaves_nothing(tmp_path):
    bad = build_small_plan().replace(elements=(ElementSpec(kind="odd", params={"x": object()}),))
    with pytest.raises(PlanFormatError, match="cannot write this plan as YAML") as ei:
        write_yaml(bad, tmp_path / "bad.yaml")
    assert ei.value.path == str(tmp_path / "bad.yaml")
    assert list(tmp_path.iterdir()) == []


def test_written_numbers_are_exact(tmp_path):
    plan = build_small_plan().replace(
        exits=(
            Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 5), width=2.0),
            Exit(id="exit-1", at=(1 / 3 * 45, 0), width=math.pi / 3),
        )
    )
    back = read_yaml(write_yaml(plan, tmp_path / "x.yaml"))
    assert back.exits[1].at[0] == 15.0 and back.exits[1].width == math.pi / 3


def test_numpy_numbers_are_written_as_plain_numbers_and_nan_is_refused(tmp_path):
    import numpy as np

    plan = build_small_plan().replace(
        occupant_count=np.int64(10),
        elements=(ElementSpec(kind="wing_wall", params={"length": np.float64(2.5), "n": np.int32(3)}),),
    )
    back = read_yaml(write_yaml(plan, tmp_path / "np.yaml"))
    assert back.occupant_count == 10 and dict(back.elements[0].params) == {"length": 2.5, "n": 3}
    nan = build_small_plan().replace(exits=(build_small_plan().exits[0], Exit(id="e", at=(15, 0), width=math.nan)))
    with pytest.raises(PlanFormatError, match=r"nan.yaml: exits\[1\]\.width: cannot write the non-finite number nan"):
        write_yaml(nan, tmp_path / "nan.yaml")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["np.yaml"]


def test_a_batch_file_given_as_a_plan_says_so(tmp_path):
    p = tmp_path / "study.yaml"
    p.write_text("asi_batch: 1\nbase: plan.yaml\nvariants: [{}]\n", encoding="utf-8")
    with pytest.raises(
        PlanFormatError,
        match=r"asi_layout: missing required key .*; this is a batch file \(asi_batch\), "
        r"which asi-design batch runs$",
    ):
        read_yaml(p)
