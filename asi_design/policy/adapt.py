"""``--adapt STEPS``: fine-tune a shooter model with PPO on the site it is about to be evaluated on.

The reference study trained its agent on its one building; the shipped model learned 200
generated offices. Adapting closes that gap for one report: the model (the shipped one, or a
``--shooter MODEL_DIR``) goes into a stable-baselines3 PPO exactly as ``export-model`` puts it
(:func:`asi_design.policy.export.load_into`: the actor from the model, the critic from its full
policy or freshly initialised), then trains for ``STEPS`` environment steps on the batch's own
worlds (each variant's plan with its elements and blocked exits) under the runs' own rules
(:class:`~asi_design.sim.SimConfig`), through the same :class:`ShooterVecEnv` as training.

What keeps it reproducible: PPO, torch, numpy and the simulator are seeded from the batch seed
(through a stream of its own, so the fine-tuning never plays the very incidents the runs will
score), torch runs on a fixed number of threads, and the observation normaliser is frozen at the
model's statistics (the actor keeps seeing inputs on the scale it learned). Same seed, steps,
worlds and rules: the same weights, which ``adapt.json`` records by hash
(:func:`asi_design.policy.adapted.weights_sha256`).
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import LinearSchedule
from tqdm import tqdm

from asi_design.core.errors import ModelError
from asi_design.core.files import atomic_folder
from asi_design.policy.adapted import ADAPT_INFO, settings_hash, weights_sha256
from asi_design.policy.config import AdaptConfig
from asi_design.policy.export import load_into, vec_normalize
from asi_design.policy.model import input_layout, load_model, save_retrained
from asi_design.policy.train import versions
from asi_design.policy.vecenv import ShooterVecEnv, with_policy_inputs
from asi_design.sim import SimConfig

__all__ = ["Adapted", "adapt_model", "adapt_seed"]


@dataclass(frozen=True, kw_only=True)
class Adapted:
    """What :func:`adapt_model` wrote: the model folder and its ``adapt.json`` record."""

    folder: Path
    info: dict[str, Any]


def adapt_seed(seed: int) -> int:
    """The 32-bit seed of the fine-tuning, from the batch seed, on a stream apart from the runs'."""
    return int(np.random.SeedSequence([int(seed), 0xADA97]).generate_state(1, np.uint32)[0])


class _Progress(BaseCallback):
    """The bar (steps/s, harm rate of finished episodes), the critic's warm-up, reward and harm at the start and end."""

    def __init__(self, total: int, warmup: int, progress: bool):
        super().__init__()
        self.total, self.warmup = total, warmup
        self.harm: list[float] = []
        self.first: float | None = None
        self.reward: tuple[float, float] | None = None
        self.bar = tqdm(
            total=total,
            unit="step",
            unit_scale=True,
            file=sys.stderr,
            desc="adapting",
            dynamic_ncols=True,
            mininterval=1.0,
            disable=not progress,
        )

    def _actor(self):
        p = self.model.policy
        return [*p.mlp_extractor.policy_net.parameters(), *p.action_net.parameters()]

    def _on_training_start(self) -> None:
        if self.warmup:
            for t in self._actor():
                t.requires_grad_(False)

    def _on_rollout_end(self) -> None:
        # train() follows: the critic alone while within the warm-up, then actor and critic.
        if self.warmup and self.num_timesteps > self.warmup:
            for t in self._actor():
                t.requires_grad_(True)
            self.warmup = 0
        reward = float(self.model.rollout_buffer.rewards.mean())  # per step: every rollout has some, unlike episodes
        self.reward = (reward, reward) if self.reward is None else (self.reward[0], reward)
        if self.harm:
            rate = float(np.mean(self.harm))
            self.first = rate if self.first is None else self.first
            self.last = rate
            self.bar.set_postfix(harm=f"{100 * rate:.1f}%", refresh=False)
            self.harm = []

    def _on_step(self) -> bool:
        dones = self.locals["dones"]
        if dones.any():
            counts = self.training_env.venv.sim.finished_counts
            for i in np.flatnonzero(dones):
                n = int(counts["occupants"][i])
                self.harm.append(int(counts["harmed"][i]) / n if n else 0.0)
        self.bar.n = min(self.num_timesteps, self.total)
        self.bar.update(0)
        return True

    def _on_training_end(self) -> None:
        self.bar.close()


