"""Rooms and doors by name, for the design check's connectivity messages.

A finding such as "a sealed region around (1.0, 9.0)" leaves an architect to find the spot; "room
2 (2 x 2 m) has no door" does not. This module names what a set of cells covers in the terms of
the building graph (:mod:`asi_design.world.building`): its rooms (``room K``/``corridor K``, the
regions the doors, exits and hiding places separate, with their extent and area) and the plan's
doors that lead out of them, each with what closes it (an obstacle or design element that blocks
occupants, from the start or from its ``active_after``). Everything here is read off the raster
and the plan; nothing is guessed.

It also measures a room (:meth:`RoomIndex.sides`: the minimum rotated rectangle round its
cells; :meth:`RoomIndex.area`), so the design check can tell a room people would occupy from a
shaft or a void between walls when either is sealed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from scipy import ndimage

from asi_design.plan.floorplan import FloorPlan
from asi_design.world.building import named_rooms
from asi_design.world.grid import Grid
from asi_design.world.raster import GridFrame, cells_touched

__all__ = ["RoomIndex", "room_index"]

_EIGHT = np.ones((3, 3), bool)


@dataclass(frozen=True, eq=False)
class RoomIndex:
    """The rooms of one raster and the plan's doors between them.

    Attributes:
        grid: the raster the rooms were cut from.
        label: int32 ``(ny, nx)``: the room of every cell, -1 elsewhere.
        names: each room's name (``room 3``, ``corridor 1``), indexed by ``label``.
        door_names: the plan's doors (their id, else ``door-K``), in plan order.
        door_rooms: per door, the rooms its opening touches.
        door_closed: per door, what closes it to occupants, in words (``closed by glazed_partition``,
            ``closed by security_door from 20 s``), or ``""`` when nothing does.
    """

    grid: Grid
    label: np.ndarray
    names: tuple[str, ...]
    door_names: tuple[str, ...]
    door_rooms: tuple[frozenset[int], ...]
    door_closed: tuple[str, ...]

    def describe(self, r: int) -> str:
        """``room 3 (4 x 5 m)``: the name and the extent of the room's cells (x by y, in whole cells)."""
        rows, cols = np.nonzero(self.label == r)
        c = self.grid.cell
        w = (cols.max() - cols.min() + 1) * c
        h = (rows.max() - rows.min() + 1) * c
        return f"{self.names[r]} ({_half(w)} x {_half(h)} m)"

    def area(self, r: int) -> float:
        """The room's floor, m2: its cells."""
        return float(np.count_nonzero(self.label == r)) * self.grid.cell**2

    def sides(self, r: int) -> tuple[float, float]:
        """The sides of the minimum rotated rectangle round the room's cells, m, longer first.

        Unlike the axis-aligned extent :meth:`describe` gives, a long thin void between two
        walls at 45 degrees measures thin, as it is.
        """
        mask = self.label == r
        edge = mask & ~ndimage.binary_erosion(mask)  # the hull of the room's cells is the hull of these
        rows, cols = np.nonzero(edge)
        corners = np.concatenate([np.column_stack([cols + dx, rows + dy]) for dx in (0, 1) for dy in (0, 1)])
        rect = shapely.oriented_envelope(shapely.MultiPoint(corners.astype(float)))
        if rect.geom_type != "Polygon":  # a single row or column of cells: a segment
            return (float(rect.length) * self.grid.cell, 0.0)
        xy = np.asarray(rect.exterior.coords)
        a, b = (float(np.hypot(*(xy[k + 1] - xy[k]))) * self.grid.cell for k in (0, 1))
        return (max(a, b), min(a, b))

    def occupiable(self, r: int, *, min_area: float, min_side: float) -> bool:
        """Whether room ``r`` is one people would occupy: ``min_area`` m2 or more, and both sides of
        its minimum rotated rectangle over ``min_side`` m (a shaft or a duct is smaller, a void
        between walls thinner)."""
        return self.area(r) >= min_area - 1e-9 and self.sides(r)[1] > min_side + 1e-9

    def closed_ways_out(self, rooms: list[int]) -> list[str]:
        """The doors out of ``rooms`` (one region) that the plan closes to occupants, by name."""
        return [self.door_names[k] for k in self.doors_out(rooms) if self.door_closed[k]]

    def rooms_of(self, mask: np.ndarray, *, touching: bool = False) -> list[int]:
        """The rooms with cells in ``mask`` (``touching``: in ``mask`` or next to it), largest first."""
        m = ndimage.binary_dilation(mask, structure=_EIGHT) if touching else mask
        lab = self.label[m & (self.label >= 0)]
        if not lab.size:
            return []
        counts = np.bincount(lab)
        return [int(r) for r in np.argsort(-counts, kind="stable") if counts[r]]

    def doors_out(self, rooms: list[int]) -> list[int]:
        """The plan's doors (indices into :attr:`door_names`) from ``rooms`` (one region) to any other room."""
        inside = set(rooms)
        return [k for k, rs in enumerate(self.door_rooms) if rs & inside and not rs <= inside]

    def ways_out(self, rooms: list[int]) -> str:
        """What ``rooms`` (one region) have for doors out, to follow ``has``: ``no door``,
        ``one door, 'door-3', closed by glazed_partition``, or each door and its state."""
        doors = self.doors_out(rooms)
        if not doors:
            return "no door"
        said = [f"{self.door_names[k]!r}, " + (self.door_closed[k] or "open but leading to no exit") for k in doors]
        if len(said) == 1:
            return f"one door, {said[0]}"
        return "doors " + "; ".join(said)

    def has(self, rooms: list[int]) -> str:
        return "has" if len(rooms) == 1 else "have"

    def region(self, rooms: list[int], *, limit: int = 3) -> str:
        """``room 2 (2 x 2 m)``, ``room 2 (2 x 2 m) and corridor 1 (2 x 9 m)``, or the first few and a count."""
        said = [self.describe(r) for r in rooms[:limit]]
        more = len(rooms) - limit
        if more > 0:
            said.append(f"{more} more room{'s' * (more > 1)}")
        return said[0] if len(said) == 1 else ", ".join(said[:-1]) + " and " + said[-1]


