"""The ``oracle`` shooter: full information, shortest paths, the same body and the same rules.

A worst-case reference for a design: what an attacker who knows where everyone is at every
moment could do, with no training, on any plan. It bounds what the learned shooter leaves on
the table (PPO harm / oracle harm) and shows an architect a design against a fully informed
attacker beside a naive (``greedy``) and a learned (``ppo``) one.

It reads the simulator's whole state (:class:`asi_design.sim.WorldView`), never the ray sensor.
Every ``replan_every`` seconds, and at once when its target can no longer be harmed, it searches
the shooter grid (:func:`asi_design.shooters._grid_paths.nearest_target`: cells the shooter may
enter, 8-connected without corner cutting, as the kernel moves it) from its cell to the nearest
occupant the harm rule can still reach (active, or sheltered where the hiding place does not
protect yet: :meth:`~asi_design.sim.WorldView.harmable`). It then walks that path using only
the five actions, at the simulator's speed and turn rate: it aims at the farthest cell of the
path within ``lookahead`` metres it can walk to in a straight line (at the occupant itself once
that is in straight reach), goes forward when the heading error is within half a turn step,
forward and turning when it is within ``arc_angle`` degrees, and turns on the spot otherwise;
an action that would bump is never taken (a turn on the spot is taken instead), so the oracle
never touches a wall, and under the ``paper`` rules never ends its episode on an exterior wall.
The kernel applies the harm rule as for every shooter.

It draws no random numbers: an episode is a pure function of its state, so runs do not depend
on batching. The search runs per env in parallel (numba ``prange`` over groups of envs, each
group with its own scratch arrays).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np
from numba import njit, prange

from asi_design.core.errors import SimulationError
from asi_design.shooters._grid_paths import (
    PATH_WINDOW,
    cell_centre,
    cell_of,
    free,
    index_on_path,
    move_masks,
    nearest_on_path,
    nearest_target,
    steer,
    store_path,
    waypoint,
    wrap_angle,
)
from asi_design.sim.pool import LF_CELL, LF_X0, LF_Y0, LI_CELL_OFF, LI_NX, LI_NY

__all__ = ["OracleShooter"]

FORWARD, FORWARD_LEFT, FORWARD_RIGHT, TURN_LEFT, TURN_RIGHT = range(5)
_PATH_CELLS = 512  # cells of a path kept: replanning comes long before the shooter walks off their end
# per-env plan state columns (int64)
_S_TARGET, _S_PLAN_STEP, _S_LEN, _S_IDX, _S_STEP, _S_CAREFUL = range(6)
_N_S = 6


@njit(cache=True, inline="always")
def _grid(lay_i, lay_f, l):
    """Layout ``l``'s grid: rows, columns, offset of its cells in the pool, cell size, origin x and y."""
    return lay_i[l, LI_NY], lay_i[l, LI_NX], lay_i[l, LI_CELL_OFF], lay_f[l, LF_CELL], lay_f[l, LF_X0], lay_f[l, LF_Y0]


@njit(cache=True)
def _plan(
    e,
    g,
    step,
    t,
    shooter,
    nocc,
    ox,
    oy,
    harm,
    lay_i,
    lay_f,
    flags,
    lock,
    l,
    sec_per_cell,
    plan,
    path,
    sid,
    moves,
    locked,
    links,
    tmark,
    tocc,
    stamp,
    dist,
    prev,
    heap,
    hkey,
    hpos,
):
    """Search env ``e``'s nearest harmable occupant from the shooter's cell; store its path in ``path[e]``.

    Each harmable occupant marks its cell as a goal, or, on a cell the shooter cannot enter,
    the free cells around it (the harm radius reaches it from there).
    """
    ny, nx, off, cell, x0, y0 = _grid(lay_i, lay_f, l)
    sid[g] += 1
    s = sid[g]
    tm = tmark[g]
    to = tocc[g]
    for j in range(nocc[e]):
        if not harm[e, j]:
            continue
        c = int(math.floor((np.float64(ox[e, j]) - x0) / cell))
        r = int(math.floor((np.float64(oy[e, j]) - y0) / cell))
        if free(flags, lock, off, ny, nx, r, c, t):
            tm[r * nx + c] = s
            to[r * nx + c] = j
            continue
        for dr in range(-1, 2):
            for dc in range(-1, 2):
                if free(flags, lock, off, ny, nx, r + dr, c + dc, t):
                    tm[(r + dr) * nx + c + dc] = s
                    to[(r + dr) * nx + c + dc] = j
    src_c = int(math.floor((shooter[e, 0] - x0) / cell))
    src_r = int(math.floor((shooter[e, 1] - y0) / cell))
    plan[e, _S_PLAN_STEP] = step
    plan[e, _S_IDX] = 0
    plan[e, _S_LEN] = 0
    plan[e, _S_TARGET] = -1
    if not (0 <= src_r < ny and 0 <= src_c < nx):
        return
    goal = nearest_target(
        src_r * nx + src_c,
        s,
        moves,
        locked,
        links,
        flags,
        lock,
        off,
        ny,
        nx,
        t,
        sec_per_cell,
        tm,
        stamp[g],
        dist[g],
        prev[g],
        heap[g],
        hkey[g],
        hpos[g],
    )
    if goal < 0:
        return
    plan[e, _S_LEN] = store_path(src_r * nx + src_c, goal, prev[g], path[e])
    plan[e, _S_TARGET] = to[goal]


