"""Occupant shortest paths on a :class:`~asi_design.world.grid.Grid`: one distance field per goal.

The walk graph is 8-connected over occupant-walkable cells, edges ``cell`` and ``cell * sqrt 2``
long, and a diagonal step needs both orthogonal neighbours free (no corner cutting, so a wall
one cell thick is never crossed diagonally). networkx is the graph's model and API
(:func:`walk_graph`); the fields are solved on the same graph as a scipy CSR matrix with
``scipy.sparse.csgraph.dijkstra``, one multi-source call per goal (the goal's cells are the
sources). That split is measured, not assumed: on the reference office building the networkx
graph and running its Dijkstra once per goal costs about 2 s, the CSR build plus all csgraph
solves a few tens of milliseconds (``benchmarks/bench_raster.py`` prints both).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from asi_design.world.grid import GOAL_ENTRANCE, GOAL_EXIT, GOAL_HIDING, Grid, NavFields, NavPhase
from asi_design.world.stairs import link_pairs

if TYPE_CHECKING:  # networkx costs 0.15 s to import: only the graph builders need it
    import networkx as nx

__all__ = [
    "LINK_COST",
    "Reachability",
    "WalkGraph",
    "cell_index",
    "compute_fields",
    "goal_cells",
    "goal_distances",
    "reachability",
    "walk_csr",
    "walk_graph",
]

LINK_COST = 1e-3
"""m: the walk graph's length of a stair link (csgraph drops edges of length 0); the flight's
walking length is its corridor's."""

# (drow, dcol) of the four forward neighbours; the other four are their reverses.
_STEPS = ((0, 1), (1, 0), (1, 1), (1, -1))


class WalkGraph:
    """The walk graph as a CSR matrix over compact node ids, with the cell <-> node maps.

    Attributes:
        matrix: ``scipy.sparse.csr_matrix`` ``(n, n)``, symmetric, edge lengths in metres.
        node_cell: int64 ``(n,)``, flat grid index of each node.
        cell_node: int64 ``(ny * nx,)``, node id of each cell, -1 for cells occupants cannot enter.
    """

    __slots__ = ("cell_node", "matrix", "node_cell", "shape")

    def __init__(self, matrix: csr_matrix, node_cell: np.ndarray, cell_node: np.ndarray, shape: tuple[int, int]):
        self.matrix = matrix
        self.node_cell = node_cell
        self.cell_node = cell_node
        self.shape = shape

    @property
    def n_nodes(self) -> int:
        return len(self.node_cell)


def walk_csr(grid: Grid, walk: np.ndarray | None = None, *, links: bool = True) -> WalkGraph:
    """Build the walk graph directly as a CSR matrix (vectorised; no Python loop over cells).

    ``walk`` replaces ``grid.walkable`` (the floor of a later phase, :meth:`Grid.walkable_at`);
    ``links=False`` leaves the stair links out (each storey and flight a graph of its own).
    """
    walk = grid.walkable if walk is None else walk
    ny, nx_ = walk.shape
    node_cell = np.flatnonzero(walk.ravel())
    cell_node = np.full(ny * nx_, -1, dtype=np.int64)
    cell_node[node_cell] = np.arange(len(node_cell))
    idx = np.arange(ny * nx_).reshape(ny, nx_)
    pad = np.zeros((ny + 2, nx_ + 2), dtype=bool)
    pad[1:-1, 1:-1] = walk
    src, dst, wts = [], [], []
    for di, dj in _STEPS:
        ok = walk & pad[1 + di : ny + 1 + di, 1 + dj : nx_ + 1 + dj]
        if di and dj:  # no corner cutting
            ok &= pad[1 + di : ny + 1 + di, 1 : nx_ + 1] & pad[1 : ny + 1, 1 + dj : nx_ + 1 + dj]
        a = idx[ok]
        b = a + di * nx_ + dj
        w = grid.cell * (math.sqrt(2.0) if di and dj else 1.0)
        src += [cell_node[a], cell_node[b]]
        dst += [cell_node[b], cell_node[a]]
        wts.append(np.full(2 * len(a), w))
    la, lb = link_pairs(grid.link if links else None, walk)
    if len(la):  # a stair's ends and the storeys' floors: one step of LINK_COST (each direction listed)
        src.append(cell_node[la])
        dst.append(cell_node[lb])
        wts.append(np.full(len(la), LINK_COST))
    n = len(node_cell)
    m = csr_matrix((np.concatenate(wts), (np.concatenate(src), np.concatenate(dst))), shape=(n, n))
    return WalkGraph(m, node_cell, cell_node, (ny, nx_))


