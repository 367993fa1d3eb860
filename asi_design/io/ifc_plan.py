"""Reading an IFC building model as a :class:`FloorPlan` (read-only format): the whole building,
or one storey.

The rules (``docs/ifc.md``), in the order they are applied:

* **Storey**: ``storey=`` by Name (case-insensitive) or GlobalId reads that storey alone. By
  default every storey with walls is read by the rules below, each at its own cut, and the
  storeys the model's stairs join to the ground floor (the storey with walls whose elevation is
  closest to 0 m, preferring >= 0; no Elevation counts as 0) are composed into one plan
  (:func:`asi_design.plan.building.compose`; stairs by :mod:`._ifc_stairs`). A storey that cannot
  be read or that no stair reaches is left out with a note, since nobody on it could leave; with
  the ground floor alone left, the plan is the one ``storey=`` gives it. Exits are the ground
  floor's (a door to the outside upstairs is a balcony) and the sidecar's, which may name a
  storey; the entrance and spawn are on the ground floor, door and hiding ids unique in the
  building, a sidecar's occupants shared among the storeys by floor area.
* **Cut**: every wall, door and space is triangulated in world coordinates (metres, whatever the
  file's length unit) and cut horizontally at storey elevation + 1.2 m; a space that is a swept
  solid is read from its profile instead (:mod:`._ifc_spaces`: every use of a room takes that one
  footprint, checked against the floor area the model records).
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

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon

from asi_design.core.errors import AsiDesignError, GeometryError, PlanError, PlanFormatError
from asi_design.core.registry import suggest
from asi_design.io import _ifc_geometry as geo
from asi_design.io import _ifc_lifts as ifc_lifts
from asi_design.io import _ifc_model as mdl
from asi_design.io import _ifc_spaces as ifc_spaces
from asi_design.io import _ifc_stairs as ifc_stairs
from asi_design.io._ifc_openings import ENTRY_WORDS, door_info, exits_and_doors, pick_entrance, sidecar_exit
from asi_design.io._ifc_sidecar import Sidecar, read_sidecar
from asi_design.io._spaces import Space, hiding_places, unique
from asi_design.io.registry import Loader
from asi_design.plan.building import Building, Stair, Storey, compose
from asi_design.plan.checks import composable_issues, require_valid
from asi_design.plan.floorplan import Door, Exit, FloorPlan, HidingPlace, Obstacle, Spawn, Wall
from asi_design.plan.spawn import with_default_spawn

__all__ = ["CUT_HEIGHT", "ENTRY_WORDS", "IBC_M2_PER_OCCUPANT", "LOADER", "read_ifc"]

CUT_HEIGHT = 1.2  # metres above the storey floor, as for USD (``docs/formats.md``)
IBC_M2_PER_OCCUPANT = 13.94  # IBC table 1004.5, business use: 150 ft2 gross per occupant
MAX_DEFAULT_OCCUPANTS = 100
_WALLS = ("IfcWall", "IfcCurtainWall")


def read_ifc(path, *, storey=None, entrance=None, hiding_spaces=None, hiding_usage=None, sidecar=None) -> FloorPlan:
    """Read ``path``: the whole building, or one storey with ``storey=``; failures are one-line
    :class:`PlanError` naming the file.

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


@dataclass(frozen=True)
class _Asked:
    """What the caller (options, sidecar) asked for beyond the model itself."""

    entrance: str | None
    names: tuple[str, ...]
    usages: tuple[str, ...]
    car: Sidecar | None


@dataclass(frozen=True)
class _Elements:
    """A storey's walls (with their parts: curtain wall plates, layers), doors and spaces."""

    walls: list
    parts: dict[int, list]
    doors: list
    spaces: list

    @property
    def all(self) -> list:
        return self.walls + self.doors + self.spaces + [p for ps in self.parts.values() for p in ps]


@dataclass
class _Cut:
    """One storey cut at its floor + 1.2 m: the geometry and the doors, before hiding and people."""

    st: mdl.Storey
    z: float
    notes: list
    outline: Polygon
    thickness: float
    walls: list[Wall]
    rooms: list[ifc_spaces.Room]
    adjacency: dict
    doors_found: list[dict]
    exits: list[Exit]
    doors: list[Door]
    obstacles: tuple[Obstacle, ...] = ()  # lift shafts, where the storey is read alone


def _has_walls(s: mdl.Storey) -> bool:
    return bool(mdl.storey_elements(s, _WALLS))


