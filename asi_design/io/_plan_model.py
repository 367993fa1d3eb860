"""What a YAML plan file may say, as models: docs/formats.md, "YAML, format 1" and "Buildings".

Format 1 (:class:`PlanFile`) is one storey; format 2 (:class:`BuildingFile`) is a building:
``storeys:``, each holding what a format-1 plan holds (:class:`StoreyIn`), and ``stairs:``
(:class:`StairIn`) joining them. A storey is checked with the same field types as a plan, so
the same mistake reads the same in both, with ``storeys[1].`` in front of its key path.

These models check the file's shape and types (:mod:`asi_design.io.schema` has the rules every
input file shares); :mod:`asi_design.io.yaml_plan` then turns a checked file into a
:class:`~asi_design.plan.floorplan.FloorPlan`, converting lengths from the file's ``units`` to
metres and checking the geometry. Lengths here are still in the file's units. The IFC sidecar
(:mod:`._ifc_sidecar`) uses the same points, widths and spawn square, so the same mistake reads
the same in both.

>>> from asi_design.io.schema import validate
>>> validate({"center": [3, 5], "size": 4}, SpawnIn)
SpawnIn(center=(3.0, 5.0), size=4.0)
"""

# No "from __future__ import annotations": msgspec reads the models' annotations at run time, and as
# objects they cost nothing to resolve (as strings, about 10 ms on the first file read).

from typing import Annotated, Any, Literal

from asi_design.core.errors import GeometryError
from asi_design.core.registry import suggest
from asi_design.io._yaml_safe import describe_kind
from asi_design.io.schema import (
    Flag,
    Id,
    Invalid,
    Model,
    PlainMap,
    Text,
    about,
    choice,
    finite,
    join,
    plain,
    two,
    within,
)

__all__ = [
    "MAX_OCCUPANTS",
    "UNITS",
    "BuildingFile",
    "ClearWidth",
    "DoorIn",
    "ElementIn",
    "ElevatorIn",
    "ExitAt",
    "ExitId",
    "ExitIn",
    "FootprintIn",
    "HidingIn",
    "ObstacleIn",
    "OccupantsIn",
    "PlanFile",
    "Point",
    "Ring",
    "SpawnIn",
    "StairIn",
    "StoreyIn",
    "WallIn",
    "WallShapeIn",
    "WallThicknessIn",
    "Width",
    "check_stair_storeys",
    "corners",
    "element_parts",
]

MAX_OCCUPANTS = 100_000
# How a length in each unit becomes metres; cm and mm divide, so that 15 cm is exactly 0.15 m.
UNITS: dict[str, tuple[str, float]] = {"m": ("*", 1.0), "cm": ("/", 100.0), "mm": ("/", 1000.0), "ft": ("*", 0.3048)}

Coordinate = Annotated[float, finite("a coordinate")]
Point = Annotated[tuple[Coordinate, ...], two("a point [x, y]")]
Ring = Annotated[tuple[Point, ...], about("a list of points [[x, y], ...]")]
Rings = Annotated[tuple[Ring, ...], about("a list of rings")]
Width = Annotated[float, finite("a positive width", gt=0)]
Thickness = Annotated[float, finite("a positive thickness", gt=0)]
Size = Annotated[float, finite("a positive length", gt=0)]
ExitId = Annotated[Id, about(hint="the id studies use to block it, e.g. exit-1")]
ExitAt = Annotated[Point, about(hint="the opening's centre [x, y] on the outline")]
ClearWidth = Annotated[Width, about(hint="clear width")]
Units = Annotated[Literal["m", "cm", "mm", "ft"], choice("units")]
ElementIn = Annotated[PlainMap, about("a design element {kind: ..., <parameters>}")]
"""A design element as plans and batch files list it; :func:`element_parts` checks it."""
Role = Annotated[Literal["main_entrance", "exit"], choice("exit role")]


class FootprintIn(Model, frozen=True, kw_only=True):
    WHAT = "a mapping with outline: [[x, y], ...]"
    outline: Annotated[Ring, about(hint="the outer face of the exterior wall, [[x, y], ...]")]
    holes: Rings | None = None


class WallThicknessIn(Model, frozen=True, kw_only=True):
    WHAT = "{exterior: t, interior: t}"
    exterior: Thickness | None = None
    interior: Thickness | None = None


