"""Reading one storey of an IFC building model as a :class:`FloorPlan` (read-only format).

The rules (``docs/ifc.md``), in the order they are applied:

* **Storey**: ``storey=`` by Name (case-insensitive) or GlobalId; by default the ground floor, the
  storey with walls whose elevation is closest to 0 m, preferring >= 0 (no Elevation counts as 0).
* **Cut**: every wall, door and space is triangulated in world coordinates (metres, whatever the
  file's length unit) and cut horizontally at storey elevation + 1.2 m.
* **Exterior walls**: ``Pset_WallCommon.IsExternal``; where a wall has none, its EXTERNAL
  ``IfcRelSpaceBoundary``; where it has neither, whether it touches the outer ring of all walls.
  The outline is the outer ring of their union; the exterior thickness is the median distance
  from its outer ring to its inner ones. Exterior walls off that ring (a party wall) are kept
  as interior walls, reaching the exterior wall.
* **Exits**: doors in an exterior wall (``Pset_DoorCommon.IsExternal``, an exterior host wall
  through IfcRelVoidsElement/IfcRelFillsElement, or lying on the outline, unless
  ``IsExternal`` is FALSE). Ids from Name, Tag, or the space the door opens into
  (:mod:`._ifc_openings`); ``FireExit`` is kept in ``meta``. Other doors are interior openings.
* **Entrance**: ``entrance=`` (exit id, Name, Tag or GlobalId), else the widest exterior door
  into a space named like an entry (ENTRY, LOBBY, FOYER, EINGANG, FLUR, ...), else the widest
  (a door marked FireExit last).
* **Hiding places**: IfcSpace footprints, chosen by name (``hiding_spaces``), by usage
  (``hiding_usage``: a word in LongName, Name, ObjectType or category) or in the sidecar.
* **Spawn**: the sidecar's, else the default 4 x 4 m square just inside the entrance, clipped to
  the walkable floor of the room it opens into (:mod:`asi_design.plan.spawn`).
* **Occupants**: the IBC business load, one per 13.94 m2 gross (floor, 1 to 100), or the sidecar.

Every decision is written to ``FloorPlan.provenance``, including the spaces found.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon

from asi_design.core.errors import AsiDesignError, GeometryError, PlanFormatError
from asi_design.io import _ifc_geometry as geo
from asi_design.io import _ifc_model as mdl
from asi_design.io._ifc_openings import ENTRY_WORDS, door_info, exits_and_doors, pick_entrance, sidecar_exit
from asi_design.io._ifc_sidecar import read_sidecar
from asi_design.io._spaces import Space, hiding_places
from asi_design.io.registry import Loader
from asi_design.plan.checks import require_valid
from asi_design.plan.floorplan import FloorPlan, Spawn, Wall
from asi_design.plan.spawn import with_default_spawn

__all__ = ["CUT_HEIGHT", "ENTRY_WORDS", "IBC_M2_PER_OCCUPANT", "LOADER", "read_ifc"]

CUT_HEIGHT = 1.2  # metres above the storey floor, as for USD (``docs/formats.md``)
IBC_M2_PER_OCCUPANT = 13.94  # IBC table 1004.5, business use: 150 ft2 gross per occupant
MAX_DEFAULT_OCCUPANTS = 100
_WALLS = ("IfcWall", "IfcCurtainWall")


def read_ifc(path, *, storey=None, entrance=None, hiding_spaces=None, hiding_usage=None, sidecar=None) -> FloorPlan:
    """Read one storey of ``path``; every failure is a one-line :class:`PlanError` naming the file.

    ifcopenshell checks no attribute's type: in a malformed file a Name may be an entity, a list
    may hold nothing. What such data makes fail on the way is reported as the file's fault, in one
    line (``--debug`` shows where).
    """
    try:
        return _read(
            Path(path),
            storey=storey,
            entrance=entrance,
            hiding_spaces=hiding_spaces,
            hiding_usage=hiding_usage,
            sidecar=sidecar,
        )
    except AsiDesignError:
        raise
    except (TypeError, AttributeError, ValueError, IndexError, KeyError, RuntimeError) as exc:
        raise PlanFormatError(
            f"not a readable IFC model: {type(exc).__name__}: {' '.join(str(exc).split())} "
            "(an entity with attributes of the wrong type?)",
            path=str(path),
        ) from exc


def _read(path: Path, *, storey, entrance, hiding_spaces, hiding_usage, sidecar) -> FloorPlan:
    car = read_sidecar(sidecar) if sidecar else None
    model = mdl.open_model(path)
    scale = mdl.unit_scale(model)
    all_storeys = mdl.storeys(model)
    st = mdl.select_storey(
        all_storeys,
        storey or (car.storey if car is not None else None),
        lambda s: bool(mdl.storey_elements(s, _WALLS)),
        path,
    )
    notes = [f"storey {st.describe()} of {len(all_storeys)}: {', '.join(s.label for s in all_storeys)}"]
    if scale != 1.0:
        notes.append(f"length unit {scale:g} m (geometry converted to metres)")

    walls = mdl.storey_elements(st, _WALLS)
    if not walls:
        walled = [s.label for s in all_storeys if mdl.storey_elements(s, _WALLS)]
        raise GeometryError(
            f"storey {st.label!r} has no walls; storeys with walls: {', '.join(walled) or 'none'}", path=str(path)
        )
    doors = mdl.storey_elements(st, "IfcDoor")
    spaces = mdl.storey_elements(st, "IfcSpace")
    parts = {w.id(): list(mdl.ifc_element.get_parts(w)) for w in walls}  # curtain wall plates, wall layers
    shp = geo.shapes(model, walls + doors + spaces + [p for ps in parts.values() for p in ps])

    z = st.floor_z + CUT_HEIGHT
    secs = _wall_sections(walls, parts, shp, z)
    if not secs:
        wall_shapes = [shp[w.id()] for w in walls if w.id() in shp]
        if wall_shapes:  # an Elevation that disagrees with the geometry: cut 1.2 m above the lowest wall
            z = min(s.zmin for s in wall_shapes) + CUT_HEIGHT
            notes.append(f"no wall crosses elevation + {CUT_HEIGHT} m; cut 1.2 m above the lowest wall instead")
            secs = _wall_sections(walls, parts, shp, z)
    if not secs:
        raise GeometryError(f"no wall of storey {st.label!r} has geometry at z = {z:.2f} m", path=str(path))
    notes.append(f"cut at z = {z:.2f} m: {len(secs)} of {len(walls)} walls")
    missed = [w for w in walls if w.id() not in secs]
    if missed:
        notes.append(
            f"{len(missed)} walls filed under the storey do not reach the cut, skipped: "
            + ", ".join(w.Name or w.GlobalId for w in missed)
        )

    exterior, rules = _classify_walls(model, walls, secs)
    names = {w.id(): w.Name or w.GlobalId for w in walls}
    notes += [
        f"{len(ids)} exterior walls by {rule}: {', '.join(names[i] for i in ids)}" for rule, ids in rules.items() if ids
    ]
    doors_found = door_info(doors, shp, z, scale)
    outline, band, t = _outline(path, st, [secs[i] for i in exterior], doors_found, exterior)
    notes.append(
        f"outline {outline.area:.1f} m2, exterior wall thickness {t:.3f} m (median distance outer to inner face)"
    )

    inner_walls = [secs[w.id()] for w in walls if w.id() in secs and w.id() not in exterior]
    leftovers = [_off_ring(secs[i], band) for i in exterior]  # party walls off the ring
    wall_objs = _walls(list(inner_walls + leftovers), outline)

    rooms = _spaces(spaces, shp, z)
    notes += [f"space {lbl!r} ({sp.Name}): {poly.area:.1f} m2" for sp, lbl, poly in rooms]
    adjacency = mdl.boundary_spaces(model)
    exits, inner_doors = exits_and_doors(doors_found, exterior, outline, t, notes, rooms, adjacency)
    if car is not None:
        exits += [sidecar_exit(e, outline, car) for e in car.exits]
    exits, inner_doors = pick_entrance(
        exits,
        inner_doors,
        entrance or (car and car.entrance),
        doors_found,
        rooms,
        adjacency,
        (t, outline, st, path),
        notes,
    )

    plan = FloorPlan(
        name=f"{path.stem}: {st.name}" if st.name else path.stem,
        outline=outline,
        exterior_thickness=t,
        interior_thickness=_interior_thickness(wall_objs),
        walls=tuple(wall_objs),
        doors=tuple(inner_doors),
        exits=tuple(exits),
        source=str(path),
    )
    hide_names = (hiding_spaces,) if isinstance(hiding_spaces, str) else tuple(hiding_spaces or ())
    usages = (hiding_usage,) if isinstance(hiding_usage, str) else tuple(hiding_usage or ())
    hiding = hiding_places(plan, _rooms_as_spaces(rooms), names=hide_names, usages=usages, sidecar=car, path=path)
    spawn = None if car is None or car.spawn is None else Spawn(center=car.spawn[0], size=car.spawn[1])
    occupants = car.occupants if car is not None and car.occupants else _ibc_occupants(plan.area)
    notes.append(
        f"{occupants} occupants"
        + (
            " (sidecar)"
            if car is not None and car.occupants
            else f" (IBC: {plan.area:.0f} m2 / {IBC_M2_PER_OCCUPANT} m2, max 100)"
        )
    )
    plan = with_default_spawn(
        plan.replace(
            hiding_places=tuple(hiding), shooter_spawn=spawn, occupant_count=occupants, provenance=tuple(notes)
        )
    )
    require_valid(plan, str(path))
    return plan


LOADER = Loader(
    name="ifc",
    suffixes=(".ifc",),
    read=read_ifc,
    write=None,
    description="IFC building model (one storey; read-only)",
    options=("storey", "entrance", "hiding_spaces", "hiding_usage", "sidecar"),
)


# ---------------------------------------------------------------------- walls
def _wall_sections(walls, parts, shp, z) -> dict[int, object]:
    out = {}
    for w in walls:
        pieces = [shp[e.id()] for e in [w] + parts[w.id()] if e.id() in shp]
        cut = [geo.section(s, z) for s in pieces]
        cut = [c for c in cut if c is not None]
        if cut:
            out[w.id()] = shapely.union_all(cut)
    return out


def _classify_walls(model, walls, secs) -> tuple[set[int], dict[str, list[int]]]:
    """Which cut walls are exterior, and by which rule (pset, space boundary, geometry)."""
    ext_b, bounded = mdl.boundary_externals(model)
    exterior: set[int] = set()
    rules: dict[str, list[int]] = {
        "Pset IsExternal": [],
        "EXTERNAL space boundaries": [],
        "touching the outer ring": [],
    }
    unknown = []
    for w in walls:
        if w.id() not in secs:
            continue
        flag = mdl.external_flag(w)
        if flag is not None:
            rule = "Pset IsExternal"
        elif w.id() in bounded:
            flag, rule = w.id() in ext_b, "EXTERNAL space boundaries"
        else:
            unknown.append(w.id())
            continue
        if flag:
            exterior.add(w.id())
            rules[rule].append(w.id())
    if not exterior:  # nothing says which walls are external (IfcOpenHouse): geometry decides for all
        unknown = list(secs)
    if unknown:
        ring = _outer_ring(shapely.union_all(list(secs.values())))
        for i in unknown:
            if ring is not None and secs[i].distance(ring) < 0.05:
                exterior.add(i)
                rules["touching the outer ring"].append(i)
    return exterior, rules


def _outer_ring(g):
    for c in (0.05, 0.15, 0.3):
        closed = g.buffer(c, join_style="mitre").buffer(-c, join_style="mitre")
        polys = geo.polygons(closed)
        if polys:
            best = max(polys, key=lambda p: Polygon(p.exterior).area)
            if best.interiors:
                return best.exterior
    return None


def _outline(path, st, ext_secs, door_info, exterior):
    """Outer ring of the exterior walls, their band, and the band's mean thickness."""
    base = shapely.union_all(ext_secs) if ext_secs else Polygon()
    attempts = [base]
    rects = [d["rect"] for d in door_info if d["flag"] or d["host"] & exterior]
    if rects:  # door leaves as gap fillers, only needed when a wall was cut with its openings
        attempts.append(shapely.union_all([base] + rects))
    for g in attempts:
        for c in (0.05, 0.15, 0.3, 0.6):
            closed = g.buffer(c, join_style="mitre").buffer(-c, join_style="mitre")
            polys = geo.polygons(closed)
            if not polys:
                continue
            best = max(polys, key=lambda p: Polygon(p.exterior).area)
            if best.interiors:
                outline = Polygon([(round(x, 4) + 0.0, round(y, 4) + 0.0) for x, y in best.exterior.coords]).simplify(
                    0.005
                )
                t = min(1.0, max(0.05, _band_thickness(best)))
                band = outline.difference(outline.buffer(-t, join_style="mitre"))
                return outline, band, round(t, 4)
    raise GeometryError(
        f"exterior walls of storey {st.label!r} do not close a ring ({len(ext_secs)} found); "
        "check IsExternal on its walls",
        path=str(path),
    )