def _read(path: Path, *, storey, entrance, hiding_spaces, hiding_usage, sidecar) -> FloorPlan:
    car = read_sidecar(sidecar) if sidecar else None
    model = mdl.open_model(path)
    scale = mdl.unit_scale(model)
    all_storeys = mdl.storeys(model)
    wanted = storey or (car.storey if car is not None else None)
    st = mdl.select_storey(all_storeys, wanted, _has_walls, path)
    asked = _Asked(
        entrance=entrance or (car and car.entrance) or None,
        names=(hiding_spaces,) if isinstance(hiding_spaces, str) else tuple(hiding_spaces or ()),
        usages=(hiding_usage,) if isinstance(hiding_usage, str) else tuple(hiding_usage or ()),
        car=car,
    )
    if wanted is None:
        walled = [s for s in all_storeys if _has_walls(s)]
        if len(walled) > 1:
            return _read_building(model, path, st, walled, all_storeys, scale, asked)
    els = _elements(st, all_storeys, path)
    lifts = ifc_lifts.lift_elements(model)
    shp = geo.shapes(model, els.all + lifts)
    cut = _cut(model, path, st, els, shp, _head(st, all_storeys, scale), scale, set())
    return _finish_storey(_alone(cut, path, shp, lifts), path, asked, [])


def _head(st: mdl.Storey, all_storeys: list[mdl.Storey], scale: float) -> list:
    notes: list = [f"storey {st.describe()} of {len(all_storeys)}: {', '.join(s.label for s in all_storeys)}"]
    if scale != 1.0:
        notes.append(f"length unit {scale:g} m (geometry converted to metres)")
    return notes


def _elements(st: mdl.Storey, all_storeys: list[mdl.Storey], path: Path) -> _Elements:
    walls = mdl.storey_elements(st, _WALLS)
    if not walls:
        walled = [s.label for s in all_storeys if mdl.storey_elements(s, _WALLS)]
        raise GeometryError(
            f"storey {st.label!r} has no walls; storeys with walls: {', '.join(walled) or 'none'}", path=str(path)
        )
    return _Elements(
        walls=walls,
        parts={w.id(): list(mdl.ifc_element.get_parts(w)) for w in walls},
        doors=mdl.storey_elements(st, "IfcDoor"),
        spaces=mdl.storey_elements(st, "IfcSpace"),
    )


def _cut(model, path: Path, st: mdl.Storey, els: _Elements, shp, notes: list, scale: float, used: set[str]) -> _Cut:
    """Cut ``st`` at its elevation + 1.2 m: outline, walls, rooms, and its doors split into exits and doors."""
    walls, parts, doors, spaces = els.walls, els.parts, els.doors, els.spaces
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

    found = ifc_spaces.footprints(model, spaces, z, shp, scale)
    rooms = ifc_spaces.rooms(found)
    notes += [ifc_spaces.note(f) for f in found if f.polygon is not None]
    notes += ifc_spaces.area_findings(found)
    adjacency = mdl.boundary_spaces(model)
    exits, inner_doors = exits_and_doors(doors_found, exterior, outline, t, notes, rooms, adjacency, used)
    return _Cut(st, z, notes, outline, t, wall_objs, rooms, adjacency, doors_found, exits, inner_doors)


def _bare_plan(cut: _Cut, path: Path, exits, doors) -> FloorPlan:
    st = cut.st
    return FloorPlan(
        name=f"{path.stem}: {st.name}" if st.name else path.stem,
        outline=cut.outline,
        exterior_thickness=cut.thickness,
        interior_thickness=_interior_thickness(cut.walls),
        walls=tuple(cut.walls),
        doors=tuple(doors),
        exits=tuple(exits),
        obstacles=tuple(cut.obstacles),
        source=str(path),
    )


def _alone(cut: _Cut, path: Path, shp, lifts) -> _Cut:
    """``cut`` with the shafts of the elevators on it: a storey read alone has no building to hold them."""
    if not lifts:
        return cut
    floor = ifc_stairs.StoreyFloor(
        id=cut.st.label, storey=cut.st, elevation=cut.z - CUT_HEIGHT, walkable=_bare_plan(cut, path, (), ()).walkable
    )
    return dataclasses.replace(cut, obstacles=tuple(ifc_lifts.shafts_on(lifts, shp, floor, cut.notes)))


