"""The compiled heart of the simulator: one numba kernel advances every environment.

All state lives in a few contiguous arrays (see :mod:`asi_design.sim.simulator` for their
allocation); the kernel never allocates per step. One call of :func:`step_all`:

1. ``prange`` over envs: turn and move the shooter (grid collision), move occupants one
   precomputed next hop at a time, harm those in reach (line of sight by grid traversal),
   reward, end-of-episode checks, and the float32 observation (7 rays cast by
   Amanatides-Woo traversal on ``blocks_sight``, occupants as circles).
2. In the same iteration, an env that finished snapshots its end state and restarts from the
   layout pool with its next episode index (env ``i`` of ``E`` runs episodes ``i, i + E, ...``).

With ``track_exposure`` on, each step first measures what the shooter sees
(:func:`_sample_exposure`: visible occupants every step, the isovist area every
``isovist_every`` steps) into spare float columns; it only reads state, so the episode's course
is the same with the flag on or off.

Each episode draws its randomness from its own splitmix64 stream keyed by (run key, episode
index), so an episode's course does not depend on how many envs run beside it. fastmath is off
on purpose: the serial and parallel builds must agree bit for bit for that to hold.
"""

from __future__ import annotations

import math
import os
import types

# OpenMP threads that spin after each kernel call steal the cores from everything else in the
# process (PPO's torch update) and collapse under any oversubscription: measured here at load 5
# on 2 cores, 17 k vs 150 k env steps/s. Sleeping waits cost a few microseconds per call of
# ~1 ms. An explicit setting by the user wins; it must happen before the OpenMP runtime loads.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402
from numba import njit, prange  # noqa: E402

from asi_design.sim.pool import F_EXTERIOR, F_LOCK, F_SHOOTER, F_SIGHT

_F_SIGHT_OR_LOCK = F_SIGHT | F_LOCK

__all__ = ["step_all", "reset_all", "step_all_serial", "reset_all_serial", "params_from_config", "episode_key", "END_NAMES", "observe_all"]

# --- parameter vector (float64) --------------------------------------------------------------
(P_DT, P_CAP, P_FREEZE, P_REACT_SD, P_REACT_MIN, P_REACT_MAX, P_SPEED, P_SPEED_SD, P_SPEED_MIN,
 P_SPEED_MAX, P_OCC_FIXED, P_OCC_LO, P_OCC_HI, P_SH_STEP, P_TURN, P_HARM_R, P_SIGHT, P_SENSE_R,
 P_RAY_LEN, P_T_REW, P_T_INC, P_E_PEN, P_E_INC, P_I_PEN, P_TIME_PEN, P_TIMEOUT, P_TRAJ_EVERY,
 P_EXPOSURE, P_HALF_ANGLE, P_ISO_EVERY, P_ISO_RAYS) = range(31)
N_P = 31

# --- per-env integer state columns (int64) ---------------------------------------------------
(EI_LAYOUT, EI_EPISODE, EI_STEP, EI_LAST_HARM, EI_HARMED, EI_EVAC, EI_SHELTER, EI_NOCC,
 EI_FIRST_HARM, EI_SLOT, EI_BUMP, EI_ALIVE, EI_END, EI_SAFE, EI_PAD) = range(15)
N_EI = 15
# --- per-env float state columns (float64) ---------------------------------------------------
EF_X, EF_Y, EF_H, EF_RET, EF_SEEN, EF_AREA, EF_NAREA = range(7)
N_EF = 7  # EF_SEEN: visible occupants summed over steps; EF_AREA / EF_NAREA: isovist area samples

# occupant status
ST_ACTIVE, ST_SHELTERED, ST_EVACUATED, ST_HARMED, ST_HARMED_SHELTERED, ST_ABSENT = range(6)
# end reasons; END_TIME_CAP is the only truncation
END_NONE, END_EXTERIOR_WALL, END_NO_TARGET, END_NOBODY_LEFT, END_TIME_CAP = range(5)
END_NAMES = ("running", "exterior_wall", "no_target", "nobody_left", "time_cap")
# ray hit kinds (also the one-hot position + 1)
HIT_MISS, HIT_EXTERIOR, HIT_INTERIOR, HIT_OCCUPANT = range(4)


