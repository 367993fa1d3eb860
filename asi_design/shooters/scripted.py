"""Scripted baselines: a random walk and a greedy shooter that uses only the same rays as PPO.

Both are honest yardsticks for the trained policy: if PPO cannot beat ``greedy`` on a layout,
its numbers say more about the layout than about learning.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from asi_design.core.streams import episode_keys, episode_uniforms, stream_salt
from asi_design.policy.actor import episode_uniform
from asi_design.sim.config import N_ACTIONS, RAY_VALUES, SELF_VALUES

__all__ = ["GreedyShooter", "NoShooter", "RandomShooter"]

FORWARD, FORWARD_LEFT, FORWARD_RIGHT, TURN_LEFT, TURN_RIGHT = range(5)


class NoShooter:
    """Nobody shoots: ``--shooter none``, an evacuation with no incident (a drill).

    ``present = False`` tells :func:`asi_design.sim.run_episodes` to run with
    ``SimConfig.shooter_present`` false: no shooter in the building, nobody harmed, no shots to
    hear and nobody to see; with the awareness model the alarm sounds at 0 s and is everyone's
    cue. The actions it returns are ignored.
    """

    present = False

    def act(self, obs: np.ndarray, state: Any = None) -> np.ndarray:
        return np.zeros(len(obs), np.int64)


class RandomShooter:
    """Uniformly random actions: a random walk."""

    def act(self, obs: np.ndarray, state: Any = None) -> np.ndarray:
        u = episode_uniforms(state, 1, len(obs))
        return np.minimum((u * N_ACTIONS).astype(np.int64), N_ACTIONS - 1)


class GreedyShooter:
    """Turn toward the nearest occupant a ray sees; else avoid walls close ahead; else wander.

    Rays are read in the ML-Agents order the simulator writes (centre, then +k/-k
    alternating, + = left). Only the observation is used, never the geometry.

    Args:
        ray_length: metres the sensor's distance fraction is relative to.
        wall_ahead: turn away when the centre ray hits a wall closer than this (metres).
        wall_side: steer away from a wall this close on the first side rays (metres).
        wander: probability per step of a random forward turn while nothing is in sight.
    """

    def __init__(
        self, *, ray_length: float = 20.0, wall_ahead: float = 1.5, wall_side: float = 0.7, wander: float = 0.2
    ):
        self.ray_length = ray_length
        self.wall_ahead = wall_ahead
        self.wall_side = wall_side
        self.wander = wander

    def act(self, obs: np.ndarray, state: Any = None) -> np.ndarray:
        obs = np.asarray(obs)
        E, D = obs.shape
        R = (D - SELF_VALUES) // RAY_VALUES
        params = (self.ray_length, self.wall_ahead, self.wall_side, self.wander)
        if obs.dtype in _COMPILED_DTYPES and 1 <= R <= _PAIRWISE_BLOCK and all(type(p) in (int, float) for p in params):
            keys, steps = episode_keys(state, E)
            if keys.shape == (E,) and steps.shape == (E,):
                rays = obs[:, : R * RAY_VALUES].reshape(E, R, RAY_VALUES)
                t = obs.dtype.type  # Python numbers meet the observation in its precision, as in NumPy
                out = np.empty(E, np.int64)
                _greedy(rays, keys, steps, t(params[0]), t(params[1]), t(params[2]), float(params[3]), out)
                return out
        return self._act_numpy(obs, state)

    def _act_numpy(self, obs: np.ndarray, state: Any = None) -> np.ndarray:
        """:meth:`act` in NumPy: what the compiled :func:`_greedy` computes, for the inputs it does not take."""
        E, D = obs.shape
        R = (D - SELF_VALUES) // RAY_VALUES
        rays = obs[:, : R * RAY_VALUES].reshape(E, R, RAY_VALUES)
        dist = rays[:, :, 4] * self.ray_length  # a miss reads as the full length
        k = np.arange(R)
        side = np.where(k == 0, 0, np.where(k % 2 == 1, 1, -1))  # +1 left, -1 right
        u1 = episode_uniforms(state, 2, E)
        u2 = episode_uniforms(state, 3, E)

        # wander: mostly forward, sometimes a forward turn
        act = np.where(u1 < self.wander / 2, FORWARD_LEFT, np.where(u1 < self.wander, FORWARD_RIGHT, FORWARD))

        # walls: spin away from a wall ahead toward the more open side; veer off a close side wall
        left_open = np.where(side == 1, dist, 0).sum(axis=1)
        right_open = np.where(side == -1, dist, 0).sum(axis=1)
        turn_left = (left_open > right_open) | ((left_open == right_open) & (u2 < 0.5))
        blocked = (rays[:, 0, 0] + rays[:, 0, 1] > 0) & (dist[:, 0] < self.wall_ahead)
        act = np.where(blocked, np.where(turn_left, TURN_LEFT, TURN_RIGHT), act)
        if R >= 3:
            wall1 = rays[:, 1:3, 0] + rays[:, 1:3, 1] > 0
            close_l = wall1[:, 0] & (dist[:, 1] < self.wall_side)
            close_r = wall1[:, 1] & (dist[:, 2] < self.wall_side)
            act = np.where(~blocked & close_l & ~close_r, FORWARD_RIGHT, act)
            act = np.where(~blocked & close_r & ~close_l, FORWARD_LEFT, act)

        # targets: head for the nearest occupant seen
        occ = rays[:, :, 2] > 0.5
        seen = occ.any(axis=1)
        nearest = np.where(occ, dist, np.inf).argmin(axis=1)
        s = side[nearest]
        chase = np.where(s == 0, FORWARD, np.where(s == 1, FORWARD_LEFT, FORWARD_RIGHT))
        return np.where(seen, chase, act).astype(np.int64)


_COMPILED_DTYPES = (np.dtype(np.float32), np.dtype(np.float64))
_PAIRWISE_BLOCK = 128  # rays up to which _row_sum adds in NumPy's order (its pairwise block)
_SALT2, _SALT3 = stream_salt(2), stream_salt(3)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _row_sum(a):  # pragma: no cover - compiled
    """``a.sum()`` for a row of at most :data:`_PAIRWISE_BLOCK` values, added in NumPy's pairwise order (same bits)."""
    n = a.shape[0]
    res = a.dtype.type(0)
    if n < 8:
        for i in range(n):
            res += a[i]
        return res
    r0, r1, r2, r3, r4, r5, r6, r7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
    i = 8
    while i < n - (n % 8):
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[i]
        i += 1
    return res


