"""asi_design.runs.store on real SQLite files, including a writer killed with SIGKILL and resumed."""

from __future__ import annotations

import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from asi_design.core.canonical import canonical_json, config_hash
from asi_design.core.errors import AsiDesignError, StoreError
from asi_design.runs.store import APPLICATION_ID, SCHEMA_VERSION, RunStore

CONFIG = {"command": "study exits", "runs": 10, "preset": "paper", "seed": 1234}


def _row(variant: str, i: int) -> dict:
    """A deterministic run: what the simulator would hand over for (variant, i)."""
    rng = np.random.default_rng([sum(map(ord, variant)), i])
    harm = float(rng.integers(0, 100)) / 100
    return {
        "run_index": i,
        "seed": 1000 * len(variant) + i,
        "metrics": {
            "harm_rate": harm,
            "evacuation_rate": round(1 - harm - 0.1, 2),
            "time_to_first_harm": float("nan") if harm == 0 else float(rng.uniform(1, 30)),
        },
        "record": {"shooter_path": rng.normal(size=(40, 2)).round(3), "harmed": rng.integers(0, 100, 5)},
    }


def _open(path, variants=("base", "blocked-1"), **kw) -> RunStore:
    store = RunStore(path, **kw)
    store.open_batch(CONFIG, command="study")
    for v in variants:
        store.add_variant(v, config={"variant": v, **CONFIG}, plan_fingerprint=f"fp-{v}")
    return store


def test_round_trip_order_and_missing(tmp_path):
    with _open(tmp_path / "runs.db") as store:
        assert store.add_runs("base", [_row("base", i) for i in (4, 0, 2)]) == 3
        assert store.done_runs("base") == {0, 2, 4}
        assert store.missing_runs("base", 6) == [1, 3, 5]
        assert store.missing_runs("blocked-1", 3) == [0, 1, 2]
        runs = store.runs("base")
        assert [r["run_index"] for r in runs] == [0, 2, 4]
        want = json.loads(canonical_json(_row("base", 2)))
        assert runs[1]["metrics"] == want["metrics"] and runs[1]["record"] == want["record"]
        assert runs[1]["seed"] == 4002 and runs[1]["version"]
        assert runs[1]["config_hash"] == config_hash({"variant": "base", **CONFIG})
        assert "record" not in store.runs("base", records=False)[0]
        assert store.metric("base", "harm_rate") == [r["metrics"]["harm_rate"] for r in runs]
        assert [v["name"] for v in store.variants()] == ["base", "blocked-1"]
        assert store.batch()["config"] == CONFIG
    with pytest.raises(StoreError, match="closed"):
        store.done_runs("base")


def test_nan_is_stored_as_null_and_numpy_as_plain_json(tmp_path):
    with _open(tmp_path / "runs.db") as store:
        store.add_runs(
            "base",
            [
                {
                    "run_index": np.int64(0),
                    "seed": np.uint32(7),
                    "metrics": {"harm_rate": np.float32(0.25), "ttfh": math.nan, "n": np.int16(3)},
                    "record": {"path": np.array([[0.0, 1.0], [math.inf, 2.0]])},
                }
            ],
        )
        run = store.runs("base")[0]
        assert run["metrics"] == {"harm_rate": 0.25, "ttfh": None, "n": 3}
        assert run["record"] == {"path": [[0.0, 1.0], [None, 2.0]]}
    db = sqlite3.connect(tmp_path / "runs.db")
    kinds = db.execute("SELECT typeof(metrics), typeof(record), typeof(seed) FROM run").fetchone()
    assert kinds == ("text", "text", "integer")  # JSON text, never a pickled blob
    db.close()


def test_duplicates_identical_ok_conflicting_refused(tmp_path):
    with _open(tmp_path / "runs.db", chunk_size=4) as store:
        assert store.add_runs("base", [_row("base", i) for i in range(6)]) == 6
        resent = [_row("base", 4), _row("base", 5), _row("base", 6)]
        assert store.add_runs("base", resent) == 1  # a resumed worker resending its last chunk
        same_numbers = _row("base", 1)
        same_numbers["metrics"]["harm_rate"] = int(same_numbers["metrics"]["harm_rate"] * 100) / 100
        assert store.add_runs("base", [same_numbers]) == 0

        bad = _row("base", 3)
        bad["metrics"]["harm_rate"] += 0.01
        with pytest.raises(StoreError, match=r"runs\.db: variant 'base': run 3 .*different metrics"):
            store.add_runs("base", [_row("base", 7), bad])
        assert store.done_runs("base") == set(range(7))  # run 7 rolled back with its chunk
        assert store.runs("base")[3]["metrics"] == json.loads(canonical_json(_row("base", 3)["metrics"]))

        with pytest.raises(StoreError, match="different seed"):
            store.add_runs("base", [{**_row("base", 0), "seed": 99}])