_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_SALT = np.uint64(0xD1B54A32D192ED03)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0
_BIG = 1e30
_GOAL_HIDING = 2


def params_from_config(cfg) -> np.ndarray:
    """Flatten a :class:`SimConfig` into the kernel's float64 parameter vector."""
    p = np.zeros(N_P, np.float64)
    p[P_DT] = cfg.dt
    p[P_CAP] = cfg.cap_steps
    p[P_FREEZE] = cfg.freeze_time
    p[P_REACT_SD] = cfg.reaction_sd
    p[P_REACT_MIN] = cfg.reaction_min
    p[P_REACT_MAX] = cfg.reaction_max
    p[P_SPEED] = cfg.occupant_speed
    p[P_SPEED_SD] = cfg.speed_sd
    p[P_SPEED_MIN] = cfg.speed_min
    p[P_SPEED_MAX] = cfg.speed_max
    p[P_OCC_FIXED] = -1 if cfg.occupants is None else cfg.occupants
    p[P_OCC_LO] = -1 if cfg.occupants_range is None else cfg.occupants_range[0]
    p[P_OCC_HI] = -1 if cfg.occupants_range is None else cfg.occupants_range[1]
    p[P_SH_STEP] = cfg.shooter_speed * cfg.dt
    p[P_TURN] = math.radians(cfg.turn_rate) * cfg.dt
    p[P_HARM_R] = cfg.harm_radius
    p[P_SIGHT] = 1.0 if cfg.harm_needs_sight else 0.0
    p[P_SENSE_R] = cfg.occupant_radius + cfg.ray_radius
    p[P_RAY_LEN] = cfg.ray_length
    p[P_T_REW] = cfg.target_reward
    p[P_T_INC] = cfg.target_increment
    p[P_E_PEN] = cfg.exterior_penalty
    p[P_E_INC] = cfg.exterior_increment
    p[P_I_PEN] = cfg.interior_penalty
    p[P_TIME_PEN] = cfg.time_penalty
    p[P_TIMEOUT] = cfg.timeout_steps
    p[P_TRAJ_EVERY] = cfg.trajectory_every
    p[P_EXPOSURE] = 1.0 if cfg.track_exposure else 0.0
    p[P_HALF_ANGLE] = math.radians(cfg.ray_half_angle)
    p[P_ISO_EVERY] = cfg.isovist_every
    p[P_ISO_RAYS] = cfg.isovist_rays
    return p


def _mix_py(z: int) -> int:
    m = (1 << 64) - 1
    z &= m
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & m
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & m
    return z ^ (z >> 31)


def episode_key(run_key: int, k: int) -> int:
    """The 64-bit key of episode ``k`` of a run; the kernel derives exactly the same."""
    return _mix_py((run_key + _mix_py((k ^ 0xD1B54A32D192ED03) & ((1 << 64) - 1))) & ((1 << 64) - 1))


# --- random numbers ----------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _mix(z):
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@njit(cache=True, inline="always")
def _unif(e_rng, i):
    s = e_rng[i, 0] + _GAMMA
    e_rng[i, 0] = s
    return (_mix(s) >> _S11) * _INV53


@njit(cache=True)
def _normal(e_rng, i):
    u1 = _unif(e_rng, i)
    u2 = _unif(e_rng, i)
    return math.sqrt(-2.0 * math.log(max(u1, 1e-300))) * math.cos(2.0 * math.pi * u2)


