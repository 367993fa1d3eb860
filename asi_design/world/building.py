"""The building as a graph people reason over: rooms, corridor segments, doors, exits, hiding places.

Occupants do not think in grid cells; they think "out of this office, down the corridor, through
the door by the stairs". :func:`label_nodes` cuts a plan's raster into those pieces, and
:func:`building_graph` makes them a :class:`networkx.Graph`:

- every open **exit** (the main entrance too) and every **hiding place** is a node (goal ``g`` of
  the navigation fields is node ``g``, so the simulator needs no translation table);
- every interior **door** with cells in the raster is a node (``Grid.door_id``);
- the rest of the floor falls into **rooms**: the regions the doors and exits separate. A room
  larger than :data:`SEGMENT_M` across (a long corridor, an open-plan floor) is cut into
  **segments** no more than about that across (farthest-point seeds on walking distance, each
  cell to its nearest seed), so "the shooter is in the corridor" means a stretch of corridor,
  not the whole circulation of a floor. A room whose floor area per metre of walking extent is
  under :data:`CORRIDOR_WIDTH_M` is a corridor.

Edges join nodes whose cells touch, with the shared boundary (``width``, m) and the distance
between the nodes' representative points (``length``, m). Doors and exits carry their clear
width and their capacity at :data:`~asi_design.core.defaults.DOOR_FLOW` (persons/s); hiding
places their capacity in people; rooms their floor area.

Routes: :func:`node_routes` follows the per-cell next-hop fields (scipy's csgraph keeps those,
:mod:`asi_design.world.navigation`) and records, for every node and goal, the node an occupant
walking to that goal enters next: the graph path its walk takes. The simulator checks those
paths against where an occupant saw or heard the shooter (run or hide, ``SimConfig.run_hide``).
"""

from __future__ import annotations

import dataclasses
import math
import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import ndimage
from scipy.sparse.csgraph import dijkstra

from asi_design.core.defaults import DOOR_FLOW
from asi_design.world.grid import GOAL_HIDING, Grid, NavFields
from asi_design.world.navigation import walk_csr

if TYPE_CHECKING:  # networkx costs 0.15 s to import: only the graph builders need it
    import networkx as nx

__all__ = [
    "CORRIDOR_WIDTH_M",
    "NODE_KINDS",
    "SEGMENT_M",
    "BuildingNodes",
    "building_graph",
    "describe_node",
    "exit_catchment",
    "label_nodes",
    "label_rooms",
    "named_rooms",
    "node_routes",
    "with_building",
]

SEGMENT_M = 10.0
"""Rooms and corridors wider than this (walking distance, m) are cut into segments about this across."""
CORRIDOR_WIDTH_M = 3.5
"""A room with less floor area per metre of walking extent than this (m) is a corridor."""
NODE_KINDS = ("exit", "entrance", "hiding", "door", "room", "corridor")
_FOUR = ndimage.generate_binary_structure(2, 1)


@dataclass(frozen=True, eq=False)
class BuildingNodes:
    """The graph's nodes as cell labels.

    Attributes:
        node_id: int32 ``(ny, nx)``: the node of every walkable cell, -1 elsewhere.
        kinds, names: per node, one of :data:`NODE_KINDS` and a name (exit, hiding-place and door
            ids; ``room 3``, ``corridor 1`` and, for segments, ``corridor 1.2``).
        xy: float64 ``(N, 2)``: a representative point of each node (the cell nearest its centre).
        area: float64 ``(N,)``: floor area in m2.
        room: int32 ``(N,)``: the room (region) a segment belongs to, -1 for exits, doors, hiding places.
        room_names: the rooms' names, indexed by ``room``.
    """

    node_id: np.ndarray
    kinds: tuple[str, ...]
    names: tuple[str, ...]
    xy: np.ndarray
    area: np.ndarray
    room: np.ndarray
    room_names: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        return len(self.kinds)


