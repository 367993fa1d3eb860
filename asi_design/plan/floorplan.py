"""``FloorPlan``: the single intermediate form every stage after ``io`` reads.

Geometry is shapely, in metres, z-up, on one storey. The outline is the *outer face* of the
exterior wall; the exterior wall is a band of ``exterior_thickness`` inside it, with every exit
cut through it. Interior walls are either centre-line polylines with a thickness (what people
author) or polygons (what a section of a mesh gives); both have the same ``geometry``.
Doors and exits are openings: a point on a wall and a clear width.

A plan is immutable. Derived geometry (wall bands, walkable floor) is computed once on first use.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from types import MappingProxyType
from typing import Any

import numpy as np
import shapely
from shapely.geometry import LinearRing, LineString, MultiPolygon, Point, Polygon
from shapely.geometry.base import BaseGeometry

from asi_design.core.diagnostics import Issue
from asi_design.core.registry import suggest
from asi_design.plan._guide import GuideSegments
from asi_design.plan.geometry import opening_rectangle

__all__ = [
    "EXIT",
    "MAIN_ENTRANCE",
    "Door",
    "ElementSpec",
    "Exit",
    "Flight",
    "FloorPlan",
    "HidingPlace",
    "Level",
    "Obstacle",
    "Spawn",
    "Wall",
    "jsonable",
]

EXIT = "exit"
MAIN_ENTRANCE = "main_entrance"
_ROLES = (EXIT, MAIN_ENTRANCE)

Point2 = tuple[float, float]


def _pt(p: Iterable[float]) -> Point2:
    x, y = p
    return (float(x), float(y))


@dataclass(frozen=True, kw_only=True)
class Wall:
    """An interior wall: a centre-line ``path`` with ``thickness``, or a polygon ``area``.

    ``thickness=None`` means the plan's default interior thickness.
    """

    path: tuple[Point2, ...] | None = None
    thickness: float | None = None
    area: Polygon | None = None

    def __post_init__(self) -> None:
        if (self.path is None) == (self.area is None):
            raise ValueError("a wall has exactly one of path or area")
        if self.path is not None:
            object.__setattr__(self, "path", tuple(_pt(p) for p in self.path))

    def geometry(self, default_thickness: float) -> Polygon | MultiPolygon:
        if self.area is not None:
            return self.area
        t = self.thickness if self.thickness is not None else default_thickness
        # Flat caps keep a wall ending exactly where it was drawn; mitred joins keep corners square.
        return LineString(self.path).buffer(t / 2.0, cap_style="flat", join_style="mitre")

    def guide(self) -> LineString | LinearRing:
        """The centre line, or the outline of an ``area`` wall: what a door's ``at`` snaps to."""
        if self.path is not None:
            return LineString(self.path)
        assert self.area is not None  # __post_init__: exactly one of path and area
        return self.area.exterior


@dataclass(frozen=True, kw_only=True)
class Door:
    """An opening of clear ``width`` metres cut into the interior wall nearest ``at``."""

    at: Point2
    width: float
    id: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "at", _pt(self.at))


@dataclass(frozen=True, kw_only=True)
class Exit:
    """An opening in the exterior wall. ``role`` is ``exit`` or ``main_entrance``.

    Ids are what studies block ("exit-5"); ``meta`` keeps source-specific facts (an IFC GlobalId).
    """

    id: str
    at: Point2
    width: float
    role: str = EXIT
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "at", _pt(self.at))
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))
        if self.role not in _ROLES:
            raise ValueError(f"exit role must be one of {_ROLES}, got {self.role!r}")

    @property
    def is_entrance(self) -> bool:
        return self.role == MAIN_ENTRANCE


@dataclass(frozen=True, kw_only=True)
class HidingPlace:
    """An area occupants run to and shelter in; ``capacity=None`` means unlimited."""

    id: str
    area: Polygon
    capacity: int | None = None
    protected: bool = False  # sheltered occupants cannot be harmed (a room that locks)