_MAX_SAMPLES = 20_000


def _band_thickness(band: Polygon) -> float:
    """How thick the exterior wall band is: the median distance from its outer ring to its inner rings.

    Sampled every 10 cm along the outer ring (at most 20,000 points: an absurd outline is refused
    by the size check after this, and must not cost minutes first). A party wall joining the band (a duplex) adds area
    and inner rings but changes no such distance, where band area / mean perimeter counted it
    (0.285 m for 0.30 m walls); a corner's longer diagonal is outvoted by the straight runs.
    """
    ring = band.exterior
    holes = shapely.union_all([shapely.LinearRing(r.coords) for r in band.interiors])
    n = min(_MAX_SAMPLES, max(16, int(ring.length / 0.1)))
    pts = shapely.line_interpolate_point(ring, np.linspace(0.0, ring.length, n, endpoint=False))
    return float(np.median(shapely.distance(pts, holes)))


def _off_ring(section, band):
    """The part of an exterior wall's section off the band (a party wall), reaching the band's inner face.

    The section less the band grown by 2 cm drops slivers where the wall is a little thicker
    than the band; growing what is left by 3 cm within the section and taking the band off again
    brings the party wall back to the band, so it closes against the exterior wall.
    """
    rest = section.difference(band.buffer(0.02))
    if rest.is_empty:
        return rest
    return rest.buffer(0.03, join_style="mitre").intersection(section).difference(band)


