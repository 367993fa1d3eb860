"""Batch files through the typed input layer: sweeps, ids and where a mistake is reported.

``tests/runs/test_execute.py`` runs batch files through the CLI and the simulator; these read
the file only (the plans it names need not exist).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from asi_design.io.batch_file import BatchFileError, read_batch_file

HEAD = "asi_batch: 1\nbase: plan.yaml\n"


def _read(tmp_path: Path, text: str):
    p = tmp_path / "study.yaml"
    p.write_text(HEAD + text, encoding="utf-8")
    return read_batch_file(p)


def _error(tmp_path: Path, text: str) -> str:
    with pytest.raises(BatchFileError) as ei:
        _read(tmp_path, text)
    return f"{ei.value.where}: {ei.value.message}"


def test_blocked_takes_a_list_one_id_or_ids_separated_by_commas(tmp_path):
    bf = _read(
        tmp_path, "variants:\n  - {blocked: [exit-1, 5]}\n  - {blocked: 'exit-1, exit-2'}\n  - {blocked: 7}\n  -\n"
    )
    assert [v.blocked for v in bf.variants] == [("exit-1", "5"), ("exit-1", "exit-2"), ("7",), ()]
    assert [v.name for v in bf.variants] == ["variant-1", "variant-2", "variant-3", "variant-4"]
    assert bf.variants[0].plan == tmp_path / "plan.yaml" and bf.cell == 0.25 and (bf.runs, bf.seed) == (100, 0)


def test_sweeps_expand_and_merge_sim_settings(tmp_path):
    bf = _read(
        tmp_path,
        "sim: {occupant_speed: 1.2}\nvariants:\n  - name: w\n    sim: {dt: 0.1}\n"
        "    elements: [{kind: ' wing_wall ', at: [1, 2], length: 1}]\n"
        "    sweep: {'elements[0].length': [0.5, 2], sim.dt: [0.05]}\n",
    )
    assert [v.name for v in bf.variants] == ["w (length=0.5, dt=0.05)", "w (length=2, dt=0.05)"]
    assert bf.variants[1].elements == ({"kind": "wing_wall", "at": [1, 2], "length": 2},)
    assert bf.variants[1].sim == {"occupant_speed": 1.2, "dt": 0.05}


@pytest.mark.parametrize(
    "text,line",
    [
        (
            "variants:\n  - {blokced: [exit-1]}\n",
            "variants[0].blokced: unknown key 'blokced' (did you mean 'blocked'?)",
        ),
        ("runz: 3\nvariants: [{}]\n", "runz: unknown key 'runz' (did you mean 'runs'?)"),
        (
            "variants:\n  - {name: a, sweep: {preset: [paper, 5]}}\n",
            "variants[0].sweep.preset[1]: expected a string, got a number (5)",
        ),
        (
            "variants:\n  - {name: a, sweep: {blocked: [[exit-1], [1.5]]}}\n",
            "variants[0].sweep.blocked[1][0]: expected an id (a string or a whole number), got a number (1.5)",
        ),
        (
            "variants:\n  - {elements: [{kind: wing_wall, length: 1}], sweep: {'elements[0].length': [1, .nan]}}\n",
            "variants[0].sweep.elements[0].length[1]: expected a number, got nan (numbers must be finite)",
        ),
        (
            "variants:\n  - {sweep: {runs: [1, 2]}}\n",
            "variants[0].sweep.runs: expected a key path into the variant such as elements[0].length or sim.occupant_speed "
            "(first part one of: plan, blocked, elements, preset, sim, shooter)",
        ),
        ("variants:\n  - {sweep: {}}\n", "variants[0].sweep: expected at least one key path with a list of values"),
        (
            "variants:\n  - {elements: [{length: 1}]}\n",
            "variants[0].elements[0].kind: missing required key (the element type, e.g. wing_wall)",
        ),
        ("sim: {dt: .nan}\nvariants: [{}]\n", "sim.dt: expected a number, got nan (numbers must be finite)"),
        ("cell: 5\nvariants: [{}]\n", "cell: expected a cell size in metres within 0.05..2, got 5"),
        ("seed: -1\nvariants: [{}]\n", "seed: expected a whole number in 0..9223372036854775807, got -1"),
        ("runs: 2.5\nvariants: [{}]\n", "runs: expected a whole number in 1..1000000, got a number (2.5)"),
        ("variants: []\n", "variants: expected a non-empty list of variants, got a list of 0"),
        ("variants: [{name: a}, {name: a}]\n", "variants[1].name: duplicate variant name 'a' (first at variants[0])"),
        ("preset: 3\nvariants: [{}]\n", "preset: expected a string, got a number (3)"),
    ],
    ids=[
        "unknown-variant-key",
        "unknown-top-key",
        "swept-value-type",
        "swept-id",
        "swept-nan",
        "sweep-key",
        "empty-sweep",
        "element-kind",
        "top-sim-nan",
        "cell",
        "seed",
        "runs",
        "no-variants",
        "duplicate",
        "preset-number",
    ],
)
def test_each_mistake_names_its_key_path(tmp_path, text, line):
    assert _error(tmp_path, text) == line


def test_no_plan_anywhere_and_not_a_mapping(tmp_path):
    p = tmp_path / "study.yaml"
    p.write_text("asi_batch: 1\nvariants: [{}]\n", encoding="utf-8")
    with pytest.raises(BatchFileError, match=r"variants\[0\]\.plan: no plan: give the file a base: PLAN"):
        read_batch_file(p)
    p.write_text("- asi_batch: 1\n", encoding="utf-8")
    with pytest.raises(BatchFileError, match=r"study\.yaml: expected a mapping, got a list of 1$"):
        read_batch_file(p)
