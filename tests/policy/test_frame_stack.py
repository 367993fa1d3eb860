"""A model trained on stacked frames sees, when it evaluates a design, what it saw in training.

Training stacks the simulator's observations with SB3's ``VecFrameStack`` (``TrainConfig.frame_stack``);
the numpy PPO shooter keeps the same stack per env itself: the last k observations, newest last,
zeros before an episode's first. Both are checked against each other on the same observations.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecFrameStack

from asi_design.core.errors import AsiDesignError
from asi_design.policy.config import TrainConfig
from asi_design.policy.model import ShooterModel
from asi_design.shooters.ppo import PPOShooter


def _model(d: int, k: int) -> ShooterModel:
    rng = np.random.default_rng(3)
    layers = (
        (rng.normal(size=(8, d * k)).astype(np.float32), np.zeros(8, np.float32)),
        (rng.normal(size=(5, 8)).astype(np.float32), np.zeros(5, np.float32)),
    )
    return ShooterModel(
        layers=layers,
        obs_mean=np.zeros(d * k, np.float32),
        obs_var=np.ones(d * k, np.float32),
        clip_obs=10.0,
        epsilon=1e-8,
        meta={"frame_stack": k},
    )


class _Steps:
    """A PolicyState stand-in: each env's step within its episode."""

    def __init__(self, steps):
        self.episode_step = np.asarray(steps)
        self.episode_key = np.arange(len(steps), dtype=np.uint64)


class _Replay(VecEnv):
    """A VecEnv that hands back prepared observations and episode ends, for VecFrameStack."""

    def __init__(self, frames, dones):
        super().__init__(
            frames.shape[1], spaces.Box(-1e3, 1e3, shape=(frames.shape[2],), dtype=np.float32), spaces.Discrete(5)
        )
        self.frames, self.dones, self.t = frames, dones, 0

    def reset(self):
        self.t = 0
        return self.frames[0]

    def step_async(self, actions):
        pass

    def step_wait(self):
        self.t += 1
        done = self.dones[self.t]
        return (
            self.frames[self.t],
            np.zeros(self.num_envs),
            done,
            [{"terminal_observation": self.frames[self.t][i]} for i in range(self.num_envs)],
        )

    def close(self):
        pass

    def get_attr(self, name, indices=None):
        return [None] * self.num_envs

    def set_attr(self, *a, **k):
        pass

    def env_method(self, *a, **k):
        return []

    def env_is_wrapped(self, *a, **k):
        return [False] * self.num_envs


def test_the_shooters_stack_is_sb3s_frame_stack_across_episode_ends():
    d, k, n, T = 3, 4, 2, 9
    rng = np.random.default_rng(0)
    frames = rng.normal(size=(T, n, d)).astype(np.float32)
    dones = np.zeros((T, n), bool)
    dones[3, 0] = dones[6, 1] = True  # the obs returned with done=True is the next episode's first
    sb3 = VecFrameStack(_Replay(frames, dones), n_stack=k)
    shooter = PPOShooter(_model(d, k))
    steps = np.zeros(n, int)
    expect = sb3.reset()
    for t in range(T):
        if t:
            expect = sb3.step(np.zeros(n, int))[0]
            steps = np.where(dones[t], 0, steps + 1)
        got = shooter._stacked(frames[t], _Steps(steps))
        assert np.array_equal(got, expect), t
    assert shooter.frame_dim == d and shooter.frames == k


def test_a_stacked_model_acts_on_the_simulators_observations_and_refuses_stacked_ones():
    shooter = PPOShooter(_model(3, 2))
    a = shooter.act(np.ones((4, 3), np.float32), _Steps([0, 0, 5, 9]))
    assert a.shape == (4,) and a.dtype == np.int64 and ((a >= 0) & (a < 5)).all()
    with pytest.raises(Exception, match="expects 3 observation values, got 6"):
        shooter.act(np.ones((4, 6), np.float32), _Steps([0, 0, 0, 0]))


