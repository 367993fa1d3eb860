"""DXF floor plans (``.dxf``): CAD drawings of one storey, read by layer and block (``docs/formats.md``, "DXF").

A sidecar listing ``storeys`` makes the drawing a building (:mod:`._dxf_building`): each
storey is :func:`read_storey`'s reading of the layers with its prefix or of its own file, by
the rules below, and stair footprints come from a ``stair`` layer.

The rules, in the order they are applied:

* **Units**: a sidecar's ``units``, else ``$INSUNITS`` (1 in, 2 ft, 4 mm, 5 cm, 6 m); anything
  else is an error, since a plan read in the wrong unit is silently wrong.
* **Layers** say what an entity is (:data:`~._dxf_sidecar.DEFAULT_LAYERS`, AIA/NCS names, plus
  the sidecar's ``layers``); an INSERT is a door if its layer is a door, exit or entrance layer,
  its block is named in the sidecar's ``blocks`` or its block's name contains ``DOOR``.
* **Outline**: the lines on the outline layers (``A-WALL-EXTR``), or the wall lines when there are
  none, healed (:mod:`._dxf_heal`) and polygonised: the outer ring of all faces is the outer face
  of the exterior wall. A closed ring just inside it on an outline layer is the wall's inner
  face and gives the exterior thickness.
* **Walls**: LINE, LWPOLYLINE and POLYLINE on wall layers are centre lines (an LWPOLYLINE's
  constant width is its thickness); pairs of parallel lines are one wall; pieces lying on the
  outline are the exterior wall and left out.
* **Doors**: door INSERTs (width: sidecar, ``WIDTH`` attribute, else the block's extents) and door
  swings (ARC on a door layer: the radius is the width); gaps drawn without either become doors
  (:mod:`._dxf_heal`). Doors on the outline are exits.
* **Exits**: door INSERTs on exit or entrance layers, or on the outline, and LINEs on an exit
  layer drawn across the opening. Ids from an ``ID`` attribute, else ``exit-1``, ``exit-2``, ...
  The main entrance: the entrance layer or block kind, the sidecar's ``entrance``, else the
  widest exit (a warning).
* **Areas**: closed polylines (or circles) on hiding, obstacle, furniture and spawn layers. A
  TEXT inside a hiding place, ``<id> [capacity] [protected]``, names it.
* **Occupants**: the sidecar's, else ``ASI_OCCUPANTS`` in the drawing's custom properties,
  else the IBC business load (capped at 100).

The writer (:mod:`._dxf_write`) draws a plan by the same conventions, so ``convert`` works both ways.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import shapely
import shapely.ops
from shapely.geometry import LineString, Point, Polygon

from asi_design.core.diagnostics import Issue, issue
from asi_design.core.errors import GeometryError, PlanFormatError
from asi_design.io import _dxf_entities as ent
from asi_design.io._dxf_building import read_building
from asi_design.io._dxf_heal import Strand, heal, loose_ends, pair_walls
from asi_design.io._dxf_sidecar import DxfSidecar, read_dxf_sidecar, sidecar_beside
from asi_design.io._dxf_write import write_dxf
from asi_design.io.registry import Loader
from asi_design.plan.checks import IBC_M2_PER_OCCUPANT, require_valid
from asi_design.plan.floorplan import EXIT, MAIN_ENTRANCE, Door, Exit, FloorPlan, HidingPlace, Obstacle, Spawn, Wall
from asi_design.plan.spawn import with_default_spawn

__all__ = ["IBC_M2_PER_OCCUPANT", "LOADER", "read_dxf", "read_storey", "write_dxf"]

_ROLE = {"exit": EXIT, "entrance": MAIN_ENTRANCE}


def read_dxf(path: str | Path, *, entrance: str | None = None, sidecar: str | Path | None = None) -> FloorPlan:
    """Read a DXF drawing; every failure is one line naming the file and the layer or entity.

    A sidecar listing ``storeys`` makes the drawing a building (:mod:`._dxf_building`): each
    storey read from its layers or its own file by :func:`read_storey`, then composed.

    Args:
        entrance: id of the exit to make the main entrance (overrides the drawing and sidecar).
        sidecar: the sidecar YAML; by default ``<file>.dxf.yaml`` beside the drawing, if any.
    """
    p = Path(path)
    car = read_dxf_sidecar(sidecar if sidecar is not None else sidecar_beside(p))
    if car.storeys:
        return read_building(p, car, read_storey, entrance=entrance)
    doc = ent.open_document(p)
    plan, _ = read_storey(p, doc, car, entrance=entrance or car.entrance)
    return require_valid(with_default_spawn(plan), str(p))


def read_storey(
    p: Path,
    doc,
    car: DxfSidecar,
    *,
    entrance: str | None = None,
    prefix: str | None = None,
    units: str | None = None,
    storey: str | None = None,
    occupants: int | None = None,
) -> tuple[FloorPlan, ent.Drawing]:
    """One storey's plan from ``doc`` (the layers starting with ``prefix``, or all), not yet checked, and what was read.

    ``units`` overrides the sidecar's; ``storey`` (a building's storey id) makes the plan one of
    several: no main entrance is chosen here (the building has one) and the ids the reader makes
    up (``exit-1``, ``hide-1``) start with the storey's id, since ids are unique in a building.
    The caller adds the default spawn and runs the plan checks.
    """
    if units is not None:
        car = dataclasses.replace(car, units=units)
    scale, unit_note = ent.metres_per_unit(doc, p, car)
    d = ent.read_drawing(doc, p, car, scale, prefix)
    notes: list[str | Issue] = [unit_note]
    if car.path:
        notes.append(f"sidecar {car.path}")
    if prefix is not None:
        notes.append(f"layers {prefix}*")
    if d.ignored:
        notes.append("ignored (no role): " + ", ".join(f"{k} ({n})" for k, n in sorted(d.ignored.items())))
    if d.shapes.get("stair") and storey is None:
        notes.append(f"{len(d.shapes['stair'])} stair footprint(s) ignored: one storey (a building lists storeys:)")
    tol = car.tolerance
    exits_lines = d.lines.get("exit", []) + d.lines.get("entrance", [])
    outline, ext_t = _outline(p, d, car, tol, exits_lines, notes)
    walls, doors = _walls_and_doors(d, outline, ext_t, tol, notes)
    ids = "" if storey is None else f"{storey}-"
    exits, doors = _exits(
        p, d, outline, _project_doors(doors, walls, outline.exterior), exits_lines, entrance, notes, ids
    )
    count = occupants if storey is not None else car.occupants
    if count is None and "ASI_OCCUPANTS" in d.custom and prefix is None:  # a whole file's count, not a storey's
        count = int(float(d.custom["ASI_OCCUPANTS"]))
    if count is None:
        count = max(1, min(100, round(outline.area / IBC_M2_PER_OCCUPANT)))
        notes.append(issue("F120", "occupants", f"{count} (IBC business load; not in the drawing or a sidecar)"))
    plan = FloorPlan(
        name=car.name or d.custom.get("ASI_NAME") or p.stem,
        outline=outline,
        exterior_thickness=ext_t,
        interior_thickness=car.interior_thickness or 0.15,
        walls=tuple(walls),
        doors=tuple(doors),
        exits=tuple(exits),
        hiding_places=_hiding(d, ids),
        obstacles=_obstacles(d),
        shooter_spawn=_spawn(d, notes),
        occupant_count=count,
        source=str(p),
        provenance=tuple(notes),
    )
    return plan, d


def _strands(lines: list[ent.Line]) -> list[Strand]:
    return [Strand(points=list(x.points), closed=x.closed, handle=x.handle, width=x.width) for x in lines]


def _outline(p: Path, d: ent.Drawing, car: DxfSidecar, tol: float, exit_lines, notes) -> tuple[Polygon, float]:
    """The outer face of the exterior wall, and the wall's thickness (see the module's rules)."""
    own = d.lines.get("outline", [])
    source = own or d.lines.get("wall", [])
    layer = "outline layer" if own else "wall layer"
    if not source:
        found = ", ".join(d.layers) or "none"
        raise PlanFormatError(
            "no wall layer: expected lines on A-WALL or A-WALL-EXTR, or a layer the sidecar maps to wall "
            f"or outline (layers in the file: {found})",
            path=str(p),
            where="layers",
        )
    strands = _strands(source + exit_lines)
    exit_at = [x.anchor for x in d.inserts if x.role in ("exit", "entrance")]
    if own:
        healed = heal(strands, tol, doors=exit_at + [i.anchor for i in d.inserts], gap_doors=False)
        if healed.bridges:
            filled = [
                b
                for b in healed.bridges
                if not any(LineString(b[:2]).distance(Point(a)) <= 0.6 for a in exit_at + [i.anchor for i in d.inserts])
            ]
            if filled:
                notes.append(
                    issue("F114", "outline", f"{len(filled)} gap(s) in the outline with no exit in them were closed")
                )
    else:
        healed = heal(strands, tol, doors=exit_at, gap_doors=False)
    if healed.snapped:
        notes.append(issue("F150", "outline", f"{healed.snapped} line end(s) within {tol:g} m joined"))
    lines = [s.line() for s in healed.strands] + [LineString(b[:2]) for b in healed.bridges]
    faces = list(shapely.get_parts(shapely.polygonize(shapely.get_parts(shapely.union_all(lines)))))
    if not faces:
        loose = loose_ends(healed.strands, tol)
        i, k = loose[0] if loose else (0, 0)
        s = healed.strands[i]
        x, y = s.points[k]
        who = next((ln for ln in source if ln.handle == s.handle), source[0])
        raise GeometryError(
            f"the outline does not close: the end ({x:.3f}, {y:.3f}) meets no other line within {tol:g} m "
            "(draw the outline as a closed polyline, or close the gap)",
            path=str(p),
            where=f"{layer} {who.layer}, entity #{who.handle}",
        )
    union = shapely.union_all(faces)
    parts = sorted(shapely.get_parts(union), key=lambda g: -g.area)
    if len(parts) > 1:
        notes.append(f"{len(parts) - 1} separate area(s) outside the largest outline ignored")
    outline = Polygon(parts[0].exterior)
    if not outline.exterior.is_ccw:
        outline = Polygon(list(outline.exterior.coords)[::-1])
    ext_t = car.exterior_thickness
    if ext_t is None and own:
        ext_t = _inner_face(outline, faces)
        if ext_t is not None:
            notes.append(f"exterior thickness {ext_t:.3f} m from the wall's inner face")
    return outline, 0.3 if ext_t is None else ext_t


def _inner_face(outline: Polygon, faces: list[Polygon]) -> float | None:
    """The exterior wall's thickness if a face is the outline shrunk by 0.05 to 1 m, else ``None``."""
    for f in sorted(faces, key=lambda g: -g.area):
        inner = Polygon(f.exterior)
        diff = outline.area - inner.area
        if inner.area < 0.5 * outline.area or diff <= 0:
            continue
        t = diff / outline.exterior.length
        if 0.05 <= t <= 1.0:
            t = round(t, 4)
            for _ in range(3):  # the band's area is perimeter * t less the corners; refine t
                shrunk = outline.buffer(-t, join_style="mitre")
                t += (shrunk.area - inner.area) / max(shrunk.exterior.length if shrunk.geom_type == "Polygon" else 1, 1)
            if inner.symmetric_difference(outline.buffer(-t, join_style="mitre")).area <= 0.1 * diff:
                return round(t, 4)
    return None


