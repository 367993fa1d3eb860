"""Plan checks: what makes a floor plan unusable (errors) or implausible (warnings).

Every loader ends with :func:`require_valid`, so no stage after ``io`` sees a broken plan;
``asi-design validate`` runs :func:`check_plan` to list every issue at once. Checks that need
more than geometry are added through :func:`register_checker`, the extension point; the checks
that need the raster (reachability of exits, sealed rooms) and design elements are added on top
by :func:`asi_design.world.check.design_check`, which is what ``asi-design validate`` runs.

Every finding has a stable code (``P1xx`` here; the table is in :mod:`asi_design.core.diagnostics`
and docs/usage.md), and every ``P`` error is fatal: nothing later means anything on broken
geometry, so no ``--force`` runs past it. Loaders keep what they ignored or filled in (an
untagged USD prim, an IFC door kept inside, a default spawn) as
:class:`~asi_design.core.diagnostics.Issue` entries of ``FloorPlan.provenance`` (``F`` codes)
beside its plain notes; :func:`check_plan` lists them with its own.

A plan composed from a building (``plan.levels``, :func:`asi_design.plan.building.compose`) is
checked storey by storey, each on its own plan, its findings' key paths under ``storeys[k].``
as in the file and their points moved onto the composed sheet. What only the building as a
whole can answer is judged on it: one main entrance in the building (an upper storey needs no
exit of its own, its stairs lead down), a way out from every storey (``P123``), and the
occupant count against the IBC load of all its floors.
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import shapely
from shapely.geometry import Point

from asi_design.core.diagnostics import Issue, issue
from asi_design.core.errors import GeometryError
from asi_design.plan.floorplan import FloorPlan

if TYPE_CHECKING:  # building.py imports floorplan, as this module does; only the type is needed here
    from asi_design.plan.building import Building

__all__ = [
    "IBC_M2_PER_OCCUPANT",
    "Checker",
    "check_plan",
    "composable_issues",
    "deferred_validation",
    "ibc_occupant_limit",
    "outline_issues",
    "register_checker",
    "require_valid",
    "unregister_checker",
]

# IBC Table 1004.5, business areas: 150 gross ft2 per occupant (13.94 m2).
IBC_M2_PER_OCCUPANT = 13.94
MAX_EXTENT_M = 2000.0
EXIT_TOLERANCE_M = 0.05  # how far beyond the exterior wall's inner face an exit may sit
PLAUSIBLE_OPENING_M = (0.6, 10.0)
PLAUSIBLE_EXTERIOR_M = (0.05, 1.5)
PLAUSIBLE_INTERIOR_M = (0.03, 1.0)
MAX_SHELTER_DENSITY = 4.0  # people per m2 in a hiding place before it is implausibly crowded


Checker = Callable[[FloorPlan], Iterable[Issue]]


@dataclass(frozen=True)
class _Registered:
    fn: Checker
    on_load: bool


_EXTRA_CHECKERS: list[_Registered] = []
_DEFERRED: ContextVar[bool] = ContextVar("asi_design_deferred_validation", default=False)


def register_checker(fn: Checker, *, on_load: bool = False) -> Checker:
    """Add a check to :func:`check_plan` (usable as a decorator).

    Extra checkers run only on plans whose built-in checks found no error, so they may assume
    valid geometry (rasterise, compute distance fields). ``on_load=True`` also runs the check in
    :func:`require_valid`, i.e. on every load; keep such checks cheap.
    """
    if not any(r.fn is fn for r in _EXTRA_CHECKERS):
        _EXTRA_CHECKERS.append(_Registered(fn, on_load))
    return fn


def unregister_checker(fn: Checker) -> None:
    """Remove a checker added by :func:`register_checker` (tests, plugin unloading)."""
    _EXTRA_CHECKERS[:] = [r for r in _EXTRA_CHECKERS if r.fn is not fn]


def _found(code: str, where: str, message: str, at=None) -> Issue:
    """An issue of ``code`` (defined in :mod:`asi_design.core.diagnostics`), ``at`` any point-like."""
    return issue(code, where, message, at=None if at is None else _xy(at))


def _xy(p) -> tuple[float, float]:
    if hasattr(p, "x"):
        return (float(p.x), float(p.y))
    return (float(p[0]), float(p[1]))


def _m(x: float) -> str:
    return f"{x:.3g} m" if abs(x) < 100 else f"{x:.0f} m"


def _pt(p) -> str:
    return f"({p[0]:g}, {p[1]:g})"


# ---------------------------------------------------------------------- built-in checks
def _check_outline(plan: FloorPlan) -> list[Issue]:
    out: list[Issue] = []
    o = plan.outline
    if o.is_empty or o.geom_type != "Polygon":
        return [_found("P101", "footprint.outline", "the outline must be one polygon")]
    if o.convex_hull.area <= 1e-6:
        return [_found("P102", "footprint.outline", "outline encloses no area (all corners on one line)")]
    reason = shapely.is_valid_reason(o)
    if reason != "Valid Geometry":
        at = _reason_point(reason)
        if "Self-intersection" in reason or "Ring Self-intersection" in reason:
            msg = "outline crosses itself" + (f" near {_pt(at)}" if at else "") + "; expected a simple polygon"
        elif "Hole" in reason or "Interior" in reason or "Nested" in reason:
            msg = f"a courtyard (footprint.holes) is not inside the outline or overlaps another ({reason})"
        else:
            msg = f"outline is not a valid polygon ({reason})"
        out.append(_found("P103", "footprint.outline", msg, at))
        return out
    if o.area <= 1e-6:
        return [_found("P102", "footprint.outline", "outline encloses no area (all corners on one line)")]
    x0, y0, x1, y1 = o.bounds
    extent = max(x1 - x0, y1 - y0)
    if extent > MAX_EXTENT_M:
        out.append(
            _found(
                "P104",
                "footprint.outline",
                f"outline spans {extent:,.0f} m; buildings larger than "
                f"{MAX_EXTENT_M:,.0f} m are refused (wrong units?)",
            )
        )
    elif extent < 2.0:
        out.append(_found("P105", "footprint.outline", f"outline spans only {_m(extent)} (wrong units?)"))
    return out


def _reason_point(reason: str) -> tuple[float, float] | None:
    if "[" not in reason:
        return None
    try:
        x, y = reason[reason.index("[") + 1 : reason.index("]")].split()[:2]
        return (float(x), float(y))
    except ValueError:
        return None


def _check_thickness(plan: FloorPlan) -> list[Issue]:
    out: list[Issue] = []
    for name, t, (lo, hi) in (
        ("exterior", plan.exterior_thickness, PLAUSIBLE_EXTERIOR_M),
        ("interior", plan.interior_thickness, PLAUSIBLE_INTERIOR_M),
    ):
        if not (math.isfinite(t) and t > 0):
            out.append(_found("P110", f"wall_thickness.{name}", f"expected a positive thickness, got {t!r}"))
        elif not lo <= t <= hi:
            out.append(_found("P111", f"wall_thickness.{name}", f"{name} walls {_m(t)} thick; expected {lo}-{hi} m"))
    for i, w in enumerate(plan.walls):
        if w.thickness is not None and not (math.isfinite(w.thickness) and w.thickness > 0):
            out.append(_found("P110", f"walls[{i}].thickness", f"expected a positive thickness, got {w.thickness!r}"))
    if not any(i.level == "error" for i in out) and plan.inner_floor.is_empty:
        out.append(
            _found(
                "P112",
                "wall_thickness.exterior",
                f"an exterior wall {_m(plan.exterior_thickness)} thick leaves no floor inside the outline",
            )
        )
    return out


def _check_exits(plan: FloorPlan) -> list[Issue]:
    return _check_entrances(plan) + _check_exit_places(plan)


def _check_entrances(plan: FloorPlan) -> list[Issue]:
    out: list[Issue] = []
    entrances = [i for i, e in enumerate(plan.exits) if e.is_entrance]
    if not entrances:
        out.append(_found("P120", "exits", "no exit has role: main_entrance; expected exactly one main entrance"))
    for i in entrances[1:]:
        out.append(
            _found(
                "P121",
                f"exits[{i}].role",
                f"exit {plan.exits[i].id!r} is a second main entrance; "
                f"expected exactly one (the first is {plan.exits[entrances[0]].id!r})",
            )
        )
    return out


def _check_exit_places(plan: FloorPlan) -> list[Issue]:
    out: list[Issue] = []
    boundary = plan.outline.boundary
    reach = plan.exterior_thickness + EXIT_TOLERANCE_M
    for i, e in enumerate(plan.exits):
        out += _check_width(f"exits[{i}].width", f"exit {e.id!r}", e.width)
        d = boundary.distance(Point(e.at))
        if d > reach:
            out.append(
                _found(
                    "P122",
                    f"exits[{i}].at",
                    f"exit {e.id!r} at {_pt(e.at)} is {_m(d)} from the exterior wall; "
                    f"expected on the outline (within {_m(reach)})",
                    e.at,
                )
            )
    return out


def _check_width(where: str, what: str, width: float) -> list[Issue]:
    lo, hi = PLAUSIBLE_OPENING_M
    if not (math.isfinite(width) and width > 0):
        return [_found("P130", where, f"{what} has width {width!r}; expected a positive width")]
    if not lo <= width <= hi:
        return [_found("P131", where, f"{what} is {_m(width)} wide; expected {lo}-{hi} m")]
    return []


def _check_doors(plan: FloorPlan) -> list[Issue]:
    out: list[Issue] = []
    # Distances to the nearest wall guide from an STRtree of them: the distance to their union,
    # without uniting 20,000 lines for it.
    tree = shapely.STRtree(plan.wall_guides) if plan.walls else None
    for i, d in enumerate(plan.doors):
        out += _check_width(f"doors[{i}].width", "door" + (f" {d.id!r}" if d.id else ""), d.width)
        if tree is None:
            out.append(
                _found("P140", f"doors[{i}].at", f"door at {_pt(d.at)} but the plan has no interior walls", d.at)
            )
            continue
        # Measured from the opening, not its centre: walls read from USD/IFC arrive with the gap
        # already cut, so the nearest wall piece is half a door width away from the centre.
        if _nearest(tree, plan.door_opening(d)) > max(plan.interior_thickness, 0.3):
            gap = _nearest(tree, Point(d.at))
            out.append(
                _found(
                    "P141",
                    f"doors[{i}].at",
                    f"door at {_pt(d.at)} is {_m(gap)} from the nearest interior wall; it cuts nothing",
                    d.at,
                )
            )
    return out


def _nearest(tree: shapely.STRtree, g) -> float:
    """The distance from ``g`` to the nearest geometry in ``tree``."""
    _, dist = tree.query_nearest(g, return_distance=True, all_matches=False)
    return float(dist[0]) if len(dist) else math.inf


def _check_ids(plan: FloorPlan) -> list[Issue]:
    return _duplicates(_id_owners(plan, ""))


def _id_owners(plan: FloorPlan, prefix: str) -> list[tuple[str, str]]:
    """``(key path, id)`` of every exit, hiding place and door with an id: one namespace, as studies name them."""
    owners: list[tuple[str, str]] = [(f"{prefix}exits[{i}].id", e.id) for i, e in enumerate(plan.exits)]
    owners += [(f"{prefix}hiding_places[{i}].id", h.id) for i, h in enumerate(plan.hiding_places)]
    owners += [(f"{prefix}doors[{i}].id", d.id) for i, d in enumerate(plan.doors) if d.id]
    return owners


def _duplicates(owners: list[tuple[str, str]]) -> list[Issue]:
    counts = Counter(ident for _, ident in owners)
    first: dict[str, str] = {}
    out: list[Issue] = []
    for where, ident in owners:
        if counts[ident] > 1 and ident in first:
            out.append(
                _found("P150", where, f"duplicate id {ident!r} (also used at {first[ident]}); ids must be unique")
            )
        first.setdefault(ident, where)
    return out


def _check_hiding(plan: FloorPlan) -> list[Issue]:
    out: list[Issue] = []
    inside = plan.outline.buffer(1e-6)
    for i, h in enumerate(plan.hiding_places):
        where = f"hiding_places[{i}]"
        if not h.area.is_valid or h.area.area <= 1e-9:
            out.append(
                _found(
                    "P160",
                    f"{where}.area",
                    f"hiding place {h.id!r} is not a simple polygon with area ({shapely.is_valid_reason(h.area)})",
                )
            )
            continue
        c = h.area.representative_point()
        if not inside.contains(h.area):
            outside = h.area.difference(plan.outline).area / h.area.area
            out.append(
                _found(
                    "P161",
                    f"{where}.area",
                    f"hiding place {h.id!r} lies {outside:.0%} outside the building; expected inside the outline",
                    c,
                )
            )
            continue
        if h.capacity is not None:
            dense = h.capacity / h.area.area
            if h.capacity == 0:
                out.append(
                    _found("P162", f"{where}.capacity", f"hiding place {h.id!r} has capacity 0; nobody can shelter")
                )
            elif dense > MAX_SHELTER_DENSITY:
                out.append(
                    _found(
                        "P163",
                        f"{where}.capacity",
                        f"hiding place {h.id!r} holds {h.capacity} people in {h.area.area:.1f} m2 "
                        f"({dense:.1f}/m2); expected at most {MAX_SHELTER_DENSITY:g}/m2",
                        c,
                    )
                )
    return out


def _check_spawn(plan: FloorPlan) -> list[Issue]:
    s = plan.shooter_spawn
    if s is None:
        return []
    if not all(math.isfinite(v) and v > 0 for v in s.size):
        return [_found("P170", "shooter_spawn.size", f"expected a positive size, got {list(s.size)}")]
    floor = plan.inner_floor
    if not floor.buffer(1e-6).contains(Point(s.center)):
        return [
            _found(
                "P171",
                "shooter_spawn.center",
                f"shooter spawn centre {_pt(s.center)} is outside the floor inside the exterior wall",
                s.center,
            )
        ]
    if not floor.buffer(1e-6).contains(s.polygon):
        return [
            _found("P172", "shooter_spawn.size", "part of the shooter spawn square lies outside the floor", s.center)
        ]
    return []


def _check_other_geometry(plan: FloorPlan) -> list[Issue]:
    out: list[Issue] = []
    # Vectorised over the walls (a CAD plan may have tens of thousands); messages only for the few found.
    walls = np.asarray(plan.wall_geometries, dtype=object)
    valid = shapely.is_valid(walls)
    inside = np.zeros(len(walls), dtype=bool)
    inside[valid] = shapely.intersects(walls[valid], plan.outline)
    for k in np.flatnonzero(~valid | ~inside):
        g = walls[k]
        if not valid[k]:
            out.append(_found("P180", f"walls[{k}]", f"wall is not a valid polygon ({shapely.is_valid_reason(g)})"))
        else:
            out.append(_found("P181", f"walls[{k}]", "interior wall lies entirely outside the building"))
    for i, o in enumerate(plan.obstacles):
        if not o.area.is_valid:
            out.append(
                _found(
                    "P182",
                    f"obstacles[{i}].area",
                    f"obstacle is not a valid polygon ({shapely.is_valid_reason(o.area)})",
                )
            )
        elif not o.area.intersects(plan.outline):
            out.append(_found("P183", f"obstacles[{i}].area", f"{o.kind} lies entirely outside the building"))
    return out


def _check_occupants(plan: FloorPlan) -> list[Issue]:
    n = plan.occupant_count
    if not _whole(n):
        return _check_occupant_count(plan)
    if n == 0:
        return [_found("P191", "occupants.count", "no occupants: nothing to simulate")]
    limit = ibc_occupant_limit(plan)
    if n > limit:
        return [
            _found(
                "P192",
                "occupants.count",
                f"{n} occupants exceed the IBC business occupant load of {limit} "
                f"({plan.area:.0f} m2 / {IBC_M2_PER_OCCUPANT} m2 per person)",
            )
        ]
    return []


def _whole(n: object) -> bool:
    return isinstance(n, int) and not isinstance(n, bool) and n >= 0


def _check_occupant_count(plan: FloorPlan) -> list[Issue]:
    n = plan.occupant_count
    if not _whole(n):
        return [_found("P190", "occupants.count", f"expected a whole number of people >= 0, got {n!r}")]
    return []


def _provenance_issues(plan: FloorPlan) -> list[Issue]:
    """The loaders' findings kept in ``plan.provenance``: its :class:`Issue` entries, in order.

    A plain string there is a note on how the file was read, never a finding: what is one is
    decided by type, not by parsing the words of a note.
    """
    return [note for note in plan.provenance if isinstance(note, Issue)]


_GEOMETRY_CHECKS: tuple[Checker, ...] = (
    _check_exits,
    _check_doors,
    _check_ids,
    _check_hiding,
    _check_spawn,
    _check_other_geometry,
    _check_occupants,
)


def outline_issues(plan: FloorPlan) -> list[Issue]:
    """The outline's checks, then (when it is sound) the wall thicknesses': whether there is a floor.

    Nothing else about a plan means anything without one; a building's reader asks this of each
    storey before it lays stairs on their floors.
    """
    issues = _check_outline(plan)
    if not any(i.level == "error" for i in issues):
        issues += _check_thickness(plan)
    return issues


def _builtin(plan: FloorPlan) -> list[Issue]:
    if plan.levels and plan.building is not None:
        return _building_builtin(plan)
    issues = outline_issues(plan)
    if any(i.level == "error" for i in issues):
        # Nothing else is meaningful without a floor; ids and counts still are.
        return issues + _check_ids(plan) + _check_occupants(plan) + _provenance_issues(plan)
    for check in _GEOMETRY_CHECKS:
        issues += check(plan)
    return issues + _provenance_issues(plan)


# ---------------------------------------------------------------------- buildings
# The per-storey checks: every plan check but those the building answers as a whole (the main
# entrance, ids, whether there are occupants and how many the floor area allows).
_STOREY_CHECKS: tuple[Checker, ...] = (
    _check_exit_places,
    _check_doors,
    _check_hiding,
    _check_spawn,
    _check_other_geometry,
    _check_occupant_count,
)


def _storey_builtin(plan: FloorPlan) -> list[Issue]:
    issues = outline_issues(plan)
    if any(i.level == "error" for i in issues):
        return issues + _check_occupant_count(plan) + _provenance_issues(plan)
    for check in _STOREY_CHECKS:
        issues += check(plan)
    return issues + _provenance_issues(plan)


def _building_builtin(plan: FloorPlan) -> list[Issue]:
    building = plan.building
    assert building is not None  # _builtin
    offsets = {lv.id: lv.offset for lv in plan.levels}
    issues: list[Issue] = []
    own: set[int] = set()  # the storeys' provenance notes (by identity): the sheet repeats them
    for k, s in enumerate(building.storeys):
        dx, dy = offsets.get(s.id, (0.0, 0.0))
        issues += [_on_storey(i, f"storeys[{k}]", dx, dy) for i in _storey_builtin(s.plan)]
        own |= {id(n) for n in s.plan.provenance}
    issues += _building_ids(building)
    issues += _building_entrances(building)
    issues += _building_ways_out(building)
    issues += _building_occupants(plan, building)
    # findings added to the composed plan itself (after compose), as a one-storey plan's are
    return issues + [n for n in _provenance_issues(plan) if id(n) not in own]


def _on_storey(i: Issue, prefix: str, dx: float, dy: float) -> Issue:
    """``i`` found on a storey's own plan, as the building reports it: key path and point on the sheet."""
    if i.where and i.where.startswith("/"):  # a USD prim path: the prim already names its storey
        where = i.where
    else:
        where = f"{prefix}.{i.where}" if i.where else prefix
    at = None if i.at is None else (i.at[0] + dx, i.at[1] + dy)
    return dataclasses.replace(i, where=where, at=at)