# --- grid traversal ----------------------------------------------------------------------------
@njit(cache=True)
def _trace(flags, lock, off, ny, nx, u, v, du, dv, max_t, end_r, end_c, tsec):
    """Amanatides-Woo from grid point (u, v) along (du, dv) until a sight-blocking cell.

    A cell blocks sight if its static flag says so or, for a cell with a lock (``F_LOCK``), once
    its lock time is at most ``tsec``, as :func:`_shooter_blocked` does for moves: the door is
    open until it locks. Only lock cells read ``lock``, so plans without locks pay one bit test.

    Returns ``(t, kind)``: the ray parameter where the blocking cell is entered and
    ``HIT_EXTERIOR`` / ``HIT_INTERIOR``, or ``(max_t, HIT_MISS)``. The start cell never blocks;
    reaching cell ``(end_r, end_c)`` stops the walk as a miss (line-of-sight checks).
    """
    c = int(math.floor(u))
    r = int(math.floor(v))
    if du > 0.0:
        sc = 1
        tdc = 1.0 / du
        tmc = (c + 1.0 - u) * tdc
    elif du < 0.0:
        sc = -1
        tdc = -1.0 / du
        tmc = (u - c) * tdc
    else:
        sc = 0
        tdc = _BIG
        tmc = _BIG
    if dv > 0.0:
        sr = 1
        tdr = 1.0 / dv
        tmr = (r + 1.0 - v) * tdr
    elif dv < 0.0:
        sr = -1
        tdr = -1.0 / dv
        tmr = (v - r) * tdr
    else:
        sr = 0
        tdr = _BIG
        tmr = _BIG
    while True:
        if tmc < tmr:
            t = tmc
            c += sc
            tmc += tdc
        else:
            t = tmr
            r += sr
            tmr += tdr
        if t >= max_t:
            return max_t, HIT_MISS
        if r == end_r and c == end_c:
            return t, HIT_MISS
        if r < 0 or r >= ny or c < 0 or c >= nx:
            return t, HIT_EXTERIOR
        f = flags[off + r * nx + c]
        if f & _F_SIGHT_OR_LOCK:
            if f & F_SIGHT or lock[off + r * nx + c] <= tsec:
                if f & F_EXTERIOR:
                    return t, HIT_EXTERIOR
                return t, HIT_INTERIOR


@njit(cache=True, inline="always")
def _shooter_blocked(flags, lock, off, ny, nx, r, c, tsec):
    """0 free, HIT_EXTERIOR or HIT_INTERIOR for the cell the shooter would enter."""
    if r < 0 or r >= ny or c < 0 or c >= nx:
        return HIT_EXTERIOR
    f = flags[off + r * nx + c]
    if f & F_SHOOTER:
        if f & F_EXTERIOR:
            return HIT_EXTERIOR
        return HIT_INTERIOR
    if lock[off + r * nx + c] <= tsec:
        return HIT_INTERIOR
    return 0


