"""A shooter's memory of where it has been: an egocentric map of how recently it stood there.

The ray sensor says what the shooter sees now; in a building of many similar rooms it cannot
tell a room it searched a minute ago from one it never entered. :class:`VisitMemory` keeps, per
environment, the last step at which the shooter stood in each cell of a coarse grid laid over
the layout (``MemoryMap.cell`` metres), and gives the policy a ``size`` x ``size`` patch of that
grid centred on the shooter and turned with its heading (rows ahead to behind, columns left to
right): 1 where it stands now, fading linearly to 0 over ``fade`` seconds, 0 where it has not
been (or outside the layout). The features depend only on the shooter's own past positions,
which a real attacker remembers; nothing about occupants goes in.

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

__all__ = ["MemoryMap", "VisitMemory"]


@dataclass(frozen=True, kw_only=True)
class MemoryMap:
    """The memory's shape: ``size`` x ``size`` cells of ``cell`` metres, forgotten over ``fade`` seconds."""

    size: int = 5
    cell: float = 3.0
    fade: float = 60.0
    extent: int = 128  # grid cells per side the visits are kept on (128 x 3 m: floors up to 384 m across)

    def __post_init__(self) -> None:
        if self.size < 1 or self.size % 2 == 0:
            raise ValueError(f"memory map size must be odd and >= 1, got {self.size}")
        if not (self.cell > 0 and self.fade > 0 and self.extent >= 1):
            raise ValueError("memory map cell, fade and extent must be positive")

    @property
    def dim(self) -> int:
        return self.size * self.size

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
        self.last = np.full((self.n_envs, spec.extent, spec.extent), -1, np.int32)  # steps: far below 2**31
        c = spec.size // 2
        ahead, right = np.meshgrid(np.arange(c, -c - 1, -1), np.arange(-c, c + 1), indexing="ij")
        self._ahead = ahead.ravel() * spec.cell  # row 0 is the farthest ahead
        self._right = right.ravel() * spec.cell  # column 0 is the farthest to the left

    def features(self, world, step: np.ndarray) -> np.ndarray:
        """Float32 ``(n_envs, size * size)`` for the state ``world`` (a ``WorldView``) at ``step`` (per env).

        Clears an env's grid where its episode begins (``step == 0``), marks the shooter's cell
        with ``step``, then reads the patch around it.
        """
        spec = self.spec
        step = np.asarray(step, np.int64)
        new = step == 0
        if new.any():
            self.last[new] = -1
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