def _walls_and_doors(d: ent.Drawing, outline: Polygon, ext_t: float, tol: float, notes) -> tuple[list, list]:
    boundary = outline.exterior
    band = boundary.buffer(tol)
    raw: list[Strand] = []
    for s in _strands(d.lines.get("wall", [])):
        line = s.line()
        if line.intersection(band).length > 2 * tol + 1e-6:  # runs along the outline: the exterior wall
            for piece in shapely.get_parts(line.difference(band)):
                if piece.length > tol:
                    raw.append(Strand(points=[tuple(c) for c in piece.coords], handle=s.handle, width=s.width))
        else:
            raw.append(s)
    strands, paired = pair_walls(raw)
    if paired:
        notes.append(f"{paired} pair(s) of parallel lines read as walls of their spacing's thickness")
    anchors = boundary.buffer(ext_t)
    door_at = [i.anchor for i in d.inserts] + [_swing_at(s) for s in d.swings]
    healed = heal(strands, tol, anchors=anchors, doors=door_at, gap_doors=True)
    if healed.snapped:
        notes.append(issue("F150", "walls", f"{healed.snapped} wall end(s) within {tol:g} m joined"))
    if healed.gap_doors:
        notes.append(issue("F151", "doors", f"{len(healed.gap_doors)} gap(s) in walls read as doors"))
    for mid, w in healed.narrow:
        notes.append(f"a {w:.2f} m gap at ({mid[0]:.2f}, {mid[1]:.2f}) is narrower than a door; left open")
    walls = [
        Wall(path=tuple(s.points) + ((s.points[0],) if s.closed else ()), thickness=s.width or None)
        for s in healed.strands
    ]
    walls += [Wall(path=(a, b), thickness=w or None) for a, b, w in healed.bridges]
    doors: list[tuple[Any, ...]] = [(i.anchor, i.width, i.id, i.role, i) for i in d.inserts]
    doors += [(_swing_at(s), s.radius, None, "door", s) for s in d.swings]
    doors += [(at, w, None, "door", None) for at, w in healed.gap_doors]
    return walls, doors


