"""``LayoutPool``: pre-rasterised worlds concatenated into flat arrays the kernel indexes.

The kernel cannot hold Python objects, so every ``(Grid, NavFields)`` pair is flattened once:
cell layers into one array per layer (offset per layout), goal fields into one array (offset
per layout, then ``g * ny * nx``), per-goal, per-exit and per-hiding-place facts likewise.
Building a pool is the only place the simulator reads ``Grid``/``NavFields``.

The compiled stages take the arrays as one :class:`PoolArrays` (``LayoutPool.kernel_args``) and
read a layout's grid through :func:`_dims` (a :class:`Dims`), so none of them depends on an
argument order or a column number.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit
from scipy import ndimage

from asi_design.core.errors import SimulationError
from asi_design.sim._state import DIR_JUMP
from asi_design.world.grid import GOAL_HIDING, WALL_EXTERIOR, Grid, NavFields

__all__ = [
    "BIN_M",
    "EV_LOCK",
    "EV_PHASE",
    "F_EXTERIOR",
    "F_FLOOR",
    "F_LOCK",
    "F_NEAR_EXIT",
    "F_SHOOTER",
    "F_SIGHT",
    "F_SPAWN",
    "NEVER",
    "N_LF",
    "N_LI",
    "Dims",
    "LayoutPool",
    "PoolArrays",
    "World",
]

World = tuple[Grid, NavFields]

F_SHOOTER = 1  # cell flag bits
F_SIGHT = 2
F_EXTERIOR = 4
F_LOCK = 8  # the cell has a lock time: it blocks sight once that passes (only such cells read cell_lock)
F_NEAR_EXIT = 16  # an exit cell lies among the cell and its 8 neighbours (else a move within them can't evacuate)
F_FLOOR = 32  # an occupant may start here (walkable, inside, no exit, no hiding place): the floor-cell list's cells
F_SPAWN = 64  # the shooter may start here (spawn area, not blocked): the spawn-cell list's cells
F_STAIR = 128  # a stair flight's cell: a step onto it costs occupant_speed / stair_speed (P_STAIR_SLOW)
NEVER = np.float32(1e30)  # lock / protect time that never comes (no inf inside the kernel)

# Columns of LayoutPool.lay_i
# (LI_SP_R0 .. LI_SP_C1: the spawn area's bounding box in cells, inclusive; common draws sample in it)
# The occupant model's tables: LI_NPHASE navigation phases (fields of phase p at
# LI_FIELD_OFF + (p * G + g) * ny * nx); gates (exits, then doors) at LI_GATE_OFF; density bins
# of LI_BIN_K x LI_BIN_K cells, LI_NBY x LI_NBX of them (a ring of empty bins included) at LI_BIN_OFF; graph nodes at LI_NODE_OFF
# and their routes at LI_ROUTE_OFF + (p * G + g) * N + a; events at LI_EVENT_OFF.
(
    LI_NY,
    LI_NX,
    LI_CELL_OFF,
    LI_FIELD_OFF,
    LI_NGOALS,
    LI_GOAL_OFF,
    LI_NEXITS,
    LI_EXIT_OFF,
    LI_NHIDE,
    LI_HIDE_OFF,
    LI_SPAWN_OFF,
    LI_NSPAWN,
    LI_FLOOR_OFF,
    LI_NFLOOR,
    LI_NOCC,
    LI_SP_R0,
    LI_SP_C0,
    LI_SP_R1,
    LI_SP_C1,
    LI_NPHASE,
    LI_NGATES,
    LI_GATE_OFF,
    LI_BIN_K,
    LI_NBX,
    LI_NBY,
    LI_BIN_OFF,
    LI_NNODES,
    LI_NODE_OFF,
    LI_ROUTE_OFF,
    LI_NEVENTS,
    LI_EVENT_OFF,
    LI_NLEVELS,
    LI_LEVEL_OFF,
) = range(33)
N_LI = 33
# Columns of LayoutPool.level_i, one row per storey of a composed building (none on one storey):
# its slice of the layout's floor-cell list, the plan's occupants on it and the storeys below
# (cumulative), and its cells' bounding box (rows, columns, inclusive), where common draws sample.
# LV_DX_MM, LV_Z_MM: the storey's offset along x on the sheet and its elevation, in millimetres.
LV_FLOOR_LO, LV_FLOOR_HI, LV_OCC_END, LV_R0, LV_C0, LV_R1, LV_C1, LV_DX_MM, LV_Z_MM = range(9)
N_LV = 9
# Columns of LayoutPool.lay_f: cell size (m), grid origin (m), 1 / cell where that is exact (else 0)
LF_CELL, LF_X0, LF_Y0, LF_INV_CELL = range(4)
N_LF = 4

BIN_M = 0.5  # density bins are about this wide (m); the density window is 3 x 3 of them
EV_PHASE, EV_LOCK = 0, 1  # event kinds: doors close to occupants (next phase), a hiding place locks


class PoolArrays(NamedTuple):
    """The pool's arrays as the compiled kernel takes them: one argument, each array by name.

    numba compiles a NamedTuple of arrays exactly as a plain tuple, so naming the fields costs
    the compiled code nothing and frees every stage from knowing their order (the Simulator
    hands the kernel ``tuple()`` of it, which numba's dispatcher types faster; the kernel's entry
    points name it again). The fields are :class:`LayoutPool`'s arrays of the same names (see
    there for their dtypes).
    """

    lay_i: np.ndarray
    lay_f: np.ndarray
    cell_flags: np.ndarray
    cell_exit: np.ndarray
    cell_hide: np.ndarray
    cell_lock: np.ndarray
    cell_nearest: np.ndarray
    field_dir: np.ndarray
    field_dist: np.ndarray
    goal_kind: np.ndarray
    goal_target: np.ndarray
    hide_cap: np.ndarray
    hide_prot: np.ndarray
    spawn_cells: np.ndarray
    floor_cells: np.ndarray
    cell_gate: np.ndarray
    gate_width: np.ndarray
    bin_inv_area: np.ndarray
    cell_node: np.ndarray
    node_x: np.ndarray
    node_y: np.ndarray
    node_route: np.ndarray
    event_t: np.ndarray
    event_kind: np.ndarray
    hide_shut: np.ndarray
    cell_bin: np.ndarray
    cell_link: np.ndarray
    level_i: np.ndarray
    cell_well: np.ndarray


class Dims(NamedTuple):
    """One layout's grid as the kernel reads it (:func:`_dims`): sizes, offsets into the pool, metres.

    Attributes:
        ny, nx: rows and columns; ``n_cells`` their product.
        cell_off: offset of the layout's cells in the per-cell arrays.
        field_off: offset of its phase-0 goal fields in ``field_dir`` / ``field_dist``.
        n_goals: goals of its fields; ``goal_off`` their offset in ``goal_kind`` / ``goal_target``.
        hide_off: offset of its hiding places in ``hide_cap`` / ``hide_prot`` / ``hide_shut``.
        cell: cell size (m); ``x0``, ``y0`` the grid origin (m).
        inv_cell: ``1 / cell`` where multiplying by it is exact, else 0 (see ``_exact_inverse``).
    """

    ny: int
    nx: int
    cell_off: int
    field_off: int
    n_goals: int
    goal_off: int
    hide_off: int
    n_cells: int
    cell: float
    x0: float
    y0: float
    inv_cell: float


@njit(cache=True, _nrt=False, inline="always")
def _dims(pool, l):
    """Layout ``l``'s :class:`Dims`; inlined, so the fields a caller never reads are never loaded."""
    lay_i = pool.lay_i
    lay_f = pool.lay_f
    ny = lay_i[l, LI_NY]
    nx = lay_i[l, LI_NX]
    return Dims(
        ny,
        nx,
        lay_i[l, LI_CELL_OFF],
        lay_i[l, LI_FIELD_OFF],
        lay_i[l, LI_NGOALS],
        lay_i[l, LI_GOAL_OFF],
        lay_i[l, LI_HIDE_OFF],
        ny * nx,
        lay_f[l, LF_CELL],
        lay_f[l, LF_X0],
        lay_f[l, LF_Y0],
        lay_f[l, LF_INV_CELL],
    )


