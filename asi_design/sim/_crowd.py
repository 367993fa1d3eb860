"""Congestion in compiled form: density bins, the fundamental diagram, and door capacity.

Two rules, each switched by ``SimConfig`` (docs/occupants.md):

- **Speed falls with the density ahead** (``density_speed``). Every occupant in play (walking,
  waiting or not yet responding) stands in a bin of about 0.5 m x 0.5 m (``pool.BIN_M``);
  ``win`` (the state's ``bins`` array) holds, per bin, how many stand in the 3 x 3 bins around
  it. :func:`_speed_factor` reads that window centred one bin ahead along the occupant's next
  hop, divides the others it holds by the window's walkable area, and returns Weidmann's
  ``1 - exp(-gamma (1/rho - 1/rho_jam))`` (at least ``min_speed_factor``). Looking ahead rather
  than around is what lets the front of a queue step out of it into the free floor beyond.
  :func:`_rebin` keeps the windows as occupants move, leave or are harmed (nine counts change
  when one crosses into another bin, about every third step of a walker).
- **No door or exit passes more than its capacity** (``door_flow``). Every exit and door is a
  gate (``pool.cell_gate``) that admits one person per ``1 / (door_flow x (width - 2 x
  door_boundary))`` seconds: :func:`_gate_ok` hands out the passage before an occupant steps into
  the opening and records it (``OI_GATE``), so a wide opening admits several per step and a
  narrow one makes the rest wait where they stand: queues form behind doors. Each end of a
  stair flight is a gate of the stair's capacity (``stair_flow`` per metre of its clear width
  less ``stair_boundary`` each side), so queues form at stair entries the same way.
"""

from __future__ import annotations

import math

from numba import njit

from asi_design.sim._state import (
    OI_BIN,
    OI_GATE,
    P_BOUNDARY,
    P_DT,
    P_FD_GAMMA,
    P_FD_INV_JAM,
    P_FD_MIN,
    P_FLOW,
    P_STAIR_BOUNDARY,
    P_STAIR_FLOW,
    ST_ACTIVE,
)
from asi_design.sim.pool import LI_BIN_OFF, LI_CELL_OFF, LI_GATE_OFF, LI_NBX, LI_NBY, _dims

__all__: list[str] = []

_MIN_WIDTH = 0.2  # m: an opening narrower than this after the boundary layers still passes someone
_SFPE_A = 0.266  # persons/m2 -> speed: the SFPE hydraulic model's density constant (SI)
_SFPE_FREE = 0.85  # the free speed's share of k (below 0.54 persons/m2)
_SFPE_PEAK = 1.88  # persons/m2 at which the SFPE stair flow peaks