def _swing_at(s: ent.Swing, guide=None) -> tuple[float, float]:
    """The opening's centre of a door swing: halfway from the hinge to the arc's end nearest a wall.

    The closed leaf lies along the wall, so that end of the arc touches it; with no walls at hand
    (while gaps are healed, where 0.6 m is close enough) the arc's start is taken.
    """
    (cx, cy), (a, b) = s.center, s.ends
    if guide is not None and guide.distance(Point(b)) < guide.distance(Point(a)):
        a = b
    return ((cx + a[0]) / 2, (cy + a[1]) / 2)


def _exits(p, d: ent.Drawing, outline: Polygon, doors, exit_lines, entrance, notes, ids="") -> tuple[list, list]:
    """Exits (exit-layer INSERTs and LINEs, doors on the outline) and the doors left, projected onto walls.

    ``ids`` (a storey's ``<id>-``) starts the made-up exit ids and means the plan is a
    building's storey: the building, not each storey, gets the widest exit as its entrance.
    """
    boundary = outline.exterior
    found: list[tuple[tuple[float, float], float, str | None, str]] = []
    inside: list[Door] = []
    for at, width, did, role, _src in doors:
        on_outline = boundary.distance(Point(at)) <= 0.5 * width + 0.05
        if role in ("exit", "entrance") or on_outline:
            found.append((_onto(boundary, at), width, did, role if role != "door" else "exit"))
        else:
            inside.append(Door(at=at, width=width, id=did))
    for ln in exit_lines:
        a, b = ln.points[0], ln.points[-1]
        mid = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
        role = "entrance" if d.lines.get("entrance") and ln in d.lines["entrance"] else "exit"
        found.append((_onto(boundary, mid), LineString(ln.points).length, None, role))
    taken = {f[2] for f in found if f[2]}
    n, exits = 0, []
    for at, width, did, role in found:
        if did is None:
            n += 1
            while f"{ids}exit-{n}" in taken:
                n += 1
            did = f"{ids}exit-{n}"
        exits.append(Exit(id=did, at=at, width=width, role=_ROLE[role]))
    if entrance is not None:
        exits = [Exit(id=e.id, at=e.at, width=e.width, role=MAIN_ENTRANCE if e.id == entrance else EXIT) for e in exits]
    elif exits and not ids and not any(e.is_entrance for e in exits):
        k = max(range(len(exits)), key=lambda i: exits[i].width)
        e = exits[k]
        exits[k] = Exit(id=e.id, at=e.at, width=e.width, role=MAIN_ENTRANCE)
        notes.append(issue("F152", "exits", f"no main entrance marked; the widest exit {e.id!r} is used"))
    return exits, inside


