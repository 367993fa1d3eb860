"""The rooms of every layout in a pool, as an attacker who knows the plan reads them.

Two shooters need the building's rooms in the simulator's own terms: the ``insider``
(:mod:`asi_design.shooters.insider`) walks a sweep over them, and the learned shooter's room
memory (:mod:`asi_design.policy.memory`, ``MemoryMap.rooms``) tells its policy where the
rooms with the most people are. Both read them here, so both mean the same rooms.

- :func:`room_cells`: per building-graph node (:mod:`asi_design.world.building`, pool-wide at
  ``LI_NODE_OFF``), the layout-local cell the shooter walks to in it, for the nodes that hold
  floor people start on (rooms and corridor segments; doors, exits and hiding places get -1);
- :func:`room_graph`: per layout, the walking distance between every two nodes over the
  building graph and the node a walk from one to the other enters next. Nodes are joined where
  cells the shooter may enter touch (stair links too); an edge is as long as the distance
  between the two nodes' representative points (:data:`LINK_M` for a stair link, whose two ends
  lie on different storeys). Solved once per pool (scipy's Dijkstra), a few hundred nodes a
  layout, so a lookup per step replaces a search per step;
- :func:`room_portals`: per layout and pair of nodes that touch, the opening between them (the
  middle of the cell edge where they touch that lies nearest the mean of all such edges, so on
  the opening even where two segments touch along a bent line: a doorway, the line where one
  corridor segment meets the next; a stair link's cell on the side it is entered from). A walk
  from node to node passes through these, so the learned shooter's room values can aim at the
  farthest one it can walk to in a straight line, not at a node's point around a corner.
"""

from __future__ import annotations

from typing import NamedTuple
from weakref import WeakKeyDictionary

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from asi_design.sim.pool import (
    F_FLOOR,
    F_SHOOTER,
    LF_CELL,
    LF_X0,
    LF_Y0,
    LI_CELL_OFF,
    LI_NNODES,
    LI_NODE_OFF,
    LI_NX,
    LI_NY,
)

__all__ = ["LINK_M", "RoomGraph", "RoomPortals", "room_cells", "room_graph", "room_portals"]

LINK_M = 10.0  # the walk a stair link stands for, metres (its ends' points lie on different storeys)


class RoomGraph(NamedTuple):
    """Every layout's node-to-node walking table, flat (see the module docstring).

    Attributes:
        table_off: int64 per layout, where its ``N x N`` block starts in ``dist`` and ``succ``.
        dist: float32 walking distance (m) from node ``i`` to node ``j`` at ``table_off + i * N + j``,
            ``inf`` where no walk joins them.
        succ: int32 the node a walk from ``i`` to ``j`` enters next (``j`` itself when they touch,
            ``i`` when ``i == j``), -1 where none.
        goal: int32 per pool node, :func:`room_cells`.
    """

    table_off: np.ndarray
    dist: np.ndarray
    succ: np.ndarray
    goal: np.ndarray


class RoomPortals(NamedTuple):
    """Every layout's openings between touching nodes, flat like :class:`RoomGraph`'s tables.

    Attributes:
        x: float32, at ``table_off + i * N + j``, the floor x of the opening a walk from node
            ``i`` crosses into node ``j``; NaN where the two do not touch.
        y: float32, the same opening's y.
    """

    x: np.ndarray
    y: np.ndarray


def room_cells(pool) -> np.ndarray:
    """Per building-graph node of every layout (at ``LI_NODE_OFF``), the layout-local cell the sweep
    walks to: the cell the shooter may enter nearest the node's representative point, for nodes
    that hold floor people start on (doors, exits and hiding places left out); -1 for the rest."""
    total = int((pool.lay_i[:, LI_NODE_OFF] + pool.lay_i[:, LI_NNODES]).max()) if len(pool.lay_i) else 0
    out = np.full(max(1, total), -1, np.int32)
    for l, (grid, _nav) in enumerate(pool.worlds):
        ny, nx, off = (int(pool.lay_i[l, c]) for c in (LI_NY, LI_NX, LI_CELL_OFF))
        N, noff = int(pool.lay_i[l, LI_NNODES]), int(pool.lay_i[l, LI_NODE_OFF])
        if N == 0:
            continue
        node = pool.cell_node[off : off + ny * nx].astype(np.int64)
        f = pool.cell_flags[off : off + ny * nx]
        floor = ((f & F_FLOOR) != 0) & (node >= 0)
        if grid.door_id is not None:
            floor &= grid.door_id.ravel() < 0
        is_room = np.bincount(node[floor], minlength=N)[:N] > 0
        cells = np.flatnonzero((node >= 0) & ((f & F_SHOOTER) == 0))
        cells = cells[is_room[node[cells]]]
        if not len(cells):
            continue
        ids = node[cells]
        rows, cols = np.divmod(cells, nx)
        cell, x0, y0 = (float(pool.lay_f[l, c]) for c in (LF_CELL, LF_X0, LF_Y0))
        d2 = (x0 + (cols + 0.5) * cell - pool.node_x[noff + ids]) ** 2 + (
            y0 + (rows + 0.5) * cell - pool.node_y[noff + ids]
        ) ** 2
        order = np.lexsort((d2, ids))
        first = order[np.r_[0, np.flatnonzero(np.diff(ids[order])) + 1]]
        out[noff + ids[first]] = cells[first]
    return out


