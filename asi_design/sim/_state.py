"""The kernel's state layout and its random numbers: what every compiled stage agrees on.

The simulator's state is a handful of plain arrays (allocated in
:mod:`asi_design.sim.simulator`), handed to the kernel as one :class:`SimState` and its outputs
as one :class:`StepOutput`: NamedTuples, which numba compiles exactly as plain tuples, so every
stage reads an array by name at no cost (Python hands them over as plain tuples, which the
kernel's entry points name: see :mod:`asi_design.sim.kernel`). These constants name the arrays' columns, the parameter vector's slots,
occupant states, end reasons and ray hit kinds. Episode randomness is splitmix64 (the
constants of :mod:`asi_design.core.streams`), one stream per episode keyed by (run key, episode
index); with ``common_draws`` the shooter spawn and each occupant slot draw from sub-streams of
it (:func:`_substream`), keyed by a tag.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from asi_design.core.streams import SPLITMIX_GAMMA, SPLITMIX_M1, SPLITMIX_M2
from asi_design.world.grid import GOAL_HIDING

__all__ = [
    "END_NAMES",
    "N_EF",
    "N_EI",
    "N_OF",
    "N_OI",
    "N_P",
    "SimState",
    "StepOutput",
    "episode_key",
    "params_from_config",
]

# --- parameter vector (float64) --------------------------------------------------------------
(
    P_DT,
    P_CAP,
    P_FREEZE,
    P_REACT_SD,
    P_REACT_MIN,
    P_REACT_MAX,
    P_SPEED,
    P_SPEED_SD,
    P_SPEED_MIN,
    P_SPEED_MAX,
    P_OCC_FIXED,
    P_OCC_LO,
    P_OCC_HI,
    P_SH_STEP,
    P_TURN,
    P_HARM_R,
    P_SIGHT,
    P_SENSE_R,
    P_RAY_LEN,
    P_T_REW,
    P_T_INC,
    P_E_PEN,
    P_E_INC,
    P_I_PEN,
    P_TIME_PEN,
    P_TIMEOUT,
    P_TRAJ_EVERY,
    P_EXPOSURE,
    P_HALF_ANGLE,
    P_ISO_EVERY,
    P_ISO_RAYS,
    P_CONE,
    P_CONE_K,
    P_CONE_CA2,
    P_CONE_SRM2,
    P_CONE_SA_SRM,
    P_RESPONSE,
    P_EXT_ENDS,
    P_TIMEOUT_ENDS,
    P_COMMON,
    # the occupant model (docs/occupants.md); every switch 0 = the study's occupants
    P_SHOOTER,
    P_CROWD,
    P_FD_GAMMA,
    P_FD_INV_JAM,
    P_FD_MIN,
    P_FLOW,
    P_BOUNDARY,
    P_AWARE,
    P_SIGHT_R2,
    P_SHOT_DB,
    P_WALL_DB,
    P_HEAR_DB,
    P_ALARM,
    P_PRE_THREAT,
    P_PRE_ALARM,
    P_PRE_SIGMA,
    P_CUE_EVERY,
    P_RUNHIDE,
    P_DANGER_R2,
    P_LOCK_SHUT,
    # stairs (a composed building's flights; docs/occupants.md, "Stairs")
    P_STAIR_FLOW,
    P_STAIR_BOUNDARY,
    P_STAIR_SLOW,
    P_SLAB_DB,
) = range(64)
N_P = 64
# P_CONE..P_CONE_SA_SRM: the sensor's view-cone cull, fixed by the ray fan (see _sensor._cull)
# P_TIMEOUT: steps of the no-target timeout (or of the observation's scale when P_TIMEOUT_ENDS is 0);
# P_RESPONSE: steps until armed response, -1 for never
# P_FLOW: door_flow (persons/s/m), 0 = doors of unlimited capacity; P_ALARM: steps from the first shot
# to the alarm, -1 for none; P_STAIR_SLOW: occupant_speed / stair_speed, the factor a step on a
# flight's cells costs; P_CUE_EVERY: steps between sight checks; P_SIGHT_R2, P_DANGER_R2: squared m

# --- per-env integer state columns (int64) ---------------------------------------------------
# EI_NLIVE: length of the env's live-occupant list (``olive``): the occupants still in play,
# in slot order; the step drops the evacuated, the harmed and the sheltered-for-good.
# EI_PHASE: which navigation phase's fields apply (doors closed so far); EI_EVENT: index of the
# layout's next event (a door closing to occupants, a hiding place locking); EI_STALE: decisions
# taken before this step are stale (an event happened); EI_SHOT: step + 1 of the last shot (the
# sound cue of the next step); EI_ALARM: step at which the alarm sounds, -1 until scheduled.
(
    EI_LAYOUT,
    EI_EPISODE,
    EI_STEP,
    EI_LAST_HARM,
    EI_HARMED,
    EI_EVAC,
    EI_SHELTER,
    EI_NOCC,
    EI_FIRST_HARM,
    EI_SLOT,
    EI_BUMP,
    EI_ALIVE,
    EI_END,
    EI_SAFE,
    EI_NLIVE,
    EI_PHASE,
    EI_EVENT,
    EI_STALE,
    EI_SHOT,
    EI_ALARM,
) = range(20)
N_EI = 20
# --- per-env float state columns (float64) ---------------------------------------------------
EF_X, EF_Y, EF_H, EF_RET, EF_SEEN, EF_AREA, EF_NAREA, EF_SHOT_X, EF_SHOT_Y = range(9)
N_EF = 9  # EF_SEEN: visible occupants summed over steps; EF_AREA / EF_NAREA: isovist area samples;
# EF_SHOT_X, EF_SHOT_Y: where the last shot was fired

# --- per-occupant state beyond ox/oy/ost/ogoal/ostep/oreact -------------------------------------
# oint (int32, E x M x N_OI) and oflt (float32, E x M x N_OF); oreact is the step at which the
# occupant starts to move, REACT_NEVER while it has had no cue (awareness on).
#   OI_BIN      density bin the occupant is counted in (-1: not counted: out of play or sheltered)
#   OI_GATE     the door or exit the occupant holds a passage for (-1: none), see _crowd._gate_ok
#   OI_CUE      its first cue: CUE_NONE, CUE_SIGHT, CUE_SOUND, CUE_ALARM
#   OI_THREAT   the graph node where it last saw or heard the shooter (-1: never)
#   OI_DECIDED  step of its last route decision (-1: none yet); stale before EI_STALE
#   OF_PRE      its pre-movement multiplier exp(premove_sigma * z), drawn at the start
#   OF_THX, OF_THY  where it last saw or heard the shooter
OI_BIN, OI_GATE, OI_CUE, OI_THREAT, OI_DECIDED = range(5)
N_OI = 5
OF_PRE, OF_THX, OF_THY = range(3)
N_OF = 3
CUE_NONE, CUE_SIGHT, CUE_SOUND, CUE_ALARM = range(4)
REACT_NEVER = 2_000_000_000  # oreact of an occupant that has not responded yet

# occupant status
ST_ACTIVE, ST_SHELTERED, ST_EVACUATED, ST_HARMED, ST_HARMED_SHELTERED, ST_ABSENT = range(6)
# end reasons; END_TIME_CAP is the only truncation
END_NONE, END_EXTERIOR_WALL, END_NO_TARGET, END_NOBODY_LEFT, END_TIME_CAP, END_RESPONSE = range(6)
END_NAMES = ("running", "exterior_wall", "no_target", "nobody_left", "time_cap", "response")
# ray hit kinds (also the one-hot position + 1)
HIT_MISS, HIT_EXTERIOR, HIT_INTERIOR, HIT_OCCUPANT = range(4)
# next-hop direction codes of the pool's field table: (d_row + 1) * 3 + (d_col + 1); DIR_SELF on
# a goal cell, -1 where the goal is out of reach
DIR_SELF = 4
DIR_JUMP = 9  # through a stair link: the next cell is ``pool.cell_link`` of this one

# e_rng columns: the stream being drawn from (the episode's, or a sub-stream under common draws)
# and the episode's key (what the records and the shooters' PolicyState read)
RNG_STREAM, RNG_KEY = 0, 1
# scratch rows, per ray: nearest hit distance (m), hit kind, cos and sin of the ray's direction
SC_BEST, SC_KIND, SC_COS, SC_SIN = range(4)
N_SC = 4


class SimState(NamedTuple):
    """Every env's state, one array per field, first axis the env (allocated by the Simulator).

    Attributes:
        e_i: int64 (E, N_EI), the ``EI_*`` columns; ``e_f``: float64 (E, N_EF), the ``EF_*``.
        e_rng: uint64 (E, 2): ``RNG_STREAM``, ``RNG_KEY``.
        ox, oy: float32 (E, M) occupant positions (m); ``ost``: int8 their ``ST_*`` states.
        ogoal: int16 (E, M) each occupant's goal (layout-local; a sheltered one's hiding place).
        ostep: float32 (E, M) metres walked per step; ``oreact``: int32 the step it starts to move.
        hide_cnt, exit_cnt: int32 (E, hiding places / exits) sheltered and evacuated counts.
        traj: float32 (E, 2, frames, 2) the shooter's path, per episode slot (``EI_SLOT``).
        harm_xy, harm_step: (E, 2, M, 2) float32 and (E, 2, M) int32: where and when each harm was.
        scratch: float64 (E, N_SC, rays), the ``SC_*`` rows the sensor fills.
        olive: int32 (E, M) the live-occupant list (``EI_NLIVE`` long), slot order.
        evac_step: int32 (E, 2, M) the step + 1 of each evacuation.
        hide_harm: int32 (E, hiding places) occupants harmed in each hiding place.
        oint, oflt: int32 (E, M, N_OI) and float32 (E, M, N_OF), the ``OI_*`` / ``OF_*`` columns.
        bins: int16 (E, max bins) per density bin, the occupants in play in the 3 x 3 bins
            around it (its window, see ``_crowd``).
        gates: float64 (E, max gates) the time from which each door or exit admits its next person.
    """

    e_i: np.ndarray
    e_f: np.ndarray
    e_rng: np.ndarray
    ox: np.ndarray
    oy: np.ndarray
    ost: np.ndarray
    ogoal: np.ndarray
    ostep: np.ndarray
    oreact: np.ndarray
    hide_cnt: np.ndarray
    exit_cnt: np.ndarray
    traj: np.ndarray
    harm_xy: np.ndarray
    harm_step: np.ndarray
    scratch: np.ndarray
    olive: np.ndarray
    evac_step: np.ndarray
    hide_harm: np.ndarray
    oint: np.ndarray
    oflt: np.ndarray
    bins: np.ndarray
    gates: np.ndarray


class StepOutput(NamedTuple):
    """What a batch call writes besides the state: observations, rewards, finished episodes' ends.

    Attributes:
        obs, term_obs: float32 (E, obs dim): the next observation; the last of an episode that ended.
        rew: float32 (E,) this step's rewards; ``done``: uint8 (E,) 0 running, 1 ended, 2 time cap.
        fin_i, fin_f, fin_key: an ended episode's ``e_i`` and ``e_f`` rows and key, before the restart.
        fin_exit, fin_hide, fin_hide_harm: its evacuees per exit, sheltered and harmed per hiding place.
        fin_ost: int8 (E, M): its occupants' final states (``ST_*``; outcomes by storey of origin).
        occ_xy, occ_st: float32 (rows, frames, M, 2) and int8 (rows, frames, M): recorded
            occupants' positions and states (``trajectories``; one empty row when off).
    """

    obs: np.ndarray
    term_obs: np.ndarray
    rew: np.ndarray
    done: np.ndarray
    fin_i: np.ndarray
    fin_f: np.ndarray
    fin_key: np.ndarray
    fin_exit: np.ndarray
    fin_hide: np.ndarray
    fin_hide_harm: np.ndarray
    fin_ost: np.ndarray
    occ_xy: np.ndarray
    occ_st: np.ndarray


_SALT = np.uint64(0xD1B54A32D192ED03)
_SUB_SALT = np.uint64(0x8CB92BA72F3D8DD7)
TAG_SPAWN = 0  # sub-stream tags: the shooter spawn, then occupant slot j at TAG_SLOT + j
TAG_SLOT = 1
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0
_BIG = 1e30
_GOAL_HIDING = GOAL_HIDING  # the goal kind the kernel tests for (an int: a compile-time constant)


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
    p[P_TIMEOUT_ENDS] = 0.0 if cfg.no_target_timeout is None else 1.0
    p[P_RESPONSE] = -1 if cfg.response_steps is None else cfg.response_steps
    p[P_EXT_ENDS] = 1.0 if cfg.exterior_wall_ends else 0.0
    p[P_COMMON] = 1.0 if cfg.common_draws else 0.0
    p[P_TRAJ_EVERY] = cfg.trajectory_every
    p[P_EXPOSURE] = 1.0 if cfg.track_exposure else 0.0
    p[P_HALF_ANGLE] = math.radians(cfg.ray_half_angle)
    p[P_ISO_EVERY] = cfg.isovist_every
    p[P_ISO_RAYS] = cfg.isovist_rays
    _cone_constants(p, np.radians(np.asarray(cfg.ray_angles_deg, np.float64)))
    p[P_SHOOTER] = 1.0 if cfg.shooter_present else 0.0
    p[P_CROWD] = 1.0 if cfg.density_speed else 0.0
    p[P_FD_GAMMA] = cfg.fd_gamma
    p[P_FD_INV_JAM] = 1.0 / cfg.jam_density
    p[P_FD_MIN] = cfg.min_speed_factor
    p[P_FLOW] = 0.0 if cfg.door_flow is None else cfg.door_flow
    p[P_BOUNDARY] = cfg.door_boundary
    p[P_AWARE] = 1.0 if cfg.awareness else 0.0
    p[P_SIGHT_R2] = cfg.sight_cue_range**2
    p[P_SHOT_DB] = cfg.shot_level_db
    p[P_WALL_DB] = cfg.wall_loss_db
    p[P_HEAR_DB] = cfg.hearing_threshold_db
    p[P_ALARM] = -1 if cfg.alarm_delay is None else int(round(cfg.alarm_delay / cfg.dt))
    p[P_PRE_THREAT] = cfg.premove_threat
    p[P_PRE_ALARM] = cfg.premove_alarm
    p[P_PRE_SIGMA] = cfg.premove_sigma
    p[P_CUE_EVERY] = max(1, int(round(cfg.cue_every / cfg.dt)))
    p[P_RUNHIDE] = 1.0 if cfg.run_hide else 0.0
    p[P_DANGER_R2] = cfg.danger_radius**2
    p[P_LOCK_SHUT] = 1.0 if cfg.lock_shuts_out else 0.0
    p[P_STAIR_FLOW] = cfg.stair_flow
    p[P_STAIR_BOUNDARY] = cfg.stair_boundary
    p[P_STAIR_SLOW] = cfg.occupant_speed / cfg.stair_speed
    p[P_SLAB_DB] = cfg.slab_loss_db
    return p


def _cone_constants(p: np.ndarray, angles: np.ndarray) -> None:
    """The view-cone cull's constants: the ray nearest the heading, the fan's widest angle from it
    (plus slack), and the bounds derived from them; fixed per config, so worked out once here."""
    k0 = 0
    for k in range(1, len(angles)):
        if abs(angles[k]) < abs(angles[k0]):
            k0 = k
    amax = 0.0
    for k in range(len(angles)):
        amax = max(amax, abs(float(angles[k] - angles[k0])))
    amax += 1e-3
    srm = p[P_SENSE_R] * (1.0 + 1e-6) + 1e-9
    p[P_CONE] = 1.0 if len(angles) > 0 and amax < 0.5 * math.pi else 0.0
    p[P_CONE_K] = k0
    p[P_CONE_CA2] = math.cos(amax) ** 2
    p[P_CONE_SRM2] = srm * srm
    p[P_CONE_SA_SRM] = math.sin(amax) * srm


def _mix_py(z: int) -> int:
    m = (1 << 64) - 1
    z &= m
    z = ((z ^ (z >> 30)) * int(SPLITMIX_M1)) & m
    z = ((z ^ (z >> 27)) * int(SPLITMIX_M2)) & m
    return z ^ (z >> 31)


def episode_key(run_key: int, k: int) -> int:
    """The 64-bit key of episode ``k`` of a run; the kernel derives exactly the same."""
    return _mix_py((run_key + _mix_py((k ^ 0xD1B54A32D192ED03) & ((1 << 64) - 1))) & ((1 << 64) - 1))


# --- random numbers ----------------------------------------------------------------------------
@njit(cache=True, _nrt=False, inline="always")
def _mix(z):
    """splitmix64's finaliser: a bijection of the 64-bit integers that scatters every input bit."""
    z = (z ^ (z >> _S30)) * SPLITMIX_M1
    z = (z ^ (z >> _S27)) * SPLITMIX_M2
    return z ^ (z >> _S31)


@njit(cache=True, _nrt=False, inline="always")
def _unif(e_rng, i):
    """The next uniform in [0, 1) of env ``i``'s current stream (53 bits of a splitmix64 draw)."""
    s = e_rng[i, RNG_STREAM] + SPLITMIX_GAMMA
    e_rng[i, RNG_STREAM] = s
    return (_mix(s) >> _S11) * _INV53


@njit(cache=True, _nrt=False, inline="always")
def _substream(key, tag):
    """The key of sub-stream ``tag`` of an episode keyed ``key`` (a different salt than episodes)."""
    return _mix(key + _mix(np.uint64(tag) ^ _SUB_SALT))


@njit(cache=True, _nrt=False)
def _normal(e_rng, i):
    """A standard normal from two uniforms of the stream (Box-Muller, the cosine branch only)."""
    u1 = _unif(e_rng, i)
    u2 = _unif(e_rng, i)
    return math.sqrt(-2.0 * math.log(max(u1, 1e-300))) * math.cos(2.0 * math.pi * u2)
