"""``Building``: storeys joined by stairs, and the one plan the simulator reads from them.

A building is what an architect's model holds: storeys, each a :class:`FloorPlan` in the
building's own x-y coordinates at its elevation, and stairs (or ramps) that join them. The
stages after ``io`` read one :class:`FloorPlan`, so :func:`compose` lays a building's storeys
side by side on one sheet (each moved along x by its :class:`Level` ``offset``, apart by
:data:`SHEET_GAP`) and draws every stair flight as a corridor of its own below them
(:class:`Flight`): as long as the flight's walking length along the slope, as wide as the
stair's clear width, closed by exterior wall. The flight's two ends are joined to the two storeys
by *links*: rows of cells, one per cell of the stair's width, that the rasteriser pairs with
rows of cells in the stair's footprint on each storey (``Flight.lower_mouth`` and
``upper_mouth``). Walking through a link costs nothing and moves a person to the paired cell, so
navigation, queues and capacity work across storeys exactly as across a floor; sight and harm
stay on one storey because every storey and flight is walled off from the others on the sheet.

Elevators (:class:`Elevator`) are geometry only: each storey a lift serves gets its shaft as
a solid obstacle, and no link, since nobody evacuates by lift.

A one-storey plan is not a building: it keeps ``levels`` and ``flights`` empty, and nothing in
the world, the simulator or any file changes for it.

>>> from shapely.geometry import box
>>> from asi_design.plan.floorplan import Exit, FloorPlan
>>> ground = FloorPlan(name="g", outline=box(0, 0, 20, 10), exits=(Exit(id="door", at=(0, 5), width=2.0),))
>>> upper = FloorPlan(name="1", outline=box(0, 0, 20, 10), occupant_count=20)
>>> stair = Stair(id="s1", storeys=("g", "1"), footprint=box(15, 2, 19, 8), width=1.2)
>>> b = Building(name="two", storeys=(Storey(id="g", plan=ground), Storey(id="1", plan=upper, elevation=3.5)),
...              stairs=(stair,))
>>> plan = compose(b)
>>> [lv.id for lv in plan.levels], len(plan.flights), round(plan.flights[0].length, 2)
(['g', '1'], 1, 6.51)
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import shapely
from shapely import affinity
from shapely.geometry import MultiPolygon, Polygon, box

from asi_design.core.errors import PlanError
from asi_design.plan.floorplan import Door, Exit, Flight, FloorPlan, HidingPlace, Level, Obstacle, Spawn, Wall

__all__ = [
    "ELEVATOR",
    "RISER",
    "SHEET_GAP",
    "TREAD",
    "Building",
    "Elevator",
    "Flight",
    "Level",
    "Stair",
    "Storey",
    "compose",
    "link_points",
    "storey_sheets",
]

ELEVATOR = "elevator"
"""``Obstacle.kind`` of a lift shaft on a storey (:class:`Elevator`)."""

RISER = 0.178
"""m: the default stair riser, 7 in (SFPE Handbook, the 7/11 stair of its egress tables)."""
TREAD = 0.279
"""m: the default stair tread, 11 in (the same stair)."""
SHEET_GAP = 4.0
"""m between storeys (and flights) on the composed sheet: far more than any sight or harm reach
could cross through the walls around them, and nothing a person can walk."""

Point2 = tuple[float, float]


@dataclass(frozen=True, kw_only=True)
class Storey:
    """One storey of a building.

    Attributes:
        id: the storey's id (``ground``, ``1``), unique in the building.
        plan: its geometry and contents, in the building's x-y coordinates (metres).
        elevation: of its floor above the building's datum, in metres.
        name: for people (``Ground floor``); the id when ``None``.
    """

    id: str
    plan: FloorPlan
    elevation: float = 0.0
    name: str | None = None

    @property
    def label(self) -> str:
        return self.name or self.id


@dataclass(frozen=True, kw_only=True)
class Stair:
    """A stair (or ramp) joining two or more storeys, one flight between each consecutive pair.

    Attributes:
        id: unique among the building's stairs.
        storeys: the ids of the storeys it joins, at least two; flights run between consecutive
            ones in order of elevation.
        footprint: where it stands on every storey it joins (the stair enclosure or the open
            stairwell), building coordinates; people enter and leave it there.
        width: clear width in metres (between handrails or walls).
        riser, tread: step height and depth in metres; the flight's horizontal run is its rise
            times ``tread / riser``. Ignored for a ramp.
        slope: a ramp's rise over run (1/12 is the steepest most codes allow); ``None`` for a stair.
        landing: metres of level walking added to each flight (a dog-leg stair's half landing).
        open: an open stairwell: people in its footprint see, and are seen from, its footprint
            on the storeys just above and below (an enclosed stair, the default, hides them).
    """

    id: str
    storeys: tuple[str, ...]
    footprint: Polygon
    width: float
    riser: float = RISER
    tread: float = TREAD
    slope: float | None = None
    landing: float = 0.0
    open: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "storeys", tuple(str(s) for s in self.storeys))

    @property
    def kind(self) -> str:
        return "stair" if self.slope is None else "ramp"

    def walking_length(self, rise: float) -> float:
        """Metres walked along the slope on one flight that climbs ``rise`` metres (landing included)."""
        run = rise / self.slope if self.slope is not None else rise * self.tread / self.riser
        return math.hypot(run, rise) + self.landing


@dataclass(frozen=True, kw_only=True)
class Elevator:
    """A lift shaft through the storeys it serves: geometry that blocks, never a way out.

    Fire codes assume lifts are not used to evacuate (they are recalled to the ground floor when
    the alarm sounds; NFPA 101 and the IBC count only stairs, ramps and exits as means of egress),
    so nobody rides one: on each storey it serves the shaft is a solid :class:`Obstacle` of kind
    ``elevator`` (it blocks walking, the shooter and sight), and nothing links it to another storey.

    Attributes:
        id: unique among the building's elevators.
        storeys: the ids of the storeys it serves, one or more.
        footprint: the shaft's outline on each of them, building coordinates.
    """

    id: str
    storeys: tuple[str, ...]
    footprint: Polygon

    def __post_init__(self) -> None:
        object.__setattr__(self, "storeys", tuple(str(s) for s in self.storeys))

    def shaft(self) -> Obstacle:
        """The obstacle it is on each storey it serves."""
        return Obstacle(area=self.footprint, kind=ELEVATOR)


@dataclass(frozen=True, kw_only=True)
class Building:
    """Storeys and the stairs between them: what a multi-storey file reads into.

    Attributes:
        name: the building's name.
        storeys: one or more, any order (they are sorted by elevation where it matters).
        stairs: the stairs and ramps.
        elevators: the lift shafts (geometry only: :class:`Elevator`).
        exterior_thickness, interior_thickness: the storeys' wall defaults (metres).
    """

    name: str
    storeys: tuple[Storey, ...]
    stairs: tuple[Stair, ...] = ()
    elevators: tuple[Elevator, ...] = ()
    source: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "storeys", tuple(self.storeys))
        object.__setattr__(self, "stairs", tuple(self.stairs))
        object.__setattr__(self, "elevators", tuple(self.elevators))

    def storey(self, storey_id: str) -> Storey:
        for s in self.storeys:
            if s.id == storey_id:
                return s
        raise KeyError(storey_id)

    @property
    def occupant_count(self) -> int:
        return sum(s.plan.occupant_count for s in self.storeys)

    def to_dict(self) -> dict[str, Any]:
        """Plain data with the keys of YAML format 2 (``storeys:``, ``stairs:``, ``elevators:`` when any)."""
        storeys = []
        for s in self.storeys:
            d = s.plan.to_dict()
            for k in ("asi_layout", "units", "name"):
                d.pop(k, None)
            storeys.append({"id": s.id, **({"name": s.name} if s.name else {}), "elevation": s.elevation, **d})
        stairs = []
        for st in self.stairs:
            d2: dict[str, Any] = {
                "id": st.id,
                "storeys": list(st.storeys),
                "footprint": [[float(x), float(y)] for x, y in list(st.footprint.exterior.coords)[:-1]],
                "width": st.width,
            }
            if st.slope is not None:
                d2["slope"] = st.slope
            else:
                if st.riser != RISER:
                    d2["riser"] = st.riser
                if st.tread != TREAD:
                    d2["tread"] = st.tread
            if st.landing:
                d2["landing"] = st.landing
            if st.open:
                d2["open"] = True
            stairs.append(d2)
        out = {"asi_layout": 2, "name": self.name, "units": "m", "storeys": storeys, "stairs": stairs}
        if self.elevators:
            out["elevators"] = [
                {
                    "id": e.id,
                    "storeys": list(e.storeys),
                    "footprint": [[float(x), float(y)] for x, y in list(e.footprint.exterior.coords)[:-1]],
                }
                for e in self.elevators
            ]
        return out


def compose(building: Building) -> FloorPlan:
    """The one :class:`FloorPlan` the simulator reads for ``building`` (see the module docstring).

    A building of one storey and no stairs gives that storey's plan itself, unchanged.

    Raises:
        PlanError: no storeys, a repeated storey, stair or elevator id, a stair naming an unknown
            storey or fewer than two, an elevator naming an unknown storey, a footprint on no
            storey's floor, a width that is not positive, or more than one shooter spawn (or none
            at all).
    """
    storeys = sorted(building.storeys, key=lambda s: (s.elevation, s.id))
    if not storeys:
        raise PlanError(f"building {building.name!r} has no storeys")
    ids = [s.id for s in storeys]
    if len(set(ids)) != len(ids):
        raise PlanError(
            f"building {building.name!r}: storey ids repeat: {sorted({i for i in ids if ids.count(i) > 1})}"
        )
    if building.elevators:
        _check_elevators(building, ids)
        storeys = [_with_shafts(s, building.elevators) for s in storeys]
    if len(storeys) == 1 and not building.stairs:
        return storeys[0].plan
    _check_stairs(building, ids)
    with_elements = [s.id for s in storeys if s.plan.elements]
    if with_elements:
        raise PlanError(
            f"building {building.name!r}: design elements on storeys {with_elements}; elements are applied to "
            "one-storey plans only so far (evaluate the storey alone with --storey)"
        )
    spawns = [s for s in storeys if s.plan.shooter_spawn is not None]
    if len(spawns) > 1:
        raise PlanError(
            f"building {building.name!r}: shooter_spawn on storeys {[s.id for s in spawns]}; give it on one storey"
        )
    te = storeys[0].plan.exterior_thickness
    levels, parts = _lay_out(storeys)
    offsets = {lv.id: lv.offset for lv in levels}
    bottom = min(lv.bounds[1] for lv in levels) - 2 * SHEET_GAP  # room for the exits' labels
    flights, corridors, cursor = [], [], min(lv.bounds[0] for lv in levels)
    for st in building.stairs:
        chain = sorted(st.storeys, key=lambda i: (building.storey(i).elevation, i))
        for lo, hi in zip(chain, chain[1:]):
            rise = building.storey(hi).elevation - building.storey(lo).elevation
            length = st.walking_length(rise)
            x0, y1 = cursor + te, bottom - te
            corridor = box(x0, y1 - st.width, x0 + length, y1)
            ymid = y1 - st.width / 2
            lower_end = ((x0, ymid - st.width / 2), (x0, ymid + st.width / 2))
            upper_end = ((x0 + length, ymid - st.width / 2), (x0 + length, ymid + st.width / 2))
            flights.append(
                Flight(
                    id=f"{st.id}:{lo}-{hi}",
                    stair=st.id,
                    lower=lo,
                    upper=hi,
                    kind=st.kind,
                    width=float(st.width),
                    length=float(length),
                    rise=float(rise),
                    corridor=corridor,
                    lower_end=lower_end,
                    upper_end=upper_end,
                    lower_mouth=_mouth(st, offsets[lo], up=True),
                    upper_mouth=_mouth(st, offsets[hi], up=False),
                )
            )
            corridors.append(corridor.buffer(te, join_style="mitre"))
            cursor += length + 2 * te + SHEET_GAP
    sheet = _merge(building, storeys, levels, parts, corridors, flights)
    return sheet


def _named(building: Building, items, what: str):
    """``(where, item)`` for each stair or elevator, refusing an id that repeats."""
    seen: set[str] = set()
    for item in items:
        where = f"building {building.name!r}, {what} {item.id!r}"
        if item.id in seen:
            raise PlanError(f"{where}: the id repeats")
        seen.add(item.id)
        yield where, item


def storey_sheets(plan: FloorPlan) -> list[FloorPlan]:
    """Each storey of a composed plan as it lies on the sheet, in ``plan.levels`` order.

    The storey's own plan moved by its offset, its lift shafts included: what :func:`compose`
    put on the sheet for it, without the other storeys and the flights (a figure's panel of one
    storey). Empty for a plan of one storey.
    """
    if not plan.levels or plan.building is None:
        return []
    b = plan.building
    by_id = {s.id: s for s in b.storeys}
    return [_moved(_with_shafts(by_id[lv.id], b.elevators).plan, lv.offset[0]) for lv in plan.levels]


def _check_stairs(building: Building, ids: list[str]) -> None:
    for where, st in _named(building, building.stairs, "stair"):
        if len(st.storeys) < 2 or len(set(st.storeys)) != len(st.storeys):
            raise PlanError(f"{where}: joins {list(st.storeys)}; a stair joins two or more different storeys")
        _known_storeys(where, st.storeys, ids)
        if not st.width > 0 or not math.isfinite(st.width):
            raise PlanError(f"{where}: width {st.width} m; give the clear width in metres, above 0")
        if st.slope is not None and not 0 < st.slope <= 1:
            raise PlanError(f"{where}: slope {st.slope}; a ramp's rise over run lies in (0, 1]")
        if st.slope is None and not (0 < st.riser < 0.3 and 0 < st.tread < 0.6):
            raise PlanError(f"{where}: riser {st.riser} m, tread {st.tread} m are not a stair's")
        rises = sorted(building.storey(s).elevation for s in st.storeys)
        if any(b - a <= 0 for a, b in zip(rises, rises[1:])):
            raise PlanError(f"{where}: joins storeys at the same elevation; a stair climbs")
        for s in st.storeys:
            floor = building.storey(s).plan.inner_floor
            if not floor.intersects(st.footprint) or floor.intersection(st.footprint).area < 0.25 * st.footprint.area:
                raise PlanError(f"{where}: its footprint lies outside storey {s!r}'s floor")


def _known_storeys(where: str, named: tuple[str, ...], ids: list[str]) -> None:
    for s in named:
        if s not in ids:
            from asi_design.core.registry import suggest

            raise PlanError(f"{where}: no storey {s!r}{suggest(s, ids)}")


def _check_elevators(building: Building, ids: list[str]) -> None:
    for where, e in _named(building, building.elevators, "elevator"):
        if not e.storeys or len(set(e.storeys)) != len(e.storeys):
            raise PlanError(f"{where}: serves {list(e.storeys)}; an elevator serves one or more different storeys")
        if not e.footprint.is_valid or e.footprint.area <= 1e-9:
            raise PlanError(f"{where}: its footprint crosses itself or encloses no area")
        _known_storeys(where, e.storeys, ids)
        for s in e.storeys:
            if not building.storey(s).plan.outline.contains(e.footprint.representative_point()):
                raise PlanError(f"{where}: its footprint lies outside storey {s!r}'s outline")


def _with_shafts(storey: Storey, elevators: tuple[Elevator, ...]) -> Storey:
    """``storey`` with the shaft of every elevator serving it among its obstacles."""
    shafts = tuple(e.shaft() for e in elevators if storey.id in e.storeys)
    if not shafts:
        return storey
    return dataclasses.replace(storey, plan=storey.plan.replace(obstacles=storey.plan.obstacles + shafts))


def _lay_out(storeys: list[Storey]) -> tuple[list[Level], list[FloorPlan]]:
    """Each storey moved along x so that the storeys stand side by side, :data:`SHEET_GAP` apart."""
    levels, parts = [], []
    cursor = storeys[0].plan.outline.bounds[0]
    for s in storeys:
        minx, miny, maxx, maxy = s.plan.outline.bounds
        dx = cursor - minx
        levels.append(
            Level(
                id=s.id,
                name=s.label,
                elevation=float(s.elevation),
                offset=(float(dx), 0.0),
                bounds=(minx + dx, miny, maxx + dx, maxy),
                occupant_count=int(s.plan.occupant_count),
            )
        )
        parts.append(_moved(s.plan, dx))
        cursor += maxx - minx + SHEET_GAP
    return levels, parts


def _mouth(st: Stair, offset: Point2, *, up: bool) -> tuple[Point2, Point2]:
    """The row of cells in the footprint that a flight's end links to (sheet coordinates).

    A storey between two flights of one stair holds both mouths in the same footprint: the one
    going up lies a quarter along the footprint's long axis, the one coming down three quarters.
    """
    rect = st.footprint.minimum_rotated_rectangle
    coords = list(rect.exterior.coords)[:4]
    edges = [(coords[i], coords[(i + 1) % 4]) for i in range(4)]
    (a, b), (_, c) = edges[0], edges[1]
    ab, bc = math.dist(a, b), math.dist(b, c)
    if ab >= bc:  # long axis along a-b: the mouth runs parallel to b-c
        p0, p1, q = a, b, (c[0] - b[0], c[1] - b[1])
    else:
        p0, p1, q = b, c, (a[0] - b[0], a[1] - b[1])
    t = 0.25 if up else 0.75
    cx = p0[0] + (p1[0] - p0[0]) * t + q[0] / 2
    cy = p0[1] + (p1[1] - p0[1]) * t + q[1] / 2
    qn = math.hypot(*q) or 1.0
    half = min(st.width, qn) / 2
    ux, uy = q[0] / qn, q[1] / qn
    dx, dy = offset
    return ((cx - ux * half + dx, cy - uy * half + dy), (cx + ux * half + dx, cy + uy * half + dy))


def _moved(plan: FloorPlan, dx: float) -> FloorPlan:
    if dx == 0:
        return plan

    def mv(g):
        return affinity.translate(g, xoff=dx)

    def pt(p: Point2) -> Point2:
        return (p[0] + dx, p[1])

    return plan.replace(
        outline=mv(plan.outline),
        walls=tuple(
            Wall(path=tuple(pt(p) for p in w.path), thickness=w.thickness)
            if w.path is not None
            else Wall(area=mv(w.area))
            for w in plan.walls
        ),
        doors=tuple(Door(at=pt(d.at), width=d.width, id=d.id) for d in plan.doors),
        exits=tuple(Exit(id=e.id, at=pt(e.at), width=e.width, role=e.role, meta=e.meta) for e in plan.exits),
        hiding_places=tuple(
            HidingPlace(id=h.id, area=mv(h.area), capacity=h.capacity, protected=h.protected)
            for h in plan.hiding_places
        ),
        obstacles=tuple(
            Obstacle(
                area=mv(o.area),
                blocks_shooter=o.blocks_shooter,
                blocks_occupants=o.blocks_occupants,
                blocks_sight=o.blocks_sight,
                kind=o.kind,
                active_after=o.active_after,
            )
            for o in plan.obstacles
        ),
        shooter_spawn=None
        if plan.shooter_spawn is None
        else Spawn(center=pt(plan.shooter_spawn.center), size=plan.shooter_spawn.size),
    )


def _merge(
    building: Building,
    storeys: list[Storey],
    levels: list[Level],
    parts: list[FloorPlan],
    corridors: list[Polygon],
    flights: list[Flight],
) -> FloorPlan:
    ids = [s.id for s in storeys]

    def unique(kind: str, items: list[tuple[str, str | None]]) -> None:
        seen: dict[str, str] = {}
        for storey, item in items:
            if item is None:
                continue
            if item in seen:
                raise PlanError(
                    f"building {building.name!r}: {kind} id {item!r} is used on storeys {seen[item]!r} and "
                    f"{storey!r}; ids are unique in a building"
                )
            seen[item] = storey

    unique("exit", [(s, e.id) for s, p in zip(ids, parts) for e in p.exits])
    unique("hiding place", [(s, h.id) for s, p in zip(ids, parts) for h in p.hiding_places])
    unique("door", [(s, d.id) for s, p in zip(ids, parts) for d in p.doors])
    if sum(e.is_entrance for p in parts for e in p.exits) > 1:
        raise PlanError(f"building {building.name!r}: more than one main entrance; mark one")
    outline = MultiPolygon([*(g for p in parts for g in _polys(p.outline)), *corridors])
    if not shapely.is_valid(outline):
        outline = shapely.make_valid(outline)
    first = parts[0]
    spawn = next((p.shooter_spawn for p in parts if p.shooter_spawn is not None), None)
    return FloorPlan(
        name=building.name,
        outline=outline,
        exterior_thickness=first.exterior_thickness,
        interior_thickness=first.interior_thickness,
        walls=tuple(w for p in parts for w in p.walls),
        doors=tuple(d for p in parts for d in p.doors),
        exits=tuple(e for p in parts for e in p.exits),
        hiding_places=tuple(h for p in parts for h in p.hiding_places),
        obstacles=tuple(o for p in parts for o in p.obstacles),
        shooter_spawn=spawn,
        occupant_count=sum(p.occupant_count for p in parts),
        elements=tuple(el for p in parts for el in p.elements),
        source=building.source,
        provenance=tuple(x for p in parts for x in p.provenance),
        building=building,
        levels=tuple(levels),
        flights=tuple(flights),
    )


def _polys(g) -> list[Polygon]:
    return list(g.geoms) if isinstance(g, MultiPolygon) else [g]


def link_points(seg: tuple[Point2, Point2], cell: float) -> list[Point2]:
    """Points one cell apart along ``seg``, centred on it: where the rasteriser finds a link's cells."""
    n = max(1, int(math.floor(math.dist(seg[0], seg[1]) / cell + 1e-9)))
    (x0, y0), (x1, y1) = seg
    return [(x0 + (x1 - x0) * (k + 0.5) / n, y0 + (y1 - y0) * (k + 0.5) / n) for k in range(n)]