_GRAPHS: WeakKeyDictionary = WeakKeyDictionary()
_PORTALS: WeakKeyDictionary = WeakKeyDictionary()


def room_graph(pool) -> RoomGraph:
    """The pool's :class:`RoomGraph`, solved on first use and kept while the pool lives."""
    try:
        return _GRAPHS[pool]
    except KeyError:
        pass
    n = pool.lay_i.shape[0]
    table_off = np.zeros(n, np.int64)
    dists: list[np.ndarray] = []
    succs: list[np.ndarray] = []
    at = 0
    for l in range(n):
        N = int(pool.lay_i[l, LI_NNODES])
        table_off[l] = at
        if N == 0:
            continue
        dist, succ = _solve(pool, l, N)
        dists.append(dist.ravel())
        succs.append(succ.ravel())
        at += N * N
    out = RoomGraph(
        table_off=table_off,
        dist=np.concatenate(dists) if dists else np.zeros(1, np.float32),
        succ=np.concatenate(succs) if succs else np.full(1, -1, np.int32),
        goal=room_cells(pool),
    )
    _GRAPHS[pool] = out
    return out


def room_portals(pool) -> RoomPortals:
    """The pool's :class:`RoomPortals`, worked out on first use and kept while the pool lives."""
    try:
        return _PORTALS[pool]
    except KeyError:
        pass
    graph = room_graph(pool)
    px = np.full(graph.dist.shape, np.nan, np.float32)
    py = np.full(graph.dist.shape, np.nan, np.float32)
    for l in range(pool.lay_i.shape[0]):
        N = int(pool.lay_i[l, LI_NNODES])
        if N:
            at = int(graph.table_off[l])
            px[at : at + N * N], py[at : at + N * N] = _openings(pool, l, N)
    out = RoomPortals(x=px, y=py)
    _PORTALS[pool] = out
    return out


def _openings(pool, l: int, N: int) -> tuple[np.ndarray, np.ndarray]:
    """Layout ``l``'s ``N * N`` opening points (x, y; float32, NaN where two nodes do not touch)."""
    node, walk, grid, link = _walk_grid(pool, l)
    ny, nx = grid.shape
    cell, x0, y0 = (float(pool.lay_f[l, c]) for c in (LF_CELL, LF_X0, LF_Y0))
    rows, cols = np.mgrid[0:ny, 0:nx]
    xs, ys = x0 + (cols + 0.5) * cell, y0 + (rows + 0.5) * cell
    src, dst, mx, my = [], [], [], []
    for a, b, xa, xb, ya, yb in (
        (grid[:, :-1], grid[:, 1:], xs[:, :-1], xs[:, 1:], ys[:, :-1], ys[:, 1:]),
        (grid[:-1, :], grid[1:, :], xs[:-1, :], xs[1:, :], ys[:-1, :], ys[1:, :]),
    ):
        m = (a >= 0) & (b >= 0) & (a != b)
        ex, ey = (xa[m] + xb[m]) / 2, (ya[m] + yb[m]) / 2
        src += [a[m], b[m]]
        dst += [b[m], a[m]]
        mx += [ex, ex]
        my += [ey, ey]
    ends = np.flatnonzero((link >= 0) & walk)
    if len(ends):
        to = link[ends]
        ok = walk[to] & (node[to] != node[ends])
        ends, to = ends[ok], to[ok]
        src.append(node[ends])
        dst.append(node[to])
        mx.append(xs.ravel()[ends])
        my.append(ys.ravel()[ends])
    key = np.concatenate(src) * N + np.concatenate(dst)
    ex, ey = np.concatenate(mx), np.concatenate(my)
    count = np.maximum(np.bincount(key, minlength=N * N), 1)
    cx = np.bincount(key, ex, minlength=N * N) / count
    cy = np.bincount(key, ey, minlength=N * N) / count
    # The shared edge nearest the edges' mean: on the opening itself, where two nodes touch along a
    # bent line or in two places (the building graph's segments are cut by distance, not by walls).
    order = np.lexsort(((ex - cx[key]) ** 2 + (ey - cy[key]) ** 2, key))
    first = order[np.r_[0, np.flatnonzero(np.diff(key[order])) + 1]] if len(key) else order
    ox = np.full(N * N, np.nan, np.float32)
    oy = np.full(N * N, np.nan, np.float32)
    ox[key[first]] = ex[first]
    oy[key[first]] = ey[first]
    return ox, oy


