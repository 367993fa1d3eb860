"""An episode's draws: where the shooter and every occupant start, how fast they walk and react.

Two schemes, chosen by ``SimConfig.common_draws``. :func:`_reset_sequential` is the study's: one
sequential stream per episode picks the spawn, then per occupant a cell of the floor-cell list,
an offset in it, a speed and a reaction time, so one floor cell more or less in a variant
reshuffles everyone after it. :func:`_reset_common` gives common random numbers: the spawn and
each occupant slot ``j`` draw from their own sub-stream of the episode key, attributes first,
then candidate points of a fixed box kept where they land on an allowed cell, so two plans that
differ in walls, elements or blocked exits share every start their floors allow.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from asi_design.sim._state import (
    EF_H,
    EF_X,
    EF_Y,
    P_DT,
    P_FREEZE,
    P_REACT_MAX,
    P_REACT_MIN,
    P_REACT_SD,
    P_SPEED,
    P_SPEED_MAX,
    P_SPEED_MIN,
    P_SPEED_SD,
    RNG_STREAM,
    ST_ACTIVE,
    TAG_SLOT,
    TAG_SPAWN,
    _normal,
    _substream,
    _unif,
)
from asi_design.sim.pool import (
    F_FLOOR,
    F_SPAWN,
    LI_FLOOR_OFF,
    LI_LEVEL_OFF,
    LI_NFLOOR,
    LI_NLEVELS,
    LI_NSPAWN,
    LI_SP_C0,
    LI_SP_C1,
    LI_SP_R0,
    LI_SP_R1,
    LI_SPAWN_OFF,
    LV_C0,
    LV_C1,
    LV_FLOOR_HI,
    LV_FLOOR_LO,
    LV_OCC_END,
    LV_R0,
    LV_R1,
    _dims,
)

__all__: list[str] = []

_TRIES = 1000  # candidate points per start before falling back to the cell list (a floor of < 1 % of the grid)


@njit(cache=True, _nrt=False)
def _occupant_attributes(i, j, P, st):
    """Speed and reaction time of slot ``j``, drawn from the env's current stream."""
    e_rng, ostep, oreact = st.e_rng, st.ostep, st.oreact
    dt = P[P_DT]
    sp = P[P_SPEED]
    if P[P_SPEED_SD] > 0.0:
        sp = min(max(sp + P[P_SPEED_SD] * _normal(e_rng, i), P[P_SPEED_MIN]), P[P_SPEED_MAX])
    ostep[i, j] = sp * dt
    rt = P[P_FREEZE]
    if P[P_REACT_SD] > 0.0:
        rt = min(max(rt + P[P_REACT_SD] * _normal(e_rng, i), P[P_REACT_MIN]), P[P_REACT_MAX])
    oreact[i, j] = int(round(rt / dt))


@njit(cache=True, _nrt=False)
def _level_of(l, j, n, pool):
    """The ``pool.level_i`` row of the storey slot ``j`` of ``n`` starts on (a building's storeys
    get the plan's shares of occupants, the lowest storey the first slots)."""
    lay_i, lev = pool.lay_i, pool.level_i
    nl = lay_i[l, LI_NLEVELS]
    off = lay_i[l, LI_LEVEL_OFF]
    total = lev[off + nl - 1, LV_OCC_END]
    target = (j * total) // n if n > 0 else 0
    for k in range(nl):
        if target < lev[off + k, LV_OCC_END] and lev[off + k, LV_FLOOR_HI] > lev[off + k, LV_FLOOR_LO]:
            return off + k
    for k in range(nl - 1, -1, -1):  # storeys of no occupants of their own: the highest with floor
        if lev[off + k, LV_FLOOR_HI] > lev[off + k, LV_FLOOR_LO]:
            return off + k
    return off


