"""Straight walks on the shooter's grid: may the shooter enter a cell, and walk straight from one point to another.

The simulator moves the shooter cell by cell (``asi_design.sim._step``): it may enter a cell
unless the cell blocks the shooter (``F_SHOOTER``) or has locked (``cell_lock`` at most the
time), and a move that changes row and column also needs both cells beside the corner free.
The scripted shooters that walk paths (:mod:`asi_design.shooters._grid_paths`) and the learned
shooter's room values (:mod:`asi_design.policy.room_memory`, which aim along the walk's
openings) ask the same two questions with that rule, so they live below both; the learned
shooter's rays (:mod:`asi_design.policy.ray_walk`) ask a third, where a straight walk is first
blocked (:func:`first_blocked`, the loop :func:`segment_clear` runs along each of its lines).
"""

from __future__ import annotations

import math

from numba import njit

from asi_design.sim.pool import F_LOCK, F_SHOOTER

__all__ = ["first_blocked", "free", "segment_clear"]


@njit(cache=True, inline="always")
def free(flags, lock, off, ny, nx, r, c, t):
    """The shooter may enter cell ``(r, c)`` at time ``t`` (the kernel's ``_shooter_blocked`` is 0;
    only cells flagged ``F_LOCK`` have a lock time)."""
    if r < 0 or r >= ny or c < 0 or c >= nx:
        return False
    k = off + r * nx + c
    f = flags[k]
    return not (f & F_SHOOTER) and (not (f & F_LOCK) or lock[k] > t)


@njit(cache=True)
def segment_clear(xa, ya, xb, yb, margin, flags, lock, off, ny, nx, cell, x0, y0, t, spacing=0.2):
    """Whether a straight walk from ``(xa, ya)`` to ``(xb, yb)`` enters only free cells, without cutting
    a corner, along the segment and its two copies shifted ``margin`` metres to either side (only
    the segment itself when ``margin`` is 0), sampled every ``spacing`` cells (at most 1: two samples
    then lie in the same or neighbouring cells, and the corner rule covers a diagonal step)."""
    dx = xb - xa
    dy = yb - ya
    length = math.sqrt(dx * dx + dy * dy)
    if length == 0.0:
        return True
    nxs = -dy / length * margin
    nys = dx / length * margin
    n = int(math.ceil(length / (spacing * cell))) + 1
    for side in range(3 if margin > 0.0 else 1):
        ox = 0.0 if side == 0 else (nxs if side == 1 else -nxs)
        oy = 0.0 if side == 0 else (nys if side == 1 else -nys)
        xs = xa + ox
        ys = ya + oy
        if side > 0 and not free(
            flags, lock, off, ny, nx, int(math.floor((ys - y0) / cell)), int(math.floor((xs - x0) / cell)), t
        ):
            return False
        if first_blocked(xs, ys, dx, dy, n, flags, lock, off, ny, nx, cell, x0, y0, t) > 0:
            return False
    return True


@njit(cache=True, inline="always")
def first_blocked(xa, ya, dx, dy, n, flags, lock, off, ny, nx, cell, x0, y0, t):
    """The first of the ``n`` samples ``(xa, ya) + i / n * (dx, dy)``, ``i`` = 1..n, at which a straight
    walk from ``(xa, ya)`` enters a cell the shooter may not enter or cuts a corner: its ``i``, or 0
    where the walk is clear (the start's own cell is not checked)."""
    pc = int(math.floor((xa - x0) / cell))
    pr = int(math.floor((ya - y0) / cell))
    for i in range(1, n + 1):
        f = i / n
        c = int(math.floor((xa + dx * f - x0) / cell))
        r = int(math.floor((ya + dy * f - y0) / cell))
        if c == pc and r == pr:
            continue
        if not free(flags, lock, off, ny, nx, r, c, t):
            return i
        if (
            c != pc
            and r != pr
            and not (free(flags, lock, off, ny, nx, pr, c, t) and free(flags, lock, off, ny, nx, r, pc, t))
        ):
            return i
        pc = c
        pr = r
    return 0
