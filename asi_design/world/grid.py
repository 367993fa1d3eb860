"""``Grid``: the rasterised simulation world, and ``NavFields``: occupant shortest paths on it.

These two are the contract between geometry (``raster``, ``navigation``) and the simulator,
which never sees shapely or files. Arrays are indexed ``[row, col]`` = ``[y, x]``; cell
``(i, j)`` covers ``x0 + j*cell .. x0 + (j+1)*cell`` and ``y0 + i*cell .. y0 + (i+1)*cell``.
Flat indices are ``i * nx + j``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "GOAL_ENTRANCE",
    "GOAL_EXIT",
    "GOAL_HIDING",
    "WALL_EXTERIOR",
    "WALL_INTERIOR",
    "WALL_NONE",
    "Grid",
    "NavFields",
    "NavPhase",
]

WALL_NONE = 0
WALL_INTERIOR = 1
WALL_EXTERIOR = 2

GOAL_EXIT = 0
GOAL_ENTRANCE = 1
GOAL_HIDING = 2


@dataclass(frozen=True, kw_only=True, eq=False)
class Grid:
    """Cell layers of one plan at one cell size with one set of blocked exits.

    Attributes:
        blocks_shooter, blocks_occupants, blocks_sight: bool layers, the only physics.
        wall_kind: uint8, ``WALL_NONE`` / ``WALL_INTERIOR`` / ``WALL_EXTERIOR``; what the sensor
            reports and which collision penalty applies. Cells outside the building are exterior.
        exit_id: int16, index into ``exit_names`` for cells of an open exit, else -1.
        hiding_id: int16, index into ``hiding_names`` for hiding-place cells, else -1.
        spawn: bool, cells of the shooter spawn square.
        inside: bool, cells whose centre lies inside the building (inner floor).
        hiding_protect_time: per hiding place, the time from which its sheltered occupants are
            safe: a locked room protects only once its door is locked. Empty means "from the
            start" for every ``hiding_protected`` place (grids built by hand).
        lock_time: a cell with a finite time is open until then and from then on blocks the
            shooter and sight (a door that locks); ``blocks_shooter``/``blocks_sight`` stay unset.
        sealed: bool, walkable cells of regions from which no exit, entrance or hiding place can
            be reached with every exit open (a shaft, a duct, a room without a door): nobody is
            placed there. Blocking exits does not change it, so occupants of a wing whose exits a
            variant blocks are still placed (and trapped). ``None`` for grids built by hand.
        occupant_lock_time: a cell with a finite time is walkable until then and from then on
            blocks occupants (a security door that closes at 20 s); ``blocks_occupants`` stays
            unset there, and the navigation fields have one phase per such time
            (:attr:`NavFields.phases`). ``None`` when nothing closes.
        door_id: int16, index into ``door_names`` for the cells of each interior door's opening,
            else -1 (``None`` for grids built by hand without doors). With ``exit_id`` these are
            the openings whose capacity the congestion model enforces.
        door_names, door_width: the plan's doors (their id, else ``door-K``, K counting from 1)
            and clear widths in metres; ``exit_width``: the clear width of each open exit.
        link, flight_id, flight_end, level_id: a composed building's stairs and storeys
            (:mod:`asi_design.world.stairs`); ``None`` on a one-storey plan.
        well: the cells of an open stairwell's footprint on each storey it joins (the stair's
            index in the building), else -1; ``None`` where no stair is open.
        flight_names, flight_width: each stair flight's id (``<stair>:<lower>-<upper>``) and
            clear width; ``level_names``, ``level_elevation``, ``level_offset``: each storey's id,
            elevation and the x offset that placed it on the sheet.
    """

    cell: float
    origin: tuple[float, float]
    blocks_shooter: np.ndarray
    blocks_occupants: np.ndarray
    blocks_sight: np.ndarray
    wall_kind: np.ndarray
    exit_id: np.ndarray
    hiding_id: np.ndarray
    spawn: np.ndarray
    inside: np.ndarray
    exit_names: tuple[str, ...] = ()
    exit_is_entrance: tuple[bool, ...] = ()
    hiding_names: tuple[str, ...] = ()
    hiding_capacity: tuple[int, ...] = ()  # -1 = unlimited
    hiding_protected: tuple[bool, ...] = ()  # sheltered occupants there cannot be harmed (see below when)
    hiding_protect_time: tuple[float, ...] = ()  # seconds from which they cannot; 0.0 = from the start, inf = never
    lock_time: np.ndarray | None = (
        None  # float32 (ny, nx): seconds from which the cell blocks shooter and sight; inf = never
    )
    sealed: np.ndarray | None = None
    occupant_lock_time: np.ndarray | None = None  # float32 (ny, nx): seconds from which the cell blocks occupants
    door_id: np.ndarray | None = None
    door_names: tuple[str, ...] = ()
    door_width: tuple[float, ...] = ()
    exit_width: tuple[float, ...] = ()
    blocked_exits: tuple[str, ...] = ()
    plan_name: str = ""
    plan_fingerprint: str = ""
    meta: dict = field(default_factory=dict)
    link: np.ndarray | None = None
    flight_id: np.ndarray | None = None
    flight_end: np.ndarray | None = None
    level_id: np.ndarray | None = None
    well: np.ndarray | None = None  # int16 (ny, nx): an open stairwell's cells (its stair), -1; None without one
    flight_names: tuple[str, ...] = ()
    flight_width: tuple[float, ...] = ()
    level_names: tuple[str, ...] = ()
    level_elevation: tuple[float, ...] = ()
    level_offset: tuple[float, ...] = ()

    @property
    def shape(self) -> tuple[int, int]:
        return self.blocks_shooter.shape

    @property
    def ny(self) -> int:
        return self.shape[0]

    @property
    def nx(self) -> int:
        return self.shape[1]

    @property
    def walkable(self) -> np.ndarray:
        """Cells occupants may stand on at the start (open exits included: reaching one evacuates)."""
        return ~self.blocks_occupants

    @property
    def occupant_phase_times(self) -> tuple[float, ...]:
        """The distinct times (s, ascending, > 0) at which cells close to occupants."""
        t = self.occupant_lock_time
        if t is None:
            return ()
        return tuple(float(v) for v in np.unique(t[np.isfinite(t)]) if v > 0)

    def walkable_at(self, t: float) -> np.ndarray:
        """Cells occupants may stand on ``t`` seconds into the incident (closed doors taken out)."""
        walk = ~self.blocks_occupants
        if self.occupant_lock_time is not None:
            walk = walk & ~(self.occupant_lock_time <= t)
        return walk

    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """World points ``(..., 2)`` as ``x, y`` -> integer ``(..., 2)`` as ``row, col`` (unclipped)."""
        xy = np.asarray(xy, dtype=np.float64)
        col = np.floor((xy[..., 0] - self.origin[0]) / self.cell).astype(np.int64)
        row = np.floor((xy[..., 1] - self.origin[1]) / self.cell).astype(np.int64)
        return np.stack([row, col], axis=-1)

    def cell_to_world(self, rc: np.ndarray) -> np.ndarray:
        """Integer ``(..., 2)`` as ``row, col`` -> world cell centres ``(..., 2)`` as ``x, y``."""
        rc = np.asarray(rc, dtype=np.float64)
        x = self.origin[0] + (rc[..., 1] + 0.5) * self.cell
        y = self.origin[1] + (rc[..., 0] + 0.5) * self.cell
        return np.stack([x, y], axis=-1)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` for matplotlib's ``imshow(origin="lower")``."""
        x0, y0 = self.origin
        return (x0, x0 + self.nx * self.cell, y0, y0 + self.ny * self.cell)


