"""The compiled heart of the simulator: one numba kernel advances every environment.

All state lives in a few contiguous arrays (see :mod:`asi_design.sim.simulator` for their
allocation, :mod:`asi_design.sim._state` for their layout), handed over as three NamedTuples:
the layouts (``pool.PoolArrays``), the state (``_state.SimState``) and the outputs
(``_state.StepOutput``); the kernel never allocates per step. One call of :func:`step_all`:

1. ``prange`` over envs: one decision step of each (:func:`asi_design.sim._step._step_env`):
   turn and move the shooter (grid collision), trace its rays, then one pass over the env's live
   occupants (:mod:`asi_design.sim._occupants`) moves each one precomputed next hop at a time,
   harms those in reach (line of sight by grid traversal) and folds the rest into the next
   observation; reward, end-of-episode checks, and the float32 observation
   (:mod:`asi_design.sim._sensor`).
2. In the same iteration, an env that finished snapshots its end state and restarts from the
   layout pool with its next episode index (env ``i`` of ``E`` runs episodes ``i, i + E, ...``;
   :mod:`asi_design.sim._reset`).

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

import numpy as np
from numba import njit, prange

from asi_design.sim._crowd import _count_all
from asi_design.sim._reset import _reset_env
from asi_design.sim._sensor import _write_obs
from asi_design.sim._state import (
    CUE_ALARM,
    CUE_NONE,
    EF_RET,
    EI_ALIVE,
    EI_EPISODE,
    EI_LAYOUT,
    EI_NOCC,
    EI_STEP,
    END_NAMES,
    END_NONE,
    END_TIME_CAP,
    N_EF,
    N_EI,
    N_OF,
    N_OI,
    N_P,
    OF_PRE,
    OI_CUE,
    OI_DECIDED,
    OI_GATE,
    OI_THREAT,
    P_CROWD,
    P_TRAJ_EVERY,
    REACT_NEVER,
    RNG_KEY,
    SimState,
    StepOutput,
    episode_key,
    params_from_config,
)
from asi_design.sim._step import _step_env
from asi_design.sim.pool import PoolArrays

__all__ = [
    "CUE_ALARM",
    "CUE_NONE",
    "EF_RET",
    "EI_EPISODE",
    "END_NAMES",
    "N_EF",
    "N_EI",
    "N_OF",
    "N_OI",
    "N_P",
    "OF_PRE",
    "OI_CUE",
    "OI_DECIDED",
    "OI_GATE",
    "OI_THREAT",
    "REACT_NEVER",
    "episode_key",
    "observe_all",
    "params_from_config",
    "recount",
    "reset_all",
    "reset_all_serial",
    "step_all",
    "step_all_recording",
    "step_all_serial",
    "step_all_serial_recording",
]


# The entry points Python calls (recount, observe_all and the builds at the end) take the pool,
# the state and the outputs as plain tuples (``tuple()`` of the NamedTuples, so in their fields'
# order) and name them first thing: numba's dispatcher types a plain tuple of arrays in C but a
# NamedTuple in Python, measured at 4 us more per call for the pool alone (a one-env step takes
# about 20 us). They name them in serial code only: numba 0.68 builds a NamedTuple from a tuple
# inside a ``parallel=True`` function wrongly (writes through its arrays in the prange are lost),
# so each threaded body gets NamedTuples from a serial entry point (_step_entry, _reset_entry).
@njit(cache=True)
def recount(i, P, pool, st):
    """Re-count env ``i``'s density bins after a scenario set-up moved its occupants."""
    pool = PoolArrays(*pool)
    st = SimState(*st)
    if P[P_CROWD] > 0.0:
        _count_all(i, st.e_i[i, EI_LAYOUT], st.e_i[i, EI_NOCC], pool, st)


