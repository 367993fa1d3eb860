"""Congestion in compiled form: density bins, the fundamental diagram, and door capacity.

Two rules, each switched by ``SimConfig`` (docs/occupants.md):

- **Speed falls with the density ahead** (``density_speed``). Every occupant in play (walking,
  waiting or not yet responding) is counted in a bin of about 0.5 m x 0.5 m (``pool.BIN_M``);
  :func:`_speed_factor` reads the 3 x 3 bins centred one bin ahead along the occupant's next
  hop, divides the others it finds there by that window's walkable area, and returns Weidmann's
  ``1 - exp(-gamma (1/rho - 1/rho_jam))`` (at least ``min_speed_factor``). Looking ahead rather
  than around is what lets the front of a queue step out of it into the free floor beyond.
  :func:`_rebin` keeps the counts as occupants move, leave or are harmed.
- **No door or exit passes more than its capacity** (``door_flow``). Every exit and door is a
  gate (``pool.cell_gate``) that admits one person per ``1 / (door_flow x (width - 2 x
  door_boundary))`` seconds: :func:`_gate_ok` hands out the passage before an occupant steps into
  the opening and records it (``OI_GATE``), so a wide opening admits several per step and a
  narrow one makes the rest wait where they stand: queues form behind doors.
"""

from __future__ import annotations

import math

from numba import njit

from asi_design.sim._state import (
    OI_BIN, OI_GATE, P_BOUNDARY, P_DT, P_FD_GAMMA, P_FD_INV_JAM, P_FD_MIN, P_FLOW, ST_ACTIVE,
)
from asi_design.sim.pool import LI_BIN_K, LI_BIN_OFF, LI_GATE_OFF, LI_NBX, LI_NBY

__all__: list[str] = []

_MIN_WIDTH = 0.2  # m: an opening narrower than this after the boundary layers still passes someone


@njit(cache=True, _nrt=False, inline="always")
def _bin_of(lay_i, l, row, col):
    """The density bin of cell ``(row, col)`` of layout ``l``."""
    k = lay_i[l, LI_BIN_K]
    return (row // k) * lay_i[l, LI_NBX] + col // k


@njit(cache=True, _nrt=False)
def _speed_factor(i, j, l, row, col, code, P, pool, st):
    """Weidmann's speed fraction for occupant ``j`` at cell ``(row, col)`` about to hop ``code``."""
    lay_i, binv = pool[0], pool[17]
    oint, bins = st[18], st[20]
    k = lay_i[l, LI_BIN_K]
    nbx = lay_i[l, LI_NBX]
    nby = lay_i[l, LI_NBY]
    d_row = code // 3 - 1
    d_col = code - 3 * (code // 3) - 1
    cr = min(max(row // k + d_row, 0), nby - 1)
    cc = min(max(col // k + d_col, 0), nbx - 1)
    count = 0
    for rr in range(max(cr - 1, 0), min(cr + 2, nby)):
        base = rr * nbx
        for c2 in range(max(cc - 1, 0), min(cc + 2, nbx)):
            count += bins[i, base + c2]
    own = oint[i, j, OI_BIN]
    if own >= 0 and abs(own // nbx - cr) <= 1 and abs(own - (own // nbx) * nbx - cc) <= 1:
        count -= 1  # oneself
    if count <= 0:
        return 1.0
    rho = count * binv[lay_i[l, LI_BIN_OFF] + cr * nbx + cc]
    inv = 1.0 / rho
    if inv <= P[P_FD_INV_JAM]:
        return P[P_FD_MIN]
    f = 1.0 - math.exp(-P[P_FD_GAMMA] * (inv - P[P_FD_INV_JAM]))
    return max(f, P[P_FD_MIN])


@njit(cache=True, _nrt=False)
def _rebin(i, j, l, pool, st):
    """Move occupant ``j``'s count to the bin it stands in now, or drop it once out of play."""
    lay_i, lay_f = pool[0], pool[1]
    ox, oy, ost, oint, bins = st[3], st[4], st[5], st[18], st[20]
    old = oint[i, j, OI_BIN]
    new = -1
    if ost[i, j] == ST_ACTIVE:
        inv_cell = lay_f[l, 3]
        px = ox[i, j] - lay_f[l, 1]
        py = oy[i, j] - lay_f[l, 2]
        if inv_cell > 0.0:  # located exactly as the step locates occupants
            row = int(py * inv_cell)
            col = int(px * inv_cell)
        else:
            row = int(py / lay_f[l, 0])
            col = int(px / lay_f[l, 0])
        new = _bin_of(lay_i, l, row, col)
    if new != old:
        if old >= 0:
            bins[i, old] -= 1
        if new >= 0:
            bins[i, new] += 1
        oint[i, j, OI_BIN] = new


@njit(cache=True, _nrt=False)
def _gate_ok(i, j, gate, l, tsec, P, pool, st):
    """May occupant ``j`` step into opening ``gate`` in the step starting at ``tsec``? Takes the passage if so."""
    lay_i, gwidth = pool[0], pool[16]
    oint, gates = st[18], st[21]
    if oint[i, j, OI_GATE] == gate:
        return True
    nxt = gates[i, gate]
    if nxt >= tsec + P[P_DT]:
        return False
    w = max(gwidth[lay_i[l, LI_GATE_OFF] + gate] - 2.0 * P[P_BOUNDARY], _MIN_WIDTH)
    gates[i, gate] = max(nxt, tsec) + 1.0 / (P[P_FLOW] * w)
    oint[i, j, OI_GATE] = gate
    return True


@njit(cache=True, _nrt=False)
def _count_all(i, l, n, pool, st):
    """Zero env ``i``'s bins and count its ``n`` occupants (a reset, a scenario set-up)."""
    lay_i = pool[0]
    oint, bins = st[18], st[20]
    nb = lay_i[l, LI_NBX] * lay_i[l, LI_NBY]
    for b in range(nb):
        bins[i, b] = 0
    for j in range(oint.shape[1]):
        oint[i, j, OI_BIN] = -1
    for j in range(n):
        _rebin(i, j, l, pool, st)
