"""The PPO shooter: a trained actor network choosing actions from the ray sensor.

Actions are sampled from the policy's distribution (the study ran its agent with
``deterministic: false``) using per-episode uniforms, so an evaluation run gives the same
record however many episodes are batched beside it. The network runs in numpy on the model's
``.npz`` (:mod:`asi_design.policy.model`): evaluating a design never imports torch.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from asi_design.core.errors import ModelError
from asi_design.core.streams import episode_uniforms
from asi_design.policy.memory import VisitMemory
from asi_design.policy.model import ShooterModel, input_layout, load_model

__all__ = ["PPOShooter"]

_STREAM = 0x9907  # keeps PPO's draws independent of other policies' streams


class PPOShooter:
    """Acts with a :class:`ShooterModel`; the shipped model when none is given.

    Args:
        model: a loaded model (anything with ``action_probs``, ``obs_dim`` and ``meta``), or
        path: a model file or folder to load.
        deterministic: take the most likely action instead of sampling.
    """

    def __init__(self, model: ShooterModel | None = None, *, path: str | Path | None = None,
                 deterministic: bool = False, obs_dim: int | None = None):
        self.model = model if model is not None else load_model(path)
        self.deterministic = bool(deterministic)
        # A model trained on stacked frames (TrainConfig.frame_stack) sees its last k observations,
        # newest last, zeros before the episode's first (as SB3's VecFrameStack gives them).
        layout = input_layout(self.model)
        self.frames = layout.frames
        # A model trained with a visit memory (TrainConfig.memory_map) gets it appended here, as in training.
        self.memory_map = layout.memory
        self._memory: VisitMemory | None = None
        self.frame_dim = layout.sensor_dim
        self._stack: np.ndarray | None = None
        if obs_dim is not None and obs_dim != self.frame_dim:
            raise ModelError(f"model expects {self.frame_dim} observation values, the simulator gives {obs_dim}")

    @property
    def meta(self) -> dict[str, Any]:
        return self.model.meta

    def act(self, obs: np.ndarray, state: Any = None) -> np.ndarray:
        if obs.shape[1] != self.frame_dim:
            raise ModelError(f"model expects {self.frame_dim} observation values, got {obs.shape[1]}")
        if self.memory_map is not None:
            obs = np.concatenate([obs, self._remembered(obs, state)], axis=1)
        p = self.model.action_probs(self._stacked(obs, state) if self.frames > 1 else obs)
        if self.deterministic:
            return p.argmax(axis=1).astype(np.int64)
        u = episode_uniforms(state, _STREAM, len(obs))
        cdf = np.cumsum(p, axis=1)
        cdf[:, -1] = 1.0
        return np.minimum((u[:, None] >= cdf).sum(axis=1), p.shape[1] - 1).astype(np.int64)

    def _remembered(self, obs: np.ndarray, state: Any) -> np.ndarray:
        """The memory's features for the envs of ``obs`` (needs the simulator's state: its shooter positions)."""
        n = len(obs)
        if state is None or getattr(state, "world", None) is None:
            raise ModelError("this model remembers where the shooter has been: it needs the simulator's state")
        if self._memory is None or self._memory.n_envs != n:
            self._memory = VisitMemory(self.memory_map, n)
        return self._memory.features(state.world, state.episode_step, obs)

    def _stacked(self, obs: np.ndarray, state: Any) -> np.ndarray:
        """The last ``frames`` observations of each env, reset where an episode begins (its step 0)."""
        n, d = obs.shape
        if self._stack is None or self._stack.shape[0] != n:
            self._stack = np.zeros((n, d * self.frames), np.float32)
        stack = self._stack
        stack[:, :-d] = stack[:, d:].copy()
        stack[:, -d:] = obs
        if state is not None:
            new = np.asarray(state.episode_step) == 0
            if new.any():
                stack[new, :-d] = 0.0
        return stack

