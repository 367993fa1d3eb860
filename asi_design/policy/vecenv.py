"""``ShooterVecEnv``: the batched simulator as a stable-baselines3 ``VecEnv``.

All ``num_envs`` environments advance in one kernel call per step. Finished envs restart
inside the kernel; as SB3 expects, the returned observation of such an env is already the next
episode's first one and the final observation is in ``infos[i]["terminal_observation"]``,
with ``infos[i]["TimeLimit.truncated"]`` true when the time cap (not a rule) ended it.
``infos[i]["episode"]`` carries ``{"r", "l", "t"}`` like SB3's ``Monitor``, so
``ep_info_buffer`` fills without wrapping, and ``infos[i]["record"]`` the episode record when
``record=True``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecFrameStack
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvWrapper

from asi_design.core.defaults import CELL
from asi_design.policy.envs import action_space, observation_space, worlds_from
from asi_design.policy.memory import MemoryMap, VisitMemory
from asi_design.sim import SimConfig, Simulator
from asi_design.sim.kernel import EF_RET, EI_EPISODE

__all__ = ["MemoryVecEnv", "ShooterVecEnv", "with_policy_inputs"]


class ShooterVecEnv(VecEnv):
    """Args: as :class:`asi_design.policy.envs.ShooterEnv`, plus ``n_envs``, ``seed`` and ``record``."""

    def __init__(
        self,
        worlds=None,
        *,
        n_envs: int = 320,
        seed: int = 0,
        config: SimConfig | None = None,
        plan=None,
        cell: float = CELL,
        blocked_exits=(),
        record: bool = False,
    ):
        worlds, config = worlds_from(worlds, plan=plan, cell=cell, blocked_exits=blocked_exits, config=config)
        self.config = config
        self.sim = Simulator(worlds, config=config, n_envs=n_envs, seed=seed, record=record)
        self.render_mode = None
        super().__init__(n_envs, observation_space(config), action_space())
        self._seed = int(seed)
        self._actions = np.zeros(n_envs, np.int64)
        self._t0 = time.time()
        self._started = False

    # --- VecEnv API ---------------------------------------------------------------------------
    def reset(self) -> np.ndarray:
        seed = self._seeds[0] if any(s is not None for s in self._seeds) else None
        if seed is not None:
            self._seed = int(seed)
        self._reset_seeds()
        self._reset_options()
        self._t0 = time.time()
        self._started = True
        return self.sim.reset(seed=self._seed)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions[:] = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self):
        if not self._started:
            self.reset()
        lengths = self.sim.policy_state.episode_step.copy() + 1
        obs, rew, term, trunc = self.sim.step(self._actions)
        done = term | trunc
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        idx = np.flatnonzero(done)
        if idx.size:
            term_obs = self.sim.terminal_obs
            rets = self.sim._fin_f[:, EF_RET]
            recs = {r.run_index: r for r in self.sim.pop_records()} if self.sim.record else {}
            fin_ep = self.sim._fin_i[:, EI_EPISODE]
            now = round(time.time() - self._t0, 6)
            for i in idx:
                info = infos[i]
                info["terminal_observation"] = term_obs[i].copy()
                info["TimeLimit.truncated"] = bool(trunc[i])
                info["episode"] = {"r": float(rets[i]), "l": int(lengths[i]), "t": now}
                rec = recs.get(int(fin_ep[i]))
                if rec is not None:
                    info["record"] = rec
        return obs, rew, done, infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        fn = getattr(self, method_name)
        return [fn(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(self._get_indices(indices))

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs


class MemoryVecEnv(VecEnvWrapper):
    """A :class:`ShooterVecEnv` whose observations end with the shooter's visit memory (:mod:`asi_design.policy.memory`).

    ``infos[i]["terminal_observation"]`` gets the memory of the step before the episode ended
    (its own grid is cleared for the next episode by then), and with ``MemoryMap.ray_walk`` or
    ``furniture_rays`` its rays as the sensor gave them (the state they would be read against is gone; only a truncated
    episode's value estimate reads them).
    """

    def __init__(self, venv: ShooterVecEnv, spec: MemoryMap = MemoryMap()):
        low = np.concatenate([venv.observation_space.low, spec.low])
        high = np.concatenate([venv.observation_space.high, np.ones(spec.dim, np.float32)])
        super().__init__(venv, observation_space=spaces.Box(low, high, dtype=np.float32))
        self.spec = spec
        self.memory = VisitMemory(spec, venv.num_envs)
        self._last = np.zeros((venv.num_envs, spec.dim), np.float32)

    def _with_memory(self, obs: np.ndarray) -> np.ndarray:
        state = self.venv.sim.policy_state
        self._last = self.memory.features(state.world, state.episode_step, obs)
        x = np.concatenate([obs, self._last], axis=1)
        self.memory.walk_rays_into(x, state.world, state.episode_step)
        return x

    def reset(self) -> np.ndarray:
        return self._with_memory(self.venv.reset())

    def step_wait(self):
        before = self._last
        obs, rew, done, infos = self.venv.step_wait()
        for i in np.flatnonzero(done):
            infos[i]["terminal_observation"] = np.concatenate([infos[i]["terminal_observation"], before[i]])
        return self._with_memory(obs), rew, done, infos


def with_policy_inputs(venv: ShooterVecEnv, *, frames: int = 1, memory: MemoryMap | None = None) -> VecEnv:
    """``venv`` wrapped to give what a policy with ``memory`` and ``frames`` reads, as training and ``--adapt`` do.

    The visit memory is appended to each observation first, then the observations are stacked.
    """
    out: VecEnv = venv
    if memory is not None:
        out = MemoryVecEnv(out, memory)
    if frames > 1:
        out = VecFrameStack(out, n_stack=frames)
    return out