def walk_graph(grid: Grid, wg: WalkGraph | None = None) -> nx.Graph:
    """The walk graph as a networkx ``Graph``: nodes are ``(row, col)``, edges carry ``weight``.

    This is the API for inspection and ad-hoc queries; the fields do not go through it.
    """
    wg = wg or walk_csr(grid)
    import networkx as nx

    g = nx.from_scipy_sparse_array(wg.matrix, edge_attribute="weight")
    rows, cols = np.divmod(wg.node_cell, grid.nx)
    nx.relabel_nodes(g, dict(zip(range(wg.n_nodes), zip(rows.tolist(), cols.tolist()))), copy=False)
    return g


def goal_cells(grid: Grid, walk: np.ndarray | None = None) -> tuple[tuple[str, ...], np.ndarray, list[np.ndarray]]:
    """Goal names, kinds and walkable flat cell indices: open exits first, then hiding places."""
    walk = (grid.walkable if walk is None else walk).ravel()
    names, kinds, cells = [], [], []
    eid = grid.exit_id.ravel()
    for k, name in enumerate(grid.exit_names):
        names.append(name)
        kinds.append(GOAL_ENTRANCE if grid.exit_is_entrance[k] else GOAL_EXIT)
        cells.append(np.flatnonzero((eid == k) & walk))
    hid = grid.hiding_id.ravel()
    for k, name in enumerate(grid.hiding_names):
        names.append(name)
        kinds.append(GOAL_HIDING)
        cells.append(np.flatnonzero((hid == k) & walk))
    return tuple(names), np.asarray(kinds, dtype=np.int8), cells


def compute_fields(grid: Grid, wg: WalkGraph | None = None) -> NavFields:
    """Distance and next-hop fields toward every goal, and what reaches none.

    A grid with doors that close to occupants gets one more set of fields per closing time
    (``NavFields.phases``), each solved on the floor that is left from then on.

    A goal is unreachable when none of its cells lies in the walkable region of the shooter
    spawn (the largest region if the plan has no spawn). A sealed region is a connected walkable
    region containing no goal cell at all.
    """
    wg = wg or walk_csr(grid)
    names, kinds, _cells = goal_cells(grid)
    dist, hop, nearest = _solve(grid, wg, None)
    phases = []
    for t in grid.occupant_phase_times:  # doors that close to occupants: one more set of fields each
        walk = grid.walkable_at(t)
        d, h, near = _solve(grid, walk_csr(grid, walk), walk)
        phases.append(NavPhase(start=t, dist=d, next_hop=h, nearest=near))
    reach = reachability(grid, wg)
    return NavFields(
        goal_names=names,
        goal_kind=kinds,
        dist=dist,
        next_hop=hop,
        nearest=nearest,
        unreachable_goals=reach.unreachable_goals,
        sealed_cells=reach.sealed_cells,
        sealed_regions=reach.sealed_regions,
        phases=tuple(phases),
    )


