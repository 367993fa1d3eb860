"""Per-episode random streams: uniforms that are a pure function of (episode key, step, stream).

Scripted and learned shooters draw their randomness here instead of from a generator that
advances with the batch, so an episode plays out the same however many episodes run beside it,
and the simulator, the shooters and the policy can all use it without knowing each other.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["SPLITMIX_GAMMA", "SPLITMIX_M1", "SPLITMIX_M2", "episode_keys", "episode_uniforms", "stream_salt"]

# splitmix64's increment and finaliser multipliers (Steele, Lea & Flood, OOPSLA 2014); the
# compiled PPO actor (policy/actor.py) draws the same uniforms with them
SPLITMIX_GAMMA = np.uint64(0x9E3779B97F4A7C15)
SPLITMIX_M1 = np.uint64(0xBF58476D1CE4E5B9)
SPLITMIX_M2 = np.uint64(0x94D049BB133111EB)
_STREAM_MIX = 0x632BE59BD9B4E019


def stream_salt(stream: int) -> np.uint64:
    """The key salt :func:`episode_uniforms` mixes in for ``stream``."""
    return np.uint64(stream * _STREAM_MIX % (1 << 64))


def episode_keys(state: Any, n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Each env's episode key and step as uint64 arrays; ``state`` ``None``: a fixed key, step 0, for ``n`` envs."""
    if state is None:
        return np.zeros(n or 1, np.uint64), np.zeros(n or 1, np.uint64)
    return np.asarray(state.episode_key, np.uint64), np.asarray(state.episode_step).astype(np.uint64)


def episode_uniforms(state: Any, stream: int, n: int | None = None) -> np.ndarray:
    """Uniforms in [0, 1), one per env, a pure function of (episode key, step, ``stream``).

    Args:
        state: anything with ``episode_key`` (uint64) and ``episode_step`` arrays, such as the
            simulator's ``PolicyState``; ``None`` (no simulator at hand) uses a fixed key for
            ``n`` envs.
        stream: separates independent uses within one policy.
        n: number of envs when ``state`` is ``None``.
    """
    keys, steps = episode_keys(state, n)
    with np.errstate(over="ignore"):
        z = (keys ^ stream_salt(stream)) + (steps + np.uint64(1)) * SPLITMIX_GAMMA
        z = (z ^ (z >> np.uint64(30))) * SPLITMIX_M1
        z = (z ^ (z >> np.uint64(27))) * SPLITMIX_M2
        z = z ^ (z >> np.uint64(31))
    return (z >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)
