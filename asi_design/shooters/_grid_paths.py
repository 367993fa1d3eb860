"""Shortest walkable paths on the shooter's grid, compiled: what the ``oracle`` and the ``insider`` plan with.

The shooter moves on the simulator's cell grid the way ``asi_design.sim._step`` moves it: it
may enter a cell unless the cell blocks the shooter (``F_SHOOTER``) or has locked
(``cell_lock`` at most the time), and a move that changes row and column also needs both cells
beside the corner free (no corner cutting). :func:`nearest_target` is Dijkstra from the
shooter's cell over that 8-connected grid (steps of 1 and sqrt 2 cells) that stops at the first
target cell it settles, so its cost grows with the distance to the nearest occupant, not with
the plan. Scratch arrays are shared between searches through a stamp (a cell's entries count
only when its stamp is the current search's), so nothing is cleared between searches and one
search never sees another's numbers. :func:`settle_targets` is the same walk going on past the
first target (every room's distance for the ``insider``'s sweep; a bounded one for what it
hears). :func:`segment_clear` and :func:`move_blocked` answer "can the shooter walk straight
there" and "would this action bump", with the kernel's own cell rule, and :func:`steer` picks
the action toward a point that does not bump: how the ``oracle`` and the ``insider`` walk a path
with only the five actions.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from asi_design.sim.pool import F_LOCK, F_SHOOTER, LI_CELL_OFF, LI_NX, LI_NY
from asi_design.sim.straight import free, segment_clear

__all__ = [
    "PATH_WINDOW",
    "cell_centre",
    "cell_of",
    "free",
    "index_on_path",
    "move_blocked",
    "move_masks",
    "nearest_on_path",
    "nearest_target",
    "segment_clear",
    "settle_targets",
    "steer",
    "store_path",
    "waypoint",
    "wrap_angle",
]

_FORWARD, _FORWARD_LEFT, _FORWARD_RIGHT, _TURN_LEFT, _TURN_RIGHT = range(5)  # the kernel's actions
_SQRT2 = math.sqrt(2.0)
_DR = np.array([0, 0, 1, -1, 1, 1, -1, -1], np.int64)
_DC = np.array([1, -1, 0, 0, 1, -1, 1, -1], np.int64)


def move_masks(pool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per cell of every layout of ``pool``, the moves the shooter may make: bit ``k`` for direction
    ``(_DR[k], _DC[k])``, the moves that touch a cell with a lock time (checked against the
    clock during the search), and the stair links (``pool.cell_link``: the layout-local cell a
    link leads to, -1). Worked out once per pool, so a search reads one byte per cell."""
    moves = np.zeros(pool.cell_flags.shape, np.uint8)
    locked = np.zeros(pool.cell_flags.shape, np.uint8)
    for l in range(pool.lay_i.shape[0]):
        ny, nx, off = (int(pool.lay_i[l, c]) for c in (LI_NY, LI_NX, LI_CELL_OFF))
        f = pool.cell_flags[off : off + ny * nx].reshape(ny, nx)
        ok = np.pad((f & F_SHOOTER) == 0, 1)  # outside the grid blocks, as in the kernel
        lk = np.pad((f & F_LOCK) != 0, 1)
        m = np.zeros((ny, nx), np.uint8)
        lm = np.zeros((ny, nx), np.uint8)
        for k in range(8):
            dr, dc = int(_DR[k]), int(_DC[k])
            to = ok[1 + dr : 1 + dr + ny, 1 + dc : 1 + dc + nx]
            tl = lk[1 + dr : 1 + dr + ny, 1 + dc : 1 + dc + nx]
            if dr and dc:  # no corner cutting: both cells beside the corner free too
                to = to & ok[1 + dr : 1 + dr + ny, 1 : 1 + nx] & ok[1 : 1 + ny, 1 + dc : 1 + dc + nx]
                tl = tl | lk[1 + dr : 1 + dr + ny, 1 : 1 + nx] | lk[1 : 1 + ny, 1 + dc : 1 + dc + nx]
            m |= to.astype(np.uint8) << k
            lm |= (to & tl).astype(np.uint8) << k
        moves[off : off + ny * nx] = m.ravel()
        locked[off : off + ny * nx] = lm.ravel()
    return moves, locked, np.ascontiguousarray(pool.cell_link, dtype=np.int32)


@njit(cache=True, inline="always")
def _place(heap, hkey, hpos, i, c, d):
    """Put cell ``c`` with key ``d`` at heap slot ``i``."""
    heap[i] = c
    hkey[i] = d
    hpos[c] = i


@njit(cache=True, inline="always")
def _sift_up(heap, hkey, hpos, i, c, d):
    while i > 0:
        parent = (i - 1) >> 1
        if hkey[parent] <= d:
            break
        _place(heap, hkey, hpos, i, heap[parent], hkey[parent])
        i = parent
    _place(heap, hkey, hpos, i, c, d)