def _finish_storey(cut: _Cut, path: Path, asked: _Asked, extra: list) -> FloorPlan:
    """The one-storey plan of ``cut``: exits, entrance, hiding places, spawn, occupants; checked."""
    car, notes = asked.car, cut.notes
    exits = list(cut.exits)
    if car is not None:
        for e in car.exits:
            if e.storey is None or _is_storey(cut.st, e.storey):
                exits.append(sidecar_exit(e, cut.outline, car))
            else:
                notes.append(f"sidecar exit {e.id!r} is on storey {e.storey!r}, not this one; left out")
    exits, inner_doors = pick_entrance(
        exits,
        list(cut.doors),
        asked.entrance,
        cut.doors_found,
        cut.rooms,
        cut.adjacency,
        (cut.thickness, cut.outline, cut.st, path),
        notes,
    )
    plan = _bare_plan(cut, path, exits, inner_doors)
    hiding = hiding_places(
        plan, _rooms_as_spaces(cut.rooms), names=asked.names, usages=asked.usages, sidecar=car, path=path
    )
    spawn = None if car is None or car.spawn is None else Spawn(center=car.spawn[0], size=car.spawn[1])
    occupants = car.occupants if car is not None and car.occupants else _ibc_occupants(plan.area)
    notes.append(_occupant_note(occupants, plan.area, car is not None and bool(car.occupants)))
    plan = with_default_spawn(
        plan.replace(
            hiding_places=tuple(hiding), shooter_spawn=spawn, occupant_count=occupants, provenance=tuple(notes)
        )
    )
    if extra:
        plan = plan.replace(provenance=plan.provenance + tuple(extra))
    require_valid(plan, str(path))
    return plan


def _occupant_note(occupants: int, area: float, from_car: bool, share: str = "") -> str:
    if from_car:
        return f"{occupants} occupants (sidecar{share})"
    return f"{occupants} occupants (IBC: {area:.0f} m2 / {IBC_M2_PER_OCCUPANT} m2, max 100)"


def _is_storey(st: mdl.Storey, key: str) -> bool:
    key = str(key).strip()
    return st.global_id == key or (bool(st.name) and st.name.casefold() == key.casefold())


LOADER = Loader(
    name="ifc",
    suffixes=(".ifc",),
    read=read_ifc,
    write=None,
    description="IFC building model (every storey with walls, joined by its stairs, or one with --storey; read-only)",
    options=("storey", "entrance", "hiding_spaces", "hiding_usage", "sidecar"),
)


# ---------------------------------------------------------------------- buildings
def _read_building(model, path: Path, ground, walled, all_storeys, scale: float, asked: _Asked) -> FloorPlan:
    """Every storey with walls, joined by the model's stairs, composed into one plan.

    Storeys are read ground floor first (so its ids are the ones ``storey=`` gives it), then
    lowest first, sharing one set of door ids. A storey that cannot be read (its walls close no
    ring at the cut: an attic of gable walls) or that no stair joins to the ground floor (a
    foundation level, a roof) is left out with a note: nobody could leave it, and the building
    checks refuse a storey without a way out. With only the ground floor left, the plan is the one
    ``storey=`` gives for it.
    """
    stairs = ifc_stairs.stair_elements(model)
    stair_parts = {p.id(): p for s in stairs for p in ifc_stairs.walked_parts(s)}
    els = {s.global_id: _elements(s, all_storeys, path) for s in walled}
    lifts = ifc_lifts.lift_elements(model)
    shp = geo.shapes(model, [e for x in els.values() for e in x.all] + list(stair_parts.values()) + lifts)
    used: set[str] = set()
    cuts: dict[str, _Cut] = {}
    out: list = []  # the building's own notes
    for s in [ground] + [s for s in walled if s is not ground]:
        try:
            cuts[s.global_id] = _cut(model, path, s, els[s.global_id], shp, _head(s, all_storeys, scale), scale, used)
        except GeometryError as exc:
            if s is ground:
                raise
            out.append(f"storey {s.label!r} left out: {exc.message}")
    ids = _storey_ids([s for s in walled if s.global_id in cuts])
    floors = [
        ifc_stairs.StoreyFloor(
            id=ids[s.global_id],
            storey=s,
            elevation=round(cuts[s.global_id].z - CUT_HEIGHT, 4),
            walkable=_bare_plan(cuts[s.global_id], path, (), cuts[s.global_id].doors).walkable,
        )
        for s in walled
        if s.global_id in cuts
    ]
    found = ifc_stairs.read_stairs(stairs, shp, floors, scale, out)
    kept = _joined_to(ids[ground.global_id], found)
    for f in floors:
        if f.id not in kept:
            out.append(
                f"storey {f.storey.label!r} left out: no stair read joins it to the ground floor "
                f"{ground.label!r} (read it alone with --storey)"
            )
    floors = [f for f in floors if f.id in kept]
    found = [st for st in found if set(st.storeys) <= kept]
    if len(floors) == 1:  # the ground floor alone: the plan storey= gives
        return _finish_storey(_alone(cuts[ground.global_id], path, shp, lifts), path, asked, out)
    elevators = ifc_lifts.read_elevators(lifts, shp, floors, out)
    return _compose(path, ground, floors, found, cuts, asked, out, elevators)