@dataclass(frozen=True, kw_only=True, eq=False)
class LayoutPool:
    """Flat arrays of L layouts; see the module docstring for the indexing scheme."""

    worlds: tuple[World, ...]
    lay_i: np.ndarray  # int64 (L, N_LI)
    lay_f: np.ndarray  # float64 (L, N_LF): cell, x0, y0, 1 / cell where that is exact (cell a power of two) else 0
    cell_flags: np.ndarray  # uint8
    cell_exit: np.ndarray  # int16, layout-local exit index or -1
    cell_hide: np.ndarray  # int16, layout-local hiding index or -1
    cell_lock: np.ndarray  # float32 seconds; NEVER when the cell never locks
    cell_nearest: np.ndarray  # int16 nearest goal or -1
    field_dir: np.ndarray  # int8 next-hop direction code (kernel DIR_SELF on goal cells, -1 out of reach)
    field_dist: np.ndarray  # float32 metres (1e30 where unreachable)
    goal_kind: np.ndarray  # int8
    goal_target: np.ndarray  # int16: exit index (exits, entrance) or hiding index
    exit_names: tuple[tuple[str, ...], ...]
    hiding_names: tuple[tuple[str, ...], ...]
    hide_cap: np.ndarray  # int32, -1 unlimited
    hide_prot: np.ndarray  # float32 seconds from which sheltered occupants are safe; NEVER if not protected
    spawn_cells: np.ndarray  # int32
    floor_cells: np.ndarray  # int32
    cell_gate: np.ndarray  # int16, layout-local gate (exit k, then door d at n_exits + d) or -1
    gate_width: np.ndarray  # float32 clear width (m) per gate
    bin_inv_area: np.ndarray  # float32 per density bin: 1 / walkable m2 of the 3 x 3 bins around it
    cell_node: np.ndarray  # int16 building-graph node per cell, -1 off the floor
    node_x: np.ndarray  # float32 representative point per node
    node_y: np.ndarray
    node_route: np.ndarray  # int16 next node per (phase, goal, node); -1 at the goal, -2 out of reach
    event_t: np.ndarray  # float32 event times per layout, ascending
    event_kind: np.ndarray  # int8 EV_PHASE / EV_LOCK
    hide_shut: np.ndarray  # float32 per hiding place: its lock time when a lock protects it, else NEVER
    cell_bin: np.ndarray  # int32 density bin (layout-local, ring included) of every cell
    cell_link: np.ndarray  # int32 layout-local cell a stair link leads to, -1 (DIR_JUMP's target)
    cell_well: np.ndarray  # int16 open stairwell (a building's stair index) of the cell, -1 (Grid.well)
    level_i: np.ndarray  # int64 (sum of storeys, N_LV): each storey's floor slice, occupants and box
    max_exits: int
    max_hiding: int
    max_gates: int
    max_bins: int

    @classmethod
    def build(cls, worlds: list[World] | tuple[World, ...]) -> LayoutPool:
        worlds = tuple(worlds)
        if not worlds:
            raise SimulationError("the simulator needs at least one world (Grid, NavFields)")
        lay_i = np.zeros((len(worlds), N_LI), np.int64)
        lay_f = np.zeros((len(worlds), N_LF), np.float64)
        parts: dict[str, list[np.ndarray]] = {
            k: []
            for k in (
                "flags",
                "exit",
                "hide",
                "lock",
                "nearest",
                "next",
                "dist",
                "gkind",
                "gtarget",
                "cap",
                "prot",
                "spawn",
                "floor",
                "gate",
                "gwidth",
                "binv",
                "node",
                "nx",
                "ny",
                "route",
                "evt",
                "evk",
                "shut",
                "cbin",
                "link",
                "levels",
                "well",
            )
        }
        sizes = dict.fromkeys(parts, 0)
        exit_names = []
        hiding_names = []
        for li, (grid, nav) in enumerate(worlds):
            where = grid.plan_name or f"world {li}"
            ny, nx = grid.shape
            n = ny * nx
            flags = (
                grid.blocks_shooter.astype(np.uint8) * F_SHOOTER
                | grid.blocks_sight.astype(np.uint8) * F_SIGHT
                | (grid.wall_kind == WALL_EXTERIOR).astype(np.uint8) * F_EXTERIOR
            )
            lock = (
                np.full(n, NEVER, np.float32)
                if grid.lock_time is None
                else np.where(np.isfinite(grid.lock_time), grid.lock_time, NEVER).astype(np.float32).ravel()
            )
            flags = (
                flags.ravel()
                | (lock < NEVER).astype(np.uint8) * F_LOCK
                | ndimage.binary_dilation(grid.exit_id >= 0, np.ones((3, 3), bool)).astype(np.uint8).ravel()
                * F_NEAR_EXIT
            )
            G = len(nav.goal_names)
            if nav.dist.shape != (G, ny, nx) or nav.next_hop.shape != (G, ny, nx):
                raise SimulationError(f"{where}: navigation fields do not match the grid shape")
            if nav.node_id is None or nav.node_next is None or nav.node_xy is None:
                raise SimulationError(
                    f"{where}: the navigation fields carry no building graph (make the world with "
                    "asi_design.world.build_world, or add it with world.building.with_building)"
                )
            gtarget = np.full(G, -1, np.int16)
            for g, gname in enumerate(nav.goal_names):
                names = grid.hiding_names if nav.goal_kind[g] == GOAL_HIDING else grid.exit_names
                if gname not in names:
                    raise SimulationError(f"{where}: navigation goal {gname!r} is not in the grid")
                gtarget[g] = names.index(gname)
            spawn_mask = grid.spawn.ravel() & ~grid.blocks_shooter.ravel()
            spawn = np.flatnonzero(spawn_mask).astype(np.int32)
            if spawn.size == 0:
                raise SimulationError(f"{where}: the shooter spawn area has no free cell")
            floor_mask = (~grid.blocks_occupants & grid.inside & (grid.exit_id < 0) & (grid.hiding_id < 0)).ravel()
            stair = np.zeros(n, bool) if grid.flight_id is None else grid.flight_id.ravel() >= 0
            floor_mask &= ~stair  # nobody starts on a stair
            if grid.sealed is not None:  # nobody stands in a shaft or a room without a door
                floor_mask &= ~grid.sealed.ravel()
            floor = np.flatnonzero(floor_mask).astype(np.int32)
            levels = _levels(grid, floor)
            if levels is not None:  # a building: the floor list storey by storey
                floor, levels = levels
            flags = (
                flags
                | floor_mask.astype(np.uint8) * F_FLOOR
                | spawn_mask.astype(np.uint8) * F_SPAWN
                | stair.astype(np.uint8) * F_STAIR
            )
            # the box of the spawn area as drawn, before elements block cells of it: variants that
            # block some spawn cells still sample the same candidates
            sp_rows, sp_cols = np.nonzero(grid.spawn)
            occ = grid.meta.get("occupant_count", 100) if isinstance(grid.meta, dict) else 100
            if floor.size == 0 and occ:
                raise SimulationError(f"{where}: no walkable floor to place occupants on")
            H = len(grid.hiding_names)
            cap = np.array(
                [(-1 if c is None or c < 0 else c) for c in grid.hiding_capacity]
                + [-1] * (H - len(grid.hiding_capacity)),
                np.int32,
            )
            prot = _protect_from(grid, H)
            gate, gwidth = _gates(grid)
            bin_k, nby, nbx, binv, cbin = _bins(grid)
            phases = [nav.phase(p) for p in range(nav.n_phases)]
            N = len(nav.node_names) if nav.node_names else int(nav.node_id.max()) + 1
            shut = np.where((prot > 0) & (prot < NEVER), prot, NEVER).astype(np.float32)
            evt, evk = _events(nav, shut)
            row = {
                LI_NY: ny,
                LI_NX: nx,
                LI_CELL_OFF: sizes["flags"],
                LI_FIELD_OFF: sizes["next"],
                LI_NGOALS: G,
                LI_GOAL_OFF: sizes["gkind"],
                LI_NEXITS: len(grid.exit_names),
                LI_EXIT_OFF: 0,
                LI_NHIDE: H,
                LI_HIDE_OFF: sizes["cap"],
                LI_SPAWN_OFF: sizes["spawn"],
                LI_NSPAWN: spawn.size,
                LI_FLOOR_OFF: sizes["floor"],
                LI_NFLOOR: floor.size,
                LI_NOCC: int(occ),
                LI_SP_R0: sp_rows.min(),
                LI_SP_C0: sp_cols.min(),
                LI_SP_R1: sp_rows.max(),
                LI_SP_C1: sp_cols.max(),
                LI_NPHASE: len(phases),
                LI_NGATES: len(gwidth),
                LI_GATE_OFF: sizes["gwidth"],
                LI_BIN_K: bin_k,
                LI_NBX: nbx,
                LI_NBY: nby,
                LI_BIN_OFF: sizes["binv"],
                LI_NNODES: N,
                LI_NODE_OFF: sizes["nx"],
                LI_ROUTE_OFF: sizes["route"],
                LI_NEVENTS: len(evt),
                LI_EVENT_OFF: sizes["evt"],
                LI_NLEVELS: 0 if levels is None else len(levels),
                LI_LEVEL_OFF: sizes["levels"] // N_LV,
            }
            for k, v in row.items():
                lay_i[li, k] = v
            lay_f[li, LF_CELL] = grid.cell
            lay_f[li, LF_X0] = grid.origin[0]
            lay_f[li, LF_Y0] = grid.origin[1]
            lay_f[li, LF_INV_CELL] = _exact_inverse(grid.cell)
            # one goal at a time: a temporary per goal per cell, never one per goal per cell for all goals
            dist = np.empty(len(phases) * G * n, np.float32)
            hops = np.empty(len(phases) * G * n, np.int8)
            for pi, ph in enumerate(phases):
                for g in range(G):
                    at = slice((pi * G + g) * n, (pi * G + g + 1) * n)
                    d = ph.dist[g].ravel()
                    dist[at] = np.where(np.isfinite(d), d, NEVER).astype(np.float32)
                    hops[at] = _hop_directions(ph.next_hop[g : g + 1], grid.link)
            link = np.full(n, -1, np.int32) if grid.link is None else grid.link.astype(np.int32).ravel()
            route = np.asarray(nav.node_next, np.int16)
            if route.shape != (len(phases), G, N):
                raise SimulationError(f"{where}: building-graph routes do not match the goals and nodes")
            for key, arr in (
                ("flags", flags),
                ("exit", grid.exit_id.astype(np.int16).ravel()),
                ("hide", grid.hiding_id.astype(np.int16).ravel()),
                ("lock", lock),
                ("nearest", nav.nearest.astype(np.int16).ravel()),
                ("next", hops),
                ("dist", dist),
                ("gkind", np.asarray(nav.goal_kind, np.int8)),
                ("gtarget", gtarget),
                ("cap", cap),
                ("prot", prot),
                ("spawn", spawn),
                ("floor", floor),
                ("gate", gate),
                ("gwidth", gwidth),
                ("binv", binv),
                ("cbin", cbin),
                ("node", nav.node_id.astype(np.int16).ravel()),
                ("nx", nav.node_xy[:, 0].astype(np.float32)),
                ("ny", nav.node_xy[:, 1].astype(np.float32)),
                ("route", route.ravel()),
                ("evt", evt),
                ("evk", evk),
                ("shut", shut),
                ("link", link),
                ("well", np.full(n, -1, np.int16) if grid.well is None else grid.well.astype(np.int16).ravel()),
                ("levels", np.zeros((0, N_LV), np.int64) if levels is None else levels),
            ):
                parts[key].append(arr)
                sizes[key] += arr.size
            exit_names.append(tuple(grid.exit_names))
            hiding_names.append(tuple(grid.hiding_names))

        def cat(key, dtype):
            arrs = parts[key]
            if not sizes[key]:
                return np.zeros(1, dtype)
            # the fields, allocated above for this pool alone, are not copied again for one layout
            whole = arrs[0] if len(arrs) == 1 and key in ("next", "dist") else np.concatenate(arrs)
            return np.ascontiguousarray(whole.astype(dtype, copy=False))

        return cls(
            worlds=worlds,
            lay_i=lay_i,
            lay_f=lay_f,
            cell_flags=cat("flags", np.uint8),
            cell_exit=cat("exit", np.int16),
            cell_hide=cat("hide", np.int16),
            cell_lock=cat("lock", np.float32),
            cell_nearest=cat("nearest", np.int16),
            field_dir=cat("next", np.int8),
            field_dist=cat("dist", np.float32),
            goal_kind=cat("gkind", np.int8),
            goal_target=cat("gtarget", np.int16),
            exit_names=tuple(exit_names),
            hiding_names=tuple(hiding_names),
            hide_cap=cat("cap", np.int32),
            hide_prot=cat("prot", np.float32),
            spawn_cells=cat("spawn", np.int32),
            floor_cells=cat("floor", np.int32),
            cell_gate=cat("gate", np.int16),
            gate_width=cat("gwidth", np.float32),
            bin_inv_area=cat("binv", np.float32),
            cell_node=cat("node", np.int16),
            node_x=cat("nx", np.float32),
            node_y=cat("ny", np.float32),
            node_route=cat("route", np.int16),
            event_t=cat("evt", np.float32),
            event_kind=cat("evk", np.int8),
            hide_shut=cat("shut", np.float32),
            cell_bin=cat("cbin", np.int32),
            cell_link=cat("link", np.int32),
            cell_well=cat("well", np.int16),
            level_i=np.ascontiguousarray(
                np.concatenate(parts["levels"]).astype(np.int64) if sizes["levels"] else np.zeros((1, N_LV), np.int64)
            ),
            max_exits=max(1, int(lay_i[:, LI_NEXITS].max())),
            max_hiding=max(1, int(lay_i[:, LI_NHIDE].max())),
            max_gates=max(1, int(lay_i[:, LI_NGATES].max())),
            max_bins=max(1, int((lay_i[:, LI_NBX] * lay_i[:, LI_NBY]).max())),
        )

    def kernel_args(self) -> PoolArrays:
        """The arrays the kernel reads, as the one argument every compiled stage takes."""
        return PoolArrays(**{name: getattr(self, name) for name in PoolArrays._fields})

    def default_occupants(self) -> np.ndarray:
        return self.lay_i[:, LI_NOCC].copy()


