"""YAML floor plans, formats 1 and 2 (``docs/formats.md``, "YAML"): the format people write by hand.

Format 1 (``asi_layout: 1``) is one storey. Format 2 (``asi_layout: 2``) is a building: a list
of ``storeys``, each with what a format-1 plan holds plus an ``id`` and an ``elevation``, and the
``stairs`` joining them; the reader builds a :class:`~asi_design.plan.building.Building` and
returns :func:`~asi_design.plan.building.compose`'s one plan, so every stage after ``io`` reads a
building as it reads a storey. A format-2 file of one storey and no stairs gives that storey's
plan, the same plan format 1 gives for the same contents.

Reading is defensive because plan files come from anyone: the text goes through
:func:`~asi_design.io._yaml_safe.load_yaml_data` (plain YAML data only, bounded aliases and
size, files capped at :data:`MAX_BYTES`), then the data is checked against the models of
:mod:`._plan_model` with the rules every input file shares (:mod:`asi_design.io.schema`: types,
finiteness, ranges; an unknown key is an error with a "did you mean"). Every problem is a
:class:`~asi_design.core.errors.PlanFormatError` (syntax, types, ranges, keys) or
:class:`~asi_design.core.errors.GeometryError` (impossible geometry) naming the file and the key
path (``exits[3].at``), so the CLI can print one line. The reader ends with
:func:`asi_design.plan.checks.require_valid`, so a plan it returns is usable.

Lengths in the file are in ``units`` and become metres; the writer (:mod:`._yaml_write`) always
writes metres.
Design-element parameters are kept verbatim (only their plugin knows which ones are lengths),
so a plan with ``elements`` must be written in metres.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from shapely.geometry import MultiPolygon, Polygon

from asi_design.core.errors import GeometryError, PlanError, PlanFormatError
from asi_design.io._plan_model import (
    MAX_OCCUPANTS,
    UNITS,
    BuildingFile,
    DoorIn,
    ElevatorIn,
    ExitIn,
    HidingIn,
    ObstacleIn,
    PlanFile,
    SpawnIn,
    StairIn,
    StoreyIn,
    WallShapeIn,
    WallThicknessIn,
    corners,
    element_parts,
)
from asi_design.io._yaml_safe import MAX_BYTES, describe_kind, load_yaml_data
from asi_design.io._yaml_write import BUILDING_FORMAT, FORMAT_VERSION, write_yaml, write_yaml_file
from asi_design.io.registry import Loader
from asi_design.io.schema import require_version, validate
from asi_design.plan.building import RISER, TREAD, Building, Elevator, Stair, Storey, compose
from asi_design.plan.checks import composable_issues, require_valid
from asi_design.plan.floorplan import (
    EXIT,
    Door,
    ElementSpec,
    Exit,
    FloorPlan,
    HidingPlace,
    Obstacle,
    Spawn,
    Wall,
)
from asi_design.plan.spawn import with_default_spawn

__all__ = [
    "BUILDING_FORMAT",
    "FORMAT_VERSION",
    "LOADER",
    "MAX_BYTES",
    "MAX_OCCUPANTS",
    "UNITS",
    "describe_kind",
    "load_yaml_data",
    "parse_building",
    "parse_plan",
    "read_yaml",
    "write_yaml",
]


Pt = tuple[float, float]


# ---------------------------------------------------------------------- the plan
def parse_plan(data: Any, *, path: str | Path | None = None) -> FloorPlan:
    """Build a :class:`FloorPlan` from loaded YAML data (format 1 or 2), without the plan checks.

    The data is checked against :class:`~asi_design.io._plan_model.PlanFile` (types, ranges,
    unknown keys: :mod:`asi_design.io.schema`), then its lengths become metres. Format 2 is
    read by :func:`parse_building` (its storeys given the default spawn where the file names
    none) and composed into one plan; what compose refuses is located on the file, and on the
    stair to blame.

    Raises:
        PlanFormatError: structure, types, ranges, version, units or an unknown key.
        GeometryError: a ring has too few corners.
        GeometryError: (format 2) a storey without a floor, an id repeated in the building.
        PlanError: (format 2) a building :func:`~asi_design.plan.building.compose` refuses.
    """
    where_file = None if path is None else str(path)
    if data is None:
        raise PlanFormatError("empty file; expected a YAML mapping starting with 'asi_layout: 1'", path=where_file)
    if not isinstance(data, dict):
        raise PlanFormatError(
            f"expected a mapping at the top level (asi_layout, footprint, exits, ...), got {describe_kind(data)}",
            path=where_file,
        )
    if "asi_layout" not in data and "asi_batch" in data:
        raise PlanFormatError(
            f"missing required key (the format version; expected asi_layout: {FORMAT_VERSION}); "
            "this is a batch file (asi_batch), which asi-design batch runs",
            path=where_file,
            where="asi_layout",
        )
    v = data.get("asi_layout")
    if isinstance(v, int) and not isinstance(v, bool) and v >= BUILDING_FORMAT:
        require_version(data, "asi_layout", BUILDING_FORMAT, path=where_file)  # newer than 2: refused here
        building = parse_building(data, path=path)
        if len(building.storeys) > 1 or building.stairs or building.elevators:
            _require_composable(building, where_file)
        try:
            return compose(building)
        except PlanError as exc:
            raise exc.located(path=where_file, where=_stair_to_blame(building)) from exc
    require_version(data, "asi_layout", FORMAT_VERSION, path=where_file)
    f = validate(data, PlanFile, path=where_file)
    b = _Build(where_file, f.units or "m")
    name = f.name if f.name is not None else (Path(path).stem if path is not None else "plan")
    ext_t, int_t = _thickness(b, f.wall_thickness)
    count = 100 if f.occupants is None or f.occupants.count is None else f.occupants.count
    return FloorPlan(
        name=name,
        outline=b.polygon(f.footprint.outline, "footprint.outline", f.footprint.holes, "footprint.holes"),
        exterior_thickness=ext_t,
        interior_thickness=int_t,
        walls=tuple(_wall(b, w, f"walls[{i}]") for i, w in enumerate(f.walls or ())),
        doors=tuple(_door(b, d) for d in f.doors or ()),
        exits=tuple(_exit(b, e) for e in f.exits),
        hiding_places=tuple(_hiding(b, h, f"hiding_places[{i}]") for i, h in enumerate(f.hiding_places or ())),
        obstacles=tuple(_obstacle(b, o, f"obstacles[{i}]") for i, o in enumerate(f.obstacles or ())),
        shooter_spawn=None if f.shooter_spawn is None else _spawn(b, f.shooter_spawn),
        occupant_count=count,
        elements=tuple(
            ElementSpec(kind=kind, params=params)
            for kind, params in (element_parts(e, f"elements[{i}]") for i, e in enumerate(f.elements or ()))
        ),
        source=where_file,
    )


def parse_building(data: dict[str, Any], *, path: str | Path | None = None) -> Building:
    """The :class:`~asi_design.plan.building.Building` a format-2 file describes, lengths in metres.

    Each storey is read as a format-1 plan is (the same helpers, its key paths prefixed
    ``storeys[k].``); one without ``shooter_spawn`` in a building that names none gets the
    default square if it holds the main entrance, so the composed plan has a spawn on the
    storey the shooter enters by.

    Raises:
        PlanFormatError: structure, types, ranges, units, an unknown key, a repeated storey or
            stair id, a stair naming no storey of the file, no main entrance on any storey.
        GeometryError: a ring has too few corners, or a stair's footprint crosses itself.
    """
    where_file = None if path is None else str(path)
    if "storeys" not in data and any(k in data for k in ("footprint", "exits")):
        raise PlanFormatError(
            f"format {BUILDING_FORMAT} is a building: its storeys: list holds each storey's footprint, "
            "exits, ...; this file has them at the top level (write asi_layout: 1 for one storey)",
            path=where_file,
            where="asi_layout",
        )
    f = validate(data, BuildingFile, path=where_file)
    b = _Build(where_file, f.units or "m")
    name = f.name if f.name is not None else (Path(path).stem if path is not None else "building")
    alone = len(f.storeys) == 1 and not f.stairs  # the storey is the plan: it takes the building's name
    default_t = _thickness(b, f.wall_thickness)
    storeys = [_storey(b, s, f"storeys[{k}]", default_t, name, alone) for k, s in enumerate(f.storeys)]
    if all(s.plan.shooter_spawn is None for s in storeys):
        for k, s in enumerate(storeys):
            if s.plan.entrance is not None:
                storeys[k] = Storey(id=s.id, plan=with_default_spawn(s.plan), elevation=s.elevation, name=s.name)
                break
    stairs = tuple(_stair(b, st, f"stairs[{j}]") for j, st in enumerate(f.stairs or ()))
    lifts = tuple(_elevator(b, e, f"elevators[{j}]") for j, e in enumerate(f.elevators or ()))
    return Building(name=name, storeys=tuple(storeys), stairs=stairs, elevators=lifts, source=where_file)


def _storey(b: _Build, s: StoreyIn, where: str, default_t: tuple[float, float], building: str, alone: bool) -> Storey:
    count = 100 if s.occupants is None or s.occupants.count is None else s.occupants.count
    label = s.name or str(s.id)
    plan = FloorPlan(
        name=building if alone else f"{building}: {label}",
        outline=b.polygon(
            s.footprint.outline, f"{where}.footprint.outline", s.footprint.holes, f"{where}.footprint.holes"
        ),
        exterior_thickness=(t := _thickness(b, s.wall_thickness, default_t))[0],
        interior_thickness=t[1],
        walls=tuple(_wall(b, w, f"{where}.walls[{i}]") for i, w in enumerate(s.walls or ())),
        doors=tuple(_door(b, d) for d in s.doors or ()),
        exits=tuple(_exit(b, e) for e in s.exits or ()),
        hiding_places=tuple(_hiding(b, h, f"{where}.hiding_places[{i}]") for i, h in enumerate(s.hiding_places or ())),
        obstacles=tuple(_obstacle(b, o, f"{where}.obstacles[{i}]") for i, o in enumerate(s.obstacles or ())),
        shooter_spawn=None if s.shooter_spawn is None else _spawn(b, s.shooter_spawn),
        occupant_count=count,
        elements=tuple(
            ElementSpec(kind=kind, params=params)
            for kind, params in (element_parts(e, f"{where}.elements[{i}]") for i, e in enumerate(s.elements or ()))
        ),
        source=b.path,
    )
    return Storey(id=str(s.id), plan=plan, elevation=b.m(s.elevation), name=s.name)


def _footprint(b: _Build, ring, where: str) -> Polygon:
    """A stair's or elevator's footprint: a simple polygon with an area."""
    footprint = b.polygon(ring, f"{where}.footprint")
    if not footprint.is_valid or footprint.area <= 1e-9:
        raise GeometryError(
            "the footprint crosses itself or encloses no area; expected a simple polygon",
            path=b.path,
            where=f"{where}.footprint",
        )
    return footprint


def _stair(b: _Build, s: StairIn, where: str) -> Stair:
    footprint = _footprint(b, s.footprint, where)
    return Stair(
        id=str(s.id),
        storeys=tuple(str(x) for x in s.storeys),
        footprint=footprint,
        width=b.m(s.width),
        riser=RISER if s.riser is None else b.m(s.riser),
        tread=TREAD if s.tread is None else b.m(s.tread),
        slope=s.slope,
        landing=0.0 if s.landing is None else b.m(s.landing),
        open=bool(s.open),
    )


def _elevator(b: _Build, e: ElevatorIn, where: str) -> Elevator:
    return Elevator(id=str(e.id), storeys=tuple(str(x) for x in e.storeys), footprint=_footprint(b, e.footprint, where))


def _stair_to_blame(building: Building) -> str | None:
    """``stairs[j]`` (or ``elevators[j]``) when compose refuses the building for it, else ``None``.

    compose's messages name the stair but not its place in the file; composing the storeys
    alone, then with each stair alone, finds it without reading the message's words.
    """
    for j, el in enumerate(building.elevators):
        try:
            compose(dataclasses.replace(building, stairs=(), elevators=(el,)))
        except PlanError:
            return f"elevators[{j}]"
    try:
        compose(dataclasses.replace(building, stairs=(), elevators=()))
    except PlanError:
        return None  # the storeys themselves: two spawns, elements, a repeated id
    for j, st in enumerate(building.stairs):
        try:
            compose(dataclasses.replace(building, stairs=(st,)))
        except PlanError:
            return f"stairs[{j}]"
    return None


def _require_composable(building: Building, path: str | None) -> None:
    """The first error that leaves :func:`compose` nothing to lay out, at its key path in the file.

    compose intersects every stair with its storeys' floors (meaningless, or a GEOS error, on
    an outline that crosses itself) and refuses a repeated id without saying where it is; the
    plan checks' own wording is raised instead (:func:`~asi_design.plan.checks.composable_issues`).
    """
    errors = composable_issues(building)
    if errors:
        raise GeometryError(errors[0].message, path=path, where=errors[0].where or None)


class _Build:
    """Lengths from the file's units to metres, and rings with enough distinct corners."""

    def __init__(self, path: str | None, unit: str):
        self.path = path
        self.op, self.factor = UNITS[unit]

    def m(self, x: float) -> float:
        return x / self.factor if self.op == "/" else x * self.factor

    def pt(self, p: tuple[float, ...]) -> Pt:
        return (self.m(p[0]), self.m(p[1]))

    def points(self, ring: tuple[tuple[float, ...], ...], where: str, *, minimum: int, closed: bool) -> list[Pt]:
        return corners([self.pt(p) for p in ring], where, path=self.path, minimum=minimum, closed=closed)

    def polygon(
        self,
        ring: tuple[tuple[float, ...], ...],
        where: str,
        holes: tuple[tuple[tuple[float, ...], ...], ...] | None = None,
        holes_where: str = "",
    ) -> Polygon:
        shell = self.points(ring, where, minimum=3, closed=True)
        inner = [self.points(h, f"{holes_where}[{i}]", minimum=3, closed=True) for i, h in enumerate(holes or ())]
        return Polygon(shell, inner)