@njit(cache=True, inline="always")
def _pop(heap, hkey, hpos, size):
    """Remove and return the heap's smallest cell; ``size`` is the count before the pop."""
    top = heap[0]
    hpos[top] = -1
    size -= 1
    if size == 0:
        return top
    c = heap[size]
    d = hkey[size]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and hkey[child + 1] < hkey[child]:
            child += 1
        if hkey[child] >= d:
            break
        _place(heap, hkey, hpos, i, heap[child], hkey[child])
        i = child
    _place(heap, hkey, hpos, i, c, d)
    return top


@njit(cache=True)
def nearest_target(
    src,
    sid,
    moves,
    locked,
    links,
    flags,
    lock,
    off,
    ny,
    nx,
    t0,
    sec_per_cell,
    tmark,
    stamp,
    dist,
    prev,
    heap,
    hkey,
    hpos,
):
    """The target cell (``tmark == sid``) nearest to cell ``src`` by walking, or -1 if none is reachable.

    ``moves`` and ``locked`` come from :func:`move_masks`. A cell with a lock time counts as
    free at the time the shooter would get there (``t0`` plus the path length times
    ``sec_per_cell``), so a door that locks before the shooter arrives is a wall. On return
    ``prev`` (where ``stamp == sid``) leads from any settled cell back to ``src``.
    """
    return settle_targets(
        src, sid, 1, math.inf, moves, locked, links, flags, lock, off, ny, nx, t0, sec_per_cell, tmark, stamp,
        dist, prev, heap, hkey, hpos,
    )  # fmt: skip


@njit(cache=True)
def store_path(src, goal, prev, path):
    """Write the cells from ``src`` to ``goal`` (by ``prev``) into ``path``; returns how many were kept.

    A path longer than ``path`` keeps its first cells: the shooter replans long before it
    walks off their end.
    """
    n = 1
    c = goal
    while c != src:
        c = prev[c]
        n += 1
    keep = min(n, path.shape[0])
    c = goal
    for k in range(n - 1, -1, -1):
        if k < keep:
            path[k] = c
        c = prev[c]
    return keep


@njit(cache=True)
def move_blocked(x, y, h, a, sh_step, turn, flags, lock, off, ny, nx, cell, x0, y0, t):
    """Whether action ``a`` would bump (the kernel's turn-then-move rule); turns on the spot never do."""
    if a == 3 or a == 4:
        return False
    if a == 1:
        h += turn
    elif a == 2:
        h -= turn
    xn = x + sh_step * math.cos(h)
    yn = y + sh_step * math.sin(h)
    c0 = int(math.floor((x - x0) / cell))
    r0 = int(math.floor((y - y0) / cell))
    c1 = int(math.floor((xn - x0) / cell))
    r1 = int(math.floor((yn - y0) / cell))
    if c1 == c0 and r1 == r0:
        return False
    if not free(flags, lock, off, ny, nx, r1, c1, t):
        return True
    if c1 != c0 and r1 != r0:
        return not (free(flags, lock, off, ny, nx, r0, c1, t) and free(flags, lock, off, ny, nx, r1, c0, t))
    return False


