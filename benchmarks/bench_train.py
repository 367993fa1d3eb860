"""Training-loop speed: our PPO shooter training vs SB3 PPO on a zero-cost VecEnv, in one run.

Both runs use the exact training settings (`asi_design.policy.config`: 320 envs x 64 steps, batch
2048, 3 epochs, 2 x 128, VecNormalize on observations), so the ratio says how much of SB3's own
ceiling the simulator leaves. Prints one JSON object. Targets: ratio >= 0.5; 5 M steps <= 5 min.

    python benchmarks/bench_train.py [--steps 204800]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def _zero_cost_env(n_envs: int, obs_dim: int, n_actions: int):
    from gymnasium import spaces
    from stable_baselines3.common.vec_env import VecEnv

    class ZeroCostVecEnv(VecEnv):
        """Same shapes as the shooter env; returns preallocated zeros, ends an episode every 200 steps."""

        def __init__(self):
            super().__init__(n_envs, spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32), spaces.Discrete(n_actions))
            self._obs = np.zeros((n_envs, obs_dim), np.float32)
            self._rew = np.zeros(n_envs, np.float32)
            self._t = 0

        def reset(self):
            return self._obs

        def step_async(self, actions):
            pass

        def step_wait(self):
            self._t += 1
            done = np.full(self.num_envs, self._t % 200 == 0)
            infos = (
                [{"terminal_observation": self._obs[i]} for i in range(self.num_envs)]
                if done[0]
                else [{} for _ in range(self.num_envs)]
            )
            return self._obs, self._rew, done, infos

        def close(self):
            pass

        def get_attr(self, name, indices=None):
            return [getattr(self, name)] * self.num_envs

        def set_attr(self, name, value, indices=None):
            setattr(self, name, value)

        def env_method(self, name, *a, indices=None, **k):
            return [getattr(self, name)(*a, **k)] * self.num_envs

        def env_is_wrapped(self, cls, indices=None):
            return [False] * self.num_envs

    return ZeroCostVecEnv()


def _ppo(venv, cfg):
    from stable_baselines3 import PPO
    from stable_baselines3.common.utils import LinearSchedule
    from stable_baselines3.common.vec_env import VecNormalize

    venv = VecNormalize(venv, norm_obs=True, norm_reward=False, clip_obs=10.0, gamma=cfg.gamma)
    return PPO(
        "MlpPolicy",
        venv,
        n_steps=cfg.n_steps,
        batch_size=cfg.batch_size,
        n_epochs=cfg.n_epochs,
        learning_rate=LinearSchedule(cfg.learning_rate, 0.0, 1.0),
        clip_range=LinearSchedule(cfg.clip_range, cfg.clip_range_final, 1.0),
        ent_coef=cfg.ent_coef,
        gamma=cfg.gamma,
        gae_lambda=cfg.gae_lambda,
        policy_kwargs={"net_arch": {"pi": list(cfg.hidden), "vf": list(cfg.hidden)}},
        seed=0,
        device="cpu",
    )


def _rate(model, steps: int, warm: int) -> float:
    model.learn(total_timesteps=warm)  # compiles kernels, fills the first rollout
    t = time.perf_counter()
    model.learn(total_timesteps=steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - t)


def main() -> None:
    import torch

    from asi_design.policy.train import TrainConfig, training_sim_config, training_worlds
    from asi_design.policy.vecenv import ShooterVecEnv

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=204_800, help="timed steps per run (default 10 rollouts)")
    ap.add_argument("--layouts", type=int, default=32)
    args = ap.parse_args()
    cfg = TrainConfig()
    torch.set_num_threads(cfg.torch_threads)
    warm = cfg.n_envs * cfg.n_steps
    sim_cfg = training_sim_config(cfg)
    worlds = training_worlds(args.layouts, seed=0)
    ours_env = ShooterVecEnv(worlds, n_envs=cfg.n_envs, seed=0, config=sim_cfg)
    ours = _rate(_ppo(ours_env, cfg), args.steps, warm)
    base = _rate(_ppo(_zero_cost_env(cfg.n_envs, sim_cfg.obs_dim, 5), cfg), args.steps, warm)
    print(
        json.dumps(
            {
                "benchmark": "train",
                "settings": {
                    "n_envs": cfg.n_envs,
                    "n_steps": cfg.n_steps,
                    "batch_size": cfg.batch_size,
                    "n_epochs": cfg.n_epochs,
                    "hidden": list(cfg.hidden),
                    "timed_steps": args.steps,
                    "layouts": args.layouts,
                    "torch_threads": cfg.torch_threads,
                },
                "ours_steps_per_s": round(ours, 1),
                "sb3_zero_cost_steps_per_s": round(base, 1),
                "ratio": round(ours / base, 3),
                "target_ratio": 0.5,
                "projected_5M_steps_s": round(5_000_000 / ours, 1),
                "target_5M_steps_s": 300,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