def _project_doors(doors: list, walls: list[Wall], boundary) -> list:
    """Each door's ``at`` moved onto the nearest wall centre line (where its opening is cut).

    A block's anchor lies on the wall face or a hinge-side edge rather than exactly on the centre
    line; a door more than its width away from every wall is left where it was drawn (the plan
    checks warn about it).
    """
    if not walls:
        return doors
    guide = shapely.union_all([w.guide() for w in walls])
    out = []
    for at, width, did, role, src in doors:
        if isinstance(src, ent.Swing):
            at = _swing_at(src, guide)
        p = Point(at)
        if role == "door" and guide.distance(p) <= max(width, 0.5) and guide.distance(p) < boundary.distance(p):
            q = shapely.ops.nearest_points(guide, p)[0]
            at = (q.x, q.y)
        out.append((at, width, did, role, src))
    return out


def _onto(ring, at) -> tuple[float, float]:
    q = ring.interpolate(ring.project(Point(at)))
    return (q.x, q.y)


def _hiding(d: ent.Drawing, ids: str = "") -> tuple[HidingPlace, ...]:
    out = []
    labels = d.texts.get("hiding", [])
    for k, s in enumerate(d.shapes.get("hiding", [])):
        area = Polygon(s.ring)
        hid, capacity, protected = f"{ids}hide-{k + 1}", None, False
        for t in labels:
            if area.contains(Point(t.at)) and t.text:
                words = t.text.split()
                hid = words[0]
                capacity = next((int(w) for w in words[1:] if w.isdigit()), None)
                protected = any(w.lower() == "protected" for w in words[1:])
                break
        out.append(HidingPlace(id=hid, area=area, capacity=capacity, protected=protected))
    return tuple(out)


def _obstacles(d: ent.Drawing) -> tuple[Obstacle, ...]:
    out = [Obstacle(area=Polygon(s.ring)) for s in d.shapes.get("obstacle", [])]
    out += [Obstacle(area=Polygon(s.ring), blocks_sight=False) for s in d.shapes.get("furniture", [])]
    return tuple(out)


def _spawn(d: ent.Drawing, notes) -> Spawn | None:
    shapes = d.shapes.get("spawn", [])
    if not shapes:
        return None
    if len(shapes) > 1:
        notes.append(
            issue("F117", "shooter_spawn", f"{len(shapes)} spawn areas; the first (#{shapes[0].handle}) is used")
        )
    x0, y0, x1, y1 = Polygon(shapes[0].ring).bounds
    return Spawn(center=((x0 + x1) / 2, (y0 + y1) / 2), size=(x1 - x0, y1 - y0))


LOADER = Loader(
    name="dxf",
    suffixes=(".dxf",),
    read=read_dxf,
    write=write_dxf,
    description="DXF drawing (one storey, or a building by layer prefixes or a file per storey); roles from layers",
    options=("entrance", "sidecar"),
)