@njit(cache=True)
def settle_targets(
    src,
    sid,
    need,
    max_d,
    moves,
    locked,
    links,
    flags,
    lock,
    off,
    ny,
    nx,
    t0,
    sec_per_cell,
    tmark,
    stamp,
    dist,
    prev,
    heap,
    hkey,
    hpos,
):
    """Dijkstra from ``src`` settling up to ``need`` target cells (``tmark == sid``) within ``max_d`` cells.

    The walk :func:`nearest_target` is (``need`` 1, no bound): the same moves, stair links and
    lock times at the time of arrival, going on past the first target until ``need`` of them are
    settled, or until the next cell lies farther than ``max_d`` cells (``math.inf``: no bound). Returns the last target cell
    settled, -1 if none. On return a cell with ``stamp == sid`` and ``hpos == -1`` is settled:
    ``dist`` is its walking distance in cells and ``prev`` leads back to ``src``.
    """
    stamp[src] = sid
    dist[src] = 0.0
    prev[src] = -1
    heap[0] = src
    hkey[0] = 0.0
    hpos[src] = 0
    size = 1
    found = 0
    last = -1
    while size > 0:
        if hkey[0] > max_d:
            break
        c = _pop(heap, hkey, hpos, size)
        size -= 1
        if tmark[c] == sid:
            last = c
            found += 1
            if found >= need:
                break
        d = dist[c]
        to = links[off + c]
        if to >= 0 and free(flags, lock, off, ny, nx, to // nx, to - (to // nx) * nx, t0 + d * sec_per_cell):
            nd = d + 1.0
            if stamp[to] != sid:
                stamp[to] = sid
                dist[to] = nd
                prev[to] = c
                _sift_up(heap, hkey, hpos, size, to, nd)
                size += 1
            elif hpos[to] >= 0 and nd < dist[to]:
                dist[to] = nd
                prev[to] = c
                _sift_up(heap, hkey, hpos, hpos[to], to, nd)
        m = moves[off + c]
        if m == 0:
            continue
        lk = locked[off + c]
        for k in range(8):
            bit = 1 << k
            if not m & bit:
                continue
            dr = _DR[k]
            dc = _DC[k]
            nd = d + (_SQRT2 if k >= 4 else 1.0)
            if lk & bit:
                r = c // nx
                col = c - r * nx
                t = t0 + nd * sec_per_cell
                if not (
                    free(flags, lock, off, ny, nx, r + dr, col + dc, t)
                    and (
                        k < 4
                        or (
                            free(flags, lock, off, ny, nx, r + dr, col, t)
                            and free(flags, lock, off, ny, nx, r, col + dc, t)
                        )
                    )
                ):
                    continue
            n = c + dr * nx + dc
            if stamp[n] != sid:
                stamp[n] = sid
                dist[n] = nd
                prev[n] = c
                _sift_up(heap, hkey, hpos, size, n, nd)
                size += 1
            elif hpos[n] >= 0 and nd < dist[n]:
                dist[n] = nd
                prev[n] = c
                _sift_up(heap, hkey, hpos, hpos[n], n, nd)
    return last


@njit(cache=True)
def waypoint(x, y, tx, ty, path, found, n, look, margin, flags, lock, off, ny, nx, cell, x0, y0, t):
    """Where to aim along ``path`` (cells ``found`` .. ``n - 1`` ahead): the end point ``(tx, ty)``
    when it is within ``look`` cells of the path and in straight reach, else the farthest path
    cell within ``look`` that is (the next one when none is): how the ``oracle`` and the
    ``insider`` walk a path."""
    if n - 1 - found <= look and segment_clear(x, y, tx, ty, margin, flags, lock, off, ny, nx, cell, x0, y0, t):
        return tx, ty
    best = min(found + 1, n - 1)
    for k in range(min(n - 1, found + look), found + 1, -1):
        cx, cy = cell_centre(path[k], nx, cell, x0, y0)
        if segment_clear(x, y, cx, cy, margin, flags, lock, off, ny, nx, cell, x0, y0, t):
            best = k
            break
    return cell_centre(path[best], nx, cell, x0, y0)


@njit(cache=True, inline="always")
def wrap_angle(a):
    """``a`` in radians, wrapped into ``[-pi, pi)``."""
    while a >= math.pi:
        a -= 2.0 * math.pi
    while a < -math.pi:
        a += 2.0 * math.pi
    return a


@njit(cache=True, inline="always")
def cell_of(x, y, nx, cell, x0, y0):
    """The layout-local cell index of the point ``(x, y)``."""
    return int(math.floor((y - y0) / cell)) * nx + int(math.floor((x - x0) / cell))


@njit(cache=True, inline="always")
def cell_centre(c, nx, cell, x0, y0):
    """The centre ``(x, y)`` of layout-local cell ``c``."""
    r = c // nx
    return x0 + (c - r * nx + 0.5) * cell, y0 + (r + 0.5) * cell


PATH_WINDOW = 6  # path cells ahead where the shooter's cell is looked for before it counts as off the path


@njit(cache=True, inline="always")
def nearest_on_path(row, k0, stop, x, y, nx, cell, x0, y0):
    """Among path cells ``row[k0:stop]``, the last one nearest ``(x, y)`` and its squared distance
    (``-1`` and a huge distance for an empty range): how far along its path the shooter is, since
    it cuts the corners of the cell path and is seldom exactly on it."""
    found = -1
    bd = 1e300
    for k in range(k0, stop):
        cx, cy = cell_centre(row[k], nx, cell, x0, y0)
        d2 = (cx - x) ** 2 + (cy - y) ** 2
        if d2 <= bd:
            bd = d2
            found = k
    return found, bd


@njit(cache=True, inline="always")
def index_on_path(row, start, stop, c):
    """The first ``k`` in ``[start, stop)`` with ``row[k] == c``, else -1."""
    for q in range(start, stop):
        if row[q] == c:
            return q
    return -1


@njit(cache=True)
def steer(x, y, h, wx, wy, sh_step, turn, arc, flags, lock, off, ny, nx, cell, x0, y0, t):
    """The action toward ``(wx, wy)`` that does not bump; -1 when the forward move it calls for would.

    Forward when the heading error is within half a turn step (else a forward turn that does not
    bump), forward and turning when it is within ``arc`` radians, a turn on the spot otherwise.
    """
    err = wrap_angle(math.atan2(wy - y, wx - x) - h)
    left = err >= 0.0
    if abs(err) <= 0.5 * turn:
        for a in (_FORWARD, _FORWARD_LEFT if left else _FORWARD_RIGHT, _FORWARD_RIGHT if left else _FORWARD_LEFT):
            if not move_blocked(x, y, h, a, sh_step, turn, flags, lock, off, ny, nx, cell, x0, y0, t):
                return a
        return -1
    if abs(err) <= arc:
        a = _FORWARD_LEFT if left else _FORWARD_RIGHT
        if not move_blocked(x, y, h, a, sh_step, turn, flags, lock, off, ny, nx, cell, x0, y0, t):
            return a
        return -1
    return _TURN_LEFT if left else _TURN_RIGHT