class _WalkGrid(NamedTuple):
    node: np.ndarray  # int64 per cell, the building-graph node (layout-local), -1 off the graph
    walk: np.ndarray  # bool per cell: on the graph and the shooter may enter it
    grid: np.ndarray  # node where ``walk``, else -1, as the layout's (ny, nx) grid
    link: np.ndarray  # per cell, the layout-local cell a stair link leads to, -1


def _walk_grid(pool, l: int) -> _WalkGrid:
    """Layout ``l``'s cells the shooter walks on, by node: what the walking table and the openings are read from."""
    ny, nx, off = (int(pool.lay_i[l, c]) for c in (LI_NY, LI_NX, LI_CELL_OFF))
    node = pool.cell_node[off : off + ny * nx].astype(np.int64)
    walk = (node >= 0) & ((pool.cell_flags[off : off + ny * nx] & F_SHOOTER) == 0)
    grid = np.where(walk, node, -1).reshape(ny, nx)
    return _WalkGrid(node=node, walk=walk, grid=grid, link=pool.cell_link[off : off + ny * nx])


def _solve(pool, l: int, N: int) -> tuple[np.ndarray, np.ndarray]:
    """Layout ``l``'s ``N x N`` distances (float32) and next nodes (int32)."""
    noff = int(pool.lay_i[l, LI_NODE_OFF])
    node, walk, grid, link = _walk_grid(pool, l)
    pairs = [
        np.stack([grid[:, :-1].ravel(), grid[:, 1:].ravel()], axis=1),
        np.stack([grid[:-1, :].ravel(), grid[1:, :].ravel()], axis=1),
    ]
    src = np.flatnonzero((link >= 0) & walk)
    linked = np.stack([node[src], np.where(walk[link[src]], node[link[src]], -1)], axis=1) if len(src) else None
    touch = np.concatenate(pairs)
    touch = touch[(touch[:, 0] >= 0) & (touch[:, 1] >= 0) & (touch[:, 0] != touch[:, 1])]
    x = pool.node_x[noff : noff + N].astype(np.float64)
    y = pool.node_y[noff : noff + N].astype(np.float64)
    length = np.maximum(np.hypot(x[touch[:, 0]] - x[touch[:, 1]], y[touch[:, 0]] - y[touch[:, 1]]), 1e-3)
    if linked is not None:
        linked = linked[(linked[:, 1] >= 0) & (linked[:, 0] != linked[:, 1])]
        touch = np.concatenate([touch, linked])
        length = np.concatenate([length, np.full(len(linked), LINK_M)])
    # Duplicates sum in a COO matrix: keep each pair's one length by taking the unique pairs first.
    key = np.minimum(touch[:, 0], touch[:, 1]) * N + np.maximum(touch[:, 0], touch[:, 1])
    key, first = np.unique(key, return_index=True)
    a, b = np.divmod(key, N)
    w = length[first]
    graph = coo_matrix((np.r_[w, w], (np.r_[a, b], np.r_[b, a])), shape=(N, N)).tocsr()
    dist, pred = dijkstra(graph, directed=True, return_predecessors=True)
    # pred[j, i] is the node before i on the walk from j to i: the node a walk from i to j enters next.
    succ = pred.T.astype(np.int32)
    succ[succ < 0] = -1
    np.fill_diagonal(succ, np.arange(N, dtype=np.int32))
    return dist.astype(np.float32), succ
