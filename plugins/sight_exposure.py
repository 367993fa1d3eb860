"""Sight-exposure metrics: how much the shooter sees, so sight-limiting elements can be judged.

Wing walls, corridor bends and lockable rooms do most of their good by breaking lines of
sight, which harm and evacuation rates show only indirectly. The simulator measures sight
directly when ``SimConfig.track_exposure`` is on (see ``docs/plugins.md``, "Sight exposure");
these metrics read it from the run's record and are NaN (stored as missing) for runs simulated
without it. Batches turn tracking on unless the user turns it off, so every report has them.
"""

from __future__ import annotations

import math

from asi_design.runs.metrics import Metric, RunContext

__all__ = ["SIGHT_METRICS", "exposure_per_occupant_s", "exposure_s", "visible_area_m2"]


def exposure_s(ctx: RunContext) -> float:
    """Occupant-seconds in the shooter's view cone and line of sight (NaN when not tracked)."""
    value = ctx.record.exposure_s
    return math.nan if value is None else float(value)


def exposure_per_occupant_s(ctx: RunContext) -> float:
    """``exposure_s`` divided by the run's occupants (0 for an empty building; NaN when not tracked)."""
    value = ctx.record.exposure_per_occupant_s
    return math.nan if value is None else float(value)


def visible_area_m2(ctx: RunContext) -> float:
    """Mean floor area the shooter could see: the isovist of its view cone (NaN when not tracked)."""
    value = ctx.record.visible_area_m2
    return math.nan if value is None else float(value)


SIGHT_METRICS = (
    Metric(
        name="exposure_s",
        function=exposure_s,
        label="sight exposure",
        unit="occupant-s",
        digits=1,
        nonnegative=True,
        description="occupant-seconds unharmed occupants spent in the shooter's view cone and line of sight",
    ),
    Metric(
        name="exposure_per_occupant_s",
        function=exposure_per_occupant_s,
        label="sight exposure per occupant",
        unit="s",
        compare=False,
        nonnegative=True,
        description="sight exposure per occupant: seconds the average occupant was in the shooter's sight",
    ),
    Metric(
        name="visible_area_m2",
        function=visible_area_m2,
        label="visible area",
        unit="m2",
        compare=False,
        digits=1,
        nonnegative=True,
        description="mean area the shooter could see (isovist of its +-70 deg, 20 m view cone)",
    ),
)
