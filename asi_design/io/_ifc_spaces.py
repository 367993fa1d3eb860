"""IfcSpace footprints, the one source of a room's floor, checked against the area the model records.

Every use the IFC reader makes of a room takes its footprint from :func:`footprints`: the hiding
places chosen among the rooms (:mod:`._spaces`), the room a door is named after and the one the
entrance opens into (:mod:`._ifc_openings`), the notes. How a space's ``Body`` is read:

* a swept solid (``IfcExtrudedAreaSolid``, also through ``IfcMappedItem``): its profile
  (:mod:`._ifc_profiles`: arbitrary closed and with voids, rectangle, circle, composite, ...),
  placed by the profile's ``Position``, the solid's ``Position`` and the space's placement, and
  moved along an oblique extrusion to the cut height. Triangulating such a solid loses the holes
  of a profile with voids: an open-plan office around two columns came out as one column's square
  (0.085 m2 where the model records 220.8 m2);
* anything else (``IfcFacetedBrep``, a surface model, a tessellation, a boolean clipping, a
  profile not read here): the triangulated shape cut at the storey's cut height, the pieces
  unioned; projected when it does not reach the cut (a space filed at the wrong height).

Where the space carries an area (``Qto_SpaceBaseQuantities`` or ArchiCAD's ``BaseQuantities``
``NetFloorArea`` / ``GrossFloorArea``, or an authoring tool's ``Area``: Revit's
``PSet_Revit_Dimensions``, GSA's ``GSA BIM Area``), the footprint is compared with the one
closest to it; more than :data:`AREA_TOLERANCE` off it (and more than a band :data:`WALL_BAND_M`
wide along the footprint's outline makes up) is a warning (``F132``) naming the room, both areas
and how the footprint was read. The storey's totals are a note.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import ifcopenshell.util.element as ifc_element
import ifcopenshell.util.placement as ifc_placement
import ifcopenshell.util.unit as ifc_unit
import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import MultiPolygon, Polygon

from asi_design.core.diagnostics import Issue, issue
from asi_design.io import _ifc_geometry as geo
from asi_design.io._ifc_model import space_label
from asi_design.io._ifc_profiles import UnreadableGeometry, profile_region
from asi_design.plan.summary import SpaceTotals

__all__ = [
    "AREA_TOLERANCE",
    "WALL_BAND_M",
    "Footprint",
    "RecordedArea",
    "Room",
    "area_findings",
    "footprints",
    "note",
    "rooms",
]

AREA_TOLERANCE = 0.10  # a footprint further than this share off the area the model records is a warning
WALL_BAND_M = 0.25
"""Unless a band this wide along the footprint's outline makes up the difference: the model then
measured its area to other faces of the same walls (the Revit 2011 duplex's rooms' ``Area`` is
their footprint and a band 0.06 to 0.21 m wide along it, as if measured to the walls' centre
lines: 7 to 23 % more on its small rooms). Only rooms under about 10 x 10 m are affected: on larger ones 10 % is wider."""
_LEVEL = 0.999  # |cos| of the profile plane's tilt from the floor: a profile past 2.6 degrees is cut as a mesh
_FLOOR_AREAS = ("NetFloorArea", "GrossFloorArea")  # quantities, in whichever set the tool files them
_TOOL_AREAS = ("area", "gsa bim area")  # properties, case-folded: Revit's Area, GSA's area
# What malformed entity data raises on the way (ifcopenshell checks no attribute's type)
_MALFORMED = (TypeError, ValueError, AttributeError, IndexError, KeyError, RuntimeError, ZeroDivisionError)


class Room(NamedTuple):
    """A room of the storey as the doors and hiding places see it: ``(IfcSpace, label, footprint)``."""

    entity: Any
    label: str
    footprint: Polygon | MultiPolygon


class RecordedArea(NamedTuple):
    """An area the model itself records for a space: ``value`` in m2, ``source`` ``pset.property``."""

    value: float
    source: str


@dataclass(frozen=True)
class Footprint:
    """One IfcSpace's floor at the cut, in world metres; ``polygon`` is ``None`` when nothing was read.

    Attributes:
        how: how it was read, for the notes and warnings
            (``IfcExtrudedAreaSolid of IfcArbitraryProfileDefWithVoids``).
        recorded: the area the model records for it closest to the footprint, if any.
    """

    entity: Any
    label: str
    polygon: Polygon | MultiPolygon | None
    how: str
    recorded: RecordedArea | None = None

    @property
    def area(self) -> float:
        return 0.0 if self.polygon is None else float(self.polygon.area)

    @property
    def disagrees(self) -> bool:
        """More than :data:`AREA_TOLERANCE` off the area the model records, and more than a band
        :data:`WALL_BAND_M` wide along the footprint's outline (``False`` with no area recorded)."""
        rec = self.recorded
        if rec is None:
            return False
        off = abs(self.area - rec.value)
        outline = 0.0 if self.polygon is None else float(self.polygon.length)
        return off > AREA_TOLERANCE * rec.value and off > WALL_BAND_M * outline