class WallShapeIn(Model, frozen=True, kw_only=True):
    """A wall as a mapping: a centre line with an optional own thickness, or a polygon with holes."""

    WHAT = "a wall {path: [[x, y], ...], thickness: t} or {area: [[x, y], ...], holes: [...]}"
    path: Ring | None = None
    thickness: Thickness | None = None
    area: Ring | None = None
    holes: Rings | None = None

    def check(self) -> None:
        if self.area is None:
            if self.path is None:
                raise Invalid(
                    "path", "missing required key (the wall's centre line [[x, y], ...], or area: for a polygon)"
                )
            if self.holes is not None:
                raise Invalid("holes", "holes belong to a wall given as area: [[x, y], ...], not to a path")
        elif self.path is not None or self.thickness is not None:
            raise Invalid(
                "path" if self.path is not None else "thickness",
                "a wall is either path: (a centre line, with thickness) or area: (a polygon, with holes)",
            )


WallIn = Annotated[
    Ring | WallShapeIn, about("a polyline [[x, y], ...], {path: ..., thickness: ...} or {area: ..., holes: ...}")
]


class DoorIn(Model, frozen=True, kw_only=True):
    WHAT = "a door {at: [x, y], width: w}"
    at: Annotated[Point, about(hint="the door's centre [x, y] on an interior wall")]
    width: ClearWidth
    id: Id | None = None


class ExitIn(Model, frozen=True, kw_only=True):
    WHAT = "an exit {id: ..., at: [x, y], width: w}"
    id: ExitId
    at: ExitAt
    width: ClearWidth
    role: Role | None = None
    meta: PlainMap | None = None

    def check(self) -> None:
        plain(self.meta, "meta")


class HidingIn(Model, frozen=True, kw_only=True):
    WHAT = "a hiding place {id: ..., area: [[x, y], ...], capacity: n}"
    id: Annotated[Id, about(hint="a unique id")]
    area: Annotated[Ring, about(hint="the sheltered area [[x, y], ...]")]
    capacity: Annotated[int, within("a whole number of people >= 0 (or null for unlimited)", ge=0)] | None = None
    protected: Flag | None = None


class ObstacleIn(Model, frozen=True, kw_only=True):
    WHAT = "an obstacle {area: [[x, y], ...], blocks_sight: ...}"
    area: Ring | None = None
    areas: Rings | None = None
    blocks_sight: Flag | None = None
    blocks_shooter: Flag | None = None
    blocks_occupants: Flag | None = None
    kind: Text | None = None
    active_after: Annotated[float, finite("a time in seconds >= 0", ge=0)] | None = None

    def check(self) -> None:
        if self.area is None and self.areas is None:
            raise Invalid("area", "missing required key (the blocked area [[x, y], ...])")
        if self.area is not None and self.areas is not None:
            raise Invalid("areas", "an obstacle has area: (one polygon) or areas: (several), not both")


class SpawnIn(Model, frozen=True, kw_only=True):
    """The shooter's spawn square; a plan's is in its units, a sidecar's in metres."""

    WHAT = "a mapping {center: [x, y], size: [w, h]}"
    center: Annotated[Point, about(hint="the spawn square's centre [x, y]")]
    size: Annotated[
        Size | Annotated[tuple[Size, ...], two("[width, height]")] | None, about("a positive size or [width, height]")
    ] = None


class OccupantsIn(Model, frozen=True, kw_only=True):
    WHAT = "a mapping {count: n}"
    count: (
        Annotated[int, within(f"a whole number of people between 0 and {MAX_OCCUPANTS:,}", ge=0, le=MAX_OCCUPANTS)]
        | None
    ) = None


# What a format-1 plan and a format-2 storey both hold: one declaration, so both read alike.
Footprint = Annotated[FootprintIn, about(hint="a mapping with outline: [[x, y], ...]")]
Exits = Annotated[tuple[ExitIn, ...], about("a list of exits", hint="a list of exits, one with role: main_entrance")]
WallThickness = Annotated[Thickness | WallThicknessIn | None, about("a positive thickness or {exterior, interior}")]
Walls = Annotated[tuple[WallIn, ...] | None, about("a list of walls")]
Doors = Annotated[tuple[DoorIn, ...] | None, about("a list of doors")]
Hiding = Annotated[tuple[HidingIn, ...] | None, about("a list of hiding places")]
Obstacles = Annotated[tuple[ObstacleIn, ...] | None, about("a list of obstacles")]
Elements = Annotated[tuple[ElementIn, ...] | None, about("a list of design elements [{kind: ..., <parameters>}, ...]")]


