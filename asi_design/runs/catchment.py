"""Each exit's catchment on the building graph, as plain data for a variant's report.

Which exit an occupant makes for is a question of the building graph
(:mod:`asi_design.world.building`): every room, corridor segment and door drains to the exit (or
entrance) most of its floor is nearest to by walking distance
(:func:`~asi_design.world.building.exit_catchment`). The report draws that map next to the exits'
measured use; since analysis may not import the world, this module (runs may) builds the
variant's world, as the runs did, and hands the report numbers, names and a label image.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from asi_design.runs.variant import Variant
from asi_design.world.build import build_world
from asi_design.world.building import exit_catchment, label_nodes

__all__ = ["Catchments", "exit_catchments"]


@dataclass(frozen=True, kw_only=True, eq=False)
class Catchments:
    """Where each open exit's occupants come from, on one variant's world.

    Attributes:
        exits: the open exits and the entrance, in the world's order (blocked exits are not goals).
        rooms: exit -> the graph's room and corridor nodes that drain to it (``room 3``, ``corridor 1.2``),
            in natural order.
        floor_m2: exit -> the floor area of those nodes (m2).
        image: int16 ``(ny, nx)``: the index in :attr:`exits` of the exit each cell's node drains
            to (rooms, corridor segments and doors), -1 elsewhere.
        extent: ``(xmin, xmax, ymin, ymax)`` of :attr:`image` in metres.
    """

    exits: tuple[str, ...]
    rooms: Mapping[str, tuple[str, ...]]
    floor_m2: Mapping[str, float]
    image: np.ndarray
    extent: tuple[float, float, float, float]


def exit_catchments(v: Variant) -> Catchments:
    """The catchments of ``v``'s world (its cell size and blocked exits, the cached world the runs used)."""
    grid, nav = build_world(v.plan, cell=v.cell, blocked_exits=v.blocked_exits)
    nodes = label_nodes(grid)
    catch = exit_catchment(grid, nav, nodes)
    exits = tuple(n for n, k in zip(nodes.names, nodes.kinds) if k in ("exit", "entrance"))
    at = {e: i for i, e in enumerate(exits)}
    lut = np.full(nodes.n + 1, -1, np.int16)  # the last entry for cells of no node (-1)
    rooms: dict[str, list[str]] = {e: [] for e in exits}
    floor = dict.fromkeys(exits, 0.0)
    for k, name in enumerate(nodes.names):
        goal = catch.get(name)
        if goal is None:
            continue
        lut[k] = at[goal]
        if nodes.kinds[k] in ("room", "corridor"):
            rooms[goal].append(name)
            floor[goal] += float(nodes.area[k])
    return Catchments(
        exits=exits,
        rooms={e: tuple(sorted(r, key=_natural)) for e, r in rooms.items()},
        floor_m2={e: round(a, 2) for e, a in floor.items()},
        image=lut[nodes.node_id],
        extent=grid.extent,
    )


def _natural(name: str) -> tuple:
    """``corridor 1.10`` after ``corridor 1.9``: names with their numbers compared as numbers."""
    return tuple(int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name))