@dataclass(frozen=True)
class _Units:
    length: float  # metres per file length unit
    area: float  # m2 per file area unit
    angle: float  # radians per file plane angle unit


def footprints(model, spaces: list, z: float, shapes: dict, scale: float) -> list[Footprint]:
    """Each of ``spaces``' footprint at world height ``z`` (metres), in ``spaces``' order.

    Args:
        shapes: element id -> :class:`~._ifc_geometry.Shape`, the triangulated spaces, for those
            whose ``Body`` is not a swept solid read here.
        scale: metres per file length unit.
    """
    units = _Units(scale, _unit(model, "AREAUNIT"), _unit(model, "PLANEANGLEUNIT"))
    out = []
    for sp in spaces:
        polygon, how = _swept(sp, z, units)
        if polygon is None:
            polygon, how = _cut(shapes.get(sp.id()), z, how)
        out.append(Footprint(sp, space_label(sp), polygon, how, _recorded(sp, units.area, polygon)))
    return out


def rooms(found: list[Footprint]) -> list[Room]:
    """The footprints that have an area, as the rooms the rest of the reader uses."""
    return [Room(f.entity, f.label, f.polygon) for f in found if f.polygon is not None]


def area_findings(found: list[Footprint]) -> list[str | Issue]:
    """The ``F132`` warnings for footprints the model's own areas disagree with, and the storey's totals."""
    out: list[str | Issue] = []
    for f in found:
        if f.disagrees:
            p = None if f.polygon is None else f.polygon.representative_point()
            out.append(
                issue(
                    "F132",
                    f"IfcSpace {f.entity.GlobalId}",
                    _disagreement(f),
                    at=None if p is None else (round(p.x, 4), round(p.y, 4)),
                )
            )
    if found:
        with_area = [f for f in found if f.recorded is not None]
        out.append(
            SpaceTotals(
                spaces=len(found),
                footprint_m2=sum(f.area for f in found),
                recorded_spaces=len(with_area),
                recorded_m2=sum(f.recorded.value for f in with_area if f.recorded is not None),
                recorded_footprint_m2=sum(f.area for f in with_area),
            )
        )
    return out


def note(f: Footprint) -> str:
    """The provenance line for one space: ``space 'Flur' (1): 11.5 m2 (how; the model records ...)``."""
    rec = "" if f.recorded is None else f"; the model records {_m2(f.recorded.value)} m2"
    return f"space {f.label!r} ({f.entity.Name}): {f.area:.1f} m2 ({f.how}{rec})"