def _walls(polys, outline) -> list[Wall]:
    """Interior walls, clipped to the outline: centre line + thickness where a part is a rectangle."""
    out = []
    for g in polys:
        for part in geo.polygons(g.intersection(outline)):
            part = part.buffer(-0.01, join_style="mitre").buffer(0.01, join_style="mitre")  # drop slivers
            for p in geo.polygons(part):
                if p.area < 0.01:
                    continue
                out.append(_wall_from(p))
    return out


def _wall_from(p: Polygon) -> Wall:
    rect = p.minimum_rotated_rectangle
    if not p.interiors and rect.area > 0 and p.area >= 0.98 * rect.area:
        c = list(rect.exterior.coords)[:4]
        e1, e2 = math.dist(c[0], c[1]), math.dist(c[1], c[2])
        if e1 >= e2:  # centre line joins the midpoints of the two short sides
            a, b, thick = _mid(c[1], c[2]), _mid(c[3], c[0]), e2
        else:
            a, b, thick = _mid(c[0], c[1]), _mid(c[2], c[3]), e1
        return Wall(path=(a, b), thickness=round(thick, 4))
    return Wall(area=shapely.set_precision(p, 1e-4))


def _mid(a, b) -> tuple[float, float]:
    return (round((a[0] + b[0]) / 2, 4), round((a[1] + b[1]) / 2, 4))


