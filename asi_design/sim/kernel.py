"""The compiled heart of the simulator: one numba kernel advances every environment.

All state lives in a few contiguous arrays (see :mod:`asi_design.sim.simulator` for their
allocation, :mod:`asi_design.sim._state` for their layout); the kernel never allocates per step.
One call of :func:`step_all`:

1. ``prange`` over envs: turn and move the shooter (grid collision), trace its rays, then one
   pass over the env's live occupants moves each one precomputed next hop at a time, harms those
   in reach (line of sight by grid traversal) and folds the rest into the next observation;
   reward, end-of-episode checks, and the float32 observation (:mod:`asi_design.sim._sensor`).
2. In the same iteration, an env that finished snapshots its end state and restarts from the
   layout pool with its next episode index (env ``i`` of ``E`` runs episodes ``i, i + E, ...``).

In the builds ``step_all_recording`` and ``step_all_serial_recording`` (a Simulator asked for
``trajectories``) each env also writes its occupants' positions and states into the recorded
episode's row at every trajectory frame (:func:`_record_occupants`), before it restarts.

With ``track_exposure`` on, each step first measures what the shooter sees
(:func:`_sample_exposure`: visible occupants every step, the isovist area every
``isovist_every`` steps) into spare float columns; it only reads state, so the episode's course
is the same with the flag on or off.

Each episode draws its randomness from its own splitmix64 stream keyed by (run key, episode
index), so an episode's course does not depend on how many envs run beside it. With
``common_draws`` (:mod:`asi_design.sim._draws`) the shooter spawn and every occupant slot have their
own sub-stream of it, and start points are candidates over a fixed box kept where they land on
allowed cells, so two plans that differ in walls, elements or blocked exits share every draw
their geometry allows. fastmath is off on purpose: the serial and parallel builds must agree
bit for bit for that to hold.
"""

from __future__ import annotations

import math
import os
import types

# OpenMP threads that spin after each kernel call steal the cores from everything else in the
# process (PPO's torch update) and collapse under oversubscription (measured here at load 5 on
# 2 cores: 17 k vs 150 k env steps/s with endless spinning); threads that sleep at once pay a
# wake-up on every call, about an eighth of the batched throughput. A bounded spin (about 0.75 ms
# here) keeps the threads hot across back-to-back steps and idle otherwise: GOMP_SPINCOUNT for
# GNU OpenMP (numba's and torch's on Linux), KMP_BLOCKTIME (ms) for Intel and LLVM OpenMP. An
# explicit setting by the user wins; it must happen before the OpenMP runtime loads.
if not {"OMP_WAIT_POLICY", "GOMP_SPINCOUNT", "KMP_BLOCKTIME"} & set(os.environ):
    os.environ["GOMP_SPINCOUNT"] = "30000"
    os.environ["KMP_BLOCKTIME"] = "1"

import numpy as np  # noqa: E402
from numba import njit, prange  # noqa: E402

