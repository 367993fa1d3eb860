"""The defaults every layer shares, each written once, with its valid range.

The raster, the world cache, the simulator's adapters, batches, the batch-file reader and the
command line all read these names instead of repeating the numbers, so changing a default (or
its bounds) changes it everywhere at once.
"""

from __future__ import annotations

import math
import os

from asi_design.core.errors import ConfigError

__all__ = [
    "ADAPT_STEPS_RANGE",
    "BLOCK",
    "CELL",
    "CELL_RANGE",
    "DOOR_FLOW",
    "EQUIVALENCE_MARGIN",
    "MAX_RUNS",
    "MAX_TRAJECTORIES",
    "PRECISION_MAX_RUNS",
    "RUNS",
    "SEED",
    "SLAB_LOSS_DB",
    "SMOKE",
    "SMOKE_ENV",
    "SPAWN_SIZE",
    "STAIR_BOUNDARY",
    "STAIR_FLOW",
    "STAIR_SPEED",
    "cell_problem",
    "check_cell",
    "smoke_cap",
]

CELL = 0.25
"""Grid cell size in metres: a 0.15 m wall still blocks, a 0.8 m door still opens, and the
power-of-two size lets the kernel locate cells by multiplication."""

CELL_RANGE = (0.05, 2.0)
"""Cell sizes accepted, in metres: finer grids of a real floor exhaust memory; coarser ones lose doors."""

RUNS = 100
"""Runs per variant, as in the reference study."""

MAX_RUNS = 1_000_000
"""Most runs per variant: beyond this a batch runs for days; split it instead."""

PRECISION_MAX_RUNS = 1_000
"""Most runs per variant ``--precision`` and ``--decide`` add before they stop short (``--max-runs``)."""

EQUIVALENCE_MARGIN = 2.0
"""Percentage points of harm or evacuation within which two designs count as equivalent (``--margin``):
a sixth of the reference office's harm rate, smaller than a design change worth building, and a
difference a few hundred paired runs can rule in or out (see docs/usage.md, "Verdicts")."""

MAX_TRAJECTORIES = 1_000
"""Most runs per variant whose occupants ``--trajectories`` records: a 100-occupant, 300 s run
is about 22 KB in the run store but 0.5 MB of PedPy text and 0.5 MB of memory while it runs."""

SEED = 0
"""Batch seed when none is given."""

BLOCK = 50
"""Runs per task of a batch: the unit of work, of resuming and of a worker's transaction."""

SPAWN_SIZE = 4.0
"""Side in metres of the shooter spawn square a plan gets when it names none: the reference
study's 4 m x 4 m square just inside the main entrance."""

DOOR_FLOW = 1.9
"""Persons per second per metre of clear width that a door or exit passes at most: the specific
flow of the bottleneck experiments (Seyfried, Passon, Steffen, Boltes, Rupprecht & Klingsch, *New
insights into pedestrian flow through bottlenecks*, Transportation Science 2009; Kretz, Grünebohm
& Schreckenberg, *Experimental study of pedestrian flow through a bottleneck*, J. Stat. Mech.
2006), about 1.9 persons/s through a 1 m door. The simulator's ``SimConfig.door_flow`` and the
building graph's door capacities read it; the SFPE handbook's design value (1.3 persons/s per
metre of effective width) is the cautious alternative, see docs/occupants.md."""

STAIR_FLOW = 1.01
"""Persons per second per metre of a stair's effective width (its clear width less
:data:`STAIR_BOUNDARY` each side) that a stair passes at most: the SFPE handbook's maximum specific
flow for a stair of 7 in risers and 11 in treads (Nelson & Mowrer, *Emergency movement*, SFPE
Handbook of Fire Protection Engineering, 3rd ed. 2002, table 3-14.5; Gwynne & Rosenbaum,
*Employing the hydraulic model in assessing emergency movement*, 5th ed. 2016). Bottleneck
experiments give no stair figure of their own, so the design value is the only one to hand."""

