"""One decision step of one env: the shooter's move, the occupant pass, the end checks, the observation.

:func:`_step_env` is what every batch build (:mod:`asi_design.sim.kernel`) runs per env. Its
parts read as separate functions, inlined into it (``inline="always"``) but for the occupant
pass, which is compiled on its own and called (one call per env and step; one function of both
takes numba much longer to type); its floating-point operations run in the order they did:

1. exposure sampling (``track_exposure``; reads state only), then :func:`_move_shooter`: turn,
   then move unless the cell ahead (or a corner the move cuts) blocks; a wall hit costs reward
   and, with ``exterior_wall_ends``, ends the episode at once;
2. :func:`~asi_design.sim._occupants._occupant_pass`: cues, walks, harm, and the rays of the
   next observation;
3. :func:`_end_reason`, the shooter's path, the return, and the end state of an episode that
   ended (:func:`_close`); then the float32 observation.
"""

from __future__ import annotations

import math

from numba import njit

from asi_design.sim._occupants import _occupant_pass
from asi_design.sim._sensor import _emit, _sample_exposure, _shooter_blocked, _write_obs
from asi_design.sim._state import (
    EF_H,
    EF_RET,
    EF_X,
    EF_Y,
    EI_BUMP,
    EI_END,
    EI_HARMED,
    EI_LAST_HARM,
    EI_LAYOUT,
    EI_NOCC,
    EI_SAFE,
    EI_SLOT,
    EI_STEP,
    END_EXTERIOR_WALL,
    END_NO_TARGET,
    END_NOBODY_LEFT,
    END_NONE,
    END_RESPONSE,
    END_TIME_CAP,
    HIT_EXTERIOR,
    HIT_INTERIOR,
    P_CAP,
    P_DT,
    P_E_INC,
    P_E_PEN,
    P_EXPOSURE,
    P_EXT_ENDS,
    P_I_PEN,
    P_RESPONSE,
    P_SH_STEP,
    P_SHOOTER,
    P_STAIR_SLOW,
    P_TIME_PEN,
    P_TIMEOUT,
    P_TIMEOUT_ENDS,
    P_TRAJ_EVERY,
    P_TURN,
    SC_BEST,
    SC_KIND,
    ST_SHELTERED,
)
from asi_design.sim.pool import F_STAIR, _dims

__all__: list[str] = []


