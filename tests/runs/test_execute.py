"""Batches: tasks, determinism across jobs / Dask / interruptions, batch files, stats on stored rows."""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from asi_design.analysis import stats
from asi_design.io.batch_file import BatchFileError, read_batch_file
from asi_design.runs.execute import Task, plan_tasks, run_batch
from asi_design.runs.store import RunStore
from asi_design.runs.variant import Batch, make_variant, variant_seed
from asi_design.shooters import get_shooter
from asi_design.sim import run_episodes
from asi_design.world.build import build_world
from tests.conftest import SMALL_PLAN_YAML

WING = {"kind": "wing_wall", "at": [10, 5.6], "length": 1.5, "angle": 0}


def _batch(plan, *, runs=12, block=5, seed=3) -> Batch:
    variants = (
        make_variant(plan, name="open", shooter="greedy"),
        make_variant(plan, name="wing", elements=[WING], shooter="greedy"),
    )
    return Batch(kind="batch", name="tiny", variants=variants, runs=runs, seed=seed, block=block)


def _rows(store: RunStore, batch: Batch) -> dict:
    return {
        v.name: [(r["run_index"], r["seed"], r["metrics"], r["record"]) for r in store.runs(v.name)]
        for v in batch.variants
    }


def _run(tmp_path: Path, name: str, batch: Batch, **kw) -> dict:
    with RunStore(tmp_path / f"{name}.sqlite") as store:
        store.open_batch(batch.config())
        run_batch(batch, store, progress=False, **kw)
        return _rows(store, batch)


def test_plan_tasks_cover_exactly_the_missing_runs(tmp_path, small_plan):
    batch = _batch(small_plan, runs=12, block=5)
    with RunStore(tmp_path / "s.sqlite") as store:
        store.open_batch(batch.config())
        assert plan_tasks(batch, store) == [
            Task("open", 0, 5),
            Task("open", 5, 5),
            Task("open", 10, 2),
            Task("wing", 0, 5),
            Task("wing", 5, 5),
            Task("wing", 10, 2),
        ]
        for v in batch.variants:
            store.add_variant(v.name, config=v.config(), plan_fingerprint=v.plan.fingerprint())
        row = {"seed": 1, "metrics": {"x": 1}, "record": {}}
        store.add_runs("open", [dict(row, run_index=i) for i in (0, 1, 2, 7, 11)])
        assert plan_tasks(batch, store)[:3] == [Task("open", 3, 4), Task("open", 8, 3), Task("wing", 0, 5)]


def test_tiny_batch_stats_agree_with_stats_module_on_stored_rows(tmp_path, small_plan):
    from asi_design.analysis.summary import compare, load_runs

    batch = _batch(small_plan)
    with RunStore(tmp_path / "runs.sqlite") as store:
        store.open_batch(batch.config())
        stats_run = run_batch(batch, store, jobs=1, progress=False)
        assert stats_run.new_runs == 24 and store.count() == 24
        runs = load_runs(batch, store, records=False)
        comp = {m: compare({vr.name: vr.pct(m) for vr in runs}) for m in ("evacuation_rate", "harm_rate")}
        evac = {v.name: [100 * x for x in store.metric(v.name, "evacuation_rate")] for v in batch.variants}
        harm = {v.name: [100 * x for x in store.metric(v.name, "harm_rate")] for v in batch.variants}
    for metric, groups in (("evacuation_rate", evac), ("harm_rate", harm)):
        ref = stats.one_way_anova(groups)
        assert comp[metric]["F"] == pytest.approx(ref.F, rel=1e-12)
        assert comp[metric]["p"] == pytest.approx(ref.p, rel=1e-12)
        assert comp[metric]["eta_p2"] == pytest.approx(ref.eta_p2, rel=1e-12)
        assert comp[metric]["d"] == pytest.approx(ref.d, rel=1e-12)
        (tk,) = stats.tukey_hsd(groups)
        assert comp[metric]["tukey"][0]["p_adj"] == pytest.approx(tk.p_adj, rel=1e-9)
    # the stored runs are exactly what the simulator gives for the batch seed (paired: every variant uses it)
    v = batch.variants[1]
    direct = run_episodes(
        build_world(v.plan, blocked_exits=()), get_shooter("greedy"), n_runs=12, seed=batch.seed, config=v.sim
    )
    assert [100 * r.evacuation_rate for r in direct] == evac["wing"]
    with RunStore(tmp_path / "runs.sqlite") as store:  # each run's own key in the seed column, shared by variants
        keys = {vr.name: [r["seed"] for r in store.runs(vr.name, records=False)] for vr in runs}
    assert keys["wing"] == [r.episode_key for r in direct] == keys["open"] and len(set(keys["wing"])) == 12
    assert len(set(evac["open"])) > 1  # real spread, not a constant


