"""The segments of a guide geometry (a wall's centre line, a plan's outline), split out once.

:func:`~asi_design.plan.geometry.local_direction` asks which segment of a guide lies nearest a
point; on a plan of 20,000 walls, splitting the guide for every door was 70 ms a door, most of it
``shapely.get_parts`` of one geometry with tens of thousands of parts. :class:`GuideSegments`
splits it once (``FloorPlan._guide_segments``, from the walls' own guides rather than their
union: the nearest segment is the same, and uniting them is not needed), and
:meth:`GuideSegments.nearest_index` picks the nearest segment in numpy, ties to the first.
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
    """Every segment longer than 1e-9 m of a guide geometry, in the order of its parts and coordinates.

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
        when it has none."""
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

    def nearest_index(self, at: tuple[float, float]) -> int:
        """The index of the segment nearest ``at`` (the first of those within 1e-9 m of the nearest)."""
        q = np.array([float(at[0]), float(at[1])])
        a, d, length = self.a, self.d, self.length
        t = np.clip(((q - a) * d).sum(axis=1) / length**2, 0.0, 1.0)
        dist = np.hypot(*(a + t[:, None] * d - q).T)
        return int(np.flatnonzero(dist <= dist.min() + 1e-9)[0])  # <=: far away, 1e-9 vanishes in the sum

    def nearest(self, at: tuple[float, float]) -> LineString:
        """The segment nearest ``at`` as a one-segment line: ``local_direction`` of it is that of the whole guide."""
        k = self.nearest_index(at)
        return LineString([self.a[k], self.b[k]])