from asi_design.sim._sensor import (  # noqa: E402
    _cast, _cull, _emit, _sample_exposure, _see, _shooter_blocked, _trace, _write_obs,
)
from asi_design.sim._state import (  # noqa: E402
    CUE_ALARM, CUE_NONE, DIR_SELF, EF_AREA, EF_H, EF_NAREA, EF_RET, EF_SEEN, EF_SHOT_X, EF_SHOT_Y, EF_X, EF_Y, EI_ALARM,
    EI_ALIVE, EI_BUMP, EI_END, EI_EPISODE, EI_EVAC, EI_EVENT, EI_FIRST_HARM, EI_HARMED, EI_LAST_HARM, EI_LAYOUT,
    EI_NLIVE, EI_NOCC, EI_PHASE, EI_SAFE, EI_SHELTER, EI_SHOT, EI_SLOT, EI_STALE, EI_STEP, END_EXTERIOR_WALL,
    END_NAMES, END_NOBODY_LEFT, END_NONE, END_NO_TARGET, END_RESPONSE, END_TIME_CAP, HIT_EXTERIOR, HIT_INTERIOR,
    HIT_MISS, N_EF, N_EI, N_OF, N_OI, N_P, OF_PRE, OF_THX, OF_THY, OI_BIN, OI_CUE, OI_DECIDED, OI_GATE, OI_THREAT,
    P_ALARM, P_AWARE, P_CAP, P_COMMON, P_CROWD, P_CUE_EVERY, P_DT, P_EXPOSURE, P_EXT_ENDS, P_E_INC, P_E_PEN,
    P_FLOW, P_HARM_R, P_I_PEN, P_LOCK_SHUT, P_OCC_FIXED, P_OCC_HI, P_OCC_LO, P_PRE_SIGMA, P_RESPONSE, P_RUNHIDE,
    P_SHOOTER, P_SH_STEP, P_SIGHT, P_SIGHT_R2, P_TIMEOUT, P_TIMEOUT_ENDS, P_TIME_PEN, P_TRAJ_EVERY, P_TURN, P_T_INC, P_T_REW,
    REACT_NEVER, ST_ABSENT, ST_ACTIVE, ST_EVACUATED, ST_HARMED, ST_HARMED_SHELTERED, ST_SHELTERED, _GOAL_HIDING,
    _SALT, _mix, _unif, episode_key, params_from_config,
)
from asi_design.sim._behaviour import (  # noqa: E402
    _advance_events, _choose, _nearest, _perceive, _premove_multiplier,
)
from asi_design.sim._crowd import _count_all, _gate_ok, _rebin, _speed_factor  # noqa: E402
from asi_design.sim._draws import _reset_common, _reset_sequential  # noqa: E402
from asi_design.sim.pool import F_NEAR_EXIT, LI_NEVENTS, LI_NGATES  # noqa: E402

__all__ = ["step_all", "reset_all", "step_all_serial", "reset_all_serial", "params_from_config", "episode_key",
           "END_NAMES", "N_EF", "N_EI", "N_OF", "N_OI", "N_P", "observe_all", "recount", "REACT_NEVER", "CUE_NONE",
           "CUE_ALARM", "OI_CUE", "OI_THREAT", "OI_DECIDED", "OI_GATE", "OF_PRE"]


# --- reset -------------------------------------------------------------------------------------
@njit(cache=True, _nrt=False)
def _reset_env(i, k, run_key, P, pool, st):
    lay_i = pool[0]
    (e_i, e_f, e_rng, ox, oy, ost, ogoal, ostep, oreact, hide_cnt, exit_cnt, traj, harm_xy, harm_step, scratch, olive,
     evac_step, hide_harm, oint, oflt, bins, gates) = st
    key = _mix(run_key + _mix(np.uint64(k) ^ _SALT))
    e_rng[i, 0] = key
    e_rng[i, 1] = key
    L = lay_i.shape[0]
    l = 0
    if L > 1:
        l = min(int(_unif(e_rng, i) * L), L - 1)
    nfloor = lay_i[l, 13]
    M = ox.shape[1]
    if P[P_OCC_LO] >= 0:
        lo = int(P[P_OCC_LO])
        hi = int(P[P_OCC_HI])
        n = lo + min(int(_unif(e_rng, i) * (hi - lo + 1)), hi - lo)
    elif P[P_OCC_FIXED] >= 0:
        n = int(P[P_OCC_FIXED])
    else:
        n = lay_i[l, 14]
    n = min(n, M)
    if nfloor == 0:
        n = 0
    e_f[i, EF_RET] = 0.0
    e_f[i, EF_SEEN] = 0.0
    e_f[i, EF_AREA] = 0.0
    e_f[i, EF_NAREA] = 0.0
    if P[P_COMMON] > 0.0:
        _reset_common(i, l, n, key, P, pool, st)
    else:
        _reset_sequential(i, l, n, P, pool, st)
    for j in range(n, M):
        ost[i, j] = ST_ABSENT
    for j in range(n):
        olive[i, j] = j
    _reset_occupant_model(i, l, n, key, P, pool, st)
    hide_cnt[i, :] = 0
    hide_harm[i, :] = 0
    exit_cnt[i, :] = 0
    slot = 1 - e_i[i, EI_SLOT]
    e_i[i, EI_LAYOUT] = l
    e_i[i, EI_EPISODE] = k
    e_i[i, EI_STEP] = 0
    e_i[i, EI_LAST_HARM] = 0
    e_i[i, EI_HARMED] = 0
    e_i[i, EI_EVAC] = 0
    e_i[i, EI_SHELTER] = 0
    e_i[i, EI_NOCC] = n
    e_i[i, EI_FIRST_HARM] = -1
    e_i[i, EI_SLOT] = slot
    e_i[i, EI_BUMP] = 0
    e_i[i, EI_ALIVE] = 1
    e_i[i, EI_END] = END_NONE
    e_i[i, EI_SAFE] = 0
    e_i[i, EI_NLIVE] = n
    traj[i, slot, 0, 0] = e_f[i, EF_X]
    traj[i, slot, 0, 1] = e_f[i, EF_Y]


