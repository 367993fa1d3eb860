"""The replay's typical and worst runs carry occupants' trajectories whatever ``--trajectories`` says.

The runs are simulated again (``asi_design.runs.replays``): the re-runs must be the stored runs
exactly, with every occupant's final state adding up to the record's outcomes, and a report of
``evaluate --trajectories 0`` must play them with occupants drawn.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import re

import numpy as np
import pytest

from asi_design.core.errors import AsiDesignError
from asi_design.runs.execute import run_batch
from asi_design.runs.replays import NotReproducibleError, replay_run_indices, with_replay_trajectories
from asi_design.runs.store import RunStore
from asi_design.runs.variant import Batch, make_variant
from asi_design.sim.records import EpisodeRecord, representative_positions

RUNS = 8


def _stored(tmp_path, plan, *, trajectories: int, name: str = "s", paired: bool = False):
    variants = (
        make_variant(plan, name="open", shooter="greedy"),
        make_variant(plan, name="blocked", blocked=["exit-1"], shooter="greedy"),
    )
    batch = Batch(
        kind="batch", name="tiny", variants=variants, runs=RUNS, seed=5, trajectories=trajectories, paired=paired
    )
    with RunStore(tmp_path / f"{name}.sqlite") as store:
        store.open_batch(batch.config())
        run_batch(batch, store, jobs=1, progress=False)
        records = {v.name: [EpisodeRecord.from_dict(r["record"]) for r in store.runs(v.name)] for v in batch.variants}
        trajs = {v.name: store.trajectories(v.name) for v in batch.variants}
    return batch, records, trajs


def _check_final_states(r: EpisodeRecord, every: int) -> None:
    """The last frame's states against the record: its outcomes when the incident ended on a frame,
    else (the last part-interval is in the record only) those harmed and out by the last frame's time."""
    t = r.occupant_trajectory
    assert t is not None and t.occupants == r.occupants and t.run_index == r.run_index
    counts = t.counts()
    outcomes = {o: getattr(r, o) for o in ("evacuated", "harmed", "sheltered", "in_building")}
    if (t.frames - 1) * every == r.steps:
        assert counts == outcomes
    end = (t.frames - 1) * t.frame_dt + 1e-9
    assert counts["evacuated"] == sum(x <= end for x in r.evacuation_times) <= r.evacuated
    assert counts["harmed"] == sum(x <= end for x in r.harm_times) <= r.harmed
    assert sum(counts.values()) == r.occupants


def test_typical_and_worst_are_resimulated_with_trajectories(tmp_path, small_plan):
    batch, records, _ = _stored(tmp_path, small_plan, trajectories=0)
    _, _, trajs = _stored(tmp_path, small_plan, trajectories=RUNS, name="all")
    for name, recs in records.items():
        assert all(r.occupant_trajectory is None for r in recs)
        harmed = np.array([r.harmed for r in recs])
        shown = replay_run_indices(recs)
        picked = representative_positions(recs)
        typical, worst = picked["typical"], picked["most harmed"]
        assert recs[worst].harmed == harmed.max()  # over all runs, not the first recorded ones
        assert abs(recs[typical].harmed - np.median(harmed)) == np.abs(harmed - np.median(harmed)).min()

        out = with_replay_trajectories(batch, name, recs)
        assert out == recs  # the same incidents (equality leaves the trajectory out)
        assert [r.run_index for r in out if r.occupant_trajectory is not None] == sorted(shown)
        for k in shown:
            r = out[k]
            assert r == recs[k]
            _check_final_states(r, batch.variants[0].sim.trajectory_every)
            stored, again = trajs[name][k], r.occupant_trajectory  # what the batch records with --trajectories
            assert again is not None and stored.frame_dt == again.frame_dt
            for a in ("x", "y", "state"):
                assert getattr(stored, a).tobytes() == getattr(again, a).tobytes()
        assert all(a is b for a, b in zip(out, recs) if a.run_index not in shown)  # the others untouched

        twice = with_replay_trajectories(batch, name, out)  # nothing missing: nothing simulated
        assert all(a is b for a, b in zip(twice, out))


