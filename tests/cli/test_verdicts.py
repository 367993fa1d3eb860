"""Reports that open with verdicts, and ``--decide`` that runs until it knows (and resumes after SIGKILL).

The plans are the 48 m corridor of ``tests/elements/test_simulation.py``: ``corridor`` as it
is, ``twin`` the same plan under another name, and ``cut`` with a wing wall across the corridor
8 m from the entrance where the shooter spawns, so the shooter cannot reach the rooms beyond it:
a planted difference in harm. The design check refuses ``cut`` (it seals the far exit from the
shooter, which is the point here), so it runs with ``--force``. Runs use the greedy shooter and
the ``paper`` preset's occupants (everyone walks to the nearest goal at 3 s), where the cut
matters most.
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from asi_design.analysis.summary import load_runs
from asi_design.analysis.verdicts import VerdictRules, verdicts
from asi_design.io.registry import save_plan
from asi_design.runs.execute import run_batch
from asi_design.runs.store import RunStore
from asi_design.runs.variant import Batch, make_variant
from tests.elements.test_simulation import corridor_plan

ROOT = Path(__file__).resolve().parents[2]
CUT = (("wing_wall", {"at": [10.0, 5.0], "length": 2.0, "angle": 90.0}),)
COMMON = ("--shooter", "greedy", "--preset", "paper", "--force", "--jobs", "1")


@pytest.fixture
def plans(tmp_path):
    return {
        "corridor": save_plan(corridor_plan(), tmp_path / "corridor.yaml"),
        "cut": save_plan(corridor_plan(CUT).replace(name="corridor cut"), tmp_path / "cut.yaml"),
        "twin": save_plan(corridor_plan().replace(name="corridor twin"), tmp_path / "twin.yaml"),
    }


def _designs(data):
    return {d["variant"]: d for d in data["comparison"]["verdicts"]["designs"]}


def test_compare_opens_with_verdicts_safer_for_the_planted_cut_equivalent_for_the_twin(run_cli, plans, tmp_path):
    res = run_cli(
        "compare", plans["corridor"], plans["cut"], plans["twin"], "--runs", "30", *COMMON, "--out", tmp_path / "r"
    )
    assert res.code == 0, res.err
    lines = res.out.splitlines()
    assert lines[0].startswith(
        "cut against corridor: safer (30 paired runs). Harm rate: safer, by more than 2 points (-"
    )
    assert lines[1].startswith("twin against corridor: equivalent within ±2 points (30 paired runs)")
    md = (tmp_path / "r" / "report.md").read_text()
    assert md.index("## Verdicts") < md.index("## Differences from the baseline") < md.index("Are the differences real")
    assert "**cut** against corridor: safer" in md and "Which can be told apart" in md
    data = json.loads((tmp_path / "r" / "results.json").read_text())
    d = {x["variant"]: x for x in data["verdicts"]["designs"]}
    assert d["cut"]["rates"]["harm_rate"]["verdict"] == "safer"
    assert d["cut"]["rates"]["harm_rate"]["difference"] < -5
    assert d["twin"]["verdict"] == "equivalent"
    assert data["verdicts"]["family"] == 4 and data["verdicts"]["rules"]["margin_points"] == 2.0
    # --json carries them, and --margin changes the margin the verdicts use
    js = run_cli(
        "--json",
        "compare",
        plans["corridor"],
        plans["twin"],
        "--runs",
        "30",
        *COMMON,
        "--margin",
        "0.5",
        "--out",
        tmp_path / "r2",
    )
    assert js.code == 0, js.err
    out = json.loads(js.out)
    assert out["comparison"]["verdicts"]["rules"]["margin_points"] == 0.5
    assert _designs(out)["twin"]["verdict"] == "equivalent"


def test_identical_designs_get_no_false_verdict_over_20_seeds(tmp_path):
    """Independent groups (each design its own seed), so the runs really differ by chance alone."""
    base, twin = corridor_plan(), corridor_plan().replace(name="corridor twin")
    variants = (
        make_variant(base, name="corridor", shooter="greedy", preset="paper"),
        make_variant(twin, name="twin", shooter="greedy", preset="paper"),
    )
    false, equivalent = 0, 0
    with RunStore(tmp_path / "runs.sqlite") as store:
        for seed in range(20):
            batch = Batch(kind="compare", name=f"null {seed}", variants=variants, runs=20, seed=seed, paired=False)
            store.open_batch(batch.config(), restart=True)
            run_batch(batch, store, jobs=1, progress=False)
            v = verdicts(load_runs(batch, store, records=False), paired=False, rules=VerdictRules())
            words = {t.verdict for t in v.tests}
            false += bool(words & {"safer", "less safe"})
            equivalent += words == {"equivalent"}
    # family-wise error 5 %: one false claim in 20 experiments is what the rate allows
    assert false <= 1
    assert equivalent < 20  # 20 runs each do not settle everything: the test is not trivially passed


def _count(db: Path) -> int:
    try:
        with sqlite3.connect(db, timeout=1) as con:
            return con.execute("SELECT COUNT(*) FROM run").fetchone()[0]
    except sqlite3.Error:
        return 0


def test_decide_settles_stops_early_and_resumes_after_sigkill_with_the_same_verdicts(run_cli, plans, tmp_path):
    args = [
        "compare",
        plans["corridor"],
        plans["cut"],
        plans["twin"],
        "--decide",
        "--block",
        "10",
        "--max-runs",
        "40",
        *COMMON,
    ]
    whole = run_cli("--json", *args, "--out", tmp_path / "whole")
    assert whole.code == 0, whole.err
    ref = json.loads(whole.out)["comparison"]
    runs = ref["decide"]["runs_per_design"]
    assert runs["twin"] == 10  # identical runs: equivalent at the first look, no more runs
    assert runs["corridor"] == max(runs.values())
    d = {x["variant"]: x for x in ref["verdicts"]["designs"]}
    assert d["cut"]["rates"]["harm_rate"]["verdict"] == "safer"
    assert d["cut"]["rates"]["harm_rate"]["look"] <= 3
    assert ref["decide"]["settled"] == (not ref["decide"]["left_open"])
    # the same command killed mid-way (SIGKILL: no clean-up of any kind), then run again
    out = tmp_path / "killed"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-m", "asi_design", *map(str, args), "--out", str(out)],
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while _count(out / "runs.sqlite") < 20 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be killed mid-way"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    stored = _count(out / "runs.sqlite")
    assert 20 <= stored < sum(runs.values())
    again = run_cli("--json", *args, "--out", out)
    assert again.code == 0, again.err
    res = json.loads(again.out)["comparison"]
    assert res["verdicts"]["designs"] == ref["verdicts"]["designs"]
    assert res["decide"] == ref["decide"]
    assert np.isclose(res["harm_rate"]["vs_baseline"][0]["mean_diff"], ref["harm_rate"]["vs_baseline"][0]["mean_diff"])
    assert "resuming" in again.err
    # and a finished one resumed simulates nothing
    once_more = run_cli("--json", *args, "--out", out)
    assert json.loads(once_more.out)["new_runs"] == 0


def test_decide_options_are_checked(run_cli, plans, tmp_path):
    both = run_cli("compare", plans["corridor"], plans["twin"], "--decide", "--precision", "2", "--out", tmp_path / "x")
    assert both.code == 2 and "--decide and --precision" in both.err
    runs = run_cli("compare", plans["corridor"], plans["twin"], "--decide", "--runs", "20", "--out", tmp_path / "y")
    assert runs.code == 2 and "--decide decides the run count" in runs.err
    margin = run_cli("compare", plans["corridor"], plans["twin"], "--margin", "0", "--out", tmp_path / "z")
    assert margin.code == 2 and "--margin" in margin.err
    env = run_cli(
        "compare", plans["corridor"], plans["twin"], "--decide", "--shooters", "greedy,random", "--out", tmp_path / "w"
    )
    assert env.code == 2 and "--shooters" in env.err
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()
