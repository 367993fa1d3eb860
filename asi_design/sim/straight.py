"""Straight walks on the shooter's grid: may the shooter enter a cell, and walk straight from one point to another.

The simulator moves the shooter cell by cell (``asi_design.sim._step``): it may enter a cell
unless the cell blocks the shooter (``F_SHOOTER``) or has locked (``cell_lock`` at most the
time), and a move that changes row and column also needs both cells beside the corner free.
The scripted shooters that walk paths (:mod:`asi_design.shooters._grid_paths`) and the learned
shooter's room values (:mod:`asi_design.policy.room_memory`, which aim along the walk's
openings) ask the same two questions with that rule, so they live below both; the learned
shooter's rays (:mod:`asi_design.policy.ray_walk`) ask a third, where a straight walk is first
blocked (:func:`first_blocked`, the loop :func:`segment_clear` runs along each of its lines).

The learned shooter asks these every step for every env (each ray, each room's openings), and
most of a walk crosses open floor. :func:`clearance` counts, per cell, how far it lies from
anything the shooter may be refused, so :func:`first_blocked_clear` skips the samples a walk
surely passes clear and asks only near obstacles: the same answer, the sample loop's, for a
fraction of the work.
"""

from __future__ import annotations

import math
from weakref import WeakKeyDictionary

import numpy as np
from numba import njit
from scipy import ndimage

from asi_design.sim.pool import F_LOCK, F_SHOOTER, LI_CELL_OFF, LI_NX, LI_NY

__all__ = ["clearance", "first_blocked", "first_blocked_clear", "free", "segment_clear"]

_EDGE = 1e-6  # cells: a sample this far inside a square is in it whatever the rounding (~1e-13)
_NO_CLEAR = np.zeros(1, np.uint8)  # first_blocked_clear without a clearance: the sample loop alone
_CLEARANCE: WeakKeyDictionary = WeakKeyDictionary()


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
def segment_clear(xa, ya, xb, yb, margin, flags, lock, off, ny, nx, cell, x0, y0, t, spacing=0.2, clear=_NO_CLEAR):
    """Whether a straight walk from ``(xa, ya)`` to ``(xb, yb)`` enters only free cells, without cutting
    a corner, along the segment and its two copies shifted ``margin`` metres to either side (only
    the segment itself when ``margin`` is 0), sampled every ``spacing`` cells (at most 1: two samples
    then lie in the same or neighbouring cells, and the corner rule covers a diagonal step). With
    the pool's :func:`clearance` as ``clear`` the same answer asks fewer samples."""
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
        if first_blocked_clear(xs, ys, dx, dy, n, flags, lock, off, ny, nx, cell, x0, y0, t, clear) > 0:
            return False
    return True


@njit(cache=True, inline="always")
def first_blocked(xa, ya, dx, dy, n, flags, lock, off, ny, nx, cell, x0, y0, t):
    """The first of the ``n`` samples ``(xa, ya) + i / n * (dx, dy)``, ``i`` = 1..n, at which a straight
    walk from ``(xa, ya)`` enters a cell the shooter may not enter or cuts a corner: its ``i``, or 0
    where the walk is clear (the start's own cell is not checked)."""
    return first_blocked_clear(xa, ya, dx, dy, n, flags, lock, off, ny, nx, cell, x0, y0, t, _NO_CLEAR)


@njit(cache=True, inline="always")
def first_blocked_clear(xa, ya, dx, dy, n, flags, lock, off, ny, nx, cell, x0, y0, t, clear):
    """:func:`first_blocked`, the same answer, skipping what :func:`clearance` (``clear``, or a
    one-element array for none) shows free: from a cell ``k`` >= 2 cells from anything the shooter
    may ever be refused, every sample within the ``k - 1`` cells around it is free and cuts no
    corner, so the walk goes on from the last such sample (its cell the sample loop's own)."""
    pc = int(math.floor((xa - x0) / cell))
    pr = int(math.floor((ya - y0) / cell))
    far = clear.shape[0] > 1
    i = 1
    while i <= n:
        if far and 0 <= pr < ny and 0 <= pc < nx:
            k = np.int64(clear[off + pr * nx + pc])
            if k >= 2:
                j = _last_in_square(xa, ya, dx, dy, n, pc, pr, k - 1, cell, x0, y0)
                if j >= i:
                    f = j / n
                    pc = int(math.floor((xa + dx * f - x0) / cell))
                    pr = int(math.floor((ya + dy * f - y0) / cell))
                    i = j + 1
                    continue
        f = i / n
        c = int(math.floor((xa + dx * f - x0) / cell))
        r = int(math.floor((ya + dy * f - y0) / cell))
        if c == pc and r == pr:
            i += 1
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
        i += 1
    return 0


@njit(cache=True, inline="always")
def _last_in_square(xa, ya, dx, dy, n, pc, pr, h, cell, x0, y0):
    """The last sample (at most ``n``) that lies in the square of cells within ``h`` of ``(pr, pc)``,
    shrunk by ``_EDGE`` cells on each side (far more than rounding moves a sample): the walk's
    last point, in cell ``(pr, pc)``, lies deep inside it, so every sample before that one does too."""
    hi = np.float64(n)
    eps = _EDGE * cell
    for axis in range(2):
        a = xa if axis == 0 else ya
        d = dx if axis == 0 else dy
        if d == 0.0:
            continue
        low = (x0 + (pc - h) * cell if axis == 0 else y0 + (pr - h) * cell) + eps
        high = low + (2 * h + 1) * cell - 2.0 * eps
        hi = min(hi, ((high if d > 0.0 else low) - a) * n / d)
    return int(math.floor(hi)) if hi >= 0.0 else -1


def clearance(pool) -> np.ndarray:
    """Per cell of ``pool`` (aligned with ``cell_flags``), how many cells it lies from the nearest
    cell the shooter may ever be refused (``F_SHOOTER``, ``F_LOCK``) or the grid's edge, counted
    as a king moves (Chebyshev), at most 255; kept while the pool lives.

    >>> from asi_design.world.ascii import world_from_ascii
    >>> from asi_design.sim.pool import LayoutPool
    >>> pool = LayoutPool.build([world_from_ascii("#######\\n#S....#\\n#.....#\\n#.....#\\n#######", cell=0.5)])
    >>> int(clearance(pool).max())
    2
    """
    try:
        return _CLEARANCE[pool]
    except KeyError:
        pass
    out = np.zeros(pool.cell_flags.shape[0], np.uint8)
    for li in range(pool.lay_i.shape[0]):
        off, ny, nx = (int(pool.lay_i[li, k]) for k in (LI_CELL_OFF, LI_NY, LI_NX))
        open_ = np.zeros((ny + 2, nx + 2), bool)
        open_[1:-1, 1:-1] = (pool.cell_flags[off : off + ny * nx].reshape(ny, nx) & (F_SHOOTER | F_LOCK)) == 0
        far = ndimage.distance_transform_cdt(open_, metric="chessboard")[1:-1, 1:-1]
        out[off : off + ny * nx] = np.minimum(far, 255).ravel()
    _CLEARANCE[pool] = out
    return out
