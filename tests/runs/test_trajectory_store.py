"""Occupants' trajectories in the run store (real SQLite): round trip, resume, restart, damage."""

from __future__ import annotations

import sqlite3
import zlib

import numpy as np
import pytest

from asi_design.core.errors import StoreError
from asi_design.runs.store import RunStore
from asi_design.sim.records import OccupantTrajectory

CONFIG = {"command": "evaluate", "runs": 4, "seed": 1}


def _traj(i: int, frames: int = 61, n: int = 7) -> OccupantTrajectory:
    rng = np.random.default_rng(i)
    state = np.zeros((frames, n), np.int8)
    for j in range(n):  # each leaves play at some frame, into some state
        state[rng.integers(1, frames) :, j] = rng.integers(1, 5)
    return OccupantTrajectory(
        run_index=i,
        frame_dt=0.5,
        x=rng.uniform(0, 40, (frames, n)).astype(np.float32),
        y=rng.uniform(0, 20, (frames, n)).astype(np.float32),
        state=state,
    )


def _row(i: int, traj: bool) -> dict:
    row = {"run_index": i, "seed": 100 + i, "metrics": {"harm_rate": 0.1 * i}, "record": {"steps": 300 + i}}
    if traj:
        row["trajectory"] = _traj(i)
    return row


def _open(path) -> RunStore:
    store = RunStore(path)
    store.open_batch(CONFIG, command="evaluate")
    store.add_variant("office", config={"v": 1})
    return store


def test_round_trip_is_exact_and_compact(tmp_path):
    with _open(tmp_path / "runs.sqlite") as store:
        assert store.add_runs("office", [_row(i, i < 2) for i in range(4)]) == 4
        assert store.trajectory_runs("office") == {0, 1}
        got = store.trajectories("office")
        assert sorted(got) == [0, 1] and list(store.trajectories("office", [1])) == [1]
        for i, t in got.items():
            want = _traj(i)
            assert t.run_index == i and t.frame_dt == 0.5 and (t.frames, t.occupants) == (61, 7)
            assert t.x.dtype == np.float32 and t.state.dtype == np.int8
            assert np.array_equal(t.x, want.x) and np.array_equal(t.y, want.y) and np.array_equal(t.state, want.state)
        # the run rows are as without trajectories; re-adding the same runs is a no-op
        assert [r["metrics"] for r in store.runs("office")] == [{"harm_rate": 0.1 * i} for i in range(4)]
        assert store.add_runs("office", [_row(i, True) for i in range(2)]) == 0
    db = sqlite3.connect(tmp_path / "runs.sqlite")
    xy, st, frames, n = db.execute("SELECT xy, state, frames, occupants FROM trajectory WHERE run_index = 0").fetchone()
    assert (frames, n) == (61, 7)
    assert len(zlib.decompress(xy)) == 61 * 7 * 2 * 4 and len(zlib.decompress(st)) == 61 * 7  # float32, int8 blobs
    db.close()


def test_missing_runs_ask_for_trajectories_and_resume_fills_them(tmp_path):
    with _open(tmp_path / "runs.sqlite") as store:
        store.add_runs("office", [_row(i, False) for i in range(4)])
        assert store.missing_runs("office", 4) == []
        assert store.missing_runs("office", 4, trajectories=2) == [0, 1]  # stored, but without their occupants
        assert store.missing_runs("office", 6, trajectories=2) == [0, 1, 4, 5]
        assert store.add_runs("office", [_row(i, True) for i in (0, 1)]) == 0  # the same runs, recorded this time
        assert store.missing_runs("office", 4, trajectories=2) == [] and store.trajectory_runs("office") == {0, 1}
        store.open_batch({**CONFIG, "runs": 5}, restart=True)  # start over: the trajectories go with the runs
        assert store.trajectory_runs("office") == set() and store.count() == 0


def test_a_store_from_before_the_table_gets_it(tmp_path):
    path = tmp_path / "runs.sqlite"
    with _open(path) as store:
        store.add_runs("office", [_row(0, False)])
    db = sqlite3.connect(path)
    db.execute("DROP TABLE trajectory")
    db.commit()
    db.close()
    with RunStore(path, create=False) as store:
        assert store.trajectories("office") == {}
        assert store.add_runs("office", [_row(1, True)]) == 1 and store.trajectory_runs("office") == {1}


def test_bad_and_damaged_trajectories_are_refused(tmp_path):
    with _open(tmp_path / "runs.sqlite") as store:
        with pytest.raises(StoreError, match="trajectory must be an OccupantTrajectory"):
            store.add_runs("office", [{**_row(0, False), "trajectory": [[1, 2]]}])
        bad = _traj(1)
        with pytest.raises(StoreError, match="disagree in shape"):
            store.add_runs(
                "office",
                [
                    {
                        **_row(1, False),
                        "trajectory": OccupantTrajectory(
                            run_index=1, frame_dt=0.5, x=bad.x, y=bad.y, state=bad.state[:-1]
                        ),
                    }
                ],
            )
        assert store.count() == 0  # nothing half-written
        store.add_runs("office", [_row(2, True)])
    db = sqlite3.connect(tmp_path / "runs.sqlite")
    db.execute("UPDATE trajectory SET xy = ? WHERE run_index = 2", (zlib.compress(b"\0" * 12),))
    db.commit()
    db.close()
    with RunStore(tmp_path / "runs.sqlite") as store, pytest.raises(StoreError, match="run 2: damaged trajectory"):
        store.trajectories("office")
