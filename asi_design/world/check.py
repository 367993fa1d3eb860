"""The design check: one gate for every plan, run before anything is simulated.

:func:`design_check` is what ``asi-design validate`` prints, and what ``evaluate``, ``compare``,
``batch``, ``study`` and ``simulate`` run before they simulate: a plan validate calls OK is one
they run, and one it calls INVALID they refuse with the same one-line message
(:meth:`DesignCheck.error`, exit 2) before they write anything, unless ``--force``. In order,
each step only when the steps before it found no fatal error (each needs them to mean anything;
a registered checker's error, which is not fatal, leaves the later steps their meaning):

1. the plan's own checks (:func:`~asi_design.plan.checks.check_plan`: geometry, ids, counts,
   the spawn square, loader warnings, registered checkers) on the plan as read;
2. its design elements, every kind resolved and its parameters checked
   (:func:`~asi_design.elements.apply.element_issues`), then all of them applied;
3. the plan checks again on the plan with elements applied, for what the elements added;
4. what only the raster shows, with elements applied: the shooter spawn area has free cells,
   there is floor for occupants, exits and hiding places can be reached from where the shooter
   starts, where the sealed regions are, and which rooms a door that closes during the incident
   (an obstacle that blocks occupants from its ``active_after``) cuts off from then on.

Those messages name the building graph's rooms (``room 3 (4 x 5 m)``, :mod:`asi_design.world.rooms`)
and the plan's doors out of them, with what closes each. Every finding has a stable code (``W``
here, ``P`` from the plan checks, ``D`` from the elements, ``F`` from the loader; the table is in
:mod:`asi_design.core.diagnostics` and docs/usage.md), and the code says what is *fatal*
(:attr:`DesignCheck.fatal`): what ``--force`` cannot run past because the simulator could not.

Sealed regions (walkable floor from which no exit, entrance or hiding place can be reached;
the simulator places no occupant in one, :attr:`~asi_design.world.grid.Grid.sealed`):

* a region holding a room people would occupy, one of at least :data:`OCCUPIABLE_M2` (4 m2)
  of floor cells whose minimum rotated rectangle (round its cells) has both sides over
  :data:`OCCUPIABLE_SIDE_M` (1.2 m), is an error (``W302``) naming those rooms: a wing drawn
  without its doors. Both are measured on the raster (cells a wall touches are not floor) and
  the rotated rectangle, unlike the axis-aligned extent, finds a void at 45 degrees thin. It
  is not fatal: ``--force`` runs the plan with nobody in the wing;
* a smaller region (a lift shaft, a riser, a duct, a void between walls: real IFC models have
  them, none with a door) is a warning (``W301``), as is a region whose way out is a door the
  plan closes from the start (a security door, a design element across it): the plan says
  why it is shut, and the message names the door and what closes it.

An exit that serves floor of its own with no way to the shooter (the second unit of a duplex) is
a warning; an exit or hiding place walled in is an error, as is a spawn area with no free cell
(fatal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from scipy import ndimage

from asi_design.core.defaults import CELL
from asi_design.core.diagnostics import Issue, issue
from asi_design.core.errors import PlanError, PluginError
from asi_design.elements.apply import apply_elements, element_issues, elements_applied
from asi_design.plan.checks import check_plan
from asi_design.plan.floorplan import FloorPlan
from asi_design.world.build import cached_grid
from asi_design.world.navigation import reachability, walk_csr
from asi_design.world.raster import rasterize
from asi_design.world.rooms import RoomIndex, room_index

__all__ = [
    "MIN_PASSABLE_M",
    "NO_FLOOR",
    "NO_HIDING",
    "OCCUPIABLE_M2",
    "OCCUPIABLE_SIDE_M",
    "SPAWN_NO_FREE_CELL",
    "DesignCheck",
    "design_check",
    "reachability_issues",
]

SPAWN_NO_FREE_CELL = "the shooter spawn area has no free cell"
NO_FLOOR = "no walkable floor to place occupants on"
MIN_PASSABLE_M = 0.5
"""The narrowest clear opening a person can pass, in metres (shoulder width, about 0.45-0.5 m).