@dataclass(frozen=True, kw_only=True)
class Obstacle:
    """Anything that blocks: furniture, columns, and the geometry design elements produce.

    The three flags are the only physics the rasteriser knows. A glass partition blocks
    movement but not sight; a locked door blocks the shooter, not occupants.
    """

    area: Polygon | MultiPolygon
    blocks_shooter: bool = True
    blocks_occupants: bool = True
    blocks_sight: bool = True
    kind: str = "obstacle"
    active_after: float = 0.0  # seconds in when it starts blocking what its flags say (a door that locks)


@dataclass(frozen=True, kw_only=True)
class Spawn:
    """The square (or rectangle) the shooter starts in, uniformly at random."""

    center: Point2
    size: Point2 = (4.0, 4.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _pt(self.center))
        object.__setattr__(self, "size", _pt(self.size))

    @property
    def polygon(self) -> Polygon:
        (cx, cy), (w, h) = self.center, self.size
        return shapely.box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)


@dataclass(frozen=True, kw_only=True)
class ElementSpec:
    """A design element as data: a plugin ``kind`` and its parameters, resolved later."""

    kind: str
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", MappingProxyType(dict(self.params)))

    def __hash__(self) -> int:
        return hash((self.kind, json.dumps(jsonable(dict(self.params)), sort_keys=True)))


@dataclass(frozen=True, kw_only=True)
class Level:
    """Where a storey lies on the composed sheet.

    Attributes:
        id, name, elevation: the storey's.
        offset: ``(dx, dy)`` added to the storey's building coordinates to place it on the sheet.
        bounds: its outline's ``(minx, miny, maxx, maxy)`` on the sheet.
        occupant_count: the occupants its plan asks for.
    """

    id: str
    name: str
    elevation: float
    offset: Point2
    bounds: tuple[float, float, float, float]
    occupant_count: int = 0


@dataclass(frozen=True, kw_only=True)
class Flight:
    """One flight of a stair on the composed sheet: the corridor and the rows its ends link to.

    Attributes:
        stair: the stair's id; ``id`` is ``<stair>:<lower>-<upper>``.
        lower, upper: the storey ids at its two ends.
        kind: ``stair`` or ``ramp``.
        width: clear width (m); ``length``: walking length along the slope (m).
        rise: metres between the two storeys' floors.
        corridor: the flight's floor on the sheet (``length`` x ``width``), inside its walls.
        lower_end, upper_end: the segments across the corridor's two ends (sheet coordinates).
        lower_mouth, upper_mouth: the segments in the stair's footprint on the lower and upper
            storey (sheet coordinates) whose cells link to the ends, cell for cell.
    """

    id: str
    stair: str
    lower: str
    upper: str
    kind: str
    width: float
    length: float
    rise: float
    corridor: Polygon
    lower_end: tuple[Point2, Point2]
    upper_end: tuple[Point2, Point2]
    lower_mouth: tuple[Point2, Point2]
    upper_mouth: tuple[Point2, Point2]


