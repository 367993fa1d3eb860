"""IFC profiles and curves as plan regions: the floor an IfcSpace's swept solid stands on.

A room exported as an extrusion says exactly what its floor is: the profile. Reading the profile
(rather than cutting the triangulated solid, :mod:`._ifc_geometry`) keeps what triangulation
loses: the holes of an ``IfcArbitraryProfileDefWithVoids`` (an open-plan office around its
columns, whose cut came out as one column's square), the curve of an arc. Everything here is in
the profile's own coordinates and the file's length unit; :mod:`._ifc_spaces` places the region
in the world and converts it to metres.

Read: ``IfcArbitraryClosedProfileDef`` (outer curve), ``IfcArbitraryProfileDefWithVoids`` (outer
curve less its inner curves), ``IfcRectangleProfileDef`` (rounded and hollow ones too),
``IfcCircleProfileDef`` (hollow too), ``IfcEllipseProfileDef``, ``IfcCompositeProfileDef`` (the
union of its profiles) and ``IfcDerivedProfileDef`` (its parent, transformed), each with its
``Position``. Curves: ``IfcPolyline``, ``IfcIndexedPolyCurve`` (``IfcLineIndex`` and
``IfcArcIndex`` segments, or none), ``IfcCompositeCurve`` of any of these or of an
``IfcTrimmedCurve`` of an ``IfcLine``, ``IfcCircle`` or ``IfcEllipse``, and a whole
``IfcCircle`` or ``IfcEllipse``. Arcs are sampled every :data:`ARC_STEP_DEG` degrees (a circle
then has 0.03 % less area than the true one). Anything else raises :class:`UnreadableGeometry`,
and the caller cuts the triangulated solid instead, as it always did.
"""

from __future__ import annotations

import math
from typing import TypeAlias

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import MultiPolygon, Polygon

__all__ = ["ARC_STEP_DEG", "UnreadableGeometry", "arc_through", "curve_points", "profile_region"]

ARC_STEP_DEG = 2.5  # degrees of arc per straight piece: 144 to a full circle
_STEP = math.radians(ARC_STEP_DEG)


class UnreadableGeometry(ValueError):
    """A profile or curve this module does not read (or a malformed one): the caller falls back
    to the triangulated solid. Its message names the entity and why."""


Region: TypeAlias = Polygon | MultiPolygon


def profile_region(profile, *, radians_per_unit: float = 1.0) -> Region:
    """The area ``profile`` encloses, in its own coordinates (its ``Position`` applied).

    Args:
        profile: an ``IfcProfileDef``.
        radians_per_unit: the model's plane angle unit, for trimmed circles given by parameter.

    Raises:
        UnreadableGeometry: a profile type or curve not read here, or one enclosing no area.
    """
    kw = {"radians_per_unit": radians_per_unit}
    if profile.is_a("IfcArbitraryProfileDefWithVoids"):
        outer = _region(curve_points(profile.OuterCurve, **kw), profile)
        holes = [_region(curve_points(c, **kw), profile) for c in profile.InnerCurves or ()]
        region = outer.difference(shapely.union_all(holes)) if holes else outer
    elif profile.is_a("IfcArbitraryClosedProfileDef"):
        region = _region(curve_points(profile.OuterCurve, **kw), profile)
    elif profile.is_a("IfcCompositeProfileDef"):
        parts = [profile_region(p, **kw) for p in profile.Profiles or ()]
        if not parts:
            raise UnreadableGeometry(f"{_name(profile)} has no profiles")
        region = shapely.union_all(parts)
    elif profile.is_a("IfcDerivedProfileDef"):
        region = _transformed(profile_region(profile.ParentProfile, **kw), _operator_2d(profile.Operator))
    elif profile.is_a("IfcParameterizedProfileDef"):
        region = _transformed(_parameterized(profile), _placement_2d(profile.Position))
    else:
        raise UnreadableGeometry(f"{_name(profile)} is not a profile read for rooms")
    return _solid(region, profile)


