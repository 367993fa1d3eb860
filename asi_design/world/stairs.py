"""Stairs on the grid: the cells of each flight, its two ends, and the links to the storeys.

A composed building (:func:`asi_design.plan.building.compose`) draws every flight as a walled
corridor of its own on the sheet. Here each flight's corridor cells get its index
(``Grid.flight_id``), the first and last column of the corridor become its two ends (gates of
the stair's capacity, ``Grid.flight_end``: ``2 f`` at the lower end, ``2 f + 1`` at the upper), and
``n`` rows of each end are linked one to one with ``n`` cells along the mouth the flight has in the
stair's footprint on each storey (``Grid.link``: the flat index of the cell a link leads to, -1
elsewhere). ``n`` is the stair's clear width in cells, or fewer where the footprint is narrower.
Storey cells carry their storey's index (``Grid.level_id``; -1 on flights and outside).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from asi_design.core.errors import PlanError
from asi_design.plan.building import link_points

if TYPE_CHECKING:
    from asi_design.plan.floorplan import FloorPlan

__all__ = ["FlightCells", "link_pairs", "rasterize_flights"]


class FlightCells(NamedTuple):
    """What :func:`rasterize_flights` marks on the grid (arrays of the grid's shape)."""

    link: np.ndarray  # int32 flat index of the linked cell, -1
    flight_id: np.ndarray  # int16 flight of a corridor cell, -1
    flight_end: np.ndarray  # int16 2 f (lower end) or 2 f + 1 (upper end), -1
    level_id: np.ndarray  # int8 storey index, -1


def rasterize_flights(
    plan: FloorPlan, frame: Any, walkable: np.ndarray, floor: np.ndarray, corridors: list[np.ndarray]
) -> FlightCells:
    """Mark ``plan``'s flights, their ends and links on a grid of ``frame`` (see the module docstring).

    Args:
        plan: a composed building (``plan.flights`` not empty).
        frame: the grid's :class:`~asi_design.world.raster.GridFrame`.
        walkable: cells occupants may stand on.
        floor: cells whose centre lies on the inner floor.
        corridors: per flight, the cells whose centre lies on its corridor.

    Raises:
        PlanError: a flight narrower than a cell, or a mouth that finds no floor in its footprint.
    """
    shape = frame.shape
    ny, nx = shape
    link = np.full(shape, -1, dtype=np.int32)
    flight_id = np.full(shape, -1, dtype=np.int16)
    flight_end = np.full(shape, -1, dtype=np.int16)
    level_id = np.full(shape, -1, dtype=np.int8)
    c = frame.cell
    for k, lv in enumerate(plan.levels):
        x0, y0, x1, y1 = lv.bounds
        cols = np.arange(nx) * c + frame.origin[0] + c / 2
        rows = np.arange(ny) * c + frame.origin[1] + c / 2
        in_x = (cols >= x0) & (cols <= x1)
        in_y = (rows >= y0) & (rows <= y1)
        level_id[np.ix_(in_y, in_x)] = k
    level_id[~floor] = -1
    for f, fl in enumerate(plan.flights):
        where = f"stair {fl.stair!r}, flight {fl.lower} -> {fl.upper}"
        mask = corridors[f] & walkable
        if not mask.any():
            raise PlanError(f"{where}: {fl.width} m wide is narrower than a grid cell ({c} m)")
        level_id[mask] = -1
        flight_id[mask] = f
        rr, cc = np.nonzero(mask)
        ends = []
        for end, col in ((0, cc.min()), (1, cc.max())):
            flight_end[mask & (np.arange(nx)[None, :] == col)] = 2 * f + end
            ends.append((col, np.sort(rr[cc == col])))
        for (col, rows_end), mouth, storey in (
            (ends[0], fl.lower_mouth, fl.lower),
            (ends[1], fl.upper_mouth, fl.upper),
        ):
            cells = _mouth_cells(mouth, frame, walkable & ~mask)
            if not cells:
                raise PlanError(
                    f"{where}: the stair's footprint on storey {storey!r} has no floor where people enter it"
                )
            n = min(len(cells), len(rows_end))
            start = (len(rows_end) - n) // 2
            mstart = (len(cells) - n) // 2
            for i in range(n):
                a = int(rows_end[start + i]) * nx + int(col)
                b = cells[mstart + i]
                link.flat[a] = b
                link.flat[b] = a
    return FlightCells(link, flight_id, flight_end, level_id)


def _mouth_cells(seg, frame: Any, free: np.ndarray) -> list[int]:
    """Distinct free cells along a mouth segment, in order (flat indices)."""
    ny, nx = frame.shape
    out: list[int] = []
    for x, y in link_points(seg, frame.cell / 2):
        col = int(np.floor((x - frame.origin[0]) / frame.cell))
        row = int(np.floor((y - frame.origin[1]) / frame.cell))
        if 0 <= row < ny and 0 <= col < nx and free[row, col]:
            k = row * nx + col
            if k not in out:
                out.append(k)
    return out


def link_pairs(link: np.ndarray | None, walk: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(from, to)`` flat indices of every link whose two cells are walkable in ``walk``."""
    if link is None:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    flat = link.ravel()
    a = np.flatnonzero(flat >= 0)
    b = flat[a].astype(np.int64)
    if walk is not None:
        w = walk.ravel()
        keep = w[a] & w[b]
        a, b = a[keep], b[keep]
    return a, b
