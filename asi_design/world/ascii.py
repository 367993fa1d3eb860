"""Tiny worlds drawn as text: test fixtures, examples and the benchmark's fallback world.

A real plan goes through ``raster`` and ``navigation``; this module builds the same
``(Grid, NavFields)`` contract straight from a character map, with its own small Dijkstra
(8-connected, no corner cutting), so the simulator can be exercised on geometry whose every
distance is known by hand. The first text line is the top (largest y) of the map.

Legend::

    ' '  outside (exterior)          '#'  exterior wall
    'w'  interior wall               'g'  glass: blocks movement, not sight
    'o'  obstacle (blocks all, not a wall)
    'L'  door that locks at ``lock_at`` seconds (blocks the shooter from then on)
    'D'  door: floor that is a doorway (each 4-connected group one door, its width the group's
         longer side); doors and exits pass at most ``SimConfig.door_flow`` persons/s per metre
    'X'  door that closes to occupants (and the shooter) at ``close_at`` seconds
    '.'  floor                       'S'  floor inside the shooter spawn area
    'M'  main entrance cell          '1'..'9'  exit cells (id ``exit-N``)
    'a'..'f'  hiding-place cells (id ``hide-X``)
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from asi_design.core.defaults import CELL
from asi_design.core.errors import SimulationError
from asi_design.world.building import with_building
from asi_design.world.grid import (
    GOAL_ENTRANCE,
    GOAL_EXIT,
    GOAL_HIDING,
    WALL_EXTERIOR,
    WALL_INTERIOR,
    WALL_NONE,
    Grid,
    NavFields,
    NavPhase,
)

__all__ = ["demo_office", "nav_fields", "world_from_ascii"]

_HIDE = "abcdef"
_EXITS = "123456789"


def world_from_ascii(
    text: str,
    *,
    cell: float = 1.0,
    origin: tuple[float, float] = (0.0, 0.0),
    occupants: int = 100,
    capacities: dict[str, int] | None = None,
    protected: tuple[str, ...] = (),
    lock_at: float = 0.0,
    close_at: float = 0.0,
    name: str = "ascii",
) -> tuple[Grid, NavFields]:
    """Build ``(Grid, NavFields)`` from a character map (see the module docstring)."""
    lines = list(text.strip("\n").split("\n"))
    width = max(len(ln) for ln in lines)
    chars = np.array([list(ln.ljust(width)) for ln in lines[::-1]])
    outside = (chars == " ") | (chars == "#")
    ext = outside
    interior = (chars == "w") | (chars == "g")
    obstacle = chars == "o"
    blocks_occ = ext | interior | obstacle
    blocks_sight = ext | (chars == "w") | obstacle
    wall_kind = np.where(ext, WALL_EXTERIOR, np.where(interior, WALL_INTERIOR, WALL_NONE)).astype(np.uint8)
    exit_names: list[str] = []
    is_ent: list[bool] = []
    exit_id = np.full(chars.shape, -1, np.int16)
    if (chars == "M").any():
        exit_id[chars == "M"] = len(exit_names)
        exit_names.append("entrance")
        is_ent.append(True)
    for d in _EXITS:
        if (chars == d).any():
            exit_id[chars == d] = len(exit_names)
            exit_names.append(f"exit-{d}")
            is_ent.append(False)
    hiding_names: list[str] = []
    hiding_id = np.full(chars.shape, -1, np.int16)
    for h in _HIDE:
        if (chars == h).any():
            hiding_id[chars == h] = len(hiding_names)
            hiding_names.append(f"hide-{h}")
    caps = capacities or {}
    lock = chars == "L"
    close = chars == "X"
    lock_time = np.where(lock, np.float32(lock_at), np.float32(np.inf)).astype(np.float32)
    lock_time[close] = np.float32(close_at)
    occ_lock = np.where(close, np.float32(close_at), np.float32(np.inf)).astype(np.float32) if close.any() else None
    door_id, door_names, door_width = _doors(chars, cell)
    grid = Grid(
        cell=float(cell),
        origin=(float(origin[0]), float(origin[1])),
        blocks_shooter=blocks_occ.copy(),
        blocks_occupants=blocks_occ,
        blocks_sight=blocks_sight,
        wall_kind=wall_kind,
        exit_id=exit_id,
        hiding_id=hiding_id,
        spawn=chars == "S",
        inside=~outside,
        exit_names=tuple(exit_names),
        exit_is_entrance=tuple(is_ent),
        hiding_names=tuple(hiding_names),
        hiding_capacity=tuple(int(caps.get(n, -1)) for n in hiding_names),
        hiding_protected=tuple(n in protected for n in hiding_names),
        lock_time=lock_time if (lock | close).any() else None,
        occupant_lock_time=occ_lock,
        door_id=door_id,
        door_names=door_names,
        door_width=door_width,
        exit_width=tuple(_width(exit_id == k, cell) for k in range(len(exit_names))),
        plan_name=name,
        meta={"occupant_count": int(occupants)},
    )
    nav = nav_fields(grid)
    phases = []
    for t in grid.occupant_phase_times:
        later = nav_fields(dataclasses.replace(grid, blocks_occupants=~grid.walkable_at(t)))
        phases.append(NavPhase(start=t, dist=later.dist, next_hop=later.next_hop, nearest=later.nearest))
    return grid, with_building(grid, dataclasses.replace(nav, phases=tuple(phases)))


def _width(mask: np.ndarray, cell: float) -> float:
    """The clear width of an opening drawn as cells: its bounding box's longer side."""
    rows, cols = np.nonzero(mask)
    if not len(rows):
        return 0.0
    return float(max(rows.max() - rows.min() + 1, cols.max() - cols.min() + 1) * cell)