def _thickness(
    b: _Build, v: float | WallThicknessIn | None, default: tuple[float, float] = (0.3, 0.15)
) -> tuple[float, float]:
    """Exterior and interior thickness in metres; what ``v`` leaves out comes from ``default``.

    The default is ours, in metres whatever the file's units (0.3 and 0.15 m); a building
    file's top-level ``wall_thickness`` is its storeys' default.
    """
    ext, inner = default
    if v is None:
        return ext, inner
    if not isinstance(v, WallThicknessIn):
        return b.m(v), b.m(v)
    return (ext if v.exterior is None else b.m(v.exterior)), (inner if v.interior is None else b.m(v.interior))


def _wall(b: _Build, w: tuple[tuple[float, ...], ...] | WallShapeIn, where: str) -> Wall:
    if not isinstance(w, WallShapeIn):
        return Wall(path=tuple(b.points(w, where, minimum=2, closed=False)))
    if w.area is not None:
        return Wall(area=b.polygon(w.area, f"{where}.area", w.holes, f"{where}.holes"))
    assert w.path is not None  # WallShapeIn.check
    return Wall(
        path=tuple(b.points(w.path, f"{where}.path", minimum=2, closed=False)),
        thickness=None if w.thickness is None else b.m(w.thickness),
    )


def _door(b: _Build, d: DoorIn) -> Door:
    return Door(at=b.pt(d.at), width=b.m(d.width), id=None if d.id is None else str(d.id))


