"""Exporting the shooter to stable-baselines3: a zip ``PPO.load`` opens and can go on training.

An asi-design model holds what the shooter needs to act: the actor network and the
observation normaliser (:mod:`asi_design.policy.model`). Models trained from this version on
also keep the whole SB3 policy beside it (``shooter.policy.npz``: actor and critic, plain
arrays). :func:`export_model` writes, into a folder:

- ``shooter_<policy>.zip``: the SB3 algorithm file (``PPO.save``): the policy's weights (the
  actor exactly as trained; the critic as trained where the model kept it, else freshly
  initialised from ``seed``), the network shape (``net_arch`` ``pi`` and ``vf``, tanh), the
  observation and action spaces and the training hyperparameters the model was trained with
  (:class:`~asi_design.policy.config.TrainConfig`: ``n_steps``, ``batch_size``, ``n_epochs``,
  the starting learning rate, clip range and entropy coefficient, ``gamma``, ``gae_lambda``).
- ``vecnormalize.pkl``: the normaliser as ``VecNormalize`` statistics (``VecNormalize.load(path,
  venv)``); the policy expects normalised observations, as in training.
- ``export.json``: what was exported from where, whether the critic is trained or fresh, the
  normaliser in plain numbers, and the lines that load it all.

Both SB3 files are SB3's own formats, which pickle (the spaces, the normaliser object): open
them only from a source you trust, like any SB3 model. asi-design itself never reads them.

Another policy class (``RecurrentPPO`` of sb3-contrib, for a shooter that remembers) is one
more :class:`Exporter` in :data:`EXPORTERS`; this version ships ``ppo`` only.
"""

from __future__ import annotations

import json
import warnings
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import stable_baselines3
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from asi_design.core.canonical import plain
from asi_design.core.errors import ModelError, UnknownNameError
from asi_design.core.files import atomic_output
from asi_design.core.registry import suggest
from asi_design.core.version import __version__
from asi_design.policy.model import ShooterModel, input_layout, load_model, model_paths, policy_state_path
from asi_design.sim import N_ACTIONS

__all__ = ["EXPORTERS", "Export", "Exporter", "export_model", "load_into", "load_policy_state", "vec_normalize"]

_OBS_COUNT = 1e6  # observations the normaliser stands for, when the model does not say (it is well settled)


@dataclass(frozen=True, kw_only=True)
class Exporter:
    """One SB3 algorithm an asi-design model can be written as.

    Attributes:
        build: ``build(model, env, seed) -> algorithm``: an SB3 algorithm on ``env`` (a
            one-env ``VecEnv`` with the shooter's spaces) whose policy has ``model``'s network shape.
        actor_keys: the SB3 policy state-dict name of each asi-design actor tensor (``0.weight`` ...).
        load: the class users load the zip with, as text for export.json.
    """

    name: str
    build: Callable[[ShooterModel, Any, int], Any]
    actor_keys: Callable[[int], dict[str, str]]
    load: str


def _ppo_keys(n_hidden: int) -> dict[str, str]:
    keys = {
        f"{2 * k}.{p}": f"mlp_extractor.policy_net.{2 * k}.{p}" for k in range(n_hidden) for p in ("weight", "bias")
    }
    keys.update({f"{2 * n_hidden}.{p}": f"action_net.{p}" for p in ("weight", "bias")})
    return keys


def _hidden(model: ShooterModel) -> list[int]:
    return [int(h) for h in model.meta["hidden"]]


def _build_ppo(model: ShooterModel, env, seed: int):
    cfg = dict(model.meta.get("train_config") or {})
    hidden = _hidden(model)
    return PPO(
        "MlpPolicy",
        env,
        n_steps=int(cfg.get("n_steps", 64)),
        batch_size=int(cfg.get("batch_size", 2048)),
        n_epochs=int(cfg.get("n_epochs", 3)),
        learning_rate=float(cfg.get("learning_rate", 3e-4)),
        clip_range=float(cfg.get("clip_range", 0.2)),
        ent_coef=float(cfg.get("ent_coef", 0.01)),
        gamma=float(cfg.get("gamma", 0.99)),
        gae_lambda=float(cfg.get("gae_lambda", 0.95)),
        policy_kwargs={"net_arch": {"pi": hidden, "vf": hidden}, "activation_fn": torch.nn.Tanh},
        seed=int(seed),
        device="cpu",
        verbose=0,
    )


