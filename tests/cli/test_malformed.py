"""Malformed plans through the real CLI: one stderr line naming file and key path, exit 2, no output.

Every case runs through both ``validate`` and ``convert X out.usda``. The convert runs fail while
reading, so they do not depend on the USD writer.
"""

from __future__ import annotations

import random

import pytest

from tests.conftest import SMALL_PLAN_YAML

BASE = SMALL_PLAN_YAML


def _sub(old: str, new: str) -> bytes:
    assert old in BASE, old
    return BASE.replace(old, new, 1).encode()


def _billion_laughs() -> bytes:
    lines = ['lol0: &l0 "lol"']
    for i in range(1, 10):
        lines.append(f"lol{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]")
    return (BASE + "\n".join(lines) + "\n").encode()


def _garbage() -> bytes:
    rng = random.Random(7)
    return bytes(rng.randrange(256) for _ in range(4096)) + b"\x00\x01\x02"


# (case id, file bytes, key path expected in the message or None, message fragment)
CASES = [
    (
        "syntax-error",
        b"asi_layout: 1\nfootprint: {outline: [[0, 0], [20, 0]\nexits: []\n",
        None,
        "YAML syntax error at line",
    ),
    ("empty-file", b"", None, "empty file"),
    ("only-comments", b"# nothing here\n", None, "empty file"),
    ("not-a-mapping", b"- [0, 0]\n- [20, 0]\n", None, "expected a mapping at the top level"),
    ("missing-version", _sub("asi_layout: 1\n", ""), "asi_layout", "missing required key"),
    (
        "missing-outline",
        _sub("  outline: [[0, 0], [20, 0], [20, 10], [0, 10]]", "  holes: []"),
        "footprint.outline",
        "missing required key",
    ),
    ("missing-exits", BASE.split("exits:")[0].encode() + b"occupants: {count: 10}\n", "exits", "missing required key"),
    ("no-main-entrance", _sub("role: main_entrance, ", ""), "exits", "no exit has role: main_entrance"),
    ("point-is-a-string", _sub("at: [15, 0]", "at: south wall"), "exits[1].at", "expected a point [x, y]"),
    ("width-is-a-string", _sub("width: 2.0", "width: wide"), "exits[0].width", "expected a positive width"),
    ("footprint-is-a-list", _sub("footprint:\n  outline:", "footprint:\n  -"), "footprint", "expected a mapping"),
    (
        "wall-point-malformed",
        _sub("  - [[10, 0], [10, 10]]", "  - {path: [[10, 0], [10]]}"),
        "walls[0].path[1]",
        "expected a point [x, y]",
    ),
    (
        "nan-coordinate",
        _sub("[20, 0], [20, 10]", "[.nan, 0], [20, 10]"),
        "footprint.outline[1][0]",
        "numbers must be finite",
    ),
    (
        "inf-width",
        _sub("{at: [10, 5], width: 1.0}", "{at: [10, 5], width: .inf}"),
        "doors[0].width",
        "numbers must be finite",
    ),
    (
        "self-intersecting-outline",
        _sub("[[0, 0], [20, 0], [20, 10], [0, 10]]", "[[0, 0], [20, 10], [20, 0], [0, 10]]"),
        "footprint.outline",
        "outline crosses itself near (10, 5)",
    ),
    (
        "degenerate-outline",
        _sub("[[0, 0], [20, 0], [20, 10], [0, 10]]", "[[0, 0], [20, 0], [0, 0]]"),
        "footprint.outline",
        "needs at least 3 distinct corners, got 2",
    ),
    (
        "collinear-outline",
        _sub("[[0, 0], [20, 0], [20, 10], [0, 10]]", "[[0, 0], [10, 0], [20, 0]]"),
        "footprint.outline",
        "encloses no area",
    ),
    (
        "absurd-size",
        _sub("[[0, 0], [20, 0], [20, 10], [0, 10]]", "[[0, 0], [5000, 0], [5000, 10], [0, 10]]"),
        "footprint.outline",
        "outline spans 5,000 m",
    ),
    ("exit-off-outline", _sub("at: [15, 0]", "at: [15, 3]"), "exits[1].at", "3 m from the exterior wall"),
    ("duplicate-ids", _sub("id: hide-1", "id: exit-1"), "hiding_places[0].id", "duplicate id 'exit-1'"),
    (
        "negative-width",
        _sub("at: [15, 0], width: 1.0", "at: [15, 0], width: -1.0"),
        "exits[1].width",
        "expected a positive width, got -1.0",
    ),
    (
        "zero-thickness",
        _sub("{exterior: 0.3,", "{exterior: 0,"),
        "wall_thickness.exterior",
        "expected a positive thickness",
    ),
    ("too-many-occupants", _sub("count: 10}", "count: 10000000}"), "occupants.count", "between 0 and 100,000"),
    ("negative-occupants", _sub("count: 10}", "count: -5}"), "occupants.count", "between 0 and 100,000"),
    ("fractional-occupants", _sub("count: 10}", "count: 12.5}"), "occupants.count", "expected a whole number"),
    ("unknown-units", _sub("units: m", "units: furlong"), "units", "unknown units 'furlong'"),
    (
        "future-version",
        _sub("asi_layout: 1", "asi_layout: 3"),
        "asi_layout",
        "format version 3 is newer than this asi-design supports (2)",
    ),
    ("version-is-a-string", _sub("asi_layout: 1", "asi_layout: one"), "asi_layout", "expected format version 1"),
    (
        "unknown-role",
        _sub("role: main_entrance", "role: main_entrence"),
        "exits[0].role",
        "did you mean 'main_entrance'?",
    ),
    ("spawn-outside", _sub("center: [3, 5]", "center: [30, 5]"), "shooter_spawn.center", "outside the floor"),
    (
        "hiding-outside",
        _sub("[[12, 6], [16, 6], [16, 9], [12, 9]]", "[[22, 6], [26, 6], [26, 9], [22, 9]]"),
        "hiding_places[0].area",
        "outside the building",
    ),
    (
        "duplicate-key",
        BASE.encode() + b"occupants: {count: 20}\n",
        "occupants",
        "duplicate key 'occupants' at line 18 (first at line 17)",
    ),
    ("alias-bomb", _billion_laughs(), None, "refusing a possible alias bomb"),
    (
        "python-object-tag",
        _sub("name: Small box", "name: !!python/object/apply:os.system [echo pwned]"),
        "name",
        "refusing YAML tag !!python/object/apply:os.system",
    ),
    ("python-name-tag", b"!!python/name:os.system\n", None, "refusing YAML tag !!python/name:os.system"),
    ("custom-tag", _sub("count: 10}", "count: !people 10}"), "occupants.count", "refusing YAML tag !people"),
    ("binary-garbage", _garbage(), None, "binary file"),
    ("latin1-text", _sub("name: Small box", "name: Caf\xe9").decode().encode("latin-1"), None, "not UTF-8 text"),
    ("impossible-date", _sub("name: Small box", "name: 2021-02-30"), None, "invalid YAML value: day is out of range"),
    ("name-is-a-date", _sub("name: Small box", "name: 2021-02-03"), "name", "expected a string, got a date"),
    ("deep-nesting", b"asi_layout: 1\nname: " + b"[" * 5000 + b"]" * 5000 + b"\n", None, "nested too deeply"),
]