def _building_ids(building: Building) -> list[Issue]:
    """``P150`` across storeys: a study blocks an exit by id, whichever storey it is on."""
    return _duplicates([o for k, s in enumerate(building.storeys) for o in _id_owners(s.plan, f"storeys[{k}].")])


def composable_issues(building: Building) -> list[Issue]:
    """The errors that leave nothing for :func:`~asi_design.plan.building.compose` to lay out.

    Each storey's outline and wall-thickness errors (:func:`outline_issues`: compose measures
    stairs on the storeys' floors) and ids repeated in the building (compose refuses them,
    without a key path), with the key paths of the file (``storeys[1].exits[0].id``). A
    building's reader raises the first before composing, so it names where the mistake is.
    """
    issues = [
        _on_storey(i, f"storeys[{k}]", 0.0, 0.0)
        for k, s in enumerate(building.storeys)
        for i in outline_issues(s.plan)
        if i.level == "error"
    ]
    return issues + _building_ids(building)


def _building_entrances(building: Building) -> list[Issue]:
    entrances = [(k, i) for k, s in enumerate(building.storeys) for i, e in enumerate(s.plan.exits) if e.is_entrance]
    if not entrances:
        return [
            _found(
                "P120",
                "storeys",
                "no exit on any storey has role: main_entrance; expected exactly one main entrance in the building",
            )
        ]
    k0, i0 = entrances[0]
    first = building.storeys[k0].plan.exits[i0].id
    return [
        _found(
            "P121",
            f"storeys[{k}].exits[{i}].role",
            f"exit {building.storeys[k].plan.exits[i].id!r} is a second main entrance; "
            f"expected exactly one in the building (the first is {first!r}, on storey {building.storeys[k0].id!r})",
        )
        for k, i in entrances[1:]
    ]


