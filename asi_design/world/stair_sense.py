"""What a shooter who knows the building knows of its stairs: how far the nearest way up and down is.

A learned shooter sees the world through its rays, which show walls and people, not stairs; on a
building (docs/formats.md, format 2) it needs to know where the stairs are to change storey, as
an attacker who walked the building before, or reads its signs, does. :func:`stair_sense` gives,
for every cell, the walking distance (metres, on the shooter's own storey or flight, around walls,
without crossing a link) to the nearest cell that takes it up a storey, and the same for down,
and the cell's storey as a fraction of the building's height (0 on the lowest storey, 1 on the
highest, a flight halfway between the two it joins).

A way up is the mouth of a flight on the storey below it (a storey cell linked to the flight's
lower end) or, on a flight, its upper end's linked rows; a way down the reverse. The distances
come from one multi-source Dijkstra each (scipy csgraph) on the walk graph of the cells the
shooter may enter, without the links (so a storey's field never leaks through a stair).
:mod:`asi_design.policy.memory` turns them into the PPO shooter's stair inputs.
"""

from __future__ import annotations

from typing import NamedTuple
from weakref import WeakKeyDictionary

import numpy as np
from scipy.sparse.csgraph import dijkstra

from asi_design.world.grid import Grid
from asi_design.world.navigation import walk_csr

__all__ = ["StairSense", "stair_sense"]


class StairSense(NamedTuple):
    """Per cell of a building's grid (float32 arrays of its shape)."""

    up: np.ndarray  # metres to the nearest way up on the cell's storey or flight; inf where none
    down: np.ndarray  # the same for down
    storey: np.ndarray  # storey index / (storeys - 1); a flight's cells halfway between its two storeys


_CACHE: WeakKeyDictionary = WeakKeyDictionary()


def stair_sense(grid: Grid) -> StairSense | None:
    """The stair fields of ``grid`` (see the module docstring), or None for a grid without stairs.

    Kept per grid (a grid is immutable), so every batch of runs on a building solves them once.
    """
    if grid.link is None or grid.flight_id is None or not (grid.link >= 0).any():
        return None
    try:
        return _CACHE[grid]
    except (KeyError, TypeError):
        pass
    out = _solve(grid)
    try:
        _CACHE[grid] = out
    except TypeError:  # a grid that takes no weak reference: not kept
        pass
    return out


def _solve(grid: Grid) -> StairSense:
    link = grid.link.ravel()
    fid = grid.flight_id.ravel()
    fend = grid.flight_end.ravel()
    cells = np.flatnonzero(link >= 0)
    partner = link[cells].astype(np.int64)
    on_flight = fid[cells] >= 0
    # the end of the flight the link belongs to: 2 f at its lower end, 2 f + 1 at its upper end
    end = np.where(on_flight, fend[cells], fend[partner])
    lower_end = end % 2 == 0
    up_src = np.where(on_flight, ~lower_end, lower_end)  # a storey's mouth into a lower end climbs
    walk = ~grid.blocks_shooter
    wg = walk_csr(grid, walk, links=False)
    ny, nx = grid.shape
    fields = []
    for src in (cells[up_src], cells[~up_src]):
        nodes = wg.cell_node[src]
        nodes = nodes[nodes >= 0]
        d = np.full(ny * nx, np.inf, np.float32)
        if len(nodes):
            d[wg.node_cell] = dijkstra(wg.matrix, directed=True, indices=nodes, min_only=True)
        fields.append(d.reshape(ny, nx))
    return StairSense(up=fields[0], down=fields[1], storey=_storey_fraction(grid, cells, partner, on_flight))


def _storey_fraction(grid: Grid, cells: np.ndarray, partner: np.ndarray, on_flight: np.ndarray) -> np.ndarray:
    level = grid.level_id.astype(np.float32)
    n = max(len(grid.level_names), int(grid.level_id.max()) + 1)
    top = float(max(n - 1, 1))
    frac = np.where(grid.level_id >= 0, level / top, 0.0).astype(np.float32)
    flat_level = grid.level_id.ravel()
    fid = grid.flight_id.ravel()
    flat = frac.ravel()
    for f in np.unique(fid[cells[on_flight]]):
        joined = flat_level[partner[on_flight & (fid[cells] == f)]]
        joined = joined[joined >= 0]
        if len(joined):
            flat[fid == f] = (float(joined.min()) + float(joined.max())) / 2.0 / top
    return flat.reshape(grid.shape)
