"""The PPO shooter: a trained actor network choosing actions from the ray sensor.

Actions are sampled from the policy's distribution (the study ran its agent with
``deterministic: false``) using per-episode uniforms, so an evaluation run gives the same
record however many episodes are batched beside it. The network runs on the model's ``.npz``
(:mod:`asi_design.policy.model`), never through torch: as one compiled pass over all envs
(:class:`asi_design.policy.actor.CompiledActor`, the default), or in numpy
(:meth:`~asi_design.policy.model.ShooterModel.action_probs`, the reference that pass gives the
actions of). A model that is not a :class:`ShooterModel` (a torch module, a test's stand-in)
always takes the second way.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from asi_design.core.errors import ModelError
from asi_design.core.streams import episode_keys, episode_uniforms, stream_salt
from asi_design.policy.actor import PPO_STREAM, CompiledActor, sample_actions
from asi_design.policy.memory import VisitMemory
from asi_design.policy.model import ShooterModel, input_layout, load_model

__all__ = ["PPOShooter"]

_STREAM = PPO_STREAM  # keeps PPO's draws independent of other policies' streams
_SALT = stream_salt(_STREAM)


class PPOShooter:
    """Acts with a :class:`ShooterModel`; the shipped model when none is given.

    Args:
        model: a loaded model (anything with ``action_probs``, ``obs_dim`` and ``meta``), or
        path: a model file or folder to load.
        deterministic: take the most likely action instead of sampling.
        compiled: run a :class:`ShooterModel` as one compiled pass (the same actions, several
            times faster); False runs it in numpy, the reference.
    """

    def __init__(
        self,
        model: ShooterModel | None = None,
        *,
        path: str | Path | None = None,
        deterministic: bool = False,
        obs_dim: int | None = None,
        compiled: bool = True,
    ):
        self.model = model if model is not None else load_model(path)
        self.deterministic = bool(deterministic)
        self.compiled = bool(compiled)
        self._actor: CompiledActor | None = None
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
            obs = self._remembered(obs, state)
        x = self._stacked(obs, state) if self.frames > 1 else obs
        actor = self._compiled_actor()
        if actor is not None:
            keys, steps = episode_keys(state, len(x))
            return actor.act(x, keys, steps, _SALT, deterministic=self.deterministic)
        p = self.model.action_probs(x)
        return sample_actions(p, None if self.deterministic else episode_uniforms(state, _STREAM, len(x)))

    def _compiled_actor(self) -> CompiledActor | None:
        """The compiled pass for the current ``model`` (built on first use), or None where numpy runs it."""
        if not (self.compiled and isinstance(self.model, ShooterModel)):
            return None
        if self._actor is None or self._actor.model is not self.model:
            self._actor = CompiledActor(self.model)
        return self._actor

    def _remembered(self, obs: np.ndarray, state: Any) -> np.ndarray:
        """``obs`` with the memory's features after it (needs the simulator's state: its shooter positions)."""
        n = len(obs)
        if state is None or getattr(state, "world", None) is None:
            raise ModelError("this model remembers where the shooter has been: it needs the simulator's state")
        if self._memory is None or self._memory.n_envs != n:
            self._memory = VisitMemory(self.memory_map, n)
        return self._memory.inputs(obs, state.world, state.episode_step)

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
