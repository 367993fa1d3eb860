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

from asi_design.core.streams import SPLITMIX_GAMMA
from asi_design.sim._sensor import _level_at, _trace
from asi_design.sim._state import (
    _GOAL_HIDING,
    _INV53,
    _S11,
    CUE_ALARM,
    CUE_NONE,
    CUE_SIGHT,
    CUE_SOUND,
    EI_EVENT,
    EI_LAYOUT,
    EI_PHASE,
    EI_STALE,
    HIT_MISS,
    OF_PRE,
    OF_THX,
    OF_THY,
    OI_CUE,
    OI_DECIDED,
    OI_THREAT,
    P_DANGER_R2,
    P_DT,
    P_HEAR_DB,
    P_LOCK_SHUT,
    P_PRE_ALARM,
    P_PRE_THREAT,
    P_SHOT_DB,
    P_SIGHT_R2,
    P_SLAB_DB,
    P_WALL_DB,
    REACT_NEVER,
    _mix,
)
from asi_design.sim.pool import (
    EV_PHASE,
    F_LOCK,
    F_SIGHT,
    LI_EVENT_OFF,
    LI_NEVENTS,
    LI_NLEVELS,
    LI_NNODES,
    LI_NODE_OFF,
    LI_ROUTE_OFF,
    LV_DX_MM,
    LV_Z_MM,
    _dims,
)

__all__: list[str] = []

_F_SIGHT_OR_LOCK = F_SIGHT | F_LOCK
_PRE_SALT = np.uint64(0x2545F4914F6CDD1D)


# --- the pre-movement draw -----------------------------------------------------------------------
@njit(cache=True, _nrt=False)
def _premove_multiplier(key, j, sigma):
    """``exp(sigma z)`` for occupant slot ``j`` of the episode keyed ``key``, from a stream of its own.

    Its own stream (not the slot's): switching awareness on or off moves nobody's start point or
    speed, and two designs share every occupant's pre-movement time.
    """
    s = _mix(key ^ _PRE_SALT) + np.uint64(j) * SPLITMIX_GAMMA
    s1 = s + SPLITMIX_GAMMA
    s2 = s1 + SPLITMIX_GAMMA
    u1 = max((_mix(s1) >> _S11) * _INV53, 1e-300)
    u2 = (_mix(s2) >> _S11) * _INV53
    z = math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)
    return math.exp(sigma * z)


# --- cues ---------------------------------------------------------------------------------------
@njit(cache=True, _nrt=False, inline="always")
def _axis(p, d, k):
    """One axis of a grid traversal from ``p`` (in cell ``k``) along ``d``: step, parameter per cell, first crossing."""
    if d > 0.0:
        return 1, 1.0 / d, (k + 1.0 - p) / d
    if d < 0.0:
        return -1, -1.0 / d, (p - k) / -d
    return 0, 1e30, 1e30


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
    sc, tdc, tmc = _axis(u, du, c)
    sr, tdr, tmr = _axis(v, dv, r)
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
def _heard_through_slabs(i, j, sx, sy, P, pool, st, l):
    """On a building: ``1`` heard, ``0`` not, ``-1`` the two stand on one storey (walls decide).

    Across storeys the level falls with the straight distance through the building and by
    ``slab_loss_db`` per slab between; someone on a flight counts as one slab away.
    """
    a = _level_at(sx, sy, l, pool)
    b = _level_at(st.ox[i, j], st.oy[i, j], l, pool)
    if a == b and a >= 0:
        return -1
    lev = pool.level_i
    if a < 0 or b < 0:
        dx = st.ox[i, j] - sx
        dy = st.oy[i, j] - sy
        r = math.sqrt(dx * dx + dy * dy)
        slabs = 1.0
    else:
        dx = (st.ox[i, j] - lev[b, LV_DX_MM] / 1000.0) - (sx - lev[a, LV_DX_MM] / 1000.0)
        dy = st.oy[i, j] - sy
        dz = (lev[b, LV_Z_MM] - lev[a, LV_Z_MM]) / 1000.0
        r = math.sqrt(dx * dx + dy * dy + dz * dz)
        slabs = float(abs(b - a))
    margin = P[P_SHOT_DB] - P[P_HEAR_DB] - 20.0 * math.log10(max(r, 1.0)) - P[P_SLAB_DB] * slabs
    return 1 if margin >= 0.0 else 0


@njit(cache=True, _nrt=False)
def _heard(i, j, sx, sy, tsec, P, pool, st):
    """Does occupant ``j`` of env ``i`` hear a shot fired at ``(sx, sy)``? Level after distance and walls
    (and, on a building, the floor slabs between storeys)."""
    ox, oy = st.ox, st.oy
    l = st.e_i[i, EI_LAYOUT]
    if pool.lay_i[l, LI_NLEVELS] > 0:
        across = _heard_through_slabs(i, j, sx, sy, P, pool, st, l)
        if across >= 0:
            return across == 1
    dx = ox[i, j] - sx
    dy = oy[i, j] - sy
    r = math.sqrt(dx * dx + dy * dy)
    margin = P[P_SHOT_DB] - P[P_HEAR_DB] - 20.0 * math.log10(max(r, 1.0))
    if margin < 0.0:
        return False
    if P[P_WALL_DB] <= 0.0:
        return True
    limit = int(margin / P[P_WALL_DB])
    g = _dims(pool, l)
    cell = g.cell
    u = (sx - g.x0) / cell
    v = (sy - g.y0) / cell
    walls = _walls_between(
        pool.cell_flags, pool.cell_lock, g.cell_off, g.ny, g.nx, u, v, dx / cell, dy / cell, tsec, limit
    )
    return walls <= limit


