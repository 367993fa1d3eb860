"""The exits study: configurations, both ANOVA levels and per-exit importance against the stored runs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as sps

from asi_design.analysis import stats
from asi_design.analysis.study import mean_difference
from asi_design.runs.store import RunStore
from asi_design.runs.study import StudyError, config_label, exit_configurations, parse_counts
from tests.conftest import SMALL_PLAN_YAML

ROOT = Path(__file__).resolve().parents[2]
THREE_EXITS = SMALL_PLAN_YAML.replace(
    "  - {id: exit-1, at: [15, 0], width: 1.0}\n",
    "  - {id: exit-1, at: [15, 0], width: 1.0}\n  - {id: exit-2, at: [5, 10], width: 1.0}\n"
    "  - {id: exit-3, at: [20, 7], width: 1.0}\n",
)


def test_office_has_22_configurations_and_never_blocks_the_entrance():
    from asi_design.io.registry import load_plan

    plan = load_plan(ROOT / "layouts" / "office.yaml")
    configs = exit_configurations(plan, [0, 1, 2])
    assert len(configs) == 22 and len(set(configs)) == 22
    assert [len(c) for c in configs].count(1) == 6 and [len(c) for c in configs].count(2) == 15
    assert configs[0] == () and configs[1] == ("exit-1",)
    assert all(plan.entrance.id not in c for c in configs)
    assert config_label(("exit-5", "exit-6")) == "exit-5 and exit-6 not available"


def test_parse_counts():
    assert parse_counts("0-2", 6) == [0, 1, 2]
    assert parse_counts("2,0", 6) == [0, 2]
    with pytest.raises(StudyError, match="cannot block 7"):
        parse_counts("0-7", 6)
    with pytest.raises(StudyError, match="expected counts"):
        parse_counts("two", 6)


def test_mean_difference_is_welch():
    rng = np.random.default_rng(0)
    a, b = rng.normal(40, 7, 30), rng.normal(35, 4, 20)
    est, lo, hi = mean_difference(a, b)
    ci = sps.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    assert est == pytest.approx(a.mean() - b.mean())
    assert (lo, hi) == pytest.approx((ci.low, ci.high))


@pytest.mark.slow
def test_exit_study_levels_match_the_stored_runs(run_cli, tmp_path):
    plan = tmp_path / "three.yaml"
    plan.write_text(THREE_EXITS)
    out = tmp_path / "study"
    res = run_cli(
        "study", "exits", plan, "--blocked", "0-2", "--runs", 8, "--shooter", "greedy", "--out", out, "--quiet"
    )
    assert res.code == 0, res.err
    assert "7 configurations x 8 runs" in res.out and "by number of exits, evacuation rate: F(2, 53)" in res.out
    data = json.loads((out / "results.json").read_text())["study"]
    with RunStore(out / "runs.sqlite", create=False) as store:
        names = [v["name"] for v in store.variants()]
        evac = {n: np.array(store.metric(n, "evacuation_rate")) * 100 for n in names}
    assert names[0] == "full access" and len(names) == 7
    by_k = {
        0: ["full access"],
        1: [n for n in names if n.count("exit") == 1],
        2: [n for n in names if n.count("exit") == 2],
    }
    pooled = {k: np.concatenate([evac[n] for n in ns]) for k, ns in by_k.items()}
    ref = stats.one_way_anova(pooled)
    got = data["by_count"]["anova"]["evacuation_rate"]
    assert got["F"] == pytest.approx(ref.F) and got["df"] == [2, 53]
    assert [g["evacuation_rate"]["n"] for g in data["by_count"]["groups"]] == [8, 24, 24]
    # configuration level: one blocked includes full access (as the study's F(6, 693)), two blocked does not
    lev1 = data["by_configuration"]["1"]
    ref1 = stats.one_way_anova({n: evac[n] for n in by_k[0] + by_k[1]})
    assert lev1["anova"]["evacuation_rate"]["F"] == pytest.approx(ref1.F)
    assert lev1["anova"]["evacuation_rate"]["df"] == [3, 28] and lev1["includes_full_access"]
    lev2 = data["by_configuration"]["2"]
    assert lev2["anova"]["evacuation_rate"]["df"] == [2, 21]
    means = [r["evacuation_rate"]["mean"] for r in lev2["table"]]
    assert means == sorted(means, reverse=True)
    assert {r["configuration"] for r in lev2["table"]} == {
        "exit-1 and exit-2 not available",
        "exit-1 and exit-3 not available",
        "exit-2 and exit-3 not available",
    }
    imp = {r["exit"]: r for r in data["exit_importance"]}
    assert set(imp) == {"exit-1", "exit-2", "exit-3"}
    drop = imp["exit-1"]["evacuation_drop"]
    assert drop == pytest.approx(list(mean_difference(evac["full access"], evac["no exit-1"])))
    drops = [r["evacuation_drop"][0] for r in data["exit_importance"]]
    assert drops == sorted(drops, reverse=True)
    assert len({float(evac[n].mean()) for n in names}) > 1
    # post hoc: Tukey HSD on the pooled counts (3 pairs) and within each level, as stats computes it
    tk = data["by_count"]["anova"]["evacuation_rate"]["tukey"]
    ref_tk = stats.tukey_hsd(pooled)
    labels = [g["label"] for g in data["by_count"]["groups"]]  # in blocked-count order, as pooled's keys
    assert [(t["a"], t["b"]) for t in tk] == [(labels[int(r.a)], labels[int(r.b)]) for r in ref_tk] and len(tk) == 3
    assert [t["p_adj"] for t in tk] == pytest.approx([r.p_adj for r in ref_tk])
    assert all(0.0 <= t["p_adj"] <= 1.0 for t in tk)
    assert len(lev1["anova"]["harm_rate"]["tukey"]) == 6 and len(lev2["anova"]["harm_rate"]["tukey"]) == 3
    report = (out / "report.md").read_text()
    assert report.count("Tukey HSD, ") == 6  # 2 metrics x 3 levels
    figs = {p.name for p in (out / "figures").glob("*.png")}
    assert {
        "trajectories.png",
        "by_count.png",
        "configurations_1.png",
        "configurations_2.png",
        "exit_importance.png",
        "harm_heatmap.png",
    } <= figs


def test_reproduction_post_hoc_rows_come_from_the_studys_tukey_results(run_cli, tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "reproduce_study", Path(__file__).resolve().parents[2] / "examples" / "reproduce_study.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    plan = tmp_path / "three.yaml"
    plan.write_text(THREE_EXITS)
    out = tmp_path / "study"
    assert (
        run_cli(
            "study", "exits", plan, "--blocked", "0-2", "--runs", 8, "--shooter", "greedy", "--out", out, "--quiet"
        ).code
        == 0
    )
    study = json.loads((out / "results.json").read_text())["study"]
    lines = mod._post_hoc(study)
    rows = [ln for ln in lines if ln.startswith("| exit-")]
    assert [r.split(" | ")[0] for r in rows] == ["| exit-1", "| exit-2", "| exit-3"]
    tk = {(t["a"], t["b"]): t for t in study["by_configuration"]["1"]["anova"]["evacuation_rate"]["tukey"]}
    first = tk[("full access", "no exit-1")]
    assert f"{first['mean_diff']:+.2f}" == rows[0].split(" | ")[1]
    worst = study["by_configuration"]["2"]["table"][-1]["configuration"]
    assert any(ln.startswith(f"Worst pair ({worst})") and "of 2" in ln for ln in lines)


def test_a_paired_study_shares_the_incidents_and_tests_them_run_by_run(run_cli, tmp_path):
    plan = tmp_path / "three.yaml"
    plan.write_text(THREE_EXITS)
    out = tmp_path / "study"
    res = run_cli(
        "study",
        "exits",
        plan,
        "--blocked",
        "0-1",
        "--runs",
        8,
        "--shooter",
        "greedy",
        "--out",
        out,
        "--quiet",
        "--paired",
    )
    assert res.code == 0, res.err
    data = json.loads((out / "results.json").read_text())
    assert data["design"] == "paired"
    with RunStore(out / "runs.sqlite") as store:
        runs = {v["name"]: store.runs(v["name"], records=False) for v in store.variants()}
    keys = {name: [r["seed"] for r in rows] for name, rows in runs.items()}
    assert len({tuple(k) for k in keys.values()}) == 1  # every configuration: the same incidents
    pct = {name: np.array([100 * r["metrics"]["evacuation_rate"] for r in rows]) for name, rows in runs.items()}
    paired = data["study_paired"]
    for row in paired["exit_importance"]:
        full, blocked = pct["full access"], pct[f"no {row['exit']}"]
        ref = sps.ttest_rel(full, blocked)
        ci = ref.confidence_interval(0.95)
        assert row["evacuation_drop"] == pytest.approx([(full - blocked).mean(), ci.low, ci.high])
    level = paired["levels"]["1"]
    groups = [pct["full access"]] + [pct[f"no exit-{k}"] for k in (1, 2, 3)]
    assert level["evacuation_rate"]["friedman"]["p"] == pytest.approx(sps.friedmanchisquare(*groups).pvalue)
    assert "## Paired analysis (every configuration ran the same incidents)" in (out / "report.md").read_text()


def test_decide_runs_the_study_paired_and_reports_configurations_stopped_at_different_counts(run_cli, tmp_path):
    """--decide: every configuration against full access, paired, each until settled; the paired tables
    pair each configuration's runs with full access's first ones."""
    plan = tmp_path / "three.yaml"
    plan.write_text(THREE_EXITS)
    out = tmp_path / "study"
    res = run_cli(
        "--json",
        "study",
        "exits",
        plan,
        "--blocked",
        "0-1",
        "--decide",
        "--block",
        "10",
        "--max-runs",
        "30",
        "--shooter",
        "greedy",
        "--out",
        out,
        "--quiet",
    )
    assert res.code == 0, res.err
    data = json.loads((out / "results.json").read_text())
    assert data["design"] == "paired"  # --decide runs the configurations on the same incidents
    study = data["study"]
    runs = study["decide"]["runs_per_design"]
    assert runs["full access"] == max(runs.values()) <= 30 and study["decide"]["rounds"] >= 1
    assert len(set(runs.values())) > 1  # some configurations settled before others
    with RunStore(out / "runs.sqlite", create=False) as store:
        stored = {v["name"]: store.count(v["name"]) for v in store.variants()}
    assert stored == runs  # no configuration ran past the round that settled it
    designs = {d["variant"]: d for d in study["verdicts"]["designs"]}
    assert set(designs) == set(runs) - {"full access"}
    for name, d in designs.items():
        for rate in d["rates"].values():
            n = rate["n"]
            assert n <= runs[name] and (rate["verdict"] != "not yet distinguishable" or n == runs[name])
    assert {r["exit"] for r in data["study_paired"]["exit_importance"]} == {"exit-1", "exit-2", "exit-3"}
    report = (out / "report.md").read_text()
    assert report.index("## Verdicts") < report.index("Decide mode:") < report.index("## Set-up")