# ---------------------------------------------------------------------- spaces, hiding, spawn
def _spaces(spaces, shp, z) -> list[tuple]:
    out = []
    for sp in spaces:
        s = shp.get(sp.id())
        if s is None:
            continue
        g = geo.section(s, z) if s.crosses(z) else geo.footprint(s)
        polys = geo.polygons(g)
        if polys:
            out.append((sp, mdl.space_label(sp), max(polys, key=lambda p: p.area)))
    return out


def _rooms_as_spaces(rooms) -> list[Space]:
    """The storey's IfcSpaces as :class:`Space`: usage from LongName, Name, ObjectType and the
    category of ``Pset_SpaceCommon`` (``Category``, or ``Reference``) or ``OccupancyType``."""
    out = []
    for sp, lbl, poly in rooms:
        common = mdl.ifc_element.get_pset(sp, "Pset_SpaceCommon") or {}
        occupancy = mdl.ifc_element.get_pset(sp, "Pset_SpaceOccupancyRequirements") or {}
        words = [
            sp.LongName,
            sp.Name,
            getattr(sp, "ObjectType", None),
            common.get("Category"),
            common.get("Reference"),
            occupancy.get("OccupancyType"),
        ]
        usage = " ".join(str(w).strip() for w in words if isinstance(w, str) and w.strip())
        names = tuple(dict.fromkeys(n for n in (lbl, sp.Name, sp.GlobalId) if n))
        number = (sp.Name or "").strip() if sp.LongName else ""
        out.append(Space(label=lbl, names=names, usage=usage or lbl, area=poly, number=number))
    return out


def _ibc_occupants(area: float) -> int:
    return max(1, min(MAX_DEFAULT_OCCUPANTS, int(area // IBC_M2_PER_OCCUPANT)))


def _interior_thickness(walls: list[Wall]) -> float:
    """Median thickness of the rectangular interior walls (0.15 m when there are none)."""
    ts = sorted(w.thickness for w in walls if w.thickness is not None)
    return round(ts[len(ts) // 2], 4) if ts else 0.15