EXPORTERS: dict[str, Exporter] = {
    "ppo": Exporter(name="ppo", build=_build_ppo, actor_keys=_ppo_keys, load="stable_baselines3.PPO"),
}
"""The policy classes ``export-model --policy`` knows."""


class _Spaces(gym.Env):
    """Only the shooter's spaces: SB3 builds a policy from them (nothing is simulated while exporting)."""

    def __init__(self, model: ShooterModel):
        # the same spaces as the VecEnv the model reads (ShooterVecEnv, with its memory or frames:
        # policy.vecenv.with_policy_inputs), so PPO.load accepts that env
        layout = input_layout(model)
        low = np.zeros(layout.sensor_dim, np.float32)
        if layout.memory is not None:
            low = np.concatenate([low, layout.memory.low])
        low = np.tile(low, layout.frames)
        self.observation_space = gym.spaces.Box(low, np.ones_like(low), dtype=np.float32)
        self.action_space = gym.spaces.Discrete(N_ACTIONS)

    def reset(self, *, seed=None, options=None):
        return np.zeros(self.observation_space.shape, np.float32), {}

    def step(self, action):  # pragma: no cover - never stepped
        return np.zeros(self.observation_space.shape, np.float32), 0.0, True, False, {}


def load_policy_state(model_path: str | Path | None = None) -> dict[str, np.ndarray] | None:
    """The full SB3 policy state a model kept (plain arrays, no pickles), or None for a model without one.

    Raises:
        ModelError: the file is there but unreadable or holds more than arrays.
    """
    path = policy_state_path(model_path)
    if not path.exists():
        return None
    if not zipfile.is_zipfile(path):
        raise ModelError(f"{path}: unreadable policy file (not an .npz archive)")
    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as data:
            return {name: data[name] for name in data.files}
    except Exception as exc:  # a pickle payload, a damaged archive
        raise ModelError(f"{path}: unreadable policy file ({exc.__class__.__name__}: {str(exc)[:160]})") from None


def load_into(algo, model: ShooterModel, model_path: str | Path | None, *, policy: str = "ppo") -> dict | None:
    """Put ``model`` (loaded from ``model_path``) into the SB3 algorithm ``algo``'s policy.

    The actor always comes from the model's ``.npz``; the critic from its full policy
    (``NAME.policy.npz``) when it kept one, else ``algo``'s own fresh initialisation stays.
    Returns that full policy state, or ``None`` when the critic is fresh.

    Raises:
        ModelError: the full policy does not fit ``algo`` or does not hold the model's actor.
    """
    state = algo.policy.state_dict()
    keys = EXPORTERS[policy].actor_keys(len(_hidden(model)))
    actor = model.arrays()
    full = load_policy_state(model_path)
    if full is not None:
        missing = sorted(set(state) - set(full))
        if missing:
            raise ModelError(
                f"{policy_state_path(model_path)}: not a {policy} policy of this shape "
                f"(missing {', '.join(missing[:3])})"
            )
        for ours, theirs in keys.items():
            if not np.array_equal(np.asarray(full[theirs], np.float32), actor[ours]):
                raise ModelError(
                    f"{policy_state_path(model_path)}: its {theirs} differs from the model's actor: "
                    "the files belong to different models"
                )
        new = {k: torch.as_tensor(np.asarray(full[k])).to(v.dtype) for k, v in state.items()}
    else:
        new = dict(state)  # a fresh critic, from the seed
    for ours, theirs in keys.items():
        new[theirs] = torch.as_tensor(actor[ours]).to(state[theirs].dtype)
    algo.policy.load_state_dict(new)
    return full


@dataclass(frozen=True, kw_only=True)
class Export:
    """What :func:`export_model` wrote."""

    zip: Path
    vecnormalize: Path
    info: Path
    critic: str  # "trained" or "fresh"
    policy: str