def _storey_ids(storeys: list[mdl.Storey]) -> dict[str, str]:
    """GlobalId -> the storey's id in the building: its Name (its GlobalId when it has none), unique."""
    used: set[str] = set()
    return {s.global_id: unique(s.name or s.global_id, used) for s in storeys}


def _joined_to(start: str, stairs: list[Stair]) -> set[str]:
    """The storey ids the stairs join to ``start``, ``start`` included."""
    reached, grew = {start}, True
    while grew:
        grew = False
        for st in stairs:
            if reached & set(st.storeys) and not set(st.storeys) <= reached:
                reached |= set(st.storeys)
                grew = True
    return reached


def _compose(path: Path, ground, floors, stairs, cuts, asked: _Asked, out: list, elevators=()) -> FloorPlan:
    """The storeys' plans, the entrance and spawn on the ground floor, composed and checked."""
    car = asked.car
    by_id = {f.id: cuts[f.storey.global_id] for f in floors}
    ground_id = next(f.id for f in floors if f.storey is ground)
    exits: dict[str, list[Exit]] = {}
    for fid, cut in by_id.items():
        if fid == ground_id:
            exits[fid] = list(cut.exits)
            continue
        exits[fid] = []
        for e in cut.exits:
            cut.notes.append(
                f"door {e.id!r} to the outside on storey {cut.st.label!r} is not an exit (a balcony; "
                "a sidecar exit with storey: makes it one)"
            )
    if car is not None:
        for i, e in enumerate(car.exits):
            fid = ground_id if e.storey is None else _sidecar_storey(e.storey, floors, car, f"exits[{i}].storey")
            exits[fid].append(sidecar_exit(e, by_id[fid].outline, car))
    g = by_id[ground_id]
    exits[ground_id], ground_doors = pick_entrance(
        exits[ground_id],
        list(g.doors),
        asked.entrance,
        g.doors_found,
        g.rooms,
        g.adjacency,
        (g.thickness, g.outline, g.st, path),
        g.notes,
    )
    doors = {fid: (ground_doors if fid == ground_id else list(cut.doors)) for fid, cut in by_id.items()}
    plans = {fid: _bare_plan(cut, path, exits[fid], doors[fid]) for fid, cut in by_id.items()}
    hiding = _building_hiding(plans, by_id, floors, ground_id, asked, path)
    occupants = _building_occupants(plans, floors, car)
    storeys = []
    for f in floors:
        fid, cut = f.id, by_id[f.id]
        n, note = occupants[fid]
        cut.notes.append(note)
        spawn = None
        if fid == ground_id and car is not None and car.spawn is not None:
            spawn = Spawn(center=car.spawn[0], size=car.spawn[1])
        plan = plans[fid].replace(
            hiding_places=tuple(hiding[fid]), shooter_spawn=spawn, occupant_count=n, provenance=tuple(cut.notes)
        )
        if fid == ground_id:
            plan = with_default_spawn(plan)
        storeys.append(Storey(id=fid, plan=plan, elevation=f.elevation, name=f.storey.name or None))
    building = Building(
        name=path.stem, storeys=tuple(storeys), stairs=tuple(stairs), elevators=tuple(elevators), source=str(path)
    )
    errors = composable_issues(building)
    if errors:
        raise GeometryError(errors[0].message, path=str(path))
    try:
        plan = compose(building)
    except PlanError as exc:
        raise exc.located(path=str(path)) from exc
    listing = ", ".join(f"{f.id} ({f.elevation:g} m)" for f in floors)
    head = (
        f"building: {len(floors)} storeys ({listing}), {len(stairs)} stair{'s' if len(stairs) != 1 else ''}"
        + (f", {len(elevators)} elevator{'s' if len(elevators) != 1 else ''}" if elevators else "")
        + "; "
        f"exits on {', '.join(repr(s.id) for s in storeys if s.plan.exits)}"
    )
    plan = plan.replace(provenance=plan.provenance + (head, *out))
    require_valid(plan, str(path))
    return plan


def _sidecar_storey(key: str, floors, car: Sidecar, where: str) -> str:
    """The id of the storey read that a sidecar entry names (Name or GlobalId), or a located error."""
    for f in floors:
        if _is_storey(f.storey, key):
            return f.id
    names = [f.storey.name for f in floors if f.storey.name]
    raise PlanError(
        f"no storey {key!r} in the building read{suggest(key, names)}; storeys: {', '.join(f.id for f in floors)}",
        path=car.path,
        where=where,
    )