def test_numbers_do_not_depend_on_block_size_or_jobs(tmp_path, small_plan):
    a = _run(tmp_path, "a", _batch(small_plan, block=12), jobs=1)
    b = _run(tmp_path, "b", _batch(small_plan, block=4), jobs=2)
    assert a == b
    assert a["open"] != a["wing"]  # the wing wall changes the runs, though they share their draws


@pytest.mark.slow
def test_dask_local_cluster_gives_the_local_results(tmp_path, small_plan):
    distributed = pytest.importorskip("distributed")
    local = _run(tmp_path, "local", _batch(small_plan, block=6), jobs=1)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
    ) as cluster:
        remote = _run(tmp_path, "dask", _batch(small_plan, block=6), scheduler=cluster.scheduler_address)
    assert remote == local


def test_variant_seed_is_stable_and_distinct():
    assert variant_seed(0, "full access") == variant_seed(0, "full access")
    assert len({variant_seed(0, n) for n in ("a", "b", "c")} | {variant_seed(1, "a")}) == 4
    assert 0 <= variant_seed(2**63 - 1, "x") < 2**63


# ---------------------------------------------------------------------- batch files
def _write(tmp_path: Path, text: str) -> Path:
    (tmp_path / "small.yaml").write_text(SMALL_PLAN_YAML)
    p = tmp_path / "study.yaml"
    p.write_text(text)
    return p


def test_sweep_expands_into_named_variants(tmp_path):
    from asi_design.runs.variant import batch_from_file

    p = _write(
        tmp_path,
        """asi_batch: 1
base: small.yaml
runs: 5
shooter: greedy
sim: {occupant_speed: 1.2}
variants:
  - name: base
  - name: wing
    elements: [{kind: wing_wall, at: [10, 5.6], length: 1.0, angle: 0}]
    sweep:
      elements[0].length: [0.5, 1.5]
      sim.freeze_time: [1, 3]
  - {name: closed, blocked: [exit-1], preset: paper}
""",
    )
    batch = batch_from_file(p)
    names = [v.name for v in batch.variants]
    assert names == [
        "base",
        "wing (length=0.5, freeze_time=1)",
        "wing (length=0.5, freeze_time=3)",
        "wing (length=1.5, freeze_time=1)",
        "wing (length=1.5, freeze_time=3)",
        "closed",
    ]
    w = batch.variants[3]
    assert w.sim.freeze_time == 1 and w.sim.occupant_speed == 1.2
    assert w.plan.elements[-1].params["length"] == 1.5
    assert len(w.plan.obstacles) == len(batch.variants[0].plan.obstacles) + 1
    areas = [batch.variants[k].plan.obstacles[-1].area.area for k in (1, 3)]
    assert areas[1] == pytest.approx(3 * areas[0], rel=0.05)  # 1.5 m of wall vs 0.5 m
    closed = batch.variants[-1]
    assert closed.blocked_exits == ("exit-1",) and closed.sim.harm_needs_sight is False
    assert batch.runs == 5 and batch.variants[0].shooter == "greedy"


