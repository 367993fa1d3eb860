"""What a plan's world will cost in memory, estimated before anything is rasterised (issue 32).

The plan's size check counts metres; what runs out is memory, and that grows with the cells at
``--cell``, the goals (exits and hiding places, one distance and next-hop field each, per door
phase) and the processes that each build their own world. :func:`estimate` reads only the
plan's outline and counts, so it answers in microseconds even for a plan whose rasterising
would take minutes and more memory than the machine has; :func:`check_cost` refuses such a plan
with one line (exit 2) that gives the estimate, the budget and the way out.

The model, per process (every figure measured with ``ru_maxrss`` in a fresh process on the
synthetic offices of ``benchmarks/bench_raster.py`` and on empty squares, ``tests/world/test_cost.py``
checks it within 30 %):

- **raster + walk graph**: :data:`GRAPH_BYTES` per cell of floor (outline area / cell^2). The
  walk graph dominates: eight neighbours per cell, their int64 source and target ids and float64
  lengths, concatenated, then the CSR matrix. ``validate`` stops here (its design check solves
  no field).
- **navigation fields**: :data:`FIELD_BYTES` per cell of the frame, per goal, per phase
  (``dist`` float32 and ``next_hop`` int32 of :class:`~asi_design.world.grid.NavFields`).
- **layout pool** (simulating commands): :data:`POOL_BYTES` per cell plus
  :data:`POOL_GOAL_BYTES` per cell per goal per phase (the int8 directions and float32
  distances it keeps; the pool derives them one goal at a time, so the int64 temporaries of
  the derivation count once, in :data:`POOL_BYTES`, not once per goal). Measured with
  ``tracemalloc`` by ``tests/world/test_cost.py``.
- **environments** (simulating commands): :data:`ENV_BYTES` each plus :data:`OCCUPANT_BYTES`
  per occupant (state, harm points, trajectories of the replay), for the environments each
  process simulates at once (a block of runs, at most 320: the batch size). From the arrays'
  sizes, not measured.

The default budget is :data:`BUDGET_SHARE` of the memory available when the command starts
(``MemAvailable`` in ``/proc/meminfo``; elsewhere the free physical pages), so a command that
passes leaves the rest of the machine room; ``--memory-limit`` sets it instead.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass

from asi_design.core.defaults import CELL
from asi_design.core.errors import ConfigError, PlanTooLargeError
from asi_design.plan.floorplan import FloorPlan

__all__ = [
    "BUDGET_SHARE",
    "ENV_BYTES",
    "FIELD_BYTES",
    "GRAPH_BYTES",
    "OCCUPANT_BYTES",
    "POOL_BYTES",
    "POOL_GOAL_BYTES",
    "Budget",
    "Cost",
    "check_cost",
    "estimate",
    "format_bytes",
    "memory_available",
    "memory_budget",
    "parse_memory",
]

GRAPH_BYTES = 600.0
"""Peak bytes per floor cell of rasterising and building the walk graph (measured: 525-625)."""
FIELD_BYTES = 6.6
"""Bytes per frame cell per goal per phase the navigation fields add (measured fit; 8 allocated
on a frame whose wall and outside cells the solve never touches)."""
POOL_BYTES = 72.0
"""Per cell: about 32 bytes the pool keeps (flags, exits, locks, bins, nodes...) and 40 of one goal's temporaries."""
POOL_GOAL_BYTES = 5.0
"""Per cell per goal per phase: an int8 direction and a float32 distance."""
ENV_BYTES = 256 * 1024
OCCUPANT_BYTES = 64.0
BUDGET_SHARE = 0.5
"""The share of the memory available a command may plan to use by default."""


@dataclass(frozen=True, kw_only=True)
class Cost:
    """The estimated peak memory of one plan at one cell size, in bytes, by part.

    Attributes:
        cells: cells of the frame (outline bounds plus a one-cell margin), ``ny * nx``.
        floor_cells: outline area over cell area: the cells the walk graph may hold.
        goals: exits and hiding places, one field each.
        phases: the field sets (1 + the distinct times at which doors close to occupants).
        processes: how many processes each build the world (``--jobs``).
        raster_graph: rasterising and the walk graph, per process.
        fields: the navigation fields, per process (0 when only checked).
        pool: the simulator's layout pool, per process (0 when only checked).
        envs: the simulator's environments, all processes together.
        total: the whole estimate.
    """

    cell: float
    shape: tuple[int, int]
    cells: int
    floor_cells: int
    goals: int
    phases: int
    processes: int
    raster_graph: int
    fields: int
    pool: int
    envs: int
    total: int


@dataclass(frozen=True, kw_only=True)
class Budget:
    """How much memory a command may plan to use, and where the figure came from (for the message)."""

    bytes: int
    source: str


