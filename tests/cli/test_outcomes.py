"""The numbers an architect decides on: complete outcomes, one run = one incident everywhere, precision.

- every occupant of every run of the office ends in exactly one of the four states, and a run of
  the default preset lasts until armed response unless nobody is left in play (a test over
  runs.csv, as the user reads it);
- evaluate, compare (as the first plan), batch (as the first variant), simulate and the Python
  API give the same per-run outcomes for the office at seed 0: a run is keyed by (seed, index);
- ``--precision`` adds runs until every half-width is within the target, and says where it stopped.

The greedy shooter stands in for the shipped PPO model here (the same code paths, a quarter of the
time); the acceptance runs with PPO are in docs/usage.md.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as sps

from asi_design.io.registry import load_plan
from asi_design.shooters import get_shooter
from asi_design.sim import SimConfig, run_episodes
from asi_design.sim.config import RESPONSE_TIME
from asi_design.world.build import build_world

ROOT = Path(__file__).resolve().parents[2]
OFFICE_USD = ROOT / "layouts" / "office.usda"
OFFICE = ROOT / "layouts" / "office.yaml"
WINGS = ROOT / "examples" / "office_wing_walls.yaml"


def _csv(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_every_office_run_accounts_for_every_occupant_and_lasts_until_response(run_cli, tmp_path):
    out = tmp_path / "office"
    res = run_cli("evaluate", OFFICE_USD, "--runs", 100, "--shooter", "greedy", "--out", out, "--quiet")
    assert res.code == 0, res.err
    rows = _csv(out / "runs.csv")
    assert len(rows) == 100
    for r in rows:
        n = int(r["occupants"])
        assert n == 100
        assert sum(int(r[k]) for k in ("evacuated", "harmed", "sheltered", "in_building")) == n, r
        assert sum(
            float(r[k]) for k in ("evacuation_rate", "harm_rate", "sheltered_rate", "in_building_rate")
        ) == pytest.approx(1.0)
        length = float(r["duration"])
        if length < RESPONSE_TIME:  # only an incident with nobody left in play ends before the response
            assert r["end_reason"] == "nobody_left" and int(r["in_building"]) == 0, r
        else:
            assert r["end_reason"] == "response" and length == pytest.approx(RESPONSE_TIME)
        t50, t90 = (float(r[k]) if r[k] else None for k in ("evacuated_50_s", "evacuated_90_s"))
        assert (t50 is None) == (int(r["evacuated"]) == 0) and (t50 is None or 0 < t50 <= t90 <= length)
        hiding = json.loads(r["hiding_outcomes"])
        assert sum(h["sheltered"] for h in hiding.values()) == int(r["sheltered"])
    assert len({r["seed"] for r in rows}) == 100  # every run its own key
    md = (out / "report.md").read_text()
    ends = md.split("Episodes ended by: ", 1)[1].split(".", 1)[0]
    assert "**in building**: unharmed and still inside" in md and "response" in ends
    assert {r["end_reason"] for r in rows} <= {"response", "nobody_left"}


def _counts(rows: list[dict], variant: str | None = None) -> list[tuple[int, int, int]]:
    return [
        (int(r["seed"]), int(r["evacuated"]), int(r["harmed"]))
        for r in rows
        if variant is None or r["variant"] == variant
    ]


def test_evaluate_compare_batch_simulate_and_the_api_give_the_same_runs(run_cli, tmp_path):
    common = ("--runs", 8, "--shooter", "greedy", "--seed", 0, "--quiet")
    assert run_cli("evaluate", OFFICE, *common, "--out", tmp_path / "e").code == 0
    assert run_cli("compare", OFFICE, WINGS, *common, "--out", tmp_path / "c").code == 0
    batch = tmp_path / "b.yaml"
    batch.write_text(
        f"asi_batch: 1\nbase: {OFFICE}\nvariants:\n  - name: renamed as designed\n"
        "  - name: exit-5 blocked\n    blocked: [exit-5]\n",
        encoding="utf-8",
    )
    assert run_cli("batch", batch, *common, "--out", tmp_path / "b").code == 0
    sim = run_cli("simulate", OFFICE, "--runs", 8, "--seed", 0, "--json")
    assert sim.code == 0
    evaluate = _counts(_csv(tmp_path / "e" / "runs.csv"))
    assert len(evaluate) == 8 and len(set(evaluate)) > 1
    assert _counts(_csv(tmp_path / "c" / "runs.csv"), "office") == evaluate
    assert _counts(_csv(tmp_path / "b" / "runs.csv"), "renamed as designed") == evaluate  # the name changes nothing
    assert [(r["key"], r["evacuated"], r["harmed"]) for r in json.loads(sim.out)["per_run"]] == evaluate
    api = run_episodes(build_world(load_plan(OFFICE)), get_shooter("greedy"), n_runs=8, seed=0, config=SimConfig())
    assert [(r.episode_key, r.evacuated, r.harmed) for r in api] == evaluate
    # the other variants share each run's key (paired), and differ in their outcomes
    wings = _counts(_csv(tmp_path / "c" / "runs.csv"), "office_wing_walls")
    assert [k for k, *_ in wings] == [k for k, *_ in evaluate] and wings != evaluate


def test_precision_mode_stops_when_every_half_width_is_within_the_target(run_cli, small_yaml, tmp_path):
    out = tmp_path / "p"
    res = run_cli(
        "evaluate", small_yaml, "--shooter", "greedy", "--precision", 5, "--block", 6, "--max-runs", 96, "--out", out
    )
    assert res.code == 0, res.err
    data = json.loads((out / "results.json").read_text())
    prec = data["precision"]
    n = prec["runs"]
    assert prec["met"] and prec["target_points"] == 5 and n % 6 == 0 and 6 < n <= 96  # measured: 72
    rows = _csv(out / "runs.csv")
    assert len(rows) == n == data["runs_per_variant"]
    for rate, summary in data["variants"][0]["metrics"].items():
        if not rate.endswith("_rate"):
            continue
        lo, hi = summary["ci95"]
        assert (hi - lo) / 2 <= 5.0 + 1e-9 and (hi - lo) / 2 == pytest.approx(prec["half_widths"][rate])
    # one block fewer would not have met it: the stop is the first round that does
    first = [100 * float(r["evacuation_rate"]) for r in rows[: n - 6]]
    widths = []
    for key in ("evacuation_rate", "harm_rate", "sheltered_rate", "in_building_rate"):
        v = np.array([100 * float(r[key]) for r in rows[: n - 6]])
        if v.std() == 0:
            continue
        p, se = v.mean() / 100, v.std(ddof=1) / 100 / math.sqrt(v.size)
        half = sps.t.ppf(0.975, v.size - 1) * se / (p * (1 - p))
        lo = 100 / (1 + math.exp(-(math.log(p / (1 - p)) - half)))
        hi = 100 / (1 + math.exp(-(math.log(p / (1 - p)) + half)))
        widths.append((hi - lo) / 2)
    assert first and max(widths) > 5.0
    md = (out / "report.md").read_text()
    assert f"reached after {n} runs per variant" in md and "Precision mode" in res.out


def test_precision_mode_on_a_comparison_bounds_every_paired_difference(run_cli, small_yaml, tmp_path):
    wing = tmp_path / "wing.yaml"
    wing.write_text(
        small_yaml.read_text() + "elements:\n  - {kind: wing_wall, at: [10, 5.6], length: 1.5, angle: 0}\n",
        encoding="utf-8",
    )
    out = tmp_path / "c"
    res = run_cli(
        "compare",
        small_yaml,
        wing,
        "--shooter",
        "greedy",
        "--precision",
        6,
        "--block",
        8,
        "--max-runs",
        80,
        "--out",
        out,
        "--quiet",
    )
    assert res.code == 0, res.err
    data = json.loads((out / "results.json").read_text())
    assert data["precision"]["met"]
    for key in ("evacuation_rate", "harm_rate", "sheltered_rate", "in_building_rate"):
        (row,) = data["comparison"][key]["vs_baseline"]
        assert (row["ci95"][1] - row["ci95"][0]) / 2 <= 6.0 + 1e-9
        assert row["n"] == data["precision"]["runs"]


def test_precision_mode_says_when_it_ran_out_of_runs(run_cli, small_yaml, tmp_path):
    res = run_cli(
        "evaluate",
        small_yaml,
        "--shooter",
        "greedy",
        "--precision",
        0.1,
        "--block",
        5,
        "--max-runs",
        10,
        "--out",
        tmp_path / "x",
    )
    assert res.code == 0, res.err
    data = json.loads((tmp_path / "x" / "results.json").read_text())
    assert data["precision"]["runs"] == 10 and not data["precision"]["met"]
    assert "not reached: stopped at --max-runs 10" in res.out
    bad = run_cli("evaluate", small_yaml, "--precision", 2, "--runs", 50, "--out", tmp_path / "y")
    assert bad.code == 2 and "leave out --runs" in bad.err and not (tmp_path / "y").exists()
