"""The insider's compiled sweep: per env, what it knows, where it walks, and how (:mod:`.insider`).

Every function here runs inside numba for all envs at once (:func:`act_all`, ``prange`` over
groups of envs, each group with its own scratch arrays); :class:`~asi_design.shooters.insider.InsiderShooter`
holds the arrays and calls it. Kept apart from the class so each module reads as one thing: the
policy and its settings there, the per-step decisions here.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from asi_design.shooters._grid_paths import (
    PATH_WINDOW,
    cell_centre,
    cell_of,
    free,
    index_on_path,
    nearest_on_path,
    settle_targets,
    steer,
    store_path,
    waypoint,
    wrap_angle,
)
from asi_design.sim.config import RAY_VALUES
from asi_design.sim.pool import LF_CELL, LF_X0, LF_Y0, LI_CELL_OFF, LI_NNODES, LI_NODE_OFF, LI_NX, LI_NY
from asi_design.sim.records import OCCUPANT_STATES

__all__ = ["N_STATE", "PATH_CELLS", "S_CAREFUL", "S_STEP", "act_all"]

FORWARD, FORWARD_LEFT, FORWARD_RIGHT, TURN_LEFT, TURN_RIGHT = range(5)
_ACTIVE = OCCUPANT_STATES.index("in_building")
_HARMED = OCCUPANT_STATES.index("harmed")
_HARMED_SHELTERED = OCCUPANT_STATES.index("harmed_sheltered")
_PATH_CELLS = 512  # as the oracle: it re-plans long before it walks off their end
_EPS_VICTIMS = 1e-4  # an empty room still ranks, below every room that holds someone
_TAU = 1.0  # seconds added to every walking time (a room it stands in is not infinitely attractive)
_SWEEP, _CHASE = 0, 1
# per-env plan state columns (int64)
_S_MODE, _S_ROOM, _S_PLAN_STEP, _S_LEN, _S_IDX, _S_STEP, _S_CAREFUL, _S_LISTEN, _S_NO_CHASE = range(9)
_N_S = 9
# parameters (P)
_P_STEP, _P_TURN, _P_DT, _P_REPLAN, _P_LOOK, _P_MARGIN, _P_ARC, _P_HEAR, _P_SWEEP, _P_RAY_LEN = range(10)


@njit(cache=True)
def _mark_point(x, y, s, j, tm, to, grid, lay, t):
    """Mark the cell of ``(x, y)`` as a goal for occupant ``j`` (or, when the shooter cannot enter it, the
    free cells around it: the harm radius reaches it from there)."""
    flags, lock, off, ny, nx = grid[3], grid[4], grid[5], grid[6], grid[7]
    cell, x0, y0 = lay
    c = int(math.floor((x - x0) / cell))
    r = int(math.floor((y - y0) / cell))
    for dr in range(-1, 2):
        for dc in range(-1, 2):
            centre = dr == 0 and dc == 0
            if free(flags, lock, off, ny, nx, r + dr, c + dc, t) and (
                centre or not free(flags, lock, off, ny, nx, r, c, t)
            ):
                tm[(r + dr) * nx + c + dc] = s
                to[(r + dr) * nx + c + dc] = j


@njit(cache=True)
def _walk_to(e, g, at, need, max_d, grid, mem, scratch):
    """Search from ``at``'s cell to the goals marked with the group's current stamp and store the path
    to the nearest (``need`` goals settled, within ``max_d`` cells). Returns that goal cell, -1 if none."""
    moves, locked, links, flags, lock, off, ny, nx = grid
    sid, tmark, _tocc, stamp, dist, prev, heap, hkey, hpos = scratch
    plan, path = mem[0], mem[1]
    src, t, sec_per_cell = at[0], at[1], at[2]
    goal = settle_targets(
        src, sid[g], need, max_d, moves, locked, links, flags, lock, off, ny, nx, t, sec_per_cell, tmark[g],
        stamp[g], dist[g], prev[g], heap[g], hkey[g], hpos[g],
    )  # fmt: skip
    if goal >= 0:
        plan[e, _S_IDX] = 0
        plan[e, _S_LEN] = store_path(src, goal, prev[g], path[e])
    return goal


@njit(cache=True)
def _choose_room(e, g, at, lay, rooms, grid, mem, scratch):
    """Walk to the unswept room with the most expected victims per second of walking: store the path there.

    When every room is swept a new sweep starts (all rooms back in the plan). Leaves ``_S_ROOM``
    at -1 and no path when no room can be reached.
    """
    room_goal, noff, nn = rooms
    plan, path, _chase, ev, swept, _known = mem
    sid, tmark, _tocc, stamp, dist, prev = scratch[0], scratch[1], scratch[2], scratch[3], scratch[4], scratch[5]
    plan[e, _S_ROOM] = -1
    plan[e, _S_LEN] = 0
    plan[e, _S_IDX] = 0
    k = 0
    for _pass in range(2):
        sid[g] += 1
        k = 0
        for n in range(nn):
            if room_goal[noff + n] >= 0 and swept[e, n] == 0:
                tmark[g][room_goal[noff + n]] = sid[g]
                k += 1
        if k > 0:
            break
        swept[e, :nn] = 0  # everything swept: a new sweep
    if k == 0:
        return
    _walk_to(e, g, at, k, math.inf, grid, mem, scratch)  # every room's walking distance
    s, st, hp, dd = sid[g], stamp[g], scratch[8][g], dist[g]
    best = -1
    best_score = -1.0
    for n in range(nn):
        gc = room_goal[noff + n]
        if gc < 0 or swept[e, n] != 0 or st[gc] != s or hp[gc] != -1:  # swept, or not reached
            continue
        score = (ev[e, n] + _EPS_VICTIMS) / (dd[gc] * lay[0] / at[3] + _TAU)
        if score > best_score:
            best_score = score
            best = n
    if best >= 0:
        plan[e, _S_ROOM] = best
        plan[e, _S_LEN] = store_path(at[0], room_goal[noff + best], prev[g], path[e])


@njit(cache=True)
def _listen(e, g, at, hear_cells, nocc, ox, oy, harm, grid, lay, mem, scratch):
    """The occupant heard nearest by walking within ``hear_cells`` (its slot, -1: none); stores the path to it."""
    sid, tmark, tocc = scratch[0], scratch[1], scratch[2]
    sid[g] += 1
    anyone = False
    for j in range(nocc[e]):
        if harm[e, j]:
            _mark_point(np.float64(ox[e, j]), np.float64(oy[e, j]), sid[g], j, tmark[g], tocc[g], grid, lay, at[1])
            anyone = True
    if not anyone:
        return -1
    goal = _walk_to(e, g, at, 1, hear_cells, grid, mem, scratch)
    return -1 if goal < 0 else tocc[g][goal]


@njit(cache=True)
def _replan(e, g, at, lay, rooms, grid, mem, scratch):
    """A fresh path to what the shooter is after now: the chase's point, else its room (or a new room)."""
    plan, chase, swept = mem[0], mem[2], mem[4]
    sid, tmark, tocc = scratch[0], scratch[1], scratch[2]
    plan[e, _S_PLAN_STEP] = plan[e, _S_STEP]
    if plan[e, _S_MODE] == _CHASE:
        sid[g] += 1
        _mark_point(chase[e, 0], chase[e, 1], sid[g], 0, tmark[g], tocc[g], grid, lay, at[1])
        if _walk_to(e, g, at, 1, math.inf, grid, mem, scratch) >= 0:
            return
        plan[e, _S_MODE] = _SWEEP
        plan[e, _S_NO_CHASE] = plan[e, _S_STEP]  # out of reach (behind glass, say): no chase for a while
        plan[e, _S_ROOM] = -1
    r = plan[e, _S_ROOM]
    if r >= 0 and swept[e, r] == 0:  # the room it committed to, by a fresh path
        sid[g] += 1
        tmark[g][rooms[0][rooms[1] + r]] = sid[g]
        if _walk_to(e, g, at, 1, math.inf, grid, mem, scratch) >= 0:
            return
    _choose_room(e, g, at, lay, rooms, grid, mem, scratch)


