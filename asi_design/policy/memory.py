"""A shooter's memory: where it has been (an egocentric visit map) and where it last saw someone.

The ray sensor says what the shooter sees now; in a building of many similar rooms it cannot
tell a room it searched a minute ago from one it never entered. :class:`VisitMemory` keeps, per
environment, the last step at which the shooter stood in each cell of a coarse grid laid over
the layout (``MemoryMap.cell`` metres), and gives the policy a ``size`` x ``size`` patch of that
grid centred on the shooter and turned with its heading (rows ahead to behind, columns left to
right): 1 where it stands now, fading linearly to 0 over ``fade`` seconds, 0 where it has not
been (or outside the layout). The features depend only on the shooter's own past positions,
which a real attacker remembers.

With ``MemoryMap.sight`` the memory also keeps where the shooter last *saw* an occupant (the
nearest ray hit, placed on the floor from the shooter's pose at that moment) and gives five more
values: that point ahead of and to the right of the shooter now (``sight_range`` metres = 1,
clipped to [-1, 1]), its distance (same scale, clipped to 1), how fresh it is (1 when seen this
step, 0 after ``sight_fade`` seconds) and 1 while such a point is remembered. A harm with nobody
in sight forgets the point (whoever was seen there has most likely just been harmed). Only what
the ray sensor reported goes in: the shooter never learns of an occupant it did not see.
With ``MemoryMap.sight_walk`` the two direction values aim along the walk to that point where a
counter or a desk blocks the straight line (:mod:`asi_design.policy.sight_walk`); their length
stays the straight distance's. With ``MemoryMap.ray_walk`` a ray that sees a person the shooter
cannot walk to in a straight line (a counter or a locked door between them) reads, in the
network's input, as the furniture in the way (:mod:`asi_design.policy.ray_walk`); the memory
reads the sensor as it was.

With ``MemoryMap.stairs`` (on a building of several storeys) nine more values say where the
stairs are, as an attacker who knows the building knows (:mod:`asi_design.world.stair_sense`):
for the nearest way up on its storey or flight, the direction of the first step of the shortest
walk there (ahead and right, a unit vector), the walking distance (``stair_range`` metres = 1,
clipped to 1) and 1 where there is one; the same four for the nearest way down; then its storey
as a fraction of the building's height. On a plan of one storey all nine are 0, so a model whose
weights for them are the only ones trained on buildings plays one-storey plans exactly as the
model it started from (:func:`asi_design.policy.warm_start.warm_start`, ``tune="new-inputs"``).

With ``MemoryMap.rooms`` nine more values, last, say what an insider knows
(:mod:`asi_design.policy.room_memory`): where the two rooms with the most people at the start
per second of walking lie (the next leg of the walk, its length, the people they held) among
those the shooter has not entered, and the share of the starting occupants left in such rooms.

Training (:class:`asi_design.policy.vecenv.MemoryVecEnv`) and evaluation
(:class:`asi_design.shooters.ppo.PPOShooter` with a model whose metadata has ``memory_map``)
compute the same features at the same moment (each observation, after the step it follows;
:meth:`VisitMemory.features`, or :meth:`VisitMemory.features_into` writing them into the
network's input), so the policy sees in a design exactly what it learned on.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, NamedTuple
from weakref import WeakKeyDictionary

import numpy as np
from numba import njit

from asi_design.policy.ray_walk import walk_rays
from asi_design.policy.room_memory import ROOM_VALUES, RoomMemory
from asi_design.policy.sight_walk import WALK_LOOK, WALK_REACH, WalkScratch, kept_aim
from asi_design.sim.config import RAY_VALUES
from asi_design.sim.pool import LF_CELL, LF_X0, LF_Y0, LI_CELL_OFF, LI_NX, LI_NY
from asi_design.sim.straight import clearance
from asi_design.world.stair_sense import stair_sense

__all__ = ["ROOM_VALUES", "SIGHT_VALUES", "STAIR_VALUES", "MemoryMap", "VisitMemory"]

SIGHT_VALUES = 5  # ahead, right, distance, freshness, remembered
STAIR_VALUES = 9  # up: ahead, right, distance, known; down: the same four; storey fraction


@dataclass(frozen=True, kw_only=True)
class MemoryMap:
    """The memory's shape: ``size`` x ``size`` cells of ``cell`` metres, forgotten over ``fade`` seconds.

    ``visits`` turns the visit map on (models before the sight memory have no such key: on),
    ``sight`` the last-sighting values, ``stairs`` the stair values, ``rooms`` the room values
    (see the module docstring); ``room_portals`` aims the room values' directions along the
    walk's openings (:class:`~asi_design.policy.room_memory.RoomMemory`; models before it have
    no such key: off), ``sight_walk`` the sighting's direction along the walk round furniture
    (:mod:`~asi_design.policy.sight_walk`; off for models before it), ``ray_walk`` the network's
    rays at the furniture in front of a person it cannot walk to (:mod:`~asi_design.policy.ray_walk`;
    off for models before it), ``furniture_rays`` every ray so, at the furniture in its way
    (off for models before it).
    """

    size: int = 5
    cell: float = 3.0
    fade: float = 60.0
    extent: int = 128  # grid cells per side the visits are kept on (128 x 3 m: floors up to 384 m across)
    visits: bool = True
    sight: bool = False
    sight_range: float = 20.0
    sight_fade: float = 30.0
    stairs: bool = False
    stair_range: float = 50.0
    rooms: bool = False
    room_range: float = 50.0
    room_portals: bool = False
    sight_walk: bool = False
    ray_walk: bool = False
    furniture_rays: bool = False

    def __post_init__(self) -> None:
        if self.size < 1 or self.size % 2 == 0:
            raise ValueError(f"memory map size must be odd and >= 1, got {self.size}")
        if not (
            self.cell > 0
            and self.fade > 0
            and self.extent >= 1
            and self.sight_range > 0
            and self.sight_fade > 0
            and self.stair_range > 0
            and self.room_range > 0
        ):
            raise ValueError(
                "memory map cell, fade, extent, sight range, sight fade, stair range and room range must be positive"
            )
        if not (self.visits or self.sight or self.stairs or self.rooms):
            raise ValueError("a memory map remembers visits, sightings, stairs, rooms or some of them")
        if self.room_portals and not self.rooms:
            raise ValueError("room portals aim the room values: they need the rooms")
        if self.sight_walk and not self.sight:
            raise ValueError("the sight walk aims the sighting's direction: it needs the sight memory")
        if self.ray_walk and not self.sight:
            raise ValueError("the ray walk reads the rays beside the sighting: it needs the sight memory")
        if self.furniture_rays and not self.sight:
            raise ValueError("the furniture rays read the rays beside the sighting: they need the sight memory")

    @property
    def dim(self) -> int:
        return (
            self.size * self.size * bool(self.visits) + SIGHT_VALUES * bool(self.sight) + self.stair_dim + self.room_dim
        )

    @property
    def stair_dim(self) -> int:
        """The stair values' count (0 without them); they come after the sighting, before the rooms."""
        return STAIR_VALUES * bool(self.stairs)

    @property
    def room_dim(self) -> int:
        """The room values' count (0 without them); they come last."""
        return ROOM_VALUES * bool(self.rooms)

    def without_stairs(self) -> MemoryMap | None:
        """This memory less its stair values (None if nothing is left): what a model before them read."""
        if not (self.visits or self.sight or self.rooms):
            return None
        return dataclasses.replace(self, stairs=False)

    def without_rooms(self) -> MemoryMap | None:
        """This memory less its room values (None if nothing is left): what a model before them read."""
        if not (self.visits or self.sight or self.stairs):
            return None
        return dataclasses.replace(self, rooms=False, room_portals=False)

    def without_portals(self) -> MemoryMap:
        """This memory with its room directions aimed at the next node's point: what a model before the portals read."""
        return dataclasses.replace(self, room_portals=False)

    def without_sight_walk(self) -> MemoryMap:
        """This memory with the sighting's direction a straight line: what a model before the sight walk read."""
        return dataclasses.replace(self, sight_walk=False)

    def without_ray_walk(self) -> MemoryMap:
        """This memory with the rays as the sensor gives them: what a model before the ray walk read."""
        return dataclasses.replace(self, ray_walk=False)

    def without_furniture_rays(self) -> MemoryMap:
        """This memory with only the rays that hit a person walked (if any): what a model before the furniture rays read."""
        return dataclasses.replace(self, furniture_rays=False)

    @property
    def low(self) -> np.ndarray:
        """Lower bounds of the features (the ahead/right values of the sighting and the stairs can be negative)."""
        low = np.zeros(self.dim, np.float32)
        at = self.dim - self.room_dim - self.stair_dim
        if self.sight:
            low[at - SIGHT_VALUES : at - SIGHT_VALUES + 2] = -1.0
        for on, start in ((self.stairs, at), (self.rooms, self.dim - self.room_dim)):
            if on:  # two directions of (ahead, right) each
                low[start : start + 2] = -1.0
                low[start + 4 : start + 6] = -1.0
        return low

    def to_dict(self) -> dict[str, Any]:
        """The fields; a memory without stairs or rooms leaves their two out, as the models before them wrote it."""
        d = dataclasses.asdict(self)
        if not self.stairs:
            del d["stairs"], d["stair_range"]
        if not self.rooms:
            del d["rooms"], d["room_range"]
        if not self.room_portals:
            del d["room_portals"]
        if not self.sight_walk:
            del d["sight_walk"]
        if not self.ray_walk:
            del d["ray_walk"]
        if not self.furniture_rays:
            del d["furniture_rays"]
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> MemoryMap:
        return cls(**{f.name: d[f.name] for f in dataclasses.fields(cls) if f.name in d})


