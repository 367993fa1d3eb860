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

Training (:class:`asi_design.policy.vecenv.MemoryVecEnv`) and evaluation
(:class:`asi_design.shooters.ppo.PPOShooter` with a model whose metadata has ``memory_map``)
call the same :meth:`VisitMemory.features` at the same moment (each observation, after the
step it follows), so the policy sees in a design exactly what it learned on.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from asi_design.sim.config import RAY_VALUES

__all__ = ["MemoryMap", "VisitMemory", "SIGHT_VALUES"]

SIGHT_VALUES = 5  # ahead, right, distance, freshness, remembered


@dataclass(frozen=True, kw_only=True)
class MemoryMap:
    """The memory's shape: ``size`` x ``size`` cells of ``cell`` metres, forgotten over ``fade`` seconds.

    ``visits`` turns the visit map on (models before the sight memory have no such key: on),
    ``sight`` the last-sighting values (see the module docstring).
    """

    size: int = 5
    cell: float = 3.0
    fade: float = 60.0
    extent: int = 128  # grid cells per side the visits are kept on (128 x 3 m: floors up to 384 m across)
    visits: bool = True
    sight: bool = False
    sight_range: float = 20.0
    sight_fade: float = 30.0

    def __post_init__(self) -> None:
        if self.size < 1 or self.size % 2 == 0:
            raise ValueError(f"memory map size must be odd and >= 1, got {self.size}")
        if not (self.cell > 0 and self.fade > 0 and self.extent >= 1 and self.sight_range > 0 and self.sight_fade > 0):
            raise ValueError("memory map cell, fade, extent, sight range and sight fade must be positive")
        if not (self.visits or self.sight):
            raise ValueError("a memory map remembers visits, sightings or both")

    @property
    def dim(self) -> int:
        return self.size * self.size * bool(self.visits) + SIGHT_VALUES * bool(self.sight)

    @property
    def low(self) -> np.ndarray:
        """Lower bounds of the features (the sight's ahead/right values can be negative)."""
        low = np.zeros(self.dim, np.float32)
        if self.sight:
            low[self.dim - SIGHT_VALUES:self.dim - SIGHT_VALUES + 2] = -1.0
        return low

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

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

    def features(self, world, step: np.ndarray, obs: np.ndarray | None = None) -> np.ndarray:
        """Float32 ``(n_envs, dim)`` for the state ``world`` (a ``WorldView``) at ``step`` (per env).

        Clears an env's memory where its episode begins (``step == 0``), marks the shooter's cell
        with ``step``, then reads the patch around it; with ``sight``, ``obs`` (the sensor's
        observation of this state) updates the last sighting first.
        """
        spec = self.spec
        step = np.asarray(step, np.int64)
        new = step == 0
        if new.any():
            self.last[new] = -1
            self.seen_step[new] = -1
        parts = []
        if spec.visits:
            parts.append(self._visits(world, step))
        if spec.sight:
            if obs is None:
                raise ValueError("the sight memory needs the sensor's observation")
            parts.append(self._sight(world, step, np.asarray(obs)))
        return parts[0] if len(parts) == 1 else np.concatenate(parts, axis=1)

    def _sight(self, world, step: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """The last-sighting values (module docstring), after folding this observation in."""
        spec = self.spec
        cfg = world.config
        angles, ray_len, n_rays = np.radians(np.asarray(cfg.ray_angles_deg, float)), float(cfg.ray_length), cfg.n_rays
        x, y, h = world.shooter[:, 0], world.shooter[:, 1], world.shooter[:, 2]
        rays = obs[:, :n_rays * RAY_VALUES].reshape(len(obs), n_rays, RAY_VALUES)
        hit = rays[:, :, 2] > 0.5
        dist = np.where(hit, rays[:, :, 4] * ray_len, np.inf)
        k = dist.argmin(axis=1)
        envs = np.arange(self.n_envs)
        seen = hit[envs, k]
        d = dist[envs, k]
        a = h + angles[k]
        if seen.any():
            self.seen_xy[seen, 0] = x[seen] + d[seen] * np.cos(a[seen])
            self.seen_xy[seen, 1] = y[seen] + d[seen] * np.sin(a[seen])
            self.seen_step[seen] = step[seen]
        harmed = (obs[:, n_rays * RAY_VALUES] == 0.0) & (step > 0) & ~seen  # time since the last harm is 0
        self.seen_step[harmed] = -1
        have = self.seen_step >= 0
        dx, dy = self.seen_xy[:, 0] - x, self.seen_xy[:, 1] - y
        cos, sin = np.cos(h), np.sin(h)
        out = np.zeros((self.n_envs, SIGHT_VALUES))
        r = spec.sight_range
        out[:, 0] = np.clip((dx * cos + dy * sin) / r, -1.0, 1.0)
        out[:, 1] = np.clip((dx * sin - dy * cos) / r, -1.0, 1.0)
        out[:, 2] = np.minimum(np.hypot(dx, dy) / r, 1.0)
        age = (step - self.seen_step) * float(cfg.dt)
        out[:, 3] = np.maximum(0.0, 1.0 - age / spec.sight_fade)
        out[:, 4] = 1.0
        out[~have] = 0.0
        return out.astype(np.float32)

    def _visits(self, world, step: np.ndarray) -> np.ndarray:
        """The visit patch (module docstring), after marking the shooter's cell."""
        spec = self.spec
        x, y, h = world.shooter[:, 0], world.shooter[:, 1], world.shooter[:, 2]
        origin = world.pool.lay_f[world.layout]
        x0, y0 = origin[:, 1], origin[:, 2]
        envs = np.arange(self.n_envs)
        gx = np.floor((x - x0) / spec.cell).astype(np.int64)
        gy = np.floor((y - y0) / spec.cell).astype(np.int64)
        inside = (gx >= 0) & (gx < spec.extent) & (gy >= 0) & (gy < spec.extent)
        self.last[envs[inside], gy[inside], gx[inside]] = step[inside]
        cos, sin = np.cos(h)[:, None], np.sin(h)[:, None]
        px = x[:, None] + self._ahead * cos + self._right * sin  # right of heading h is (sin h, -cos h)
        py = y[:, None] + self._ahead * sin - self._right * cos
        cx = np.floor((px - x0[:, None]) / spec.cell).astype(np.int64)
        cy = np.floor((py - y0[:, None]) / spec.cell).astype(np.int64)
        ok = (cx >= 0) & (cx < spec.extent) & (cy >= 0) & (cy < spec.extent)
        seen = np.where(ok, self.last[envs[:, None], np.clip(cy, 0, spec.extent - 1), np.clip(cx, 0, spec.extent - 1)],
                        -1)
        fade_steps = spec.fade / float(world.config.dt)
        age = (step[:, None] - seen).astype(np.float64)
        out = np.where(seen >= 0, np.maximum(0.0, 1.0 - age / fade_steps), 0.0)
        return out.astype(np.float32)

