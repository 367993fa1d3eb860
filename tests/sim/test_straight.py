"""``asi_design.sim.straight``: the walk that skips what the clearance shows free answers as the sample loop does
(:func:`first_blocked`, every sample asked in turn: the loop the simulator's fingerprints were taken with)."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from asi_design.io.registry import load_plan
from asi_design.sim.pool import F_LOCK, F_SHOOTER, LF_CELL, LF_X0, LF_Y0, LI_CELL_OFF, LI_NX, LI_NY, LayoutPool
from asi_design.sim.straight import clearance, first_blocked, first_blocked_clear
from asi_design.world.build import build_world


@njit(cache=False)
def _both(xs, ys, dxs, dys, ns, flags, lock, off, ny, nx, cell, x0, y0, t, clear, out):  # pragma: no cover
    """Each walk with the clearance and without it (:func:`first_blocked`: every sample asked in turn)."""
    for k in range(xs.shape[0]):
        a = (xs[k], ys[k], dxs[k], dys[k], ns[k])
        out[k, 0] = first_blocked_clear(a[0], a[1], a[2], a[3], a[4], flags, lock, off, ny, nx, cell, x0, y0, t, clear)
        out[k, 1] = first_blocked(a[0], a[1], a[2], a[3], a[4], flags, lock, off, ny, nx, cell, x0, y0, t)


@pytest.fixture(scope="module")
def office():
    pool = LayoutPool.build([build_world(load_plan("layouts/office.yaml"))])
    ny, nx, off = (int(pool.lay_i[0, c]) for c in (LI_NY, LI_NX, LI_CELL_OFF))
    cell, x0, y0 = (float(pool.lay_f[0, c]) for c in (LF_CELL, LF_X0, LF_Y0))
    return pool, (off, ny, nx, cell, x0, y0)


def _walks(rng, geo, k):
    """``k`` walks on the office: from random points, cell centres, corners and edges, and from off
    the grid; in random directions, along the axes and the diagonals; 0-30 m long, at the spacings
    the callers use (0.2, 0.5 and 1 cell)."""
    _off, ny, nx, cell, x0, y0 = geo
    kind = rng.integers(0, 4, k)
    gx = rng.integers(-3, nx + 3, k).astype(np.float64)
    gy = rng.integers(-3, ny + 3, k).astype(np.float64)
    frac = rng.random((k, 2))
    frac[kind == 1] = 0.5
    frac[kind == 2] = 0.0
    frac[kind == 3, 0] = 0.0  # on a vertical edge
    xs, ys = x0 + (gx + frac[:, 0]) * cell, y0 + (gy + frac[:, 1]) * cell
    a = np.where(rng.random(k) < 0.3, rng.integers(0, 8, k) * np.pi / 4, rng.uniform(-np.pi, np.pi, k))
    length = rng.uniform(0.0, 30.0, k)
    length[::17] = 0.0
    dxs = np.where(np.abs(np.cos(a)) < 1e-12, 0.0, np.cos(a) * length)
    dys = np.where(np.abs(np.sin(a)) < 1e-12, 0.0, np.sin(a) * length)
    ns = (np.ceil(length / (rng.choice([0.2, 0.5, 1.0], k) * cell)) + 1).astype(np.int64)
    return xs, ys, dxs, dys, ns


@pytest.mark.parametrize("t", [0.0, 1e9])
def test_the_clearance_skip_answers_as_every_sample_on_the_office(office, t):
    """30,000 walks, doors open (t = 0) and every lockable door locked (t = 1e9): the same sample
    index, or 0, with the clearance as sample by sample; some walks blocked, some clear, and the
    skip used (the office has cells 8 and more from anything the shooter is refused)."""
    pool, geo = office
    off, ny, nx, cell, x0, y0 = geo
    lock = pool.cell_lock if t == 0.0 else np.where((pool.cell_flags & F_LOCK) > 0, 0.0, pool.cell_lock)
    clear = clearance(pool)
    assert clear.shape == pool.cell_flags.shape and int(clear.max()) >= 8
    xs, ys, dxs, dys, ns = _walks(np.random.default_rng(7), geo, 30_000)
    out = np.zeros((len(xs), 2), np.int64)
    _both(xs, ys, dxs, dys, ns, pool.cell_flags, lock, off, ny, nx, cell, x0, y0, t, clear, out)
    assert np.array_equal(out[:, 0], out[:, 1]), np.flatnonzero(out[:, 0] != out[:, 1])[:5]
    blocked = float(np.mean(out[:, 0] > 0))
    assert 0.3 < blocked < 0.95, blocked


def test_the_clearance_counts_king_moves_to_anything_the_shooter_is_refused(office):
    """Zero on the cells the shooter may never or not always enter, one beside them (diagonals too)
    and beside the grid's edge, and never more than the distance to the edge."""
    pool, (off, ny, nx, *_rest) = office
    clear = clearance(pool)[off : off + ny * nx].reshape(ny, nx).astype(int)
    flags = pool.cell_flags[off : off + ny * nx].reshape(ny, nx)
    refused = (flags & (F_SHOOTER | F_LOCK)) > 0
    assert (clear[refused] == 0).all() and (clear[~refused] >= 1).all()
    r, c = np.argwhere(refused)[len(np.argwhere(refused)) // 2]
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if 0 <= r + dr < ny and 0 <= c + dc < nx and not refused[r + dr, c + dc]:
                assert clear[r + dr, c + dc] == 1
    rows, cols = np.indices((ny, nx))
    edge = np.minimum(np.minimum(rows + 1, ny - rows), np.minimum(cols + 1, nx - cols))
    assert (clear <= edge).all()
    assert clearance(pool) is clearance(pool)  # kept while the pool lives