def _doors(chars: np.ndarray, cell: float) -> tuple[np.ndarray, tuple[str, ...], tuple[float, ...]]:
    """Door cells ('D', and 'X' that closes) as ``door_id``, one door per 4-connected group."""
    label, n = ndimage.label((chars == "D") | (chars == "X"))
    door_id = (label - 1).astype(np.int16)
    names = tuple(f"door-{k + 1}" for k in range(n))
    return door_id, names, tuple(_width(label == k + 1, cell) for k in range(n))


def nav_fields(grid: Grid) -> NavFields:
    """Per-goal shortest paths on ``grid.walkable`` (8-connected, no corner cutting)."""
    walk = grid.walkable
    ny, nx = walk.shape
    idx = np.arange(ny * nx).reshape(ny, nx)
    rows, cols, wts = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        r0, r1 = max(0, -dr), ny - max(0, dr)
        c0, c1 = max(0, -dc), nx - max(0, dc)
        a = walk[r0:r1, c0:c1] & walk[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        if dr and dc:  # diagonal only when both orthogonal neighbours are free
            a &= walk[r0 + dr : r1 + dr, c0:c1] & walk[r0:r1, c0 + dc : c1 + dc]
        src = idx[r0:r1, c0:c1][a]
        dst = idx[r0 + dr : r1 + dr, c0 + dc : c1 + dc][a]
        rows += [src, dst]
        cols += [dst, src]
        wts += [np.full(src.size * 2, grid.cell * (2**0.5 if dr and dc else 1.0))]
    graph = coo_matrix(
        (np.concatenate(wts), (np.concatenate(rows), np.concatenate(cols))), shape=(ny * nx, ny * nx)
    ).tocsr()
    goals: list[tuple[str, int, np.ndarray]] = []
    for k, name in enumerate(grid.exit_names):
        kind = GOAL_ENTRANCE if grid.exit_is_entrance[k] else GOAL_EXIT
        goals.append((name, kind, np.flatnonzero((grid.exit_id == k).ravel())))
    for k, name in enumerate(grid.hiding_names):
        goals.append((name, GOAL_HIDING, np.flatnonzero((grid.hiding_id == k).ravel() & walk.ravel())))
    G = len(goals)
    dist = np.full((G, ny, nx), np.inf, np.float32)
    nxt = np.full((G, ny, nx), -1, np.int32)
    for g, (_name, _kind, cells) in enumerate(goals):
        if cells.size == 0:
            raise SimulationError(f"goal {_name!r} has no walkable cell")
        d, pred, _src = dijkstra(graph, directed=False, indices=cells, min_only=True, return_predecessors=True)
        pred = pred.astype(np.int64)
        hop = np.where(pred >= 0, pred, -1)
        hop[cells] = cells
        hop[~np.isfinite(d)] = -1
        dist[g] = d.reshape(ny, nx)
        nxt[g] = hop.reshape(ny, nx)
    if G:
        nearest = np.where(np.isfinite(dist).any(axis=0), dist.argmin(axis=0), -1).astype(np.int16)
    else:
        nearest = np.full((ny, nx), -1, np.int16)
    return NavFields(
        goal_names=tuple(g[0] for g in goals),
        goal_kind=np.array([g[1] for g in goals], np.int8),
        dist=dist,
        next_hop=nxt,
        nearest=nearest,
    )


def demo_office(*, cell: float = CELL, occupants: int = 100) -> tuple[Grid, NavFields]:
    """A 60 m x 40 m office in the spirit of the study's plan: a central corridor, 10 m rooms
    north and south of it with 1 m doors, a main entrance west, six exits, four hiding rooms.

    For benchmarks and examples when no plan file is at hand; real plans come from ``raster``.
    """
    W, H = 60.0, 40.0
    nxc, nyc = int(round(W / cell)), int(round(H / cell))
    m = np.full((nyc, nxc), ".", dtype="<U1")  # row 0 = y 0 (bottom); flipped to text below

    def box(x0, y0, x1, y1, ch):
        m[int(round(y0 / cell)) : int(round(y1 / cell)), int(round(x0 / cell)) : int(round(x1 / cell))] = ch

    t = max(cell, 0.3)
    box(0, 0, W, t, "#")
    box(0, H - t, W, H, "#")
    box(0, 0, t, H, "#")
    box(W - t, 0, W, H, "#")
    for yw in (17.0, 23.0):  # corridor walls with a door into every room
        box(t, yw - 0.15, W - t, yw + 0.15, "w")
    for xw in range(10, 60, 10):
        box(xw - 0.075, t, xw + 0.075, 17.0, "w")
        box(xw - 0.075, 23.0, xw + 0.075, H - t, "w")
    for xd in range(5, 60, 10):
        box(xd - 0.5, 16.8, xd + 0.5, 17.2, ".")
        box(xd - 0.5, 22.8, xd + 0.5, 23.2, ".")
    box(0, 19.0, t, 21.0, "M")  # entrance west, into the corridor
    for k, (x0, y0, x1, y1) in enumerate(
        [
            (15, 0, 16, t),
            (35, 0, 36, t),
            (W - t, 19.5, W, 20.5),
            (45, H - t, 46, H),
            (25, H - t, 26, H),
            (55, 0, 56, t),
        ],
        start=1,
    ):
        box(x0, y0, x1, y1, str(k))
    for ch, (x0, y0, x1, y1) in zip("abcd", [(21, 2, 28, 8), (41, 32, 48, 38), (51, 2, 58, 8), (11, 32, 18, 38)]):
        box(x0, y0, x1, y1, ch)
    box(1.0, 18.0, 5.0, 22.0, "S")
    text = "\n".join("".join(r) for r in m[::-1])
    return world_from_ascii(text, cell=cell, occupants=occupants, name="demo-office")
