"""Stairs and ramps of an IFC building for the IFC reader: which storeys each joins, where, how wide.

An ``IfcStair`` (or ``IfcRamp``) with its flights is one :class:`~asi_design.plan.building.Stair`;
a flight that belongs to no stair is one on its own. What the model says is used where it says it,
and the geometry where it says nothing:

* **Storeys**: the one the stair is contained in (IfcRelContainedInSpatialStructure, through
  its IfcStair for a flight) and every storey read whose elevation lies within the vertical
  extent of its shape, :data:`REACH` m either way: exporters end a flight one riser below the
  floor it climbs to (the duplex's stops at 3.05 m under Level 2 at 3.1 m).
* **Footprint**: the minimum rotated rectangle of the vertices of its walking parts (its own body,
  its flights, its landings; not railings or stringers) in the building's x-y, clipped to the
  walkable floor of every storey it joins, because the simulator enters and leaves it there (an
  exporter's stair overlaps the enclosure's walls by a stringer).
* **Width**: a clear width the model gives (``Pset_RampFlightCommon.ClearWidth``,
  ``Qto_RampFlightBaseQuantities.Width``, or a ``ClearWidth`` / ``Width`` in the stair's own
  common property sets, which some tools write); else the narrowest flight's short side less
  :data:`HANDRAIL_ALLOWANCE`, and never under :data:`MIN_WIDTH`.
* **Riser and tread**: the flight's ``RiserHeight`` and ``TreadLength`` (attributes, or
  ``Pset_StairFlightCommon`` / ``Pset_StairCommon``); the riser from ``NumberOfRiser`` and the
  rise where only that is given; else the 7/11 stair of :mod:`asi_design.plan.building`.
* **Ramps**: their slope is the rise over the run of their flights' long sides.

Everything decided is written as a note, and a stair that cannot be laid (it joins fewer than two
storeys read, or its footprint lies off their floors) is left out with a note saying why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import shapely
from shapely.geometry import MultiPoint, MultiPolygon, Polygon

from asi_design.io import _ifc_model as mdl
from asi_design.io._spaces import opening_name, unique
from asi_design.plan.building import RISER, TREAD, Stair

__all__ = ["HANDRAIL_ALLOWANCE", "MIN_WIDTH", "REACH", "StoreyFloor", "read_stairs", "stair_elements"]

REACH = 0.3
"""m: how far a stair's shape may stop short of (or pass) a storey's elevation and still join it."""
HANDRAIL_ALLOWANCE = 0.1
"""m taken off a flight's measured width: the handrails' projection into the walking width."""
MIN_WIDTH = 0.8
"""m: the narrowest clear width a flight is given from its geometry (a measured sliver is no stair)."""
_MIN_OVERLAP = 0.25  # share of the footprint that must stay on each floor (what compose asks)
_STAIRS = ("IfcStair", "IfcRamp")
_FLIGHTS = ("IfcStairFlight", "IfcRampFlight")
_WALKED = _FLIGHTS + ("IfcSlab",)  # parts people walk on: flights and landings
_COMMON = ("Pset_StairFlightCommon", "Pset_StairCommon")
_WIDTHS = (
    ("Pset_RampFlightCommon", "ClearWidth"),
    ("Qto_RampFlightBaseQuantities", "Width"),
    ("Pset_StairFlightCommon", "ClearWidth"),
    ("Pset_StairFlightCommon", "Width"),
    ("Pset_StairCommon", "ClearWidth"),
    ("Pset_StairCommon", "Width"),
    ("Pset_RampCommon", "ClearWidth"),
)


@dataclass(frozen=True)
class StoreyFloor:
    """A storey read for the building: its id there, elevation (m), and where people can stand."""

    id: str
    storey: mdl.Storey
    elevation: float
    walkable: Polygon | MultiPolygon


def stair_elements(model) -> list:
    """Every IfcStair and IfcRamp, and every flight that belongs to neither, in file order."""
    out = {el.id(): el for c in _STAIRS for el in model.by_type(c)}
    for c in _FLIGHTS:
        for el in model.by_type(c):
            whole = mdl.ifc_element.get_aggregate(el)
            if whole is None or not any(whole.is_a(s) for s in _STAIRS):
                out[el.id()] = el
    return [out[k] for k in sorted(out)]


def walked_parts(el) -> list:
    """The element and its parts people walk on (flights, landings), whose shapes are its footprint."""
    parts = [p for p in mdl.ifc_element.get_decomposition(el) if any(p.is_a(c) for c in _WALKED)]
    return [el] + parts


def read_stairs(stairs, shp, floors: list[StoreyFloor], scale: float, notes: list) -> list[Stair]:
    """The :class:`Stair` of each element of ``stairs`` that joins two or more of ``floors``.

    Args:
        stairs: from :func:`stair_elements`.
        shp: element id -> :class:`~asi_design.io._ifc_geometry.Shape` for them and their parts.
        floors: the storeys read, lowest first.
        scale: metres per file length unit (for the property sets' lengths).
        notes: where each decision is written.
    """
    used: set[str] = set()
    out = []
    for el in stairs:
        kind = "ramp" if el.is_a("IfcRamp") or el.is_a("IfcRampFlight") else "stair"
        label = f"{el.is_a()} {el.Name or el.GlobalId!r}"
        parts = [p for p in walked_parts(el) if p.id() in shp]
        if not parts:
            notes.append(f"{label}: no geometry; left out")
            continue
        st = _stair(el, kind, parts, shp, floors, scale, used, label, notes)
        if st is not None:
            out.append(st)
    return out


def _stair(el, kind, parts, shp, floors, scale, used, label, notes) -> Stair | None:
    shapes = [shp[p.id()] for p in parts]
    zmin, zmax = min(s.zmin for s in shapes), max(s.zmax for s in shapes)
    home = mdl.ifc_element.get_container(el)
    joined = _joined(floors, zmin, zmax, home)
    if len(joined) < 2:
        notes.append(
            f"{label}: z {zmin:.2f} to {zmax:.2f} m joins {len(joined)} storey read "
            f"({', '.join(f.id for f in joined) or 'none'}); left out"
        )
        return None
    verts = [tuple(v) for s in shapes for v in s.mesh.vertices[:, :2]]
    rect = MultiPoint(verts).minimum_rotated_rectangle
    if not isinstance(rect, Polygon) or rect.area <= 0:
        notes.append(f"{label}: its shape has no plan area; left out")
        return None
    footprint, lost = _on_floors(rect, joined)
    if footprint is None:
        notes.append(f"{label}: its footprint lies off the walkable floor of storey {lost!r}; left out")
        return None
    flights = [p for p in parts if any(p.is_a(c) for c in _FLIGHTS)] or parts
    width, why = _width(el, flights, shp, scale)
    room = _short_side(footprint)
    if width > room + 1e-6:  # clipped to the floor: no wider than what is left of it
        width, why = round(room, 3), f"{why}; narrowed to its footprint on the floors"
    riser, tread, rt_why = _riser_tread(el, flights, joined, scale)
    landing = 0.0
    if len(flights) > 1:  # a dog-leg: the half landing walked round between two flights
        landing = round(math.pi / 2 * width * (len(flights) - 1), 3)
    slope = None
    if kind == "ramp":
        run = sum(_sides(shp[f.id()])[1] for f in flights)
        slope = min(1.0, max(0.01, (zmax - zmin) / run)) if run > 0 else 1 / 12
    base = opening_name(el.Name, el.Tag)
    ident = unique(kind if base == "door" else base, used)
    cut = rect.area - footprint.area
    notes.append(
        f"{kind} {ident!r} from {label}: z {zmin:.2f} to {zmax:.2f} m joins "
        + ", ".join(f"{f.id} ({f.elevation:g} m)" for f in joined)
        + f"; footprint {footprint.area:.2f} m2"
        + (f" ({cut:.2f} m2 off the storeys' walkable floor clipped)" if cut > 0.01 else "")
        + f"; width {width:.2f} m ({why})"
        + (f"; slope {slope:.3f}" if slope is not None else f"; riser {riser:.3f} m, tread {tread:.3f} m ({rt_why})")
        + (f"; landing {landing:.2f} m" if landing else "")
    )
    return Stair(
        id=ident,
        storeys=tuple(f.id for f in joined),
        footprint=footprint,
        width=width,
        riser=riser,
        tread=tread,
        slope=slope,
        landing=landing,
    )


def _joined(floors: list[StoreyFloor], zmin: float, zmax: float, home) -> list[StoreyFloor]:
    """The storeys a stair spanning ``zmin`` to ``zmax`` joins, lowest first, one per elevation.

    Those whose elevation its shape spans (:data:`REACH` either way), and the one it is contained
    in unless that lies above its top (a stair filed under the wrong storey must not climb to it).
    Of storeys at one elevation (two wings filed apart) it joins the one it is contained in, else
    the first: a flight climbs.
    """
    out: dict[float, StoreyFloor] = {}
    for f in floors:
        mine = home is not None and f.storey.entity == home
        if not (zmin - REACH <= f.elevation <= zmax + REACH or (mine and f.elevation <= zmax + REACH)):
            continue
        key = round(f.elevation, 3)
        if key not in out or mine:
            out[key] = f
    return [out[k] for k in sorted(out)]


def _on_floors(rect: Polygon, joined: list[StoreyFloor]) -> tuple[Polygon | None, str | None]:
    """``rect`` clipped to every joined storey's walkable floor (its largest piece), or the storey it misses."""
    g = rect
    for f in joined:
        g = g.intersection(f.walkable)
        pieces = [p for p in getattr(g, "geoms", [g]) if isinstance(p, Polygon) and not p.is_empty]
        if not pieces or max(p.area for p in pieces) < _MIN_OVERLAP * rect.area:
            return None, f.id
        g = max(pieces, key=lambda p: p.area)
    out = shapely.set_precision(g, 1e-4)
    return (out, None) if isinstance(out, Polygon) and not out.is_empty else (None, joined[0].id)


def _sides(shape) -> tuple[float, float]:
    """Short and long side of a shape's plan rectangle (metres)."""
    rect = MultiPoint([tuple(v) for v in shape.mesh.vertices[:, :2]]).minimum_rotated_rectangle
    if not isinstance(rect, Polygon):
        return 0.0, float(rect.length)
    c = list(rect.exterior.coords)
    a, b = math.dist(c[0], c[1]), math.dist(c[1], c[2])
    return min(a, b), max(a, b)


def _short_side(poly: Polygon) -> float:
    c = list(poly.minimum_rotated_rectangle.exterior.coords)
    return min(math.dist(c[0], c[1]), math.dist(c[1], c[2]))


def _number(v) -> float | None:
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) and x > 0 else None


