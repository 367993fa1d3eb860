"""Per-run metrics: the built-in columns of every run, and the metrics plugins add.

Every simulated run becomes one row of numbers in the run store (and so in ``runs.csv``,
``results.json`` and the reports). The built-in columns come straight from the episode record;
a plugin adds its own through the ``asi_design_metrics`` hook as :class:`Metric` objects, and
each is computed for every run of ``evaluate``, ``compare``, ``batch`` and ``study`` from a
:class:`RunContext`: the plan as simulated, its grid and navigation fields, the simulation
configuration and the record. So "occupants harmed within 30 m of the main entrance" is a
ten-line plugin, and it is summarised, compared and tested exactly like the built-in rates.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from asi_design.core.errors import AsiDesignError, PluginError, one_line
from asi_design.plugins.registry import PluginRegistry

if TYPE_CHECKING:  # annotations only: a plugin importing Metric must not load the simulator
    from asi_design.plan.floorplan import FloorPlan
    from asi_design.sim.config import SimConfig
    from asi_design.sim.records import EpisodeRecord
    from asi_design.world.grid import Grid, NavFields

__all__ = ["BUILTIN_COLUMNS", "METRICS", "Metric", "RunContext", "episode_metrics", "plugin_metrics", "run_metrics"]

BUILTIN_COLUMNS = (
    "evacuation_rate",
    "harm_rate",
    "sheltered_rate",
    "in_building_rate",
    "occupants",
    "evacuated",
    "harmed",
    "sheltered",
    "in_building",
    "reached_hiding",
    "time_to_first_harm",
    "evacuated_50_s",
    "evacuated_90_s",
    "duration",
    "steps",
    "end_reason",
    "total_reward",
    "exits_used",
    "hiding_outcomes",
)
"""Columns every run has, straight from its record (rates are fractions 0..1 of all occupants).

The four outcomes (``evacuated``, ``harmed``, ``sheltered``, ``in_building``; see
:data:`asi_design.sim.records.OUTCOMES`) add up to ``occupants`` in every run, as counts and as
rates. ``reached_hiding`` counts who reached a hiding place, harmed there later or not.
``duration`` is the incident's length in seconds, ``evacuated_50_s`` / ``evacuated_90_s`` the
seconds by which half / 90 % of the run's evacuees were out (empty without evacuees),
``end_reason`` what ended it, ``hiding_outcomes`` per hiding place ``{"sheltered": n, "harmed": n}``
(JSON in runs.csv)."""


@dataclass(frozen=True, kw_only=True)
class RunContext:
    """What a metric sees of one run.

    Attributes:
        plan: the plan as simulated, design elements applied (geometry in metres).
        grid, nav: its raster and navigation fields (distance to every goal from every cell).
        config: the simulation rules the run used.
        record: the run's :class:`~asi_design.sim.records.EpisodeRecord` (counts, harm positions
            and times, shooter trajectory, exit usage).
        variant: the variant's name; ``blocked_exits`` the exits closed in it.
    """

    plan: FloorPlan
    grid: Grid
    nav: NavFields
    config: SimConfig
    record: EpisodeRecord
    variant: str = ""
    blocked_exits: tuple[str, ...] = ()


@dataclass(frozen=True, kw_only=True)
class Metric:
    """A per-run number a plugin adds to every run's row, the reports and the statistics.

    Attributes:
        name: column name in runs.csv and key in results.json (``harmed_near_entrance``):
            lower case, digits and underscores, and none of :data:`BUILTIN_COLUMNS`.
        function: ``function(context) -> float`` over one :class:`RunContext`; must be
            deterministic. Return NaN where the metric does not apply to a run (it is then
            stored as missing, and a metric missing from any run is not reported).
        label: a short name for tables and axes (default: the name with spaces).
        description: one line for listings and report legends.
        unit: ``s``, ``m``, ``m2``, ``occupants``... or empty; shown with the label.
        compare: whether ``compare`` and ``batch`` test it (paired tests, or ANOVA and Tukey) like
            the rates.
        digits: decimals shown in tables.
        nonnegative: the quantity cannot be below zero (a time, a count, an area): its 95 % CI
            is then computed on the log scale so that it cannot either.
    """

    name: str
    function: Callable[[RunContext], float]
    label: str = ""
    description: str = ""
    unit: str = ""
    compare: bool = True
    digits: int = 2
    nonnegative: bool = False

    @property
    def title(self) -> str:
        """``label (unit)``, as tables head the metric's column."""
        label = self.label or self.name.replace("_", " ")
        return f"{label} ({self.unit})" if self.unit else label