class VisitMemory:
    """The visit grids of ``n_envs`` environments and the features they give (see the module docstring)."""

    def __init__(self, spec: MemoryMap, n_envs: int):
        self.spec = spec
        self.n_envs = int(n_envs)
        extent = spec.extent if spec.visits else 1
        self.last = np.full((self.n_envs, extent, extent), -1, np.int32)  # steps: far below 2**31
        self.seen_xy = np.zeros((self.n_envs, 2))  # the last sighting's floor point
        self.seen_step = np.full(self.n_envs, -1, np.int64)  # its step, -1 when none is remembered
        c = spec.size // 2
        ahead, right = np.meshgrid(np.arange(c, -c - 1, -1), np.arange(-c, c + 1), indexing="ij")
        self._ahead = ahead.ravel() * spec.cell  # row 0 is the farthest ahead
        self._right = right.ravel() * spec.cell  # column 0 is the farthest to the left
        self._cfg: Any = None  # the config _cfg_args was read from
        self._cfg_args: tuple = ()
        self._scratch_pool: Any = None  # the pool the sight walk's work arrays were sized for
        self._scratch = _NO_SCRATCH
        self._rooms = RoomMemory(self.n_envs, spec.room_range, portals=spec.room_portals) if spec.rooms else None
        self._inputs = np.zeros((0, 0), np.float32)  # inputs(): the observation with the features after it
        self._rays = _Rays(0, RAY_VALUES, _NO_ANGLES, 0.0, 0.0)  # walk_rays_into(): set by _config_args

    def features(self, world, step: np.ndarray, obs: np.ndarray | None = None) -> np.ndarray:
        """Float32 ``(n_envs, dim)`` for the state ``world`` (a ``WorldView``) at ``step`` (per env).

        Clears an env's memory where its episode begins (``step == 0``), marks the shooter's cell
        with ``step``, then reads the patch around it; with ``sight``, ``obs`` (the sensor's
        observation of this state) updates the last sighting first.
        """
        out = np.zeros((self.n_envs, self.spec.dim), np.float32)
        self.features_into(world, step, obs, out)
        return out

    def features_into(self, world, step: np.ndarray, obs: np.ndarray | None, out: np.ndarray) -> None:
        """:meth:`features` written into ``out`` (float32 ``(n_envs, dim)``, a view into a wider array will do).

        One compiled call for the whole batch: the PPO shooter writes the memory straight into the
        columns of its network's input, next to the observation.
        """
        spec = self.spec
        if spec.sight and obs is None:
            raise ValueError("the sight memory needs the sensor's observation")
        pool = world.pool
        if spec.sight_walk:
            if self._scratch_pool is not pool:
                cells = int((pool.lay_i[:, LI_NY] * pool.lay_i[:, LI_NX]).max()) if len(pool.lay_i) else 1
                self._scratch = WalkScratch(cells, self.n_envs)
                self._scratch_pool = pool
            lay_i, flags, lock, scratch = pool.lay_i, pool.cell_flags, pool.cell_lock, self._scratch
            scratch.kept_step[np.asarray(step) == 0] = -1  # an episode begins: forget its last walk
        else:  # the straight line reads no grid (and a visits-only state may have none)
            lay_i, flags, lock, scratch = _NO_LAY_I, _NO_FLAGS, _NO_LOCK, _NO_SCRATCH
        _remember(
            self.last,
            self.seen_xy,
            self.seen_step,
            self._ahead,
            self._right,
            *self._config_args(world.config),
            np.asarray(world.shooter, np.float64),
            np.asarray(pool.lay_f, np.float64),
            np.asarray(world.layout, np.int64),
            np.asarray(step, np.int64),
            np.asarray(obs, np.float32) if spec.sight else _NO_OBS,
            bool(spec.sight_walk),
            (lay_i, flags, lock, scratch.kept, scratch.kept_step, scratch.work),
            out,
        )
        if spec.stairs:
            tables = _stair_tables(world.pool)
            _stairs_kernel(
                np.asarray(world.shooter, np.float64),
                np.asarray(world.layout, np.int64),
                np.asarray(world.pool.lay_f, np.float64),
                *tables,
                float(spec.stair_range),
                out[:, spec.dim - spec.room_dim - spec.stair_dim : spec.dim - spec.room_dim],
            )
        if self._rooms is not None:
            self._rooms.features_into(world, step, out[:, spec.dim - spec.room_dim :])

    def inputs(self, obs: np.ndarray, world, step: np.ndarray) -> np.ndarray:
        """A model's network input: ``obs`` with this memory's features after it (float32, one row per env).

        The PPO shooter and the imitation's student read the same; the array is reused from call
        to call, so copy what is kept.
        """
        n, d = obs.shape
        if self._inputs.shape != (n, d + self.spec.dim):
            self._inputs = np.zeros((n, d + self.spec.dim), np.float32)
        self._inputs[:, :d] = obs
        self.features_into(world, step, obs, self._inputs[:, d:])
        self.walk_rays_into(self._inputs, world, step)
        return self._inputs

    def walk_rays_into(self, x: np.ndarray, world, step: np.ndarray) -> int:
        """With ``ray_walk`` (or ``furniture_rays``), rewrite the rays at the start of ``x`` (the network's input, float32, one
        row per env) as :func:`~asi_design.policy.ray_walk.walk_rays` does; call it after the
        features, which read the sensor as it was. Returns how many rays it rewrote (0 without it)."""
        if not (self.spec.ray_walk or self.spec.furniture_rays):
            return 0
        pool = world.pool
        self._config_args(world.config)  # the ray geometry, kept with the sighting's (both need the sight memory)
        rays = self._rays
        return int(
            walk_rays(
                x,
                rays.n_rays,
                rays.ray_values,
                rays.angles,
                rays.ray_len,
                np.asarray(world.shooter, np.float64),
                np.asarray(world.layout, np.int64),
                pool.lay_i,
                np.asarray(pool.lay_f, np.float64),
                pool.cell_flags,
                pool.cell_lock,
                np.asarray(step, np.int64),
                rays.dt,
                bool(self.spec.furniture_rays),
                clearance(pool),
            )
        )

    def _config_args(self, cfg) -> tuple:
        """The kernel's arguments from the spec and ``cfg`` (the state's config), kept while ``cfg`` is the same."""
        if self._cfg is not cfg:
            spec = self.spec
            if spec.sight:
                angles = np.radians(np.asarray(cfg.ray_angles_deg, np.float64))
                ray_len, n_rays = float(cfg.ray_length), int(cfg.n_rays)
            else:  # a visits-only memory reads no sensor (and its state may have no ray geometry)
                angles, ray_len, n_rays = _NO_ANGLES, 0.0, 0
            self._cfg_args = (
                bool(spec.visits),
                bool(spec.sight),
                float(spec.cell),
                int(spec.extent),
                float(spec.fade) / float(cfg.dt),
                angles,
                ray_len,
                n_rays,
                RAY_VALUES,
                float(spec.sight_range),
                float(spec.sight_fade),
                float(cfg.dt),
            )
            self._rays = _Rays(n_rays, RAY_VALUES, angles, ray_len, float(cfg.dt))
            self._cfg = cfg
        return self._cfg_args