@njit(cache=True)
def _sighted(ob, angles, ray_len, x, y, h):
    """Where the nearest occupant a ray reports stands: ``(found, x, y)``."""
    best = math.inf
    px = 0.0
    py = 0.0
    for k in range(angles.shape[0]):
        b = k * RAY_VALUES
        if ob[b + 2] > 0.5:
            d = np.float64(ob[b + 4]) * ray_len
            if d < best:
                best = d
                px = x + d * math.cos(h + angles[k])
                py = y + d * math.sin(h + angles[k])
    return best < math.inf, px, py


@njit(cache=True)
def _node_at(e, j, ox, oy, cell_node, grid, lay):
    """The building-graph node occupant ``j`` stands in, -1 off the floor."""
    off, ny, nx = grid[5], grid[6], grid[7]
    cell, x0, y0 = lay
    c = int(math.floor((np.float64(ox[e, j]) - x0) / cell))
    r = int(math.floor((np.float64(oy[e, j]) - y0) / cell))
    return cell_node[off + r * nx + c] if 0 <= r < ny and 0 <= c < nx else -1


@njit(cache=True)
def _start(e, nocc, ox, oy, status, cell_node, rooms, grid, lay, mem):
    """A new episode: count each room's occupants where they start; nothing swept, nobody harmed yet."""
    room_goal, noff = rooms[0], rooms[1]
    ev, swept, known = mem[3], mem[4], mem[5]
    ev[e, :] = 0.0
    swept[e, :] = 0
    known[e, :] = 0
    for j in range(nocc[e]):
        if status[e, j] == _ACTIVE:
            n = _node_at(e, j, ox, oy, cell_node, grid, lay)
            if n >= 0 and room_goal[noff + n] >= 0:
                ev[e, n] += 1.0