# --- recording occupants (the recording builds only) ----------------------------------------------
@njit(cache=True, _nrt=False)
def _record_occupants(i, first, P, st, occ_xy, occ_st):
    """Env ``i``'s occupants' positions and states, when its step is a trajectory frame and its
    episode one of those recorded: episode ``first + r`` goes to row ``r`` of ``occ_xy``
    (float32 rows x frames x occupants x 2) and ``occ_st`` (int8, the ``ST_*`` codes), frame
    ``step // trajectory_every``, as the shooter's path is kept. Reads state only."""
    e_i = st.e_i
    row = e_i[i, EI_EPISODE] - first
    if row < 0 or row >= occ_st.shape[0]:
        return
    step = e_i[i, EI_STEP]
    every = int(P[P_TRAJ_EVERY])
    f = step // every
    if step % every != 0 or f >= occ_st.shape[1]:
        return
    ox, oy, ost = st.ox, st.oy, st.ost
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
    obs, term_obs, rew, done = out.obs, out.term_obs, out.rew, out.done
    fin_i, fin_f, fin_key = out.fin_i, out.fin_f, out.fin_key
    fin_exit, fin_hide, fin_hide_harm = out.fin_exit, out.fin_hide, out.fin_hide_harm
    occ_xy, occ_st = out.occ_xy, out.occ_st
    e_i, e_f, e_rng = st.e_i, st.e_f, st.e_rng
    hide_cnt, exit_cnt, hide_harm = st.hide_cnt, st.exit_cnt, st.hide_harm
    E = e_i.shape[0]
    for i0 in prange(E):
        i = np.int64(i0)  # the threaded build's index is unsigned: one signed type, one compile of the callees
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
        fin_key[i] = e_rng[i, RNG_KEY]
        for c in range(exit_cnt.shape[1]):
            fin_exit[i, c] = exit_cnt[i, c]
        for c in range(hide_cnt.shape[1]):
            fin_hide[i, c] = hide_cnt[i, c]
            fin_hide_harm[i, c] = hide_harm[i, c]
        for j in range(min(e_i[i, EI_NOCC], out.fin_ost.shape[1])):
            out.fin_ost[i, j] = st.ost[i, j]
        k = e_i[i, EI_EPISODE] + E
        if counter[1] < 0 or k < counter[1]:
            _reset_env(i, k, run_key, P, pool, st)
            _write_obs(i, obs[i], P, angles, pool, st)
        else:
            e_i[i, EI_ALIVE] = 0
            obs[i, :] = 0.0


def _reset_all(P, angles, run_key, counter, pool, st, out):
    """Start episode ``counter[0] + i`` on env ``i`` (idle if past ``counter[1]``)."""
    obs = out.obs
    e_i = st.e_i
    E = e_i.shape[0]
    for i0 in prange(E):
        i = np.int64(i0)  # as in _step_all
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
    pool = PoolArrays(*pool)
    st = SimState(*st)
    e_i = st.e_i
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


_BODY = None  # a build's prange body: each entry point's clone gets its own (_build)


def _step_entry(actions, P, angles, run_key, counter, pool, st, out):
    """A build's entry point: name the plain tuples, then run the build's body (``_BODY``)."""
    _BODY(actions, P, angles, run_key, counter, PoolArrays(*pool), SimState(*st), StepOutput(*out))


def _reset_entry(P, angles, run_key, counter, pool, st, out):
    """A build's entry point: name the plain tuples, then run the build's body (``_BODY``)."""
    _BODY(P, angles, run_key, counter, PoolArrays(*pool), SimState(*st), StepOutput(*out))


def _build(body, entry, suffix, parallel, **constants):
    """One build: ``body`` compiled (threaded or not) and the serial ``entry`` that Python calls."""
    compiled = njit(cache=True, _nrt=False, parallel=parallel)(_clone(body, suffix, **constants))
    return njit(cache=True, _nrt=False)(_clone(entry, suffix, _BODY=compiled))


# Recording occupants' trajectories is a build of its own: the builds that every batch and all
# training run compile the recording out, so it costs them nothing (the Simulator picks a
# recording build only when it was asked for trajectories).
_RECORDING = False
step_all = _build(_step_all, _step_entry, "_parallel", True)
reset_all = _build(_reset_all, _reset_entry, "_parallel", True)
step_all_serial = _build(_step_all, _step_entry, "_serial", False)
reset_all_serial = _build(_reset_all, _reset_entry, "_serial", False)
step_all_recording = _build(_step_all, _step_entry, "_parallel_rec", True, _RECORDING=True)
step_all_serial_recording = _build(_step_all, _step_entry, "_serial_rec", False, _RECORDING=True)
