"""The step's pass over an env's live occupants: cues, walking, harm, and the observation's fold.

One pass, in slot order, does everything a step does to each occupant still in play
(:func:`_occupant_pass`): the cues that reach it (:mod:`asi_design.sim._behaviour`), its walk
toward the centre of the next-hop cell of its goal at constant speed (:func:`_walk`, which may
end it at an exit or in a hiding place, :func:`_arrive`), harm if the shooter is in reach and,
where required, in sight (:func:`_harm`), and its part of the next observation
(``_sensor._see``). An occupant stays in the live list only while it can still be harmed or
seen. Harm touches neither hiding counts nor other occupants, so doing all of it per occupant
gives exactly what separate passes would.

Every helper is inlined into the pass (``inline="always"``): the split is for reading, the
compiled pass is one function, with the same floating-point operations in the same order
(fastmath stays off: the serial and threaded builds must agree bit for bit). The pass itself is
not inlined into the step (:func:`asi_design.sim._step._step_env` calls it once per env and
step): numba's type inference grows faster than the function it types, so one function of both
took about half as long again to compile, on a fresh clone, for no measurable speed
(``benchmarks/sim_fingerprint.py`` gives the same hashes either way).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from asi_design.sim._behaviour import _advance_events, _decide, _perceive
from asi_design.sim._crowd import _gate_ok, _rebin, _speed_factor, _stair_speed_factor
from asi_design.sim._sensor import _cast, _cull, _see, _seen_across, _shooter_well, _trace, _well_shift
from asi_design.sim._state import (
    _GOAL_HIDING,
    DIR_JUMP,
    DIR_SELF,
    EF_SHOT_X,
    EF_SHOT_Y,
    EF_X,
    EF_Y,
    EI_ALARM,
    EI_EVAC,
    EI_EVENT,
    EI_FIRST_HARM,
    EI_HARMED,
    EI_LAST_HARM,
    EI_LAYOUT,
    EI_NLIVE,
    EI_PHASE,
    EI_SHELTER,
    EI_SHOT,
    EI_SLOT,
    EI_STALE,
    HIT_MISS,
    OI_DECIDED,
    OI_GATE,
    P_ALARM,
    P_AWARE,
    P_CROWD,
    P_CUE_EVERY,
    P_DT,
    P_FLOW,
    P_HARM_R,
    P_LOCK_SHUT,
    P_RUNHIDE,
    P_SHOOTER,
    P_SIGHT,
    P_SIGHT_R2,
    P_STAIR_SLOW,
    P_T_INC,
    P_T_REW,
    REACT_NEVER,
    SC_BEST,
    SC_COS,
    SC_KIND,
    SC_SIN,
    ST_ACTIVE,
    ST_EVACUATED,
    ST_HARMED,
    ST_HARMED_SHELTERED,
    ST_SHELTERED,
)
from asi_design.sim.pool import F_NEAR_EXIT, F_STAIR, LI_NEVENTS

__all__: list[str] = []

_HOPS = 6  # next-hop cells an occupant may pass in one step (a cell centre is reached exactly, then the next)
_STOP = -1  # _arrive: the walk ends this step (out, sheltered, or no goal)
_AGAIN = -2  # _arrive: the goal was full or locked and has been chosen again: locate and look again


@njit(cache=True, _nrt=False, inline="always")
def _cell_at(px, py, g):
    """``(row, col)`` of the point ``(px, py)``: by the exact inverse where there is one, else by division.

    Both give the same cell (the inverse is used only where it is exact); the multiply spares a
    division on the step's hottest path.
    """
    if g.inv_cell > 0.0:
        return int((py - g.y0) * g.inv_cell), int((px - g.x0) * g.inv_cell)
    return int((py - g.y0) / g.cell), int((px - g.x0) / g.cell)


@njit(cache=True, _nrt=False, inline="always")
def _arrive(i, j, c, l, step, tsec, slot, fo, runhide, lock_shut, P, pool, st, g):
    """What occupant ``j`` finds on cell ``c``: its goal to walk on to, or ``_STOP`` / ``_AGAIN``.

    An exit cell takes it out of the building; a cell of the hiding place it is headed for
    shelters it there. A hiding place that filled up (or, with ``lock_shuts_out``, locked)
    while it walked makes it choose again (``_AGAIN``). No goal (-1: it hides where it stands)
    ends the walk.
    """
    e_i = st.e_i
    ex = pool.cell_exit[g.cell_off + c]
    if ex >= 0:
        st.ost[i, j] = ST_EVACUATED
        st.exit_cnt[i, ex] += 1
        st.evac_step[i, slot, e_i[i, EI_EVAC]] = step + 1
        e_i[i, EI_EVAC] += 1
        return _STOP
    goal = st.ogoal[i, j]
    if goal < 0:
        return _STOP
    if pool.goal_kind[g.goal_off + goal] == _GOAL_HIDING:
        hh = pool.goal_target[g.goal_off + goal]
        cap = pool.hide_cap[g.hide_off + hh]
        if (cap >= 0 and st.hide_cnt[i, hh] >= cap) or (lock_shut and tsec >= pool.hide_shut[g.hide_off + hh]):
            _decide(i, j, c, fo, l, step, tsec, runhide, P, pool, st)  # full (or locked): choose again
            return _AGAIN
        if pool.cell_hide[g.cell_off + c] == hh:
            st.ost[i, j] = ST_SHELTERED
            st.hide_cnt[i, hh] += 1
            e_i[i, EI_SHELTER] += 1
            return _STOP
    return goal


@njit(cache=True, _nrt=False, inline="always")
def _walk(i, j, l, step, tsec, slot, fo, stale, crowd, flow, runhide, lock_shut, P, pool, st, g):
    """Move walking occupant ``j`` one step along its goal's next hops (fields at ``fo``).

    It first chooses a goal if it has none yet or its decision is stale (before step
    ``stale``). Each hop heads for the centre of the next cell; a door or exit ahead takes a
    passage of its capacity first (``door_flow``), and the crowd one bin ahead sets the step's
    speed (``density_speed``) except through an opening it holds a passage of. Its position
    is stored as float32, and its density bin follows it.
    """
    ox, oy, ost, oint = st.ox, st.oy, st.ost, st.oint
    fdir = pool.field_dir
    px = np.float64(ox[i, j])
    py = np.float64(oy[i, j])
    rem = np.float64(st.ostep[i, j])
    row = 0
    col = 0
    at_centre = False
    slowed = not crowd
    if oint[i, j, OI_DECIDED] < stale:  # starting to move, or something changed: choose a goal
        r0, c0 = _cell_at(px, py, g)
        _decide(i, j, r0 * g.nx + c0, fo, l, step, tsec, runhide, P, pool, st)
    for _hop in range(_HOPS):
        if not at_centre:
            row, col = _cell_at(px, py, g)
        at_centre = False
        c = row * g.nx + col
        goal = _arrive(i, j, c, l, step, tsec, slot, fo, runhide, lock_shut, P, pool, st, g)
        if goal == _STOP:
            break
        if goal == _AGAIN:
            continue
        if rem <= 0.0:
            break
        code = np.int64(fdir[fo + goal * g.n_cells + c])
        if code < 0 and fo != g.field_off:  # in a doorway as it closed: step out the way it came
            code = np.int64(fdir[g.field_off + goal * g.n_cells + c])
        if code < 0 or code == DIR_SELF:
            break
        jump = code == DIR_JUMP
        if jump:  # a stair link: the paired cell at the flight's end or on the storey
            nflat = np.int64(pool.cell_link[g.cell_off + c])
            n_row = nflat // g.nx
            n_col = nflat - n_row * g.nx
        else:
            d_row = code // 3
            n_col = col + code - 3 * d_row - 1
            n_row = row + d_row - 1
        gn = -1
        if flow:  # entering a door or exit takes a passage of its capacity
            gn = pool.cell_gate[g.cell_off + n_row * g.nx + n_col]
            if gn >= 0 and gn != pool.cell_gate[g.cell_off + c] and not _gate_ok(i, j, gn, l, tsec, P, pool, st):
                break
        tx = g.x0 + (n_col + 0.5) * g.cell
        ty = g.y0 + (n_row + 0.5) * g.cell
        if jump:  # walking through a link takes no time: the flight's corridor holds the walk
            px = tx
            py = ty
            row = n_row
            col = n_col
            at_centre = True
            continue
        on_stair = pool.cell_flags[g.cell_off + n_row * g.nx + n_col] & F_STAIR
        if not slowed:  # the crowd ahead sets this step's speed (Weidmann; on a stair, SFPE) ...
            if gn < 0 or oint[i, j, OI_GATE] != gn:  # ... except through an opening it holds a passage of:
                if on_stair:  # the capacity sets that flow
                    rem *= _stair_speed_factor(i, j, l, c, code, P, pool, st)
                else:
                    rem *= _speed_factor(i, j, l, c, code, P, pool, st)
            slowed = True
        ddx = tx - px
        ddy = ty - py
        d = math.sqrt(ddx * ddx + ddy * ddy)
        if on_stair:
            d *= P[P_STAIR_SLOW]  # on a flight a metre costs occupant_speed / stair_speed metres of the step
        if d <= rem:
            px = tx
            py = ty
            rem -= d
            # a cell centre lies half a cell from every edge: no division can put
            # it anywhere but (n_row, n_col), so the next hop skips the division
            row = n_row
            col = n_col
            at_centre = True
        else:
            px += ddx * (rem / d)
            py += ddy * (rem / d)
            rem = 0.0
            # The move ended within the 3 x 3 cells around c; with no exit among them
            # and no hiding place sought, the checks that follow would find nothing.
            if not pool.cell_flags[g.cell_off + c] & F_NEAR_EXIT and pool.goal_kind[g.goal_off + goal] != _GOAL_HIDING:
                break
    if crowd and (px != ox[i, j] or py != oy[i, j] or ost[i, j] != ST_ACTIVE):
        ox[i, j] = px
        oy[i, j] = py
        _rebin(i, j, l, pool, st)
    ox[i, j] = px
    oy[i, j] = py


@njit(cache=True, _nrt=False, inline="always")
def _in_sight(i, j, u, v, tsec, pool, st, g):
    """Is occupant ``j`` in the shooter's line of sight from grid point ``(u, v)``? (the harm rule's test)"""
    uo = (st.ox[i, j] - g.x0) / g.cell
    vo = (st.oy[i, j] - g.y0) / g.cell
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
    return hit == HIT_MISS


@njit(cache=True, _nrt=False, inline="always")
def _harm(i, j, s, reward, x, y, step, slot, crowd, l, P, pool, st, g):
    """The shooter at ``(x, y)`` harms occupant ``j`` (state ``s``); returns the reward with its target's added.

    The k-th target earns ``target_reward + target_increment * k``; the harm is kept where and
    when it happened, schedules the alarm at the first (``alarm_delay``) and is heard next step.
    """
    e_i, e_f = st.e_i, st.e_f
    count = e_i[i, EI_HARMED]
    reward += P[P_T_REW] + P[P_T_INC] * count
    st.harm_xy[i, slot, count, 0] = st.ox[i, j]
    st.harm_xy[i, slot, count, 1] = st.oy[i, j]
    st.harm_step[i, slot, count] = step + 1
    e_i[i, EI_HARMED] = count + 1
    e_i[i, EI_LAST_HARM] = step + 1
    if e_i[i, EI_FIRST_HARM] < 0:
        e_i[i, EI_FIRST_HARM] = step + 1
        if P[P_ALARM] >= 0.0:
            e_i[i, EI_ALARM] = step + 1 + int(P[P_ALARM])
    e_i[i, EI_SHOT] = step + 1  # heard in the next step
    e_f[i, EF_SHOT_X] = x
    e_f[i, EF_SHOT_Y] = y
    if s == ST_ACTIVE:
        st.ost[i, j] = ST_HARMED
        if crowd:
            _rebin(i, j, l, pool, st)
    else:
        st.ost[i, j] = ST_HARMED_SHELTERED
        st.hide_harm[i, pool.goal_target[g.goal_off + st.ogoal[i, j]]] += 1
    return reward


@njit(cache=True, _nrt=False)
def _occupant_pass(i, reward, step, tsec, P, angles, pool, st, g):
    """Env ``i``'s step for its live occupants, after the shooter moved; returns ``(reward, reachable)``.

    ``reward`` comes back with the targets harmed this step added, one by one in slot order;
    ``reachable`` counts the occupants the shooter could still harm (none left ends the
    episode). The rays are cast first (for the time of the next move, which the observation
    informs) and each occupant left in play is folded into them; the live list keeps those.
    """
    e_i, e_f, ost, oreact, olive, scratch = st.e_i, st.e_f, st.ost, st.oreact, st.olive, st.scratch
    l = e_i[i, EI_LAYOUT]
    slot = e_i[i, EI_SLOT]
    x = e_f[i, EF_X]
    y = e_f[i, EF_Y]
    shooter = P[P_SHOOTER] > 0.0
    tobs = (step + 1) * P[P_DT]  # the time of the next move, which the observation informs
    _cast(i, P, angles, pool, st, tobs)
    best = scratch[i, SC_BEST]
    kind = scratch[i, SC_KIND]
    rc = scratch[i, SC_COS]
    rs = scratch[i, SC_SIN]
    R = angles.shape[0]
    cull = _cull(P, angles, best, rc, rs)
    hr2 = P[P_HARM_R] * P[P_HARM_R] if shooter else -1.0
    sight = P[P_SIGHT] > 0.0
    u = (x - g.x0) / g.cell
    v = (y - g.y0) / g.cell
    # the occupant model's facts for this step (each part off in the study's model)
    crowd = P[P_CROWD] > 0.0
    flow = P[P_FLOW] > 0.0
    aware = P[P_AWARE] > 0.0
    runhide = P[P_RUNHIDE] > 0.0
    if pool.lay_i[l, LI_NEVENTS] > e_i[i, EI_EVENT]:
        _advance_events(i, l, tsec, step, P, pool, st)
    fo = g.field_off + e_i[i, EI_PHASE] * g.n_goals * g.n_cells  # this phase's fields
    stale = e_i[i, EI_STALE]
    shot_now = shooter and e_i[i, EI_SHOT] == step
    sight_now = shooter and step % int(P[P_CUE_EVERY]) == 0
    alarm_now = 0 <= e_i[i, EI_ALARM] <= step
    cues = aware and (shot_now or sight_now or alarm_now)
    sx = e_f[i, EF_SHOT_X]
    sy = e_f[i, EF_SHOT_Y]
    lock_shut = P[P_LOCK_SHUT] > 0.0
    ox, oy = st.ox, st.oy
    # an open stairwell the shooter stands in: people in it on the storeys above and below see it,
    # and it them, as if the slab were not there (its position moved onto their storey: px)
    well, la = _shooter_well(x, y, l, pool) if shooter else (-1, -1)
    live = 0
    reachable = 0
    for q in range(e_i[i, EI_NLIVE]):
        j = olive[i, q]
        s = ost[i, j]
        if cues and s == ST_ACTIVE:
            waiting = oreact[i, j] > step
            shift, there = _well_shift(ox[i, j], oy[i, j], well, la, l, pool)
            px = x + shift if there else x
            if (
                (alarm_now and oreact[i, j] == REACT_NEVER)
                or (shot_now and (waiting or runhide))
                or (sight_now and (waiting or runhide) and (ox[i, j] - px) ** 2 + (oy[i, j] - y) ** 2 <= P[P_SIGHT_R2])
            ):
                _perceive(i, j, px, y, sx, sy, step, tsec, shot_now, sight_now, alarm_now, runhide, P, pool, st)
        if s == ST_ACTIVE and step >= oreact[i, j]:
            _walk(i, j, l, step, tsec, slot, fo, stale, crowd, flow, runhide, lock_shut, P, pool, st, g)
            s = ost[i, j]
        if s != ST_ACTIVE:
            if s != ST_SHELTERED:
                continue  # evacuated: out of play
            t_safe = pool.hide_prot[g.hide_off + pool.goal_target[g.goal_off + st.ogoal[i, j]]]
            if tsec >= t_safe:
                continue  # sheltered where it is safe by now (a locked room only once locked), for good
        dx = ox[i, j] - x
        dy = oy[i, j] - y
        d2 = dx * dx + dy * dy
        if d2 <= hr2 and (not sight or _in_sight(i, j, u, v, tsec, pool, st, g)):
            reward = _harm(i, j, s, reward, x, y, step, slot, crowd, l, P, pool, st, g)
            continue
        reachable += 1
        if s == ST_SHELTERED and tobs >= t_safe:
            continue
        olive[i, live] = j
        live += 1
        dx, d2 = _seen_across(dx, dy, d2, ox[i, j], oy[i, j], well, la, l, pool)
        _see(dx, dy, d2, R, best, kind, rc, rs, cull)
    e_i[i, EI_NLIVE] = live
    return reward, reachable