@pytest.fixture(params=CASES, ids=[c[0] for c in CASES])
def bad_plan(request, tmp_path):
    name, data, where, fragment = request.param
    path = tmp_path / f"{name}.yaml"
    path.write_bytes(data)
    return path, where, fragment


def _assert_one_clean_line(r, path, where, fragment):
    assert r.code == 2, (r.code, r.err)
    assert "Traceback" not in r.err and "Traceback" not in r.out
    assert len(r.err_lines) == 1, r.err
    line = r.err_lines[0]
    assert line.startswith(f"asi-design: error: {path}: "), line
    if where is not None:
        assert line.startswith(f"asi-design: error: {path}: {where}: "), line
    assert fragment in line, line


def test_validate_rejects(run_cli, bad_plan):
    path, where, fragment = bad_plan
    before = sorted(path.parent.iterdir())
    r = run_cli("validate", path)
    _assert_one_clean_line(r, path, where, fragment)
    assert sorted(path.parent.iterdir()) == before


def test_convert_rejects_and_writes_nothing(run_cli, bad_plan):
    path, where, fragment = bad_plan
    out = path.parent / "out.usda"
    r = run_cli("convert", path, out)
    _assert_one_clean_line(r, path, where, fragment)
    assert not out.exists()
    assert sorted(p.name for p in path.parent.iterdir()) == [path.name]  # no temporaries either