def label_rooms(grid: Grid) -> tuple[np.ndarray, int]:
    """Rooms only: the walkable regions the doors, exits and hiding places separate (no segments).

    Returns ``(label, n)``: int32 ``(ny, nx)`` with rooms ``0..n-1`` and -1 elsewhere. Cheap (one
    connected-components pass), for messages that name rooms.
    """
    rest = _rest(grid)
    label, n = ndimage.label(rest, structure=_FOUR)
    return (label - 1).astype(np.int32), int(n)


def named_rooms(grid: Grid) -> tuple[np.ndarray, tuple[str, ...]]:
    """:func:`label_rooms` with each room's name, as the graph's nodes name them (``room 3``, ``corridor 1``)."""
    label, n = label_rooms(grid)
    return label, _room_names(grid, label, n)


def _rest(grid: Grid) -> np.ndarray:
    door = grid.door_id if grid.door_id is not None else np.full(grid.shape, -1, np.int16)
    return grid.walkable & (grid.exit_id < 0) & (grid.hiding_id < 0) & (door < 0)


def label_nodes(grid: Grid) -> BuildingNodes:
    """Cut ``grid``'s walkable floor into the graph's nodes (see the module docstring).

    Remembered per grid while the grid lives: the design check and the report's exit catchments
    both ask for the nodes of the one cached world (each labelling takes about 50 ms on the office).
    Treat the arrays of the result as read-only.
    """
    nodes = _NODES.get(grid)
    if nodes is None:
        nodes = _NODES[grid] = _label_nodes(grid)
    return nodes


_NODES: weakref.WeakKeyDictionary[Grid, BuildingNodes] = weakref.WeakKeyDictionary()  # Grid hashes by identity


def _label_nodes(grid: Grid) -> BuildingNodes:
    ny, nx_ = grid.shape
    walk = grid.walkable
    node = np.full((ny, nx_), -1, np.int32)
    kinds: list[str] = []
    names: list[str] = []
    rooms: list[int] = []
    for k, name in enumerate(grid.exit_names):
        node[(grid.exit_id == k) & walk] = len(kinds)
        kinds.append("entrance" if grid.exit_is_entrance[k] else "exit")
        names.append(name)
        rooms.append(-1)
    for h, name in enumerate(grid.hiding_names):
        node[(grid.hiding_id == h) & walk & (node < 0)] = len(kinds)
        kinds.append("hiding")
        names.append(name)
        rooms.append(-1)
    if grid.door_id is not None:
        for d, name in enumerate(grid.door_names):
            cells = (grid.door_id == d) & walk & (node < 0)
            if cells.any():
                node[cells] = len(kinds)
                kinds.append("door")
                names.append(name)
                rooms.append(-1)
    room_label, n_rooms = label_rooms(grid)
    room_names = _room_names(grid, room_label, n_rooms)
    if n_rooms:
        seg, seg_room = _segments(grid, room_label, n_rooms)
        base = len(kinds)
        node[seg >= 0] = base + seg[seg >= 0]
        counts: dict[int, int] = {}
        for r in seg_room:
            counts[r] = counts.get(r, 0) + 1
        seen: dict[int, int] = {}
        for r in seg_room:
            seen[r] = seen.get(r, 0) + 1
            kinds.append("corridor" if room_names[r].startswith("corridor") else "room")
            names.append(room_names[r] if counts[r] == 1 else f"{room_names[r]}.{seen[r]}")
            rooms.append(int(r))
    N = len(kinds)
    xy, area = _points(grid, node, N)
    return BuildingNodes(
        node_id=node,
        kinds=tuple(kinds),
        names=tuple(names),
        xy=xy,
        area=area,
        room=np.asarray(rooms, np.int32),
        room_names=room_names,
    )