def _levels(grid: Grid, floor: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """A building's floor cells ordered storey by storey and its :data:`N_LV` columns per storey.

    Each storey gets the share of the plan's occupants its own plan asks for
    (``grid.meta["level_occupants"]``), so a run of another total keeps the proportions.
    ``None`` for a one-storey grid, whose floor list stays as it is.
    """
    if grid.level_id is None or not grid.level_names:
        return None
    lv = grid.level_id.ravel()[floor]
    order = np.argsort(lv, kind="stable")
    floor = floor[order]
    lv = lv[order]
    counts = list(grid.meta.get("level_occupants", ())) or [0] * len(grid.level_names)
    rows = []
    occ = 0
    for k in range(len(grid.level_names)):
        lo, hi = np.searchsorted(lv, k, "left"), np.searchsorted(lv, k, "right")
        occ += int(counts[k]) if hi > lo else 0
        cells = np.flatnonzero(grid.level_id.ravel() == k)
        r, c = np.divmod(cells, grid.nx) if len(cells) else (np.zeros(1, np.int64), np.zeros(1, np.int64))
        dx = grid.level_offset[k] if k < len(grid.level_offset) else 0.0
        z = grid.level_elevation[k] if k < len(grid.level_elevation) else 0.0
        rows.append([lo, hi, occ, r.min(), c.min(), r.max(), c.max(), round(dx * 1000), round(z * 1000)])
    return floor.astype(np.int32), np.asarray(rows, np.int64)


def _gates(grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """Per cell, the opening it belongs to (exit ``k`` is gate ``k``, door ``d`` gate ``n_exits + d``,
    then each stair flight's lower and upper end), and each gate's clear width; an opening without
    a known width gets its cells' extent. A flight end's width is stored negated (``_gate_ok``)."""
    E = len(grid.exit_names)
    gate = np.where(grid.exit_id >= 0, grid.exit_id, -1).astype(np.int16)
    widths = (
        [float(w) for w in grid.exit_width]
        if len(grid.exit_width) == E
        else [_extent(grid.exit_id == k, grid.cell) for k in range(E)]
    )
    if grid.door_id is not None and grid.door_names:
        door = grid.door_id
        gate = np.where((door >= 0) & (gate < 0), E + door, gate).astype(np.int16)
        D = len(grid.door_names)
        widths += (
            [float(w) for w in grid.door_width]
            if len(grid.door_width) == D
            else [_extent(door == d, grid.cell) for d in range(D)]
        )
    if grid.flight_end is not None and grid.flight_names:  # each flight's two ends, after the doors
        first = len(widths)
        ends = grid.flight_end
        gate = np.where((ends >= 0) & (gate < 0), first + ends, gate).astype(np.int16)
        for w in grid.flight_width:  # negated: the kernel applies the stair's capacity to these
            widths += [-float(w), -float(w)]
    return gate.ravel(), np.asarray(widths, np.float32)


def _extent(mask: np.ndarray, cell: float) -> float:
    rows, cols = np.nonzero(mask)
    if not len(rows):
        return cell
    return float(max(rows.max() - rows.min() + 1, cols.max() - cols.min() + 1) * cell)


def _bins(grid: Grid) -> tuple[int, int, int, np.ndarray, np.ndarray]:
    """Density bins of ``k x k`` cells (about :data:`BIN_M` wide), with a ring of empty bins around.

    Returns ``(k, rows, cols, 1 / window area, bin of every cell)``; rows and cols include the
    ring, so a bin's 3 x 3 window and the bin ahead of anyone on the floor are always in range
    (the kernel adds offsets, never divides or clips). A window's area counts walkable floor
    only (a door's bins are mostly wall), and never less than one bin, so a crowd squeezed
    against a wall reads as dense as it is.
    """
    k = max(1, int(round(BIN_M / grid.cell)))
    ny, nx = grid.shape
    nby, nbx = -(-ny // k) + 2, -(-nx // k) + 2
    walk = np.zeros((nby * k, nbx * k), np.float64)
    walk[k : k + ny, k : k + nx] = grid.walkable
    area = walk.reshape(nby, k, nbx, k).sum(axis=(1, 3)) * grid.cell**2
    window = ndimage.uniform_filter(area, size=3, mode="constant") * 9.0
    floor = (k * grid.cell) ** 2
    rows, cols = np.divmod(np.arange(ny * nx), nx)
    cell_bin = ((rows // k + 1) * nbx + cols // k + 1).astype(np.int32)
    return k, nby, nbx, (1.0 / np.maximum(window, floor)).astype(np.float32).ravel(), cell_bin


def _events(nav: NavFields, shut: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The layout's events in time order: doors closing to occupants (a new phase), hiding places locking."""
    ev = [(float(nav.phase(p).start), EV_PHASE) for p in range(1, nav.n_phases)]
    ev += [(float(t), EV_LOCK) for t in np.unique(shut[shut < NEVER])]
    ev.sort()
    return np.asarray([t for t, _ in ev], np.float32), np.asarray([k for _, k in ev], np.int8)


def _protect_from(grid: Grid, H: int) -> np.ndarray:
    """Per hiding place, the time from which its sheltered occupants cannot be harmed.

    ``hiding_protect_time`` when the grid has it (a locked room: its lock time), else "from the
    start" for every protected place; NEVER for the rest.
    """
    if len(grid.hiding_protect_time) == H:
        t = np.asarray(grid.hiding_protect_time, np.float64)
    else:
        flag = list(grid.hiding_protected) + [False] * (H - len(grid.hiding_protected))
        t = np.where(np.asarray(flag, bool), 0.0, np.inf)
    return np.where(np.isfinite(t), np.minimum(t, float(NEVER)), NEVER).astype(np.float32)


def _hop_directions(next_hop: np.ndarray, link: np.ndarray | None = None) -> np.ndarray:
    """``(G, ny, nx)`` next-hop cells as int8 direction codes ``(d_row + 1) * 3 + (d_col + 1)``.

    The walk graph joins 8-neighbours only, so a hop fits a byte: the table the occupants read
    every step shrinks fourfold and the kernel needs no division to find the hop's cell. The one
    exception is a stair link (a composed building's ``Grid.link``): a hop to the cell a link
    leads to is ``DIR_JUMP``.
    """
    G, ny, nx = next_hop.shape
    hop = next_hop.reshape(G, ny * nx).astype(np.int64)
    here = np.arange(ny * nx)[None, :]
    d_row = np.where(hop >= 0, hop // nx - here // nx, 0)
    d_col = np.where(hop >= 0, hop % nx - here % nx, 0)
    far = (np.abs(d_row) > 1) | (np.abs(d_col) > 1)
    jump = np.zeros_like(far)
    if link is not None:
        jump = far & (hop == link.reshape(1, -1).astype(np.int64)) & (hop >= 0)
    if (far & ~jump).any():
        raise SimulationError("navigation fields: a next hop is not a neighbouring cell")
    codes = np.where(hop >= 0, (d_row + 1) * 3 + (d_col + 1), -1)
    return np.where(jump, DIR_JUMP, codes).astype(np.int8).ravel()


def _exact_inverse(cell: float) -> float:
    """``1 / cell`` when multiplying by it gives exactly what dividing by ``cell`` does, else 0.

    That holds for powers of two (the default 0.25 m among them): the kernel then locates
    occupants with a multiply instead of a division on its hottest path, with identical results.
    """
    mantissa, _ = np.frexp(cell)
    return float(1.0 / cell) if cell > 0 and mantissa == 0.5 else 0.0
