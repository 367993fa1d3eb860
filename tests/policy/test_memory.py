"""The shooter's visit memory: an egocentric patch of how recently it stood in each 3 m cell."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from asi_design.policy.memory import STAIR_VALUES, MemoryMap, VisitMemory


def _world(x, y, h, dt=0.1):
    return SimpleNamespace(
        shooter=np.array([[x, y, h]], float),
        layout=np.array([0]),
        pool=SimpleNamespace(lay_f=np.array([[0.25, 0.0, 0.0, 4.0]])),
        config=SimpleNamespace(dt=dt),
    )


def test_the_patch_fades_behind_the_shooter_and_turns_with_its_heading():
    spec = MemoryMap(size=3, cell=3.0, fade=60.0)
    mem = VisitMemory(spec, 1)
    f = mem.features(_world(4.5, 4.5, 0.0), np.array([0])).reshape(3, 3)
    assert f[1, 1] == 1.0 and f.sum() == 1.0  # only where it stands
    # 3 m ahead (+x, heading 0), 10 steps (1 s) later: the cell it left is now behind it (row 2)
    f = mem.features(_world(7.5, 4.5, 0.0), np.array([10])).reshape(3, 3)
    assert f[1, 1] == 1.0 and f[2, 1] == pytest.approx(1 - 1.0 / 60.0) and f.sum() == pytest.approx(2 - 1 / 60)
    # facing +y now: the cell at -x is on its left (column 0)
    f = mem.features(_world(7.5, 4.5, math.pi / 2), np.array([20])).reshape(3, 3)
    assert f[1, 0] == pytest.approx(1 - 2.0 / 60.0) and f[2, 1] == 0.0
    # forgotten after the fade, cleared when an episode begins
    f = mem.features(_world(7.5, 4.5, 0.0), np.array([20 + 600])).reshape(3, 3)
    assert f[2, 1] == 0.0 and f[1, 1] == 1.0
    f = mem.features(_world(4.5, 4.5, 0.0), np.array([0])).reshape(3, 3)
    assert f.sum() == 1.0


def test_outside_the_layout_is_never_visited():
    mem = VisitMemory(MemoryMap(size=5, cell=3.0, extent=4), 1)
    f = mem.features(_world(1.0, 1.0, 0.0), np.array([0])).reshape(5, 5)
    assert f[2, 2] == 1.0 and f.sum() == 1.0  # the patch reaches past the origin: zeros there, no wrap-around


def test_the_training_wrapper_appends_the_same_features_the_simulator_state_gives():
    from asi_design.policy.config import TrainConfig
    from asi_design.policy.train import training_sim_config, training_worlds
    from asi_design.policy.vecenv import MemoryVecEnv, ShooterVecEnv

    venv = ShooterVecEnv(training_worlds(2), n_envs=4, seed=1, config=training_sim_config(TrainConfig()))
    env = MemoryVecEnv(venv, MemoryMap())
    obs = env.reset()
    assert obs.shape == (4, venv.observation_space.shape[0] + 25)
    twin = VisitMemory(MemoryMap(), 4)
    rng = np.random.default_rng(0)
    for t in range(40):
        state = venv.sim.policy_state
        assert np.array_equal(obs[:, -25:], twin.features(state.world, state.episode_step)), t
        env.step_async(rng.integers(0, 5, 4))
        obs = env.step_wait()[0]
    assert obs[:, -25:].max() == 1.0 and (obs[:, -25:] > 0).sum() > 4  # it walked: more than its own cell


def test_a_model_with_memory_plays_whole_incidents_in_the_simulator_the_same_in_any_batch():
    from asi_design.policy.train import training_worlds
    from asi_design.shooters.ppo import PPOShooter
    from asi_design.sim import SimConfig, run_episodes
    from tests.policy._models import random_model

    model = random_model(MemoryMap(), seed=5)
    world = training_worlds(1)[0]
    cfg = SimConfig.preset("default", response_time=30.0)
    a = run_episodes(world, PPOShooter(model), n_runs=6, seed=2, config=cfg)
    b = run_episodes(world, PPOShooter(model), n_runs=6, seed=2, config=cfg, n_envs=2)
    assert [r.to_dict() for r in a] == [r.to_dict() for r in b]
    assert PPOShooter(model).frame_dim == SimConfig().obs_dim


def _sight_world(x, y, h):
    from asi_design.sim import SimConfig

    w = _world(x, y, h)
    w.config = SimConfig()
    return w


def _obs(hits: dict[int, float], *, since_harm: float = 0.5):
    """A sensor observation with an occupant on rays ``k`` at ``d`` metres (the rest miss)."""
    from asi_design.sim import SimConfig
    from asi_design.sim.config import RAY_VALUES

    cfg = SimConfig()
    o = np.zeros((1, cfg.obs_dim), np.float32)
    for k in range(cfg.n_rays):
        b = k * RAY_VALUES
        if k in hits:
            o[0, b + 2], o[0, b + 4] = 1.0, hits[k] / cfg.ray_length
        else:
            o[0, b + 3], o[0, b + 4] = 1.0, 1.0
    o[0, cfg.n_rays * RAY_VALUES] = since_harm
    return o


def test_the_sight_memory_keeps_the_nearest_occupant_seen_in_the_shooters_frame_and_forgets_it():
    from asi_design.sim import SimConfig

    spec = MemoryMap(visits=False, sight=True)
    assert spec.dim == 5 and list(spec.low) == [-1, -1, 0, 0, 0]
    mem = VisitMemory(spec, 1)
    angles = SimConfig().ray_angles_deg
    far = max(range(len(angles)), key=lambda k: angles[k])  # the leftmost ray
    # seen straight ahead 8 m (and someone farther on the leftmost ray): the nearer is kept
    f = mem.features(_sight_world(10.0, 10.0, 0.0), np.array([0]), _obs({0: 8.0, far: 15.0}))[0]
    assert f == pytest.approx([0.4, 0.0, 0.4, 1.0, 1.0], abs=1e-6)
    # 5 s later, nobody in sight, the shooter 4 m on and facing +y: the point is 4 m to its right
    f = mem.features(_sight_world(14.0, 10.0, math.pi / 2), np.array([50]), _obs({}))[0]
    assert f == pytest.approx([0.0, 0.2, 0.2, 1 - 5.0 / 30.0, 1.0], abs=1e-6)
    # a harm with nobody in sight forgets it; a new episode starts with nothing remembered
    f = mem.features(_sight_world(14.0, 10.0, math.pi / 2), np.array([51]), _obs({}, since_harm=0.0))[0]
    assert list(f) == [0.0] * 5
    mem.features(_sight_world(10.0, 10.0, 0.0), np.array([60]), _obs({0: 2.0}))
    f = mem.features(_sight_world(10.0, 10.0, 0.0), np.array([0]), _obs({}))[0]
    assert list(f) == [0.0] * 5


def test_visits_and_sight_together_give_both_and_the_model_layout_reads_them():
    from asi_design.policy.config import TrainConfig
    from asi_design.policy.model import ShooterModel, input_layout
    from asi_design.sim import SimConfig

    spec = TrainConfig(memory_map=True, memory_sight=True).memory()
    assert spec.visits and spec.sight and spec.dim == 25 + 5
    assert TrainConfig().memory() is None
    d = SimConfig().obs_dim + spec.dim
    model = ShooterModel(
        layers=((np.zeros((5, d), np.float32), np.zeros(5, np.float32)),),
        obs_mean=np.zeros(d, np.float32),
        obs_var=np.ones(d, np.float32),
        clip_obs=10.0,
        epsilon=1e-8,
        meta={"memory_map": spec.to_dict()},
    )
    layout = input_layout(model)
    assert layout.memory == spec and layout.sensor_dim == SimConfig().obs_dim
    assert MemoryMap.from_dict({"size": 5, "cell": 3.0, "fade": 60.0}).dim == 25  # a model before the sight memory
    f = VisitMemory(spec, 1).features(_sight_world(4.5, 4.5, 0.0), np.array([0]), _obs({0: 4.0}))
    assert f.shape == (1, 30) and f[0, 12] == 1.0 and f[0, -1] == 1.0


# The numpy expressions the kernels replaced, kept as the reference they must equal bit for bit.
def _reference_sight(mem, world, step, obs):
    spec, cfg = mem.spec, world.config
    angles, ray_len, n_rays = np.radians(np.asarray(cfg.ray_angles_deg, float)), float(cfg.ray_length), cfg.n_rays
    x, y, h = world.shooter[:, 0], world.shooter[:, 1], world.shooter[:, 2]
    rays = obs[:, : n_rays * 5].reshape(len(obs), n_rays, 5)
    hit = rays[:, :, 2] > 0.5
    dist = np.where(hit, rays[:, :, 4] * ray_len, np.inf)
    k = dist.argmin(axis=1)
    envs = np.arange(mem.n_envs)
    seen, d, a = hit[envs, k], dist[envs, k], h + angles[k]
    mem.seen_xy[seen, 0] = x[seen] + d[seen] * np.cos(a[seen])
    mem.seen_xy[seen, 1] = y[seen] + d[seen] * np.sin(a[seen])
    mem.seen_step[seen] = step[seen]
    mem.seen_step[(obs[:, n_rays * 5] == 0.0) & (step > 0) & ~seen] = -1
    have = mem.seen_step >= 0
    dx, dy = mem.seen_xy[:, 0] - x, mem.seen_xy[:, 1] - y
    cos, sin, r = np.cos(h), np.sin(h), spec.sight_range
    out = np.zeros((mem.n_envs, 5))
    out[:, 0] = np.clip((dx * cos + dy * sin) / r, -1.0, 1.0)
    out[:, 1] = np.clip((dx * sin - dy * cos) / r, -1.0, 1.0)
    out[:, 2] = np.minimum(np.hypot(dx, dy) / r, 1.0)
    out[:, 3] = np.maximum(0.0, 1.0 - (step - mem.seen_step) * float(cfg.dt) / spec.sight_fade)
    out[:, 4] = 1.0
    out[~have] = 0.0
    return out.astype(np.float32)


def _reference_visits(mem, world, step):
    spec = mem.spec
    x, y, h = world.shooter[:, 0], world.shooter[:, 1], world.shooter[:, 2]
    origin = world.pool.lay_f[world.layout]
    x0, y0 = origin[:, 1], origin[:, 2]
    envs = np.arange(mem.n_envs)
    gx, gy = np.floor((x - x0) / spec.cell).astype(np.int64), np.floor((y - y0) / spec.cell).astype(np.int64)
    inside = (gx >= 0) & (gx < spec.extent) & (gy >= 0) & (gy < spec.extent)
    mem.last[envs[inside], gy[inside], gx[inside]] = step[inside]
    cos, sin = np.cos(h)[:, None], np.sin(h)[:, None]
    px = x[:, None] + mem._ahead * cos + mem._right * sin
    py = y[:, None] + mem._ahead * sin - mem._right * cos
    cx, cy = (
        np.floor((px - x0[:, None]) / spec.cell).astype(np.int64),
        np.floor((py - y0[:, None]) / spec.cell).astype(np.int64),
    )
    ok = (cx >= 0) & (cx < spec.extent) & (cy >= 0) & (cy < spec.extent)
    seen = np.where(ok, mem.last[envs[:, None], np.clip(cy, 0, spec.extent - 1), np.clip(cx, 0, spec.extent - 1)], -1)
    age = (step[:, None] - seen).astype(np.float64)
    return np.where(seen >= 0, np.maximum(0.0, 1.0 - age / (spec.fade / float(world.config.dt))), 0.0).astype(
        np.float32
    )


def test_the_compiled_memory_equals_the_numpy_reference_bit_for_bit_over_whole_incidents():
    from asi_design.policy.train import training_worlds
    from asi_design.sim import SimConfig, Simulator

    n = 24
    sim = Simulator(training_worlds(3, curriculum="mixed"), config=SimConfig.preset("default"), n_envs=n, seed=2)
    obs = sim.reset(seed=2)
    spec = MemoryMap(visits=True, sight=True)
    mem, ref = VisitMemory(spec, n), VisitMemory(spec, n)
    rng = np.random.default_rng(1)
    remembered = 0
    for t in range(1500):
        state = sim.policy_state
        step = np.asarray(state.episode_step, np.int64)
        got = mem.features(state.world, step, obs)
        new = step == 0
        ref.last[new], ref.seen_step[new] = -1, -1
        want = np.concatenate(
            [_reference_visits(ref, state.world, step), _reference_sight(ref, state.world, step, obs)], axis=1
        )
        assert np.array_equal(got, want), t
        remembered += int((want[:, -1] == 1).sum())
        obs = sim.step(rng.integers(0, 5, n))[0]
    assert remembered > 1000  # the sight memory was exercised, not only its zeros


def test_the_stair_values_point_along_the_walk_to_the_nearest_way_up_and_are_zero_on_one_storey(small_plan):
    from asi_design.plan.building import compose
    from asi_design.sim.pool import LayoutPool
    from asi_design.world.build import build_world
    from asi_design.world.stair_sense import stair_sense
    from tests._buildings import three_storeys

    spec = MemoryMap(visits=False, sight=False, stairs=True)
    assert spec.dim == STAIR_VALUES == 9 and spec.low[[0, 1, 4, 5]].tolist() == [-1.0] * 4
    assert MemoryMap(stairs=True).without_stairs() == MemoryMap() and "stairs" not in MemoryMap().to_dict()
    building = build_world(compose(three_storeys(width=1.8)))
    floor = build_world(small_plan)
    pool = LayoutPool.build([building, floor])
    grid = building[0]
    # on storey 0 at (15, 10) facing east (+x), on storey 1 the same spot facing west, and on the one-storey plan
    xy = np.array([[15.0, 10.0], [15.0 + grid.level_offset[1], 10.0], [5.0, 5.0]])
    world = SimpleNamespace(
        shooter=np.c_[xy, [0.0, math.pi, 0.0]],
        layout=np.array([0, 0, 1]),
        pool=pool,
        config=SimpleNamespace(dt=0.1),
    )
    f = VisitMemory(spec, 3).features(world, np.array([5, 5, 5]))
    assert (f[2] == 0).all()  # one storey: nothing
    s = stair_sense(grid)
    r, c = grid.world_to_cell(xy[:1])[0]
    up, known_down = f[0, :4], f[0, 7]
    assert up[3] == 1.0 and known_down == 0.0 and f[0, 8] == 0.0  # a way up, none down, the lowest storey
    assert up[2] == pytest.approx(min(float(s.up[r, c]) / spec.stair_range, 1.0), abs=0.02)
    assert abs(math.hypot(up[0], up[1]) - 1.0) < 1e-6  # a unit step
    # the first step is east or west along the floor (toward a door at x 4 or 26 m), not north or south
    assert abs(up[0]) > 0.7
    # storey 1: both ways known, half way up the building
    assert f[1, 3] == 1.0 and f[1, 7] == 1.0 and f[1, 8] == pytest.approx(0.5)