def test_given_run_indices_are_recorded_in_every_variant(tmp_path, small_plan):
    batch, records, _ = _stored(tmp_path, small_plan, trajectories=0, paired=True)
    wanted = replay_run_indices(records["open"], ("typical", "most harmed", "first"))
    out = with_replay_trajectories(batch, "blocked", records["blocked"], run_indices=wanted)
    assert out == records["blocked"]
    assert sorted(r.run_index for r in out if r.occupant_trajectory is not None) == sorted(wanted)
    assert with_replay_trajectories(batch, "blocked", None) == []


def test_a_run_that_simulates_otherwise_is_refused(tmp_path, small_plan):
    batch, records, _ = _stored(tmp_path, small_plan, trajectories=0)
    recs = list(records["open"])
    recs[3] = dataclasses.replace(recs[3], harmed=recs[3].harmed + 1, evacuated=recs[3].evacuated - 1)
    with pytest.raises(NotReproducibleError, match=r"variant 'open', run 3: .*not reproducible") as err:
        with_replay_trajectories(batch, "open", recs, run_indices=[3])
    assert isinstance(err.value, AsiDesignError)
    with pytest.raises(ValueError, match="unknown replay pick 'best'"):
        replay_run_indices(recs, ("best",))


def _replay(html: str) -> dict:
    m = re.search(r"<script type='application/json' id='asi-replay-data'>(.*?)</script>", html, re.S)
    assert m is not None
    return json.loads(m.group(1).replace("<\\/", "</"))


def test_evaluate_without_trajectories_replays_typical_and_worst_with_occupants(run_cli, small_yaml, tmp_path):
    """Seed 3: the typical run (3) comes after the worst (2), and neither is the first: picked among
    the recorded runs only, the two would have shown as one "typical" run."""
    out = tmp_path / "rep"
    argv = ("evaluate", small_yaml, "--shooter", "greedy", "--runs", 10, "--seed", 3, "--trajectories", 0)
    res = run_cli(*argv, "--out", out, "--quiet")
    assert res.code == 0, res.err
    assert not (out / "trajectories").exists()  # the export keeps to --trajectories
    with RunStore(out / "runs.sqlite", create=False) as store:
        assert store.trajectories("small") == {}  # and so does the store
    with open(out / "runs.csv", encoding="utf-8") as fh:
        harmed = np.array([int(r["harmed"]) for r in csv.DictReader(fh)])
    assert len(harmed) == 10
    runs = _replay((out / "report.html").read_text(encoding="utf-8"))["runs"]
    by_why = {re.sub(r"^run \d+ \(([^:]+):.*", r"\1", r["label"]): r for r in runs}
    assert {"typical", "most harmed"} <= set(by_why)
    worst, typical = by_why["most harmed"], by_why["typical"]
    assert worst["counts"]["harmed"] == harmed.max()
    assert abs(typical["counts"]["harmed"] - np.median(harmed)) == np.abs(harmed - np.median(harmed)).min()
    for r in (typical, worst):
        assert r["occupants"] is not None and len(r["occupants"]["tracks"]) == r["occupants_total"]


def test_a_paired_comparison_replays_the_baselines_runs_with_occupants_in_every_variant(run_cli, tmp_path):
    from tests.conftest import SMALL_PLAN_YAML

    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text(SMALL_PLAN_YAML, encoding="utf-8")
    b.write_text(SMALL_PLAN_YAML.replace("width: 1.0}\nhiding", "width: 2.0}\nhiding"), encoding="utf-8")
    out = tmp_path / "cmp"
    argv = ("compare", a, b, "--runs", 10, "--shooter", "greedy", "--seed", 3, "--trajectories", 0, "--out", out)
    res = run_cli(*argv, "--quiet")
    assert res.code == 0, res.err
    runs = _replay((out / "report.html").read_text(encoding="utf-8"))["runs"]
    shown = {v: [r["run_index"] for r in runs if r["variant"] == v] for v in ("a", "b")}
    assert shown["a"] == shown["b"] and len(shown["a"]) == 2  # the same incidents in both designs
    assert all(r["occupants"] is not None for r in runs)
    with open(out / "runs.csv", encoding="utf-8") as fh:
        harmed = [int(r["harmed"]) for r in csv.DictReader(fh) if r["variant"] == "a"]
    worst = next(r for r in runs if r["variant"] == "a" and "most harmed" in r["label"])
    assert worst["counts"]["harmed"] == max(harmed)
