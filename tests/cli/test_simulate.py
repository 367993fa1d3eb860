"""``asi-design simulate``: rates with SD and CI, JSON, reproducibility, one-line errors."""

from __future__ import annotations

import json

import pytest


def test_simulate_prints_rates_and_is_reproducible(run_cli, small_yaml, tmp_path):
    res = run_cli("simulate", small_yaml, "--runs", "12", "--seed", "4", "--json")
    assert res.code == 0, res.err
    out = json.loads(res.out)
    assert out["runs"] == 12 and out["occupants"] == 10
    for key in ("evacuation_rate", "harm_rate", "sheltered_rate", "in_building_rate"):
        m = out["metrics"][key]
        assert 0 <= m["mean"] <= 1 and m["n"] == 12
        assert 0 <= m["ci95"][0] <= m["mean"] <= m["ci95"][1] <= 1
    assert sum(
        out["metrics"][k]["mean"] for k in ("evacuation_rate", "harm_rate", "sheltered_rate", "in_building_rate")
    ) == pytest.approx(1.0)
    assert [r["run_index"] for r in out["per_run"]] == list(range(12))
    assert all(r["evacuated"] + r["harmed"] + r["sheltered"] + r["in_building"] == 10 for r in out["per_run"])
    again = json.loads(run_cli("simulate", small_yaml, "--runs", "12", "--seed", "4", "--json", "--envs", "5").out)
    assert again["metrics"] == out["metrics"]
    table = run_cli("simulate", small_yaml, "--runs", "5", "--shooter", "random", "--preset", "paper")
    assert table.code == 0 and "evacuated" in table.out and "in building" in table.out and "95% CI" in table.out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["small.yaml"]  # writes nothing


def test_simulate_errors_are_one_line(run_cli, small_yaml):
    res = run_cli("simulate", small_yaml, "--shooter", "greedyy", "--runs", "2")
    assert res.code == 2 and len(res.err_lines) == 1 and "did you mean 'greedy'" in res.err
    res = run_cli("simulate", small_yaml, "--blocked", "exit-9", "--runs", "2")
    assert res.code != 0 and len(res.err_lines) == 1 and "exit-9" in res.err


def test_simulate_with_the_oracle_harms_more_than_greedy(run_cli, small_yaml):
    """The full-information shooter on the small plan: same runs (seed 4), more harm than greedy's."""
    runs = {
        s: json.loads(run_cli("simulate", small_yaml, "--runs", "20", "--seed", "4", "--shooter", s, "--json").out)
        for s in ("greedy", "oracle")
    }
    assert runs["oracle"]["shooter"] == "oracle" and runs["oracle"]["runs"] == 20
    harm = {s: [r["harmed"] for r in out["per_run"]] for s, out in runs.items()}
    assert sum(harm["oracle"]) > sum(harm["greedy"])
    assert sum(o >= g for o, g in zip(harm["oracle"], harm["greedy"])) >= 15  # run by run, mostly at least as bad
    table = run_cli("simulate", small_yaml, "--runs", "5", "--shooter", "oracle", "--preset", "paper")
    assert table.code == 0 and "harmed" in table.out


def test_simulate_plays_a_model_folder_as_ppo(run_cli, small_yaml):
    """A kept model's folder, as evaluate takes one: the same runs as --shooter ppo with that model, not the shipped one's."""
    from pathlib import Path

    kept = str(Path(__file__).resolve().parents[1] / "data" / "shooter_taught")
    out = {
        s: json.loads(run_cli("simulate", small_yaml, "--runs", "6", "--seed", "3", "--shooter", s, "--json").out)
        for s in (kept, "ppo")
    }
    assert out[kept]["runs"] == 6 and out[kept]["shooter"] == kept
    # the kept model is not the shipped one: a folder ignored would give the shipped model's runs, record for record
    assert out[kept]["per_run"] != out["ppo"]["per_run"]