def adapt_model(
    base: str | Path | None,
    worlds: Sequence,
    config: SimConfig,
    cfg: AdaptConfig,
    out: str | Path,
    *,
    settings: Mapping[str, Any],
    progress: bool = True,
    command: str = "",
) -> Adapted:
    """Fine-tune the model at ``base`` (None: the shipped one) on ``worlds`` and write it to ``out``.

    Args:
        worlds: ``(Grid, NavFields)`` pairs, one per variant; each episode draws one.
        config: the rules the runs use (recording options do not matter to training).
        settings: what identifies this adaptation (see :mod:`asi_design.policy.adapted`),
            written to ``adapt.json`` with its hash.

    ``out`` is written whole or not at all: the model goes to a folder beside it that replaces
    ``out`` (and an older adaptation there) only when complete.

    Raises:
        ModelError: the base model is missing or damaged.
    """
    out = Path(out)
    torch.set_num_threads(cfg.torch_threads)
    model = load_model(base)
    layout = input_layout(model)  # a model with memory: stacked frames, a visit map
    frames, memory = layout.frames, layout.memory
    if layout.sensor_dim != config.obs_dim:
        raise ModelError(
            f"{base or 'shipped model'}: expects {layout.sensor_dim} observation values, "
            f"these rules give {config.obs_dim}"
        )
    hidden = [int(h) for h in model.meta["hidden"]]
    seed = adapt_seed(cfg.seed)
    rules = config.replace(track_exposure=False)  # sight exposure is reporting only: it changes no episode
    venv = ShooterVecEnv(list(worlds), n_envs=cfg.rollout_envs, seed=seed, config=rules)
    venv = with_policy_inputs(venv, frames=frames, memory=memory)
    env = vec_normalize(model, venv)
    env.training = False  # the normaliser stays the model's: see the module docstring
    algo = PPO(
        "MlpPolicy",
        env,
        n_steps=cfg.n_steps,
        batch_size=cfg.batch_size,
        n_epochs=cfg.n_epochs,
        learning_rate=LinearSchedule(cfg.learning_rate, 0.0, 1.0),  # SB3's: to 0 over the steps
        clip_range=cfg.clip_range,
        ent_coef=cfg.ent_coef,
        gamma=cfg.gamma,
        gae_lambda=cfg.gae_lambda,
        policy_kwargs={"net_arch": {"pi": hidden, "vf": hidden}, "activation_fn": torch.nn.Tanh},
        seed=seed,
        device="cpu",
        verbose=0,
    )
    critic = "trained" if load_into(algo, model, base) is not None else "fresh"
    warmup = int(cfg.critic_warmup * cfg.trained_steps) if critic == "fresh" else 0
    cb = _Progress(cfg.trained_steps, warmup, progress)
    t0 = time.perf_counter()
    algo.learn(total_timesteps=cfg.steps, callback=cb, progress_bar=False)
    wall = time.perf_counter() - t0
    steps = int(algo.num_timesteps)

    base_meta = model.meta
    meta = {
        "kind": "ppo",
        "obs_dim": model.obs_dim,
        "frame_stack": frames,
        "n_actions": model.n_actions,
        "hidden": hidden,
        "memory_map": memory.to_dict() if memory else None,
        "train_config": base_meta.get("train_config"),
        "sim_config": rules.to_dict(),
        "steps": steps,
        "seed": cfg.seed,
        "command": command,
        "versions": versions(),
        "adapted": {
            "settings": dict(settings),
            "settings_hash": settings_hash(settings),
            "critic": critic,
            "adapt_config": cfg.to_dict(),
            "trained_steps": steps,
            "base_steps": base_meta.get("steps"),
            "base_command": base_meta.get("command"),
        },
    }
    with atomic_folder(out) as partial:
        full = algo.policy.state_dict()
        save_retrained(model, partial / "shooter.pt", policy=full, meta=meta)
        info = {
            "name": out.name,
            "settings": dict(settings),
            "settings_hash": settings_hash(settings),
            "base": settings.get("base"),
            "steps": int(cfg.steps),
            "trained_steps": steps,
            "seed": cfg.seed,
            "training_seed": seed,
            "critic": critic,
            "critic_warmup_steps": warmup,
            "train_wall_s": round(wall, 1),
            "steps_per_s": round(steps / wall, 1) if wall > 0 else None,
            "harm_rate_first": None if cb.first is None else round(100 * cb.first, 2),
            "harm_rate_last": None if cb.first is None else round(100 * cb.last, 2),
            "reward_per_step_first": None if cb.reward is None else round(cb.reward[0], 5),
            "reward_per_step_last": None if cb.reward is None else round(cb.reward[1], 5),
            "weights_sha256": weights_sha256(partial),
            "files": sorted(p.name for p in partial.iterdir()),
            "versions": versions(),
            "created": datetime.now(UTC).isoformat(timespec="seconds"),
        }
        (partial / ADAPT_INFO).write_text(json.dumps(info, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    return Adapted(folder=out, info=info)
