"""Geometry helpers the first-party elements share: stubs, bands, clipping, checks."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import shapely
from shapely.geometry import LineString, MultiPolygon, Point, Polygon
from shapely.geometry.base import BaseGeometry

from asi_design.core.errors import PlanError
from asi_design.plan.floorplan import FloorPlan

__all__ = ["band", "clip_to_floor", "fmt_point", "local_to_world", "require_inside", "stub"]


def local_to_world(
    at: Sequence[float], angle_deg: float, pts: Iterable[tuple[float, float]]
) -> list[tuple[float, float]]:
    """Points given as (along, across) an axis at ``angle_deg`` through ``at``, in world x, y."""
    a = math.radians(angle_deg)
    ux, uy = math.cos(a), math.sin(a)
    x0, y0 = at
    return [(x0 + u * ux - v * uy, y0 + u * uy + v * ux) for u, v in pts]


def stub(at: Sequence[float], angle_deg: float, length: float, thickness: float, *, anchor: str = "start") -> Polygon:
    """A ``length`` x ``thickness`` rectangle from ``at`` along ``angle_deg`` (or centred on it)."""
    u0 = 0.0 if anchor == "start" else -length / 2.0
    h = thickness / 2.0
    return Polygon(local_to_world(at, angle_deg, [(u0, -h), (u0 + length, -h), (u0 + length, h), (u0, h)]))


def band(points: Sequence[Sequence[float]], thickness: float) -> Polygon | MultiPolygon:
    """A polyline thickened to ``thickness``, ends flat, corners mitred (as walls are drawn)."""
    return LineString(points).buffer(thickness / 2.0, cap_style="flat", join_style="mitre")


def clip_to_floor(plan: FloorPlan, geom: BaseGeometry) -> Polygon | MultiPolygon:
    """``geom`` cut to the inner floor, keeping only its areal parts (no slivers of lines/points)."""
    g = shapely.make_valid(geom).intersection(plan.inner_floor)
    polys = [p for p in getattr(g, "geoms", [g]) if isinstance(p, Polygon) and p.area > 1e-9]
    for p in getattr(g, "geoms", []):
        if isinstance(p, MultiPolygon):
            polys.extend(q for q in p.geoms if q.area > 1e-9)
    if not polys:
        return Polygon()
    return polys[0] if len(polys) == 1 else MultiPolygon(polys)


def require_inside(plan: FloorPlan, xy: Sequence[float], where: str) -> None:
    """Raise a PlanError at ``where`` when the point lies outside the building's outline."""
    if not plan.outline.covers(Point(xy)):
        raise PlanError(f"{fmt_point(xy)} is not inside the building", where=where)


def fmt_point(xy: Sequence[float]) -> str:
    return f"({xy[0]:g}, {xy[1]:g})"