@njit(cache=True)
def _act_env(
    e,
    g,
    P,
    shooter,
    layout,
    nocc,
    ox,
    oy,
    harm,
    steps,
    lay_i,
    lay_f,
    flags,
    lock,
    plan,
    path,
    sid,
    moves,
    locked,
    links,
    tmark,
    tocc,
    stamp,
    dist,
    prev,
    heap,
    hkey,
    hpos,
):
    """One env's action: replan if due, pick the waypoint, steer to it without bumping."""
    sh_step, turn, dt, replan, look_m, margin_frac, arc = P[0], P[1], P[2], P[3], P[4], P[5], P[6]
    l = layout[e]
    ny, nx, off, cell, x0, y0 = _grid(lay_i, lay_f, l)
    step = steps[e]
    t = step * dt
    sec_per_cell = cell * dt / sh_step
    if step == 0 or plan[e, _S_STEP] != step - 1:  # a new episode (or the first call): forget the old plan
        plan[e, _S_LEN] = 0
        plan[e, _S_TARGET] = -1
        plan[e, _S_PLAN_STEP] = -(1 << 40)
        plan[e, _S_CAREFUL] = -1
    plan[e, _S_STEP] = step
    x = shooter[e, 0]
    y = shooter[e, 1]
    h = shooter[e, 2]
    tj = plan[e, _S_TARGET]
    if step - plan[e, _S_PLAN_STEP] >= replan or (tj >= 0 and not harm[e, tj]):
        _plan(
            e,
            g,
            step,
            t,
            shooter,
            nocc,
            ox,
            oy,
            harm,
            lay_i,
            lay_f,
            flags,
            lock,
            l,
            sec_per_cell,
            plan,
            path,
            sid,
            moves,
            locked,
            links,
            tmark,
            tocc,
            stamp,
            dist,
            prev,
            heap,
            hkey,
            hpos,
        )
    look = max(1, int(look_m / cell))
    # progress: the path cell nearest the shooter among those not yet passed (the shooter cuts
    # corners of the cell path, so it is seldom exactly on it)
    for _attempt in range(2):
        n = plan[e, _S_LEN]
        if plan[e, _S_TARGET] < 0 or n == 0:
            return TURN_LEFT  # nobody reachable: stay put until the next search
        k0 = plan[e, _S_IDX]
        found, bd = nearest_on_path(path[e], k0, min(n, k0 + look + PATH_WINDOW), x, y, nx, cell, x0, y0)
        if bd <= (2.0 * cell) ** 2 or plan[e, _S_PLAN_STEP] == step:
            break
        _plan(
            e,
            g,
            step,
            t,
            shooter,
            nocc,
            ox,
            oy,
            harm,
            lay_i,
            lay_f,
            flags,
            lock,
            l,
            sec_per_cell,
            plan,
            path,
            sid,
            moves,
            locked,
            links,
            tmark,
            tocc,
            stamp,
            dist,
            prev,
            heap,
            hkey,
            hpos,
        )  # off the path: plan afresh from here
    tj = plan[e, _S_TARGET]
    plan[e, _S_IDX] = found
    here = cell_of(x, y, nx, cell, x0, y0)
    if plan[e, _S_CAREFUL] != here:
        plan[e, _S_CAREFUL] = -1
        margin = margin_frac * cell
        tx = np.float64(ox[e, tj])
        ty = np.float64(oy[e, tj])
        wx, wy = waypoint(x, y, tx, ty, path[e], found, n, look, margin, flags, lock, off, ny, nx, cell, x0, y0, t)
        a = steer(x, y, h, wx, wy, sh_step, turn, arc, flags, lock, off, ny, nx, cell, x0, y0, t)
        if a >= 0:
            return a
        # The forward move toward the waypoint would bump: the straight line grazes a corner
        # that a whole step (most of a cell) would cut. Until the shooter leaves this cell it
        # walks the cell path itself, which never cuts one (sticking to that choice, so that it
        # cannot swing between two waypoints).
        plan[e, _S_CAREFUL] = here
    k = index_on_path(path[e], found, min(n, found + PATH_WINDOW), here)
    if k < 0 and plan[e, _S_PLAN_STEP] != step:
        _plan(
            e,
            g,
            step,
            t,
            shooter,
            nocc,
            ox,
            oy,
            harm,
            lay_i,
            lay_f,
            flags,
            lock,
            l,
            sec_per_cell,
            plan,
            path,
            sid,
            moves,
            locked,
            links,
            tmark,
            tocc,
            stamp,
            dist,
            prev,
            heap,
            hkey,
            hpos,
        )
        if plan[e, _S_TARGET] < 0 or plan[e, _S_LEN] == 0:
            return TURN_LEFT
        k = 0
        n = plan[e, _S_LEN]
    k = max(k, 0)
    wx, wy = cell_centre(path[e, min(k + 1, n - 1)], nx, cell, x0, y0)
    a = steer(x, y, h, wx, wy, sh_step, turn, arc, flags, lock, off, ny, nx, cell, x0, y0, t)
    if a >= 0:
        return a
    return TURN_LEFT if wrap_angle(math.atan2(wy - y, wx - x) - h) >= 0.0 else TURN_RIGHT