@njit(cache=True)
def _count_harms(e, nocc, ox, oy, status, cell_node, grid, lay, mem):
    """Occupants harmed since the last step (how many): each takes one expected victim off its room."""
    ev, known = mem[3], mem[5]
    new = 0
    for j in range(nocc[e]):
        st = status[e, j]
        if known[e, j] == 0 and st in (_HARMED, _HARMED_SHELTERED):
            known[e, j] = 1
            new += 1
            n = _node_at(e, j, ox, oy, cell_node, grid, lay)
            if n >= 0:
                ev[e, n] = max(0.0, ev[e, n] - 1.0)
    return new


@njit(cache=True)
def _act_env(e, g, P, obs, angles, shooter, layout, nocc, ox, oy, harm, status, steps, pool, mem, scratch):
    """One env's action: update what it knows, choose what to walk to, steer along the path without bumping."""
    lay_i, lay_f, flags, lock, cell_node, moves, locked, links, room_goal = pool
    plan, chase, swept = mem[0], mem[2], mem[4]
    dt, replan = P[_P_DT], int(P[_P_REPLAN])
    l = layout[e]
    ny, nx, off = lay_i[l, LI_NY], lay_i[l, LI_NX], lay_i[l, LI_CELL_OFF]
    grid = (moves, locked, links, flags, lock, off, ny, nx)
    lay = (lay_f[l, LF_CELL], lay_f[l, LF_X0], lay_f[l, LF_Y0])
    rooms = (room_goal, lay_i[l, LI_NODE_OFF], lay_i[l, LI_NNODES])
    step = steps[e]
    far = -(1 << 40)
    if step == 0 or plan[e, _S_STEP] != step - 1:  # a new episode (or the first call)
        _start(e, nocc, ox, oy, status, cell_node, rooms, grid, lay, mem)
        plan[e, _S_MODE] = _SWEEP
        plan[e, _S_ROOM] = -1
        plan[e, _S_LEN] = 0
        plan[e, _S_PLAN_STEP] = far
        plan[e, _S_CAREFUL] = -1
        plan[e, _S_LISTEN] = far
        plan[e, _S_NO_CHASE] = far
    plan[e, _S_STEP] = step
    x, y, h = shooter[e, 0], shooter[e, 1], shooter[e, 2]
    here = cell_of(x, y, nx, lay[0], lay[1], lay[2])
    if not (0 <= here < ny * nx):
        return TURN_LEFT
    at = (here, step * dt, lay[0] * dt / P[_P_STEP], P[_P_STEP] / dt)  # cell, time, seconds per cell, speed
    harmed_now = _count_harms(e, nocc, ox, oy, status, cell_node, grid, lay, mem)
    # a room is swept once the shooter stands near its point
    n_here = cell_node[off + here]
    if n_here >= 0 and room_goal[rooms[1] + n_here] >= 0:
        gx, gy = cell_centre(room_goal[rooms[1] + n_here], nx, lay[0], lay[1], lay[2])
        if (gx - x) ** 2 + (gy - y) ** 2 <= P[_P_SWEEP] ** 2:
            swept[e, n_here] = 1
    fresh = False  # planned at this step already
    seen, sx, sy = _sighted(obs[e], angles, P[_P_RAY_LEN], x, y, h)
    if seen and step - plan[e, _S_NO_CHASE] >= replan:  # what it sees
        was = plan[e, _S_MODE]
        chase[e, 0] = sx
        chase[e, 1] = sy
        plan[e, _S_MODE] = _CHASE
        if was != _CHASE or step - plan[e, _S_PLAN_STEP] >= replan:
            _replan(e, g, at, lay, rooms, grid, mem, scratch)
            fresh = True
    elif not seen and P[_P_HEAR] > 0.0 and step - plan[e, _S_LISTEN] >= replan:  # what it hears
        plan[e, _S_LISTEN] = step
        j = _listen(e, g, at, P[_P_HEAR] / lay[0], nocc, ox, oy, harm, grid, lay, mem, scratch)
        if j >= 0:
            plan[e, _S_MODE] = _CHASE
            plan[e, _S_PLAN_STEP] = step
            chase[e, 0] = np.float64(ox[e, j])
            chase[e, 1] = np.float64(oy[e, j])
            fresh = True
    if plan[e, _S_MODE] == _CHASE and not seen and not fresh:
        dx = chase[e, 0] - x
        dy = chase[e, 1] - y
        if harmed_now > 0 or dx * dx + dy * dy <= P[_P_SWEEP] ** 2 or plan[e, _S_LEN] == 0:
            plan[e, _S_MODE] = _SWEEP  # the chase is over: the sweep again, planned from here
            plan[e, _S_ROOM] = -1
            plan[e, _S_PLAN_STEP] = far
    r = plan[e, _S_ROOM]
    swept_target = plan[e, _S_MODE] == _SWEEP and r >= 0 and swept[e, r] != 0
    if not fresh and (swept_target or step - plan[e, _S_PLAN_STEP] >= replan):
        _replan(e, g, at, lay, rooms, grid, mem, scratch)
    return _follow(e, g, P, x, y, h, at, lay, rooms, grid, mem, scratch)


