"""Scripted shooters: the registry, their choices on hand-written observations, their effect."""

from __future__ import annotations

import numpy as np
import pytest

from asi_design.core.errors import UnknownNameError
from asi_design.core.streams import episode_uniforms
from asi_design.shooters.registry import SHOOTERS, Shooter, get_shooter
from asi_design.sim import PolicyState, SimConfig, run_episodes
from asi_design.world.ascii import demo_office


def _obs(rays: dict[int, tuple[str, float]], n_rays: int = 7) -> np.ndarray:
    """One observation: ``{ray: (kind, metres)}``; unlisted rays miss."""
    o = np.zeros(n_rays * 5 + 3, np.float32)
    for k in range(n_rays):
        kind, d = rays.get(k, ("miss", 20.0))
        o[k * 5 + {"ext": 0, "int": 1, "occ": 2, "miss": 3}[kind]] = 1.0
        o[k * 5 + 4] = d / 20.0
    return o


def _state(n: int, step: int = 0) -> PolicyState:
    return PolicyState(np.arange(n, dtype=np.uint64) * np.uint64(977), np.full(n, step, np.int64))


def test_registry_names_and_did_you_mean():
    assert {"random", "greedy"} <= set(SHOOTERS)
    with pytest.raises(UnknownNameError, match="did you mean 'greedy'"):
        get_shooter("gredy")
    assert isinstance(get_shooter("random"), Shooter)


def test_greedy_turns_toward_the_nearest_occupant_ray():
    g = get_shooter("greedy")
    obs = np.stack(
        [
            _obs({1: ("occ", 8.0), 2: ("occ", 3.0)}),  # nearest on ray 2 (right) -> forward + right
            _obs({3: ("occ", 5.0), 0: ("int", 10.0)}),  # ray 3 is left -> forward + left
            _obs({0: ("occ", 4.0), 1: ("occ", 2.0)}),  # nearest on ray 1 (left)
            _obs({0: ("occ", 4.0)}),  # dead ahead -> forward
        ]
    )
    assert g.act(obs, _state(4)).tolist() == [2, 1, 1, 0]


def test_greedy_turns_away_from_a_wall_ahead_toward_the_open_side():
    g = get_shooter("greedy")
    obs = np.stack(
        [
            _obs({0: ("ext", 1.0), 1: ("int", 1.2), 3: ("int", 1.5), 5: ("int", 2.0)}),  # open right
            _obs({0: ("int", 0.8), 2: ("ext", 1.0), 4: ("ext", 1.5), 6: ("ext", 2.0)}),  # open left
        ]
    )
    assert g.act(obs, _state(2)).tolist() == [4, 3]


def test_random_actions_cover_all_and_are_a_function_of_episode_and_step():
    r = get_shooter("random")
    obs = np.zeros((2000, 38), np.float32)
    a = r.act(obs, _state(2000, step=5))
    assert set(a.tolist()) == {0, 1, 2, 3, 4}
    assert np.array_equal(a, r.act(obs, _state(2000, step=5)))
    assert not np.array_equal(a, r.act(obs, _state(2000, step=6)))
    u = episode_uniforms(_state(2000), 1)
    assert u.min() >= 0 and u.max() < 1 and abs(u.mean() - 0.5) < 0.03


def test_greedy_harms_more_than_a_random_walk():
    world = demo_office(cell=0.5, occupants=60)
    cfg = SimConfig(time_cap=30.0)
    harm = {
        name: np.mean([r.harm_rate for r in run_episodes(world, get_shooter(name), n_runs=12, seed=0, config=cfg)])
        for name in ("random", "greedy")
    }
    assert harm["greedy"] > 2 * harm["random"]


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("n_rays", [1, 3, 7, 9, 17])
def test_compiled_greedy_acts_as_the_numpy_rules(dtype, n_rays):
    """The compiled greedy shooter gives the NumPy rules' actions, ties, thresholds, NaN and inf included."""
    rng = np.random.default_rng(n_rays)
    g = get_shooter("greedy")
    for _ in range(50):
        E = int(rng.integers(1, 40))
        rays = np.zeros((E, n_rays, 5), dtype)
        hit = rng.integers(0, 4, (E, n_rays))
        for c in range(4):
            rays[:, :, c] = hit == c
        pick = rng.integers(0, 8, (E, n_rays))  # exact thresholds, ties, NaN, inf, or any distance
        special = np.array([1.5 / 20, 0.7 / 20, 0.5, 1.0, np.nan, np.inf], dtype)
        rays[:, :, 4] = np.where(pick < 6, special[np.minimum(pick, 5)], rng.random((E, n_rays)).astype(dtype))
        obs = np.concatenate([rays.reshape(E, -1), rng.random((E, 3)).astype(dtype)], axis=1)
        state = PolicyState(rng.integers(0, 2**63, E).astype(np.uint64), rng.integers(0, 10**6, E))
        for st in (None, state):
            got, want = g.act(obs, st), g._act_numpy(obs, st)
            assert got.dtype == want.dtype == np.int64
            np.testing.assert_array_equal(got, want)