def _accept(item: Any) -> tuple[str, Metric]:
    if isinstance(item, tuple) and len(item) in (2, 3, 4):
        item = Metric(name=item[0], function=item[1], **dict(zip(("description", "unit"), item[2:])))
    if not isinstance(item, Metric) or not callable(item.function) or not isinstance(item.name, str) or not item.name:
        raise AsiDesignError(f"{item!r} is not an asi_design.runs.Metric")
    if not item.name.replace("_", "a").isalnum() or not item.name[0].isalpha() or item.name != item.name.lower():
        raise AsiDesignError(f"metric name {item.name!r} must be lower case letters, digits and underscores")
    if item.name in BUILTIN_COLUMNS or item.name in ("variant", "run_index", "seed"):
        raise AsiDesignError(f"metric name {item.name!r} is a built-in column")
    return item.name, item


METRICS: PluginRegistry[Metric] = PluginRegistry("metric", hook="asi_design_metrics", kind="metric", accept=_accept)
"""Plugin metrics by name (the first-party plugin's sight-exposure metrics among them)."""


def plugin_metrics() -> tuple[Metric, ...]:
    """Every metric plugins provide, in the order their plugins loaded."""
    return tuple(m for _, m in METRICS.in_order())


def episode_metrics(r: EpisodeRecord) -> dict[str, Any]:
    """The built-in columns of one run (rates as fractions)."""
    return {
        "evacuation_rate": r.evacuation_rate,
        "harm_rate": r.harm_rate,
        "sheltered_rate": r.sheltered_rate,
        "in_building_rate": r.in_building_rate,
        "occupants": r.occupants,
        "evacuated": r.evacuated,
        "harmed": r.harmed,
        "sheltered": r.sheltered,
        "in_building": r.in_building,
        "reached_hiding": r.reached_hiding,
        "time_to_first_harm": r.time_to_first_harm,
        "evacuated_50_s": r.evacuated_by(0.5),
        "evacuated_90_s": r.evacuated_by(0.9),
        "duration": r.duration,
        "steps": r.steps,
        "end_reason": r.end_reason,
        "total_reward": r.total_reward,
        "exits_used": dict(r.exits_used),
        "hiding_outcomes": {
            h: {"sheltered": r.hiding_sheltered.get(h, 0), "harmed": r.hiding_harmed.get(h, 0)}
            for h in r.hiding_sheltered
        },
    }


def run_metrics(ctx: RunContext, metrics: tuple[Metric, ...] | None = None) -> dict[str, Any]:
    """The whole row of one run: the built-in columns, then every plugin metric.

    Raises:
        PluginError: a metric raised or returned something that is not a number: one line
            naming the metric and its plugin (``plugin 'kit' (asi-design-kit 0.1.0) metric
            'near_entrance' failed on run 3: ZeroDivisionError: division by zero``).
    """
    row = episode_metrics(ctx.record)
    for m in plugin_metrics() if metrics is None else metrics:
        try:
            value = m.function(ctx)
        except (Exception, SystemExit) as exc:  # a plugin calling sys.exit() must not end the command
            raise PluginError(f"{_who(m)} failed on run {ctx.record.run_index}: {one_line(exc)}") from exc
        row[m.name] = _number(m, value)
    return row


def _who(m: Metric) -> str:
    """The metric as errors name it; looked up only when one fails (a worker may have no plugins loaded)."""
    try:
        if m.name in METRICS:
            return METRICS.describe(m.name)
    except Exception:  # naming the culprit must not raise an error of its own
        pass
    return f"metric {m.name!r}"


def _number(m: Metric, value: Any) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or (not isinstance(value, (int, float)) and not hasattr(value, "__float__")):
        raise PluginError(f"{_who(m)} returned {type(value).__name__}, not a number")
    try:
        v = float(value)
    except (Exception, SystemExit) as exc:  # a numpy array of several values, a __float__ that raises
        raise PluginError(f"{_who(m)} returned {type(value).__name__}, not a number ({one_line(exc)})") from exc
    return v if math.isfinite(v) else None
