"""Same seed -> same records; different seeds differ; episode k does not depend on batching."""

from __future__ import annotations

import json

import numpy as np
import pytest

from asi_design.shooters import get_shooter
from asi_design.sim import SimConfig, Simulator, run_episodes
from asi_design.world.ascii import demo_office


@pytest.fixture(scope="module")
def office():
    return demo_office(cell=0.5, occupants=60)


def _dicts(recs):
    return [json.dumps(r.to_dict(), sort_keys=True) for r in recs]


@pytest.mark.parametrize("shooter", ["greedy", "random", "oracle"])
def test_records_do_not_depend_on_the_batch_width(office, shooter):
    cfg = SimConfig(time_cap=60.0)
    ref = _dicts(run_episodes(office, get_shooter(shooter), n_runs=10, seed=7, config=cfg, n_envs=1))
    assert [json.loads(d)["run_index"] for d in ref] == list(range(10))
    for E, parallel in ((3, False), (10, True)):  # both kernel builds
        got = run_episodes(office, get_shooter(shooter), n_runs=10, seed=7, config=cfg, n_envs=E, parallel=parallel)
        assert _dicts(got) == ref


def test_same_seed_same_records_and_different_seeds_differ(office):
    cfg = SimConfig(time_cap=60.0)
    a = run_episodes(office, get_shooter("greedy"), n_runs=6, seed=1, config=cfg)
    b = run_episodes(office, get_shooter("greedy"), n_runs=6, seed=1, config=cfg)
    c = run_episodes(office, get_shooter("greedy"), n_runs=6, seed=2, config=cfg)
    assert _dicts(a) == _dicts(b)
    assert all(x != y for x, y in zip(_dicts(a), _dicts(c)))
    assert len({r.episode_key for r in a}) == 6
    assert [r.harmed for r in a] != [r.harmed for r in c] or [r.steps for r in a] != [r.steps for r in c]


def test_a_resumed_batch_continues_where_it_stopped(office):
    cfg = SimConfig(time_cap=60.0)
    full = _dicts(run_episodes(office, get_shooter("greedy"), n_runs=8, seed=3, config=cfg, n_envs=4))
    tail = _dicts(run_episodes(office, get_shooter("greedy"), n_runs=3, seed=3, config=cfg, n_envs=2, first_run=5))
    assert tail == full[5:]


def test_auto_reset_keeps_every_env_busy_and_counts_episodes(office):
    sim = Simulator(office, config=SimConfig(time_cap=5.0), n_envs=4, seed=0)
    sim.reset()
    for _ in range(50):  # every episode is truncated at exactly 50 steps (or ends earlier)
        obs, _, _te, _tr = sim.step(np.full(4, 3))
    recs = sim.pop_records()
    assert len(recs) == sim.episodes_finished >= 4
    idx = [r.run_index for r in recs]
    assert len(set(idx)) == len(idx) and set(range(4)) <= set(idx)
    assert sim.alive.all() and obs.dtype == np.float32 and np.isfinite(obs).all()
    assert (sim.episode_index >= 4).all() and (sim.episode_index % 4 == np.arange(4)).all()


def test_max_episodes_stops_handing_out_work(office):
    sim = Simulator(office, config=SimConfig(time_cap=2.0), n_envs=3, seed=0, max_episodes=4)
    sim.reset()
    for _ in range(100):
        sim.step(np.zeros(3, np.int64))
    assert sim.episodes_finished == 4 and not sim.alive.any()
    assert sorted(r.run_index for r in sim.pop_records()) == [0, 1, 2, 3]


def test_several_layouts_in_one_pool(office):
    small = demo_office(cell=0.5, occupants=10)
    recs = run_episodes(
        [office, small], get_shooter("random"), n_runs=20, seed=0, config=SimConfig(time_cap=10.0), n_envs=5
    )
    assert {r.layout for r in recs} == {0, 1}
    assert all(r.occupants == (60 if r.layout == 0 else 10) for r in recs)