class _Rays(NamedTuple):
    """The ray geometry :func:`~asi_design.policy.ray_walk.walk_rays` reads, from the same config as the sighting's."""

    n_rays: int
    ray_values: int
    angles: np.ndarray
    ray_len: float
    dt: float


_TABLES: WeakKeyDictionary = WeakKeyDictionary()


def _stair_tables(pool) -> tuple[np.ndarray, ...]:
    """The stair fields of every layout of ``pool``, flat: offsets (-1 where none), widths, heights, up, down, storey."""
    try:
        return _TABLES[pool]
    except KeyError:
        pass
    n = len(pool.worlds)
    off = np.full(n, -1, np.int64)
    nx = np.zeros(n, np.int64)
    ny = np.zeros(n, np.int64)
    parts: list[list[np.ndarray]] = [[], [], []]
    at = 0
    for li, (grid, _nav) in enumerate(pool.worlds):
        sense = stair_sense(grid)
        if sense is None:
            continue
        off[li], (ny[li], nx[li]) = at, grid.shape
        for part, field in zip(parts, sense):
            part.append(np.asarray(field, np.float32).ravel())
        at += grid.shape[0] * grid.shape[1]
    flat = tuple(np.concatenate(p) if p else np.zeros(1, np.float32) for p in parts)
    out = (off, nx, ny, *flat)
    _TABLES[pool] = out
    return out