@njit(cache=True, _nrt=False)
def _cue(i, j, kind, step, P, st):
    """A cue reaches occupant ``j``: it starts to move a pre-movement time from now, or sooner if it already would."""
    oreact, oint, oflt = st.oreact, st.oint, st.oflt
    median = P[P_PRE_ALARM] if kind == CUE_ALARM else P[P_PRE_THREAT]
    when = step + int(round(median * oflt[i, j, OF_PRE] / P[P_DT]))
    if when < oreact[i, j]:
        oreact[i, j] = when
    if oint[i, j, OI_CUE] == CUE_NONE:
        oint[i, j, OI_CUE] = kind


@njit(cache=True, _nrt=False)
def _saw_threat(i, j, x, y, moving, pool, st):
    """Occupant ``j`` now places the shooter at ``(x, y)``; a new place makes a walker choose again."""
    oint, oflt = st.oint, st.oflt
    g = _dims(pool, st.e_i[i, EI_LAYOUT])
    cell = g.cell
    col = int(math.floor((x - g.x0) / cell))
    row = int(math.floor((y - g.y0) / cell))
    node = -1
    if 0 <= row < g.ny and 0 <= col < g.nx:
        node = pool.cell_node[g.cell_off + row * g.nx + col]
    oflt[i, j, OF_THX] = x
    oflt[i, j, OF_THY] = y
    if node != oint[i, j, OI_THREAT] or node < 0:
        oint[i, j, OI_THREAT] = node if node >= 0 else -2  # -2: known place off the graph
        if moving:
            oint[i, j, OI_DECIDED] = -1


@njit(cache=True, _nrt=False)
def _perceive(i, j, x, y, sx, sy, step, tsec, shot_now, sight_now, alarm_now, runhide, P, pool, st):
    """The cues that reach occupant ``j`` this step: the alarm, last step's shot, the shooter in sight."""
    ox, oy, oreact = st.ox, st.oy, st.oreact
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
            g = _dims(pool, st.e_i[i, EI_LAYOUT])
            cell = g.cell
            u = (x - g.x0) / cell
            v = (y - g.y0) / cell
            uo = (ox[i, j] - g.x0) / cell
            vo = (oy[i, j] - g.y0) / cell
            _t, hit = _trace(
                pool.cell_flags,
                pool.cell_lock,
                g.cell_off,
                g.ny,
                g.nx,
                u,
                v,
                uo - u,
                vo - v,
                1.0,
                int(math.floor(vo)),
                int(math.floor(uo)),
                tsec,
            )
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
    cap = pool.hide_cap[hoff + h]
    if cap >= 0 and st.hide_cnt[i, h] >= cap:
        return False
    return not (P[P_LOCK_SHUT] > 0.0 and tsec >= pool.hide_shut[hoff + h])


@njit(cache=True, _nrt=False)
def _choose(i, j, c, fo, l, step, tsec, P, pool, st):
    """Run or hide: the goal of occupant ``j`` standing on cell ``c`` (fields at ``fo``); -1 to stay."""
    lay_i, fdist, gkind, gtarget = pool.lay_i, pool.field_dist, pool.goal_kind, pool.goal_target
    e_i, ogoal, oint, oflt = st.e_i, st.ogoal, st.oint, st.oflt
    dims = _dims(pool, l)
    G = dims.n_goals
    goff = dims.goal_off
    hoff = dims.hide_off
    n_cells = dims.n_cells
    N = lay_i[l, LI_NNODES]
    noff = lay_i[l, LI_NODE_OFF]
    base = lay_i[l, LI_ROUTE_OFF] + e_i[i, EI_PHASE] * G * N
    a = pool.cell_node[dims.cell_off + c]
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
        if (hiding and d >= d_hide) or (not hiding and d >= d_exit):
            continue
        if known and _route_passes(pool.node_route, pool.node_x, pool.node_y, base, noff, N, g, a, threat, tx, ty, r2):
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
    fdist, gkind, gtarget = pool.field_dist, pool.goal_kind, pool.goal_target
    ogoal, oint = st.ogoal, st.oint
    dims = _dims(pool, l)
    G = dims.n_goals
    goff = dims.goal_off
    hoff = dims.hide_off
    n_cells = dims.n_cells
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


@njit(cache=True, _nrt=False, inline="always")
def _decide(i, j, c, fo, l, step, tsec, runhide, P, pool, st):
    """Occupant ``j``'s goal from cell ``c``: run or hide with ``run_hide``, else the study's nearest goal."""
    if runhide:
        _choose(i, j, c, fo, l, step, tsec, P, pool, st)
    else:
        _nearest(i, j, c, fo, l, step, tsec, P, pool, st)


# --- events -------------------------------------------------------------------------------------
@njit(cache=True, _nrt=False)
def _advance_events(i, l, tsec, step, P, pool, st):
    """Apply env ``i``'s events due by ``tsec``: next navigation phase, hiding places locking."""
    lay_i, ev_t, ev_k = pool.lay_i, pool.event_t, pool.event_kind
    e_i = st.e_i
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