def test_bad_rows_and_unknown_variant(tmp_path):
    with _open(tmp_path / "runs.db") as store:
        with pytest.raises(StoreError, match="unknown variant 'nope'"):
            store.add_runs("nope", [_row("nope", 0)])
        with pytest.raises(StoreError, match="run_index must be an integer"):
            store.add_runs("base", [{**_row("base", 0), "run_index": 1.5}])
        with pytest.raises(StoreError, match="run_index must be >= 0"):
            store.add_runs("base", [{**_row("base", 0), "run_index": -1}])
        with pytest.raises(StoreError, match="fit 64 bits"):
            store.add_runs("base", [{**_row("base", 0), "seed": 2**64}])
        with pytest.raises(StoreError, match="cannot store a object"):
            store.add_runs("base", [{**_row("base", 0), "record": {"x": object()}}])
        with pytest.raises(StoreError, match="metrics must be a mapping"):
            store.add_runs("base", [{**_row("base", 0), "metrics": [1, 2]}])
        assert store.count() == 0


def test_batch_config_is_guarded(tmp_path):
    path = tmp_path / "runs.db"
    with _open(path) as store:
        store.add_runs("base", [_row("base", 0)])
    with RunStore(path) as store:
        info = store.open_batch(dict(reversed(list(CONFIG.items()))))  # same config, other key order
        assert info.resumed and info.command == "study" and store.count() == 1
        other = {**CONFIG, "runs": 11}
        with pytest.raises(StoreError) as err:
            store.open_batch(other)
        msg = str(err.value)
        assert msg.startswith(f"{path}: made for a different configuration") and "\n" not in msg
        assert isinstance(err.value, AsiDesignError) and err.value.exit_code == 6
        assert store.count() == 1
        info = store.open_batch(other, restart=True)
        assert not info.resumed and store.count() == 0 and store.variants() == []
        assert store.batch()["config_hash"] == config_hash(other)


def test_variant_rules(tmp_path):
    with RunStore(tmp_path / "runs.db") as store:
        with pytest.raises(StoreError, match="open_batch"):
            store.add_variant("base", config={})
        store.open_batch(CONFIG)
        h = store.add_variant("base", config={"a": 1}, plan_fingerprint="x")
        assert store.add_variant("base", config={"a": 1}, plan_fingerprint="x") == h
        with pytest.raises(StoreError, match="'base' is already stored"):
            store.add_variant("base", config={"a": 2}, plan_fingerprint="x")
        with pytest.raises(StoreError, match="'base' is already stored"):
            store.add_variant("base", config={"a": 1}, plan_fingerprint="y")


def test_schema_version_wal_and_newer_schema(tmp_path):
    path = tmp_path / "runs.db"
    _open(path).close()
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert db.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type='table'")} == {
        "batch",
        "variant",
        "run",
        "trajectory",
    }  # trajectory: occupants of --trajectories runs, empty without
    db.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    db.close()
    with pytest.raises(StoreError, match=r"runs\.db: run store schema 2 is newer"):
        RunStore(path)


def test_unusable_files_name_the_file(tmp_path):
    text = tmp_path / "notes.db"
    text.write_text("not a database at all\n")
    with pytest.raises(StoreError, match=r"notes\.db: not an SQLite database"):
        RunStore(text)
    assert text.read_text() == "not a database at all\n"

    garbage = tmp_path / "garbage.db"
    garbage.write_bytes(b"SQLite format 3\x00" + bytes(range(256)) * 20)
    with pytest.raises(StoreError, match=r"garbage\.db: not a readable SQLite run store"):
        RunStore(garbage)

    foreign = tmp_path / "foreign.db"
    db = sqlite3.connect(foreign)
    db.execute("CREATE TABLE t (x)")
    db.commit()
    db.close()
    with pytest.raises(StoreError, match=r"foreign\.db: an SQLite database but not an asi-design run store"):
        RunStore(foreign)
    db = sqlite3.connect(foreign)
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "delete"  # refused untouched
    db.close()

    with pytest.raises(StoreError, match="is a directory"):
        RunStore(tmp_path)
    with pytest.raises(StoreError, match="run store not found"):
        RunStore(tmp_path / "missing.db", create=False)
    with pytest.raises(StoreError, match="does not exist"):
        RunStore(tmp_path / "no" / "such.db")
    assert not (tmp_path / "missing.db").exists()


def test_damage_is_detected(tmp_path):
    path = tmp_path / "runs.db"
    with _open(path, chunk_size=50) as store:
        store.add_runs("base", [_row("base", i) for i in range(300)])
    data = bytearray(path.read_bytes())
    page = 4096
    assert len(data) > 6 * page
    data[3 * page : 5 * page] = b"\xff" * (2 * page)  # overwrite b-tree pages by hand
    path.write_bytes(bytes(data))
    with pytest.raises(StoreError, match=r"runs\.db: ") as err, RunStore(path) as store:
        store.check()
        store.runs("base")
    assert "\n" not in str(err.value)


