"""``asi-design compare`` of a plan with and without wing walls: the printed statistics are
``asi_design.analysis`` applied to the stored runs (paired by default, the one-way ANOVA with
``--independent``), every printed figure is the stored one, and the variant file's elements take effect."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from scipy import stats as sps

from asi_design.analysis import stats as st
from asi_design.io.registry import load_plan, save_plan
from asi_design.runs.store import RunStore
from tests.elements.test_simulation import WING_WALLS, corridor_plan

LABELS = {"evacuation rate": "evacuation_rate", "harm rate": "harm_rate", "sight exposure (occupant-s)": "exposure_s"}
PAIRED_LINE = re.compile(
    r"^(evacuation rate|harm rate|sight exposure \(occupant-s\)): "
    r"(paired t\((\d+)\) = (\S+), p (?:=|<) (\S+); Wilcoxon p (?:=|<) (\S+))$"
)
ANOVA_LINE = re.compile(
    r"^(evacuation rate|harm rate|sight exposure \(occupant-s\)): (F\(1, (\d+)\) = [^;]+); "
    r"Tukey HSD: (\d) of 1 pairs differ$"
)


@pytest.fixture
def plan_pair(tmp_path):
    base = save_plan(corridor_plan(), tmp_path / "corridor.yaml")
    walls = save_plan(corridor_plan(WING_WALLS).replace(name="corridor with wing walls"), tmp_path / "walls.yaml")
    return base, walls


def _stored(out):
    store = RunStore(out / "runs.sqlite")
    try:
        vals = {}
        for name in ("corridor", "walls"):
            rows = store.runs(name, records=False)
            vals[name] = {
                m: np.array([r["metrics"][m] * (100.0 if m.endswith("_rate") else 1.0) for r in rows])
                for m in LABELS.values()
            }
            vals[name]["seed"] = [r["seed"] for r in rows]
        return vals
    finally:
        store.close()


def test_compare_prints_paired_tests_and_table_consistent_with_scipy(run_cli, plan_pair, tmp_path):
    base, walls = plan_pair
    assert len(load_plan(walls).elements) == len(WING_WALLS)  # the variant file carries its elements
    out = tmp_path / "rep"
    res = run_cli("compare", base, walls, "--runs", 10, "--shooter", "greedy", "--seed", 3, "--out", out, "--quiet")
    assert res.code == 0, res.err
    vals = _stored(out)
    assert vals["corridor"]["seed"] == vals["walls"]["seed"]  # paired: run i of both has the same key
    assert len(set(vals["corridor"]["seed"])) == 10  # and every run its own
    lines = res.out.splitlines()
    tests = {m.group(1): m for m in map(PAIRED_LINE.match, lines) if m}
    assert set(tests) == set(LABELS), res.out
    data = json.loads((out / "results.json").read_text())
    for label, metric in LABELS.items():
        a, b = vals["corridor"][metric], vals["walls"][metric]
        ref = sps.ttest_rel(b, a)
        assert int(tests[label].group(3)) == 9
        assert float(tests[label].group(4)) == pytest.approx(ref.statistic, abs=5e-4)
        assert data["comparison"][metric]["text"] == tests[label].group(2)  # printed = stored
        ci = ref.confidence_interval(0.95)
        row = data["comparison"][metric]["vs_baseline"][0]
        assert row["mean_diff"] == pytest.approx(b.mean() - a.mean())
        assert row["ci95"] == pytest.approx([ci.low, ci.high])
        assert row["p"] == pytest.approx(ref.pvalue)
    # the sentence on top and the note of paired against unpaired widths
    assert any(ln.startswith("walls against corridor: ") and "paired p" in ln for ln in lines)
    assert any(ln.startswith("95 % CI width of the difference in sight exposure") for ln in lines)
    # the table: one row per plan with mean ± SD as stats.describe gives them
    rows = {ln.split()[0]: ln for ln in lines if ln.split() and ln.split()[0] in ("corridor", "walls")}
    for name in ("corridor", "walls"):
        d = st.describe(vals[name]["harm_rate"])
        assert f"{d.mean:.2f} ± {d.sd:.2f}" in rows[name]
    # results.json records the variant's wing walls
    kinds = {v["name"]: [e["kind"] for e in v["elements"]] for v in data["config"]["variants"]}
    assert kinds == {"corridor": [], "walls": ["wing_wall"] * len(WING_WALLS)}
    assert data["design"] == "paired" and data["config"]["paired"] is True


def test_independent_compare_prints_the_anova_with_d_from_the_unrounded_eta(run_cli, plan_pair, tmp_path):
    base, walls = plan_pair
    out = tmp_path / "rep"
    res = run_cli(
        "compare",
        base,
        walls,
        "--runs",
        10,
        "--shooter",
        "greedy",
        "--seed",
        3,
        "--out",
        out,
        "--quiet",
        "--independent",
    )
    assert res.code == 0, res.err
    vals = _stored(out)
    assert vals["corridor"]["seed"] != vals["walls"]["seed"]  # each variant its own stream
    anova = {m.group(1): m for m in map(ANOVA_LINE.match, res.out.splitlines()) if m}
    assert set(anova) == set(LABELS), res.out
    data = json.loads((out / "results.json").read_text())
    for label, metric in LABELS.items():
        a = st.one_way_anova({n: vals[n][metric] for n in ("corridor", "walls")})
        assert anova[label].group(2) == st.format_anova(a, study_rounding=False)
        stored = data["comparison"][metric]["anova"]
        assert anova[label].group(2) == stored["text"]
        assert f"d = {stored['d']:.3f}" in stored["text"] and f"eta_p2 = {stored['eta_p2']:.3f}" in stored["text"]
        assert int(anova[label].group(3)) == 18
        tukey = st.tukey_hsd({n: vals[n][metric] for n in ("corridor", "walls")})
        assert int(anova[label].group(4)) == sum(t.reject for t in tukey)
    assert data["design"] == "independent"


@pytest.mark.parametrize(
    "paths, names",
    [
        (["a/office.yaml", "b/wing.usda"], ["office", "wing"]),
        (["layouts/office.yaml", "layouts/office.usda"], ["office.yaml", "office.usda"]),
        (["a/office.yaml", "b/office.yaml"], ["a/office.yaml", "b/office.yaml"]),
    ],
)
def test_compare_names_plans_by_the_shortest_part_of_the_path_that_tells_them_apart(paths, names):
    from asi_design.cli.compare import _names

    assert _names(paths) == names


def test_compare_refuses_the_same_plan_twice_in_one_line(run_cli):
    res = run_cli("compare", "layouts/office.yaml", "layouts/office.yaml", "--runs", "2")
    assert res.code == 2
    assert res.err.strip().endswith("compare was given the same plan twice: layouts/office.yaml")