@njit(cache=True)
def _follow(e, g, P, x, y, h, at, lay, rooms, grid, mem, scratch):
    """The oracle's way of walking a path: aim at the farthest cell in straight reach, never bump."""
    flags, lock, off, ny, nx = grid[3], grid[4], grid[5], grid[6], grid[7]
    cell, x0, y0 = lay
    plan, path, chase = mem[0], mem[1], mem[2]
    sh_step, turn, look_m, arc = P[_P_STEP], P[_P_TURN], P[_P_LOOK], P[_P_ARC]
    here, t = at[0], at[1]
    step = plan[e, _S_STEP]
    look = max(1, int(look_m / cell))
    found = 0
    n = 0
    for _attempt in range(2):  # progress: the path cell nearest the shooter among those not yet passed
        n = plan[e, _S_LEN]
        if n == 0:
            return TURN_LEFT  # nothing to walk to: look around until the next plan
        k0 = plan[e, _S_IDX]
        found, bd = nearest_on_path(path[e], k0, min(n, k0 + look + PATH_WINDOW), x, y, nx, cell, x0, y0)
        if bd <= (2.0 * cell) ** 2 or plan[e, _S_PLAN_STEP] == step:
            break
        _replan(e, g, at, lay, rooms, grid, mem, scratch)  # off the path: plan afresh from here
    plan[e, _S_IDX] = found
    if plan[e, _S_CAREFUL] != here:
        plan[e, _S_CAREFUL] = -1
        margin = P[_P_MARGIN] * cell
        if plan[e, _S_MODE] == _CHASE:
            tx, ty = chase[e, 0], chase[e, 1]
        else:
            tx, ty = cell_centre(path[e, n - 1], nx, cell, x0, y0)
        wx, wy = waypoint(x, y, tx, ty, path[e], found, n, look, margin, flags, lock, off, ny, nx, cell, x0, y0, t)
        a = steer(x, y, h, wx, wy, sh_step, turn, arc, flags, lock, off, ny, nx, cell, x0, y0, t)
        if a >= 0:
            return a
        plan[e, _S_CAREFUL] = here  # the straight line grazes a corner: walk the cell path out of this cell
    k = index_on_path(path[e], found, min(n, found + PATH_WINDOW), here)
    if k < 0 and plan[e, _S_PLAN_STEP] != step:
        _replan(e, g, at, lay, rooms, grid, mem, scratch)
        n = plan[e, _S_LEN]
        if n == 0:
            return TURN_LEFT
        k = 0
    k = max(k, 0)
    wx, wy = cell_centre(path[e, min(k + 1, n - 1)], nx, cell, x0, y0)
    a = steer(x, y, h, wx, wy, sh_step, turn, arc, flags, lock, off, ny, nx, cell, x0, y0, t)
    if a >= 0:
        return a
    return TURN_LEFT if wrap_angle(math.atan2(wy - y, wx - x) - h) >= 0.0 else TURN_RIGHT


@njit(cache=True, parallel=True)
def act_all(out, P, obs, angles, alive, shooter, layout, nocc, ox, oy, harm, status, steps, pool, mem, scratch):
    E = out.shape[0]
    G = scratch[0].shape[0]
    for g0 in prange(G):  # group g owns envs g, g + G, ...: its own scratch, so groups never share a cell
        g = np.int64(g0)  # prange's index is unsigned where threaded, signed where not: one type, one compile
        for e in range(g, E, G):
            if alive[e] != 1:
                out[e] = FORWARD
                continue
            out[e] = _act_env(
                e, g, P, obs, angles, shooter, layout, nocc, ox, oy, harm, status, steps, pool, mem, scratch
            )


N_STATE, PATH_CELLS, S_STEP, S_CAREFUL = _N_S, _PATH_CELLS, _S_STEP, _S_CAREFUL
