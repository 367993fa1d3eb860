"""What occupants notice and decide, in compiled form: cues, run or hide, and the incident's events.

Each switched by ``SimConfig`` (docs/occupants.md has the rules and their sources):

- **Cues** (``awareness``). :func:`_perceive` runs for an occupant in play when something could
  have reached it this step: the alarm (:data:`EI_ALARM`), a shot fired last step
  (:data:`EI_SHOT`: heard when the level left after spherical spreading and
  ``wall_loss_db`` per wall on the straight line, :func:`_walls_between`, is at least
  ``hearing_threshold_db``), or, every ``cue_every`` steps, the shooter within
  ``sight_cue_range`` in line of sight. The first cue starts the pre-movement clock
  (:func:`_cue`; a later, more urgent cue can shorten it), and a cue with a place (sight,
  sound) updates where the occupant believes the shooter is (``OI_THREAT``, ``OF_THX/Y``).
- **Run or hide** (``run_hide``). :func:`_choose` picks the nearest exit by path whose route on
  the building graph (``pool.node_route``: the nodes an occupant walking to that exit passes)
  keeps clear of the believed shooter (:func:`_route_passes`), else the nearest such hiding place
  with room, else nothing: the occupant hides where it is until it learns more. Without the rule
  :func:`_nearest` keeps the study's choice: the nearest goal with room.
- **Events** (:func:`_advance_events`): a door closing to occupants switches the navigation
  fields to the next phase, a lockable room locking shuts it to newcomers
  (``lock_shuts_out``); either makes every route decision stale (``EI_STALE``), so occupants
  re-route at a lock and at a door that closes at ``t``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from asi_design.sim._sensor import _trace
from asi_design.sim._state import (
    _GOAL_HIDING, CUE_ALARM, CUE_NONE, CUE_SIGHT, CUE_SOUND, HIT_MISS, P_SIGHT_R2, REACT_NEVER, EI_EVENT, EI_LAYOUT, EI_PHASE, EI_STALE, OF_PRE, OF_THX, OF_THY, OI_CUE,
    OI_DECIDED, OI_THREAT, P_DANGER_R2, P_DT, P_HEAR_DB, P_LOCK_SHUT, P_PRE_ALARM, P_PRE_THREAT,
    P_SHOT_DB, P_WALL_DB, _mix,
)
from asi_design.sim.pool import (
    EV_PHASE, F_LOCK, F_SIGHT, LI_EVENT_OFF, LI_NEVENTS, LI_NNODES, LI_NODE_OFF, LI_ROUTE_OFF,
)

__all__: list[str] = []

_F_SIGHT_OR_LOCK = F_SIGHT | F_LOCK
_PRE_SALT = np.uint64(0x2545F4914F6CDD1D)
_INV53 = 1.0 / 9007199254740992.0
_S11 = np.uint64(11)
_GAMMA = np.uint64(0x9E3779B97F4A7C15)


# --- the pre-movement draw -----------------------------------------------------------------------
@njit(cache=True, _nrt=False)
def _premove_multiplier(key, j, sigma):
    """``exp(sigma z)`` for occupant slot ``j`` of the episode keyed ``key``, from a stream of its own.

    Its own stream (not the slot's): switching awareness on or off moves nobody's start point or
    speed, and two designs share every occupant's pre-movement time.
    """
    s = _mix(key ^ _PRE_SALT) + np.uint64(j) * _GAMMA
    s1 = s + _GAMMA
    s2 = s1 + _GAMMA
    u1 = max((_mix(s1) >> _S11) * _INV53, 1e-300)
    u2 = (_mix(s2) >> _S11) * _INV53
    z = math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)
    return math.exp(sigma * z)


# --- cues ---------------------------------------------------------------------------------------
@njit(cache=True, _nrt=False)
def _walls_between(flags, lock, off, ny, nx, u, v, du, dv, tsec, limit):
    """Walls the straight line from grid point ``(u, v)`` to ``(u + du, v + dv)`` crosses.

    A wall is a run of sight-blocking cells (as :func:`~asi_design.sim._sensor._trace` reads
    them, locked doors once locked); counting stops past ``limit``.
    """
    c = int(math.floor(u))
    r = int(math.floor(v))
    end_c = int(math.floor(u + du))
    end_r = int(math.floor(v + dv))
    if du > 0.0:
        sc, tdc, tmc = 1, 1.0 / du, (c + 1.0 - u) / du
    elif du < 0.0:
        sc, tdc, tmc = -1, -1.0 / du, (u - c) / -du
    else:
        sc, tdc, tmc = 0, 1e30, 1e30
    if dv > 0.0:
        sr, tdr, tmr = 1, 1.0 / dv, (r + 1.0 - v) / dv
    elif dv < 0.0:
        sr, tdr, tmr = -1, -1.0 / dv, (v - r) / -dv
    else:
        sr, tdr, tmr = 0, 1e30, 1e30
    walls = 0
    inside = False
    for _k in range(4 * (ny + nx) + 4):
        if r == end_r and c == end_c:
            return walls
        if tmc < tmr:
            t = tmc
            c += sc
            tmc += tdc
        else:
            t = tmr
            r += sr
            tmr += tdr
        if t >= 1.0 or r < 0 or r >= ny or c < 0 or c >= nx:
            return walls
        f = flags[off + r * nx + c]
        blocked = (f & _F_SIGHT_OR_LOCK) != 0 and ((f & F_SIGHT) != 0 or lock[off + r * nx + c] <= tsec)
        if blocked and not inside:
            walls += 1
            if walls > limit:
                return walls
        inside = blocked
    return walls


@njit(cache=True, _nrt=False)
def _heard(i, j, sx, sy, tsec, P, pool, st):
    """Does occupant ``j`` of env ``i`` hear a shot fired at ``(sx, sy)``? Level after distance and walls."""
    lay_i, lay_f, flags, clock = pool[0], pool[1], pool[2], pool[5]
    ox, oy = st[3], st[4]
    l = st[0][i, EI_LAYOUT]
    dx = ox[i, j] - sx
    dy = oy[i, j] - sy
    r = math.sqrt(dx * dx + dy * dy)
    margin = P[P_SHOT_DB] - P[P_HEAR_DB] - 20.0 * math.log10(max(r, 1.0))
    if margin < 0.0:
        return False
    if P[P_WALL_DB] <= 0.0:
        return True
    limit = int(margin / P[P_WALL_DB])
    cell = lay_f[l, 0]
    u = (sx - lay_f[l, 1]) / cell
    v = (sy - lay_f[l, 2]) / cell
    walls = _walls_between(flags, clock, lay_i[l, 2], lay_i[l, 0], lay_i[l, 1], u, v, dx / cell, dy / cell, tsec, limit)
    return walls <= limit


@njit(cache=True, _nrt=False)
def _cue(i, j, kind, step, P, st):
    """A cue reaches occupant ``j``: it starts to move a pre-movement time from now, or sooner if it already would."""
    oreact, oint, oflt = st[8], st[18], st[19]
    median = P[P_PRE_ALARM] if kind == CUE_ALARM else P[P_PRE_THREAT]
    when = step + int(round(median * oflt[i, j, OF_PRE] / P[P_DT]))
    if when < oreact[i, j]:
        oreact[i, j] = when
    if oint[i, j, OI_CUE] == CUE_NONE:
        oint[i, j, OI_CUE] = kind


@njit(cache=True, _nrt=False)
def _saw_threat(i, j, x, y, moving, pool, st):
    """Occupant ``j`` now places the shooter at ``(x, y)``; a new place makes a walker choose again."""
    lay_i, lay_f, cnode = pool[0], pool[1], pool[18]
    oint, oflt = st[18], st[19]
    l = st[0][i, EI_LAYOUT]
    cell = lay_f[l, 0]
    col = int(math.floor((x - lay_f[l, 1]) / cell))
    row = int(math.floor((y - lay_f[l, 2]) / cell))
    node = -1
    if 0 <= row < lay_i[l, 0] and 0 <= col < lay_i[l, 1]:
        node = cnode[lay_i[l, 2] + row * lay_i[l, 1] + col]
    oflt[i, j, OF_THX] = x
    oflt[i, j, OF_THY] = y
    if node != oint[i, j, OI_THREAT] or node < 0:
        oint[i, j, OI_THREAT] = node if node >= 0 else -2  # -2: known place off the graph
        if moving:
            oint[i, j, OI_DECIDED] = -1


@njit(cache=True, _nrt=False)
def _perceive(i, j, x, y, sx, sy, step, tsec, shot_now, sight_now, alarm_now, runhide, P, pool, st):
    """The cues that reach occupant ``j`` this step: the alarm, last step's shot, the shooter in sight."""
    lay_i, lay_f, flags, clock = pool[0], pool[1], pool[2], pool[5]
    ox, oy, oreact = st[3], st[4], st[8]
    waiting = oreact[i, j] > step  # not walking yet: no cue so far, or its pre-movement still running
    moving = not waiting
    if alarm_now and oreact[i, j] == REACT_NEVER:
        _cue(i, j, CUE_ALARM, step, P, st)
    if shot_now and (waiting or runhide) and _heard(i, j, sx, sy, tsec, P, pool, st):
        _cue(i, j, CUE_SOUND, step, P, st)
        if runhide:
            _saw_threat(i, j, sx, sy, moving, pool, st)
    if sight_now and (waiting or runhide):
        dx = ox[i, j] - x
        dy = oy[i, j] - y
        if dx * dx + dy * dy <= P[P_SIGHT_R2]:
            l = st[0][i, EI_LAYOUT]
            cell = lay_f[l, 0]
            u = (x - lay_f[l, 1]) / cell
            v = (y - lay_f[l, 2]) / cell
            uo = (ox[i, j] - lay_f[l, 1]) / cell
            vo = (oy[i, j] - lay_f[l, 2]) / cell
            _t, hit = _trace(flags, clock, lay_i[l, 2], lay_i[l, 0], lay_i[l, 1], u, v, uo - u, vo - v, 1.0,
                             int(math.floor(vo)), int(math.floor(uo)), tsec)
            if hit == HIT_MISS:
                _cue(i, j, CUE_SIGHT, step, P, st)
                if runhide:
                    _saw_threat(i, j, x, y, moving, pool, st)


# --- route choice -------------------------------------------------------------------------------
@njit(cache=True, _nrt=False)
def _route_passes(route, nx_, ny_, base, noff, N, g, a, threat, tx, ty, r2):
    """Does the walk from node ``a`` to goal ``g`` pass the believed shooter?

    Yes when a node after ``a`` on the route (``route[base + g * N + .]``, the goal's own node
    included) is the node where the shooter was believed, or lies within ``sqrt(r2)`` of it.
    ``a`` itself does not count: from the shooter's own room, running out is the way.
    """
    b = a
    for _k in range(N + 1):
        b = route[base + g * N + b]
        if b < 0:
            return False
        if b == threat:
            return True
        dx = nx_[noff + b] - tx
        dy = ny_[noff + b] - ty
        if dx * dx + dy * dy < r2:
            return True
        if b == g:
            return False
    return False


@njit(cache=True, _nrt=False, inline="always")
def _hiding_open(i, h, hoff, tsec, P, pool, st):
    """A hiding place with room (and, with ``lock_shuts_out``, not yet locked)."""
    hcap, hide_shut = pool[11], pool[24]
    cap = hcap[hoff + h]
    if cap >= 0 and st[9][i, h] >= cap:
        return False
    return not (P[P_LOCK_SHUT] > 0.0 and tsec >= hide_shut[hoff + h])


@njit(cache=True, _nrt=False)
def _choose(i, j, c, fo, l, step, tsec, P, pool, st):
    """Run or hide: the goal of occupant ``j`` standing on cell ``c`` (fields at ``fo``); -1 to stay."""
    lay_i, fdist, gkind, gtarget = pool[0], pool[8], pool[9], pool[10]
    cnode, node_x, node_y, route = pool[18], pool[19], pool[20], pool[21]
    e_i, ogoal, oint, oflt = st[0], st[6], st[18], st[19]
    G = lay_i[l, 4]
    goff = lay_i[l, 5]
    hoff = lay_i[l, 9]
    n_cells = lay_i[l, 0] * lay_i[l, 1]
    N = lay_i[l, LI_NNODES]
    noff = lay_i[l, LI_NODE_OFF]
    base = lay_i[l, LI_ROUTE_OFF] + e_i[i, EI_PHASE] * G * N
    a = cnode[lay_i[l, 2] + c]
    threat = oint[i, j, OI_THREAT]
    known = threat != -1 and a >= 0
    tx = oflt[i, j, OF_THX]
    ty = oflt[i, j, OF_THY]
    r2 = P[P_DANGER_R2]
    best_exit = -1
    best_hide = -1
    d_exit = 1e29
    d_hide = 1e29
    for g in range(G):
        d = fdist[fo + g * n_cells + c]
        if d >= 1e29:
            continue
        hiding = gkind[goff + g] == _GOAL_HIDING
        if hiding and not _hiding_open(i, gtarget[goff + g], hoff, tsec, P, pool, st):
            continue
        if hiding and d >= d_hide or not hiding and d >= d_exit:
            continue
        if known and _route_passes(route, node_x, node_y, base, noff, N, g, a, threat, tx, ty, r2):
            continue
        if hiding:
            best_hide, d_hide = g, d
        else:
            best_exit, d_exit = g, d
    ogoal[i, j] = best_exit if best_exit >= 0 else best_hide
    oint[i, j, OI_DECIDED] = step + 1


@njit(cache=True, _nrt=False)
def _nearest(i, j, c, fo, l, step, tsec, P, pool, st):
    """The study's choice, kept when ``run_hide`` is off: the nearest goal with room."""
    lay_i, fdist, gkind, gtarget = pool[0], pool[8], pool[9], pool[10]
    ogoal, oint = st[6], st[18]
    G = lay_i[l, 4]
    goff = lay_i[l, 5]
    hoff = lay_i[l, 9]
    n_cells = lay_i[l, 0] * lay_i[l, 1]
    best = -1
    bd = 1e29
    for g in range(G):
        if gkind[goff + g] == _GOAL_HIDING and not _hiding_open(i, gtarget[goff + g], hoff, tsec, P, pool, st):
            continue
        d = fdist[fo + g * n_cells + c]
        if d < bd:
            bd = d
            best = g
    ogoal[i, j] = best
    oint[i, j, OI_DECIDED] = step + 1


# --- events -------------------------------------------------------------------------------------
@njit(cache=True, _nrt=False)
def _advance_events(i, l, tsec, step, P, pool, st):
    """Apply env ``i``'s events due by ``tsec``: next navigation phase, hiding places locking."""
    lay_i, ev_t, ev_k = pool[0], pool[22], pool[23]
    e_i = st[0]
    k = e_i[i, EI_EVENT]
    n = lay_i[l, LI_NEVENTS]
    off = lay_i[l, LI_EVENT_OFF]
    while k < n and ev_t[off + k] <= tsec:
        if ev_k[off + k] == EV_PHASE:
            e_i[i, EI_PHASE] += 1
            e_i[i, EI_STALE] = step + 1
        elif P[P_LOCK_SHUT] > 0.0:
            e_i[i, EI_STALE] = step + 1
        k += 1
    e_i[i, EI_EVENT] = k