def estimate(plan: FloorPlan, *, cell: float = CELL, fields: bool = True, envs: int = 0, jobs: int = 1) -> Cost:
    """The peak memory ``plan``'s world would take at ``cell``, from its outline and counts alone.

    Args:
        plan: the plan as read (elements need not be applied).
        cell: the grid cell size in metres.
        fields: whether the navigation fields (and, with ``envs``, the layout pool) are solved;
            ``validate``'s design check stops at the walk graph.
        envs: environments each process simulates at once (0: nothing simulated).
        jobs: processes that each build their own copy of the world and simulate their own envs.
    """
    cell = float(cell)
    minx, miny, maxx, maxy = plan.outline.bounds
    nx = int(math.ceil((maxx - minx) / cell)) + 2
    ny = int(math.ceil((maxy - miny) / cell)) + 2
    cells = nx * ny
    floor_cells = int(plan.outline.area / (cell * cell))
    goals = len(plan.exits) + len(plan.hiding_places)
    closing = {float(o.active_after) for o in plan.obstacles if o.blocks_occupants and o.active_after > 0}
    phases = 1 + len(closing)
    processes = max(1, int(jobs))
    raster_graph = int(GRAPH_BYTES * floor_cells)
    field_bytes = int(FIELD_BYTES * cells * goals * phases) if fields else 0
    pool = int(cells * (POOL_BYTES + POOL_GOAL_BYTES * goals * phases)) if fields and envs else 0
    env_bytes = int(envs * (ENV_BYTES + OCCUPANT_BYTES * plan.occupant_count))
    total = processes * (raster_graph + field_bytes + pool + env_bytes)
    return Cost(
        cell=cell,
        shape=(ny, nx),
        cells=cells,
        floor_cells=floor_cells,
        goals=goals,
        phases=phases,
        processes=processes,
        raster_graph=raster_graph,
        fields=field_bytes,
        pool=pool,
        envs=env_bytes,
        total=total,
    )


def memory_available() -> int | None:
    """Bytes of memory available to a new allocation now, or ``None`` where nothing says."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):
        return None


def memory_budget(limit: int | None = None) -> Budget | None:
    """``limit`` (``--memory-limit``) when given, else :data:`BUDGET_SHARE` of :func:`memory_available`.

    ``None`` when no limit is given and the machine does not say what is available: then no
    plan is refused for its size.
    """
    if limit is not None:
        return Budget(bytes=int(limit), source="--memory-limit")
    avail = memory_available()
    if avail is None:
        return None
    return Budget(
        bytes=int(avail * BUDGET_SHARE),
        source=f"{BUDGET_SHARE:.0%} of the {format_bytes(avail)} available",
    )


_UNITS = {"": 2**20, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}


def parse_memory(text: str) -> int:
    """``--memory-limit``: ``2GB``, ``500MB``, ``1.5G``, ``800k`` (binary units) or a plain number of MiB, as bytes.

    Raises:
        ConfigError: not a positive size.
    """
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*([KMGT]?)(?:i?B)?\s*", str(text), flags=re.IGNORECASE)
    if not m or float(m.group(1)) <= 0:
        raise ConfigError(f"expected a memory size such as 2GB, 500MB or a number of MiB, got {text!r}")
    return int(float(m.group(1)) * _UNITS[m.group(2).upper()])


def format_bytes(n: float) -> str:
    """``1.9 GB``, ``350 MB``: binary units, two or three significant figures."""
    for unit, size in (("TB", 2**40), ("GB", 2**30), ("MB", 2**20), ("kB", 2**10)):
        if n >= size:
            v = n / size
            return f"{v:.1f} {unit}" if v < 10 else f"{v:.0f} {unit}"
    return f"{int(n)} B"


def check_cost(
    plan: FloorPlan,
    *,
    cell: float = CELL,
    fields: bool = True,
    envs: int = 0,
    jobs: int = 1,
    limit: int | None = None,
) -> Cost:
    """:func:`estimate`, refused with one line when it exceeds :func:`memory_budget` (``limit``).

    Returns:
        The estimate, when it fits (or nothing says what the machine has).

    Raises:
        PlanTooLargeError: the estimate, the budget and the way out (a coarser ``--cell``, one
            storey, fewer ``--jobs``, a larger ``--memory-limit``); exit 2.
    """
    cost = estimate(plan, cell=cell, fields=fields, envs=envs, jobs=jobs)
    budget = memory_budget(limit)
    if budget is None or cost.total <= budget.bytes:
        return cost
    ny, nx = cost.shape
    coarser = min(1.0, cost.cell * 2)
    ways = [f"a coarser --cell ({coarser:g} needs about a quarter)" if cost.cell < 1.0 else None]
    if plan.storeys > 1:
        ways.append("one storey (--storey)")
    if cost.processes > 1:
        ways.append(f"fewer --jobs (each of the {cost.processes} processes builds its own world)")
    ways.append("a larger --memory-limit")
    parts = f"{nx:,} x {ny:,} cells at --cell {cost.cell:g}"
    if fields:
        parts += f", {cost.goals} goal(s) x {cost.phases} phase(s)"
    if envs:
        parts += f", {envs} environments"
    if cost.processes > 1:
        parts += f", {cost.processes} processes"
    raise PlanTooLargeError(
        f"too large for this machine: estimated peak memory {format_bytes(cost.total)} ({parts}) "
        f"exceeds the budget of {format_bytes(budget.bytes)} ({budget.source}); use " + ", ".join(w for w in ways if w),
        path=plan.source,
    )
