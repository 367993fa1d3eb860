"""Scripted baselines: a random walk and a greedy shooter that uses only the same rays as PPO.

Both are honest yardsticks for the trained policy: if PPO cannot beat ``greedy`` on a layout,
its numbers say more about the layout than about learning.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from asi_design.core.streams import episode_uniforms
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
