"""The ``insider`` shooter: it knows the building and where people sat, not where they are now.

The attacker real incidents suggest matters most: someone who knows the plan (its rooms, offices
and classrooms, how many people usually sit in each) but not where people move once it starts.
It sits between ``greedy`` (the rays and nothing else) and the ``oracle`` (every position at every
moment) in the envelope, so a design is judged against an informed attacker who is not
omniscient.

What it knows:

- **the plan**: the shooter grid the kernel moves it on (cells it may enter, when locked doors
  lock: ``cell_lock``) and the building graph's rooms and corridor segments
  (``LayoutPool.cell_node``, the nodes of :mod:`asi_design.world.building` that hold floor, doors
  left out), each with its representative point;
- **the starting rooms**: how many occupants each room holds when the episode starts, read once
  from the :class:`~asi_design.sim.WorldView` at the episode's first step. Positions after the
  start are never read, except as the next two items say;
- **what it sees**: the ray sensor, the same observation ``greedy`` and ``ppo`` read (the
  nearest occupant a ray reports, at the ray's angle and distance);
- **what it hears**: every half second (``replan_every``) it listens, and hears an occupant the
  harm rule can still reach (:meth:`~asi_design.sim.WorldView.harmable`) within ``hearing``
  metres of walking on the shooter grid: sound that carries through open floor and open doors,
  not through walls, nor through a door once it has locked. That search gives the path to them;
- **whom it harmed**: an occupant's state turning to harmed (``OCCUPANT_STATES``), and where
  that happened: the room there expects one victim fewer.

What it does: it plans a **sweep** over the rooms, always walking to the room with the most
expected victims per second of travel (``(victims + 1e-4) / (walking time + 1 s)``; walking
time = the shortest path on the shooter grid, :func:`~asi_design.shooters._grid_paths.settle_targets`,
over the shooter's speed). A room is **swept**, and leaves the plan, once the shooter stands
within ``sweep_radius`` of its representative point (on its way to another room too); when
every room is swept it starts a new sweep. It commits to the room it chose until that room is
swept or can no longer be reached (a door locked on the way); when it **sees** an occupant it
walks the path to where the ray saw it (re-planned every ``replan_every`` while in sight), when
it **hears** one it walks the path to that one, and when the chase ends (nobody seen or heard,
and the last sighting reached, or someone harmed) it re-plans the sweep from where it stands.

It walks paths as the ``oracle`` does, with only the five actions, at the simulator's speed and
turn rate, never bumping; the path search and every move respect lock times, so it never walks
through a locked door. It draws no random numbers: an episode is a pure function of its state,
so runs do not depend on batching. It runs per env in parallel (numba ``prange`` over groups of
envs, each group with its own scratch arrays).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from asi_design.core.errors import SimulationError
from asi_design.shooters._grid_paths import move_masks
from asi_design.shooters._sweep import N_STATE, PATH_CELLS, S_CAREFUL, S_STEP, act_all
from asi_design.sim.pool import LI_NNODES, LI_NX, LI_NY
from asi_design.sim.rooms import room_cells

__all__ = ["InsiderShooter"]


class InsiderShooter:
    """The shooter who knows the plan and the starting rooms (see the module docstring).

    Args:
        replan_every: seconds between fresh paths to what it is after, and between listens.
        hearing: metres of walking (through open floor and doors) within which it hears an
            occupant; 0: it hears nothing.
        sweep_radius: metres from a room's point within which the room counts as swept.
        lookahead: metres along the path within which it aims at the farthest cell it can walk
            to in a straight line (as the oracle).
        arc_angle: degrees of heading error up to which it moves forward while turning.
        margin: clearance, as a fraction of a cell, that a straight walk keeps from blocked cells.
    """

    def __init__(
        self,
        *,
        replan_every: float = 0.5,
        hearing: float = 8.0,
        sweep_radius: float = 1.0,
        lookahead: float = 4.0,
        arc_angle: float = 45.0,
        margin: float = 0.2,
    ):
        if not (
            replan_every > 0
            and hearing >= 0
            and sweep_radius > 0
            and lookahead > 0
            and 0 < arc_angle <= 180
            and 0 <= margin < 0.5
        ):
            raise SimulationError(
                "insider shooter: need replan_every > 0, hearing >= 0, sweep_radius > 0, lookahead > 0, "
                "0 < arc_angle <= 180, 0 <= margin < 0.5"
            )
        self.replan_every = float(replan_every)
        self.hearing = float(hearing)
        self.sweep_radius = float(sweep_radius)
        self.lookahead = float(lookahead)
        self.arc_angle = float(arc_angle)
        self.margin = float(margin)
        self._pool = None
        self._E = -1
        self._M = -1
        self._groups = -1

    def reset(self, n_envs: int) -> None:
        """Forget every env's plan (``run_episodes`` calls this before a batch)."""
        self._E = -1

    def _setup(self, world, E: int) -> None:
        groups = max(1, min(E, numba.get_num_threads()))
        M = world.occupant_x.shape[1]
        if world.pool is self._pool and E == self._E and groups == self._groups and M == self._M:
            return
        pool = world.pool
        cells = int((pool.lay_i[:, LI_NY] * pool.lay_i[:, LI_NX]).max())
        nodes = max(1, int(pool.lay_i[:, LI_NNODES].max()))
        self._pool, self._E, self._groups, self._M = pool, E, groups, M
        plan = np.zeros((E, N_STATE), np.int64)
        plan[:, S_STEP] = -2  # no step seen yet
        plan[:, S_CAREFUL] = -1
        self._mem = (
            plan,
            np.zeros((E, PATH_CELLS), np.int64),  # path
            np.zeros((E, 2), np.float64),  # the chase's point
            np.zeros((E, nodes), np.float64),  # expected victims per room
            np.zeros((E, nodes), np.uint8),  # swept
            np.zeros((E, M), np.uint8),  # harmed, and counted
        )
        moves, locked, links = move_masks(pool)
        self._pool_args = (
            pool.lay_i,
            pool.lay_f,
            pool.cell_flags,
            pool.cell_lock,
            np.ascontiguousarray(pool.cell_node),
            moves,
            locked,
            links,
            room_cells(pool),
        )
        # per group: search id, goal stamp and its occupant, visit stamp, distance, predecessor, heap cells, keys, positions
        self._scratch = (np.zeros(groups, np.int32),) + tuple(
            np.zeros((groups, cells), np.float64 if k in (3, 6) else np.int32) for k in range(8)
        )
        cfg = world.config
        dt = cfg.dt
        self._angles = np.radians(np.asarray(cfg.ray_angles_deg, np.float64))
        self._P = np.array(
            [
                cfg.shooter_speed * dt,
                math.radians(cfg.turn_rate) * dt,
                dt,
                max(1, int(round(self.replan_every / dt))),
                self.lookahead,
                self.margin,
                math.radians(self.arc_angle),
                self.hearing,
                self.sweep_radius,
                cfg.ray_length,
            ],
            np.float64,
        )

    def act(self, obs: np.ndarray, state: Any) -> np.ndarray:
        world = getattr(state, "world", None)
        if world is None:
            raise SimulationError(
                "the insider shooter reads the plan and the starting rooms from the simulator: run it in "
                "asi_design.sim (run_episodes or Simulator), which hands it a PolicyState with a world view"
            )
        E = len(obs)
        self._setup(world, E)
        out = np.zeros(E, np.int64)
        act_all(
            out,
            self._P,
            np.ascontiguousarray(obs, dtype=np.float32),
            self._angles,
            world.alive,
            world.shooter,
            world.layout,
            world.n_occupants,
            world.occupant_x,
            world.occupant_y,
            world.harmable(),
            world.status,
            world.step,
            self._pool_args,
            self._mem,
            self._scratch,
        )
        return out