def _building_ways_out(building: Building) -> list[Issue]:
    """``P123`` for each storey from which no stair leads to a storey with an exit (nor has one itself)."""
    group = {s.id: s.id for s in building.storeys}

    def root(x: str) -> str:
        while group[x] != x:
            x = group[x]
        return x

    for st in building.stairs:
        known = [s for s in st.storeys if s in group]
        for a, b in zip(known, known[1:]):
            group[root(a)] = root(b)
    with_exit = {root(s.id) for s in building.storeys if s.plan.exits}
    return [
        _found(
            "P123",
            f"storeys[{k}]",
            f"storey {s.id!r} has no exit and no stair leads from it to a storey with one: nobody on it can leave",
        )
        for k, s in enumerate(building.storeys)
        if root(s.id) not in with_exit
    ]


def _building_occupants(plan: FloorPlan, building: Building) -> list[Issue]:
    counts = [s.plan.occupant_count for s in building.storeys]
    if not all(_whole(n) for n in counts):
        return []  # P190 on the storey says so
    n = sum(counts)
    if n == 0:
        return [_found("P191", "storeys", "no occupants on any storey: nothing to simulate")]
    limit = ibc_occupant_limit(plan)
    if n > limit:
        return [
            _found(
                "P192",
                "storeys",
                f"{n} occupants exceed the IBC business occupant load of {limit} "
                f"({plan.area:.0f} m2 on {len(building.storeys)} storeys / {IBC_M2_PER_OCCUPANT} m2 per person)",
            )
        ]
    return []