BAD = [
    ("not-a-batch", "asi_layout: 1\n", "asi_batch", "missing required key"),
    # the version message every input file shares (schema.require_version; was "unsupported batch format 7")
    (
        "version",
        "asi_batch: 7\nvariants: [{}]\n",
        "asi_batch",
        "format version 7 is newer than this asi-design supports (1)",
    ),
    ("no-variants", "asi_batch: 1\nbase: small.yaml\n", "variants", "missing required key"),
    ("unknown-top", "asi_batch: 1\nbase: small.yaml\nrunz: 3\nvariants: [{}]\n", "runz", "did you mean 'runs'"),
    ("runs-type", "asi_batch: 1\nbase: small.yaml\nruns: many\nvariants: [{}]\n", "runs", "expected a whole number"),
    (
        "unknown-exit",
        "asi_batch: 1\nbase: small.yaml\nshooter: greedy\nvariants: [{blocked: [exit-9]}]\n",
        "variants[0].blocked",
        "did you mean 'exit-1'",
    ),
    (
        "entrance",
        "asi_batch: 1\nbase: small.yaml\nshooter: greedy\nvariants: [{}, {blocked: [entrance]}]\n",
        "variants[1].blocked",
        "cannot be blocked",
    ),
    (
        "element-kind",
        "asi_batch: 1\nbase: small.yaml\nshooter: greedy\nvariants: [{elements: [{kind: wing_wal, at: [10, 5]}]}]\n",
        "variants[0].elements[0].kind",
        "did you mean 'wing_wall'",
    ),
    (
        "sim-field",
        "asi_batch: 1\nbase: small.yaml\nshooter: greedy\nvariants: [{sim: {occupant_sped: 2}}]\n",
        "variants[0].sim.occupant_sped",
        "did you mean 'occupant_speed'",
    ),
    (
        "sim-value",
        "asi_batch: 1\nbase: small.yaml\nshooter: greedy\nsim: {dt: -1}\nvariants: [{}]\n",
        "variants[0].sim",
        "dt must be a positive number",
    ),
    (
        "preset",
        "asi_batch: 1\nbase: small.yaml\nshooter: greedy\nvariants: [{preset: papr}]\n",
        "variants[0].preset",
        "did you mean 'paper'",
    ),
    (
        "sweep-index",
        "asi_batch: 1\nbase: small.yaml\nvariants: [{sweep: {'elements[2].length': [1]}}]\n",
        "variants[0].sweep.elements[2].length",
        "no 'elements' list",
    ),
    (
        "sweep-values",
        "asi_batch: 1\nbase: small.yaml\nvariants: [{sweep: {sim.dt: 0.1}}]\n",
        "variants[0].sweep.sim.dt",
        "non-empty list",
    ),
    ("missing-plan", "asi_batch: 1\nbase: nowhere.yaml\nvariants: [{}]\n", "variants[0].plan", "file not found"),
    (
        "duplicate",
        "asi_batch: 1\nbase: small.yaml\nvariants: [{name: a}, {name: a}]\n",
        "variants[1].name",
        "duplicate variant name",
    ),
    (
        "shooter",
        "asi_batch: 1\nbase: small.yaml\nshooter: gredy\nvariants: [{}]\n",
        "variants[0].shooter",
        "did you mean 'greedy'",
    ),
    ("syntax", "asi_batch: 1\nvariants: [{name: a}\n", None, "YAML syntax error"),
    ("python-tag", "asi_batch: 1\nbase: !!python/object:os.system ls\nvariants: [{}]\n", "base", "refusing YAML tag"),
]


@pytest.mark.parametrize("text,where,fragment", [c[1:] for c in BAD], ids=[c[0] for c in BAD])
def test_bad_batch_file_is_one_line_exit_2(tmp_path, run_cli, text, where, fragment):
    p = _write(tmp_path, text)
    res = run_cli("batch", p, "--out", tmp_path / "out", "--quiet")
    assert res.code == 2, res.err
    (line,) = res.err_lines
    assert str(p) in line and fragment in line
    if where:
        assert f"{p}: {where}" in line
    assert not (tmp_path / "out").exists()


