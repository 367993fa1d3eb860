"""Harm room by room on the building graph, as plain data for a variant's report.

"Most of the harm was in corridor 1.2" is what a designer acts on; the heat map says where, but
not which room to change. This module maps every harmed occupant of a variant's runs, and every
occupant where it stood at the start, to the building graph's node whose cell holds it
(:func:`~asi_design.world.building.label_nodes`, the names the exit catchments use), so the
report can list rooms and corridors by the harm in them. As with
:mod:`asi_design.runs.catchment`, analysis may not import the world, so the numbers are worked
out here (runs may) and handed over as names and floats.

Occupants at start are exact, not an expectation: the simulator places occupants uniformly on
the floor cells from each episode's key, so :func:`room_table` starts the episodes again (the
simulator's own reset, no step: a few milliseconds a hundred runs) and reads where everyone
stood. The reset must give each run's key and occupant count back; where it does not (records
of another version of the simulator), the start counts are left out rather than guessed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from asi_design.runs.catchment import _natural
from asi_design.runs.variant import Variant
from asi_design.sim.records import EpisodeRecord
from asi_design.sim.simulator import Simulator
from asi_design.world.build import build_world
from asi_design.world.building import BuildingNodes, label_nodes
from asi_design.world.grid import Grid

__all__ = ["LABEL_MIN_M2", "RoomRow", "RoomTable", "room_labels", "room_table"]

LABEL_MIN_M2 = 8.0
"""Rooms and corridor segments smaller than this (m2) are not named on the plan: their labels
would cover their neighbours' (the table still lists them)."""
_ROOM_KINDS = ("room", "corridor")
_ELSEWHERE = {"door": "doors", "exit": "exits", "entrance": "exits", "hiding": "hiding places", "": "off the floor"}
_ENVS = 256  # episodes restarted at once to find the occupants' starts


@dataclass(frozen=True, kw_only=True)
class RoomRow:
    """One room's (or corridor segment's) line of the table.

    Attributes:
        name: the building graph's name (``room 3``, ``corridor 1.2``), or for the lumped row
            ``elsewhere (doors, exits)``.
        kind: ``room``, ``corridor`` or ``elsewhere``.
        area_m2: floor area of the node(s).
        start_per_run: occupants standing there when the episode began, mean per run (exact);
            ``None`` where the starts could not be reproduced.
        harmed_per_run: occupants harmed there, mean per run.
        harm_share: that harm as a fraction of all harm over the runs (0 when nobody was harmed).
    """

    name: str
    kind: str
    area_m2: float
    start_per_run: float | None
    harmed_per_run: float
    harm_share: float


@dataclass(frozen=True, kw_only=True)
class RoomTable:
    """Harm per room of one variant's runs.

    Attributes:
        runs: the runs counted.
        rows: every room and corridor segment, most harmed per run first (then most occupants at
            the start, then in natural name order).
        elsewhere: harm and starts on doors, exits and hiding places lumped in one row; ``None``
            when there were none.
        harmed: harmed occupants over all the runs (the harm positions the records kept).
        starts_exact: the start counts are the simulator's own (``False``: left out).
    """

    runs: int
    rows: tuple[RoomRow, ...]
    elsewhere: RoomRow | None
    harmed: int
    starts_exact: bool


def room_labels(v: Variant, *, min_m2: float = LABEL_MIN_M2) -> tuple[tuple[str, float, float], ...]:
    """Names to write on the plan: ``(name, x, y)`` at each room's representative point (m).

    Rooms first, then corridor segments, each largest first, so where labels would overlap the
    figure keeps the larger rooms' names. The point is the node's cell nearest the mean of its
    cells: inside the room even where the room is L-shaped.
    """
    grid, _nav = build_world(v.plan, cell=v.cell, blocked_exits=v.blocked_exits)
    nodes = label_nodes(grid)
    keep = [k for k in range(nodes.n) if nodes.kinds[k] in _ROOM_KINDS and nodes.area[k] >= min_m2]
    keep.sort(key=lambda k: (nodes.kinds[k] != "room", -float(nodes.area[k]), _natural(nodes.names[k])))
    return tuple((nodes.names[k], float(nodes.xy[k, 0]), float(nodes.xy[k, 1])) for k in keep)


