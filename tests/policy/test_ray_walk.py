"""The rays as a walk sees them: an occupant seen over furniture reads as the furniture in the way."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from asi_design.core.errors import ModelError
from asi_design.policy.memory import SIGHT_VALUES, MemoryMap, VisitMemory
from asi_design.policy.ray_walk import walk_rays
from asi_design.sim.config import RAY_VALUES
from asi_design.sim.straight import clearance
from tests.policy.test_sight_walk import pool  # noqa: F401 - the fixture: a counter, a door that locks at 5 s, a column

RAY_LEN = 20.0


def _world(pool, shooter, hits, *, kinds=None, t=0.0):  # noqa: F811 - the fixture's name
    """One env at ``shooter`` facing +x whose ray ``k`` (at ``hits[k][0]`` degrees) hit at ``hits[k][1]`` metres."""
    x, y = shooter
    cfg = SimpleNamespace(
        dt=0.1, ray_angles_deg=tuple(a for a, _ in hits), ray_length=RAY_LEN, n_rays=len(hits), shooter_speed=2.0
    )
    obs = np.zeros((1, RAY_VALUES * len(hits) + 3), np.float32)
    for k, (_, d) in enumerate(hits):
        obs[0, k * RAY_VALUES + (kinds[k] if kinds else 2)] = 1.0  # an occupant unless told otherwise
        obs[0, k * RAY_VALUES + 4] = d / RAY_LEN
    obs[0, RAY_VALUES * len(hits)] = 1.0  # no harm this step
    world = SimpleNamespace(pool=pool, shooter=np.array([[x, y, 0.0]]), layout=np.array([0]), config=cfg)
    return world, obs, np.array([int(round(t / cfg.dt))])


def _walked(pool, world, obs, step, **rays):  # noqa: F811
    x = obs.copy()
    spec = MemoryMap(visits=False, sight=True, **(rays or {"ray_walk": True}))
    n = VisitMemory(spec, 1).walk_rays_into(x, world, step)
    return x, n


def test_an_occupant_over_the_counter_reads_as_the_counter(pool):  # noqa: F811
    # From (3, 5) facing +x: the counter's near face is at x = 5.5 (2.5 m), the occupant at (8, 5).
    world, obs, step = _world(pool, (3.0, 5.0), [(0.0, 5.0)])
    x, n = _walked(pool, world, obs, step)
    assert n == 1
    assert x[0, 0:4].tolist() == [0.0, 1.0, 0.0, 0.0]  # an interior wall, not an occupant
    assert 2.3 <= x[0, 4] * RAY_LEN <= 2.6, x[0, 4] * RAY_LEN  # at the counter, not at the occupant
    assert np.array_equal(x[0, RAY_VALUES:], obs[0, RAY_VALUES:])  # the rest of the input as it was


def test_an_occupant_in_the_open_and_other_hits_stay_as_the_sensor_gave_them(pool):  # noqa: F811
    # Ray 0 sees an occupant 1.5 m ahead, short of the counter; ray 1 (20 deg left) an interior wall
    # beyond the counter; ray 2 misses.
    world, obs, step = _world(pool, (3.0, 5.0), [(0.0, 1.5), (20.0, 6.0), (-20.0, RAY_LEN)], kinds=[2, 1, 3])
    x, n = _walked(pool, world, obs, step)
    assert n == 0 and np.array_equal(x, obs)


def test_a_door_blocks_the_walk_only_once_it_has_locked(pool):  # noqa: F811
    # The door at x 9.7-10.3, y 4.3-5.7 locks at 5 s; an occupant beyond it at (12, 5), seen from (8, 5).
    open_, obs, step = _world(pool, (8.0, 5.0), [(0.0, 4.0)], t=1.0)
    assert _walked(pool, open_, obs, step)[1] == 0
    locked, obs, step = _world(pool, (8.0, 5.0), [(0.0, 4.0)], t=10.0)
    x, n = _walked(pool, locked, obs, step)
    assert n == 1 and x[0, 1] == 1.0 and 1.5 <= x[0, 4] * RAY_LEN <= 1.8, x[0, 4] * RAY_LEN


def test_the_memory_remembers_the_sighting_the_sensor_gave(pool):  # noqa: F811
    """The features read the sensor before the rays are rewritten: the sighting is the occupant's."""
    world, obs, step = _world(pool, (3.0, 5.0), [(0.0, 5.0)])
    plain = VisitMemory(MemoryMap(visits=False, sight=True), 1).inputs(obs, world, step).copy()
    walked = VisitMemory(MemoryMap(visits=False, sight=True, ray_walk=True), 1).inputs(obs, world, step)
    d = obs.shape[1]
    assert np.array_equal(walked[:, d:], plain[:, d:])  # the same memory values
    assert walked[0, d + 4] == 1.0 and walked[0, d + 2] == pytest.approx(5.0 / 20.0)  # remembered, 5 m away
    assert walked[0, 2] == 0.0 and plain[0, 2] == 1.0  # only the ray changed
    assert SIGHT_VALUES == 5


