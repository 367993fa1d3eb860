"""``bollard_row``: posts in a line, evenly spaced from ``start`` to ``end``.

A row of bollards keeps a vehicle (or a running person) from taking a straight line while
everyone can still see through it, and people can pass between posts only where the gaps
allow. Each post blocks the shooter and occupants; none blocks sight.

    elements:
      - {kind: bollard_row, start: [4, 2], end: [4, 10], spacing: 1.5, diameter: 0.25}
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import shapely
from shapely.geometry import Point

from asi_design.core.errors import PlanError
from asi_design.elements import ElementResult, ElementType, param
from asi_design.plan import FloorPlan, Obstacle

__all__ = ["BOLLARD_ROW", "BollardParams", "post_centres"]


@dataclass(frozen=True, kw_only=True)
class BollardParams:
    """Parameters of a bollard row, declared as a frozen dataclass (checked by asi-design)."""

    start: tuple[float, float] = param(type="point", unit="m", doc="centre of the first post")
    end: tuple[float, float] = param(type="point", unit="m", doc="centre of the last post")
    spacing: float = param(1.5, min=0.3, max=10.0, unit="m", doc="target distance between post centres")
    diameter: float = param(0.25, min=0.05, max=1.0, unit="m", doc="post diameter")


def post_centres(p: BollardParams) -> list[tuple[float, float]]:
    """Evenly spaced centres from start to end, as close to ``spacing`` apart as fits."""
    (x0, y0), (x1, y1) = p.start, p.end
    n = max(1, round(math.hypot(x1 - x0, y1 - y0) / p.spacing))
    return [(x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n) for k in range(n + 1)]


def _build(plan: FloorPlan, p: BollardParams) -> ElementResult:
    for name in ("start", "end"):
        xy = getattr(p, name)
        if not plan.inner_floor.covers(Point(xy)):
            raise PlanError(f"({xy[0]:g}, {xy[1]:g}) is not on the building's floor", where=name)
    if p.diameter >= p.spacing:
        raise PlanError(f"must exceed the post diameter {p.diameter:g} m (got {p.spacing:g})", where="spacing")
    centres = post_centres(p)
    posts = shapely.union_all([Point(c).buffer(p.diameter / 2.0, quad_segs=8) for c in centres])
    area = posts.intersection(plan.inner_floor)
    return ElementResult(
        obstacles=(
            Obstacle(area=area, blocks_shooter=True, blocks_occupants=True, blocks_sight=False, kind="bollard"),
        ),
        notes=(f"bollard_row: {len(centres)} posts of {p.diameter:g} m",),
    )


BOLLARD_ROW = ElementType(
    kind="bollard_row",
    description="row of posts: blocks shooter and occupants where the posts stand, never sight",
    doc=__doc__,
    build=_build,
    params=BollardParams,
    blocks_shooter=True,
    blocks_occupants=True,
    blocks_sight=False,
)