def vec_normalize(model: ShooterModel, env) -> VecNormalize:
    """``env`` wrapped in a ``VecNormalize`` holding ``model``'s observation statistics."""
    vn = VecNormalize(
        env,
        norm_obs=True,
        norm_reward=False,
        clip_obs=float(model.clip_obs),
        epsilon=float(model.epsilon),
        gamma=float((model.meta.get("train_config") or {}).get("gamma", 0.99)),
    )
    vn.obs_rms.mean = np.asarray(model.meta["obs_mean"], np.float64)
    vn.obs_rms.var = np.asarray(model.meta["obs_var"], np.float64)
    vn.obs_rms.count = float(model.meta.get("obs_count") or _OBS_COUNT)
    return vn


def export_model(model_path: str | Path | None, out_dir: str | Path, *, policy: str = "ppo", seed: int = 0) -> Export:
    """Write the model at ``model_path`` (None: the shipped one) as an SB3 ``policy`` into ``out_dir``.

    Raises:
        UnknownNameError: an unknown ``policy``.
        ModelError: the model is missing or damaged, or its full policy does not hold its actor.
    """
    if policy not in EXPORTERS:
        raise UnknownNameError(
            f"unknown policy class {policy!r}{suggest(policy, list(EXPORTERS))} (known: {', '.join(EXPORTERS)})"
        )
    exporter = EXPORTERS[policy]
    model = load_model(model_path)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ModelError(f"{out}: exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    env = DummyVecEnv([lambda: _Spaces(model)])
    with (
        warnings.catch_warnings()
    ):  # SB3 warns that one env's rollout is smaller than the batch: none is collected here
        warnings.simplefilter("ignore", UserWarning)
        algo = exporter.build(model, env, seed)
    full = load_into(algo, model, model_path, policy=policy)
    zip_path = out / f"shooter_{policy}.zip"
    with atomic_output(zip_path) as tmp:
        algo.save(tmp)
    vn_path = out / "vecnormalize.pkl"
    with atomic_output(vn_path) as tmp:
        vec_normalize(model, env).save(str(tmp))
    critic = "trained" if full is not None else "fresh"
    npz, _, _ = model_paths(model_path)
    info = {
        "asi_design": __version__,
        "stable_baselines3": stable_baselines3.__version__,
        "policy": policy,
        "load": exporter.load,
        "source": str(npz.parent if model_path is not None else "shipped model"),
        "model": {
            k: model.meta.get(k)
            for k in ("kind", "obs_dim", "frame_stack", "memory_map", "n_actions", "hidden", "steps", "seed", "command")
        },
        "critic": critic
        if full is not None
        else f"fresh (SB3's initialisation, seed {seed}): the model kept no critic",
        "normaliser": {
            "file": vn_path.name,
            "mean": plain(model.obs_mean),
            "var": plain(model.obs_var),
            "clip_obs": model.clip_obs,
            "epsilon": model.epsilon,
            "count": float(model.meta.get("obs_count") or _OBS_COUNT),
        },
        "files": [zip_path.name, vn_path.name, "export.json"],
        "usage": [
            "from stable_baselines3 import PPO",
            "from stable_baselines3.common.vec_env import VecNormalize",
            "from asi_design.policy.model import input_layout, load_model",
            "from asi_design.policy.vecenv import ShooterVecEnv, with_policy_inputs",
            f"layout = input_layout(load_model({str(npz.parent) if model_path is not None else None!r}))  "
            "# the memory or frames the policy reads",
            "venv = with_policy_inputs(ShooterVecEnv(n_envs=64), frames=layout.frames, memory=layout.memory)",
            f"env = VecNormalize.load('{vn_path.name}', venv)",
            f"model = PPO.load('{zip_path.name}', env=env)",
            "model.learn(100_000)",
        ],
    }
    info_path = out / "export.json"
    with atomic_output(info_path) as tmp:
        tmp.write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
    return Export(zip=zip_path, vecnormalize=vn_path, info=info_path, critic=critic, policy=policy)
