"""Doors of an IFC storey for the IFC reader: which become exits, which stay interior, the entrance.

A door is an exit when it sits in an exterior wall: ``Pset_DoorCommon.IsExternal``, an exterior
host wall (IfcRelFillsElement -> opening -> IfcRelVoidsElement), or simply lying on the outline;
an explicit ``IsExternal = FALSE`` keeps a door on the outline out of the exits (with a warning).

Ids are what an architect reads on the exit-usage chart, so they come from what the model calls
the door (:func:`door_name`): its Name, unless that is a type name (Revit's
``Family:Type:ElementId``); else its Tag (a door mark), unless that is a GUID or Revit's element
id; else the space it opens into (``LongName``, with the space's ``Name`` where two spaces share
a LongName: ``foyer-a101``); else Revit's ``family-elementid``; else ``door``. ASCII, lower case,
made unique in file order, so the same model always gives the same ids.
"""

from __future__ import annotations

from shapely.geometry import Point, Polygon

from asi_design.core.diagnostics import issue
from asi_design.core.errors import GeometryError, PlanError
from asi_design.core.registry import suggest
from asi_design.io import _ifc_geometry as geo
from asi_design.io import _ifc_model as mdl
from asi_design.io._ifc_sidecar import Sidecar
from asi_design.io._spaces import Space, opening_name, shared_labels, unique
from asi_design.plan.floorplan import MAIN_ENTRANCE, Door, Exit

__all__ = ["ENTRY_WORDS", "door_info", "door_name", "exits_and_doors", "pick_entrance", "sidecar_exit"]

ENTRY_WORDS = ("ENTRY", "ENTRANCE", "LOBBY", "FOYER", "VESTIBULE", "EINGANG", "FLUR", "DIELE")


def door_info(doors, shp, z, scale) -> list[dict]:
    """Facts about each door whose body crosses the cut: centre, width, plan rectangle, pset, hosts."""
    out = []
    for d in doors:
        s = shp.get(d.id())
        if s is None or not s.crosses(z):
            continue  # a door filed under this storey that stands on another floor
        centre, long_l, short_l, direction = geo.door_box(s, z)
        width = mdl.width_of(d, scale) or long_l
        ux, uy = direction
        hw, hd = width / 2, max(short_l, 0.05) / 2
        cx, cy = centre
        rect = Polygon(
            [
                (cx - ux * hw + uy * hd, cy - uy * hw - ux * hd),
                (cx + ux * hw + uy * hd, cy + uy * hw - ux * hd),
                (cx + ux * hw - uy * hd, cy + uy * hw + ux * hd),
                (cx - ux * hw - uy * hd, cy - uy * hw + ux * hd),
            ]
        )
        out.append(
            {
                "el": d,
                "centre": centre,
                "width": round(width, 4),
                "rect": rect,
                "flag": mdl.external_flag(d),
                "fire_exit": mdl.fire_exit_flag(d),
                "host": {h.id() for h in mdl.host_walls(d)},
            }
        )
    return out


def exits_and_doors(
    found, exterior, outline, t, notes, rooms=(), adjacency=None, used: set[str] | None = None
) -> tuple[list[Exit], list[Door]]:
    """Split doors into exits (in the exterior wall) and interior openings; gives each its id.

    Args:
        rooms: ``(IfcSpace, label, footprint)`` of the storey, to name doors after the space they
            open into; ``adjacency``: element id -> ids of the spaces it bounds.
        used: ids already given (and given here, added to it): a building's storeys share one
            set, since door and exit ids are unique in the whole building.
    """
    ring = outline.exterior
    exits, inner = [], []
    used = set() if used is None else used
    shared = shared_labels([Space(label=lbl, names=(), usage="", area=poly) for _, lbl, poly in rooms])
    for d in found:
        el, p = d["el"], Point(d["centre"])
        dist = ring.distance(p)
        on_outline = dist <= t + 0.15
        said = d["flag"] is True or bool(d["host"] & exterior)
        room = _door_room(d, rooms, adjacency or {}, t + 0.3 if on_outline else 0.3)
        ident = d["ident"] = unique(door_name(el, room, shared), used)
        if on_outline and d["flag"] is False:
            notes.append(
                issue(
                    "F130",
                    f"IfcDoor {el.GlobalId}",
                    "on the outline but Pset_DoorCommon.IsExternal is FALSE; "
                    f"not an exit (kept as an interior door {ident!r})",
                )
            )
            inner.append(Door(at=(round(p.x, 4), round(p.y, 4)), width=d["width"], id=ident))
            continue
        if on_outline or (said and dist <= max(1.0, 2 * t)):
            at = ring.interpolate(ring.project(p))
            why = "IsExternal" if d["flag"] else "exterior host wall" if d["host"] & exterior else "on the outline"
            meta = {"GlobalId": el.GlobalId, "name": el.Name or el.Tag or ""}
            if d.get("fire_exit") is not None:
                meta["fire_exit"] = d["fire_exit"]
            if room is not None:
                meta["space"] = room[1]
            exits.append(Exit(id=ident, at=(round(at.x, 4), round(at.y, 4)), width=d["width"], meta=meta))
            notes.append(
                f"exit {ident!r} from door {el.Name or el.GlobalId!r} ({why}, {d['width']:.2f} m"
                + (", FireExit" if d.get("fire_exit") else "")
                + ")"
            )
        else:
            if said:
                notes.append(
                    issue(
                        "F131",
                        f"IfcDoor {el.GlobalId}",
                        f"marked external but {dist:.2f} m inside the outline; kept as an interior door",
                    )
                )
            inner.append(Door(at=(round(p.x, 4), round(p.y, 4)), width=d["width"], id=ident))
    return exits, inner