def test_going_on_from_a_model_with_it_needs_the_flag():
    from asi_design.policy.warm_start import _check_aims

    base = MemoryMap(sight=True, sight_walk=True, ray_walk=True)
    with pytest.raises(ModelError, match=r"add --ray-walk to go on training it"):
        _check_aims("m", base, MemoryMap(sight=True, sight_walk=True))
    _check_aims("m", MemoryMap(sight=True, sight_walk=True), base)  # adding it is fine


def test_the_kernel_counts_each_rewritten_ray_once(pool):  # noqa: F811
    """Two envs, one blocked ray each among clear ones: exactly two rays change, and the counts agree."""
    world, obs, _step = _world(pool, (3.0, 5.0), [(0.0, 5.0), (60.0, 1.0)])
    obs2 = np.concatenate([obs, obs])
    shooter = np.concatenate([world.shooter, world.shooter])
    before = obs2.copy()
    n = walk_rays(
        obs2,
        2,
        RAY_VALUES,
        np.radians(np.array([0.0, 60.0])),
        RAY_LEN,
        shooter,
        np.array([0, 0]),
        pool.lay_i,
        np.asarray(pool.lay_f, np.float64),
        pool.cell_flags,
        pool.cell_lock,
        np.array([0, 0]),
        0.1,
        False,
        clearance(pool),
    )
    assert n == 2
    changed = np.argwhere(obs2 != before)
    assert {int(c) for c in changed[:, 1]} == {1, 2, 4} and set(changed[:, 0].tolist()) == {0, 1}
    assert math.isclose(float(obs2[0, 4]), float(obs2[1, 4]))


def test_with_the_furniture_rays_every_ray_stops_at_the_counter(pool):  # noqa: F811
    """A miss and a wall hit beyond the counter read as the counter; a ray with nothing in its way stays.

    From (3, 5) facing +x the counter's near face is 2.5 m ahead; 45 deg to the right (toward y < 5)
    the ray passes below the counter's lower end (y = 2) before it reaches x = 5.5."""
    hits = [(0.0, RAY_LEN), (0.0, 6.0), (-60.0, 2.0), (0.0, 5.0)]  # miss, wall, wall short of anything, occupant
    world, obs, step = _world(pool, (3.0, 5.0), hits, kinds=[3, 1, 1, 2])
    only, n_only = _walked(pool, world, obs, step)  # the ray walk alone: the occupant ray only
    x, n = _walked(pool, world, obs, step, furniture_rays=True)
    assert n_only == 1 and n == 3
    for k in (0, 1, 3):  # each reads an interior wall at the counter
        b = k * RAY_VALUES
        assert x[0, b : b + 4].tolist() == [0.0, 1.0, 0.0, 0.0], k
        assert 2.3 <= x[0, b + 4] * RAY_LEN <= 2.6, (k, x[0, b + 4] * RAY_LEN)
    assert np.array_equal(x[0, 2 * RAY_VALUES : 3 * RAY_VALUES], obs[0, 2 * RAY_VALUES : 3 * RAY_VALUES])
    assert np.array_equal(x[0, 3 * RAY_VALUES : 4 * RAY_VALUES], only[0, 3 * RAY_VALUES : 4 * RAY_VALUES])