class PlanFile(Model, frozen=True, kw_only=True):
    """A whole plan file; ``asi_layout`` has been checked first (:func:`~asi_design.io.schema.require_version`)."""

    WHAT = "a mapping at the top level (asi_layout, footprint, exits, ...)"
    asi_layout: int
    footprint: Footprint
    exits: Exits
    name: Text | None = None
    units: Units | None = None
    wall_thickness: WallThickness = None
    walls: Walls = None
    doors: Doors = None
    hiding_places: Hiding = None
    obstacles: Obstacles = None
    shooter_spawn: SpawnIn | None = None
    occupants: OccupantsIn | None = None
    elements: Elements = None

    def check(self) -> None:
        if not any(e.role == "main_entrance" for e in self.exits):
            raise Invalid("exits", "no exit has role: main_entrance; expected exactly one main entrance")
        _check_elements(self.elements, self.units, "")


def _check_elements(elements: tuple[dict[str, Any], ...] | None, units: str | None, where: str) -> None:
    for i, e in enumerate(elements or ()):
        element_parts(e, join(where, f"elements[{i}]"))
    if elements and units not in (None, "m"):
        raise Invalid(
            join(where, "elements"),
            f"design element parameters are read as metres, but this plan is in "
            f"{units}; convert the plan to units: m to use elements",
        )


# ---------------------------------------------------------------------- format 2: a building
StoreyId = Annotated[Id, about(hint="the storey's id, e.g. ground or 1")]
Length = Annotated[float, finite("a length >= 0", ge=0)]


class StoreyIn(Model, frozen=True, kw_only=True):
    """One storey of a building file: a format-1 plan's contents, with an id and an elevation.

    ``exits`` may be left out: an upper storey is left by its stairs. The building as a whole
    needs one main entrance (:class:`BuildingFile`), not every storey.
    """

    WHAT = "a storey {id: ..., elevation: h, footprint: {outline: ...}, ...}"
    id: StoreyId
    elevation: Annotated[
        Annotated[float, finite("an elevation (a number)")],
        about(hint="the floor's height above the building's datum, e.g. 0 or 3.5"),
    ]
    footprint: Footprint
    name: Text | None = None
    exits: Annotated[tuple[ExitIn, ...] | None, about("a list of exits")] = None
    wall_thickness: WallThickness = None
    walls: Walls = None
    doors: Doors = None
    hiding_places: Hiding = None
    obstacles: Obstacles = None
    shooter_spawn: SpawnIn | None = None
    occupants: OccupantsIn | None = None
    elements: Elements = None


def check_stair_storeys(storeys: tuple) -> None:
    """A stair joins two or more different storeys (a YAML building's, a DXF sidecar's)."""
    if len(storeys) < 2:
        raise Invalid("storeys", f"joins {len(storeys)} storey; a stair joins two or more")
    for k, s in enumerate(storeys):
        if s in storeys[:k]:
            raise Invalid(f"storeys[{k}]", f"storey {s!r} is listed twice; a stair joins different storeys")


class StairIn(Model, frozen=True, kw_only=True):
    """A stair (or, with ``slope``, a ramp) joining two or more storeys; lengths in the file's units."""

    WHAT = "a stair {id: ..., storeys: [a, b], footprint: [[x, y], ...], width: w}"
    id: Annotated[Id, about(hint="a unique id, e.g. stair-west")]
    storeys: Annotated[tuple[StoreyId, ...], about("a list of storey ids [a, b, ...]", hint="the storeys it joins")]
    footprint: Annotated[Ring, about(hint="where it stands on every storey it joins, [[x, y], ...]")]
    width: ClearWidth
    riser: Annotated[float, finite("a positive step height", gt=0)] | None = None
    tread: Annotated[float, finite("a positive step depth", gt=0)] | None = None
    slope: Annotated[float, finite("a ramp's rise over run, above 0 and at most 1", gt=0, le=1)] | None = None
    landing: Length | None = None
    open: Flag | None = None

    def check(self) -> None:
        check_stair_storeys(self.storeys)
        if self.slope is not None and (self.riser is not None or self.tread is not None):
            raise Invalid(
                "riser" if self.riser is not None else "tread",
                "a ramp (slope:) has no steps; give slope for a ramp, or riser and tread for a stair",
            )


class ElevatorIn(Model, frozen=True, kw_only=True):
    """A lift shaft through the storeys it serves: geometry only, nobody evacuates by it."""

    WHAT = "an elevator {id: ..., storeys: [a, b], footprint: [[x, y], ...]}"
    id: Annotated[Id, about(hint="a unique id, e.g. lift-1")]
    storeys: Annotated[
        tuple[StoreyId, ...], about("a list of storey ids [a, b, ...]", hint="the storeys it serves", min_length=1)
    ]
    footprint: Annotated[Ring, about(hint="the shaft's outline on every storey it serves, [[x, y], ...]")]

    def check(self) -> None:
        for k, s in enumerate(self.storeys):
            if s in self.storeys[:k]:
                raise Invalid(f"storeys[{k}]", f"storey {s!r} is listed twice")


