"""Shooter policies: what decides the shooter's action from its sensor, for a whole batch at once.

A policy implements :class:`Shooter`: ``act(obs, state) -> int[E]`` with ``obs`` the float32
``(E, D)`` observations and ``state`` the simulator's :class:`~asi_design.sim.PolicyState`
(per-env episode key and step). Policies that need randomness draw it from
:func:`episode_uniforms`, keyed by (episode, step), so an episode plays out the same however
it is batched. ``SHOOTERS`` maps names to factories; ``get_shooter("greedy")`` builds one.
The PPO shooter registers itself here too (``asi_design.policy``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np

from asi_design.registry import Registry

__all__ = ["Shooter", "SHOOTERS", "register_shooter", "get_shooter", "episode_uniforms"]


@runtime_checkable
class Shooter(Protocol):
    """Chooses one action (see :data:`asi_design.sim.ACTION_NAMES`) per env."""

    def act(self, obs: np.ndarray, state: Any) -> np.ndarray: ...


SHOOTERS: Registry[Callable[..., Shooter]] = Registry("shooter policy")

_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)


def episode_uniforms(state: Any, stream: int, n: int | None = None) -> np.ndarray:
    """Uniforms in [0, 1), one per env, a pure function of (episode key, step, ``stream``).

    ``stream`` separates independent uses within one policy; with ``state=None`` (no
    simulator at hand) a fixed key is used for ``n`` envs.
    """
    if state is None:
        keys = np.zeros(n or 1, np.uint64)
        steps = np.zeros(n or 1, np.uint64)
    else:
        keys = np.asarray(state.episode_key, np.uint64)
        steps = np.asarray(state.episode_step).astype(np.uint64)
    with np.errstate(over="ignore"):
        z = (keys ^ np.uint64(stream * 0x632BE59BD9B4E019 % (1 << 64))) + (steps + np.uint64(1)) * _GAMMA
        z = (z ^ (z >> np.uint64(30))) * _M1
        z = (z ^ (z >> np.uint64(27))) * _M2
        z = z ^ (z >> np.uint64(31))
    return (z >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)


def register_shooter(name: str, factory: Callable[..., Shooter], *, replace: bool = False) -> None:
    SHOOTERS.register(name, factory, replace=replace)


def get_shooter(name: str, **options: Any) -> Shooter:
    """Build the registered policy ``name`` (unknown names fail with "did you mean")."""
    return SHOOTERS.get(name)(**options)


from asi_design.shooters.scripted import GreedyShooter, RandomShooter  # noqa: E402

register_shooter("random", RandomShooter)
register_shooter("greedy", GreedyShooter)

__all__ += ["RandomShooter", "GreedyShooter"]


def _ppo(**options: Any) -> Shooter:
    # torch and the model load only when someone asks for the PPO shooter.
    from asi_design.policy.ppo import PPOShooter

    return PPOShooter(**options)


register_shooter("ppo", _ppo)
