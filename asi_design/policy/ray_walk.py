"""The rays as a walk sees them: a person seen over furniture shows as the furniture in the way.

The ray sensor stops at what blocks sight, so a ray reports an occupant across a counter, a row
of tables or a locked glass door as it reports one in the open. A policy that learned "walk at
whom a ray sees" walks into the counter and keeps pushing: counted run by run, that is where the
learned shooter stays pinned most (docs/shooter.md, "What the runs show"). The sight memory
already aims its direction along the walk round the furniture (:mod:`asi_design.policy.sight_walk`),
but the rays still point straight at the person, and the policy follows the rays.

With ``MemoryMap.ray_walk`` the network reads each ray that hit an occupant as
:func:`walk_rays` rewrites it: where the straight walk from the shooter to that hit enters a
cell the shooter may not enter (the rule of :mod:`asi_design.sim.straight`: ``F_SHOOTER``,
a door locked by now, or a corner cut) before the hit's own cell, the ray reads as an interior
wall at that cell's distance instead. The memory reads the sensor first, so the sighting is
remembered as before, and the simulation's harm does not read the network's input at all: the
shooter still sees the person; only the policy's picture of where it can walk changes. It reads
the plan and the rays only, as the sight walk does.

With ``MemoryMap.furniture_rays`` every ray reads so, not only those that hit a person: a ray that
passes over a desk or a counter before the wall it hit (or before its end, where it hit nothing)
reads as an interior wall at the furniture. The rays see over such furniture, so without it the
policy's only sign of a desk in its way is the bump flag.

>>> from asi_design.policy.memory import MemoryMap
>>> MemoryMap(sight=True, ray_walk=True).ray_walk
True
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from asi_design.sim.pool import LF_CELL, LF_X0, LF_Y0, LI_CELL_OFF, LI_NX, LI_NY
from asi_design.sim.straight import first_blocked_clear

__all__ = ["walk_rays"]

_SPACING = 0.2  # cells between the samples along a ray (the corner rule holds at <= 1)
_NEAR = 0.5  # cells short of the hit a block may lie and still be the occupant's own footing


@njit(cache=True, nogil=True)
def walk_rays(
    obs, n_rays, ray_values, angles, ray_len, shooter, layout, lay_i, lay_f, flags, lock, step, dt, every, clear
):
    """Rewrite in place the occupant rays of ``obs`` (float32 ``(E, >= n_rays * ray_values)``, the
    network's input) whose straight walk is blocked, as interior-wall hits where it is blocked;
    with ``every``, every ray (a miss is walked to its full length). ``clear`` is the pool's
    :func:`~asi_design.sim.straight.clearance` (the same answers, fewer samples asked), or a
    one-element array for none.

    Per ray the values are the sensor's (:data:`asi_design.sim.config.RAY_VALUES`): one-hot
    exterior wall, interior wall, occupant, then the miss flag and the distance / ``ray_len``.
    Returns how many rays were rewritten (the tests read it).
    """
    rewritten = 0
    for e in range(obs.shape[0]):
        x, y, h = shooter[e, 0], shooter[e, 1], shooter[e, 2]
        li = layout[e]
        cell = lay_f[li, LF_CELL]
        x0, y0 = lay_f[li, LF_X0], lay_f[li, LF_Y0]
        off, ny, nx = lay_i[li, LI_CELL_OFF], lay_i[li, LI_NY], lay_i[li, LI_NX]
        t = np.float64(step[e]) * dt
        for k in range(n_rays):
            b = k * ray_values
            if not every and obs[e, b + 2] < 0.5:
                continue
            d = np.float64(obs[e, b + 4]) * ray_len
            a = h + angles[k]
            n = int(math.ceil(d / (_SPACING * cell))) + 1
            i = first_blocked_clear(
                x, y, math.cos(a) * d, math.sin(a) * d, n, flags, lock, off, ny, nx, cell, x0, y0, t, clear
            )
            at = d * i / n
            if i == 0 or at >= d - _NEAR * cell:
                continue
            obs[e, b] = 0.0
            obs[e, b + 1] = 1.0
            obs[e, b + 2] = 0.0
            obs[e, b + 3] = 0.0
            obs[e, b + 4] = min(at / ray_len, 1.0)
            rewritten += 1
    return rewritten