def _parameterized(p) -> Region:
    """A parameterized profile about its own origin, before its ``Position``."""
    if p.is_a("IfcRectangleProfileDef"):
        hx, hy = _positive(p, "XDim") / 2, _positive(p, "YDim") / 2
        box = shapely.box(-hx, -hy, hx, hy)
        if p.is_a("IfcRoundedRectangleProfileDef") and (p.RoundingRadius or 0) > 0:
            r = min(float(p.RoundingRadius), hx, hy)
            box = shapely.box(-hx + r, -hy + r, hx - r, hy - r).buffer(r, quad_segs=_QUAD)
        if p.is_a("IfcRectangleHollowProfileDef"):
            t = _positive(p, "WallThickness")
            box = box.difference(shapely.box(-hx + t, -hy + t, hx - t, hy - t)) if t < min(hx, hy) else box
        return box
    if p.is_a("IfcCircleProfileDef"):
        r = _positive(p, "Radius")
        disc = _ellipse(r, r)
        if p.is_a("IfcCircleHollowProfileDef"):
            t = _positive(p, "WallThickness")
            disc = disc.difference(_ellipse(r - t, r - t)) if t < r else disc
        return disc
    if p.is_a("IfcEllipseProfileDef"):
        return _ellipse(_positive(p, "SemiAxis1"), _positive(p, "SemiAxis2"))
    raise UnreadableGeometry(f"{_name(p)} is not a profile read for rooms")


_QUAD = int(round(90 / ARC_STEP_DEG))  # shapely's segments per quarter circle at ARC_STEP_DEG


def _ellipse(a: float, b: float) -> Polygon:
    t = np.linspace(0.0, 2 * math.pi, int(round(360 / ARC_STEP_DEG)), endpoint=False)
    return Polygon(np.column_stack([a * np.cos(t), b * np.sin(t)]))


def _positive(entity, attr: str) -> float:
    value = getattr(entity, attr, None)
    if value is None or not math.isfinite(float(value)) or float(value) <= 0:
        raise UnreadableGeometry(f"{_name(entity)} has no positive {attr}")
    return float(value)


# ---------------------------------------------------------------------- curves
def curve_points(curve, *, radians_per_unit: float = 1.0) -> np.ndarray:
    """The points along a 2D (or planar 3D, taken in x-y) curve, ``(n, 2)``, arcs sampled.

    Raises:
        UnreadableGeometry: a curve type not read here, or one with fewer than two points.
    """
    if curve.is_a("IfcPolyline"):
        pts = _xy([p.Coordinates for p in curve.Points or ()])
    elif curve.is_a("IfcIndexedPolyCurve"):
        pts = _indexed(curve)
    elif curve.is_a("IfcCompositeCurve"):
        pieces = []
        for seg in curve.Segments or ():
            if not seg.is_a("IfcCompositeCurveSegment"):
                raise UnreadableGeometry(f"{_name(curve)} has a segment {seg.is_a()}, not read")
            p = curve_points(seg.ParentCurve, radians_per_unit=radians_per_unit)
            pieces.append(p if seg.SameSense is not False else p[::-1])
        pts = _joined(pieces)
    elif curve.is_a("IfcTrimmedCurve"):
        pts = _trimmed(curve, radians_per_unit)
    elif curve.is_a("IfcCircle") or curve.is_a("IfcEllipse"):
        pts = _conic_arc(curve, 0.0, 2 * math.pi)
    else:
        raise UnreadableGeometry(f"{_name(curve)} is not a curve read for rooms")
    if len(pts) < 2 or not np.isfinite(pts).all():
        raise UnreadableGeometry(f"{_name(curve)} has fewer than two points")
    return pts


def _xy(coords) -> np.ndarray:
    rows = [tuple(float(v) for v in c[:2]) for c in coords if c is not None and len(c) >= 2]
    return np.asarray(rows, dtype=float).reshape(-1, 2)


def _indexed(curve) -> np.ndarray:
    """An ``IfcIndexedPolyCurve``: its points in order, or its line and arc segments (1-based indices)."""
    pts = _xy(curve.Points.CoordList if curve.Points is not None else ())
    segments = curve.Segments
    if not segments:
        return pts
    pieces = []
    for seg in segments:
        idx = [int(i) - 1 for i in seg.wrappedValue]
        if any(i < 0 or i >= len(pts) for i in idx):
            raise UnreadableGeometry(f"{_name(curve)} indexes a point it does not have")
        if seg.is_a("IfcArcIndex"):
            if len(idx) != 3:
                raise UnreadableGeometry(f"{_name(curve)} has an IfcArcIndex without three points")
            pieces.append(arc_through(pts[idx[0]], pts[idx[1]], pts[idx[2]]))
        else:  # IfcLineIndex: a polyline through its points
            pieces.append(pts[idx])
    return _joined(pieces)


