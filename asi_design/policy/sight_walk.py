"""The walk to the last sighting: where the learned shooter's sight values point when furniture is in the way.

The sight memory (:mod:`asi_design.policy.memory`, ``MemoryMap.sight``) gives the policy the
straight line to the occupant it last saw. The rays see over counters, desks and shelves that
the shooter cannot walk through (they block the shooter but not sight), and a policy that
steers along that line walks into them and stays there: on the hand-drawn clinic about two
runs in three ended with the shooter pinned for the last two thirds of the incident against a
counter, the last sighting remembered and its straight line blocked at almost every one of
those steps. An attacker walks round the counter.

With ``MemoryMap.sight_walk`` the sighting's direction aims along the walk instead: where the
straight line to the sighting is blocked, :func:`sight_aim` finds the shortest walk there on
the shooter's own grid (A* over the cells it may enter, eight neighbours with the corner rule
of :mod:`asi_design.sim.straight`, inside a box round the two points widened by
:data:`WALK_REACH` metres) and aims at the farthest cell of its first :data:`WALK_LOOK` metres
that the shooter can walk to in a straight line. Where the line is clear, or no walk is found
in the box, the aim is the sighting itself, as before. It reads only the plan and what the
rays reported: the walk is the one an attacker standing there would see.

A search costs tens of microseconds, against about one for the straight line, and a pinned
shooter asks every step. :func:`kept_aim` keeps each env's last answer for up to
:data:`KEEP_S` seconds while the sighting stays within :data:`KEEP_M` metres of the one it
was found for and the aim is still a straight walk away (and not reached), so most blocked
steps cost one straight-line check.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from asi_design.sim.straight import free, segment_clear

__all__ = ["KEEP_M", "KEEP_S", "WALK_LOOK", "WALK_REACH", "WalkScratch", "kept_aim", "sight_aim"]

WALK_REACH = 8.0  # metres the walk may bend out of the box round the shooter and the sighting
WALK_LOOK = 8.0  # metres of the walk's start the aim looks along for the farthest straight walk
KEEP_S = 1.0  # seconds an env keeps the aim a search found
KEEP_M = 0.5  # metres the sighting may move before the walk is searched again
_SPACING = 0.5  # cells between the samples of a straight walk (the corner rule holds at <= 1)
_DR = np.array([0, 1, 0, -1, 1, 1, -1, -1], np.int64)
_DC = np.array([1, 0, -1, 0, 1, -1, 1, -1], np.int64)


class WalkScratch:
    """The search's work arrays, sized for the largest layout of a pool and reused from step to step,
    and each of ``n_envs`` envs' last answer (:func:`kept_aim`)."""

    def __init__(self, cells: int, n_envs: int = 1):
        n = max(1, int(cells))
        self.kept = np.zeros((max(1, int(n_envs)), 4), np.float64)  # aim x, y; the sighting it was found for
        self.kept_step = np.full(max(1, int(n_envs)), -1, np.int64)  # the step it was found at, -1: none
        self.mark = np.zeros(n, np.int32)  # the search that last touched a cell (``stamp``): no clearing per search
        self.g = np.zeros(n, np.float64)  # walk length so far, in cells
        self.parent = np.zeros(n, np.int64)
        self.heap_key = np.zeros(2 * n, np.float64)
        self.heap_cell = np.zeros(2 * n, np.int64)
        self.path = np.zeros(n, np.int64)
        self.stamp = np.zeros(1, np.int64)

    @property
    def work(self) -> tuple[np.ndarray, ...]:
        """The search's arrays as :func:`sight_aim` takes them (``work``)."""
        return (self.mark, self.g, self.parent, self.heap_key, self.heap_cell, self.path, self.stamp)


@njit(cache=True)
def kept_aim(
    e,
    x,
    y,
    sx,
    sy,
    step,
    dt,
    kept,
    kept_step,
    flags,
    lock,
    off,
    ny,
    nx,
    cell,
    x0,
    y0,
    t,
    reach,
    look,
    work,
):  # pragma: no cover - compiled
    """:func:`sight_aim` for env ``e`` at ``step``, its last answer kept while it holds (see the module docstring).

    ``kept`` (``(n_envs, 4)``: aim, sighting) and ``kept_step`` (-1: nothing kept) are the
    env's memory of its last search (the memory clears it where an episode begins).
    """
    if segment_clear(x, y, sx, sy, 0.0, flags, lock, off, ny, nx, cell, x0, y0, t, _SPACING):
        return sx, sy
    if (
        kept_step[e] >= 0
        and 0 <= (step - kept_step[e]) * dt < KEEP_S
        and math.hypot(sx - kept[e, 2], sy - kept[e, 3]) < KEEP_M
    ):
        ax, ay = kept[e, 0], kept[e, 1]
        if ax == kept[e, 2] and ay == kept[e, 3]:
            return sx, sy  # no walk was found for it: the straight line, without searching again
        if math.hypot(ax - x, ay - y) > cell and segment_clear(
            x, y, ax, ay, 0.0, flags, lock, off, ny, nx, cell, x0, y0, t, _SPACING
        ):
            return ax, ay
    ax, ay = _walk_aim(x, y, sx, sy, flags, lock, off, ny, nx, cell, x0, y0, t, reach, look, work)
    kept[e, 0], kept[e, 1], kept[e, 2], kept[e, 3] = ax, ay, sx, sy
    kept_step[e] = step
    return ax, ay