def room_table(v: Variant, records: Sequence[EpisodeRecord]) -> RoomTable:
    """The harmed per room of ``records`` (``v``'s runs), with each room's area and occupants at start."""
    grid, nav = build_world(v.plan, cell=v.cell, blocked_exits=v.blocked_exits)
    nodes = label_nodes(grid)
    runs = max(len(records), 1)
    harm_xy = np.asarray([p for r in records for p in r.harm_positions], np.float64).reshape(-1, 2)
    harm = _per_node(grid, nodes, harm_xy)
    starts = _starts(v, (grid, nav), records)
    start = _per_node(grid, nodes, starts) if starts is not None else None
    total = float(harm.sum())
    rows = []
    for k in range(nodes.n):
        if nodes.kinds[k] in _ROOM_KINDS:
            rows.append(_row(nodes.names[k], nodes.kinds[k], float(nodes.area[k]), k, harm, start, runs, total))
    rows.sort(key=lambda r: (-r.harmed_per_run, -(r.start_per_run or 0.0), _natural(r.name)))
    other = [k for k in range(nodes.n + 1) if k == nodes.n or nodes.kinds[k] not in _ROOM_KINDS]
    used = [k for k in other if harm[k] or (start is not None and start[k])]
    elsewhere = None
    if used:
        what = sorted({_ELSEWHERE[nodes.kinds[k] if k < nodes.n else ""] for k in used})
        area = float(sum(nodes.area[k] for k in used if k < nodes.n))
        elsewhere = _row(f"elsewhere ({', '.join(what)})", "elsewhere", area, used, harm, start, runs, total)
    return RoomTable(
        runs=len(records), rows=tuple(rows), elsewhere=elsewhere, harmed=int(total), starts_exact=start is not None
    )


def _row(
    name: str,
    kind: str,
    area: float,
    k: int | list[int],
    harm: np.ndarray,
    start: np.ndarray | None,
    runs: int,
    total: float,
) -> RoomRow:
    """One line: ``k`` a node index or a list of them (the last index, ``nodes.n``: off the floor)."""
    h = float(np.sum(harm[k]))
    return RoomRow(
        name=name,
        kind=kind,
        area_m2=round(area, 2),
        start_per_run=None if start is None else float(np.sum(start[k])) / runs,
        harmed_per_run=h / runs,
        harm_share=h / total if total else 0.0,
    )


def _per_node(grid: Grid, nodes: BuildingNodes, xy: np.ndarray) -> np.ndarray:
    """How many of the points ``xy`` (m) lie in each node's cells; the last entry counts those in none.

    A point on a cell's edge goes to the cell above and to the right (``Grid.world_to_cell``'s
    floor), as the simulator locates occupants.
    """
    rc = grid.world_to_cell(xy).reshape(-1, 2)
    ok = (rc[:, 0] >= 0) & (rc[:, 0] < grid.ny) & (rc[:, 1] >= 0) & (rc[:, 1] < grid.nx)
    node = np.full(len(rc), -1, np.int64)
    node[ok] = nodes.node_id[rc[ok, 0], rc[ok, 1]]
    node[node < 0] = nodes.n
    return np.bincount(node, minlength=nodes.n + 1)


def _starts(v: Variant, world, records: Sequence[EpisodeRecord]) -> np.ndarray | None:
    """Every occupant's start point ``(n, 2)`` over ``records``, by the simulator's own reset.

    Episode ``k`` of a run seed is a pure function of (seed, ``k``) whatever runs beside it, so
    restarting the runs' episode indices with ``v``'s configuration places everyone again where
    they stood. ``None`` if a restarted episode's key or occupant count differs from its record's.
    """
    if not records:
        return np.zeros((0, 2))
    by_seed: dict[int, list[EpisodeRecord]] = {}
    for r in records:
        by_seed.setdefault(r.seed, []).append(r)
    span = max(max(r.run_index for r in rs) - min(r.run_index for r in rs) + 1 for rs in by_seed.values())
    sim = Simulator(world, config=v.sim, n_envs=min(span, _ENVS), record=False, parallel=False)
    view = sim.policy_state.world
    assert view is not None
    out = []
    for seed, rs in by_seed.items():
        rs = sorted(rs, key=lambda r: r.run_index)
        while rs:
            first = rs[0].run_index
            chunk = [r for r in rs if r.run_index < first + sim.n_envs]
            rs = rs[len(chunk) :]
            sim.first_episode, sim.max_episodes = first, chunk[-1].run_index - first + 1
            sim.reset(seed)
            for r in chunk:
                i = r.run_index - first
                n = int(view.n_occupants[i])
                if int(sim.policy_state.episode_key[i]) != r.episode_key or n != r.occupants:
                    return None
                out.append(np.column_stack([view.occupant_x[i, :n], view.occupant_y[i, :n]]))
    return np.concatenate(out).astype(np.float64)