_NO_ANGLES = np.zeros(0, np.float64)
_NO_OBS = np.zeros((0, 0), np.float32)
_NO_LAY_I = np.zeros((1, 1), np.int64)
_NO_FLAGS = np.zeros(1, np.uint8)
_NO_LOCK = np.zeros(1, np.float32)
_NO_SCRATCH = WalkScratch(1)


@njit(cache=True, nogil=True)
def _remember(
    last,
    seen_xy,
    seen_step,
    ahead,
    right,
    visits,
    sight,
    cell,
    extent,
    fade_steps,
    angles,
    ray_len,
    n_rays,
    ray_values,
    sight_range,
    sight_fade,
    dt,
    shooter,
    lay_f,
    layout,
    step,
    obs,
    walk,
    walk_args,
    out,
):  # pragma: no cover
    """:meth:`VisitMemory.features_into` in one call: clear new episodes, then the visit patch, then the sighting."""
    n = out.shape[0]
    for e in range(n):
        if step[e] == 0:
            last[e, :, :] = -1
            seen_step[e] = -1
        for j in range(out.shape[1]):
            out[e, j] = 0.0
    col = 0
    if visits:
        x0 = np.empty(n)
        y0 = np.empty(n)
        for e in range(n):
            x0[e] = lay_f[layout[e], LF_X0]
            y0[e] = lay_f[layout[e], LF_Y0]
        col = ahead.shape[0]
        _visits_kernel(last, shooter, x0, y0, step, ahead, right, cell, extent, fade_steps, out[:, :col])
    if sight:
        _sight_kernel(
            angles,
            ray_len,
            n_rays,
            ray_values,
            shooter,
            obs,
            step,
            seen_xy,
            seen_step,
            sight_range,
            sight_fade,
            dt,
            walk,
            layout,
            lay_f,
            walk_args,
            out[:, col : col + SIGHT_VALUES],
        )