@njit(cache=True)
def sight_aim(x, y, sx, sy, flags, lock, off, ny, nx, cell, x0, y0, t, reach, look, work):  # pragma: no cover
    """The point the shooter at ``(x, y)`` aims at to reach the sighting ``(sx, sy)`` (see the module docstring).

    ``reach`` and ``look`` are in cells; ``work`` is a :class:`WalkScratch`'s ``work``. Returns ``(ax, ay)``.
    """
    if segment_clear(x, y, sx, sy, 0.0, flags, lock, off, ny, nx, cell, x0, y0, t, _SPACING):
        return sx, sy
    return _walk_aim(x, y, sx, sy, flags, lock, off, ny, nx, cell, x0, y0, t, reach, look, work)


@njit(cache=True)
def _walk_aim(x, y, sx, sy, flags, lock, off, ny, nx, cell, x0, y0, t, reach, look, work):  # pragma: no cover
    """:func:`sight_aim` once the straight line is known to be blocked: the search and the aim along its walk."""
    mark, g, parent, hkey, hcell, path, stamp = work
    rs = int(math.floor((y - y0) / cell))
    cs = int(math.floor((x - x0) / cell))
    rt = int(math.floor((sy - y0) / cell))
    ct = int(math.floor((sx - x0) / cell))
    if not free(flags, lock, off, ny, nx, rs, cs, t):
        return sx, sy
    exact = free(flags, lock, off, ny, nx, rt, ct, t)  # else any free neighbour of the sighting's cell will do
    if not exact and not _free_beside(flags, lock, off, ny, nx, rt, ct, t):
        return sx, sy  # no cell to reach it from: the search could only fail, after opening the whole box
    r0 = max(0, min(rs, rt) - reach)
    r1 = min(ny - 1, max(rs, rt) + reach)
    c0 = max(0, min(cs, ct) - reach)
    c1 = min(nx - 1, max(cs, ct) + reach)
    stamp[0] += 1
    if stamp[0] >= 2**31 - 1:  # the marks would wrap: start them again
        mark[:] = 0
        stamp[0] = 1
    s = np.int32(stamp[0])
    start = rs * nx + cs
    mark[start], g[start], parent[start] = s, 0.0, -1
    cap = hkey.shape[0]
    size = 0
    size = _push(hkey, hcell, size, _octile(rs, cs, rt, ct), start)
    goal = -1
    while size > 0:
        key, k, size = _pop(hkey, hcell, size)
        r, c = k // nx, k % nx
        if key - _octile(r, c, rt, ct) > g[k] + 1e-9:
            continue  # a stale entry: the cell was reached by a shorter walk since
        if (r == rt and c == ct) or (not exact and abs(r - rt) <= 1 and abs(c - ct) <= 1):
            goal = k
            break
        for d in range(8):
            r2, c2 = r + _DR[d], c + _DC[d]
            if r2 < r0 or r2 > r1 or c2 < c0 or c2 > c1 or not free(flags, lock, off, ny, nx, r2, c2, t):
                continue
            if d >= 4 and not (free(flags, lock, off, ny, nx, r, c2, t) and free(flags, lock, off, ny, nx, r2, c, t)):
                continue  # no cutting a corner
            k2 = r2 * nx + c2
            g2 = g[k] + (1.0 if d < 4 else 1.4142135623730951)
            if mark[k2] == s and g[k2] <= g2:
                continue
            if size >= cap:
                return sx, sy  # the search outgrew its heap: keep the straight aim
            mark[k2], g[k2], parent[k2] = s, g2, k
            size = _push(hkey, hcell, size, g2 + _octile(r2, c2, rt, ct), k2)
    if goal < 0:
        return sx, sy
    n = 0
    k = goal
    while k >= 0:  # the walk, goal first
        path[n] = k
        n += 1
        k = parent[k]
    ax, ay = sx, sy
    best = -1
    for j in range(n - 2, -1, -1):  # from the first cell after the shooter's, along the walk
        k = path[j]
        if g[k] > look:
            break
        qx = x0 + (k % nx + 0.5) * cell
        qy = y0 + (k // nx + 0.5) * cell
        if j == 0 and exact:
            qx, qy = sx, sy
        if best >= 0 and not segment_clear(x, y, qx, qy, 0.0, flags, lock, off, ny, nx, cell, x0, y0, t, _SPACING):
            break
        ax, ay, best = qx, qy, j
    return ax, ay


@njit(cache=True, inline="always")
def _free_beside(flags, lock, off, ny, nx, r, c, t):  # pragma: no cover - compiled
    for dr in range(-1, 2):
        for dc in range(-1, 2):
            if (dr or dc) and free(flags, lock, off, ny, nx, r + dr, c + dc, t):
                return True
    return False


@njit(cache=True, inline="always")
def _octile(r, c, rt, ct):  # pragma: no cover - compiled
    dr, dc = abs(r - rt), abs(c - ct)
    return max(dr, dc) + 0.41421356237309515 * min(dr, dc)


@njit(cache=True, inline="always")
def _push(key, val, size, k, v):  # pragma: no cover - compiled
    i = size
    key[i], val[i] = k, v
    while i > 0:
        p = (i - 1) // 2
        if key[p] <= key[i]:
            break
        key[p], key[i] = key[i], key[p]
        val[p], val[i] = val[i], val[p]
        i = p
    return size + 1


@njit(cache=True, inline="always")
def _pop(key, val, size):  # pragma: no cover - compiled
    k, v = key[0], val[0]
    size -= 1
    key[0], val[0] = key[size], val[size]
    i = 0
    while True:
        a, b, m = 2 * i + 1, 2 * i + 2, i
        if a < size and key[a] < key[m]:
            m = a
        if b < size and key[b] < key[m]:
            m = b
        if m == i:
            break
        key[m], key[i] = key[i], key[m]
        val[m], val[i] = val[i], val[m]
        i = m
    return k, v, size