def _room_names(grid: Grid, label: np.ndarray, n: int) -> tuple[str, ...]:
    """``room K`` or ``corridor K`` (each numbered from 1 on its own), in label order.

    A corridor is narrow and long: its typical width (from the distance of its cells to its edge:
    in a strip of width ``w`` three quarters of the cells lie within ``3 w / 8`` of an edge) is at
    most :data:`CORRIDOR_WIDTH_M`, and its area at least four squares of that width.
    """
    if not n:
        return ()
    flat = label.ravel()
    area = np.bincount(flat[flat >= 0], minlength=n) * grid.cell**2
    edge = (ndimage.distance_transform_edt(label >= 0) * grid.cell).ravel()
    keep = flat >= 0
    lab, val = flat[keep], edge[keep]
    order = np.lexsort((val, lab))
    lab, val = lab[order], val[order]
    start = np.searchsorted(lab, np.arange(n))
    stop = np.searchsorted(lab, np.arange(n), side="right")
    out = []
    counters = {"room": 0, "corridor": 0}
    for r in range(n):
        q = val[start[r] + int(0.75 * max(stop[r] - start[r] - 1, 0))] if stop[r] > start[r] else 0.0
        width = q * 8.0 / 3.0
        kind = "corridor" if width <= CORRIDOR_WIDTH_M and area[r] >= 4.0 * width * width else "room"
        counters[kind] += 1
        out.append(f"{kind} {counters[kind]}")
    return tuple(out)


def _segments(grid: Grid, room_label: np.ndarray, n_rooms: int) -> tuple[np.ndarray, list[int]]:
    """Segments of every room: farthest-point seeds on walking distance until every cell lies
    within ``SEGMENT_M / 2`` of one, each cell to its nearest seed. Returns the segment label
    ``(ny, nx)`` (-1 elsewhere) and each segment's room."""
    rest = room_label >= 0
    wg = walk_csr(grid, rest)
    lab_of_node = room_label.ravel()[wg.node_cell]
    seg = np.full(room_label.size, -1, np.int32)
    seg_room: list[int] = []
    radius = SEGMENT_M / 2.0
    order = np.argsort(lab_of_node, kind="stable")
    bounds = np.searchsorted(lab_of_node[order], np.arange(n_rooms + 1))
    for r in range(n_rooms):
        idx = order[bounds[r] : bounds[r + 1]]
        if not len(idx):
            continue
        cells = wg.node_cell[idx]
        if len(idx) * grid.cell**2 <= (radius**2) * 2:  # small: one node, no solve
            seg[cells] = len(seg_room)
            seg_room.append(r)
            continue
        m = wg.matrix[idx][:, idx]
        d = dijkstra(m, directed=False, indices=0)
        first = int(np.argmax(np.where(np.isfinite(d), d, -1)))
        seeds = [first]
        mind = dijkstra(m, directed=False, indices=first)
        mind = np.where(np.isfinite(mind), mind, 0.0)
        while mind.max() > radius:
            s = int(np.argmax(mind))
            seeds.append(s)
            ds = dijkstra(m, directed=False, indices=s, limit=float(mind.max()))
            mind = np.minimum(mind, ds)
        if len(seeds) == 1:
            seg[cells] = len(seg_room)
            seg_room.append(r)
            continue
        _d, _p, src = dijkstra(m, directed=False, indices=seeds, min_only=True, return_predecessors=True)
        rank = np.full(len(idx), 0, np.int64)
        rank[seeds] = np.arange(len(seeds))
        seg[cells] = len(seg_room) + rank[np.maximum(src, 0)]
        seg_room.extend([r] * len(seeds))
    return seg.reshape(room_label.shape), seg_room


