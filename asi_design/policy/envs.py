"""``ShooterEnv``: one incident as a plain gymnasium environment (``asi_design/Shooter-v0``).

A thin view of a one-env :class:`~asi_design.sim.Simulator`: same kernel, same rules, same
observation, one episode at a time. For training use the batched
:class:`asi_design.policy.vecenv.ShooterVecEnv`; this class is for single episodes, tools that
expect the gymnasium API, and ``gymnasium.utils.env_checker``.

Observation: float32 ``Box(0, 1, (38,))`` with the default 7 rays: per ray (centre first, then
+k/-k alternating, + = left) one-hot [exterior wall, interior wall, occupant], a miss flag and
hit distance / ray length (1 on a miss); then time since the last target / timeout, a bumped-
into-a-wall-last-step flag and elapsed time / time cap. Actions: ``Discrete(5)``, see
:data:`asi_design.sim.ACTION_NAMES`.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from asi_design.core.defaults import CELL
from asi_design.io.registry import load_plan
from asi_design.sim import ACTION_NAMES, N_ACTIONS, SimConfig, Simulator
from asi_design.sim.config import STUDY_EPISODE_RULES
from asi_design.world.ascii import demo_office
from asi_design.world.build import build_world

__all__ = ["ENV_ID", "ShooterEnv", "action_space", "observation_space", "worlds_from"]

ENV_ID = "asi_design/Shooter-v0"


def observation_space(config: SimConfig) -> gym.spaces.Box:
    return gym.spaces.Box(0.0, 1.0, shape=(config.obs_dim,), dtype=np.float32)


def action_space() -> gym.spaces.Discrete:
    return gym.spaces.Discrete(N_ACTIONS)


def worlds_from(worlds=None, *, plan=None, cell: float = CELL, blocked_exits=(), config: SimConfig | None = None):
    """Resolve the world arguments the envs accept into ``([(Grid, NavFields)], config)``.

    ``plan`` is a path or a :class:`~asi_design.plan.floorplan.FloorPlan` (rasterised here, and its
    occupant count used unless the config sets one); with neither, the built-in demo office.
    Without a ``config`` the envs learn in the study's episode (the ``default`` preset with
    :data:`~asi_design.sim.config.STUDY_EPISODE_RULES`): short episodes, as the study trained.
    ``asi-design train`` now learns in the preset's own incident instead (``TrainConfig.episode``);
    pass ``config=SimConfig.preset("default")`` for that here.
    """
    config = config or SimConfig.preset("default", **STUDY_EPISODE_RULES)
    if worlds is None and plan is not None:
        if not hasattr(plan, "outline"):
            plan = load_plan(plan)
        worlds = [build_world(plan, cell=cell, blocked_exits=blocked_exits)]
        if config.occupants is None and config.occupants_range is None:
            config = config.replace(occupants=int(plan.occupant_count))
    elif worlds is None:
        worlds = [demo_office(cell=cell)]
    elif isinstance(worlds, tuple) and len(worlds) == 2 and not isinstance(worlds[0], tuple):
        worlds = [worlds]
    return list(worlds), config


class ShooterEnv(gym.Env):
    """One active-shooter incident per episode.

    Args:
        worlds: ``(Grid, NavFields)`` or a list of them (each episode draws one).
        plan: instead of ``worlds``, a plan path or ``FloorPlan``.
        config: simulation rules; or ``preset`` by name, with the study's episode rules (an
            exterior-wall touch or 20 s without a new target ends it; the envs are for learning).
        cell, blocked_exits: rasterisation options for ``plan``.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": [], "render_fps": 10}

    def __init__(
        self,
        worlds=None,
        *,
        plan=None,
        config: SimConfig | None = None,
        preset: str | None = None,
        cell: float = CELL,
        blocked_exits=(),
        render_mode: str | None = None,
    ):
        if preset is not None and config is None:
            config = SimConfig.preset(preset, **STUDY_EPISODE_RULES)
        worlds, config = worlds_from(worlds, plan=plan, cell=cell, blocked_exits=blocked_exits, config=config)
        self.config = config
        self.sim = Simulator(worlds, config=config, n_envs=1, seed=0)
        self.observation_space = observation_space(config)
        self.action_space = action_space()
        self.render_mode = render_mode
        self.action_names = ACTION_NAMES
        self._action = np.zeros(1, np.int64)
        self._needs_reset = True

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        run_seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**63 - 1))
        obs = self.sim.reset(seed=run_seed)
        self._needs_reset = False
        return obs[0], {"seed": run_seed}

    def step(self, action):
        if self._needs_reset:
            raise gym.error.ResetNeeded("call reset() before step() (the episode has ended)")
        self._action[0] = int(action)
        obs, rew, term, trunc = self.sim.step(self._action)
        info: dict[str, Any] = {}
        if term[0] or trunc[0]:
            obs = self.sim.terminal_obs
            self._needs_reset = True
            recs = self.sim.pop_records()
            if recs:
                info["record"] = recs[0]
        return obs[0].copy(), float(rew[0]), bool(term[0]), bool(trunc[0]), info


def _register() -> None:
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="asi_design.policy.envs:ShooterEnv")


_register()