def sidecar_exit(e, outline, car: Sidecar) -> Exit:
    """An exit the sidecar adds, snapped onto the outline (it must be within 1 m of it)."""
    ring = outline.exterior
    p = Point(e.at)
    if ring.distance(p) > 1.0:
        raise GeometryError(f"exit is {ring.distance(p):.2f} m from the outline", path=car.path, where=f"{e.where}.at")
    at = ring.interpolate(ring.project(p))
    return Exit(id=e.id, at=(round(at.x, 4), round(at.y, 4)), width=e.width, meta={"source": "sidecar"})


def pick_entrance(exits, inner, wanted, door_info, rooms, adjacency, plan_bits, notes):
    """Give one exit role main_entrance; returns the exits (entrance first) and interior doors."""
    t, outline, st, path = plan_bits
    if wanted:
        return _given_entrance(exits, inner, str(wanted).strip(), door_info, t, outline, notes, path)
    if not exits:
        raise GeometryError(f"no exterior doors on storey {st.label!r}: give --entrance or a sidecar", path=str(path))
    by_gid = {d["el"].GlobalId: d for d in door_info}
    room_of = {sp.id(): (lbl, sp.Name or "", poly) for sp, lbl, poly in rooms}

    def entry_room(e: Exit) -> str | None:
        d = by_gid.get(e.meta.get("GlobalId"))
        ids = adjacency.get(d["el"].id(), set()) if d is not None else set()
        near = [i for i, (_, _, poly) in room_of.items() if poly.distance(Point(e.at)) <= t + 0.3]
        for i in [i for i in ids if i in room_of] + near:
            lbl, name, _ = room_of[i]
            if any(w in f"{lbl} {name}".upper() for w in ENTRY_WORDS):
                return lbl
        return None

    # widest first, but a door marked FireExit only when nothing else is left
    order = sorted(range(len(exits)), key=lambda i: (bool(exits[i].meta.get("fire_exit")), -exits[i].width))
    for i in order:
        room = entry_room(exits[i])
        if room is not None:
            notes.append(f"entrance {exits[i].id!r}: opens into space {room!r}")
            return _with_role(exits, i), inner
    fire = " (every exterior door is a FireExit)" if exits[order[0]].meta.get("fire_exit") else ""
    notes.append(
        f"entrance {exits[order[0]].id!r}: widest exterior door"
        + ("" if fire else " not marked FireExit" if any(e.meta.get("fire_exit") for e in exits) else "")
        + fire
    )
    return _with_role(exits, order[0]), inner


def _given_entrance(exits, inner, wanted, door_info, t, outline, notes, path):
    """The door the user named (exit id, Name, Tag or GlobalId), promoted to an exit if need be."""
    key = wanted.casefold()

    def names(d) -> set[str]:
        el = d["el"]
        return {n.casefold() for n in (d["ident"], el.GlobalId, el.Name or "", el.Tag or "") if n}

    by_gid = {d["el"].GlobalId: d for d in door_info}
    for i, e in enumerate(exits):
        d = by_gid.get(e.meta.get("GlobalId"))
        if key in ({e.id.casefold()} | (names(d) if d is not None else set())):
            notes.append(f"entrance {e.id!r}: given")
            return _with_role(exits, i), inner
    for d in door_info:
        if d["ident"] in {x.id for x in inner} and key in names(d):
            ring = outline.exterior
            p = Point(d["centre"])
            if ring.distance(p) > max(1.0, 2 * t):
                raise GeometryError(
                    f"door {wanted!r} is {ring.distance(p):.2f} m inside the exterior wall; an entrance must be in it",
                    path=str(path),
                )
            at = ring.interpolate(ring.project(p))
            el = d["el"]
            e = Exit(
                id=d["ident"],
                at=(round(at.x, 4), round(at.y, 4)),
                width=d["width"],
                meta={"GlobalId": el.GlobalId, "name": el.Name or el.Tag or ""},
            )
            notes.append(f"entrance {e.id!r}: given (a door not marked external)")
            return _with_role([e] + exits, 0), [x for x in inner if x.id != d["ident"]]
    known = [e.id for e in exits] + [x.id for x in inner if x.id]
    raise PlanError(f"no door {wanted!r} on this storey for the entrance{suggest(wanted, known)}", path=str(path))


def _with_role(exits, i) -> list[Exit]:
    e = exits[i]
    main = Exit(id=e.id, at=e.at, width=e.width, role=MAIN_ENTRANCE, meta=dict(e.meta))
    return [main] + [x for j, x in enumerate(exits) if j != i]


def _door_room(d, rooms, adjacency, reach):
    """The ``(space, label, footprint)`` a door opens into: by space boundary, else the nearest within ``reach``."""
    by_id = {sp.id(): r for r in rooms for sp in (r[0],)}
    for i in sorted(adjacency.get(d["el"].id(), ())):
        if i in by_id:
            return by_id[i]
    p = Point(d["centre"])
    near = [(poly.distance(p), k) for k, (_, _, poly) in enumerate(rooms) if poly.distance(p) <= reach]
    return rooms[min(near)[1]] if near else None


def door_name(el, room=None, shared=frozenset()) -> str:
    """A door's id before it is made unique (:func:`~asi_design.io._spaces.opening_name`'s rules)."""
    ident = None
    if room is not None:
        sp, lbl, poly = room
        number = (sp.Name or "").strip() if sp.LongName else ""
        ident = Space(label=lbl, names=(), usage="", area=poly, number=number).ident(set(shared))
    return opening_name(el.Name, el.Tag, ident)