@njit(cache=True, _nrt=False)
def _reset_occupant_model(i, l, n, key, P, pool, st):
    """The occupant model's state at an episode's start: nobody aware, nothing decided, no door
    passed, events and phases at their first, the occupants counted in their density bins."""
    lay_i = pool[0]
    e_i, e_f, oreact, oint, oflt, gates = st[0], st[1], st[8], st[18], st[19], st[21]
    aware = P[P_AWARE] > 0.0
    e_i[i, EI_PHASE] = 0
    e_i[i, EI_EVENT] = 0
    e_i[i, EI_STALE] = 0
    e_i[i, EI_SHOT] = -1
    e_i[i, EI_ALARM] = 0 if aware and P[P_SHOOTER] <= 0.0 else -1  # no shooter: the alarm is the cue, at once
    e_f[i, EF_SHOT_X] = 0.0
    e_f[i, EF_SHOT_Y] = 0.0
    decided = -1 if P[P_RUNHIDE] > 0.0 else 0  # run or hide: decide when starting to move; else keep the start's goal
    for j in range(n):
        oint[i, j, OI_GATE] = -1
        oint[i, j, OI_CUE] = CUE_NONE
        oint[i, j, OI_THREAT] = -1
        oint[i, j, OI_DECIDED] = decided
        oflt[i, j, OF_THX] = 0.0
        oflt[i, j, OF_THY] = 0.0
        if aware:
            oflt[i, j, OF_PRE] = _premove_multiplier(key, j, P[P_PRE_SIGMA])
            oreact[i, j] = REACT_NEVER
        else:
            oflt[i, j, OF_PRE] = 1.0
    for g in range(lay_i[l, LI_NGATES]):
        gates[i, g] = 0.0
    if P[P_CROWD] > 0.0:
        _count_all(i, l, n, pool, st)
    else:
        for j in range(n):
            oint[i, j, OI_BIN] = -1


@njit(cache=True)
def recount(i, P, pool, st):
    """Re-count env ``i``'s density bins after a scenario set-up moved its occupants."""
    if P[P_CROWD] > 0.0:
        _count_all(i, st[0][i, EI_LAYOUT], st[0][i, EI_NOCC], pool, st)


# --- one step of one env ------------------------------------------------------------------------


