"""SIGKILL during a search, then the same command again: it completes, no trial lost, no run simulated twice."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.search.planted import write_planted

ROOT = Path(__file__).resolve().parents[2]
TRIALS = 7


def _states(db: Path) -> list[str]:
    if not db.exists():
        return []
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
            return [r[0] for r in con.execute("SELECT state FROM trials ORDER BY number")]
    except sqlite3.Error:  # the schema is still being made
        return []


def _running_with_params(db: Path) -> bool:
    """A trial is running and its parameters are stored: killed now, it is asked again with them.
    (Killed between its creation and its first suggestion, a trial has none to be asked with.)"""
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
            row = con.execute(
                "SELECT COUNT(*) FROM trials t JOIN trial_params p ON p.trial_id = t.trial_id WHERE t.state = 'RUNNING'"
            ).fetchone()
            return bool(row and row[0])
    except sqlite3.Error:
        return False


def _runs(db: Path) -> int:
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
        return con.execute("SELECT COUNT(*) FROM run").fetchone()[0]


@pytest.mark.slow
def test_a_killed_search_resumes_with_no_trial_lost_or_run_twice(tmp_path):
    path = write_planted(tmp_path)
    out = tmp_path / "out"
    cmd = [
        sys.executable,
        "-m",
        "asi_design",
        "search",
        str(path),
        "--trials",
        str(TRIALS),
        "--out",
        str(out),
        "--shooter",
        "greedy",
        "--quiet",
    ]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline:
            states = _states(out / "search.sqlite")
            done = sum(s in ("COMPLETE", "PRUNED", "FAIL") for s in states)
            if done >= 3 and "RUNNING" in states and _running_with_params(out / "search.sqlite"):
                break
            assert proc.poll() is None, proc.stderr.read().decode()
            time.sleep(0.05)
        else:
            pytest.fail("the search did not get three trials in within two minutes")
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    before = _states(out / "search.sqlite")
    stored_before = _runs(out / "runs.sqlite")
    assert "RUNNING" in before and not (out / "results.json").exists()

    again = subprocess.run(cmd + ["--json"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    data = json.loads((out / "results.json").read_text())
    # no trial lost: every trial counts once, the interrupted one was asked again with its parameters
    assert len(data["trials"]) == TRIALS
    assert data["interrupted_trials"] == before.count("RUNNING") == 1
    import optuna

    study = optuna.load_study(study_name="search", storage=f"sqlite:///{out / 'search.sqlite'}")
    killed = [t for t in study.trials if t.user_attrs.get("interrupted")]
    resumed = [t for t in study.trials if "resumed_from" in t.user_attrs]
    assert len(killed) == len(resumed) == 1
    assert resumed[0].user_attrs["resumed_from"] == killed[0].number and killed[0].params
    # asked again with every parameter it had been given (killed between two suggestions, the
    # ones not yet drawn are drawn anew)
    assert {k: resumed[0].params[k] for k in killed[0].params} == killed[0].params
    assert resumed[0].state.name in ("COMPLETE", "PRUNED")
    # no run twice: what the second process simulated is exactly what the store gained
    assert _runs(out / "runs.sqlite") == stored_before + data["simulated_runs"]
    assert stored_before > 0 and data["simulated_runs"] > 0