def _joined(pieces: list[np.ndarray]) -> np.ndarray:
    """Pieces end to end, each one's first point dropped where it repeats the last one's end."""
    out: list[np.ndarray] = []
    for p in pieces:
        if out and len(p) and np.allclose(out[-1][-1], p[0]):
            p = p[1:]
        if len(p):
            out.append(p)
    return np.concatenate(out) if out else np.zeros((0, 2))


def arc_through(p0, p1, p2) -> np.ndarray:
    """The circular arc from ``p0`` through ``p1`` to ``p2``, every :data:`ARC_STEP_DEG` at most."""
    p0, p1, p2 = (np.asarray(p, dtype=float) for p in (p0, p1, p2))
    d = 2 * ((p0[0] - p2[0]) * (p1[1] - p2[1]) - (p1[0] - p2[0]) * (p0[1] - p2[1]))
    span = max(np.ptp(np.stack([p0, p1, p2]), axis=0).max(), 1e-12)
    if abs(d) < 1e-12 * span * span:  # three points on a line: a straight piece
        return np.stack([p0, p2])
    a0, a1, a2 = (float(np.dot(p, p)) for p in (p0, p1, p2))
    cx = (a0 * (p1[1] - p2[1]) + a1 * (p2[1] - p0[1]) + a2 * (p0[1] - p1[1])) / d
    cy = (a0 * (p2[0] - p1[0]) + a1 * (p0[0] - p2[0]) + a2 * (p1[0] - p0[0])) / d
    c = np.array([cx, cy])
    t0, t1, t2 = (math.atan2(*(p - c)[::-1]) for p in (p0, p1, p2))
    ccw = (t2 - t0) % (2 * math.pi)
    sweep = ccw if (t1 - t0) % (2 * math.pi) <= ccw else ccw - 2 * math.pi
    n = max(2, math.ceil(abs(sweep) / _STEP))
    t = t0 + sweep * np.linspace(0.0, 1.0, n + 1)
    r = float(np.hypot(*(p0 - c)))
    out = c + r * np.column_stack([np.cos(t), np.sin(t)])
    out[0], out[-1] = p0, p2
    return out


def _trimmed(curve, radians_per_unit: float) -> np.ndarray:
    """An ``IfcTrimmedCurve`` of a line, circle or ellipse, by its cartesian trims where it has them."""
    basis = curve.BasisCurve
    t1, t2 = _trim(curve.Trim1), _trim(curve.Trim2)
    if basis.is_a("IfcLine"):
        origin = np.asarray(basis.Pnt.Coordinates[:2], dtype=float)
        v = basis.Dir
        step = np.asarray(v.Orientation.DirectionRatios[:2], dtype=float) * float(v.Magnitude)

        def at_line(t):
            return np.asarray(t[1], float) if t[0] == "point" else origin + t[1] * step

        return np.stack([at_line(t1), at_line(t2)])  # from Trim1 to Trim2 whichever the sense
    if basis.is_a("IfcCircle") or basis.is_a("IfcEllipse"):
        inv = np.linalg.inv(_placement_2d(basis.Position))
        a, b = _semi_axes(basis)

        def angle(t) -> float:
            if t[0] == "point":
                x, y, _ = inv @ np.array([*t[1], 1.0])
                return math.atan2(y / b, x / a)
            return t[1] * radians_per_unit

        s, e = angle(t1), angle(t2)
        if curve.SenseAgreement is not False:
            sweep = (e - s) % (2 * math.pi) or 2 * math.pi
        else:
            sweep = -((s - e) % (2 * math.pi) or 2 * math.pi)
        return _conic_arc(basis, s, s + sweep)
    raise UnreadableGeometry(f"{_name(curve)} trims a {basis.is_a()}, not read")