@dataclass(frozen=True, kw_only=True)
class FloorPlan:
    """One storey of a building, or a whole building composed onto one sheet, ready to rasterise.

    A plan read from a multi-storey file is composed by :func:`asi_design.plan.building.compose`:
    ``building`` holds what was read, ``levels`` where each storey lies on the sheet and
    ``flights`` the stairs drawn on it; a one-storey plan leaves the three empty.

    Attributes:
        outline: outer face of the exterior wall; interior rings are courtyards.
        provenance: how the file was read, in order: plain strings are notes on how it was
            interpreted ("/World/Wall_3 tagged interior_wall by prim name"), :class:`Issue`
            entries are the loader's findings (an untagged prim ignored, a default filled in),
            which :func:`~asi_design.plan.checks.check_plan` lists; ``str()`` of either is a
            line of text.
        building: the :class:`~asi_design.plan.building.Building` a composed plan was made
            from (what its file holds and what it is written back as); ``None`` for one storey.
        levels: where each storey lies on the composed sheet (:class:`Level`); empty for one storey.
        flights: each stair flight drawn on the sheet (:class:`Flight`); empty for one storey.
    """

    name: str
    outline: Polygon
    exterior_thickness: float = 0.3
    interior_thickness: float = 0.15
    walls: tuple[Wall, ...] = ()
    doors: tuple[Door, ...] = ()
    exits: tuple[Exit, ...] = ()
    hiding_places: tuple[HidingPlace, ...] = ()
    obstacles: tuple[Obstacle, ...] = ()
    shooter_spawn: Spawn | None = None
    occupant_count: int = 100
    elements: tuple[ElementSpec, ...] = ()
    source: str | None = field(default=None, compare=False)
    provenance: tuple[str | Issue, ...] = field(default=(), compare=False)
    building: Any = field(default=None, compare=False, repr=False)
    levels: tuple[Level, ...] = ()
    flights: tuple[Flight, ...] = ()

    def __post_init__(self) -> None:
        for name in (
            "walls",
            "doors",
            "exits",
            "hiding_places",
            "obstacles",
            "elements",
            "provenance",
            "levels",
            "flights",
        ):
            object.__setattr__(self, name, tuple(getattr(self, name)))

    # ------------------------------------------------------------------ lookups
    @property
    def entrance(self) -> Exit | None:
        return next((e for e in self.exits if e.is_entrance), None)

    def exit(self, exit_id: str) -> Exit:
        for e in self.exits:
            if e.id == exit_id:
                return e
        raise KeyError(f"no exit {exit_id!r} in {self.name!r}{suggest(exit_id, [e.id for e in self.exits])}")

    @property
    def exit_ids(self) -> tuple[str, ...]:
        """Ids of the exits a study may block (the main entrance excluded)."""
        return tuple(e.id for e in self.exits if not e.is_entrance)

    def replace(self, **changes: Any) -> FloorPlan:
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------------------------ derived geometry
    @property
    def storeys(self) -> int:
        """How many storeys the plan holds (1 unless it was composed from a building)."""
        return max(1, len(self.levels))

    @cached_property
    def area(self) -> float:
        """Gross floor area in m2 (outline minus courtyards; every storey's, for a building)."""
        if self.building is not None and self.levels:
            return float(sum(s.plan.outline.area for s in self.building.storeys))
        return float(self.outline.area)

    @cached_property
    def inner_floor(self) -> Polygon | MultiPolygon:
        """The region inside the exterior wall band."""
        return self.outline.buffer(-self.exterior_thickness, join_style="mitre")

    @cached_property
    def exterior_wall_solid(self) -> Polygon | MultiPolygon:
        """The exterior wall band before exits are cut."""
        return self.outline.difference(self.inner_floor)

    def exit_opening(self, e: Exit) -> Polygon:
        return opening_rectangle(self.outline.boundary, e.at, e.width, 2.0 * self.exterior_thickness + 0.1)

    @cached_property
    def exterior_walls(self) -> Polygon | MultiPolygon:
        """The exterior wall band with every exit cut through it."""
        cuts = [self.exit_opening(e) for e in self.exits]
        return self.exterior_wall_solid.difference(shapely.union_all(cuts)) if cuts else self.exterior_wall_solid

    @cached_property
    def wall_guides(self) -> tuple[LineString | LinearRing, ...]:
        """``w.guide()`` of every wall, in order: the centre lines built in one vectorised call."""
        out = np.empty(len(self.walls), dtype=object)
        lined = [i for i, w in enumerate(self.walls) if w.path is not None]
        if lined:
            paths = [q for w in self.walls if (q := w.path) is not None]
            out[lined] = shapely.linestrings(
                np.concatenate([np.asarray(q, dtype=float) for q in paths]),
                indices=np.repeat(np.arange(len(paths)), [len(q) for q in paths]),
            )
        for i, w in enumerate(self.walls):
            if w.path is None:
                out[i] = w.guide()
        return tuple(out)

    @cached_property
    def wall_geometries(self) -> tuple[Polygon | MultiPolygon, ...]:
        """``w.geometry(interior_thickness)`` of every wall, in order, buffered in one call.

        One vectorised ``shapely.buffer`` (the same GEOS buffer, with the same parameters, as
        :meth:`Wall.geometry`) rather than one Python call per wall: plans read from CAD files
        hold tens of thousands of short walls.
        """
        out = np.asarray(self.wall_guides, dtype=object)
        lined = np.array([w.path is not None for w in self.walls], dtype=bool)
        if lined.any():
            half = [(w.thickness if w.thickness is not None else self.interior_thickness) / 2.0 for w in self.walls]
            out[lined] = shapely.buffer(
                out[lined], np.asarray(half, dtype=float)[lined], cap_style="flat", join_style="mitre"
            )
        for i, w in enumerate(self.walls):
            if w.path is None:
                out[i] = w.area
        return tuple(out)

    @cached_property
    def interior_wall_solid(self) -> Polygon | MultiPolygon:
        """Union of interior walls before doors are cut, clipped to the inner floor.

        Walls lying wholly on a larger wall (a CAD export that draws a wall twice, or breaks it into
        strokes over its own outline) are left out first: they add nothing to the union, and GEOS
        noding every one of them into the result made 20,000 such walls cost 0.9 s here and their
        thousands of extra vertices slowed every later cut.
        """
        parts = np.asarray(self.wall_geometries, dtype=object)
        if not len(parts):
            return Polygon()
        return shapely.union_all(_uncovered(parts)).intersection(self.outline)

    @cached_property
    def _door_guide(self) -> BaseGeometry | None:
        """All interior wall centre lines (or outlines) in one geometry; doors align to it."""
        lines = [w.guide() for w in self.walls]
        return shapely.union_all(lines) if lines else None

    @cached_property
    def _guide_segments(self) -> GuideSegments | None:
        """Every wall guide's segments, split out once for all doors (:mod:`asi_design.plan._guide`).

        The walls' own centre lines, not their union (:attr:`_door_guide`): the nearest segment
        is the same (a union only nodes the lines where they cross), and uniting 20,000 short
        walls took 2 s. Ties (a door centred on a corner) go to the wall drawn first.
        """
        return GuideSegments.of(self.wall_guides) if self.walls else None

    @cached_property
    def _door_depth(self) -> float:
        """How deep a door's cut is: through the thickest interior wall, with a margin."""
        return 2.0 * max([self.interior_thickness] + [w.thickness or 0 for w in self.walls]) + 0.1

    def door_opening(self, d: Door) -> Polygon:
        segments = self._guide_segments
        if segments is not None:  # the wall segment nearest the door, found in numpy
            guide: BaseGeometry = segments.nearest(d.at)
        else:
            guide = self._door_guide if self._door_guide is not None else Point(d.at)
        depth = self._door_depth
        return opening_rectangle(guide, d.at, d.width, depth)

    @cached_property
    def door_openings(self) -> tuple[Polygon, ...]:
        """``door_opening(d)`` for every door, in order (computed once)."""
        return tuple(self.door_opening(d) for d in self.doors)

    @cached_property
    def interior_walls(self) -> Polygon | MultiPolygon:
        """Interior walls with every door cut through them."""
        solid = self.interior_wall_solid
        cuts = list(self.door_openings)
        return solid.difference(shapely.union_all(cuts)) if cuts and not solid.is_empty else solid

    @cached_property
    def walkable(self) -> Polygon | MultiPolygon:
        """Floor occupants can stand on: inside the exterior band, off walls and blocking obstacles."""
        blocked = [self.interior_walls] + [o.area for o in self.obstacles if o.blocks_occupants]
        return self.inner_floor.difference(shapely.union_all(blocked))

    # ------------------------------------------------------------------ identity
    def to_dict(self) -> dict[str, Any]:
        """The plan as plain data with the keys of YAML format 1 (metres); format 2 for a building."""
        if self.building is not None and self.levels:
            return self.building.to_dict()
        d: dict[str, Any] = {
            "asi_layout": 1,
            "name": self.name,
            "units": "m",
            "footprint": {
                "outline": _ring(self.outline.exterior),
                "holes": [_ring(r) for r in self.outline.interiors],
            },
            "wall_thickness": {"exterior": self.exterior_thickness, "interior": self.interior_thickness},
            "walls": [_wall_dict(w) for w in self.walls],
            "doors": [_strip({"at": list(dr.at), "width": dr.width, "id": dr.id}) for dr in self.doors],
            "exits": [
                _strip(
                    {
                        "id": e.id,
                        "role": e.role if e.is_entrance else None,
                        "at": list(e.at),
                        "width": e.width,
                        "meta": dict(e.meta) or None,
                    }
                )
                for e in self.exits
            ],
            "hiding_places": [
                _strip(
                    {
                        "id": h.id,
                        "area": _ring(h.area.exterior),
                        "capacity": h.capacity,
                        "protected": True if h.protected else None,
                    }
                )
                for h in self.hiding_places
            ],
            "obstacles": [_obstacle_dict(o) for o in self.obstacles],
            "occupants": {"count": self.occupant_count},
            "elements": [{"kind": el.kind, **jsonable(dict(el.params))} for el in self.elements],
        }
        if self.shooter_spawn is not None:
            d["shooter_spawn"] = {"center": list(self.shooter_spawn.center), "size": list(self.shooter_spawn.size)}
        return d

    def fingerprint(self) -> str:
        """A stable hash of everything that changes the simulation (not the name or source).

        Computed once per plan (a plan is immutable): the world cache, the raster and the
        summary all ask, and hashing 20,000 walls takes 0.4 s.
        """
        return self._fingerprint

    @cached_property
    def _fingerprint(self) -> str:
        d = self.to_dict()
        d.pop("name", None)
        blob = json.dumps(_rounded(d), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _ring(ring) -> list[list[float]]:
    coords = list(ring.coords)
    if len(coords) > 1 and coords[0] == coords[-1]:
        coords = coords[:-1]
    return [[float(x), float(y)] for x, y, *_ in coords]


def _wall_dict(w: Wall) -> dict[str, Any]:
    if w.path is not None:
        return _strip({"path": [list(p) for p in w.path], "thickness": w.thickness})
    area = w.area
    assert area is not None  # Wall.__post_init__: exactly one of path and area
    return {
        "area": _ring(area.exterior),
        **({"holes": [_ring(r) for r in area.interiors]} if area.interiors else {}),
    }


def _obstacle_dict(o: Obstacle) -> dict[str, Any]:
    polys = list(o.area.geoms) if isinstance(o.area, MultiPolygon) else [o.area]
    d: dict[str, Any] = (
        {"area": _ring(polys[0].exterior)} if len(polys) == 1 else {"areas": [_ring(p.exterior) for p in polys]}
    )
    d.update(
        {"blocks_sight": o.blocks_sight, "blocks_shooter": o.blocks_shooter, "blocks_occupants": o.blocks_occupants}
    )
    if o.kind != "obstacle":
        d["kind"] = o.kind
    if o.active_after:
        d["active_after"] = float(o.active_after)
    return d


def _strip(d: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in d.items() if v is not None}


def jsonable(v: Any) -> Any:
    """``v`` with mappings and sequences made plain and geometry as WKT, for hashing element parameters."""
    if isinstance(v, Mapping):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if isinstance(v, BaseGeometry):
        return v.wkt
    return v


def _rounded(v: Any) -> Any:
    if isinstance(v, float):
        return round(v, 6)
    if isinstance(v, dict):
        return {k: _rounded(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_rounded(x) for x in v]
    return v


def _uncovered(parts: np.ndarray) -> np.ndarray:
    """``parts`` without those a strictly larger part covers (the union of what is left is the same).

    Only pairs whose boxes meet, and only against a larger area, are tested: equal parts cover
    each other, and dropping both would lose them.
    """
    if len(parts) < 2:
        return parts
    i, j = shapely.STRtree(parts).query(parts)
    area = shapely.area(parts)
    larger = area[j] > area[i]
    i, j = i[larger], j[larger]
    drop = np.zeros(len(parts), dtype=bool)
    drop[i[shapely.covers(parts[j], parts[i])]] = True
    return parts[~drop]