STAIR_BOUNDARY = 0.15
"""Metres of a stair's clear width, each side, that people do not use (SFPE's boundary layer
beside a wall; 0.09 m beside a handrail)."""

SLAB_LOSS_DB = 50.0
"""dB a shot loses through each floor slab between two storeys: the sound transmission class 50
that the IBC (2021, section 1206.2) asks of floor-ceiling assemblies between dwelling units; a
concrete office slab does as well or better, the low frequencies of a muzzle blast somewhat worse."""

STAIR_SPEED = 0.918
"""m/s along a stair's slope at low density: the SFPE hydraulic model's ``0.85 k`` with
``k = 1.08`` for the 7/11 stair (its speed ``S = k - 0.266 k D`` held at ``D = 0.54``
persons/m2); the density slow-down then applies as on the flat."""
ADAPT_STEPS_RANGE = (64, 50_000_000)
"""Training steps ``--adapt`` accepts: at least one 64-step rollout of one environment; at most
ten times what the shipped model was trained on from scratch (beyond that, train a model)."""


def cell_problem(cell: object) -> str | None:
    """Why ``cell`` is not a usable cell size (``None`` when it is), for callers with their own error type."""
    lo, hi = CELL_RANGE
    if isinstance(cell, bool) or not isinstance(cell, (int, float)) or not math.isfinite(cell):
        return f"expected a cell size in metres, got {cell!r}"
    if not lo <= cell <= hi:
        return f"expected a cell size within {lo:g}-{hi:g} m, got {cell:g}"
    return None


def check_cell(cell: object) -> float:
    """``cell`` as a float; :class:`ConfigError` when it is outside :data:`CELL_RANGE`."""
    problem = cell_problem(cell)
    if problem is not None:
        raise ConfigError(f"cell: {problem}")
    return float(cell)  # type: ignore[arg-type]


SMOKE_ENV = "ASI_DESIGN_SMOKE"
"""The environment setting that runs every command at smoke-test size (``ASI_DESIGN_SMOKE=1``):
the caps of :data:`SMOKE` cut what a command was asked for, so a documented command finishes in
seconds and writes the files it always writes, laid out as always, with numbers that mean
nothing. The docs test (``tests/docs/test_docs_run.py``) sets it; docs/usage.md, "Smoke-test
size", lists the caps. Read here and nowhere else (:func:`smoke_cap`)."""

SMOKE: dict[str, int] = {
    "runs": 4,
    "max_runs": 4,
    "steps": 2_048,
    "layouts": 4,
    "envs": 16,
    "jobs": 1,
    "time_cap": 60,
    "trials": 3,
}
"""What :data:`SMOKE_ENV` caps, and at what: ``runs`` per variant (``--runs``, a batch file's
``runs:``, ``simulate --runs``, the default of 100), ``max_runs`` (``--max-runs`` of ``--precision``
and ``--decide``, so they stop after one block of that many), training ``steps`` (``train --steps``,
``--adapt``; PPO still collects one whole rollout), generated training ``layouts`` and training
``envs`` (``train --layouts``, ``--n-envs``: a rollout of 16 x 64 steps), worker processes
(``jobs``: evaluate, compare, batch and study simulate in their own process, which changes no
number) and the incident, ``time_cap`` seconds (``SimConfig.time_cap`` of every variant those
commands and ``simulate`` run: 300 s are 3,000 steps of the kernel, whatever the run count), and
the ``trials`` of ``search`` (whose race's run counts take the ``runs`` cap)."""


def smoke_cap(what: str, value: int) -> int:
    """``value``, or :data:`SMOKE`'s cap for ``what`` when :data:`SMOKE_ENV` is set and the cap is smaller.

    The setting is on when it is any value but empty or ``0``.
    """
    if os.environ.get(SMOKE_ENV, "").strip() in ("", "0"):
        return value
    return min(value, SMOKE[what])