# --- observation ---------------------------------------------------------------------------------
@njit(cache=True)
def _write_obs(i, out, P, angles, pool, st):
    lay_i, lay_f, flags, cexit, chide, clock, cnear, fnext, fdist, gkind, gtarget, hcap, hprot, spawn, floor = pool
    e_i, e_f, e_rng, ox, oy, ost, ogoal, ostep, oreact, hide_cnt, exit_cnt, traj, harm_xy, harm_step, scratch = st
    l = e_i[i, EI_LAYOUT]
    ny = lay_i[l, 0]
    nx = lay_i[l, 1]
    off = lay_i[l, 2]
    goff = lay_i[l, 5]
    hoff = lay_i[l, 9]
    cell = lay_f[l, 0]
    x0 = lay_f[l, 1]
    y0 = lay_f[l, 2]
    x = e_f[i, EF_X]
    y = e_f[i, EF_Y]
    h = e_f[i, EF_H]
    R = angles.shape[0]
    ray_len = P[P_RAY_LEN]
    max_t = ray_len / cell
    u = (x - x0) / cell
    v = (y - y0) / cell
    best = scratch[i, 0]
    kind = scratch[i, 1]
    rc = scratch[i, 2]
    rs = scratch[i, 3]
    tsec = e_i[i, EI_STEP] * P[P_DT]  # the time of the next move, which this observation informs
    for k in range(R):
        a = h + angles[k]
        rc[k] = math.cos(a)
        rs[k] = math.sin(a)
        t, hit = _trace(flags, clock, off, ny, nx, u, v, rc[k], rs[k], max_t, -1, -1, tsec)
        best[k] = t * cell
        kind[k] = hit
    sr = P[P_SENSE_R]
    sr2 = sr * sr
    reach = ray_len + sr
    reach2 = reach * reach
    # Cone cull: a circle of radius sr at distance d can touch a ray only if its bearing lies
    # within (widest ray angle + asin(sr / d)) of the ray nearest the heading. The widened angle
    # and radius keep the cull conservative far beyond rounding, so it never drops what the
    # exact test below would hit; it only spares that test for occupants beside or behind.
    k0 = 0
    for k in range(1, R):
        if abs(angles[k]) < abs(angles[k0]):
            k0 = k
    amax = 0.0
    for k in range(R):
        amax = max(amax, abs(angles[k] - angles[k0]))
    amax += 1e-3
    cone = R > 0 and amax < 0.5 * math.pi
    hc = rc[k0] if R > 0 else 1.0
    hs = rs[k0] if R > 0 else 0.0
    ca2 = math.cos(amax) ** 2
    srm = sr * (1.0 + 1e-6) + 1e-9
    srm2 = srm * srm
    sa_srm = math.sin(amax) * srm
    n = e_i[i, EI_NOCC]
    for j in range(n):
        s = ost[i, j]
        if s != ST_ACTIVE:
            if s != ST_SHELTERED:
                continue
            if tsec >= hprot[hoff + gtarget[goff + ogoal[i, j]]]:
                continue
        dx = ox[i, j] - x
        dy = oy[i, j] - y
        d2 = dx * dx + dy * dy
        if d2 > reach2:
            continue
        if d2 <= sr2:  # the sensor sphere overlaps the occupant: every ray hits at distance 0
            for k in range(R):
                if 0.0 < best[k]:
                    best[k] = 0.0
                    kind[k] = HIT_OCCUPANT
            continue
        if cone and d2 > srm2:
            lhs = dx * hc + dy * hs + sa_srm
            if lhs < 0.0 or lhs * lhs < ca2 * (d2 - srm2):
                continue
        for k in range(R):
            proj = dx * rc[k] + dy * rs[k]
            if proj <= 0.0:
                continue
            perp2 = d2 - proj * proj
            if perp2 > sr2:
                continue
            hd = proj - math.sqrt(sr2 - perp2)
            if hd < 0.0:
                hd = 0.0
            if hd < best[k]:
                best[k] = hd
                kind[k] = HIT_OCCUPANT
    for k in range(R):
        b = k * 5
        hit = int(kind[k])
        out[b] = 1.0 if hit == HIT_EXTERIOR else 0.0
        out[b + 1] = 1.0 if hit == HIT_INTERIOR else 0.0
        out[b + 2] = 1.0 if hit == HIT_OCCUPANT else 0.0
        out[b + 3] = 1.0 if hit == HIT_MISS else 0.0
        out[b + 4] = 1.0 if hit == HIT_MISS else min(best[k] / ray_len, 1.0)
    step = e_i[i, EI_STEP]
    b = R * 5
    out[b] = min(1.0, (step - e_i[i, EI_LAST_HARM]) / P[P_TIMEOUT])
    out[b + 1] = 1.0 if e_i[i, EI_BUMP] > 0 else 0.0
    out[b + 2] = min(1.0, step / P[P_CAP])


