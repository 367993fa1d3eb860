"""The shooter's sensor in compiled form: grid ray traversal, the 7-ray observation, exposure.

The observation is built in two halves so that the step can fuse the second into its occupant
pass: :func:`_cast` traces the rays to the first sight-blocking cell, then :func:`_see` folds
each occupant in (nearest hit per ray), and :func:`_emit` writes the float32 vector.
:func:`_write_obs` does all three for a state the step did not just produce (a reset, an
episode that ended at a wall, a scenario set-up).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from numba import njit

from asi_design.sim._state import (
    _BIG,
    EF_AREA,
    EF_H,
    EF_NAREA,
    EF_SEEN,
    EF_X,
    EF_Y,
    EI_BUMP,
    EI_LAST_HARM,
    EI_LAYOUT,
    EI_NLIVE,
    EI_NOCC,
    EI_STEP,
    HIT_EXTERIOR,
    HIT_INTERIOR,
    HIT_MISS,
    HIT_OCCUPANT,
    P_CAP,
    P_CONE,
    P_CONE_CA2,
    P_CONE_K,
    P_CONE_SA_SRM,
    P_CONE_SRM2,
    P_DT,
    P_HALF_ANGLE,
    P_ISO_EVERY,
    P_ISO_RAYS,
    P_RAY_LEN,
    P_SENSE_R,
    P_TIMEOUT,
    SC_BEST,
    SC_COS,
    SC_KIND,
    SC_SIN,
    ST_ACTIVE,
    ST_SHELTERED,
)
from asi_design.sim.pool import (
    F_EXTERIOR,
    F_LOCK,
    F_SHOOTER,
    F_SIGHT,
    LI_LEVEL_OFF,
    LI_NLEVELS,
    LV_C0,
    LV_C1,
    LV_DX_MM,
    LV_R0,
    LV_R1,
    _dims,
)

__all__ = ["Cull"]

_F_SIGHT_OR_LOCK = F_SIGHT | F_LOCK


class Cull(NamedTuple):
    """The bounds :func:`_see` rejects occupants by, fixed per step once the rays are cast (:func:`_cull`).

    Attributes:
        reach2: squared distance beyond which an occupant can change no ray.
        sr2: squared sensing radius (occupant plus ray radius).
        cone: whether the view-cone test applies (the fan spans less than a half turn).
        hc, hs: cos and sin of the ray nearest the heading.
        ca2, srm2, sa_srm: the cone test's constants (``P_CONE_CA2``, ``P_CONE_SRM2``, ``P_CONE_SA_SRM``).
    """

    reach2: float
    sr2: float
    cone: bool
    hc: float
    hs: float
    ca2: float
    srm2: float
    sa_srm: float


# --- grid traversal ----------------------------------------------------------------------------
@njit(cache=True, _nrt=False)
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
        # Selects, not branches: which boundary comes first is a coin flip on diagonal rays.
        col = tmc < tmr
        t = tmc if col else tmr
        c = c + sc if col else c
        r = r if col else r + sr
        tmc = tmc + tdc if col else tmc
        tmr = tmr if col else tmr + tdr
        if t >= max_t:
            return max_t, HIT_MISS
        if r == end_r and c == end_c:
            return t, HIT_MISS
        if r < 0 or r >= ny or c < 0 or c >= nx:
            return t, HIT_EXTERIOR
        f = flags[off + r * nx + c]
        if f & _F_SIGHT_OR_LOCK:  # noqa: SIM102 - one test per cell on the common path
            if f & F_SIGHT or lock[off + r * nx + c] <= tsec:
                if f & F_EXTERIOR:
                    return t, HIT_EXTERIOR
                return t, HIT_INTERIOR


@njit(cache=True, _nrt=False, inline="always")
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
@njit(cache=True, _nrt=False)
def _cast(i, P, angles, pool, st, tsec):
    """Trace env ``i``'s rays from the shooter's pose; fills its scratch rows best/kind/cos/sin."""
    flags, clock = pool.cell_flags, pool.cell_lock
    e_f = st.e_f
    scratch = st.scratch
    g = _dims(pool, st.e_i[i, EI_LAYOUT])
    cell = g.cell
    u = (e_f[i, EF_X] - g.x0) / cell
    v = (e_f[i, EF_Y] - g.y0) / cell
    h = e_f[i, EF_H]
    max_t = P[P_RAY_LEN] / cell
    best = scratch[i, SC_BEST]
    kind = scratch[i, SC_KIND]
    rc = scratch[i, SC_COS]
    rs = scratch[i, SC_SIN]
    for k in range(angles.shape[0]):
        a = h + angles[k]
        rc[k] = math.cos(a)
        rs[k] = math.sin(a)
        t, hit = _trace(flags, clock, g.cell_off, g.ny, g.nx, u, v, rc[k], rs[k], max_t, -1, -1, tsec)
        best[k] = t * cell
        kind[k] = hit


@njit(cache=True, _nrt=False)
def _cull(P, angles, best, rc, rs):
    """What :func:`_see` needs to reject most occupants in a few flops, after :func:`_cast`.

    An occupant at distance d can be hit no nearer than d - sr along any ray, so one farther
    than the longest wall hit plus sr changes nothing. And a circle of radius sr at distance d
    can touch a ray only if its bearing lies within (widest ray angle + asin(sr / d)) of the ray
    nearest the heading (constants of the fan, from ``params_from_config``). Both tests carry
    slack far beyond rounding, so they never drop what the exact test would hit; they only spare
    that test for occupants beyond walls, beside or behind.
    """
    R = angles.shape[0]
    sr = P[P_SENSE_R]
    far = 0.0
    for k in range(R):
        far = max(far, best[k])
    reach = (far + sr) * (1.0 + 1e-9) + 1e-9
    k0 = int(P[P_CONE_K])
    return Cull(
        reach * reach, sr * sr, P[P_CONE] > 0.0, rc[k0], rs[k0], P[P_CONE_CA2], P[P_CONE_SRM2], P[P_CONE_SA_SRM]
    )


@njit(cache=True, _nrt=False, inline="always")
def _see(dx, dy, d2, R, best, kind, rc, rs, cull):
    """Fold one occupant at offset (dx, dy), d2 = dx^2 + dy^2, into the nearest hit per ray.

    ``cull`` (:func:`_cull`) rejects most occupants in a few flops before the per-ray test.
    """
    reach2 = cull.reach2
    sr2 = cull.sr2
    if d2 > reach2:
        return
    if d2 <= sr2:  # the sensor sphere overlaps the occupant: every ray hits at distance 0
        for k in range(R):
            if best[k] > 0.0:
                best[k] = 0.0
                kind[k] = HIT_OCCUPANT
        return
    if cull.cone and d2 > cull.srm2:
        lhs = dx * cull.hc + dy * cull.hs + cull.sa_srm
        if lhs < 0.0 or lhs * lhs < cull.ca2 * (d2 - cull.srm2):
            return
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


@njit(cache=True, _nrt=False)
def _emit(out, P, R, best, kind, step, last_harm, bump):
    """The float32 observation: per ray a one-hot hit kind, a miss flag and distance / length,
    then time since the last target / timeout, bumped last step, elapsed / time cap."""
    ray_len = P[P_RAY_LEN]
    for k in range(R):
        b = k * 5
        hit = int(kind[k])
        out[b] = 1.0 if hit == HIT_EXTERIOR else 0.0
        out[b + 1] = 1.0 if hit == HIT_INTERIOR else 0.0
        out[b + 2] = 1.0 if hit == HIT_OCCUPANT else 0.0
        out[b + 3] = 1.0 if hit == HIT_MISS else 0.0
        out[b + 4] = 1.0 if hit == HIT_MISS else min(best[k] / ray_len, 1.0)
    b = R * 5
    out[b] = min(1.0, (step - last_harm) / P[P_TIMEOUT])
    out[b + 1] = 1.0 if bump > 0 else 0.0
    out[b + 2] = min(1.0, step / P[P_CAP])


@njit(cache=True, _nrt=False)
def _write_obs(i, out, P, angles, pool, st):
    """Env ``i``'s observation of its current state, occupants from its live list."""
    gtarget, hprot = pool.goal_target, pool.hide_prot
    e_i, e_f, ox, oy, ost, ogoal = st.e_i, st.e_f, st.ox, st.oy, st.ost, st.ogoal
    scratch, olive = st.scratch, st.olive
    g = _dims(pool, e_i[i, EI_LAYOUT])
    goff = g.goal_off
    hoff = g.hide_off
    step = e_i[i, EI_STEP]
    tsec = step * P[P_DT]  # the time of the next move, which this observation informs
    _cast(i, P, angles, pool, st, tsec)
    best = scratch[i, SC_BEST]
    kind = scratch[i, SC_KIND]
    rc = scratch[i, SC_COS]
    rs = scratch[i, SC_SIN]
    R = angles.shape[0]
    cull = _cull(P, angles, best, rc, rs)
    x = e_f[i, EF_X]
    y = e_f[i, EF_Y]
    well, la = _shooter_well(x, y, e_i[i, EI_LAYOUT], pool)
    for q in range(e_i[i, EI_NLIVE]):
        j = olive[i, q]
        s = ost[i, j]
        if s != ST_ACTIVE:
            if s != ST_SHELTERED:
                continue
            if tsec >= hprot[hoff + gtarget[goff + ogoal[i, j]]]:
                continue
        dx = ox[i, j] - x
        dy = oy[i, j] - y
        dx, d2 = _seen_across(dx, dy, dx * dx + dy * dy, ox[i, j], oy[i, j], well, la, e_i[i, EI_LAYOUT], pool)
        _see(dx, dy, d2, R, best, kind, rc, rs, cull)
    _emit(out, P, R, best, kind, step, e_i[i, EI_LAST_HARM], e_i[i, EI_BUMP])