# The two kernels compute what the numpy expressions of the first version did, operation for
# operation (tests/policy/test_memory.py keeps that version as the reference): the ray distance
# in float32 (a float32 observation times the ray length), the rest in float64, the result
# rounded to float32. A kernel per env loop is 20-40 times faster than those expressions at
# 100 envs (0.5 ms a step against 0.02), which is most of what a memory costs an evaluation.


@njit(cache=True, nogil=True)
def _sight_kernel(
    angles,
    ray_len,
    n_rays,
    ray_values,
    shooter,
    obs,
    step,
    seen_xy,
    seen_step,
    sight_range,
    sight_fade,
    dt,
    walk,
    layout,
    lay_f,
    walk_args,
    out,
):  # pragma: no cover - compiled
    lay_i, flags, lock, kept, kept_step, work = walk_args
    length = np.float32(ray_len)
    for e in range(obs.shape[0]):
        x, y, h = shooter[e, 0], shooter[e, 1], shooter[e, 2]
        k = 0
        best = np.float32(np.inf)
        for r in range(n_rays):
            if obs[e, r * ray_values + 2] > 0.5:
                d = obs[e, r * ray_values + 4] * length
                if d < best:
                    best, k = d, r
        seen = obs[e, k * ray_values + 2] > 0.5
        if seen:
            a = h + angles[k]
            seen_xy[e, 0] = x + np.float64(best) * np.cos(a)
            seen_xy[e, 1] = y + np.float64(best) * np.sin(a)
            seen_step[e] = step[e]
        elif obs[e, n_rays * ray_values] == 0.0 and step[e] > 0:  # harmed someone it no longer sees
            seen_step[e] = -1
        if seen_step[e] < 0:
            continue  # nothing remembered: zeros
        dx, dy = seen_xy[e, 0] - x, seen_xy[e, 1] - y
        dist = np.hypot(dx, dy)
        if walk and dist > 0.0:  # the same length, along the walk's first straight leg
            li = layout[e]
            cell = lay_f[li, LF_CELL]
            ax, ay = kept_aim(
                e,
                x,
                y,
                seen_xy[e, 0],
                seen_xy[e, 1],
                step[e],
                dt,
                kept,
                kept_step,
                flags,
                lock,
                lay_i[li, LI_CELL_OFF],
                lay_i[li, LI_NY],
                lay_i[li, LI_NX],
                cell,
                lay_f[li, LF_X0],
                lay_f[li, LF_Y0],
                np.float64(step[e]) * dt,
                np.int64(np.ceil(WALK_REACH / cell)),
                WALK_LOOK / cell,
                work,
            )
            norm = np.hypot(ax - x, ay - y)
            if norm > 0.0:
                dx, dy = (ax - x) / norm * dist, (ay - y) / norm * dist
        c, s = np.cos(h), np.sin(h)
        out[e, 0] = min(max((dx * c + dy * s) / sight_range, -1.0), 1.0)
        out[e, 1] = min(max((dx * s - dy * c) / sight_range, -1.0), 1.0)
        out[e, 2] = min(dist / sight_range, 1.0)
        age = np.float64(step[e] - seen_step[e]) * dt
        out[e, 3] = max(0.0, 1.0 - age / sight_fade)
        out[e, 4] = 1.0