@njit(cache=True, nogil=True, error_model="numpy")
def _greedy(rays, keys, steps, ray_length, wall_ahead, wall_side, wander, out):  # pragma: no cover - compiled
    """:meth:`GreedyShooter._act_numpy`, one env at a time: the same actions from the same observations.

    ``rays`` is ``(E, R, RAY_VALUES)``; the thresholds come in the observation's precision, as
    NumPy compares them; the side sums add in NumPy's order; ``argmin``'s first minimum (a NaN
    first) picks the target.
    """
    E, R = rays.shape[0], rays.shape[1]
    dist = np.empty(R, rays.dtype)
    left = np.zeros(R, rays.dtype)
    right = np.zeros(R, rays.dtype)
    target = np.empty(R, rays.dtype)  # the distance to an occupant a ray sees, else inf
    for e in range(E):
        seen = False
        for k in range(R):
            d = rays[e, k, 4] * ray_length
            dist[k] = d
            if k > 0 and k % 2 == 1:
                left[k] = d
            elif k > 0:
                right[k] = d
            occupant = rays[e, k, 2] > 0.5
            seen = seen or occupant
            target[k] = d if occupant else np.inf
        nearest = 0  # argmin: the first NaN, else the first minimum
        best = target[0]
        if not np.isnan(best):
            for k in range(1, R):
                if np.isnan(target[k]):
                    nearest = k
                    break
                if target[k] < best:
                    nearest, best = k, target[k]
        u1 = episode_uniform(keys[e], steps[e], _SALT2)
        u2 = episode_uniform(keys[e], steps[e], _SALT3)
        act = FORWARD_LEFT if u1 < wander / 2 else (FORWARD_RIGHT if u1 < wander else FORWARD)
        left_open, right_open = _row_sum(left), _row_sum(right)
        turn_left = (left_open > right_open) or (left_open == right_open and u2 < 0.5)
        blocked = (rays[e, 0, 0] + rays[e, 0, 1] > 0) and (dist[0] < wall_ahead)
        if blocked:
            act = TURN_LEFT if turn_left else TURN_RIGHT
        if R >= 3:
            close_l = (rays[e, 1, 0] + rays[e, 1, 1] > 0) and (dist[1] < wall_side)
            close_r = (rays[e, 2, 0] + rays[e, 2, 1] > 0) and (dist[2] < wall_side)
            if not blocked and close_l and not close_r:
                act = FORWARD_RIGHT
            if not blocked and close_r and not close_l:
                act = FORWARD_LEFT
        if seen:
            s = 0 if nearest == 0 else (1 if nearest % 2 == 1 else -1)
            act = FORWARD if s == 0 else (FORWARD_LEFT if s == 1 else FORWARD_RIGHT)
        out[e] = act