@njit(cache=True, _nrt=False)
def _level_at(x, y, l, pool):
    """The ``pool.level_i`` row of the storey holding the sheet point ``(x, y)``; -1 on a flight."""
    lay_i, lev = pool.lay_i, pool.level_i
    g = _dims(pool, l)
    col = int(math.floor((x - g.x0) / g.cell))
    row = int(math.floor((y - g.y0) / g.cell))
    off = lay_i[l, LI_LEVEL_OFF]
    for k in range(off, off + lay_i[l, LI_NLEVELS]):
        if lev[k, LV_C0] <= col <= lev[k, LV_C1] and lev[k, LV_R0] <= row <= lev[k, LV_R1]:
            return k
    return -1


@njit(cache=True, _nrt=False)
def _well_level(px, py, well, la, l, pool):
    """The ``pool.level_i`` row of the storey next to storey ``la`` on which ``(px, py)`` stands in open
    stairwell ``well`` (a building's stair index), else -1: the one place sight crosses a slab."""
    g = _dims(pool, l)
    col = int(math.floor((px - g.x0) / g.cell))
    row = int(math.floor((py - g.y0) / g.cell))
    if not (0 <= row < g.ny and 0 <= col < g.nx) or pool.cell_well[g.cell_off + row * g.nx + col] != well:
        return -1
    lb = _level_at(px, py, l, pool)
    return lb if lb >= 0 and abs(lb - la) == 1 else -1


