"""Geometry helpers of the plan: openings cut into walls, the direction of a wall at a point, paths.

Doors and exits are a point on a wall and a clear width; :func:`opening_rectangle` turns that into
the rectangle the raster, the USD writer and the drawings cut, aligned with the wall it sits in.
:func:`simplify_track` thins a path sampled in time (the shooter's, every 0.1 s) for the
results layer and the replay, which both keep each kept vertex's time.
"""

from __future__ import annotations

import numba
import numpy as np
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from asi_design.plan._guide import GuideSegments

__all__ = ["line_parts", "local_direction", "opening_rectangle", "simplify_track"]

Point2 = tuple[float, float]


def opening_rectangle(guide: BaseGeometry, at: Point2, width: float, depth: float) -> Polygon:
    """A ``width`` x ``depth`` rectangle centred on ``at``, aligned with the nearest edge of ``guide``.

    Openings are cut with this: width runs along the wall, depth across it.
    """
    p = Point(at)
    direction = local_direction(guide, p)
    ux, uy = direction
    vx, vy = -uy, ux
    hw, hd = width / 2.0, depth / 2.0
    x, y = at
    return Polygon(
        [
            (x - ux * hw - vx * hd, y - uy * hw - vy * hd),
            (x + ux * hw - vx * hd, y + uy * hw - vy * hd),
            (x + ux * hw + vx * hd, y + uy * hw + vy * hd),
            (x - ux * hw + vx * hd, y - uy * hw + vy * hd),
        ]
    )


def local_direction(guide: BaseGeometry, p: Point) -> tuple[float, float]:
    """Unit direction of the segment of ``guide`` nearest ``p`` (x-axis if there is none).

    Vectorised over every segment (:class:`~asi_design.plan._guide.GuideSegments`: a plan has
    hundreds of walls and doors); ties go to the first.
    """
    segments = GuideSegments.of(guide)
    if segments is None:
        return (1.0, 0.0)
    k = segments.nearest_index((p.x, p.y))
    return (float(segments.d[k, 0] / segments.length[k]), float(segments.d[k, 1] / segments.length[k]))


def line_parts(g: BaseGeometry) -> list[LineString]:
    """Every line and ring of ``g`` (polygons give their rings) as LineStrings."""
    if g.is_empty:
        return []
    if g.geom_type in ("LineString", "LinearRing"):
        return [LineString(g.coords)]
    if g.geom_type == "Polygon":
        return [LineString(g.exterior.coords)] + [LineString(r.coords) for r in g.interiors]
    if hasattr(g, "geoms"):
        return [ln for part in g.geoms for ln in line_parts(part)]
    return []


def simplify_track(xy: np.ndarray, t: np.ndarray, *, tolerance: float = 0.05, speed: float = 1.5) -> np.ndarray:
    """Indices of the samples of a timed path to keep: Ramer-Douglas-Peucker in ``(x, y, speed * t)``.

    A shooter sampled every 0.1 s walks straight lines between turns and stands still at times;
    its 3,000 samples of a 300 s incident thin to a few hundred. Time is a third coordinate
    (scaled by ``speed``, m/s), so a stop is kept as two vertices and linear interpolation
    between kept vertices is within ``tolerance`` metres of the sampled position at every
    sampled time (as long as the path moves at most ``speed``), and within ``tolerance /
    speed`` seconds of its time. The first and last sample are always kept. Compiled: a report
    thins a hundred paths of a jittery learned shooter in milliseconds.

    Args:
        xy: ``(n, 2)`` positions in metres; t: ``(n,)`` times in seconds.
    """
    xy = np.asarray(xy, float).reshape(-1, 2)
    n = len(xy)
    if n <= 2:
        return np.arange(n)
    p = np.ascontiguousarray(np.column_stack([xy, speed * np.asarray(t, float).reshape(n)]))
    return np.flatnonzero(_rdp(p, float(tolerance)))


@numba.njit(cache=True)
def _rdp(p: np.ndarray, tolerance: float) -> np.ndarray:  # pragma: no cover - compiled
    n = p.shape[0]
    keep = np.zeros(n, np.bool_)
    keep[0] = keep[n - 1] = True
    stack = np.empty((n, 2), np.int64)
    stack[0, 0], stack[0, 1] = 0, n - 1
    top = 1
    while top > 0:
        top -= 1
        a, b = stack[top, 0], stack[top, 1]
        if b - a < 2:
            continue
        s0, s1, s2 = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1], p[b, 2] - p[a, 2]
        ll = s0 * s0 + s1 * s1 + s2 * s2
        best, at = -1.0, -1
        for i in range(a + 1, b):
            r0, r1, r2 = p[i, 0] - p[a, 0], p[i, 1] - p[a, 1], p[i, 2] - p[a, 2]
            f = 0.0
            if ll > 0.0:  # the distance to the chord, clamped to its ends
                f = min(1.0, max(0.0, (r0 * s0 + r1 * s1 + r2 * s2) / ll))
            d0, d1, d2 = r0 - f * s0, r1 - f * s1, r2 - f * s2
            d = d0 * d0 + d1 * d1 + d2 * d2
            if d > best:
                best, at = d, i
        if best > tolerance * tolerance:
            keep[at] = True
            stack[top, 0], stack[top, 1] = a, at
            stack[top + 1, 0], stack[top + 1, 1] = at, b
            top += 2
    return keep
