"""Sight-exposure metrics: how much the shooter sees, so sight-limiting elements can be judged.

Wing walls, corridor bends and lockable rooms do most of their good by breaking lines of
sight, which harm and evacuation rates show only indirectly. The simulator measures sight
directly when ``SimConfig.track_exposure`` is on (see ``docs/plugins.md``, "Sight exposure");
these metrics read it from an episode record (an :class:`asi_design.sim.EpisodeRecord` or its
stored dict) and are NaN for runs simulated without it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from asi_design.plugins import Metric

__all__ = ["SIGHT_METRICS", "exposure_s", "exposure_per_occupant_s", "visible_area_m2"]


def _field(record: Any, name: str) -> Any:
    return record.get(name) if isinstance(record, Mapping) else getattr(record, name, None)


def _number(value: Any) -> float:
    return math.nan if value is None else float(value)


def exposure_s(record: Any) -> float:
    """Occupant-seconds in the shooter's view cone and line of sight (NaN when not tracked)."""
    return _number(_field(record, "exposure_s"))


def exposure_per_occupant_s(record: Any) -> float:
    """``exposure_s`` divided by the episode's occupants (0 for an empty building)."""
    total = _field(record, "exposure_s")
    if total is None:
        return math.nan
    n = _field(record, "occupants") or 0
    return float(total) / n if n else 0.0


def visible_area_m2(record: Any) -> float:
    """Mean floor area the shooter could see: the isovist of its view cone (NaN when not tracked)."""
    return _number(_field(record, "visible_area_m2"))


SIGHT_METRICS = (
    Metric(name="exposure_s", function=exposure_s, unit="s",
           description="occupant-seconds unharmed occupants spent in the shooter's view cone and line of sight"),
    Metric(name="exposure_per_occupant_s", function=exposure_per_occupant_s, unit="s",
           description="sight exposure per occupant: seconds the average occupant was in the shooter's sight"),
    Metric(name="visible_area_m2", function=visible_area_m2, unit="m2",
           description="mean area the shooter could see (isovist of its +-70 deg, 20 m view cone)"),
)
