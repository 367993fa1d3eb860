"""The gymnasium ``ShooterEnv`` and the SB3 ``ShooterVecEnv`` pass their libraries' checkers."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import asi_design.policy.envs  # noqa: F401  (registers asi_design/Shooter-v0)
from asi_design.policy.envs import ENV_ID, ShooterEnv
from asi_design.sim import SimConfig
from asi_design.world.ascii import demo_office


@pytest.fixture(scope="module")
def world():
    return demo_office(cell=0.5, occupants=40)


def test_gymnasium_checker_passes_on_the_registered_env(world):
    env = gym.make(ENV_ID, worlds=world)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.shape == (38,) and env.action_space.n == 5


def test_the_envs_learn_in_the_studys_episode_unless_given_a_config(world):
    for env in (ShooterEnv(world), ShooterEnv(world, preset="paper")):
        cfg = env.config
        assert (cfg.exterior_wall_ends, cfg.no_target_timeout, cfg.response_time) == (True, 20.0, None)
    assert ShooterEnv(world, preset="paper").config.harm_needs_sight is False
    assert ShooterEnv(world, config=SimConfig()).config.response_time == 300.0  # a given config is kept


def test_reset_with_a_seed_is_reproducible_and_an_episode_ends_with_a_record(world):
    env = ShooterEnv(world, config=SimConfig(time_cap=30.0))
    o1, _ = env.reset(seed=11)
    o2, _ = env.reset(seed=11)
    assert np.array_equal(o1, o2)
    total, info, steps = 0.0, {}, 0
    done = False
    while not done:
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        total += r
        steps += 1
        done = term or trunc
    rec = info["record"]
    assert rec.steps == steps and rec.total_reward == pytest.approx(total, abs=1e-3)
    with pytest.raises(gym.error.ResetNeeded):
        env.step(0)


def test_sb3_env_checker_passes(world):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    sb3_check_env(ShooterEnv(world), warn=False)


def test_vecenv_auto_resets_with_terminal_observation(world):
    from stable_baselines3.common.vec_env import VecCheckNan

    from asi_design.policy.vecenv import ShooterVecEnv

    venv = VecCheckNan(
        ShooterVecEnv(world, n_envs=6, seed=3, config=SimConfig(time_cap=3.0), record=True), raise_exception=True
    )
    obs = venv.reset()
    assert obs.shape == (6, 38) and obs.dtype == np.float32
    seen_trunc = seen_term = 0
    for _ in range(40):  # the 3 s cap truncates whatever is still running at step 30
        obs, _rew, done, infos = venv.step(np.full(6, 3))
        for i in np.flatnonzero(done):
            info = infos[i]
            assert info["terminal_observation"].shape == (38,)
            assert info["episode"]["l"] == info["record"].steps
            assert info["episode"]["r"] == pytest.approx(info["record"].total_reward, abs=1e-6)
            if info["TimeLimit.truncated"]:
                seen_trunc += 1
                assert info["record"].end_reason == "time_cap"
            else:
                seen_term += 1
    assert seen_trunc >= 1
    assert np.isfinite(obs).all()


def test_ppo_trains_a_few_steps_on_the_vecenv(world):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from asi_design.policy.vecenv import ShooterVecEnv

    venv = VecNormalize(ShooterVecEnv(world, n_envs=8, seed=0, config=SimConfig(time_cap=10.0)), norm_reward=False)
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=256)
    assert model.num_timesteps >= 256
    actions, _ = model.predict(venv.reset(), deterministic=True)
    assert actions.shape == (8,) and ((actions >= 0) & (actions < 5)).all()