def _solve(grid: Grid, wg: WalkGraph, walk: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distance, next-hop and nearest-goal fields on one walk graph (one multi-source Dijkstra per goal)."""
    ny, nx_ = grid.shape
    _names, _kinds, cells = goal_cells(grid, walk)
    G = len(cells)
    dist = np.full((G, ny * nx_), np.inf, dtype=np.float32)
    hop = np.full((G, ny * nx_), -1, dtype=np.int32)
    for g, gc in enumerate(cells):
        if not len(gc):
            continue
        d, pred, _ = dijkstra(
            wg.matrix, directed=True, indices=wg.cell_node[gc], return_predecessors=True, min_only=True
        )
        dist[g, wg.node_cell] = d
        reach = np.isfinite(d)
        nh = np.where(pred >= 0, wg.node_cell[np.maximum(pred, 0)], wg.node_cell)
        hop[g, wg.node_cell[reach]] = nh[reach]
    dist = dist.reshape(G, ny, nx_)
    hop = hop.reshape(G, ny, nx_)
    if G:
        nearest = np.argmin(dist, axis=0).astype(np.int16)
        nearest[~np.isfinite(dist.min(axis=0))] = -1
    else:
        nearest = np.full((ny, nx_), -1, dtype=np.int16)
    return dist, hop, nearest


@dataclass(frozen=True)
class Reachability:
    """What reaches what, from connected components alone (no distance solve).

    Attributes:
        unreachable_goals: goals with no cell in the shooter spawn's walkable region.
        sealed_cells: walkable cells in regions that contain no goal cell.
        sealed_regions: a world point in each such region (the cell nearest its centroid),
            largest region first.
        sealed_sizes: cell counts of those regions, same order.
        separate_goals: the unreachable goals that still serve floor of their own with a way
            out of it (a second dwelling of a duplex, a wing with no door to the rest, a hiding
            place there): a design fact worth a warning, not a broken plan.
    """

    unreachable_goals: tuple[str, ...]
    sealed_cells: int
    sealed_regions: tuple[tuple[float, float], ...]
    sealed_sizes: tuple[int, ...]
    separate_goals: tuple[str, ...] = ()


def reachability(grid: Grid, wg: WalkGraph | None = None) -> Reachability:
    """Unreachable goals and sealed regions of ``grid``; cheap (one connected-components pass)."""
    wg = wg or walk_csr(grid)
    names, kinds, cells = goal_cells(grid)
    if not wg.n_nodes:
        return Reachability(tuple(names), 0, (), ())
    n_comp, label = connected_components(wg.matrix, directed=False)
    size = np.bincount(label, minlength=n_comp)
    spawn_nodes = wg.cell_node[np.flatnonzero(grid.spawn.ravel())]
    spawn_nodes = spawn_nodes[spawn_nodes >= 0]
    main = np.unique(label[spawn_nodes]) if len(spawn_nodes) else np.array([np.argmax(size)])
    has_goal = np.zeros(n_comp, dtype=bool)
    has_exit = np.zeros(n_comp, dtype=bool)
    found = []
    for name, kind, gc in zip(names, kinds, cells):
        comps = label[wg.cell_node[gc]] if len(gc) else np.zeros(0, dtype=label.dtype)
        comps = comps[comps >= 0] if len(comps) else comps
        has_goal[comps] = True
        if kind != GOAL_HIDING:
            has_exit[comps] = True
        found.append((name, kind, gc, comps))
    unreachable, separate = [], []
    for name, _kind, gc, comps in found:
        if not np.isin(comps, main).any():
            unreachable.append(name)
            # Floor of its own beyond the goal's cells (4 m2 and more), and a way out of it: a
            # separate part of the building (a hiding place in a room without a door is not).
            own = np.unique(comps)
            if len(comps) and size[own].sum() > len(gc) + 4.0 / grid.cell**2 and has_exit[own].any():
                separate.append(name)
    sealed = np.flatnonzero(~has_goal)
    sealed = sealed[np.argsort(-size[sealed], kind="stable")]
    regions = []
    if len(sealed):
        rc = np.column_stack(np.divmod(wg.node_cell, grid.nx)).astype(np.float64)
        for comp in sealed:
            pts = rc[label == comp]
            best = pts[np.argmin(((pts - pts.mean(axis=0)) ** 2).sum(axis=1))]
            x, y = grid.cell_to_world(best)
            regions.append((round(float(x), 3), round(float(y), 3)))
    return Reachability(
        tuple(unreachable),
        int(size[sealed].sum()),
        tuple(regions),
        tuple(int(n) for n in size[sealed]),
        tuple(separate),
    )


def cell_index(grid: Grid, xy) -> int:
    """Flat index of the cell holding the world point ``xy``; -1 when it is off the grid."""
    r, c = (int(v) for v in grid.world_to_cell(np.asarray(xy, dtype=float)))
    if not (0 <= r < grid.ny and 0 <= c < grid.nx):
        return -1
    return r * grid.nx + c


def goal_distances(grid: Grid, nav: NavFields, xy) -> dict[str, float]:
    """Walking distance in metres from the world point ``xy`` to every goal (``inf`` if none)."""
    k = cell_index(grid, xy)
    if k < 0:
        return dict.fromkeys(nav.goal_names, math.inf)
    flat = nav.dist.reshape(len(nav.goal_names), -1)
    return {n: float(flat[g, k]) for g, n in enumerate(nav.goal_names)}