def test_read_batch_file_keeps_paths_relative_to_the_file(tmp_path):
    p = _write(tmp_path, "asi_batch: 1\nbase: small.yaml\nvariants: [{plan: small.yaml, name: x}]\n")
    bf = read_batch_file(p)
    assert bf.variants[0].plan == tmp_path / "small.yaml" and bf.runs == 100
    with pytest.raises(BatchFileError):
        read_batch_file(tmp_path / "absent.yaml")


# ---------------------------------------------------------------------- interruption
def _kill_batch_file(tmp_path: Path) -> Path:
    # dt = 0.01 makes each run long enough (a few thousand steps: armed response after 20 s) to kill the
    # batch in the middle
    return _write(
        tmp_path,
        """asi_batch: 1
base: small.yaml
runs: 12
shooter: greedy
sim: {dt: 0.01, response_time: 20}
variants:
  - name: open
  - name: wing
    elements: [{kind: wing_wall, at: [10, 5.6], length: 1.5, angle: 0}]
""",
    )


def _count(db: Path) -> int:
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
            return con.execute("SELECT COUNT(*) FROM run").fetchone()[0]
    except sqlite3.Error:
        return 0


@pytest.mark.slow
def test_sigkill_halfway_then_rerun_equals_an_uninterrupted_run(tmp_path, run_cli):
    bf = _kill_batch_file(tmp_path)
    cmd = [sys.executable, "-m", "asi_design", "batch", str(bf), "--jobs", "1", "--block", "2", "--quiet"]
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[2]))
    killed = tmp_path / "killed"
    proc = subprocess.Popen(cmd + ["--out", str(killed)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    db = killed / "runs.sqlite"
    deadline = time.monotonic() + 120
    n = 0
    while time.monotonic() < deadline and proc.poll() is None:
        n = _count(db) if db.exists() else 0
        if 4 <= n <= 16:
            break
        time.sleep(0.01)
    assert proc.poll() is None, f"batch finished before it could be killed ({n} runs stored)"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    partial = _count(db)
    assert 0 < partial < 24 and partial % 2 == 0  # whole blocks only
    assert not (killed / "results.json").exists()

    # the same command again (in this process, to spare a second interpreter start), then uninterrupted
    resumed = run_cli(*cmd[3:-1], "--out", killed)
    assert resumed.code == 0, resumed.err
    assert f"resuming {db}: {partial} of 24 runs already stored" in resumed.err
    assert f"{24 - partial} new runs" in resumed.err
    fresh = run_cli(*cmd[3:], "--out", tmp_path / "fresh")
    assert fresh.code == 0, fresh.err
    assert _count(db) == 24
    assert (killed / "runs.csv").read_bytes() == (tmp_path / "fresh" / "runs.csv").read_bytes()
    a, b = (json.loads((d / "results.json").read_text()) for d in (killed, tmp_path / "fresh"))
    assert a.pop("command") != b.pop("command")  # each folder remembers the command that made it
    assert a == b
    with open(killed / "runs.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 24 and len({r["evacuation_rate"] for r in rows}) > 1


def test_the_progress_bar_moves_within_a_block(tmp_path, small_plan, monkeypatch):
    """One block of 40 runs in this process: the bar shows the runs as the incident advances, not
    0 then 40 (and ends at every run of the batch)."""
    import asi_design.runs.execute as ex

    shown: list[int] = []
    real = ex.tqdm

    class Recording(real):  # the real bar, drawn nowhere, remembering what it showed
        def refresh(self, *a, **k):
            shown.append(self.n)
            return super().refresh(*a, **k)

    batch = dataclasses.replace(_batch(small_plan, runs=40, block=40), variants=_batch(small_plan).variants[:1])
    with open(os.devnull, "w") as nowhere, RunStore(tmp_path / "p.sqlite") as store:
        monkeypatch.setattr(ex, "tqdm", lambda *a, **k: Recording(*a, **{**k, "file": nowhere}))
        store.open_batch(batch.config())
        run_batch(batch, store, progress=True, jobs=1)
    inside = sorted({n for n in shown if 0 < n < 40})
    assert len(inside) >= 4, shown  # at least every ten runs
    assert shown[-1] == 40