def _given(els, pairs, scale: float) -> tuple[float, str] | None:
    """The first positive length ``(pset, property)`` of ``pairs`` on any of ``els``, in metres."""
    for pset, prop in pairs:
        for el in els:
            v = _number(mdl.ifc_element.get_pset(el, pset, prop))
            if v is not None:
                return v * scale, f"{pset}.{prop}"
    return None


def _width(el, flights, shp, scale: float) -> tuple[float, str]:
    given = _given([*flights, el], _WIDTHS, scale)
    if given is not None:
        return round(given[0], 3), given[1]
    short = min(_sides(shp[f.id()])[0] for f in flights)
    width = max(MIN_WIDTH, short - HANDRAIL_ALLOWANCE)
    return round(width, 3), f"flight {short:.2f} m wide less {HANDRAIL_ALLOWANCE} m, at least {MIN_WIDTH} m"


def _riser_tread(el, flights, joined, scale: float) -> tuple[float, float, str]:
    """Riser and tread from the model where it gives them (and they are a stair's), else 7/11.

    The flights' common property set first, then the stair's, then the flights' own attributes
    (IFC2X3 and IFC4 have ``RiserHeight`` and ``TreadLength`` there, which Revit's IFC2X3 export
    writes in feet whatever the file's unit: a value no stair has is passed over); a riser from
    ``NumberOfRiser`` and the rise between the first two storeys joined where only the count is.
    """
    els = [*flights, el]

    def candidates(attr: str, k: float) -> list[tuple[float, str]]:
        """Every positive ``attr`` the model gives, times ``k``, in the order they are trusted."""
        out = []
        for pset in _COMMON:
            for e in els:
                v = _number(mdl.ifc_element.get_pset(e, pset, attr))
                if v is not None:
                    out.append((v * k, f"{pset}.{attr}"))
        for e in els:
            v = _number(getattr(e, attr, None))
            if v is not None:
                out.append((v * k, f"{e.is_a()}.{attr}"))
        return out

    risers = candidates("RiserHeight", scale)
    counts = candidates("NumberOfRiser", 1.0) + candidates("NumberOfRisers", 1.0)
    if counts:
        rise = joined[1].elevation - joined[0].elevation
        risers.append((rise / max(1, round(counts[0][0])), f"rise / {counts[0][1]}"))
    r = next((x for x in risers if x[0] < 0.3), None)
    t = next((x for x in candidates("TreadLength", scale) if x[0] < 0.6), None)
    why = ", ".join(w for _, w in (x for x in (r, t) if x is not None))
    if r is None or t is None:
        why = f"{why}; the rest the 7/11 stair" if why else "not in the model: the 7/11 stair"
    return round(r[0] if r else RISER, 4), round(t[0] if t else TREAD, 4), why
