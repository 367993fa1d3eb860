"""Do two floor plans describe the same building? A list of what differs, for people to read.

Used by round-trip tests (YAML -> USD -> YAML) and by checks that two sources of one building
agree. Plans are compared by what the simulation sees, not by how they are written: a wall
given as a centre line and the same wall given as a polygon are equal, and so are two outlines
that start at different corners. Lengths are compared within ``tol`` metres; areas within
``tol`` times the length of the boundary involved (a band ``tol`` wide).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TypeVar

import shapely
from shapely.geometry.base import BaseGeometry

from asi_design.plan.floorplan import FloorPlan, Obstacle

__all__ = ["geometry_differences", "plan_differences"]

T = TypeVar("T")


def plan_differences(a: FloorPlan, b: FloorPlan, *, tol: float = 0.01) -> list[str]:
    """Everything that differs between ``a`` and ``b`` beyond ``tol`` metres; empty means the same plan.

    Args:
        a, b: the plans; messages read "a vs b".
        tol: length tolerance in metres.
    """
    out: list[str] = []
    band = tol * max(a.outline.boundary.length, 1.0)
    if abs(a.area - b.area) > band:
        out.append(f"area: {a.area:.3f} vs {b.area:.3f} m2")
    out += geometry_differences("outline", a.outline, b.outline, tol=tol)
    holes_a, holes_b = _courtyards(a.outline), _courtyards(b.outline)
    if holes_a != holes_b:
        out.append(f"courtyards: {holes_a} vs {holes_b}")
    if abs(a.exterior_thickness - b.exterior_thickness) > tol:
        out.append(f"exterior thickness: {a.exterior_thickness:g} vs {b.exterior_thickness:g} m")
    if a.occupant_count != b.occupant_count:
        out.append(f"occupants: {a.occupant_count} vs {b.occupant_count}")

    out += _by_id(
        "exits",
        a.exits,
        b.exits,
        lambda e: e.id,
        lambda x, y, w: (
            ([f"{w}.role: {x.role} vs {y.role}"] if x.role != y.role else [])
            + _point(f"{w}.at", x.at, y.at, tol)
            + _length(f"{w}.width", x.width, y.width, tol)
        ),
    )
    if [e.id for e in a.exits] != [e.id for e in b.exits] and {e.id for e in a.exits} == {e.id for e in b.exits}:
        out.append(f"exit order: {[e.id for e in a.exits]} vs {[e.id for e in b.exits]}")

    out += _by_nearest(
        "doors",
        a.doors,
        b.doors,
        lambda d: d.at,
        tol,
        lambda x, y, w: _point(f"{w}.at", x.at, y.at, tol) + _length(f"{w}.width", x.width, y.width, tol),
    )

    out += _by_id(
        "hiding_places",
        a.hiding_places,
        b.hiding_places,
        lambda h: h.id,
        lambda x, y, w: (
            geometry_differences(f"{w}.area", x.area, y.area, tol=tol)
            + ([f"{w}.capacity: {x.capacity} vs {y.capacity}"] if x.capacity != y.capacity else [])
            + ([f"{w}.protected: {x.protected} vs {y.protected}"] if x.protected != y.protected else [])
        ),
    )

    out += _by_nearest(
        "obstacles", a.obstacles, b.obstacles, _centre, tol, lambda x, y, w: _obstacle_differences(x, y, w, tol)
    )

    sa, sb = a.shooter_spawn, b.shooter_spawn
    if (sa is None) != (sb is None):
        out.append(f"shooter_spawn: {'set' if sa else 'none'} vs {'set' if sb else 'none'}")
    elif sa is not None and sb is not None:
        out += _point("shooter_spawn.center", sa.center, sb.center, tol)
        out += _point("shooter_spawn.size", sa.size, sb.size, tol)

    ea = sorted((e.kind, repr(sorted(e.params.items()))) for e in a.elements)
    eb = sorted((e.kind, repr(sorted(e.params.items()))) for e in b.elements)
    if ea != eb:
        out.append(f"elements: {[k for k, _ in ea]} vs {[k for k, _ in eb]}")

    out += geometry_differences("exterior walls", a.exterior_walls, b.exterior_walls, tol=tol)
    out += geometry_differences("interior walls", a.interior_walls, b.interior_walls, tol=tol)
    return out


def geometry_differences(what: str, a: BaseGeometry, b: BaseGeometry, *, tol: float = 0.01) -> list[str]:
    """Symmetric-difference area beyond a ``tol``-wide band of the boundary, and Hausdorff beyond ``tol``."""
    if a.is_empty or b.is_empty:
        return (
            []
            if a.is_empty and b.is_empty
            else [f"{what}: {'empty' if a.is_empty else 'present'} vs {'empty' if b.is_empty else 'present'}"]
        )
    out = []
    xor = shapely.symmetric_difference(a, b).area
    band = tol * max(a.boundary.length, b.boundary.length, 1.0)
    if xor > band:
        out.append(f"{what}: differ by {xor:.3f} m2 (allowed {band:.3f})")
    h = shapely.hausdorff_distance(a.boundary, b.boundary)
    if h > tol:
        out.append(f"{what}: boundaries up to {h:.3f} m apart")
    return out


def _point(what: str, p, q, tol: float) -> list[str]:
    d = math.dist(p, q)
    return [f"{what}: ({p[0]:g}, {p[1]:g}) vs ({q[0]:g}, {q[1]:g}), {d:.3f} m apart"] if d > tol else []


def _length(what: str, x: float, y: float, tol: float) -> list[str]:
    return [f"{what}: {x:g} vs {y:g} m"] if abs(x - y) > tol else []


def _centre(o: Obstacle) -> tuple[float, float]:
    c = o.area.centroid
    return (c.x, c.y)


def _obstacle_differences(x: Obstacle, y: Obstacle, where: str, tol: float) -> list[str]:
    out = geometry_differences(f"{where}.area", x.area, y.area, tol=tol)
    for name in ("blocks_shooter", "blocks_occupants", "blocks_sight", "kind"):
        if getattr(x, name) != getattr(y, name):
            out.append(f"{where}.{name}: {getattr(x, name)} vs {getattr(y, name)}")
    if abs(x.active_after - y.active_after) > 1e-6:
        out.append(f"{where}.active_after: {x.active_after:g} vs {y.active_after:g} s")
    return out


def _by_id(
    what: str, a: Sequence[T], b: Sequence[T], key: Callable[[T], str], compare: Callable[[T, T, str], list[str]]
) -> list[str]:
    ia, ib = {key(x): x for x in a}, {key(y): y for y in b}
    out = [f"{what}[{k}]: only in the first plan" for k in ia if k not in ib]
    out += [f"{what}[{k}]: only in the second plan" for k in ib if k not in ia]
    for k, x in ia.items():
        if k in ib:
            out += compare(x, ib[k], f"{what}[{k}]")
    return out


def _by_nearest(
    what: str,
    a: Sequence[T],
    b: Sequence[T],
    where: Callable[[T], tuple[float, float]],
    tol: float,
    compare: Callable[[T, T, str], list[str]],
) -> list[str]:
    """Pair items without ids greedily by distance (closest pairs first), then compare the pairs."""
    if len(a) != len(b):
        return [f"{what}: {len(a)} vs {len(b)}"]
    pairs = sorted((math.dist(where(x), where(y)), i, j) for i, x in enumerate(a) for j, y in enumerate(b))
    used_a, used_b, out = set(), set(), []
    for _, i, j in pairs:
        if i in used_a or j in used_b:
            continue
        used_a.add(i)
        used_b.add(j)
        out += compare(a[i], b[j], f"{what}[{i}]")
    return out


def _courtyards(outline) -> int:
    """Interior rings of the outline (of every part, for a building's composed sheet)."""
    return sum(len(p.interiors) for p in getattr(outline, "geoms", [outline]))