@njit(cache=True, _nrt=False, inline="always")
def _speed_factor(i, j, l, c, code, P, pool, st):
    """Weidmann's speed fraction for occupant ``j`` on cell ``c`` about to hop ``code``."""
    lay_i, binv, cbin = pool.lay_i, pool.bin_inv_area, pool.cell_bin
    oint, win = st.oint, st.bins
    # the bin ahead
    b = cbin[lay_i[l, LI_CELL_OFF] + c] + (code // 3 - 1) * lay_i[l, LI_NBX] + code - 3 * (code // 3) - 1
    count = win[i, b]
    if oint[i, j, OI_BIN] >= 0:
        count -= 1  # oneself: the bin ahead borders one's own, so its window holds one
    if count <= 0:
        return 1.0
    inv = 1.0 / (count * binv[lay_i[l, LI_BIN_OFF] + b])
    if inv <= P[P_FD_INV_JAM]:
        return P[P_FD_MIN]
    f = 1.0 - math.exp(-P[P_FD_GAMMA] * (inv - P[P_FD_INV_JAM]))
    return max(f, P[P_FD_MIN])


@njit(cache=True, _nrt=False)
def _stair_speed_factor(i, j, l, c, code, P, pool, st):
    """The SFPE hydraulic model's speed fraction on a stair flight for occupant ``j`` (bin ahead).

    ``S = k (1 - 0.266 D)`` for ``D >= 0.54`` persons/m2 and ``0.85 k`` below, as a fraction of
    the free stair speed ``0.85 k``; its flow ``S D`` peaks at ``D = 1.88``, at the stair's
    specific flow (``stair_flow``). Above that density the speed is held at its value there: the
    flight's ends admit no more than that flow, so a denser crowd on the flight is the grid's
    doing (no body exclusion, 0.5 m bins), and letting it slow further would jam the flight for
    good. Weidmann's curve, for level floors, peaks lower once walking is slowed to stair speed.
    """
    lay_i, binv, cbin = pool.lay_i, pool.bin_inv_area, pool.cell_bin
    oint, win = st.oint, st.bins
    b = cbin[lay_i[l, LI_CELL_OFF] + c] + (code // 3 - 1) * lay_i[l, LI_NBX] + code - 3 * (code // 3) - 1
    count = win[i, b]
    if oint[i, j, OI_BIN] >= 0:
        count -= 1
    if count <= 0:
        return 1.0
    d = min(count * binv[lay_i[l, LI_BIN_OFF] + b], _SFPE_PEAK)
    return min((1.0 - _SFPE_A * d) / _SFPE_FREE, 1.0)


@njit(cache=True, _nrt=False, inline="always")
def _window_add(win, i, b, nbx, d):
    """Add ``d`` to the window counts of the 3 x 3 bins around bin ``b`` (each holds ``b`` in its window)."""
    for r0 in (b - nbx - 1, b - 1, b + nbx - 1):
        win[i, r0] += d
        win[i, r0 + 1] += d
        win[i, r0 + 2] += d


@njit(cache=True, _nrt=False, inline="always")
def _rebin(i, j, l, pool, st):
    """Move occupant ``j``'s count to the bin it stands in now, or drop it once out of play."""
    ox, oy, ost, oint, win = st.ox, st.oy, st.ost, st.oint, st.bins
    old = oint[i, j, OI_BIN]
    new = -1
    if ost[i, j] == ST_ACTIVE:
        g = _dims(pool, l)
        inv_cell = g.inv_cell
        px = ox[i, j] - g.x0
        py = oy[i, j] - g.y0
        if inv_cell > 0.0:  # located exactly as the step locates occupants
            row = int(py * inv_cell)
            col = int(px * inv_cell)
        else:
            row = int(py / g.cell)
            col = int(px / g.cell)
        new = pool.cell_bin[g.cell_off + row * g.nx + col]
    if new != old:
        nbx = pool.lay_i[l, LI_NBX]
        if old >= 0:
            _window_add(win, i, old, nbx, -1)
        if new >= 0:
            _window_add(win, i, new, nbx, 1)
        oint[i, j, OI_BIN] = new


@njit(cache=True, _nrt=False, inline="always")
def _gate_ok(i, j, gate, l, tsec, P, pool, st):
    """May occupant ``j`` step into opening ``gate`` in the step starting at ``tsec``? Takes the passage if so."""
    lay_i, gwidth = pool.lay_i, pool.gate_width
    oint, gates = st.oint, st.gates
    if oint[i, j, OI_GATE] == gate:
        return True
    nxt = gates[i, gate]
    if nxt >= tsec + P[P_DT]:
        return False
    gw = gwidth[lay_i[l, LI_GATE_OFF] + gate]
    flow = P[P_FLOW]
    bound = P[P_BOUNDARY]
    if gw < 0.0:  # a stair flight's end (its clear width stored negated): the stair's capacity
        gw = -gw
        flow = P[P_STAIR_FLOW]
        bound = P[P_STAIR_BOUNDARY]
    w = max(gw - 2.0 * bound, _MIN_WIDTH)
    gates[i, gate] = max(nxt, tsec) + 1.0 / (flow * w)
    oint[i, j, OI_GATE] = gate
    return True


@njit(cache=True, _nrt=False)
def _count_all(i, l, n, pool, st):
    """Zero env ``i``'s bins and count its ``n`` occupants (a reset, a scenario set-up)."""
    lay_i = pool.lay_i
    oint, win = st.oint, st.bins
    nb = lay_i[l, LI_NBX] * lay_i[l, LI_NBY]
    for b in range(nb):
        win[i, b] = 0
    for j in range(oint.shape[1]):
        oint[i, j, OI_BIN] = -1
    for j in range(n):
        _rebin(i, j, l, pool, st)
