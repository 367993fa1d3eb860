"""Occupants' trajectories recorded in the kernel: they change nothing else, nor depend on batching."""

from __future__ import annotations

import numpy as np
import pytest

from asi_design.shooters import get_shooter
from asi_design.sim import SimConfig, Simulator, kernel, run_episodes
from asi_design.sim import _state as ks
from asi_design.sim.records import OCCUPANT_STATES
from asi_design.world.build import build_world
from tests.conftest import build_small_plan

EVERY = 5  # frames every 0.5 s, as a batch keeps them


@pytest.fixture(scope="module")
def world():
    return build_world(build_small_plan())


@pytest.fixture(scope="module")
def cfg():
    return SimConfig.preset("default", trajectory_every=EVERY, occupants=30, time_cap=60.0, response_time=50.0)


def test_state_codes_are_the_kernels():
    assert [
        OCCUPANT_STATES.index(n) for n in ("in_building", "sheltered", "evacuated", "harmed", "harmed_sheltered")
    ] == [ks.ST_ACTIVE, ks.ST_SHELTERED, ks.ST_EVACUATED, ks.ST_HARMED, ks.ST_HARMED_SHELTERED]


def test_recording_changes_no_number_and_not_with_batching(world, cfg):
    shooter = get_shooter("greedy")
    plain = run_episodes(world, shooter, n_runs=8, seed=3, config=cfg)
    rec = run_episodes(world, shooter, n_runs=8, seed=3, config=cfg, trajectories=3, n_envs=2)
    assert [r.to_dict() for r in rec] == [r.to_dict() for r in plain]
    assert [r.occupant_trajectory is not None for r in rec] == [True] * 3 + [False] * 5
    # runs 2.. in another block, threaded, four envs wide: run 2's frames are the same to the bit
    split = run_episodes(
        world, shooter, n_runs=4, seed=3, config=cfg, trajectories=3, first_run=2, n_envs=4, parallel=True
    )
    a, b = rec[2].occupant_trajectory, split[0].occupant_trajectory
    assert split[1].occupant_trajectory is None
    assert a.x.tobytes() == b.x.tobytes() and a.y.tobytes() == b.y.tobytes() and a.state.tobytes() == b.state.tobytes()


def test_frames_agree_with_the_record(world, cfg):
    recs = run_episodes(world, get_shooter("greedy"), n_runs=6, seed=5, config=cfg, trajectories=6)
    assert sum(r.harmed for r in recs) > 0 and sum(r.evacuated for r in recs) > 0
    for r in recs:
        t = r.occupant_trajectory
        assert t.run_index == r.run_index and t.frame_dt == pytest.approx(0.5)
        assert (t.frames, t.occupants) == (r.steps // EVERY + 1, r.occupants)
        if r.steps % EVERY == 0:  # the incident ended on a frame: its last frame is the record's outcome
            assert t.counts() == {
                "evacuated": r.evacuated,
                "harmed": r.harmed,
                "sheltered": r.sheltered,
                "in_building": r.in_building,
            }
        assert (t.state[0] == 0).all()  # everybody starts in the building
        # nobody comes back: once out of state 0, never in it again
        left = np.logical_or.accumulate(t.state != 0, axis=0)
        assert not (left & (t.state == 0)).any()
        # the evacuees out by each frame are those the record's evacuation times say
        out = (t.state == 2).sum(axis=1)
        times = np.asarray(r.evacuation_times)
        assert out.tolist() == [int((times <= k * t.frame_dt + 1e-9).sum()) for k in range(t.frames)]
        harms = np.asarray(r.harm_times)
        assert np.isin(t.state, (3, 4)).sum(axis=1).tolist() == [
            int((harms <= k * t.frame_dt + 1e-9).sum()) for k in range(t.frames)
        ]
        # the harmed lie where the record says they were harmed
        harmed = np.isin(t.state[-1], (3, 4))
        got = sorted(zip(t.x[-1, harmed].round(3).tolist(), t.y[-1, harmed].round(3).tolist()))
        by_last = [p for p, when in zip(r.harm_positions, harms) if when <= (t.frames - 1) * t.frame_dt + 1e-9]
        assert np.allclose(np.reshape(got, (-1, 2)), np.reshape(sorted(by_last), (-1, 2)), atol=1e-3)
        # nobody walks faster than the fastest occupant may
        step = np.hypot(np.diff(t.x, axis=0), np.diff(t.y, axis=0)) / t.frame_dt
        assert step.max() <= cfg.speed_max * (1 + 1e-4)
        assert step[(t.state[1:] == 0)].max() > 0.5  # and people did walk
    assert any(r.steps % EVERY == 0 for r in recs) and any(r.steps % EVERY for r in recs)  # both cases seen


def test_off_allocates_nothing(world, cfg):
    sim = Simulator(world, config=cfg, n_envs=3, seed=0, max_episodes=5)
    assert sim._occ_st.size == 0 and sim._occ_xy.size == 0
    assert sim._step_fn is kernel.step_all_serial  # the build with the recording compiled out
    assert (
        Simulator(world, config=cfg, n_envs=3, max_episodes=5, trajectories=1)._step_fn
        is kernel.step_all_serial_recording
    )
    endless = Simulator(world, config=cfg, n_envs=2, seed=0, trajectories=10)  # training: no episode count
    assert endless._occ_st.shape[0] == 0
    some = Simulator(world, config=cfg, n_envs=2, seed=0, max_episodes=6, first_episode=4, trajectories=5)
    assert some._occ_st.shape[:2] == (1, cfg.cap_steps // EVERY + 1)  # episode 4 only