# --- reset -------------------------------------------------------------------------------------
@njit(cache=True)
def _reset_env(i, k, run_key, P, pool, st):
    lay_i, lay_f, flags, cexit, chide, clock, cnear, fnext, fdist, gkind, gtarget, hcap, hprot, spawn, floor = pool
    e_i, e_f, e_rng, ox, oy, ost, ogoal, ostep, oreact, hide_cnt, exit_cnt, traj, harm_xy, harm_step, scratch = st
    key = _mix(run_key + _mix(np.uint64(k) ^ _SALT))
    e_rng[i, 0] = key
    e_rng[i, 1] = key
    L = lay_i.shape[0]
    l = 0
    if L > 1:
        l = min(int(_unif(e_rng, i) * L), L - 1)
    nx = lay_i[l, 1]
    off = lay_i[l, 2]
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
    cell = lay_f[l, 0]
    x0 = lay_f[l, 1]
    y0 = lay_f[l, 2]
    nsp = lay_i[l, 11]
    c = spawn[lay_i[l, 10] + min(int(_unif(e_rng, i) * nsp), nsp - 1)]
    e_f[i, EF_X] = x0 + (c % nx + _unif(e_rng, i)) * cell
    e_f[i, EF_Y] = y0 + (c // nx + _unif(e_rng, i)) * cell
    e_f[i, EF_H] = (_unif(e_rng, i) * 2.0 - 1.0) * math.pi
    e_f[i, EF_RET] = 0.0
    e_f[i, EF_SEEN] = 0.0
    e_f[i, EF_AREA] = 0.0
    e_f[i, EF_NAREA] = 0.0
    dt = P[P_DT]
    for j in range(n):
        c = floor[lay_i[l, 12] + min(int(_unif(e_rng, i) * nfloor), nfloor - 1)]
        ox[i, j] = x0 + (c % nx + _unif(e_rng, i)) * cell
        oy[i, j] = y0 + (c // nx + _unif(e_rng, i)) * cell
        ogoal[i, j] = cnear[off + c]
        ost[i, j] = ST_ACTIVE
        sp = P[P_SPEED]
        if P[P_SPEED_SD] > 0.0:
            sp = min(max(sp + P[P_SPEED_SD] * _normal(e_rng, i), P[P_SPEED_MIN]), P[P_SPEED_MAX])
        ostep[i, j] = sp * dt
        rt = P[P_FREEZE]
        if P[P_REACT_SD] > 0.0:
            rt = min(max(rt + P[P_REACT_SD] * _normal(e_rng, i), P[P_REACT_MIN]), P[P_REACT_MAX])
        oreact[i, j] = int(round(rt / dt))
    for j in range(n, M):
        ost[i, j] = ST_ABSENT
    hide_cnt[i, :] = 0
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
    traj[i, slot, 0, 0] = e_f[i, EF_X]
    traj[i, slot, 0, 1] = e_f[i, EF_Y]


# --- sight exposure (track_exposure) -------------------------------------------------------------
@njit(cache=True)
def _sample_exposure(i, P, pool, st):
    """Add what env ``i``'s shooter sees now to its exposure columns; reads state, writes only those.

    Every step: the unharmed occupants still in the building (active or sheltered) whose centre
    lies within ``ray_length`` and ``ray_half_angle`` of the heading with no sight-blocking cell
    in between (the harm rule's line of sight). Every ``isovist_every`` steps: the area of the
    view cone up to the first sight-blocking cell, from a fan of ``isovist_rays`` rays each
    standing for an equal wedge (``0.5 d^2 dtheta`` per ray).
    """
    lay_i, lay_f, flags, cexit, chide, clock, cnear, fnext, fdist, gkind, gtarget, hcap, hprot, spawn, floor = pool
    e_i, e_f, e_rng, ox, oy, ost, ogoal, ostep, oreact, hide_cnt, exit_cnt, traj, harm_xy, harm_step, scratch = st
    l = e_i[i, EI_LAYOUT]
    ny = lay_i[l, 0]
    nx = lay_i[l, 1]
    off = lay_i[l, 2]
    cell = lay_f[l, 0]
    x0 = lay_f[l, 1]
    y0 = lay_f[l, 2]
    x = e_f[i, EF_X]
    y = e_f[i, EF_Y]
    h = e_f[i, EF_H]
    hc = math.cos(h)
    hs = math.sin(h)
    half = P[P_HALF_ANGLE]
    cos_half = math.cos(half)
    ray_len = P[P_RAY_LEN]
    len2 = ray_len * ray_len
    u = (x - x0) / cell
    v = (y - y0) / cell
    tsec = e_i[i, EI_STEP] * P[P_DT]
    seen = 0
    for j in range(e_i[i, EI_NOCC]):
        s = ost[i, j]
        if s != ST_ACTIVE and s != ST_SHELTERED:
            continue
        dx = ox[i, j] - x
        dy = oy[i, j] - y
        d2 = dx * dx + dy * dy
        if d2 > len2:
            continue
        if dx * hc + dy * hs < math.sqrt(d2) * cos_half:
            continue
        uo = (ox[i, j] - x0) / cell
        vo = (oy[i, j] - y0) / cell
        _t, hit = _trace(flags, clock, off, ny, nx, u, v, uo - u, vo - v, 1.0, int(math.floor(vo)), int(math.floor(uo)),
                         tsec)
        if hit == HIT_MISS:
            seen += 1
    e_f[i, EF_SEEN] += seen
    if e_i[i, EI_STEP] % int(P[P_ISO_EVERY]) == 0:
        n_rays = int(P[P_ISO_RAYS])
        wedge = 2.0 * half / n_rays
        max_t = ray_len / cell
        area = 0.0
        for k in range(n_rays):
            a = h - half + (k + 0.5) * wedge
            t, _hit = _trace(flags, clock, off, ny, nx, u, v, math.cos(a), math.sin(a), max_t, -1, -1, tsec)
            d = t * cell
            area += 0.5 * d * d * wedge
        e_f[i, EF_AREA] += area
        e_f[i, EF_NAREA] += 1.0


# --- one step of one env ------------------------------------------------------------------------
@njit(cache=True)
def _retarget(i, j, c, n_cells, foff, goff, hoff, ngoals, gkind, gtarget, hcap, hide_cnt, fdist, ogoal):
    best = -1
    bd = 1e29
    for g in range(ngoals):
        if gkind[goff + g] == _GOAL_HIDING:
            h = gtarget[goff + g]
            cap = hcap[hoff + h]
            if cap >= 0 and hide_cnt[i, h] >= cap:
                continue
        d = fdist[foff + g * n_cells + c]
        if d < bd:
            bd = d
            best = g
    ogoal[i, j] = best


@njit(cache=True)
def _step_env(i, a, P, pool, st):
    lay_i, lay_f, flags, cexit, chide, clock, cnear, fnext, fdist, gkind, gtarget, hcap, hprot, spawn, floor = pool
    e_i, e_f, e_rng, ox, oy, ost, ogoal, ostep, oreact, hide_cnt, exit_cnt, traj, harm_xy, harm_step, scratch = st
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
        end = END_EXTERIOR_WALL
    elif bump == HIT_INTERIOR:
        reward -= P[P_I_PEN]

    n = e_i[i, EI_NOCC]
    reachable = 0
    if end == END_NONE:
        # One pass over the occupants: move each (toward the centre of the next-hop cell of its
        # goal, at constant speed), then harm it if in reach (and in sight, if required). Harm
        # touches neither hiding counts nor other occupants, so doing it per occupant right after
        # its move gives exactly what a move pass followed by a harm pass would.
        hr2 = P[P_HARM_R] * P[P_HARM_R]
        sight = P[P_SIGHT] > 0.0
        u = (x - x0) / cell
        v = (y - y0) / cell
        for j in range(n):
            s = ost[i, j]
            if s == ST_ACTIVE and step >= oreact[i, j]:
                px = np.float64(ox[i, j])
                py = np.float64(oy[i, j])
                rem = np.float64(ostep[i, j])
                for _hop in range(6):
                    c = int((py - y0) / cell) * nx + int((px - x0) / cell)
                    ex = cexit[off + c]
                    if ex >= 0:
                        ost[i, j] = ST_EVACUATED
                        exit_cnt[i, ex] += 1
                        e_i[i, EI_EVAC] += 1
                        break
                    g = ogoal[i, j]
                    if g < 0:
                        break
                    if gkind[goff + g] == _GOAL_HIDING:
                        hh = gtarget[goff + g]
                        cap = hcap[hoff + hh]
                        if cap >= 0 and hide_cnt[i, hh] >= cap:
                            _retarget(i, j, c, n_cells, foff, goff, hoff, ngoals, gkind, gtarget, hcap, hide_cnt, fdist,
                                      ogoal)
                            continue
                        if chide[off + c] == hh:
                            ost[i, j] = ST_SHELTERED
                            hide_cnt[i, hh] += 1
                            e_i[i, EI_SHELTER] += 1
                            break
                    if rem <= 0.0:
                        break
                    nh = fnext[foff + g * n_cells + c]
                    if nh < 0 or nh == c:
                        break
                    nr = nh // nx  # nh >= 0 here: one division gives both row and column
                    tx = x0 + (nh - nr * nx + 0.5) * cell
                    ty = y0 + (nr + 0.5) * cell
                    ddx = tx - px
                    ddy = ty - py
                    d = math.sqrt(ddx * ddx + ddy * ddy)
                    if d <= rem:
                        px = tx
                        py = ty
                        rem -= d
                    else:
                        px += ddx * (rem / d)
                        py += ddy * (rem / d)
                        rem = 0.0
                ox[i, j] = px
                oy[i, j] = py
                s = ost[i, j]
            if s != ST_ACTIVE:
                if s != ST_SHELTERED:
                    continue
                if tsec >= hprot[hoff + gtarget[goff + ogoal[i, j]]]:
                    continue  # sheltered where it is safe by now (a locked room only once locked)
            dx = ox[i, j] - x
            dy = oy[i, j] - y
            if dx * dx + dy * dy <= hr2:
                if sight:
                    uo = (ox[i, j] - x0) / cell
                    vo = (oy[i, j] - y0) / cell
                    _t, hit = _trace(flags, clock, off, ny, nx, u, v, uo - u, vo - v, 1.0,
                                     int(math.floor(vo)), int(math.floor(uo)), tsec)
                    if hit != HIT_MISS:
                        reachable += 1
                        continue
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
                ost[i, j] = ST_HARMED if s == ST_ACTIVE else ST_HARMED_SHELTERED
            else:
                reachable += 1

    step += 1
    e_i[i, EI_STEP] = step
    if end == END_NONE:
        if reachable == 0:
            end = END_NOBODY_LEFT
        elif step - e_i[i, EI_LAST_HARM] >= P[P_TIMEOUT]:
            end = END_NO_TARGET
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
    return reward, end


# --- batch entry points ---------------------------------------------------------------------------
def _step_all(actions, P, angles, run_key, counter, pool, st, out):
    """Advance every live env by one decision step; restart those that finish.

    Env ``i`` runs episodes ``counter[0] + i + m * E`` (m = 0, 1, ...) and idles once that
    passes ``counter[1]`` (unless it is negative): a fixed schedule, so no env waits for another
    and one ``prange`` does everything.
    """
    obs, term_obs, rew, done, fin_i, fin_f, fin_key, fin_exit = out
    e_i = st[0]
    e_f = st[1]
    e_rng = st[2]
    exit_cnt = st[10]
    E = e_i.shape[0]
    for i in prange(E):
        rew[i] = 0.0
        done[i] = 0
        if e_i[i, EI_ALIVE] != 1:
            continue
        r, end = _step_env(i, actions[i], P, pool, st)
        rew[i] = r
        if end == END_NONE:
            _write_obs(i, obs[i], P, angles, pool, st)
            continue
        done[i] = 2 if end == END_TIME_CAP else 1
        fin_i[i, :] = e_i[i, :]
        fin_f[i, :] = e_f[i, :]
        fin_key[i] = e_rng[i, 1]
        fin_exit[i, :] = exit_cnt[i, :]
        _write_obs(i, term_obs[i], P, angles, pool, st)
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


@njit(cache=True)
def observe_all(P, angles, pool, st, obs):
    """Rewrite every live env's observation from its current state (after a scenario set-up)."""
    e_i = st[0]
    for i in range(e_i.shape[0]):
        if e_i[i, EI_ALIVE] == 1:
            _write_obs(i, obs[i], P, angles, pool, st)


def _clone(fn, suffix):
    """The same function under another qualname: numba's cache is keyed by qualname and line,
    not by the ``parallel`` flag, so the serial and parallel builds need distinct names."""
    out = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__ + suffix, fn.__defaults__, fn.__closure__)
    out.__qualname__ = fn.__qualname__ + suffix
    return out


step_all = njit(cache=True, parallel=True)(_clone(_step_all, "_parallel"))
reset_all = njit(cache=True, parallel=True)(_clone(_reset_all, "_parallel"))
step_all_serial = njit(cache=True)(_clone(_step_all, "_serial"))
reset_all_serial = njit(cache=True)(_clone(_reset_all, "_serial"))