def _trim(values) -> tuple[str, object]:
    """``("point", (x, y))`` from an IfcTrimmingSelect set where it has a point, else ``("param", t)``."""
    values = list(values or ())
    for v in values:
        if hasattr(v, "is_a") and v.is_a("IfcCartesianPoint"):
            return "point", tuple(float(c) for c in v.Coordinates[:2])
    for v in values:
        raw = getattr(v, "wrappedValue", v)
        if isinstance(raw, int | float):
            return "param", float(raw)
    raise UnreadableGeometry("an IfcTrimmedCurve without a usable trim")


def _semi_axes(conic) -> tuple[float, float]:
    if conic.is_a("IfcCircle"):
        r = _positive(conic, "Radius")
        return r, r
    return _positive(conic, "SemiAxis1"), _positive(conic, "SemiAxis2")


def _conic_arc(conic, start: float, end: float) -> np.ndarray:
    """Points of a circle or ellipse from angle ``start`` to ``end`` (radians), in its placement."""
    a, b = _semi_axes(conic)
    n = max(2, math.ceil(abs(end - start) / _STEP))
    t = np.linspace(start, end, n + 1)
    local = np.column_stack([a * np.cos(t), b * np.sin(t), np.ones_like(t)])
    return (local @ _placement_2d(conic.Position).T)[:, :2]


# ---------------------------------------------------------------------- placements, regions
def _placement_2d(placement) -> np.ndarray:
    """A 3 x 3 affine matrix from an IfcAxis2Placement2D (or the x-y part of a 3D one); identity for none."""
    if placement is None:
        return np.eye(3)
    loc = placement.Location
    o = np.asarray(getattr(loc, "Coordinates", None) or (0.0, 0.0), dtype=float)[:2]
    ref = placement.RefDirection
    x = np.asarray(ref.DirectionRatios[:2], dtype=float) if ref is not None else np.array([1.0, 0.0])
    n = float(np.hypot(*x))
    if not n or not math.isfinite(n):
        raise UnreadableGeometry(f"{_name(placement)} has a zero RefDirection")
    x = x / n
    return np.array([[x[0], -x[1], o[0]], [x[1], x[0], o[1]], [0.0, 0.0, 1.0]])


def _operator_2d(op) -> np.ndarray:
    """An IfcCartesianTransformationOperator2D (non-uniform too) as a 3 x 3 affine matrix."""
    if op is None:
        return np.eye(3)
    x = np.asarray(op.Axis1.DirectionRatios[:2], float) if op.Axis1 is not None else np.array([1.0, 0.0])
    x = x / (np.hypot(*x) or 1.0)
    y = np.asarray(op.Axis2.DirectionRatios[:2], float) if op.Axis2 is not None else np.array([-x[1], x[0]])
    y = y / (np.hypot(*y) or 1.0)
    s1 = float(op.Scale) if op.Scale is not None else 1.0
    s2 = float(getattr(op, "Scale2", None) or s1)
    o = np.asarray(op.LocalOrigin.Coordinates[:2], float)
    return np.array([[x[0] * s1, y[0] * s2, o[0]], [x[1] * s1, y[1] * s2, o[1]], [0.0, 0.0, 1.0]])


def _transformed(region: Region, m: np.ndarray) -> Region:
    a, b, xoff, d, e, yoff = m[0, 0], m[0, 1], m[0, 2], m[1, 0], m[1, 1], m[1, 2]
    return affinity.affine_transform(region, [a, b, d, e, xoff, yoff])


def _region(points: np.ndarray, owner) -> Region:
    """The area a closed curve's points enclose (a self-touching one repaired)."""
    if len(points) < 3:
        raise UnreadableGeometry(f"{_name(owner)} has a curve of fewer than three points")
    ring = Polygon(points)
    return ring if ring.is_valid else shapely.make_valid(ring)


def _solid(region, owner) -> Region:
    """The polygons of ``region`` (a repaired curve may leave lines beside them); area > 0 or raise."""
    polys = [g for g in _parts(region) if isinstance(g, Polygon) and g.area > 0]
    if not polys:
        raise UnreadableGeometry(f"{_name(owner)} encloses no area")
    return polys[0] if len(polys) == 1 else shapely.union_all(polys)


def _parts(g) -> list:
    if g is None or g.is_empty:
        return []
    return [p for part in g.geoms for p in _parts(part)] if hasattr(g, "geoms") else [g]


def _name(entity) -> str:
    return f"#{entity.id()} {entity.is_a()}" if hasattr(entity, "id") else type(entity).__name__
