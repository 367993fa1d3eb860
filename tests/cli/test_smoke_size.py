"""``ASI_DESIGN_SMOKE=1``: every command at smoke-test size (the docs test runs the docs so), and
``train`` saying which of its files it wrote.

The caps are read in one place (``asi_design.core.defaults.smoke_cap``); each command that counts
something says on stderr what it cut, and records what it did (``results.json``'s run count).
"""

from __future__ import annotations

import json

from asi_design.core.defaults import SMOKE, SMOKE_ENV, smoke_cap


def test_the_setting_caps_only_when_on(monkeypatch):
    monkeypatch.delenv(SMOKE_ENV, raising=False)
    assert smoke_cap("runs", 100) == 100
    monkeypatch.setenv(SMOKE_ENV, "0")
    assert smoke_cap("runs", 100) == 100
    monkeypatch.setenv(SMOKE_ENV, "1")
    assert smoke_cap("runs", 100) == SMOKE["runs"] == 4 and smoke_cap("runs", 2) == 2
    assert smoke_cap("steps", 5_000_000) == 2_048 and smoke_cap("time_cap", 300) == 60


def test_evaluate_runs_and_records_the_smoke_size(run_cli, small_yaml, tmp_path, monkeypatch):
    monkeypatch.setenv(SMOKE_ENV, "1")
    out = tmp_path / "rep"
    res = run_cli("evaluate", small_yaml, "--runs", "50", "--out", out)
    assert res.code == 0, res.err
    assert "ASI_DESIGN_SMOKE is set: runs per variant 50 cut to 4" in res.err
    assert "the incident (s) 300 cut to 60" in res.err
    data = json.loads((out / "results.json").read_text())
    assert data["runs_per_variant"] == 4 and (out / "report.html").exists()
    assert data["config"]["variants"][0]["sim"]["time_cap"] == 60.0


def test_precision_stops_after_one_small_block(run_cli, small_yaml, tmp_path, monkeypatch):
    monkeypatch.setenv(SMOKE_ENV, "1")
    res = run_cli("evaluate", small_yaml, "--precision", "1", "--out", tmp_path / "p", "--json")
    assert res.code == 0, res.err
    assert "--max-runs 1,000 cut to 4" in res.err
    doc = json.loads(res.out)
    assert doc["new_runs"] == 4


def test_simulate_is_capped_too(run_cli, small_yaml, monkeypatch):
    monkeypatch.setenv(SMOKE_ENV, "1")
    res = run_cli("simulate", small_yaml, "--runs", "30", "--json")
    assert res.code == 0, res.err
    assert json.loads(res.out)["runs"] == 4


def test_train_below_one_progress_row_says_it_wrote_no_curve(run_cli, tmp_path):
    out = tmp_path / "model"
    res = run_cli("train", "--steps", "128", "--layouts", "2", "--n-envs", "2", "--out", out)
    assert res.code == 0, res.err
    assert "no learning curve or progress.csv: progress.csv gets a row every 50,000 steps" in res.out
    assert "learning curve: " not in res.out
    assert not (out / "learning_curve.png").exists() and not (out / "progress.csv").exists()
    res = run_cli("train", "--steps", "128", "--layouts", "2", "--n-envs", "2", "--out", out, "--json")
    doc = json.loads(res.out)
    assert doc["learning_curve"] is None and doc["progress"] is None and (out / "shooter.pt").exists()