def _exit(b: _Build, e: ExitIn) -> Exit:
    return Exit(id=str(e.id), role=e.role or EXIT, at=b.pt(e.at), width=b.m(e.width), meta=e.meta or {})


def _hiding(b: _Build, h: HidingIn, where: str) -> HidingPlace:
    return HidingPlace(
        id=str(h.id), area=b.polygon(h.area, f"{where}.area"), capacity=h.capacity, protected=bool(h.protected)
    )


def _obstacle(b: _Build, o: ObstacleIn, where: str) -> Obstacle:
    if o.area is not None:
        area: Polygon | MultiPolygon = b.polygon(o.area, f"{where}.area")
    else:
        polys = [b.polygon(a, f"{where}.areas[{i}]") for i, a in enumerate(o.areas or ())]
        if not polys:
            raise GeometryError("expected at least one area", path=b.path, where=f"{where}.areas")
        area = MultiPolygon(polys) if len(polys) > 1 else polys[0]
    flags = {
        k: v
        for k, v in (
            ("blocks_sight", o.blocks_sight),
            ("blocks_shooter", o.blocks_shooter),
            ("blocks_occupants", o.blocks_occupants),
        )
        if v is not None
    }
    return Obstacle(area=area, kind=o.kind or "obstacle", active_after=o.active_after or 0.0, **flags)