def room_index(plan: FloorPlan, grid: Grid) -> RoomIndex:
    """Cut ``grid`` (the raster of ``plan``, elements applied) into rooms and find each door's rooms
    and what closes it. Cheap: one labelling pass and one small raster test per door."""
    label, names = named_rooms(grid)
    frame = GridFrame(grid.origin, grid.cell, grid.shape)
    door_names = grid.door_names or tuple(d.id or f"door-{k + 1}" for k, d in enumerate(plan.doors))
    rooms, closed = [], []
    blockers = [o for o in plan.obstacles if o.blocks_occupants]
    for _k, opening in enumerate(plan.door_openings):
        rooms.append(_door_rooms(opening, label, frame))
        closed.append(_closed_by(opening, [o for o in blockers if o.area.intersects(opening)]))
    return RoomIndex(
        grid=grid,
        label=label,
        names=names,
        door_names=door_names[: len(rooms)],
        door_rooms=tuple(rooms),
        door_closed=tuple(closed),
    )


_CLOSED_SHARE = 0.9
"""Share of a door's opening that obstacles must cover for the door to count as closed by them."""


def _closed_by(opening, hits: list) -> str:
    """``closed by lock from 30 s``: what closes the door ``opening``, and from when; ``""`` for nothing.

    The door closes when the occupant-blocking obstacles active by then cover
    :data:`_CLOSED_SHARE` of its opening: a wall piece of a design element that only touches the
    opening's edge, there from the start, does not close it; the leaf that shuts at 30 s does, and
    is the one named, with its time. Obstacles that never cover that much name the last of them.
    """
    if not hits:
        return ""
    times = sorted({float(o.active_after) for o in hits})
    when = times[-1]
    for t in times:
        cover = shapely.union_all([o.area for o in hits if o.active_after <= t]).intersection(opening).area
        if cover >= _CLOSED_SHARE * opening.area:
            when = t
            break
    kinds = " and ".join(sorted({o.kind for o in hits if o.active_after == when}))
    return f"closed by {kinds}" + (f" from {when:g} s" if when > 0 else "")


def _door_rooms(opening, label: np.ndarray, frame: GridFrame) -> frozenset[int]:
    """The rooms on the two sides of a door's opening: the rooms its cells touch, searched a little
    further out (up to 2 m) while fewer than two are found (an obstacle across the door hides them)."""
    found: frozenset[int] = frozenset()
    for reach in (frame.cell, 2 * frame.cell, 0.5, 1.0, 2.0):
        cells = cells_touched(opening.buffer(max(reach, frame.cell)), frame)
        found = frozenset(int(r) for r in np.unique(label[cells]) if r >= 0)
        if len(found) >= 2:
            break
    return found


def _half(v: float) -> str:
    return f"{v:.3g}"