def _points(grid: Grid, node: np.ndarray, N: int) -> tuple[np.ndarray, np.ndarray]:
    """A representative point (the node's cell nearest the mean of its cells) and the area of each node."""
    flat = node.ravel()
    ok = flat >= 0
    ids = flat[ok]
    cells = np.flatnonzero(ok)
    rows, cols = np.divmod(cells, grid.nx)
    cnt = np.bincount(ids, minlength=N).astype(np.float64)
    mr = np.bincount(ids, rows, minlength=N) / np.maximum(cnt, 1)
    mc = np.bincount(ids, cols, minlength=N) / np.maximum(cnt, 1)
    d2 = (rows - mr[ids]) ** 2 + (cols - mc[ids]) ** 2
    order = np.lexsort((d2, ids))
    first = order[np.r_[0, np.flatnonzero(np.diff(ids[order])) + 1]] if len(order) else np.zeros(0, np.int64)
    xy = np.full((N, 2), np.nan)
    pick = ids[first]
    xy[pick] = grid.cell_to_world(np.column_stack([rows[first], cols[first]]))
    return xy, cnt * grid.cell**2


def node_routes(grid: Grid, nav: NavFields, node_id: np.ndarray, n_nodes: int) -> np.ndarray:
    """``[phase, g, a]``: the node an occupant walking from node ``a`` toward goal ``g`` enters next.

    For every cell, the walk to ``g`` (the next-hop field of that phase) is followed to the first
    cell of another node (pointer doubling over the field, vectorised); a node's next node is the
    one most of its cells' walks enter. -1 at the goal's own node, -2 where ``g`` is out of reach.
    """
    G = len(nav.goal_names)
    out = np.full((nav.n_phases, G, n_nodes), -2, np.int16)
    if not G or not n_nodes:
        return out
    lab = node_id.ravel().astype(np.int64)
    here = np.arange(lab.size)
    for p in range(nav.n_phases):
        hop_all = nav.phase(p).next_hop.reshape(G, -1)
        for g in range(G):
            h = hop_all[g].astype(np.int64)
            ok = (h >= 0) & (lab >= 0)
            nh = np.where(ok, h, here)
            jump = np.where(ok & (nh != here) & (lab[nh] == lab), nh, here)
            for _ in range(64):  # doubling: 2^64 cells is more than any path
                nxt = jump[jump]
                if np.array_equal(nxt, jump):
                    break
                jump = nxt
            leave = nh[jump]
            enter = np.where(ok & (leave != jump), lab[leave], -1)
            src = lab[ok & (enter >= 0)]
            dst = enter[ok & (enter >= 0)]
            counts = np.bincount(src * n_nodes + dst, minlength=n_nodes * n_nodes).reshape(n_nodes, n_nodes)
            has = counts.max(axis=1) > 0
            row = np.where(has, counts.argmax(axis=1), -2)
            reach = np.bincount(lab[ok], minlength=n_nodes) > 0
            row[~has & reach] = -1  # every walk from here ends inside this node: the goal's own node
            if g < n_nodes:
                row[g] = -1
            out[p, g] = row.astype(np.int16)
    return out


def with_building(grid: Grid, nav: NavFields) -> NavFields:
    """``nav`` with the building graph's cell labels and routes (what the simulator reads)."""
    nodes = label_nodes(grid)
    routes = node_routes(grid, nav, nodes.node_id, nodes.n)
    return dataclasses.replace(nav, node_id=nodes.node_id, node_next=routes, node_xy=nodes.xy, node_names=nodes.names)


