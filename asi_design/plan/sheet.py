"""Where a point of the composed sheet lies in the building: its storey, x-y and height.

The simulator plays a building on one sheet (:func:`asi_design.plan.building.compose`): the
storeys side by side, each moved along x by its :class:`~asi_design.plan.floorplan.Level`
``offset``, and every stair flight drawn as a corridor of its own below them. Outputs a viewer
shows in 3-D (the USD results layer) need each point back where it is in the building: a point
on a storey loses the storey's offset and rises to its elevation; a point on a flight goes
along the stair from the lower storey's mouth to the upper one's as far as it is along the
flight's corridor, and rises with it (a straight run between the two mouths: the sheet keeps a
flight's length, not the turns of its landings).

>>> from shapely.geometry import box
>>> from asi_design.plan.building import Building, Stair, Storey, compose
>>> from asi_design.plan.floorplan import Exit, FloorPlan
>>> ground = FloorPlan(name="g", outline=box(0, 0, 20, 10), exits=(Exit(id="door", at=(0, 5), width=2.0),))
>>> upper = FloorPlan(name="1", outline=box(0, 0, 20, 10), occupant_count=20)
>>> stair = Stair(id="s1", storeys=("g", "1"), footprint=box(15, 2, 19, 8), width=1.2)
>>> plan = compose(Building(name="two", storeys=(Storey(id="g", plan=ground),
...     Storey(id="1", plan=upper, elevation=3.5)), stairs=(stair,)))
>>> at = on_building(plan, [(5.0, 5.0), (plan.levels[1].offset[0] + 5.0, 5.0)])
>>> at.storey.tolist(), at.xy.tolist(), at.z.tolist()
([0, 1], [[5.0, 5.0], [5.0, 5.0]], [0.0, 3.5])
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import shapely

from asi_design.plan.building import SHEET_GAP
from asi_design.plan.floorplan import FloorPlan

__all__ = ["ON_FLIGHT", "BuildingPoints", "on_building"]

ON_FLIGHT = -1
"""``BuildingPoints.storey`` of a point on a stair flight."""


class BuildingPoints(NamedTuple):
    """Sheet points put back in the building.

    Attributes:
        storey: ``(n,)`` int, the index into ``plan.levels`` of the storey each point is on, or
            :data:`ON_FLIGHT` on a stair flight.
        xy: ``(n, 2)`` the building's own x-y (m).
        z: ``(n,)`` height (m): the storey's elevation, or along the flight between its storeys'.
        flight: ``(n,)`` int, the index into ``plan.flights`` of a point's flight, -1 on a storey.
    """

    storey: np.ndarray
    xy: np.ndarray
    z: np.ndarray
    flight: np.ndarray


def _mid(seg) -> np.ndarray:
    return (np.asarray(seg[0], float) + np.asarray(seg[1], float)) / 2.0


def on_building(plan: FloorPlan, xy) -> BuildingPoints:
    """Each sheet point's storey, building x-y and height (a one-storey plan: itself at 0 m).

    A point belongs to the storey whose sheet box, widened by half the gap between storeys,
    holds it; any other point to the nearest flight corridor.
    """
    pts = np.asarray(xy, float).reshape(-1, 2)
    n = len(pts)
    storey = np.full(n, ON_FLIGHT, np.int64)
    flight = np.full(n, -1, np.int64)
    out = pts.copy()
    z = np.zeros(n)
    if not plan.levels:
        storey[:] = 0
        return BuildingPoints(storey, out, z, flight)
    pad = SHEET_GAP / 2.0
    for i, lv in enumerate(plan.levels):
        x0, y0, x1, y1 = lv.bounds
        on = (
            (storey == ON_FLIGHT)
            & (pts[:, 0] >= x0 - pad)
            & (pts[:, 0] <= x1 + pad)
            & (pts[:, 1] >= y0 - pad)
            & (pts[:, 1] <= y1 + pad)
        )
        storey[on] = i
        out[on] = pts[on] - np.asarray(lv.offset, float)
        z[on] = lv.elevation
    rest = np.flatnonzero(storey == ON_FLIGHT)
    if len(rest) and plan.flights:
        levels = {lv.id: lv for lv in plan.levels}
        corridors = [f.corridor for f in plan.flights]
        dist = np.stack([shapely.distance(c, shapely.points(pts[rest])) for c in corridors])
        flight[rest] = which = dist.argmin(axis=0)
        for k, f in enumerate(plan.flights):
            sel = rest[which == k]
            if not len(sel):
                continue
            a, b = _mid(f.lower_end), _mid(f.upper_end)
            axis = b - a
            frac = np.clip((pts[sel] - a) @ axis / max(float(axis @ axis), 1e-12), 0.0, 1.0)
            lo, hi = levels[f.lower], levels[f.upper]
            start = _mid(f.lower_mouth) - np.asarray(lo.offset, float)
            end = _mid(f.upper_mouth) - np.asarray(hi.offset, float)
            out[sel] = start + frac[:, None] * (end - start)
            z[sel] = lo.elevation + frac * (hi.elevation - lo.elevation)
    return BuildingPoints(storey, out, z, flight)