def test_to_csv_is_deterministic(tmp_path):
    with _open(tmp_path / "runs.db") as store:
        store.add_runs("blocked-1", [_row("blocked-1", i) for i in (1, 0)])
        store.add_runs("base", [_row("base", 0)])
        store.to_csv(tmp_path / "a.csv")
        store.to_csv(tmp_path / "b.csv")
        with pytest.raises(StoreError, match="does not exist"):
            store.to_csv(tmp_path / "nope" / "x.csv")
    lines = (tmp_path / "a.csv").read_text().splitlines()
    assert lines[0] == "variant,run_index,seed,evacuation_rate,harm_rate,time_to_first_harm"
    assert [ln.split(",")[:3] for ln in lines[1:]] == [
        ["base", "0", "4000"],
        ["blocked-1", "0", "9000"],
        ["blocked-1", "1", "9001"],
    ]
    r = _row("blocked-1", 1)["metrics"]
    assert lines[3].split(",")[4] == repr(r["harm_rate"])
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    assert not list(tmp_path.glob(".a.*"))  # no temporary left behind


# -- a writer killed with SIGKILL ----------------------------------------------------------------

N_RUNS = 150
CHUNK = 7
WRITER = textwrap.dedent("""
    import sys, time
    sys.path.insert(0, {tests!r})
    from test_store import CHUNK, N_RUNS, _open, _row

    path, slow = sys.argv[1], sys.argv[2] == "slow"

    def rows(variant, todo):
        for i in todo:
            if slow:
                time.sleep(0.001)
            yield _row(variant, i)

    class SlowCommit:  # the real connection, pausing after the INSERTs: kills land mid-transaction

        def __init__(self, db):
            self._db = db

        def __getattr__(self, name):
            return getattr(self._db, name)

        def executemany(self, *args):
            cur = self._db.executemany(*args)
            assert self._db.in_transaction
            time.sleep(0.01)
            return cur

    store = _open(path, chunk_size=CHUNK)
    if slow:
        store._db = SlowCommit(store._db)
    added = 0
    for variant in ("base", "blocked-1"):
        added += store.add_runs(variant, rows(variant, store.missing_runs(variant, N_RUNS)))
    store.close()
    print(added)
""")


def _table(path):
    db = sqlite3.connect(path)
    try:
        return {
            "batch": db.execute("SELECT key, value FROM batch WHERE key != 'created' ORDER BY key").fetchall(),
            "variant": db.execute("SELECT * FROM variant ORDER BY rowid").fetchall(),
            "run": db.execute(
                "SELECT variant, run_index, seed, metrics, record, config_hash, version "
                "FROM run ORDER BY variant, run_index"
            ).fetchall(),
        }
    finally:
        db.close()


def _writer(tmp_path, path, mode, **kw):
    script = tmp_path / "writer.py"
    script.write_text(WRITER.format(tests=os.path.dirname(__file__)))
    return subprocess.Popen(
        [sys.executable, str(script), str(path), mode], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw
    )


@pytest.mark.slow
def test_sigkill_mid_batch_leaves_whole_runs_and_resumes_exactly(tmp_path):
    killed = tmp_path / "killed.db"
    proc = _writer(tmp_path, killed, "slow")
    deadline = time.monotonic() + 60
    seen = 0
    while seen < 4 * CHUNK:
        assert proc.poll() is None, proc.stderr.read()
        assert time.monotonic() < deadline, "writer made no progress"
        time.sleep(0.01)
        if killed.exists():
            try:
                with RunStore(killed, create=False) as reader:  # WAL: reading while it writes
                    seen = reader.count()
            except StoreError:
                seen = 0  # caught between file creation and schema commit
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    proc.stdout.close()
    proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL

    with RunStore(killed, create=False) as store:
        store.check()
        counts = {v: store.count(v) for v in ("base", "blocked-1")}
        assert 0 < sum(counts.values()) < 2 * N_RUNS  # really killed mid-batch
        for variant, n in counts.items():
            assert n == N_RUNS or n % CHUNK == 0  # only whole transactions
            runs = store.runs(variant)
            assert [r["run_index"] for r in runs] == list(range(n))
            for r in runs:  # each stored run is complete and exactly what was sent
                want = json.loads(canonical_json(_row(variant, r["run_index"])))
                assert (r["seed"], r["metrics"], r["record"]) == (want["seed"], want["metrics"], want["record"])
        done_before = sum(counts.values())

    resumed = _writer(tmp_path, killed, "fast")
    out, err = resumed.communicate(timeout=60)
    assert resumed.returncode == 0, err
    assert int(out) == 2 * N_RUNS - done_before  # nothing repeated, nothing lost

    clean = tmp_path / "clean.db"
    fresh = _writer(tmp_path, clean, "fast")
    out, err = fresh.communicate(timeout=60)
    assert fresh.returncode == 0, err
    assert int(out) == 2 * N_RUNS

    assert _table(killed) == _table(clean)
    assert len(_table(clean)["run"]) == 2 * N_RUNS
    with RunStore(killed) as a, RunStore(clean) as b:
        a.to_csv(tmp_path / "killed.csv")
        b.to_csv(tmp_path / "clean.csv")
    assert (tmp_path / "killed.csv").read_bytes() == (tmp_path / "clean.csv").read_bytes()