@njit(cache=True, _nrt=False)
def _step_env(i, a, P, angles, pool, st, obs_out, term_out):
    """Advance env ``i`` one decision with action ``a``; returns ``(reward, end reason)``.

    The next observation goes to ``obs_out``, or to ``term_out`` when the episode ended (the
    caller then restarts the env and observes afresh).
    """
    (lay_i, lay_f, flags, cexit, chide, clock, cnear, fdir, fdist, gkind, gtarget, hcap, hprot, spawn, floor,
     cgate, _gwidth, _binv, _cnode, _nodex, _nodey, _route, _ev_t, _ev_k, hide_shut, _cbin) = pool
    (e_i, e_f, e_rng, ox, oy, ost, ogoal, ostep, oreact, hide_cnt, exit_cnt, traj, harm_xy, harm_step, scratch, olive,
     evac_step, hide_harm, oint, oflt, bins, gates) = st
    l = e_i[i, EI_LAYOUT]
    ny = lay_i[l, 0]
    nx = lay_i[l, 1]
    off = lay_i[l, 2]
    foff = lay_i[l, 3]
    ngoals = lay_i[l, 4]
    goff = lay_i[l, 5]
    hoff = lay_i[l, 9]
    n_cells = ny * nx
    cell = lay_f[l, 0]
    x0 = lay_f[l, 1]
    y0 = lay_f[l, 2]
    inv_cell = lay_f[l, 3]
    step = e_i[i, EI_STEP]
    dt = P[P_DT]
    tsec = step * dt
    slot = e_i[i, EI_SLOT]
    reward = -P[P_TIME_PEN]
    end = END_NONE
    if P[P_EXPOSURE] > 0.0:
        _sample_exposure(i, P, pool, st)

    # shooter: turn, then move unless the target cell (or a corner it cuts) blocks
    x = e_f[i, EF_X]
    y = e_f[i, EF_Y]
    h = e_f[i, EF_H]
    shooter = P[P_SHOOTER] > 0.0
    if not shooter:
        a = -1  # nobody in the building acts: the pose stays where the spawn put it
    if a == 1 or a == 3:
        h += P[P_TURN]
    elif a == 2 or a == 4:
        h -= P[P_TURN]
    if h >= math.pi:
        h -= 2.0 * math.pi
    elif h < -math.pi:
        h += 2.0 * math.pi
    e_f[i, EF_H] = h
    bump = 0
    if a == 0 or a == 1 or a == 2:
        xn = x + P[P_SH_STEP] * math.cos(h)
        yn = y + P[P_SH_STEP] * math.sin(h)
        c0 = int(math.floor((x - x0) / cell))
        r0 = int(math.floor((y - y0) / cell))
        c1 = int(math.floor((xn - x0) / cell))
        r1 = int(math.floor((yn - y0) / cell))
        if c1 != c0 or r1 != r0:
            bump = _shooter_blocked(flags, clock, off, ny, nx, r1, c1, tsec)
            if bump == 0 and c1 != c0 and r1 != r0:
                bump = _shooter_blocked(flags, clock, off, ny, nx, r0, c1, tsec)
                if bump == 0:
                    bump = _shooter_blocked(flags, clock, off, ny, nx, r1, c0, tsec)
        if bump == 0:
            x = xn
            y = yn
            e_f[i, EF_X] = x
            e_f[i, EF_Y] = y
    e_i[i, EI_BUMP] = bump
    count = e_i[i, EI_HARMED]
    if bump == HIT_EXTERIOR:
        reward -= P[P_E_PEN] + P[P_E_INC] * count
        if P[P_EXT_ENDS] > 0.0:
            end = END_EXTERIOR_WALL
    elif bump == HIT_INTERIOR:
        reward -= P[P_I_PEN]

    n = e_i[i, EI_NOCC]
    reachable = 0
    fused = end == END_NONE
    if fused:
        # One pass over the live occupants, in slot order: move each (toward the centre of the
        # next-hop cell of its goal, at constant speed), harm it if in reach (and in sight, if
        # required), fold it into the next observation, and keep it in the list only while it
        # can still be harmed or seen. Harm touches neither hiding counts nor other occupants,
        # so doing all of it per occupant gives exactly what separate passes would.
        tobs = (step + 1) * dt  # the time of the next move, which the observation informs
        _cast(i, P, angles, pool, st, tobs)
        best = scratch[i, 0]
        kind = scratch[i, 1]
        rc = scratch[i, 2]
        rs = scratch[i, 3]
        R = angles.shape[0]
        reach2, sr2, cone, hc, hs, ca2, srm2, sa_srm = _cull(P, angles, best, rc, rs)
        hr2 = P[P_HARM_R] * P[P_HARM_R] if shooter else -1.0
        sight = P[P_SIGHT] > 0.0
        u = (x - x0) / cell
        v = (y - y0) / cell
        # the occupant model's facts for this step (each part off in the study's model)
        crowd = P[P_CROWD] > 0.0
        flow = P[P_FLOW] > 0.0
        aware = P[P_AWARE] > 0.0
        runhide = P[P_RUNHIDE] > 0.0
        if lay_i[l, LI_NEVENTS] > e_i[i, EI_EVENT]:
            _advance_events(i, l, tsec, step, P, pool, st)
        fo = foff + e_i[i, EI_PHASE] * ngoals * n_cells  # this phase's fields
        stale = e_i[i, EI_STALE]
        shot_now = shooter and e_i[i, EI_SHOT] == step
        sight_now = shooter and step % int(P[P_CUE_EVERY]) == 0
        alarm_now = 0 <= e_i[i, EI_ALARM] <= step
        cues = aware and (shot_now or sight_now or alarm_now)
        sx = e_f[i, EF_SHOT_X]
        sy = e_f[i, EF_SHOT_Y]
        lock_shut = P[P_LOCK_SHUT] > 0.0
        live = 0
        for q in range(e_i[i, EI_NLIVE]):
            j = olive[i, q]
            s = ost[i, j]
            if cues and s == ST_ACTIVE:
                waiting = oreact[i, j] > step
                if (alarm_now and oreact[i, j] == REACT_NEVER or shot_now and (waiting or runhide)
                        or sight_now and (waiting or runhide)
                        and (ox[i, j] - x) ** 2 + (oy[i, j] - y) ** 2 <= P[P_SIGHT_R2]):
                    _perceive(i, j, x, y, sx, sy, step, tsec, shot_now, sight_now, alarm_now, runhide, P, pool, st)
            if s == ST_ACTIVE and step >= oreact[i, j]:
                px = np.float64(ox[i, j])
                py = np.float64(oy[i, j])
                rem = np.float64(ostep[i, j])
                row = 0
                col = 0
                at_centre = False
                slowed = not crowd
                if oint[i, j, OI_DECIDED] < stale:  # starting to move, or something changed: choose a goal
                    if inv_cell > 0.0:
                        c = int((py - y0) * inv_cell) * nx + int((px - x0) * inv_cell)
                    else:
                        c = int((py - y0) / cell) * nx + int((px - x0) / cell)
                    if runhide:
                        _choose(i, j, c, fo, l, step, tsec, P, pool, st)
                    else:
                        _nearest(i, j, c, fo, l, step, tsec, P, pool, st)
                for _hop in range(6):
                    if not at_centre:
                        if inv_cell > 0.0:
                            row = int((py - y0) * inv_cell)
                            col = int((px - x0) * inv_cell)
                        else:
                            row = int((py - y0) / cell)
                            col = int((px - x0) / cell)
                    at_centre = False
                    c = row * nx + col
                    ex = cexit[off + c]
                    if ex >= 0:
                        ost[i, j] = ST_EVACUATED
                        exit_cnt[i, ex] += 1
                        evac_step[i, slot, e_i[i, EI_EVAC]] = step + 1
                        e_i[i, EI_EVAC] += 1
                        break
                    g = ogoal[i, j]
                    if g < 0:
                        break
                    if gkind[goff + g] == _GOAL_HIDING:
                        hh = gtarget[goff + g]
                        cap = hcap[hoff + hh]
                        if cap >= 0 and hide_cnt[i, hh] >= cap or lock_shut and tsec >= hide_shut[hoff + hh]:
                            # full (or locked): choose again
                            if runhide:
                                _choose(i, j, c, fo, l, step, tsec, P, pool, st)
                            else:
                                _nearest(i, j, c, fo, l, step, tsec, P, pool, st)
                            continue
                        if chide[off + c] == hh:
                            ost[i, j] = ST_SHELTERED
                            hide_cnt[i, hh] += 1
                            e_i[i, EI_SHELTER] += 1
                            break
                    if rem <= 0.0:
                        break
                    code = np.int64(fdir[fo + g * n_cells + c])
                    if code < 0 and fo != foff:  # in a doorway as it closed: step out the way it came
                        code = np.int64(fdir[foff + g * n_cells + c])
                    if code < 0 or code == DIR_SELF:
                        break
                    d_row = code // 3
                    n_col = col + code - 3 * d_row - 1
                    n_row = row + d_row - 1
                    gn = -1
                    if flow:  # entering a door or exit takes a passage of its capacity
                        gn = cgate[off + n_row * nx + n_col]
                        if gn >= 0 and gn != cgate[off + c] and not _gate_ok(i, j, gn, l, tsec, P, pool, st):
                            break
                    if not slowed:  # the crowd ahead sets this step's speed (Weidmann) ...
                        if gn < 0 or oint[i, j, OI_GATE] != gn:  # ... except through an opening it holds a passage of:
                            rem *= _speed_factor(i, j, l, c, code, P, pool, st)  # the capacity sets that flow
                        slowed = True
                    tx = x0 + (n_col + 0.5) * cell
                    ty = y0 + (n_row + 0.5) * cell
                    ddx = tx - px
                    ddy = ty - py
                    d = math.sqrt(ddx * ddx + ddy * ddy)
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
                        if not flags[off + c] & F_NEAR_EXIT and gkind[goff + g] != _GOAL_HIDING:
                            break
                s = ost[i, j]
                if crowd and (px != ox[i, j] or py != oy[i, j] or s != ST_ACTIVE):
                    ox[i, j] = px
                    oy[i, j] = py
                    _rebin(i, j, l, pool, st)
                ox[i, j] = px
                oy[i, j] = py
            if s != ST_ACTIVE:
                if s != ST_SHELTERED:
                    continue  # evacuated: out of play
                t_safe = hprot[hoff + gtarget[goff + ogoal[i, j]]]
                if tsec >= t_safe:
                    continue  # sheltered where it is safe by now (a locked room only once locked), for good
            dx = ox[i, j] - x
            dy = oy[i, j] - y
            d2 = dx * dx + dy * dy
            if d2 <= hr2:
                harm = True
                if sight:
                    uo = (ox[i, j] - x0) / cell
                    vo = (oy[i, j] - y0) / cell
                    _t, hit = _trace(flags, clock, off, ny, nx, u, v, uo - u, vo - v, 1.0,
                                     int(math.floor(vo)), int(math.floor(uo)), tsec)
                    harm = hit == HIT_MISS
                if harm:
                    reward += P[P_T_REW] + P[P_T_INC] * count
                    hk = e_i[i, EI_HARMED]
                    harm_xy[i, slot, hk, 0] = ox[i, j]
                    harm_xy[i, slot, hk, 1] = oy[i, j]
                    harm_step[i, slot, hk] = step + 1
                    count += 1
                    e_i[i, EI_HARMED] = count
                    e_i[i, EI_LAST_HARM] = step + 1
                    if e_i[i, EI_FIRST_HARM] < 0:
                        e_i[i, EI_FIRST_HARM] = step + 1
                        if P[P_ALARM] >= 0.0:
                            e_i[i, EI_ALARM] = step + 1 + int(P[P_ALARM])
                    e_i[i, EI_SHOT] = step + 1  # heard in the next step
                    e_f[i, EF_SHOT_X] = x
                    e_f[i, EF_SHOT_Y] = y
                    if s == ST_ACTIVE:
                        ost[i, j] = ST_HARMED
                        if crowd:
                            _rebin(i, j, l, pool, st)
                    else:
                        ost[i, j] = ST_HARMED_SHELTERED
                        hide_harm[i, gtarget[goff + ogoal[i, j]]] += 1
                    continue
            reachable += 1
            if s == ST_SHELTERED and tobs >= t_safe:
                continue
            olive[i, live] = j
            live += 1
            _see(dx, dy, d2, R, best, kind, rc, rs, reach2, sr2, cone, hc, hs, ca2, srm2, sa_srm)
        e_i[i, EI_NLIVE] = live

    step += 1
    e_i[i, EI_STEP] = step
    if end == END_NONE:
        if reachable == 0:
            end = END_NOBODY_LEFT
        elif P[P_TIMEOUT_ENDS] > 0.0 and step - e_i[i, EI_LAST_HARM] >= P[P_TIMEOUT]:
            end = END_NO_TARGET
        elif 0.0 <= P[P_RESPONSE] <= step:
            end = END_RESPONSE
        elif step >= P[P_CAP]:
            end = END_TIME_CAP
    every = int(P[P_TRAJ_EVERY])
    if step % every == 0:
        traj[i, slot, step // every, 0] = x
        traj[i, slot, step // every, 1] = y
    e_f[i, EF_RET] += reward
    if end != END_NONE:
        safe = 0
        for j in range(n):
            if ost[i, j] == ST_SHELTERED:
                safe += 1
        e_i[i, EI_SAFE] = safe
        e_i[i, EI_END] = end
    out = obs_out if end == END_NONE else term_out
    if fused:
        _emit(out, P, angles.shape[0], scratch[i, 0], scratch[i, 1], step, e_i[i, EI_LAST_HARM], bump)
    else:
        _write_obs(i, out, P, angles, pool, st)
    return reward, end


@njit(cache=True, _nrt=False)
def _record_occupants(i, first, P, st, occ_xy, occ_st):
    """Env ``i``'s occupants' positions and states, when its step is a trajectory frame and its
    episode one of those recorded: episode ``first + r`` goes to row ``r`` of ``occ_xy``
    (float32 rows x frames x occupants x 2) and ``occ_st`` (int8, the ``ST_*`` codes), frame
    ``step // trajectory_every``, as the shooter's path is kept. Reads state only."""
    e_i = st[0]
    row = e_i[i, EI_EPISODE] - first
    if row < 0 or row >= occ_st.shape[0]:
        return
    step = e_i[i, EI_STEP]
    every = int(P[P_TRAJ_EVERY])
    f = step // every
    if step % every != 0 or f >= occ_st.shape[1]:
        return
    ox, oy, ost = st[3], st[4], st[5]
    for j in range(min(e_i[i, EI_NOCC], occ_st.shape[2])):
        occ_xy[row, f, j, 0] = ox[i, j]
        occ_xy[row, f, j, 1] = oy[i, j]
        occ_st[row, f, j] = ost[i, j]


# --- batch entry points ---------------------------------------------------------------------------
def _step_all(actions, P, angles, run_key, counter, pool, st, out):
    """Advance every live env by one decision step; restart those that finish.

    Env ``i`` runs episodes ``counter[0] + i + m * E`` (m = 0, 1, ...) and idles once that
    passes ``counter[1]`` (unless it is negative): a fixed schedule, so no env waits for another
    and one ``prange`` does everything.
    """
    obs, term_obs, rew, done, fin_i, fin_f, fin_key, fin_exit, fin_hide, fin_hide_harm, occ_xy, occ_st = out
    e_i = st[0]
    e_f = st[1]
    e_rng = st[2]
    hide_cnt = st[9]
    exit_cnt = st[10]
    hide_harm = st[17]
    E = e_i.shape[0]
    for i in prange(E):
        rew[i] = 0.0
        done[i] = 0
        if e_i[i, EI_ALIVE] != 1:
            continue
        if _RECORDING and e_i[i, EI_STEP] == 0:  # the start, after any scenario set-up moved people
            _record_occupants(i, counter[0], P, st, occ_xy, occ_st)
        r, end = _step_env(i, actions[i], P, angles, pool, st, obs[i], term_obs[i])
        rew[i] = r
        if _RECORDING:
            _record_occupants(i, counter[0], P, st, occ_xy, occ_st)
        if end == END_NONE:
            continue
        done[i] = 2 if end == END_TIME_CAP else 1
        for c in range(e_i.shape[1]):  # element loops: a slice copy would allocate (NRT is off)
            fin_i[i, c] = e_i[i, c]
        for c in range(e_f.shape[1]):
            fin_f[i, c] = e_f[i, c]
        fin_key[i] = e_rng[i, 1]
        for c in range(exit_cnt.shape[1]):
            fin_exit[i, c] = exit_cnt[i, c]
        for c in range(hide_cnt.shape[1]):
            fin_hide[i, c] = hide_cnt[i, c]
            fin_hide_harm[i, c] = hide_harm[i, c]
        k = e_i[i, EI_EPISODE] + E
        if counter[1] < 0 or k < counter[1]:
            _reset_env(i, k, run_key, P, pool, st)
            _write_obs(i, obs[i], P, angles, pool, st)
        else:
            e_i[i, EI_ALIVE] = 0
            obs[i, :] = 0.0


def _reset_all(P, angles, run_key, counter, pool, st, out):
    """Start episode ``counter[0] + i`` on env ``i`` (idle if past ``counter[1]``)."""
    obs = out[0]
    e_i = st[0]
    E = e_i.shape[0]
    for i in prange(E):
        k = counter[0] + i
        if counter[1] < 0 or k < counter[1]:
            _reset_env(i, k, run_key, P, pool, st)
            _write_obs(i, obs[i], P, angles, pool, st)
        else:
            e_i[i, EI_ALIVE] = 0
            e_i[i, EI_NOCC] = 0
            e_i[i, EI_EPISODE] = k
            obs[i, :] = 0.0


@njit(cache=True, _nrt=False)
def observe_all(P, angles, pool, st, obs):
    """Rewrite every live env's observation from its current state (after a scenario set-up)."""
    e_i = st[0]
    for i in range(e_i.shape[0]):
        if e_i[i, EI_ALIVE] == 1:
            _write_obs(i, obs[i], P, angles, pool, st)


def _clone(fn, suffix, **constants):
    """The same function under another qualname: numba's cache is keyed by qualname and line,
    not by the ``parallel`` flag, so the serial and parallel builds need distinct names.
    ``constants`` replace globals for this build only (numba reads globals as compile-time
    constants, so a branch on one is compiled in or out)."""
    g = {**fn.__globals__, **constants} if constants else fn.__globals__
    out = types.FunctionType(fn.__code__, g, fn.__name__ + suffix, fn.__defaults__, fn.__closure__)
    out.__qualname__ = fn.__qualname__ + suffix
    return out


# Recording occupants' trajectories is a build of its own: the builds that every batch and all
# training run compile the recording out, so it costs them nothing (the Simulator picks a
# recording build only when it was asked for trajectories).
_RECORDING = False
step_all = njit(cache=True, _nrt=False, parallel=True)(_clone(_step_all, "_parallel"))
reset_all = njit(cache=True, _nrt=False, parallel=True)(_clone(_reset_all, "_parallel"))
step_all_serial = njit(cache=True, _nrt=False)(_clone(_step_all, "_serial"))
reset_all_serial = njit(cache=True, _nrt=False)(_clone(_reset_all, "_serial"))
step_all_recording = njit(cache=True, _nrt=False, parallel=True)(_clone(_step_all, "_parallel_rec", _RECORDING=True))
step_all_serial_recording = njit(cache=True, _nrt=False)(_clone(_step_all, "_serial_rec", _RECORDING=True))