def _disagreement(f: Footprint) -> str:
    rec = f.recorded
    assert rec is not None  # only asked for footprints that disagree
    name = f" ({f.entity.Name})" if f.entity.Name and f.entity.Name != f.label else ""
    off = abs(f.area - rec.value) / rec.value * 100
    return (
        f"room {f.label!r}{name} has a footprint of {_m2(f.area)} m2 (the model records {_m2(rec.value)} m2 "
        f"in {rec.source}), {off:.0f}% {'less' if f.area < rec.value else 'more'}; read from {f.how}"
    )


def _m2(a: float) -> str:
    """An area as people write it: ``0.085``, ``3.16``, ``4.00``, ``220.8``."""
    return f"{a:.1f}" if a >= 10 else f"{a:.2f}" if a >= 1 else f"{a:.3g}"


def _unit(model, kind: str) -> float:
    try:
        value = float(ifc_unit.calculate_unit_scale(model, kind))
    except Exception:  # no IfcUnitAssignment: the schema's SI default
        return 1.0
    return value if math.isfinite(value) and value > 0 else 1.0


# ---------------------------------------------------------------------- swept solids
def _swept(space, z: float, units: _Units) -> tuple[Polygon | MultiPolygon | None, str]:
    """The footprint from the space's swept solids, or ``(None, what the Body is)`` when it has others."""
    rep = _body(space)
    if rep is None:
        return None, "no Body representation"
    try:
        items = list(_resolved(rep, _placement(space)))
    except _MALFORMED:  # a placement or mapping not read here (UnreadableGeometry too): the mesh
        return None, _kinds(rep.Items or ())
    if not items:
        return None, "an empty Body representation"
    if any(it.is_a() != "IfcExtrudedAreaSolid" for it, _ in items):  # tapered, revolved, Brep, ...
        return None, _kinds([it for it, _ in items])
    try:
        pieces = [_extrusion(it, m, z, units) for it, m in items]
    except UnreadableGeometry as exc:  # a profile or curve not read here: the mesh, saying why
        return None, f"{_kinds([it for it, _ in items])} ({exc})"
    except _MALFORMED:  # malformed entity data: the mesh, which may still make sense of it
        return None, _kinds([it for it, _ in items])
    crossing = [g for g, crosses in pieces if crosses]
    polys = geo.polygons(shapely.union_all(crossing or [g for g, _ in pieces]))
    how = " + ".join(dict.fromkeys(f"IfcExtrudedAreaSolid of {it.SweptArea.is_a()}" for it, _ in items))
    if not crossing:
        how += f", projected (it does not reach z = {z:.2f} m)"
    return _merged(polys), how


def _body(space):
    """The space's 3D body: the representation named ``Body``, else the first solid or surface one."""
    reps = list(space.Representation.Representations or ()) if space.Representation is not None else []
    named = [r for r in reps if (r.RepresentationIdentifier or "").casefold() == "body"]
    solid = [r for r in reps if r.RepresentationType in _BODY_TYPES]
    return (named or solid or [None])[0]


_BODY_TYPES = {
    "SweptSolid",
    "AdvancedSweptSolid",
    "Brep",
    "AdvancedBrep",
    "SolidModel",
    "SurfaceModel",
    "Tessellation",
    "Clipping",
    "CSG",
    "MappedRepresentation",
}


def _resolved(rep, m: np.ndarray):
    """``(item, 4 x 4 placement in file units)`` for each item, mapped items unfolded."""
    for it in rep.Items or ():
        if it.is_a("IfcMappedItem"):
            t = ifc_placement.get_mappeditem_transformation(it)
            if t is None:  # a 2D mapping target: not a room's body
                raise UnreadableGeometry("an IfcMappedItem with a 2D target")
            yield from _resolved(it.MappingSource.MappedRepresentation, m @ t)
        else:
            yield it, m


def _placement(space) -> np.ndarray:
    if space.ObjectPlacement is None:
        return np.eye(4)
    return np.asarray(ifc_placement.get_local_placement(space.ObjectPlacement), dtype=float)


