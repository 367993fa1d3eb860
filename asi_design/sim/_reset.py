"""An episode's start: its key, layout and occupant count, the draws, and the occupant model's first state.

:func:`_reset_env` restarts env ``i`` on episode ``k`` inside the batch call that ended the
last one (no allocation: NRT is off). The episode's key is a pure function of (run key, ``k``),
so the layout, the occupant count and every start it draws do not depend on how many envs run
beside it; the starts themselves are :mod:`asi_design.sim._draws`'.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from asi_design.sim._behaviour import _premove_multiplier
from asi_design.sim._crowd import _count_all
from asi_design.sim._draws import _reset_common, _reset_sequential
from asi_design.sim._state import (
    _SALT,
    CUE_NONE,
    EF_AREA,
    EF_NAREA,
    EF_RET,
    EF_SEEN,
    EF_SHOT_X,
    EF_SHOT_Y,
    EF_X,
    EF_Y,
    EI_ALARM,
    EI_ALIVE,
    EI_BUMP,
    EI_END,
    EI_EPISODE,
    EI_EVAC,
    EI_EVENT,
    EI_FIRST_HARM,
    EI_HARMED,
    EI_LAST_HARM,
    EI_LAYOUT,
    EI_NLIVE,
    EI_NOCC,
    EI_PHASE,
    EI_SAFE,
    EI_SHELTER,
    EI_SHOT,
    EI_SLOT,
    EI_STALE,
    EI_STEP,
    END_NONE,
    OF_PRE,
    OF_THX,
    OF_THY,
    OI_BIN,
    OI_CUE,
    OI_DECIDED,
    OI_GATE,
    OI_THREAT,
    P_AWARE,
    P_COMMON,
    P_CROWD,
    P_OCC_FIXED,
    P_OCC_HI,
    P_OCC_LO,
    P_PRE_SIGMA,
    P_RUNHIDE,
    P_SHOOTER,
    REACT_NEVER,
    RNG_KEY,
    RNG_STREAM,
    ST_ABSENT,
    _mix,
    _unif,
)
from asi_design.sim.pool import LI_NFLOOR, LI_NGATES, LI_NOCC

__all__: list[str] = []


@njit(cache=True, _nrt=False, inline="always")
def _occupant_count(i, l, P, pool, st):
    """Episode occupants: drawn from ``occupants_range``, else ``occupants``, else the plan's count.

    At most the state's slots, and none on a layout without floor to stand on.
    """
    if P[P_OCC_LO] >= 0:
        lo = int(P[P_OCC_LO])
        hi = int(P[P_OCC_HI])
        n = lo + min(int(_unif(st.e_rng, i) * (hi - lo + 1)), hi - lo)
    elif P[P_OCC_FIXED] >= 0:
        n = int(P[P_OCC_FIXED])
    else:
        n = pool.lay_i[l, LI_NOCC]
    n = min(n, st.ox.shape[1])
    if pool.lay_i[l, LI_NFLOOR] == 0:
        n = 0
    return n


@njit(cache=True, _nrt=False)
def _reset_env(i, k, run_key, P, pool, st):
    """Start episode ``k`` on env ``i``: key, layout, occupants and their draws, counters at zero.

    The episode writes to the other of the env's two record slots (``EI_SLOT``), so the one
    that just ended stays readable until the simulator has copied its record.
    """
    e_i, e_f, e_rng, ost, olive = st.e_i, st.e_f, st.e_rng, st.ost, st.olive
    key = _mix(run_key + _mix(np.uint64(k) ^ _SALT))
    e_rng[i, RNG_STREAM] = key
    e_rng[i, RNG_KEY] = key
    L = pool.lay_i.shape[0]
    l = 0
    if L > 1:
        l = min(int(_unif(e_rng, i) * L), L - 1)
    n = _occupant_count(i, l, P, pool, st)
    e_f[i, EF_RET] = 0.0
    e_f[i, EF_SEEN] = 0.0
    e_f[i, EF_AREA] = 0.0
    e_f[i, EF_NAREA] = 0.0
    if P[P_COMMON] > 0.0:
        _reset_common(i, l, n, key, P, pool, st)
    else:
        _reset_sequential(i, l, n, P, pool, st)
    for j in range(n, st.ox.shape[1]):
        ost[i, j] = ST_ABSENT
    for j in range(n):
        olive[i, j] = j
    _reset_occupant_model(i, l, n, key, P, pool, st)
    st.hide_cnt[i, :] = 0
    st.hide_harm[i, :] = 0
    st.exit_cnt[i, :] = 0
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
    st.traj[i, slot, 0, 0] = e_f[i, EF_X]
    st.traj[i, slot, 0, 1] = e_f[i, EF_Y]


@njit(cache=True, _nrt=False)
def _reset_occupant_model(i, l, n, key, P, pool, st):
    """The occupant model's state at an episode's start: nobody aware, nothing decided, no door
    passed, events and phases at their first, the occupants counted in their density bins."""
    e_i, e_f, oreact, oint, oflt, gates = st.e_i, st.e_f, st.oreact, st.oint, st.oflt, st.gates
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
    for g in range(pool.lay_i[l, LI_NGATES]):
        gates[i, g] = 0.0
    if P[P_CROWD] > 0.0:
        _count_all(i, l, n, pool, st)
    else:
        for j in range(n):
            oint[i, j, OI_BIN] = -1