@njit(cache=True, _nrt=False)
def _reset_sequential(i, l, n, P, pool, st):
    """The study's draws: spawn, then per occupant a floor cell, offsets, speed, reaction, all in
    one sequential stream (so the floor-cell list decides who stands where)."""
    lay_i, cnear, spawn, floor = pool.lay_i, pool.cell_nearest, pool.spawn_cells, pool.floor_cells
    e_f, e_rng, ox, oy, ost, ogoal = st.e_f, st.e_rng, st.ox, st.oy, st.ost, st.ogoal
    g = _dims(pool, l)
    nx, off, cell, x0, y0 = g.nx, g.cell_off, g.cell, g.x0, g.y0
    nfloor = lay_i[l, LI_NFLOOR]
    nsp = lay_i[l, LI_NSPAWN]
    c = spawn[lay_i[l, LI_SPAWN_OFF] + min(int(_unif(e_rng, i) * nsp), nsp - 1)]
    e_f[i, EF_X] = x0 + (c % nx + _unif(e_rng, i)) * cell
    e_f[i, EF_Y] = y0 + (c // nx + _unif(e_rng, i)) * cell
    e_f[i, EF_H] = (_unif(e_rng, i) * 2.0 - 1.0) * math.pi
    nlev = lay_i[l, LI_NLEVELS]
    for j in range(n):
        if nlev > 0:  # a building: the slot's storey, then a cell of its floor
            r = _level_of(l, j, n, pool)
            lo = pool.level_i[r, LV_FLOOR_LO]
            k = pool.level_i[r, LV_FLOOR_HI] - lo
            c = floor[lay_i[l, LI_FLOOR_OFF] + lo + min(int(_unif(e_rng, i) * k), k - 1)]
        else:
            c = floor[lay_i[l, LI_FLOOR_OFF] + min(int(_unif(e_rng, i) * nfloor), nfloor - 1)]
        ox[i, j] = x0 + (c % nx + _unif(e_rng, i)) * cell
        oy[i, j] = y0 + (c // nx + _unif(e_rng, i)) * cell
        ogoal[i, j] = cnear[off + c]
        ost[i, j] = ST_ACTIVE
        _occupant_attributes(i, j, P, st)


@njit(cache=True, _nrt=False)
def _reset_common(i, l, n, key, P, pool, st):
    """Common random numbers: the spawn and each occupant slot from their own sub-stream.

    A start is a uniform point of a fixed box (the spawn area's box; the whole grid for
    occupants), redrawn until it lies on an allowed cell (``F_SPAWN``; ``F_FLOOR``). The box and
    the sub-stream do not depend on the plan's walls or elements, so slot ``j`` starts at the
    same point in two designs wherever that point is floor in both, with the same speed and
    reaction time (drawn first, so a redraw cannot shift them).
    """
    lay_i, flags, cnear = pool.lay_i, pool.cell_flags, pool.cell_nearest
    spawn, floor = pool.spawn_cells, pool.floor_cells
    e_f, e_rng, ox, oy, ost, ogoal = st.e_f, st.e_rng, st.ox, st.oy, st.ost, st.ogoal
    g = _dims(pool, l)
    ny, nx, off, cell, x0, y0, inv_cell = g.ny, g.nx, g.cell_off, g.cell, g.x0, g.y0, g.inv_cell
    nfloor = lay_i[l, LI_NFLOOR]
    # the shooter: a point of the spawn area's box on a free spawn cell
    e_rng[i, RNG_STREAM] = _substream(key, TAG_SPAWN)
    r0 = lay_i[l, LI_SP_R0]
    c0 = lay_i[l, LI_SP_C0]
    h = lay_i[l, LI_SP_R1] - r0 + 1
    w = lay_i[l, LI_SP_C1] - c0 + 1
    px = x0
    py = y0
    found = False
    for _t in range(_TRIES):
        px = x0 + (c0 + _unif(e_rng, i) * w) * cell
        py = y0 + (r0 + _unif(e_rng, i) * h) * cell
        col = int(math.floor((px - x0) / cell))
        row = int(math.floor((py - y0) / cell))
        if 0 <= row < ny and 0 <= col < nx and flags[off + row * nx + col] & F_SPAWN:
            found = True
            break
    if not found:
        nsp = lay_i[l, LI_NSPAWN]
        c = spawn[lay_i[l, LI_SPAWN_OFF] + min(int(_unif(e_rng, i) * nsp), nsp - 1)]
        px = x0 + (c % nx + 0.5) * cell
        py = y0 + (c // nx + 0.5) * cell
    e_f[i, EF_X] = px
    e_f[i, EF_Y] = py
    e_f[i, EF_H] = (_unif(e_rng, i) * 2.0 - 1.0) * math.pi
    # the occupants: slot j from sub-stream TAG_SLOT + j, attributes first, then its start
    nlev = lay_i[l, LI_NLEVELS]
    lev = pool.level_i
    for j in range(n):
        e_rng[i, RNG_STREAM] = _substream(key, TAG_SLOT + j)
        _occupant_attributes(i, j, P, st)
        c = -1
        qx = np.float32(0.0)
        qy = np.float32(0.0)
        # the box: the whole grid, or on a building the slot's storey's cells
        bx0 = 0.0
        by0 = 0.0
        bw = np.float64(nx)
        bh = np.float64(ny)
        r = -1
        if nlev > 0:
            r = _level_of(l, j, n, pool)
            bx0 = np.float64(lev[r, LV_C0])
            by0 = np.float64(lev[r, LV_R0])
            bw = np.float64(lev[r, LV_C1] - lev[r, LV_C0] + 1)
            bh = np.float64(lev[r, LV_R1] - lev[r, LV_R0] + 1)
        for _t in range(_TRIES):
            if nlev > 0:
                qx = np.float32(x0 + (bx0 + _unif(e_rng, i) * bw) * cell)
                qy = np.float32(y0 + (by0 + _unif(e_rng, i) * bh) * cell)
            else:
                qx = np.float32(x0 + _unif(e_rng, i) * nx * cell)
                qy = np.float32(y0 + _unif(e_rng, i) * ny * cell)
            # the cell exactly as the step will locate the stored (float32) position
            if inv_cell > 0.0:
                row = int((np.float64(qy) - y0) * inv_cell)
                col = int((np.float64(qx) - x0) * inv_cell)
            else:
                row = int((np.float64(qy) - y0) / cell)
                col = int((np.float64(qx) - x0) / cell)
            if 0 <= row < ny and 0 <= col < nx and flags[off + row * nx + col] & F_FLOOR:
                c = row * nx + col
                break
        if c < 0 and r >= 0:
            lo = lev[r, LV_FLOOR_LO]
            k = lev[r, LV_FLOOR_HI] - lo
            c = floor[lay_i[l, LI_FLOOR_OFF] + lo + min(int(_unif(e_rng, i) * k), k - 1)]
            qx = np.float32(x0 + (c % nx + 0.5) * cell)
            qy = np.float32(y0 + (c // nx + 0.5) * cell)
        elif c < 0:
            c = floor[lay_i[l, LI_FLOOR_OFF] + min(int(_unif(e_rng, i) * nfloor), nfloor - 1)]
            qx = np.float32(x0 + (c % nx + 0.5) * cell)
            qy = np.float32(y0 + (c // nx + 0.5) * cell)
        ox[i, j] = qx
        oy[i, j] = qy
        ogoal[i, j] = cnear[off + c]
        ost[i, j] = ST_ACTIVE