def test_debug_shows_the_traceback(run_cli, tmp_path):
    path = tmp_path / "v2.yaml"
    path.write_bytes(_sub("asi_layout: 1", "asi_layout: 3"))
    r = run_cli("--debug", "validate", path)
    assert r.code == 2
    assert "Traceback (most recent call last)" in r.err and "PlanFormatError" in r.err
    assert (
        r.err_lines[-1] == f"asi-design: error: {path}: asi_layout: format version 3 is newer than this "
        "asi-design supports (2)"
    )


def test_missing_file_and_directory(run_cli, tmp_path):
    r = run_cli("validate", tmp_path / "nope.yaml")
    assert r.code == 2 and r.err_lines == [f"asi-design: error: {tmp_path / 'nope.yaml'}: file not found"]
    r = run_cli("convert", tmp_path, tmp_path / "x.yaml")
    assert r.code == 2 and len(r.err_lines) == 1 and not (tmp_path / "x.yaml").exists()


# ---------------------------------------------------------------------- convert on good input
def test_convert_cm_yaml_to_metre_yaml(run_cli, tmp_path, small_plan):
    src = tmp_path / "cm.yaml"
    src.write_text(
        BASE.replace("units: m", "units: cm")
        .replace("[[0, 0], [20, 0], [20, 10], [0, 10]]", "[[0, 0], [2000, 0], [2000, 1000], [0, 1000]]")
        .replace("[[10, 0], [10, 10]]", "[[1000, 0], [1000, 1000]]")
        .replace("at: [10, 5], width: 1.0", "at: [1000, 500], width: 100")
        .replace("at: [0, 5], width: 2.0", "at: [0, 500], width: 200")
        .replace("at: [15, 0], width: 1.0", "at: [1500, 0], width: 100")
        .replace("[[12, 6], [16, 6], [16, 9], [12, 9]]", "[[1200, 600], [1600, 600], [1600, 900], [1200, 900]]")
        .replace("{center: [3, 5], size: [4, 4]}", "{center: [300, 500], size: [400, 400]}")
        .replace("{exterior: 0.3, interior: 0.15}", "{exterior: 30, interior: 15}")
    )
    dst = tmp_path / "m.yml"
    r = run_cli("convert", src, dst)
    assert r.code == 0, r.err
    assert f"wrote {dst}" in r.out
    from asi_design.io.registry import load_plan

    assert load_plan(dst) == small_plan and "units: m" in dst.read_text()


def test_convert_refuses_to_overwrite_its_input(run_cli, small_yaml):
    before = small_yaml.read_bytes()
    r = run_cli("convert", small_yaml, small_yaml.parent / "." / small_yaml.name)
    assert r.code == 2 and len(r.err_lines) == 1 and "refusing to overwrite" in r.err_lines[0]
    assert small_yaml.read_bytes() == before


def test_convert_to_an_unknown_format(run_cli, small_yaml):
    out = small_yaml.with_suffix(".dwg")
    r = run_cli("convert", small_yaml, out)
    assert r.code == 2 and len(r.err_lines) == 1 and "unknown plan format '.dwg'" in r.err_lines[0]
    assert "save the drawing as DXF" in r.err_lines[0]  # the closed CAD format: what to do instead
    assert not out.exists()


def test_convert_to_usd_and_back(run_cli, small_yaml, small_plan):
    usda = small_yaml.with_suffix(".usda")
    r = run_cli("convert", small_yaml, usda)
    assert r.code == 0, r.err
    back = small_yaml.parent / "back.yaml"
    r = run_cli("convert", usda, back)
    assert r.code == 0, r.err
    from asi_design.io.registry import load_plan

    plan = load_plan(back)
    # Exact geometric identity of the USD round trip is the USD reader's contract; convert must
    # carry the plan's substance through both formats.
    assert plan.area == pytest.approx(small_plan.area)
    assert [(e.id, e.role, e.at, e.width) for e in plan.exits] == [
        (e.id, e.role, e.at, e.width) for e in small_plan.exits
    ]
    assert [(h.id, h.capacity, round(h.area.area, 6)) for h in plan.hiding_places] == [("hide-1", 5, 12.0)]
    assert plan.occupant_count == 10 and plan.shooter_spawn == small_plan.shooter_spawn
    assert sorted(p.name for p in small_yaml.parent.iterdir()) == ["back.yaml", "small.usda", "small.yaml"]