def check_plan(plan: FloorPlan, *, extra: bool = True) -> list[Issue]:
    """Every issue in ``plan``, errors and warnings, in plan order.

    Args:
        extra: also run the checkers added by :func:`register_checker` (only when the built-in
            checks found no error).
    """
    issues = _builtin(plan)
    if extra and not any(i.level == "error" for i in issues):
        for reg in _EXTRA_CHECKERS:
            issues += list(reg.fn(plan))
    return issues


@contextmanager
def deferred_validation() -> Iterator[None]:
    """Let loaders return plans with errors inside this block.

    Only ``asi-design validate`` uses it, to list every issue of a bad plan instead of the first.
    """
    token = _DEFERRED.set(True)
    try:
        yield
    finally:
        _DEFERRED.reset(token)


def require_valid(plan: FloorPlan, path: str | None = None) -> FloorPlan:
    """Raise :class:`GeometryError` for the first error-level issue; return ``plan`` otherwise.

    Every loader calls this last, so no loader returns a broken plan (except inside
    :func:`deferred_validation`).
    """
    if _DEFERRED.get():
        return plan
    issues = _builtin(plan)
    if not any(i.level == "error" for i in issues):
        for reg in _EXTRA_CHECKERS:
            if reg.on_load:
                issues += list(reg.fn(plan))
    errors = [i for i in issues if i.level == "error"]
    if errors:
        first = errors[0]
        more = (
            f" (and {len(errors) - 1} more error{'s' if len(errors) > 2 else ''}; run asi-design validate)"
            if len(errors) > 1
            else ""
        )
        raise GeometryError(first.message + more, path=path or plan.source, where=first.where or None)
    return plan


def ibc_occupant_limit(plan: FloorPlan) -> int:
    """Occupant load by IBC Table 1004.5 for business use: floor(area / 13.94 m2).

    A building's area is every storey's (``FloorPlan.area``), its stairs not counted.
    """
    return int(math.floor(plan.area / IBC_M2_PER_OCCUPANT + 1e-9))
