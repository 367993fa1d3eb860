"""The segments of a plan's door guide, split out once, so each door finds its wall in numpy.

:func:`~asi_design.plan.geometry.local_direction` splits its guide into segments on every call:
on a plan of 20,000 walls that is 70 ms per door, most of it ``shapely.get_parts`` of one
geometry with tens of thousands of parts. :class:`GuideSegments` splits the guide the same way
once; :meth:`GuideSegments.nearest` then picks the segment ``local_direction`` would (the same
arithmetic on the same arrays, ties to the first), so an opening cut along it is the very
rectangle it was before. (``local_direction`` lives in a module with compiled code, whose disk
cache any edit to it invalidates; hence a module of its own.) Given the walls' own guides rather
than their union, it finds the same segment without uniting them (see ``FloorPlan._guide_segments``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

__all__ = ["GuideSegments"]


@dataclass(frozen=True, eq=False)
class GuideSegments:
    """Every segment longer than 1e-9 m of a guide geometry, in ``local_direction``'s order.

    Attributes:
        a: ``(n, 2)`` segment starts; b: ``(n, 2)`` ends; d: ``b - a``; length: ``|d|``.
    """

    a: np.ndarray
    b: np.ndarray
    d: np.ndarray
    length: np.ndarray

    @classmethod
    def of(cls, guide: BaseGeometry | Sequence[BaseGeometry]) -> GuideSegments | None:
        """The segments of ``guide`` (one geometry, or several taken as one, in order); ``None``
        when it has none (``local_direction`` then falls back to the x-axis)."""
        parts = np.empty(1 if isinstance(guide, BaseGeometry) else len(guide), dtype=object)
        parts[:] = [guide] if isinstance(guide, BaseGeometry) else list(guide)
        if not len(parts) or shapely.is_empty(parts).all():
            return None
        while (multi := shapely.get_type_id(parts) >= 4).any():  # Multi* and collections
            parts = np.concatenate([parts[~multi], shapely.get_parts(parts[multi])])
        parts = parts[~shapely.is_empty(parts)]
        polys = shapely.get_type_id(parts) == 3
        lines = np.concatenate([parts[~polys], shapely.get_rings(parts[polys])]) if polys.any() else parts
        xy, ring = shapely.get_coordinates(lines, return_index=True)
        same = ring[1:] == ring[:-1]
        a, b = xy[:-1][same], xy[1:][same]
        d = b - a
        length = np.hypot(d[:, 0], d[:, 1])
        ok = length > 1e-9
        if not ok.any():
            return None
        return cls(a=a[ok], b=b[ok], d=d[ok], length=length[ok])

    def nearest(self, at: tuple[float, float]) -> LineString:
        """The segment nearest ``at`` as a one-segment line: ``local_direction`` of it is that of the whole guide."""
        q = np.array([float(at[0]), float(at[1])])
        a, d, length = self.a, self.d, self.length
        t = np.clip(((q - a) * d).sum(axis=1) / length**2, 0.0, 1.0)
        dist = np.hypot(*(a + t[:, None] * d - q).T)
        k = int(np.flatnonzero(dist <= dist.min() + 1e-9)[0])
        return LineString([self.a[k], self.b[k]])
