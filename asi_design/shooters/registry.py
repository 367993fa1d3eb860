"""The registry of shooter policies, and building one from what a user typed.

A policy implements :class:`Shooter`: ``act(obs, state) -> int[E]`` with ``obs`` the float32
``(E, D)`` observations and ``state`` the simulator's :class:`~asi_design.sim.PolicyState`
(per-env episode key and step). Policies that need randomness draw it from
:func:`asi_design.core.streams.episode_uniforms`, keyed by (episode, step), so an episode plays
out the same however it is batched. ``SHOOTERS`` maps names to factories: the built-ins
``random``, ``greedy``, ``ppo`` (the shipped model), ``insider`` (knows the plan and where people
sat at the start), ``oracle`` (full information, the worst case) and ``none`` (nobody shoots: an
evacuation drill), then what plugins provide through the ``asi_design_shooter_policies`` hook.

Calls into a policy are guarded: a factory that raises (:func:`get_shooter`), an object without
``act`` (:func:`check_shooter`), and an ``act`` or ``reset`` that raises or returns actions
breaking the rule below (:func:`asi_design.sim.run_episodes`) end the command with one
:class:`~asi_design.core.errors.PluginError` line naming the policy as :func:`shooter_label`
does (``plugin 'asi_extra' (asi-extra 0.1.0) shooter 'camper'``, ``built-in shooter
'greedy'``). An :class:`~asi_design.core.errors.AsiDesignError` the policy raises on purpose
(a :class:`~asi_design.core.errors.ModelError`, say) passes on as it is.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from asi_design.core.canonical import config_hash
from asi_design.core.errors import AsiDesignError, PluginError
from asi_design.plugins.registry import PluginRegistry
from asi_design.shooters.insider import InsiderShooter
from asi_design.shooters.oracle import OracleShooter
from asi_design.shooters.ppo import PPOShooter
from asi_design.shooters.scripted import GreedyShooter, NoShooter, RandomShooter

__all__ = [
    "SHOOTERS",
    "Shooter",
    "check_shooter",
    "get_shooter",
    "register_shooter",
    "shooter_from_spec",
    "shooter_label",
]


@runtime_checkable
class Shooter(Protocol):
    """Chooses one action (see :data:`asi_design.sim.ACTION_NAMES`) per env.

    ``act(obs, state)`` returns an array of shape ``(E,)`` (one action per env, ``E =
    len(obs)``) of an integer dtype, each value in ``0 .. N_ACTIONS - 1`` (0 forward,
    1 forward + left, 2 forward + right, 3 turn left, 4 turn right). A float array is taken when
    every value is a whole number in that range (``2.0``); anything else (a scalar, another
    shape, ``1.5``, ``7``, action names, booleans) is a
    :class:`~asi_design.core.errors.PluginError` naming the policy. An optional
    ``reset(n_envs)`` is called before each batch of episodes.
    """

    def act(self, obs: np.ndarray, state: Any) -> np.ndarray: ...


def _accept(item: Any) -> tuple[str, Callable[..., Shooter]]:
    if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], str) and callable(item[1])):
        raise AsiDesignError(f"{item!r} is not a (name, factory) pair")
    return item


SHOOTERS: PluginRegistry[Callable[..., Shooter]] = PluginRegistry(
    "shooter policy", hook="asi_design_shooter_policies", kind="shooter", accept=_accept
)


def register_shooter(name: str, factory: Callable[..., Shooter], *, replace: bool = False) -> None:
    """Register a policy factory in code; plugins use the hook instead."""
    SHOOTERS.register(name, factory, replace=replace)


def get_shooter(name: str, **options: Any) -> Shooter:
    """Build the registered policy ``name`` (unknown names fail with "did you mean").

    Raises:
        UnknownNameError: an unknown name.
        PluginError: the factory raised (other than an AsiDesignError, which passes on), naming it.
    """
    factory = SHOOTERS.get(name)
    try:
        return factory(**options)
    except AsiDesignError:
        raise
    except (Exception, SystemExit) as exc:  # a plugin calling sys.exit() must not end the command
        raise PluginError.failed(SHOOTERS.describe(name), "factory()", exc) from exc


def shooter_label(spec: str) -> str:
    """How errors name the shooter ``spec`` (a registered name or a model folder or file).

    ``plugin 'asi_extra' (asi-extra 0.1.0) shooter 'camper'``; ``built-in shooter 'greedy'``;
    ``built-in shooter 'ppo' (model runs/m1)`` for a model folder.
    """
    if spec in SHOOTERS:
        return SHOOTERS.describe(spec)
    return f"{SHOOTERS.describe('ppo')} (model {spec})"


def _ppo(**options: Any) -> Shooter:
    """The learned shooter: the shipped PPO model, or the one at ``path``."""
    return PPOShooter(**options)


register_shooter("random", RandomShooter)
register_shooter("none", NoShooter)
register_shooter("greedy", GreedyShooter)
register_shooter("ppo", _ppo)
register_shooter("insider", InsiderShooter)
register_shooter("oracle", OracleShooter)


def shooter_from_spec(spec: str) -> Shooter:
    """The shooter a user named: a registered name, or a model folder or file (``.npz``, ``.pt``) for PPO.

    Raises:
        UnknownNameError: an unknown name (with "did you mean").
    """
    if spec in SHOOTERS:
        return get_shooter(spec)
    if Path(spec).is_dir() or Path(spec).suffix in (".pt", ".npz"):
        return get_shooter("ppo", path=spec)
    return get_shooter(spec)  # raises "unknown shooter policy ... (did you mean ...)"


def check_shooter(spec: str) -> str | None:
    """Check that ``spec`` (a shooter name or model folder) can be built; return its fingerprint.

    The fingerprint (of a learned shooter's metadata) is part of a variant's configuration, so
    a store made with another model is not resumed with this one.

    Raises:
        ModelError: a model that cannot be loaded.
        UnknownNameError: an unknown name (with "did you mean").
        PluginError: the policy's factory failed, or built something without ``act``.
    """
    shooter = shooter_from_spec(spec)
    if not callable(getattr(shooter, "act", None)):
        raise PluginError(
            f"{shooter_label(spec)}: factory() returned {type(shooter).__name__}, which has no act(obs, state) method"
        )
    meta = getattr(shooter, "meta", None)
    if isinstance(meta, Mapping):
        return config_hash({k: v for k, v in meta.items() if k not in ("created",)})[:16]
    return None