def _building_hiding(plans, by_id, floors, ground_id, asked: _Asked, path: Path) -> dict[str, list[HidingPlace]]:
    """Each storey's hiding places: a name or usage on every storey that has such a room (an error
    if none has), a sidecar area on the ground floor or the storey it names; ids unique in the building."""
    spaces = {fid: _rooms_as_spaces(cut.rooms) for fid, cut in by_id.items()}
    every = [s for ss in spaces.values() for s in ss]
    listing = ", ".join(s.label for s in every) or "none"

    def named(fid: str, name: str) -> bool:
        key = str(name).strip().casefold()
        return any(key in {n.casefold() for n in s.names} for s in spaces[fid])

    def used_as(fid: str, word: str) -> bool:
        key = str(word).strip().casefold()
        return any(key and (key in s.usage.casefold() or key in s.label.casefold()) for s in spaces[fid])

    def nowhere(what: str, where: str | None) -> PlanError:
        msg = f"{what} on any storey; spaces: {listing}"
        car = asked.car
        return PlanError(msg, path=car.path, where=where) if where and car else PlanError(msg, path=str(path))

    known = [n for s in every for n in s.names]
    for name in asked.names:
        if not any(named(fid, name) for fid in by_id):
            raise nowhere(f"no IfcSpace {name!r}{suggest(str(name), known)}", None)
    for word in asked.usages:
        if not any(used_as(fid, word) for fid in by_id):
            raise nowhere(f"no IfcSpace used as {word!r} (in its LongName, Name, ObjectType or category)", None)
    car_items: dict[str, list] = {fid: [] for fid in by_id}
    car = asked.car
    for i, item in enumerate(car.hiding_places if car is not None else ()):
        assert car is not None
        only = None if item.storey is None else _sidecar_storey(item.storey, floors, car, f"hiding_places[{i}].storey")
        if item.area is not None:
            car_items[only or ground_id].append(item)
            continue
        fits = [
            fid
            for fid in by_id
            if (only is None or fid == only)
            and (named(fid, item.space) if item.space is not None else used_as(fid, item.usage or ""))
        ]
        if not fits:
            what = f"no IfcSpace {item.space!r}" if item.space is not None else f"no IfcSpace used as {item.usage!r}"
            raise nowhere(what, f"{item.where}.{'space' if item.space is not None else 'usage'}")
        for fid in fits:
            car_items[fid].append(item)
    out: dict[str, list[HidingPlace]] = {}
    used: set[str] = set()
    for fid in by_id:
        sub = None if car is None else dataclasses.replace(car, hiding_places=tuple(car_items[fid]))
        found = hiding_places(
            plans[fid],
            spaces[fid],
            names=[n for n in asked.names if named(fid, n)],
            usages=[w for w in asked.usages if used_as(fid, w)],
            sidecar=sub,
            path=path,
        )
        out[fid] = [
            HidingPlace(id=unique(h.id, used), area=h.area, capacity=h.capacity, protected=h.protected) for h in found
        ]
    return out


def _building_occupants(plans, floors, car: Sidecar | None) -> dict[str, tuple[int, str]]:
    """Occupants of each storey and the note saying why: the IBC load of its floor, or the
    sidecar's count for the building shared by floor area (largest remainders)."""
    if car is None or not car.occupants:
        return {
            f.id: (n := _ibc_occupants(plans[f.id].area), _occupant_note(n, plans[f.id].area, False)) for f in floors
        }
    areas = [plans[f.id].area for f in floors]
    raw = [car.occupants * a / sum(areas) for a in areas]
    counts = [math.floor(r) for r in raw]
    for k in sorted(range(len(raw)), key=lambda k: counts[k] - raw[k])[: car.occupants - sum(counts)]:
        counts[k] += 1
    share = f", {car.occupants} in the building shared by floor area"
    return {f.id: (n, _occupant_note(n, plans[f.id].area, True, share)) for f, n in zip(floors, counts)}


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
def _rooms_as_spaces(rooms: list[ifc_spaces.Room]) -> list[Space]:
    """The storey's IfcSpaces as :class:`Space`: usage from LongName, Name, ObjectType and the
    category of ``Pset_SpaceCommon`` (``Category``, or ``Reference``) or ``OccupancyType``."""
    out = []
    for room in rooms:
        sp, lbl, poly = room.entity, room.label, room.footprint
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