@njit(cache=True, _nrt=False)
def _shooter_well(x, y, l, pool):
    """``(well, storey row)`` of the open stairwell the shooter at ``(x, y)`` stands in, else ``(-1, -1)``."""
    if pool.lay_i[l, LI_NLEVELS] == 0:
        return -1, -1
    g = _dims(pool, l)
    col = int(math.floor((x - g.x0) / g.cell))
    row = int(math.floor((y - g.y0) / g.cell))
    if not (0 <= row < g.ny and 0 <= col < g.nx):
        return -1, -1
    well = pool.cell_well[g.cell_off + row * g.nx + col]
    if well < 0:
        return -1, -1
    la = _level_at(x, y, l, pool)
    return (well, la) if la >= 0 else (-1, -1)


@njit(cache=True, _nrt=False, inline="always")
def _well_shift(ox, oy, well, la, l, pool):
    """``(shift, there)``: whether an occupant at sheet ``(ox, oy)`` stands in the shooter's open
    stairwell on a storey next to it, and how far along x its position moves onto the shooter's
    storey there (the two storeys' sheet offsets apart)."""
    if well < 0:
        return 0.0, False
    lb = _well_level(ox, oy, well, la, l, pool)
    if lb < 0:
        return 0.0, False
    lev = pool.level_i
    return (lev[lb, LV_DX_MM] - lev[la, LV_DX_MM]) / 1000.0, True


@njit(cache=True, _nrt=False, inline="always")
def _seen_across(dx, dy, d2, ox, oy, well, la, l, pool):
    """The occupant's ``(dx, d2)`` from the shooter as the rays see it: unchanged, or, up or down the
    shooter's open stairwell, where it stands in plan on the shooter's storey."""
    shift, there = _well_shift(ox, oy, well, la, l, pool)
    if there:
        dx -= shift
        d2 = dx * dx + dy * dy
    return dx, d2


# --- sight exposure (track_exposure) -------------------------------------------------------------
@njit(cache=True, _nrt=False)
def _sample_exposure(i, P, pool, st):
    """Add what env ``i``'s shooter sees now to its exposure columns; reads state, writes only those.

    Every step: the unharmed occupants still in the building (active or sheltered) whose centre
    lies within ``ray_length`` and ``ray_half_angle`` of the heading with no sight-blocking cell
    in between (the harm rule's line of sight). Every ``isovist_every`` steps: the area of the
    view cone up to the first sight-blocking cell, from a fan of ``isovist_rays`` rays each
    standing for an equal wedge (``0.5 d^2 dtheta`` per ray).
    """
    flags, clock = pool.cell_flags, pool.cell_lock
    e_i, e_f, ox, oy, ost = st.e_i, st.e_f, st.ox, st.oy, st.ost
    g = _dims(pool, e_i[i, EI_LAYOUT])
    ny = g.ny
    nx = g.nx
    off = g.cell_off
    cell = g.cell
    x0 = g.x0
    y0 = g.y0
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
        _t, hit = _trace(
            flags, clock, off, ny, nx, u, v, uo - u, vo - v, 1.0, int(math.floor(vo)), int(math.floor(uo)), tsec
        )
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