class BuildingFile(Model, frozen=True, kw_only=True):
    """A whole building file (``asi_layout: 2``); the version has been checked first.

    The rules between storeys and stairs that only the file's key paths can point at are
    checked here (repeated ids, a stair naming no storey of the file, one main entrance);
    what needs geometry (a stair's footprint on each storey's floor) is
    :func:`~asi_design.plan.building.compose`'s.
    """

    WHAT = "a mapping at the top level (asi_layout, name, storeys, stairs, ...)"
    asi_layout: int
    storeys: Annotated[
        tuple[StoreyIn, ...], about("a list of storeys (one or more)", hint="a list of storeys", min_length=1)
    ]
    name: Text | None = None
    units: Units | None = None
    wall_thickness: WallThickness = None
    stairs: Annotated[tuple[StairIn, ...] | None, about("a list of stairs")] = None
    elevators: Annotated[tuple[ElevatorIn, ...] | None, about("a list of elevators")] = None

    def check(self) -> None:
        ids: dict[str, int] = {}
        for i, s in enumerate(self.storeys):
            if str(s.id) in ids:
                raise Invalid(
                    f"storeys[{i}].id",
                    f"storey id {s.id!r} is also storeys[{ids[str(s.id)]}]'s; storey ids are unique in a building",
                )
            ids[str(s.id)] = i
        _each_on_storeys(self.stairs or (), "stairs", "stair", ids)
        _each_on_storeys(self.elevators or (), "elevators", "elevator", ids)
        if not any(e.role == "main_entrance" for s in self.storeys for e in s.exits or ()):
            raise Invalid(
                "storeys",
                "no exit on any storey has role: main_entrance; expected exactly one main entrance in the building",
            )
        for i, s in enumerate(self.storeys):
            _check_elements(s.elements, self.units, f"storeys[{i}]")


def _each_on_storeys(items, key: str, what: str, ids: dict[str, int]) -> None:
    """Stairs or elevators: ids unique among them, and every storey they name one of ``ids``."""
    seen: dict[str, int] = {}
    for j, item in enumerate(items):
        if str(item.id) in seen:
            raise Invalid(
                f"{key}[{j}].id",
                f"{what} id {item.id!r} is also {key}[{seen[str(item.id)]}]'s; {what} ids are unique in a building",
            )
        seen[str(item.id)] = j
        for k, sid in enumerate(item.storeys):
            if str(sid) not in ids:
                raise Invalid(f"{key}[{j}].storeys[{k}]", f"no storey {sid!r}{suggest(str(sid), list(ids))}")


def element_parts(d: dict[str, Any], where: str) -> tuple[str, dict[str, Any]]:
    """A design element's ``kind`` and its parameters (kept verbatim: only its plugin knows them).

    Plans and batch files both list elements as ``{kind: wing_wall, <parameters>}``.

    Raises:
        Invalid: no ``kind``, a ``kind`` that is not a string, or parameters that are not plain data.
    """
    kind = d.get("kind")
    if kind is None:
        raise Invalid(join(where, "kind"), "missing required key (the element type, e.g. wing_wall)")
    if not isinstance(kind, str) or not kind.strip():
        found = "an empty string" if isinstance(kind, str) else describe_kind(kind)
        raise Invalid(join(where, "kind"), f"expected a string, got {found}")
    return kind.strip(), plain({k: v for k, v in d.items() if k != "kind"}, where)


def corners(
    points: list[tuple[float, float]], where: str, *, path: str | None, minimum: int = 3, closed: bool = True
) -> list[tuple[float, float]]:
    """A ring's (or polyline's) points, the repeated closing corner dropped; too few distinct is a GeometryError.

    >>> corners([(0, 0), (1, 0), (1, 1), (0, 0)], "area", path=None)
    [(0, 0), (1, 0), (1, 1)]
    """
    if closed and len(points) > 1 and points[0] == points[-1]:
        points = points[:-1]
    distinct = len(set(points))
    if distinct < minimum:
        noun = "corners" if closed else "points"
        raise GeometryError(f"needs at least {minimum} distinct {noun}, got {distinct}", path=path, where=where)
    return points