An exit or door narrower than this, or than one grid cell (which the raster cannot open to its
true width), is named with its width: an unreachable exit's message says that is why (``W201``),
a door gets a warning of its own (``W204``)."""
OCCUPIABLE_M2 = 4.0  # a sealed room this large (floor cells) ...
OCCUPIABLE_SIDE_M = 1.2  # ... with both sides of its minimum rotated rectangle over this is one people use
_FOUR = ndimage.generate_binary_structure(2, 1)  # the walk graph's components (no corner cutting)
NO_HIDING = (
    "no hiding places: the sheltered rate will be 0 (IFC and USD: choose rooms with "
    "--hiding-space or --hiding-usage, or in a sidecar)"
)


@dataclass(frozen=True, kw_only=True)
class DesignCheck:
    """What the gate found about one plan: what :func:`design_check` returns.

    Attributes:
        plan: the plan with its design elements applied (the plan as read when they fail).
        issues: every error and warning, in the order the steps found them.
        source: the file the plan came from, for the refusal message.
    """

    plan: FloorPlan
    issues: tuple[Issue, ...]
    source: str | None = None

    @property
    def fatal(self) -> tuple[Issue, ...]:
        """The errors no simulation can run with, even under ``--force``, by their codes
        (:attr:`Issue.fatal <asi_design.core.diagnostics.Issue.fatal>`): the plan's own geometry
        (``P``), its elements (``D``), a spawn area without a free cell, no floor for occupants.
        The others (an exit or hiding place walled in, a sealed wing) describe a plan that can run."""
        return tuple(i for i in self.issues if i.fatal)

    @property
    def errors(self) -> tuple[Issue, ...]:
        return tuple(i for i in self.issues if i.level == "error")

    @property
    def warnings(self) -> tuple[Issue, ...]:
        return tuple(i for i in self.issues if i.level == "warning")

    @property
    def ok(self) -> bool:
        return not self.errors

    def error(self, *, force: bool = False) -> PlanError | PluginError | None:
        """The one-line refusal every command raises for this plan; ``None`` when it may run.

        ``file: key path: first error (and N more errors; asi-design validate lists them)``.
        With ``force`` only :attr:`fatal` errors refuse, and the message says ``--force`` cannot help.
        A design element whose own code failed (``D104``) is the plugin's fault, not the plan's:
        a :class:`~asi_design.core.errors.PluginError` (exit code 3) with the same line.
        """
        errors = self.fatal if force else self.errors
        if not errors:
            return None
        first = errors[0]
        n = len(errors) - 1
        more = f" (and {n} more error{'s' if n > 1 else ''}; asi-design validate lists them)" if n else ""
        tail = "; --force cannot run it: the simulator could not" if force else ""
        path = self.source or self.plan.source
        if first.code == "D104":
            where = ": ".join(p for p in (path, first.where) if p)
            return PluginError(f"{where}: {first.message}{more}{tail}" if where else first.message + more + tail)
        return PlanError(first.message + more + tail, path=path, where=first.where or None)

    def raise_for_errors(self, *, force: bool = False) -> DesignCheck:
        """Raise :meth:`error` when there is one; return ``self`` otherwise."""
        exc = self.error(force=force)
        if exc is not None:
            raise exc
        return self


def _new(issues: list[Issue], more: list[Issue]) -> list[Issue]:
    seen = {(i.level, i.where, i.message) for i in issues}
    return [i for i in more if (i.level, i.where, i.message) not in seen]


def design_check(plan: FloorPlan, *, cell: float = CELL) -> DesignCheck:
    """Run the gate's four steps on ``plan`` (see the module docstring) at grid cell size ``cell``.

    The one entry point of the design check: ``validate`` prints its :attr:`DesignCheck.issues`,
    the simulating commands raise its :meth:`DesignCheck.error`. A step runs only while the steps
    before it found nothing fatal: a fatal error (broken geometry, a failing element) leaves the
    later steps nothing to mean, while a plugin checker's error does not, and ``--force`` must
    still know whether the raster has what the simulator needs.
    """
    issues = check_plan(plan)
    applied = plan
    if not _fatal(issues) and plan.elements and not elements_applied(plan):
        issues += element_issues(plan)
        if not _fatal(issues):
            applied = apply_elements(plan)
            issues += _new(issues, check_plan(applied))
    if not _fatal(issues):
        issues += reachability_issues(applied, cell=cell, before=plan if applied is not plan else None)
    return DesignCheck(plan=applied, issues=tuple(issues), source=plan.source)


def _fatal(issues: list[Issue]) -> bool:
    return any(i.fatal for i in issues)


def _grid(plan: FloorPlan, cell: float):
    grid = cached_grid(plan, cell=cell)
    return rasterize(plan, cell=cell) if grid is None else grid


def reachability_issues(plan: FloorPlan, *, cell: float = CELL, before: FloorPlan | None = None) -> list[Issue]:
    """Step 4 of the gate: what the raster of ``plan`` shows, as :class:`Issue` with coordinates.

    "Unreachable" means from the floor where the shooter spawns (where occupants mingle with
    the shooter). A sealed region is walkable floor from which no exit, entrance or hiding place
    can be reached, and nobody is placed there: an error (``W302``) when it holds a room people
    would occupy and no door the plan closes, else a warning (``W301``: a shaft, a duct, a wall
    void; see the module docstring). An exit that serves floor of its own is a separate unit (a
    warning) only if the plan drawn that way: one that design elements cut off (``before`` is
    the plan without them, where it could be reached) is an error. Needs only the raster and
    connected components, not the distance fields (a cached world is reused).
    """
    plan = apply_elements(plan)
    grid = _grid(plan, cell)
    issues: list[Issue] = []
    if not (grid.spawn & ~grid.blocks_shooter).any():
        s = plan.shooter_spawn
        at = None if s is None else s.center
        where = "shooter_spawn" if s is not None else "exits"
        what = (
            f"{SPAWN_NO_FREE_CELL} (the square at ({s.center[0]:g}, {s.center[1]:g}) lies on {_spawn_blockers(plan)})"
            if s is not None
            else f"{SPAWN_NO_FREE_CELL} (the plan has no shooter_spawn and no main entrance to place one at)"
        )
        issues.append(issue("W101", where, what, at=at))
    reach = reachability(grid)
    exits = {e.id: (i, e) for i, e in enumerate(plan.exits)}
    was_reachable: set[str] = set()
    if before is not None and any(name in exits for name in reach.unreachable_goals):  # the plan as drawn, only then
        drawn = reachability(_grid(before, cell))
        was_reachable = {e.id for e in before.exits} - set(drawn.unreachable_goals)
    hides = {h.id: (i, h) for i, h in enumerate(plan.hiding_places)}
    rooms_at = _Where(plan, grid)
    for name in reach.unreachable_goals:
        if name in exits:
            i, e = exits[name]
            what = "main entrance" if e.is_entrance else "exit"
            if name in was_reachable:
                issues.append(
                    issue(
                        "W202",
                        f"exits[{i}]",
                        at=e.at,
                        message=f"{what} {name!r} at ({e.at[0]:g}, {e.at[1]:g}) cannot be reached from the "
                        "floor where the shooter starts once the design elements are built "
                        "(an element seals it)" + rooms_at.exit(name),
                    )
                )
                continue
            if name in reach.separate_goals and not e.is_entrance:
                issues.append(
                    issue(
                        "W203",
                        f"exits[{i}]",
                        at=e.at,
                        message=f"{what} {name!r} at ({e.at[0]:g}, {e.at[1]:g}) serves a part of the building "
                        "with no way to where the shooter starts (a separate unit?)",
                    )
                )
                continue
            issues.append(
                issue(
                    "W201",
                    f"exits[{i}]",
                    at=e.at,
                    message=f"{what} {name!r} at ({e.at[0]:g}, {e.at[1]:g}) cannot be reached from the "
                    f"floor where the shooter starts{_exit_cause(plan, e, grid.cell)}" + rooms_at.exit(name),
                )
            )
        elif name in hides:
            i, h = hides[name]
            p = h.area.representative_point()
            if name in reach.separate_goals:
                issues.append(
                    issue(
                        "W212",
                        f"hiding_places[{i}]",
                        at=(p.x, p.y),
                        message=f"hiding place {name!r} near ({p.x:.2f}, {p.y:.2f}) serves a part of the "
                        "building with no way to where the shooter starts (a separate unit?)",
                    )
                )
                continue
            lies = _footprint_cause(plan, grid, i, h) or rooms_at.hiding(name)
            issues.append(
                issue(
                    "W211",
                    f"hiding_places[{i}]",
                    at=(p.x, p.y),
                    message=f"hiding place {name!r} near ({p.x:.2f}, {p.y:.2f}) cannot be reached from the "
                    "floor where the shooter starts" + (lies or " (no door into it?)"),
                )
            )
    issues += _door_issues(plan, grid.cell)
    for (x, y), n in zip(reach.sealed_regions, reach.sealed_sizes):
        issues.append(rooms_at.sealed(grid.walkable, (x, y), n * grid.cell**2))
    issues += _closing_doors(grid, rooms_at)
    floor = ~grid.blocks_occupants & grid.inside & (grid.exit_id < 0) & (grid.hiding_id < 0)
    if grid.sealed is not None:
        floor &= ~grid.sealed
    if plan.occupant_count and not np.any(floor):
        issues.append(
            issue(
                "W102",
                "occupants.count",
                message=f"{NO_FLOOR} ({plan.occupant_count} occupants; hiding places, exits and "
                "sealed regions excluded)",
            )
        )
    if not plan.hiding_places:
        issues.append(issue("W401", "hiding_places", NO_HIDING))
    return issues


def _too_narrow(width: float, cell: float) -> str:
    """Why an opening ``width`` m wide cannot be passed, in words; ``""`` when it can."""
    if width < MIN_PASSABLE_M:
        return f"is {width:g} m wide: narrower than a person can pass ({MIN_PASSABLE_M:g} m clear)"
    if width < cell:
        return f"is {width:g} m wide: narrower than one grid cell ({cell:g} m), which the raster cannot open"
    return ""


def _blockers(plan: FloorPlan, opening) -> list[str]:
    """The plan's obstacles that block occupants from the start across ``opening``, as key paths
    and kinds (``obstacles[3] (obstacle)``)."""
    hits = shapely.intersects(np.asarray([o.area for o in plan.obstacles], dtype=object), opening)
    return [
        f"obstacles[{k}] ({o.kind})"
        for k, o in enumerate(plan.obstacles)
        if hits[k] and o.blocks_occupants and not o.active_after and o.area.intersection(opening).area > 1e-9
    ]


def _exit_cause(plan: FloorPlan, e, cell: float) -> str:
    """Why an exit cannot be reached, when the plan says: too narrow, or an obstacle in its opening."""
    narrow = _too_narrow(e.width, cell)
    if narrow:
        return f": it {narrow}; widen it to at least {max(MIN_PASSABLE_M, cell):g} m"
    if plan.obstacles:
        hits = _blockers(plan, plan.exit_opening(e).buffer(cell))
        if hits:
            return f": its opening is blocked by {' and '.join(hits)}"
    return " (walled in, or its opening is blocked)"


def _door_issues(plan: FloorPlan, cell: float) -> list[Issue]:
    """A door too narrow to pass (``W204``), and one an obstacle of the plan blocks from the start
    (``W205``), each naming the door, its width or the obstacle."""
    out: list[Issue] = []
    for i, d in enumerate(plan.doors):
        name = f"door {d.id!r}" if d.id else "door"
        narrow = _too_narrow(d.width, cell)
        if narrow:
            out.append(
                issue(
                    "W204",
                    f"doors[{i}].width",
                    at=d.at,
                    message=f"{name} at ({d.at[0]:g}, {d.at[1]:g}) {narrow}; the simulation still opens "
                    f"one cell of it: widen it to at least {max(MIN_PASSABLE_M, cell):g} m",
                )
            )
        hits = _blockers(plan, plan.door_openings[i]) if plan.obstacles else []
        if hits:
            out.append(
                issue(
                    "W205",
                    f"doors[{i}]",
                    at=d.at,
                    message=f"{name} at ({d.at[0]:g}, {d.at[1]:g}) is blocked by {' and '.join(hits)}: "
                    "nobody can pass through it",
                )
            )
    return out


def _spawn_blockers(plan: FloorPlan) -> str:
    """What the shooter spawn square lies on, by key path (``walls[3] and obstacles[0]``)."""
    s = plan.shooter_spawn
    assert s is not None
    square = s.polygon
    said = [
        f"walls[{k}]"
        for k in np.flatnonzero(shapely.intersects(np.asarray(plan.wall_geometries, dtype=object), square))
    ]
    if not plan.exterior_walls.is_empty and plan.exterior_walls.intersects(square):
        said.append("the exterior wall")
    said += [
        f"obstacles[{k}] ({o.kind})"
        for k, o in enumerate(plan.obstacles)
        if o.blocks_shooter and o.area.intersects(square)
    ]
    if not said:
        return "walls or obstacles"
    more = len(said) - 4
    return ", ".join(said[:4]) + (f" and {more} more" if more > 0 else "")


def _closing_doors(grid, where: _Where) -> list[Issue]:
    """Rooms cut off from every exit, entrance and hiding place once a door closes to occupants
    (``Grid.occupant_phase_times``): a warning at each time, naming the rooms and their doors."""
    out: list[Issue] = []
    before = grid.sealed if grid.sealed is not None else np.zeros(grid.shape, bool)
    for t in grid.occupant_phase_times:
        walk = grid.walkable_at(t)
        later = reachability(grid, walk_csr(grid, walk))
        for x, y in later.sealed_regions:
            r, c = (int(v) for v in grid.world_to_cell(np.asarray((x, y))))
            if before[r, c]:
                continue  # sealed from the start: reported above
            rooms = where.region_rooms(walk, (x, y))
            if not rooms:
                continue
            ri = where.index
            out.append(
                issue(
                    "W311",
                    "obstacles",
                    at=(x, y),
                    message=f"{ri.region(rooms)} {ri.has(rooms)} no way to an exit, entrance or hiding place "
                    f"from {t:g} s ({ri.has(rooms)} {ri.ways_out(rooms)}); whoever is still inside then is "
                    "trapped",
                )
            )
    return out


def _footprint_cause(plan: FloorPlan, grid, k: int, h) -> str:
    """``: its footprint, 0.085 m2, holds no cell of the 0.25 m grid; room ...`` for hiding place
    ``k`` when the grid holds none of it or it is smaller than a cell (a room's outline misread,
    not a missing door), with the loader's ``F132`` on the room it was cut from, where one lies in
    it; ``""`` otherwise."""
    a, cell = float(h.area.area), grid.cell
    if (grid.hiding_id == k).any() and a >= cell * cell:
        return ""
    how = "holds no cell" if not (grid.hiding_id == k).any() else "is less than one cell"
    out = f": its footprint, {a:.3g} m2, {how} of the {cell:g} m grid"
    offsets = {lv.id: lv.offset for lv in plan.levels}  # a storey's notes are in its own coordinates
    storeys = [(s.plan.provenance, offsets.get(s.id, (0, 0))) for s in plan.building.storeys] if plan.levels else []
    for notes, (dx, dy) in storeys or [(plan.provenance, (0.0, 0.0))]:
        said = [(n, n.at) for n in notes if isinstance(n, Issue) and n.code == "F132" and n.at is not None]
        for n, (x, y) in said:
            if h.area.distance(shapely.Point(x + dx, y + dy)) < 0.5:
                return f"{out}; {n.message}"
    return f"{out} (is the room's outline read right?)"


class _Where:
    """The rooms a finding lies in, in words (built on first use: most plans need none)."""

    def __init__(self, plan: FloorPlan, grid) -> None:
        self._plan, self._grid = plan, grid
        self._index: RoomIndex | None = None
        self._comp: dict[int, np.ndarray] = {}

    @property
    def index(self) -> RoomIndex:
        if self._index is None:
            self._index = room_index(self._plan, self._grid)
        return self._index

    def region_rooms(self, walk: np.ndarray, xy) -> list[int]:
        """The rooms of the walkable component (of ``walk``) holding the point ``xy``."""
        key = id(walk)
        if key not in self._comp:
            self._comp = {key: ndimage.label(walk, structure=_FOUR)[0]}
        comp = self._comp[key]
        r, c = (int(v) for v in self._grid.world_to_cell(np.asarray(xy, float)))
        if not (0 <= r < comp.shape[0] and 0 <= c < comp.shape[1]) or comp[r, c] == 0:
            return []
        return self.index.rooms_of(comp == comp[r, c])

    def sealed(self, walk: np.ndarray, xy, area: float) -> Issue:
        """The finding for the sealed region of ``area`` m2 (of ``walk``) at ``xy``: ``W302`` when
        it holds a room people would occupy and no door out of it is closed by the plan, else
        ``W301``, naming its rooms and their doors either way."""
        x, y = xy
        head = f"sealed region of {area:.1f} m2 around ({x:.2f}, {y:.2f})"
        rooms = self.region_rooms(walk, xy)
        ri = self.index
        used = [r for r in rooms if ri.occupiable(r, min_area=OCCUPIABLE_M2, min_side=OCCUPIABLE_SIDE_M)]
        if used and not ri.closed_ways_out(rooms):
            them = "them" if len(used) > 1 else "it"
            ways = ri.ways_out(rooms) if ri.doors_out(rooms) else "no door out"
            return issue(
                "W302",
                "walls",
                at=(x, y),
                message=f"{head} holds {ri.region(used, limit=8)} with {ways}: people would "
                f"occupy {them}, but no exit, entrance or hiding place can be reached from there "
                "(a door missing from the plan?); no occupants are placed there",
            )
        why = (
            f": {ri.region(rooms)} {ri.has(rooms)} {ri.ways_out(rooms)}"
            if rooms
            else " (a shaft, or a room without a door?)"
        )
        return issue(
            "W301",
            "walls",
            at=(x, y),
            message=f"{head} reaches no exit, entrance or hiding place{why}; no occupants are placed there",
        )

    def _goal(self, cells: np.ndarray, lies: str) -> str:
        ri = self.index
        own = ri.rooms_of(cells, touching=True)
        if not own:
            return ""
        r, c = np.argwhere(cells)[0]
        xy = self._grid.cell_to_world(np.asarray((r, c)))
        rooms = self.region_rooms(self._grid.walkable, xy) or own[:1]
        joined = "has" if len(rooms) == 1 else "and the rooms joined to it have"
        return f": {ri.describe(own[0])}, {lies}, {joined} {ri.ways_out(rooms)}"

    def exit(self, name: str) -> str:
        """``: room 3 (3 x 6 m), into which it opens, has no door`` (``""`` when no room is next to it)."""
        g = self._grid
        k = g.exit_names.index(name) if name in g.exit_names else -1
        return "" if k < 0 else self._goal(g.exit_id == k, "into which it opens")

    def hiding(self, name: str) -> str:
        g = self._grid
        k = g.hiding_names.index(name) if name in g.hiding_names else -1
        return "" if k < 0 else self._goal(g.hiding_id == k, "where it lies")