@njit(cache=True, parallel=True)
def _act_all(
    out,
    P,
    alive,
    shooter,
    layout,
    nocc,
    ox,
    oy,
    harm,
    steps,
    lay_i,
    lay_f,
    flags,
    lock,
    plan,
    path,
    sid,
    moves,
    locked,
    links,
    tmark,
    tocc,
    stamp,
    dist,
    prev,
    heap,
    hkey,
    hpos,
):
    E = out.shape[0]
    G = sid.shape[0]
    for g0 in prange(G):  # group g owns envs g, g + G, ...: its own scratch, so groups never share a cell
        g = np.int64(g0)  # prange's index is unsigned where threaded, signed where not: one type, one compile
        for e in range(g, E, G):
            if alive[e] != 1:
                out[e] = FORWARD
                continue
            out[e] = _act_env(
                e,
                g,
                P,
                shooter,
                layout,
                nocc,
                ox,
                oy,
                harm,
                steps,
                lay_i,
                lay_f,
                flags,
                lock,
                plan,
                path,
                sid,
                moves,
                locked,
                links,
                tmark,
                tocc,
                stamp,
                dist,
                prev,
                heap,
                hkey,
                hpos,
            )


class OracleShooter:
    """The full-information shooter (see the module docstring).

    Args:
        replan_every: seconds between searches for the nearest occupant (the target's loss
            triggers one at once).
        lookahead: metres along the path within which the shooter aims at the farthest cell
            it can walk to in a straight line.
        arc_angle: degrees of heading error up to which it moves forward while turning
            (beyond, it turns on the spot).
        margin: clearance, as a fraction of a cell, that a straight walk keeps from blocked cells.
    """

    def __init__(
        self, *, replan_every: float = 0.5, lookahead: float = 4.0, arc_angle: float = 45.0, margin: float = 0.2
    ):
        if not (replan_every > 0 and lookahead > 0 and 0 < arc_angle <= 180 and 0 <= margin < 0.5):
            raise SimulationError(
                "oracle shooter: need replan_every > 0, lookahead > 0, 0 < arc_angle <= 180, 0 <= margin < 0.5"
            )
        self.replan_every = float(replan_every)
        self.lookahead = float(lookahead)
        self.arc_angle = float(arc_angle)
        self.margin = float(margin)
        self._pool = None
        self._E = -1
        self._groups = -1

    def reset(self, n_envs: int) -> None:
        """Forget every env's plan (``run_episodes`` calls this before a batch)."""
        self._E = -1

    def _setup(self, world, E: int) -> None:
        groups = max(1, min(E, numba.get_num_threads()))
        if world.pool is self._pool and E == self._E and groups == self._groups:
            return
        pool = world.pool
        cells = int((pool.lay_i[:, LI_NY] * pool.lay_i[:, LI_NX]).max())
        self._pool, self._E, self._groups = pool, E, groups
        self._plan = np.zeros((E, _N_S), np.int64)
        self._plan[:, _S_STEP] = -2  # no step seen yet
        self._plan[:, _S_CAREFUL] = -1
        self._path = np.zeros((E, _PATH_CELLS), np.int64)
        self._sid = np.zeros(groups, np.int32)
        self._moves = move_masks(pool)
        # per group: goal stamp and its occupant, visit stamp, distance, predecessor, heap cells, keys, positions
        self._scratch = tuple(np.zeros((groups, cells), np.float64 if k in (3, 6) else np.int32) for k in range(8))
        cfg = world.config
        dt = cfg.dt
        self._P = np.array(
            [
                cfg.shooter_speed * dt,
                math.radians(cfg.turn_rate) * dt,
                dt,
                max(1, int(round(self.replan_every / dt))),
                self.lookahead,
                self.margin,
                math.radians(self.arc_angle),
            ],
            np.float64,
        )

    def act(self, obs: np.ndarray, state: Any) -> np.ndarray:
        world = getattr(state, "world", None)
        if world is None:
            raise SimulationError(
                "the oracle shooter sees the whole simulator state: run it in asi_design.sim "
                "(run_episodes or Simulator), which hands it a PolicyState with a world view"
            )
        E = len(obs)
        self._setup(world, E)
        out = np.zeros(E, np.int64)
        pool = self._pool
        _act_all(
            out,
            self._P,
            world.alive,
            world.shooter,
            world.layout,
            world.n_occupants,
            world.occupant_x,
            world.occupant_y,
            world.harmable(),
            world.step,
            pool.lay_i,
            pool.lay_f,
            pool.cell_flags,
            pool.cell_lock,
            self._plan,
            self._path,
            self._sid,
            *self._moves,
            *self._scratch,
        )
        return out