def test_the_storeys_curriculum_ends_with_buildings_of_several_storeys_and_says_so():
    from asi_design.policy.config import CURRICULA
    from asi_design.policy.train import _generators, curriculum_configs, training_worlds
    from asi_design.world.build import build_world
    from asi_design.world.generate_building import BuildingConfig, generate_building

    mix = CURRICULA["storeys"]
    assert sum(share for share, _ in mix) == pytest.approx(1.0)
    # shares 0.4 / 0.16 / 0.12 / 0.12 / 0.1 / 0.1 of 10 layouts: seeds 0-3 default, 4-5 large,
    # 6 halls, 7 sparse, 8 a generated office building, 9 a school
    configs = curriculum_configs(10, "storeys")
    assert configs == [mix[0][1]] * 4 + [mix[1][1]] * 2 + [mix[2][1], mix[3][1], mix[4][1], mix[5][1]]
    assert [c.kind for c in configs[8:]] == ["office", "school"]
    # 240 layouts, as the shipped model's eighth stage: the last 48 are buildings
    assert [isinstance(c, BuildingConfig) for c in curriculum_configs(240, "storeys")] == [False] * 192 + [True] * 48
    assert curriculum_configs(10, "mixed")[5] == CURRICULA["mixed"][1][1]  # the shares of the test above
    # and a layout drawn as a building is one, built as the building generator builds it
    ((grid, _),) = training_worlds(1, seed=9, curriculum="buildings")
    expect, _ = build_world(generate_building(9, config=CURRICULA["buildings"][0][1]))
    assert grid.level_id is not None and np.array_equal(grid.walkable, expect.walkable)
    assert _generators("storeys") == "asi_design.generate,asi_design.generate_building"
    assert _generators("mixed") == "asi_design.generate"
    assert _generators("buildings") == "asi_design.generate_building"
    # "furnished" is "storeys" with long see-through counters in every one-storey plan: same shares, same buildings
    furnished = CURRICULA["furnished"]
    assert [share for share, _ in furnished] == [share for share, _ in mix]
    for (_, f), (_, g) in zip(furnished, mix, strict=True):
        if isinstance(g, BuildingConfig):
            assert f == g
        else:
            assert g.counters == (0, 0) and f.counters == (1, 4) and dataclasses.replace(f, counters=(0, 0)) == g


@pytest.mark.parametrize("bad", [{"frame_stack": 0}, {"episode": "paper"}])
def test_train_config_refuses_impossible_memory_settings(bad):
    with pytest.raises(AsiDesignError, match="train: "):
        TrainConfig(**bad)


def test_the_mixed_curriculum_takes_its_shares_of_consecutive_seeds_with_larger_and_open_plans():
    from asi_design.policy.config import CURRICULA
    from asi_design.policy.train import training_worlds
    from asi_design.world.build import build_world
    from asi_design.world.generate import generate_plan

    worlds = training_worlds(10, seed=0, curriculum="mixed")
    mix = CURRICULA["mixed"]
    # shares 0.5 / 0.2 / 0.15 / 0.15 of 10 layouts: seeds 0-4 default, 5-6 large, 7 (and 8) halls, 9 sparse
    for seed, config in ((0, mix[0][1]), (5, mix[1][1]), (7, mix[2][1]), (9, mix[3][1])):
        grid, _ = worlds[seed]
        expect, _ = build_world(generate_plan(seed, config=config))
        assert np.array_equal(grid.walkable, expect.walkable), seed
    assert not np.array_equal(worlds[5][0].walkable.shape, build_world(generate_plan(5))[0].walkable.shape)
    large = [generate_plan(s, config=mix[1][1]).outline.area for s in range(12)]
    assert max(large) >= 4_500  # the curriculum reaches the floors the issue asks for (5,001 m2 at seed 6)
    with pytest.raises(AsiDesignError, match="unknown curriculum 'campus'"):
        TrainConfig(curriculum="campus")