@dataclass(frozen=True, kw_only=True, eq=False)
class NavFields:
    """Occupant shortest paths: one distance field per goal and next hops toward each.

    Goals are every open exit (entrance included) and every hiding place, in that order.

    A grid whose doors close to occupants during the incident (``Grid.occupant_lock_time``) has
    one set of fields per phase: ``dist``, ``next_hop`` and ``nearest`` hold the first (every
    door open), :attr:`phases` the later ones, each from its start time on.

    The building graph's cell labels ride along (:mod:`asi_design.world.building`): ``node_id``
    names the graph node every walkable cell belongs to (goal ``g`` is node ``g``: exits, then
    hiding places; then doors, then rooms and corridor segments), ``node_next`` the node an
    occupant walking toward goal ``g`` enters next from node ``a`` (``[phase, g, a]``; -1 once at
    the goal, -2 where the goal is out of reach), ``node_xy`` each node's representative point.

    Attributes:
        dist: float32 ``(G, ny, nx)``, path length in metres from each cell to goal g; ``inf``
            where unreachable.
        next_hop: int32 ``(G, ny, nx)``, flat index of the neighbour one step closer to goal g;
            the cell itself on the goal, -1 where unreachable.
        nearest: int16 ``(ny, nx)``, the goal with the smallest distance, -1 if none is reachable.
        unreachable_goals: names of goals no walkable cell can reach... from the spawn floor.
        sealed_cells: count of walkable inside cells that reach no goal.
    """

    goal_names: tuple[str, ...]
    goal_kind: np.ndarray  # int8 (G,), GOAL_EXIT / GOAL_ENTRANCE / GOAL_HIDING
    dist: np.ndarray
    next_hop: np.ndarray
    nearest: np.ndarray
    unreachable_goals: tuple[str, ...] = ()
    sealed_cells: int = 0
    sealed_regions: tuple[tuple[float, float], ...] = ()  # a world point inside each sealed region
    phases: tuple[NavPhase, ...] = ()
    node_id: np.ndarray | None = None  # int32 (ny, nx), -1 off the walkable floor
    node_next: np.ndarray | None = None  # int16 (P, G, N)
    node_xy: np.ndarray | None = None  # float64 (N, 2)
    node_names: tuple[str, ...] = ()

    @property
    def n_phases(self) -> int:
        return 1 + len(self.phases)

    def phase(self, k: int) -> NavPhase:
        """Phase ``k``'s fields (0: every door open)."""
        if k == 0:
            return NavPhase(start=0.0, dist=self.dist, next_hop=self.next_hop, nearest=self.nearest)
        return self.phases[k - 1]

    @property
    def nearest_dist(self) -> np.ndarray:
        return self.dist.min(axis=0) if len(self.goal_names) else np.full(self.nearest.shape, np.inf, np.float32)


@dataclass(frozen=True, kw_only=True, eq=False)
class NavPhase:
    """The fields from ``start`` seconds on, after doors closed to occupants (same goals, same shapes)."""

    start: float
    dist: np.ndarray
    next_hop: np.ndarray
    nearest: np.ndarray