def _extrusion(item, m: np.ndarray, z: float, units: _Units) -> tuple[Polygon | MultiPolygon, bool]:
    """The section at height ``z`` of one extrusion placed by ``m``, in world metres, and whether
    the extrusion reaches ``z`` (if not, the end nearer ``z``)."""
    if item.Position is not None:
        m = m @ ifc_placement.get_axis2placement(item.Position)
    m = np.diag([units.length, units.length, units.length, 1.0]) @ m
    lin = m[:3, :3]
    normal = lin[:, 2] / np.linalg.norm(lin[:, 2])
    if abs(normal[2]) < _LEVEL:
        raise UnreadableGeometry("its profile does not lie level")
    direction = np.asarray(item.ExtrudedDirection.DirectionRatios, dtype=float)
    depth = float(item.Depth)
    sweep = lin @ (direction / np.linalg.norm(direction)) * depth  # the whole extrusion, world metres
    if abs(sweep[2]) < 1e-9:
        raise UnreadableGeometry("it is extruded sideways")
    z0 = float(m[2, 3])
    share = (z - z0) / sweep[2]
    reaches = 0.0 < share < 1.0
    shift = sweep[:2] * min(1.0, max(0.0, share))  # an oblique extrusion moves the section
    region = profile_region(item.SweptArea, radians_per_unit=units.angle)
    placed = affinity.affine_transform(
        region, [m[0, 0], m[0, 1], m[1, 0], m[1, 1], m[0, 3] + shift[0], m[1, 3] + shift[1]]
    )
    return placed, reaches


def _kinds(items) -> str:
    return ", ".join(dict.fromkeys(it.is_a() for it in items)) or "an empty Body representation"


def _merged(polys: list[Polygon]) -> Polygon | MultiPolygon | None:
    """The union of ``polys``, without the vertices on straight runs that a triangulated cut leaves
    (where it crosses the triangles' edges): a rectangle keeps four corners, however it was read."""
    if not polys:
        return None
    g = shapely.simplify(shapely.union_all(polys), 0.0, preserve_topology=False)
    parts = geo.polygons(g)
    if not parts:
        return None
    return parts[0] if len(parts) == 1 else MultiPolygon(parts)


# ---------------------------------------------------------------------- meshes, recorded areas
def _cut(shape, z: float, kinds: str) -> tuple[Polygon | MultiPolygon | None, str]:
    """The triangulated space cut at ``z`` (pieces unioned), or projected when it does not reach ``z``."""
    if shape is None:
        return None, f"{kinds}, no geometry"
    if shape.crosses(z):
        return _merged(geo.polygons(geo.section(shape, z, snap=geo.SNAP))), f"{kinds} cut at z = {z:.2f} m"
    return _merged(geo.polygons(geo.footprint(shape))), f"{kinds} projected (it does not reach z = {z:.2f} m)"


def _recorded(space, area_scale: float, polygon) -> RecordedArea | None:
    """The area the model records for ``space`` closest to its footprint's (the smallest with none)."""
    try:
        psets = ifc_element.get_psets(space)
    except Exception:  # a malformed property set is not worth refusing the model over
        return None
    found = []
    for pset, props in sorted(psets.items()):
        for key, value in props.items():
            if key == "id" or not (key in _FLOOR_AREAS or key.strip().casefold() in _TOOL_AREAS):
                continue
            if isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value) and value > 0:
                found.append(RecordedArea(float(value) * area_scale, f"{pset}.{key}"))
    if not found:
        return None
    near = 0.0 if polygon is None else float(polygon.area)
    return min(found, key=lambda r: (round(abs(r.value - near), 6), _rank(r.source), r.source))


def _rank(source: str) -> int:
    """Which of equal areas to name: the standard quantities first, then a tool's ``Area``."""
    key = source.rsplit(".", 1)[-1]
    return _FLOOR_AREAS.index(key) if key in _FLOOR_AREAS else 2 if key.casefold() == "area" else 3
