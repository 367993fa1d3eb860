"""``Simulator``: E incident environments stepped together by one compiled kernel.

Python touches the batch once per step: it hands the kernel an action array and gets back
observations, rewards and done flags; envs that finish restart inside the kernel, and their
records are collected here from the kernel's end-of-episode snapshot.

Episode ``k`` of a simulator seeded with ``S`` is fully determined by ``(S, k)`` and the
shooter's choices: env ``i`` of ``E`` runs episodes ``i, i + E, i + 2E, ...`` and every
episode's random stream is keyed by its index, and the built-in shooters draw their randomness from the same
key, so ``run_episodes`` gives the same records whatever ``n_envs`` is.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from asi_design.core.errors import AsiDesignError, PluginError, SimulationError
from asi_design.sim import _state as _s
from asi_design.sim import kernel as _k
from asi_design.sim.config import ACTION_NAMES, N_ACTIONS, SimConfig
from asi_design.sim.pool import (
    LI_GOAL_OFF,
    LI_HIDE_OFF,
    LI_LEVEL_OFF,
    LI_NLEVELS,
    LV_FLOOR_HI,
    LV_FLOOR_LO,
    LV_OCC_END,
    LayoutPool,
    World,
)
from asi_design.sim.records import EpisodeRecord, OccupantTrajectory

__all__ = ["PolicyState", "Simulator", "WorldView", "checked_actions", "run_episodes", "run_key"]

_PARALLEL_FROM = 64  # below this many envs the serial build beats waking (and syncing) threads
_POSE = slice(_s.EF_X, _s.EF_H + 1)  # the shooter's x, y, heading: adjacent columns of e_f


_POOLS: dict[tuple[int, ...], tuple[tuple, LayoutPool]] = {}  # world ids -> (the worlds, their pool)
_POOLS_KEPT = 4


def _pool(worlds: list) -> LayoutPool:
    """The kernel's layout pool of ``worlds``, built once for the same world objects.

    Building it (each floor cell's hop directions) is a tenth of a second on a school; a report
    starts several simulators on one world (the replay's runs simulated again, each room's
    starting occupants), and a batch's block one per world. The pool is read-only to the kernel
    (:meth:`LayoutPool.kernel_args`), so simulators share it; the cache holds the worlds too, so
    their ids stay theirs, and the last few only.
    """
    key = tuple(id(w) for w in worlds)
    hit = _POOLS.get(key)
    if hit is not None and all(a is b for a, b in zip(hit[0], worlds)):
        _POOLS[key] = _POOLS.pop(key)  # most recent last
        return hit[1]
    pool = LayoutPool.build(worlds)
    _POOLS[key] = (tuple(worlds), pool)
    while len(_POOLS) > _POOLS_KEPT:
        del _POOLS[next(iter(_POOLS))]
    return pool


_ACTIONS = f"0..{N_ACTIONS - 1}"
_ACTION_LIST = ", ".join(f"{i} {name}" for i, name in enumerate(ACTION_NAMES))


def checked_actions(actions: Any, n_envs: int) -> np.ndarray:
    """``actions`` as the kernel takes them: int64 of shape ``(n_envs,)``, every value an action.

    The rule at the boundary where the simulator receives a shooter's actions: shape exactly
    ``(n_envs,)``; an integer dtype (signed or unsigned), or a float dtype whose every value is
    a whole number (``2.0``, cast exactly); every value in ``0 .. N_ACTIONS - 1``. Booleans,
    strings, objects, scalars, other shapes, ``1.5``, NaN and ``7`` are refused. A valid int64
    array is handed on as it is, so the check costs a few vectorised operations per step and
    changes no number.

    Raises:
        ValueError: what is wrong, worded to follow "act() returned " (``shape (1,), expected (10,)``).
    """
    if actions is None:
        raise ValueError(f"None, expected an integer array of shape ({n_envs},)")
    if type(actions) is np.ndarray:
        a = actions
    else:
        try:
            a = np.asarray(actions)
        except Exception as exc:  # a ragged list, an object numpy cannot read
            raise ValueError(f"{type(actions).__name__} that is not an array ({type(exc).__name__}: {exc})") from None
    if a.shape != (n_envs,):
        raise ValueError(f"shape {a.shape}, expected ({n_envs},)")
    kind = a.dtype.kind
    if kind in "iu":
        as_unsigned = a if kind == "u" else a.view(f"u{a.itemsize}")  # a negative value turns huge: one max()
        if as_unsigned.max() < N_ACTIONS:
            return a if a.dtype == np.int64 else a.astype(np.int64)
        i = int(np.flatnonzero((a < 0) | (a >= N_ACTIONS))[0])
        raise ValueError(f"action {a[i]} for env {i}, expected {_ACTIONS} ({_ACTION_LIST})")
    if kind == "f":
        ok = (a >= 0) & (a < N_ACTIONS) & (a == np.floor(a))  # NaN fails every comparison
        if ok.all():
            return a.astype(np.int64)
        i = int(np.argmin(ok))
        v = float(a[i])
        if v == np.floor(v):  # whole (or infinite), so out of range; NaN is not whole
            raise ValueError(f"action {v:g} for env {i}, expected {_ACTIONS} ({_ACTION_LIST})")
        raise ValueError(f"{v!r} for env {i}, not a whole number: actions are integers {_ACTIONS} ({_ACTION_LIST})")
    first = a.flat[0].item() if kind in "US" else a.flat[0]  # np.str_ -> str, for its repr
    if kind in "USO" and isinstance(first, (str, bytes)):
        raise ValueError(
            f"strings ({first!r}, ...), expected action numbers {_ACTIONS} ({_ACTION_LIST}; "
            "asi_design.sim.ACTION_NAMES.index(name) gives the number)"
        )
    raise ValueError(f"dtype {a.dtype}, expected integers {_ACTIONS} ({_ACTION_LIST})")


def run_key(seed: int) -> int:
    """The 64-bit run key of a seed (``numpy.random.SeedSequence``)."""
    return int(np.random.SeedSequence(int(seed)).generate_state(1, np.uint64)[0])


@dataclass(frozen=True, kw_only=True, eq=False)
class WorldView:
    """Read-only live views of the whole state, for full-information shooters (the ``oracle``).

    A policy that sees everything bounds what one that senses can do; it reads the state here,
    never the kernel's private arrays, so the kernel's layout can change behind this one class.
    Every array is a view the simulator updates in place (it cannot be written through), so a
    policy keeps a reference and reads it at each ``act``. Rows are envs; occupant columns are
    slots, valid below ``n_occupants``.

    Attributes:
        config: the rules (shooter speed, turn rate, dt).
        pool: the layouts (``cell_flags`` with ``F_SHOOTER``, ``cell_lock``, ``lay_i``, ``lay_f``).
        shooter: ``(E, 3)`` x, y, heading (radians).
        layout: ``(E,)`` each env's layout index into ``pool``.
        alive: ``(E,)`` 1 while the env runs an episode.
        n_occupants: ``(E,)`` occupants of each env's episode.
        occupant_x, occupant_y: ``(E, M)`` positions, metres (float32).
    """

    config: SimConfig
    pool: LayoutPool
    shooter: np.ndarray
    layout: np.ndarray
    alive: np.ndarray
    n_occupants: np.ndarray
    occupant_x: np.ndarray
    occupant_y: np.ndarray
    step: np.ndarray
    status: np.ndarray  # int8 (E, M): the kernel's occupant states
    goal: np.ndarray  # int16 (E, M): each occupant's goal (a sheltered one's hiding place)

    def harmable(self) -> np.ndarray:
        """``(E, M)`` bool: occupants the kernel's harm rule can still reach at the coming step.

        Active ones (standing or walking), and sheltered ones whose hiding place does not yet
        protect them (``hide_prot``: a locked room once its door has locked, an unprotected
        place never), as ``_occupants._occupant_pass`` decides before it tests the harm radius.
        """
        st = self.status
        out = st == _s.ST_ACTIVE
        shel = st == _s.ST_SHELTERED
        if shel.any():
            p = self.pool
            lay = self.layout
            goal = np.where(shel, self.goal, 0).astype(np.int64)
            target = p.goal_target[p.lay_i[lay, LI_GOAL_OFF][:, None] + goal].astype(np.int64)
            safe_from = p.hide_prot[p.lay_i[lay, LI_HIDE_OFF][:, None] + target]
            out |= shel & ((self.step * self.config.dt)[:, None] < safe_from)
        return out


def _read_only(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v


@dataclass(frozen=True)
class PolicyState:
    """What a shooter policy may know besides the observation: per-env episode key and step.

    Both arrays are live views; policies draw per-episode randomness from them so that an
    episode plays out the same however many envs run beside it. ``world`` is the full state
    (:class:`WorldView`) for policies that are meant to see everything; learned and scripted
    sensor-based shooters never read it.
    """

    episode_key: np.ndarray  # uint64 (E,)
    episode_step: np.ndarray  # int64 (E,)
    world: WorldView | None = None


class Simulator:
    """A batch of ``n_envs`` environments over a pool of worlds.

    Args:
        worlds: ``(Grid, NavFields)`` pairs (or one pair); each episode draws one uniformly.
        config: the rules; ``SimConfig()`` (preset ``default``) when omitted.
        n_envs: environments stepped together.
        seed: run seed; episode ``k`` is keyed by ``(seed, k)``.
        max_episodes: stop handing out episodes after this many (envs then idle); ``None``
            runs forever (training).
        first_episode: index of the first episode (resuming a batch).
        record: keep an :class:`EpisodeRecord` of each finished episode (``pop_records``).
        parallel: use the multi-threaded kernel; ``None`` picks it from 64 envs up. Both builds
            give identical results.
        trajectories: record every occupant's position and state every ``trajectory_every``
            steps in the episodes with index below this (of those this simulator runs; needs
            ``max_episodes``), into the records' ``occupant_trajectory``. Recording only reads the
            state: every other number is the same with it on or off.
    """

    def __init__(
        self,
        worlds: Sequence[World] | World,
        *,
        config: SimConfig | None = None,
        n_envs: int = 1,
        seed: int = 0,
        max_episodes: int | None = None,
        first_episode: int = 0,
        record: bool = True,
        parallel: bool | None = None,
        trajectories: int = 0,
    ):
        if isinstance(worlds, tuple) and len(worlds) == 2 and not isinstance(worlds[0], tuple):
            worlds = [worlds]
        if n_envs < 1:
            raise SimulationError(f"n_envs must be >= 1, got {n_envs}")
        self.config = config or SimConfig()
        self.pool = _pool(list(worlds))
        self.n_envs = int(n_envs)
        self.record = bool(record)
        self.max_episodes = max_episodes
        self.first_episode = int(first_episode)
        cfg = self.config
        self._params = _k.params_from_config(cfg)
        self._angles = np.radians(np.asarray(cfg.ray_angles_deg, np.float64))
        E = self.n_envs
        occ = [cfg.occupants] if cfg.occupants is not None else list(self.pool.default_occupants())
        if cfg.occupants_range is not None:
            occ = [cfg.occupants_range[1]]
        M = max(1, int(max(occ)))
        T = cfg.cap_steps // cfg.trajectory_every + 1
        R = cfg.n_rays
        D = cfg.obs_dim
        self.max_occupants = M
        self._e_i = np.zeros((E, _s.N_EI), np.int64)
        self._e_f = np.zeros((E, _s.N_EF), np.float64)
        self._e_rng = np.zeros((E, 2), np.uint64)  # RNG_STREAM, RNG_KEY
        self._ox = np.zeros((E, M), np.float32)
        self._oy = np.zeros((E, M), np.float32)
        self._ost = np.full((E, M), _s.ST_ABSENT, np.int8)
        self._ogoal = np.zeros((E, M), np.int16)
        self._ostep = np.zeros((E, M), np.float32)
        self._oreact = np.zeros((E, M), np.int32)
        self._olive = np.zeros((E, M), np.int32)
        self._hide_cnt = np.zeros((E, self.pool.max_hiding), np.int32)
        self._exit_cnt = np.zeros((E, self.pool.max_exits), np.int32)
        self._traj = np.zeros((E, 2, T, 2), np.float32)
        self._harm_xy = np.zeros((E, 2, M, 2), np.float32)
        self._harm_step = np.zeros((E, 2, M), np.int32)
        self._evac_step = np.zeros((E, 2, M), np.int32)
        self._hide_harm = np.zeros((E, self.pool.max_hiding), np.int32)
        self._oint = np.zeros((E, M, _s.N_OI), np.int32)  # the occupant model's per-occupant state (_state.py)
        self._oflt = np.zeros((E, M, _s.N_OF), np.float32)
        self._bins = np.zeros((E, self.pool.max_bins), np.int16)
        self._gates = np.zeros((E, self.pool.max_gates), np.float64)
        self._scratch = np.zeros((E, _s.N_SC, R), np.float64)
        self._obs = np.zeros((E, D), np.float32)
        self._term_obs = np.zeros((E, D), np.float32)
        self._rew = np.zeros(E, np.float32)
        self._done = np.zeros(E, np.uint8)
        self._fin_i = np.zeros((E, _s.N_EI), np.int64)
        self._fin_f = np.zeros((E, _s.N_EF), np.float64)
        self._fin_key = np.zeros(E, np.uint64)
        self._fin_exit = np.zeros((E, self.pool.max_exits), np.int32)
        self._fin_hide = np.zeros((E, self.pool.max_hiding), np.int32)
        self._fin_hide_harm = np.zeros((E, self.pool.max_hiding), np.int32)
        self._fin_ost = np.zeros((E, M), np.int8)
        self._counter = np.zeros(2, np.int64)
        # occupants' frames: one row per recorded episode (first_episode + row), none when off
        rows = 0
        if trajectories > 0 and max_episodes is not None and record:
            rows = max(0, min(int(trajectories), self.first_episode + int(max_episodes)) - self.first_episode)
        self._occ_xy = np.zeros((rows, T if rows else 1, M if rows else 1, 2), np.float32)
        self._occ_st = np.full((rows, T if rows else 1, M if rows else 1), _s.ST_ABSENT, np.int8)
        self._st = _s.SimState(
            e_i=self._e_i,
            e_f=self._e_f,
            e_rng=self._e_rng,
            ox=self._ox,
            oy=self._oy,
            ost=self._ost,
            ogoal=self._ogoal,
            ostep=self._ostep,
            oreact=self._oreact,
            hide_cnt=self._hide_cnt,
            exit_cnt=self._exit_cnt,
            traj=self._traj,
            harm_xy=self._harm_xy,
            harm_step=self._harm_step,
            scratch=self._scratch,
            olive=self._olive,
            evac_step=self._evac_step,
            hide_harm=self._hide_harm,
            oint=self._oint,
            oflt=self._oflt,
            bins=self._bins,
            gates=self._gates,
        )
        self._out = _s.StepOutput(
            obs=self._obs,
            term_obs=self._term_obs,
            rew=self._rew,
            done=self._done,
            fin_i=self._fin_i,
            fin_f=self._fin_f,
            fin_key=self._fin_key,
            fin_exit=self._fin_exit,
            fin_hide=self._fin_hide,
            fin_hide_harm=self._fin_hide_harm,
            fin_ost=self._fin_ost,
            occ_xy=self._occ_xy,
            occ_st=self._occ_st,
        )
        # the kernel's entry points take them as plain tuples (numba types those in C; see kernel.py)
        self._pool_args = tuple(self.pool.kernel_args())
        self._st_args = tuple(self._st)
        self._out_args = tuple(self._out)
        parallel = E >= _PARALLEL_FROM if parallel is None else bool(parallel)
        if rows:  # the kernel's build that records occupants (the others compile it out)
            self._step_fn = _k.step_all_recording if parallel else _k.step_all_serial_recording
        else:
            self._step_fn = _k.step_all if parallel else _k.step_all_serial
        self._reset_fn = _k.reset_all if parallel else _k.reset_all_serial
        self.policy_state = PolicyState(
            self._e_rng[:, _s.RNG_KEY],
            self._e_i[:, _s.EI_STEP],
            WorldView(
                config=cfg,
                pool=self.pool,
                shooter=_read_only(self._e_f[:, _POSE]),
                layout=_read_only(self._e_i[:, _s.EI_LAYOUT]),
                alive=_read_only(self._e_i[:, _s.EI_ALIVE]),
                n_occupants=_read_only(self._e_i[:, _s.EI_NOCC]),
                occupant_x=_read_only(self._ox),
                occupant_y=_read_only(self._oy),
                step=_read_only(self._e_i[:, _s.EI_STEP]),
                status=_read_only(self._ost),
                goal=_read_only(self._ogoal),
            ),
        )
        self._records: list[EpisodeRecord] = []
        self.episodes_finished = 0
        self.seed = int(seed)
        self._run_key = np.uint64(run_key(seed))
        self._started = False

    # --- properties -------------------------------------------------------------------------
    @property
    def obs_dim(self) -> int:
        return self.config.obs_dim

    @property
    def n_actions(self) -> int:
        return N_ACTIONS

    @property
    def terminal_obs(self) -> np.ndarray:
        """Final observations of the envs that finished in the last step (rows where done)."""
        return self._term_obs

    @property
    def finished_counts(self) -> dict[str, np.ndarray]:
        """Outcome counts of the episodes that finished in the last step (rows where done).

        Cheap (views, no record building), for learning curves during training.
        """
        fi = self._fin_i
        return {
            "occupants": fi[:, _s.EI_NOCC],
            "harmed": fi[:, _s.EI_HARMED],
            "evacuated": fi[:, _s.EI_EVAC],
            "sheltered": fi[:, _s.EI_SAFE],
        }

    @property
    def alive(self) -> np.ndarray:
        """Envs still running an episode (false once ``max_episodes`` are handed out and done)."""
        return self._e_i[:, _s.EI_ALIVE] == 1

    @property
    def episode_index(self) -> np.ndarray:
        return self._e_i[:, _s.EI_EPISODE].copy()

    # --- stepping ---------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> np.ndarray:
        """Start episode ``first_episode + i`` on env ``i``; later ones follow with stride ``n_envs``."""
        if seed is not None:
            self.seed = int(seed)
            self._run_key = np.uint64(run_key(seed))
        self._counter[0] = self.first_episode
        self._counter[1] = -1 if self.max_episodes is None else self.first_episode + int(self.max_episodes)
        self._e_i[:] = 0
        self._records.clear()
        self.episodes_finished = 0
        self._reset_fn(
            self._params, self._angles, self._run_key, self._counter, self._pool_args, self._st_args, self._out_args
        )
        self._started = True
        return self._obs.copy()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Advance every env one decision step.

        ``actions``: one per env, as :func:`checked_actions` takes them (a
        :class:`SimulationError` otherwise).

        Returns:
            ``(obs, rewards, terminated, truncated)``; for envs that finished, ``obs`` already
            belongs to the next episode and the final one is in :attr:`terminal_obs`.
        """
        if not self._started:
            raise SimulationError("call reset() before step()")
        try:
            a = checked_actions(actions, self.n_envs)
        except ValueError as exc:
            raise SimulationError(f"step() got {exc}") from None
        return self._advance(a)

    def _advance(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`step` on actions :func:`checked_actions` has already passed."""
        self._step_fn(
            a, self._params, self._angles, self._run_key, self._counter, self._pool_args, self._st_args, self._out_args
        )
        done = self._done
        terminated = done == 1
        truncated = done == 2
        idx = np.flatnonzero(done)
        if idx.size:
            self.episodes_finished += int(idx.size)
            if self.record:
                self._records.extend(self._record(int(i)) for i in idx)
        return self._obs.copy(), self._rew.copy(), terminated, truncated

    def pop_records(self) -> list[EpisodeRecord]:
        """Records of the episodes finished since the last call, in finishing order."""
        out, self._records = self._records, []
        return out

    def _record(self, i: int) -> EpisodeRecord:
        fi = self._fin_i[i]
        cfg = self.config
        layout = int(fi[_s.EI_LAYOUT])
        grid = self.pool.worlds[layout][0]
        slot = int(fi[_s.EI_SLOT])
        steps = int(fi[_s.EI_STEP])
        nh = int(fi[_s.EI_HARMED])
        every = cfg.trajectory_every
        # tuples built by zip from column lists: the records' hottest line, several times
        # faster than mapping tuple over a list of pairs
        traj = self._traj[i, slot, : steps // every + 1].astype(np.float64).round(3)
        harm = self._harm_xy[i, slot, :nh].astype(np.float64).round(3)
        dt = cfg.dt
        first = int(fi[_s.EI_FIRST_HARM])
        end = int(fi[_s.EI_END])
        names = self.pool.exit_names[layout]
        hiding = self.pool.hiding_names[layout]
        n, evac, safe = int(fi[_s.EI_NOCC]), int(fi[_s.EI_EVAC]), int(fi[_s.EI_SAFE])
        hide_in = self._fin_hide[i, : len(hiding)].tolist()
        hide_harm = self._fin_hide_harm[i, : len(hiding)].tolist()
        return EpisodeRecord(
            seed=self.seed,
            run_index=int(fi[_s.EI_EPISODE]),
            episode_key=int(self._fin_key[i]),
            layout=layout,
            plan=grid.plan_name,
            blocked_exits=tuple(grid.blocked_exits),
            steps=steps,
            duration=round(steps * cfg.dt, 9),
            end_reason=_s.END_NAMES[end],
            truncated=end == _s.END_TIME_CAP,
            total_reward=float(self._fin_f[i, _s.EF_RET]),
            occupants=n,
            evacuated=evac,
            harmed=nh,
            sheltered=safe,
            in_building=n - evac - nh - safe,
            reached_hiding=int(fi[_s.EI_SHELTER]),
            time_to_first_harm=None if first < 0 else round(first * cfg.dt, 9),
            harm_positions=tuple(zip(harm[:, 0].tolist(), harm[:, 1].tolist())),
            harm_times=tuple([round(s * dt, 9) for s in self._harm_step[i, slot, :nh].tolist()]),
            evacuation_times=tuple([round(s * dt, 9) for s in self._evac_step[i, slot, :evac].tolist()]),
            shooter_trajectory=tuple(zip(traj[:, 0].tolist(), traj[:, 1].tolist())),
            trajectory_dt=every * cfg.dt,
            exits_used=dict(zip(names, self._fin_exit[i, : len(names)].tolist())),
            hiding_sheltered={h: a - b for h, a, b in zip(hiding, hide_in, hide_harm)},
            hiding_harmed=dict(zip(hiding, hide_harm)),
            occupant_trajectory=self._occupant_trajectory(int(fi[_s.EI_EPISODE]), n, steps),
            storey_outcomes=self._storey_outcomes(i, layout, n),
            **self._exposure(i),
        )

    def _storey_outcomes(self, i: int, layout: int, n: int) -> dict[str, dict[str, int]]:
        """On a building, env ``i``'s finished episode's outcomes by the storey each occupant started on.

        Slot ``j`` of ``n`` starts on the storey the kernel's draws give it (``_draws._level_of``:
        the plan's shares, the lowest storey first), so its storey is known without positions.
        """
        lay = self.pool.lay_i[layout]
        nl = int(lay[LI_NLEVELS])
        if nl == 0 or n == 0:
            return {}
        rows = self.pool.level_i[int(lay[LI_LEVEL_OFF]) : int(lay[LI_LEVEL_OFF]) + nl]
        names = self.pool.worlds[layout][0].level_names
        ends = rows[:, LV_OCC_END]
        has = rows[:, LV_FLOOR_HI] > rows[:, LV_FLOOR_LO]
        target = (np.arange(n) * int(ends[-1])) // n
        level = np.full(n, -1, np.int64)
        for k in range(nl - 1, -1, -1):  # the first storey with floor whose share the slot falls in
            level = np.where(has[k] & (target < ends[k]), k, level)
        fallback = int(np.flatnonzero(has)[-1]) if has.any() else 0
        level = np.where(level < 0, fallback, level)
        ost = self._fin_ost[i, :n]
        kinds = {
            "evacuated": ost == _s.ST_EVACUATED,
            "harmed": (ost == _s.ST_HARMED) | (ost == _s.ST_HARMED_SHELTERED),
            "sheltered": ost == _s.ST_SHELTERED,
            "in_building": ost == _s.ST_ACTIVE,
        }
        return {names[k]: {kind: int((mask & (level == k)).sum()) for kind, mask in kinds.items()} for k in range(nl)}

    def _occupant_trajectory(self, k: int, n: int, steps: int) -> OccupantTrajectory | None:
        """The recorded frames of episode ``k`` (``n`` occupants, ``steps`` long), or ``None``."""
        row = k - self.first_episode
        if not 0 <= row < self._occ_st.shape[0]:
            return None
        every = self.config.trajectory_every
        frames = steps // every + 1
        return OccupantTrajectory(
            run_index=k,
            frame_dt=round(every * self.config.dt, 9),
            x=self._occ_xy[row, :frames, :n, 0].copy(),
            y=self._occ_xy[row, :frames, :n, 1].copy(),
            state=self._occ_st[row, :frames, :n].copy(),
        )

    def _exposure(self, i: int) -> dict[str, float]:
        """``exposure_s`` and ``visible_area_m2`` of env ``i``'s finished episode, when tracked."""
        if not self.config.track_exposure:
            return {}
        ff = self._fin_f[i]
        n = ff[_s.EF_NAREA]
        return {
            "exposure_s": round(float(ff[_s.EF_SEEN]) * self.config.dt, 9),
            "visible_area_m2": round(float(ff[_s.EF_AREA] / n), 6) if n > 0 else None,
        }

    # --- state for tests and renderers -------------------------------------------------------
    def observe(self) -> np.ndarray:
        """Observations of the current state (after ``set_shooter_pose``/``set_occupants``)."""
        _k.observe_all(self._params, self._angles, self._pool_args, self._st_args, self._obs)
        return self._obs.copy()

    def shooter_pose(self) -> np.ndarray:
        """``(E, 3)``: x, y, heading (radians, counter-clockwise from +x)."""
        return self._e_f[:, _POSE].copy()

    def set_shooter_pose(self, i: int, x: float, y: float, heading: float) -> None:
        """Place env ``i``'s shooter (scenario set-up and tests); the next step starts there."""
        self._e_f[i, _POSE] = (x, y, heading)
        self._traj[i, self._e_i[i, _s.EI_SLOT], 0] = (x, y)

    def occupants(self, i: int) -> dict[str, np.ndarray]:
        """Env ``i``'s occupants: positions ``xy`` (n, 2), ``status`` names, ``goal`` indices,
        walking ``speed`` (m/s), ``reaction`` time (s, when they start to move; ``inf`` while no
        cue has reached them), their first ``cue`` (``none``, ``sight``, ``sound``, ``alarm``)
        and the graph ``threat`` node where they last saw or heard the shooter (-1: never)."""
        n = int(self._e_i[i, _s.EI_NOCC])
        names = np.array(["active", "sheltered", "evacuated", "harmed", "harmed_sheltered", "absent"])
        cues = np.array(["none", "sight", "sound", "alarm"])
        dt = self.config.dt
        react = self._oreact[i, :n].astype(np.float64)
        return {
            "xy": np.stack([self._ox[i, :n], self._oy[i, :n]], axis=1).astype(np.float64),
            "status": names[self._ost[i, :n]],
            "goal": self._ogoal[i, :n].astype(np.int64),
            "speed": self._ostep[i, :n].astype(np.float64) / dt,
            "reaction": np.where(react >= _s.REACT_NEVER, np.inf, react * dt),
            "cue": cues[self._oint[i, :n, _s.OI_CUE]],
            "threat": self._oint[i, :n, _s.OI_THREAT].astype(np.int64),
        }

    def set_occupants(self, i: int, xy: np.ndarray, *, goals: np.ndarray | None = None) -> None:
        """Replace env ``i``'s occupants by ones at ``xy`` (scenario set-up and tests).

        They keep the episode's speed, reaction and pre-movement draws of the first ``len(xy)``
        slots; their goal is the nearest one at their cell unless ``goals`` is given (a given goal
        is kept until something makes them choose again; without it, under ``run_hide``, they
        choose when they start to move).
        """
        xy = np.asarray(xy, np.float64).reshape(-1, 2)
        n = len(xy)
        if n > self.max_occupants:
            raise SimulationError(f"at most {self.max_occupants} occupants fit this simulator")
        grid, nav = self.pool.worlds[int(self._e_i[i, _s.EI_LAYOUT])]
        rc = grid.world_to_cell(xy)
        if n and (rc.min() < 0 or (rc[:, 0] >= grid.ny).any() or (rc[:, 1] >= grid.nx).any()):
            raise SimulationError("occupant outside the grid")
        self._ox[i, :n] = xy[:, 0]
        self._oy[i, :n] = xy[:, 1]
        self._ost[i, :n] = _s.ST_ACTIVE
        self._ost[i, n:] = _s.ST_ABSENT
        self._ogoal[i, :n] = nav.nearest[rc[:, 0], rc[:, 1]] if goals is None else np.asarray(goals)
        old = int(self._e_i[i, _s.EI_NOCC])
        cfg = self.config
        if n > old:  # slots the episode drew nothing for get the mean speed and the freeze time (or no cue yet)
            self._ostep[i, old:n] = cfg.occupant_speed * cfg.dt
            self._oreact[i, old:n] = _s.REACT_NEVER if cfg.awareness else int(round(cfg.freeze_time / cfg.dt))
            self._oflt[i, old:n, _s.OF_PRE] = 1.0
            self._oflt[i, old:n, _s.OF_THX] = 0.0
            self._oflt[i, old:n, _s.OF_THY] = 0.0
            self._oint[i, old:n, _s.OI_BIN] = -1
            self._oint[i, old:n, _s.OI_GATE] = -1
            self._oint[i, old:n, _s.OI_CUE] = _s.CUE_NONE
            self._oint[i, old:n, _s.OI_THREAT] = -1
            self._oint[i, old:n, _s.OI_DECIDED] = -1 if cfg.run_hide else 0
        self._oint[i, :n, _s.OI_DECIDED] = 0 if goals is not None or not cfg.run_hide else -1
        self._oint[i, :n, _s.OI_GATE] = -1
        self._e_i[i, _s.EI_NOCC] = n
        self._olive[i, :n] = np.arange(n)
        self._e_i[i, _s.EI_NLIVE] = n
        _k.recount(i, self._params, self._pool_args, self._st_args)

    def alert(self, i: int, *, at: float | None = None) -> None:
        """Make every occupant of env ``i`` who has had no cue respond as to the alarm, ``at``
        seconds into the episode (default: now): a scenario set-up that skips the waiting."""
        cfg = self.config
        step = int(self._e_i[i, _s.EI_STEP]) if at is None else int(round(at / cfg.dt))
        n = int(self._e_i[i, _s.EI_NOCC])
        never = self._oreact[i, :n] >= _s.REACT_NEVER
        pre = np.round(cfg.premove_alarm * self._oflt[i, :n, _s.OF_PRE] / cfg.dt).astype(np.int64)
        self._oreact[i, :n] = np.where(never, step + pre, self._oreact[i, :n])
        self._oint[i, :n, _s.OI_CUE] = np.where(never, _s.CUE_ALARM, self._oint[i, :n, _s.OI_CUE])


def run_episodes(
    world: World | Sequence[World],
    shooter,
    *,
    n_runs: int,
    seed: int,
    config: SimConfig | None = None,
    n_envs: int | None = None,
    first_run: int = 0,
    parallel: bool | None = None,
    trajectories: int = 0,
    label: str | None = None,
    progress: Callable[[float], None] | None = None,
) -> list[EpisodeRecord]:
    """Run exactly ``n_runs`` episodes (indices ``first_run...``) and return their records in order.

    Args:
        world: one ``(Grid, NavFields)`` or several (each episode draws one).
        shooter: a :class:`~asi_design.shooters.Shooter` (``asi_design.shooters.get_shooter("greedy")``):
            anything with ``act(obs, state)``; the simulator knows no policy by name. One whose
            ``present`` attribute is ``False`` (``get_shooter("none")``) runs the episodes with
            ``SimConfig.shooter_present`` false: nobody shoots.
        n_envs: batch width; defaults to ``min(n_runs, 320)``. Records do not depend on it.
        parallel: force the threaded (or serial) kernel; ``None`` decides by batch width.
        trajectories: record occupants' positions and states in the runs with index below this
            (their records' ``occupant_trajectory``); changes no other number.
        label: how errors name the shooter (``plugin 'asi_extra' (asi-extra 0.1.0) shooter
            'camper'``, as :func:`asi_design.shooters.shooter_label` gives it); default
            ``shooter <its class name>``.
        progress: called about 50 times an incident with the runs done so far, as a float: the
            finished ones plus each running one's share of the time cap (episodes of one batch
            mostly end together, at the responders' arrival, so finished runs alone would jump
            from 0 to all). Changes no number.

    Raises:
        PluginError: the shooter has no ``act``, its ``reset`` or ``act`` raised (other than an
            :class:`~asi_design.core.errors.AsiDesignError`, which passes on), or ``act``
            returned actions :func:`checked_actions` refuses; one line naming ``label``.
    """
    if n_runs < 0:
        raise SimulationError(f"n_runs must be >= 0, got {n_runs}")
    if n_runs == 0:
        return []
    if isinstance(shooter, str):
        raise SimulationError(
            f"run_episodes takes a shooter object, not the name {shooter!r}: "
            f"use asi_design.shooters.get_shooter({shooter!r})"
        )
    who = label or f"shooter {type(shooter).__name__}"
    act = getattr(shooter, "act", None)
    if not callable(act):
        raise PluginError(f"{who}: {type(shooter).__name__} has no act(obs, state) method")
    cfg = config or SimConfig()
    if getattr(shooter, "present", True) is False and cfg.shooter_present:
        cfg = cfg.replace(shooter_present=False)  # --shooter none: nobody in the building shoots
    E = int(n_envs or min(n_runs, 320))
    sim = Simulator(
        world,
        config=cfg,
        n_envs=min(E, n_runs),
        seed=seed,
        max_episodes=n_runs,
        first_episode=first_run,
        parallel=parallel,
        trajectories=trajectories,
    )
    obs = sim.reset()
    records: list[EpisodeRecord] = []
    if hasattr(shooter, "reset"):
        _call(who, "reset()", shooter.reset, sim.n_envs)
    guard = (cfg.cap_steps + 2) * (n_runs // sim.n_envs + 2)
    n_envs, state = sim.n_envs, sim.policy_state
    every, step, shown = max(1, cfg.cap_steps // 50), 0, 0.0
    while sim.alive.any():
        if progress is not None and step % every == 0:
            running = int(sim.alive.sum())
            shown = max(
                shown, min(float(n_runs), len(records) + running * min(1.0, (step % cfg.cap_steps) / cfg.cap_steps))
            )
            progress(shown)
        step += 1
        actions = _call(who, "act()", act, obs, state)
        try:
            a = checked_actions(actions, n_envs)
        except ValueError as exc:
            raise PluginError(f"{who}: act() returned {exc}") from None
        obs, *_ = sim._advance(a)
        records.extend(sim.pop_records())
        guard -= 1
        if guard < 0:  # pragma: no cover - the time cap makes this unreachable
            raise SimulationError("episodes did not finish within the time cap")
    records.sort(key=lambda r: r.run_index)
    return records


def _call(who: str, what: str, fn: Any, *args: Any) -> Any:
    """``fn(*args)``, a shooter's code: what it raises, short of an AsiDesignError, becomes a PluginError naming it."""
    try:
        return fn(*args)
    except AsiDesignError:
        raise
    except (Exception, SystemExit) as exc:  # a plugin calling sys.exit() must not end the command
        raise PluginError.failed(who, what, exc) from exc