@njit(cache=True, nogil=True)
def _visits_kernel(last, shooter, x0, y0, step, ahead, right, cell, extent, fade_steps, out):  # pragma: no cover
    # In three passes over the envs (where the cells are, what the grids hold there, the
    # features), so that the reads of the grids (extent x extent steps per env, out of the cache
    # after a simulator step) run together in a tight loop instead of each env's arithmetic apart.
    n, size = shooter.shape[0], ahead.shape[0]
    at = np.empty((n, size), np.int64)  # each patch cell's index in its env's grid, -1 outside the layout
    for e in range(n):
        x, y, h = shooter[e, 0], shooter[e, 1], shooter[e, 2]
        gx = np.int64(np.floor((x - x0[e]) / cell))
        gy = np.int64(np.floor((y - y0[e]) / cell))
        if 0 <= gx < extent and 0 <= gy < extent:
            last[e, gy, gx] = step[e]
        c, s = np.cos(h), np.sin(h)
        for j in range(size):
            px = x + ahead[j] * c + right[j] * s  # right of heading h is (sin h, -cos h)
            py = y + ahead[j] * s - right[j] * c
            cx = np.int64(np.floor((px - x0[e]) / cell))
            cy = np.int64(np.floor((py - y0[e]) / cell))
            at[e, j] = cy * extent + cx if 0 <= cx < extent and 0 <= cy < extent else -1
    grids = last.reshape((n, last.shape[1] * last.shape[2]))
    for e in range(n):
        for j in range(size):
            if at[e, j] >= 0:
                at[e, j] = grids[e, at[e, j]]  # now the step it was last visited, -1 for never
    for e in range(n):
        for j in range(size):
            if at[e, j] >= 0:
                age = np.float64(step[e] - at[e, j])
                out[e, j] = max(0.0, 1.0 - age / fade_steps)