@njit(cache=True, _nrt=False, inline="always")
def _move_shooter(i, a, tsec, P, pool, st, g):
    """Turn env ``i``'s shooter by action ``a``, then step it forward if ``a`` moves; returns the bump.

    The move is refused (the shooter stays) when the cell it would enter blocks it or, moving
    diagonally, either cell of the corner it cuts does; the bump is ``HIT_EXTERIOR`` or
    ``HIT_INTERIOR`` then, else 0. Without a shooter (``shooter_present`` false) nobody acts:
    the pose stays where the spawn put it.
    """
    e_f = st.e_f
    x = e_f[i, EF_X]
    y = e_f[i, EF_Y]
    h = e_f[i, EF_H]
    if not P[P_SHOOTER] > 0.0:
        a = -1
    # the actions (config.ACTION_NAMES): 0 forward, 1 forward + left, 2 forward + right, 3 left, 4 right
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
        c0 = int(math.floor((x - g.x0) / g.cell))
        r0 = int(math.floor((y - g.y0) / g.cell))
        step = P[P_SH_STEP]
        if pool.cell_flags[g.cell_off + r0 * g.nx + c0] & F_STAIR:
            step /= P[P_STAIR_SLOW]  # on a flight the shooter climbs at stair speed, as occupants do
        xn = x + step * math.cos(h)
        yn = y + step * math.sin(h)
        c1 = int(math.floor((xn - g.x0) / g.cell))
        r1 = int(math.floor((yn - g.y0) / g.cell))
        if c1 != c0 or r1 != r0:
            flags, clock, off, ny, nx = pool.cell_flags, pool.cell_lock, g.cell_off, g.ny, g.nx
            bump = _shooter_blocked(flags, clock, off, ny, nx, r1, c1, tsec)
            if bump == 0 and c1 != c0 and r1 != r0:
                bump = _shooter_blocked(flags, clock, off, ny, nx, r0, c1, tsec)
                if bump == 0:
                    bump = _shooter_blocked(flags, clock, off, ny, nx, r1, c0, tsec)
            if bump == 0:
                to = pool.cell_link[off + r1 * nx + c1]
                if to >= 0 and pool.cell_link[off + r0 * nx + c0] < 0:
                    # stepping onto a stair's entry row takes the shooter through the link, to the
                    # centre of the paired cell (on the flight, or on the storey at its other end)
                    xn = g.x0 + (to % nx + 0.5) * g.cell
                    yn = g.y0 + (to // nx + 0.5) * g.cell
        if bump == 0:
            e_f[i, EF_X] = xn
            e_f[i, EF_Y] = yn
    st.e_i[i, EI_BUMP] = bump
    return bump


@njit(cache=True, _nrt=False, inline="always")
def _end_reason(step, reachable, last_harm, P):
    """Why the episode ends after step ``step`` (``END_NONE``: it goes on), in order of precedence."""
    if reachable == 0:
        return END_NOBODY_LEFT
    if P[P_TIMEOUT_ENDS] > 0.0 and step - last_harm >= P[P_TIMEOUT]:
        return END_NO_TARGET
    if 0.0 <= P[P_RESPONSE] <= step:
        return END_RESPONSE
    if step >= P[P_CAP]:
        return END_TIME_CAP
    return END_NONE


@njit(cache=True, _nrt=False, inline="always")
def _close(i, end, st):
    """An ended episode's end state: its reason and the occupants sheltered at the end (for the record)."""
    e_i, ost = st.e_i, st.ost
    safe = 0
    for j in range(e_i[i, EI_NOCC]):
        if ost[i, j] == ST_SHELTERED:
            safe += 1
    e_i[i, EI_SAFE] = safe
    e_i[i, EI_END] = end


@njit(cache=True, _nrt=False)
def _step_env(i, a, P, angles, pool, st, obs_out, term_out):
    """Advance env ``i`` one decision with action ``a``; returns ``(reward, end reason)``.

    The next observation goes to ``obs_out``, or to ``term_out`` when the episode ended (the
    caller then restarts the env and observes afresh). An episode that ended at an exterior
    wall skips the occupant pass: its observation is computed from the state instead.
    """
    e_i, e_f = st.e_i, st.e_f
    g = _dims(pool, e_i[i, EI_LAYOUT])
    step = e_i[i, EI_STEP]
    tsec = step * P[P_DT]
    slot = e_i[i, EI_SLOT]
    reward = -P[P_TIME_PEN]
    end = END_NONE
    if P[P_EXPOSURE] > 0.0:
        _sample_exposure(i, P, pool, st)
    bump = _move_shooter(i, a, tsec, P, pool, st, g)
    count = e_i[i, EI_HARMED]
    if bump == HIT_EXTERIOR:
        reward -= P[P_E_PEN] + P[P_E_INC] * count
        if P[P_EXT_ENDS] > 0.0:
            end = END_EXTERIOR_WALL
    elif bump == HIT_INTERIOR:
        reward -= P[P_I_PEN]
    reachable = 0
    fused = end == END_NONE
    if fused:
        reward, reachable = _occupant_pass(i, reward, step, tsec, P, angles, pool, st, g)
    step += 1
    e_i[i, EI_STEP] = step
    if end == END_NONE:
        end = _end_reason(step, reachable, e_i[i, EI_LAST_HARM], P)
    every = int(P[P_TRAJ_EVERY])
    if step % every == 0:
        st.traj[i, slot, step // every, 0] = e_f[i, EF_X]
        st.traj[i, slot, step // every, 1] = e_f[i, EF_Y]
    e_f[i, EF_RET] += reward
    if end != END_NONE:
        _close(i, end, st)
    out = obs_out if end == END_NONE else term_out
    if fused:
        _emit(out, P, angles.shape[0], st.scratch[i, SC_BEST], st.scratch[i, SC_KIND], step, e_i[i, EI_LAST_HARM], bump)
    else:
        _write_obs(i, out, P, angles, pool, st)
    return reward, end