def _spawn(b: _Build, s: SpawnIn) -> Spawn:
    size: Pt = (4.0, 4.0)  # metres: the study's 4 m x 4 m square
    if isinstance(s.size, tuple):
        size = (b.m(s.size[0]), b.m(s.size[1]))
    elif s.size is not None:
        size = (b.m(s.size), b.m(s.size))
    return Spawn(center=b.pt(s.center), size=size)


# ---------------------------------------------------------------------- files
def read_yaml(path: str | Path) -> FloorPlan:
    """Read and validate a YAML plan; the result has passed :func:`~asi_design.plan.checks.require_valid`.

    A plan without ``shooter_spawn`` gets the default square inside the main entrance
    (:func:`~asi_design.plan.spawn.with_default_spawn`), noted in its provenance.
    """
    p = Path(path)
    plan = parse_plan(load_yaml_data(p), path=str(p))
    if not plan.levels:  # a building's storeys got theirs before compose (parse_building)
        plan = with_default_spawn(plan)
    require_valid(plan, str(p))
    return plan


LOADER = Loader(
    name="yaml",
    suffixes=(".yaml", ".yml"),
    read=read_yaml,
    write=write_yaml_file,
    description="asi-design YAML floor plan, format 1 (one storey) or 2 (a building of storeys and stairs)",
    options=(),
)