_NEIGHBOURS = np.array([(0, 0), (0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1)], np.int64)


@njit(cache=True, nogil=True)
def _stairs_kernel(shooter, layout, lay_f, off, nxs, nys, up, down, storey, stair_range, out):  # pragma: no cover
    # Per env: the shooter's cell, then for up and down the neighbour (or the cell itself) of
    # least distance: the first step of the shortest walk, turned into the shooter's frame.
    for e in range(shooter.shape[0]):
        for j in range(out.shape[1]):
            out[e, j] = 0.0
        li = layout[e]
        o = off[li]
        if o < 0:
            continue  # one storey: all zeros
        nx, ny = nxs[li], nys[li]
        cell = lay_f[li, LF_CELL]
        x, y, h = shooter[e, 0], shooter[e, 1], shooter[e, 2]
        col = np.int64(np.floor((x - lay_f[li, LF_X0]) / cell))
        row = np.int64(np.floor((y - lay_f[li, LF_Y0]) / cell))
        if not (0 <= row < ny and 0 <= col < nx):
            continue
        c, s = np.cos(h), np.sin(h)
        for k in range(2):
            field = up if k == 0 else down
            best = np.inf
            bdr, bdc = 0, 0
            for n in range(_NEIGHBOURS.shape[0]):
                r2, c2 = row + _NEIGHBOURS[n, 0], col + _NEIGHBOURS[n, 1]
                if 0 <= r2 < ny and 0 <= c2 < nx:
                    d = np.float64(field[o + r2 * nx + c2])
                    if d < best:
                        best, bdr, bdc = d, _NEIGHBOURS[n, 0], _NEIGHBOURS[n, 1]
            if not np.isfinite(best):
                continue
            norm = np.hypot(bdr, bdc)
            if norm > 0:
                dx, dy = bdc / norm, bdr / norm
                out[e, 4 * k] = dx * c + dy * s
                out[e, 4 * k + 1] = dx * s - dy * c
            here = np.float64(field[o + row * nx + col])
            out[e, 4 * k + 2] = min((here if np.isfinite(here) else best) / stair_range, 1.0)
            out[e, 4 * k + 3] = 1.0
        out[e, 8] = storey[o + row * nx + col]