def building_graph(grid: Grid, nav: NavFields | None = None, *, nodes: BuildingNodes | None = None) -> nx.Graph:
    """The networkx graph of the building (see the module docstring for nodes, edges and attributes).

    Node keys are the node names; attributes ``kind``, ``index`` (the cell label), ``xy``,
    ``area`` (m2); doors and exits ``width`` (m) and ``capacity`` (persons/s at
    :data:`~asi_design.core.defaults.DOOR_FLOW`); hiding places ``capacity`` (people, ``None``
    unlimited) and ``protected``; rooms and corridors ``room`` (the room a segment is part of).
    With ``nav``, every room, corridor and door also gets ``exit``: the exit (or entrance) its
    floor walks to when every exit is open to it (:func:`exit_catchment`).
    """
    nodes = nodes or label_nodes(grid)
    import networkx as nx

    g = nx.Graph(name=grid.plan_name)
    widths = dict(zip(grid.exit_names, grid.exit_width)) if grid.exit_width else {}
    if grid.door_width:
        widths.update(zip(grid.door_names, grid.door_width))
    hcap = dict(zip(grid.hiding_names, grid.hiding_capacity))
    hprot = dict(zip(grid.hiding_names, grid.hiding_protected))
    for k, (kind, name) in enumerate(zip(nodes.kinds, nodes.names)):
        attrs = {"kind": kind, "index": k, "xy": tuple(float(v) for v in nodes.xy[k]), "area": float(nodes.area[k])}
        if kind in ("exit", "entrance", "door"):
            w = widths.get(name)
            attrs["width"] = None if w is None else float(w)
            attrs["capacity"] = None if w is None else round(DOOR_FLOW * float(w), 3)
        elif kind == "hiding":
            c = hcap.get(name, -1)
            attrs["capacity"] = None if c is None or c < 0 else int(c)
            attrs["protected"] = bool(hprot.get(name, False))
        else:
            attrs["room"] = nodes.room_names[int(nodes.room[k])]
        g.add_node(name, **attrs)
    lab = nodes.node_id
    pairs = [
        np.stack([lab[:, :-1].ravel(), lab[:, 1:].ravel()], axis=1),
        np.stack([lab[:-1, :].ravel(), lab[1:, :].ravel()], axis=1),
    ]
    pr = np.concatenate(pairs)
    pr = pr[(pr[:, 0] >= 0) & (pr[:, 1] >= 0) & (pr[:, 0] != pr[:, 1])]
    pr = np.sort(pr, axis=1)
    uniq, cnt = np.unique(pr, axis=0, return_counts=True)
    for (a, b), c in zip(uniq.tolist(), cnt.tolist()):
        na, nb = nodes.names[a], nodes.names[b]
        length = float(math.dist(nodes.xy[a], nodes.xy[b]))
        g.add_edge(na, nb, width=round(c * grid.cell, 3), length=round(length, 3))
    if nav is not None:
        for name, exit_name in exit_catchment(grid, nav, nodes).items():
            g.nodes[name]["exit"] = exit_name
    return g


def exit_catchment(grid: Grid, nav: NavFields, nodes: BuildingNodes | None = None) -> dict[str, str]:
    """Room, corridor and door -> the exit (or entrance) most of its floor is nearest to by path."""
    nodes = nodes or label_nodes(grid)
    exits = [g for g, k in enumerate(nav.goal_kind) if k != GOAL_HIDING]
    if not exits:
        return {}
    d = nav.dist[exits].reshape(len(exits), -1)
    best = np.argmin(d, axis=0)
    reach = np.isfinite(d.min(axis=0))
    lab = nodes.node_id.ravel()
    out = {}
    keep = reach & (lab >= 0)
    counts = np.zeros((nodes.n, len(exits)), np.int64)
    np.add.at(counts, (lab[keep], best[keep]), 1)
    for k, kind in enumerate(nodes.kinds):
        if kind in ("room", "corridor", "door") and counts[k].sum():
            out[nodes.names[k]] = nav.goal_names[exits[int(counts[k].argmax())]]
    return out


def describe_node(g: nx.Graph, name: str) -> str:
    """``corridor 2.3 near (21.9, 30.1), 38 m2`` or ``door-5 (0.9 m) near (21.0, 41.0)``."""
    a = g.nodes[name]
    x, y = a["xy"]
    if a["kind"] in ("door", "exit", "entrance") and a.get("width"):
        return f"{name} ({a['width']:g} m) near ({x:.1f}, {y:.1f})"
    return f"{name} near ({x:.1f}, {y:.1f}), {a['area']:.0f} m2"
