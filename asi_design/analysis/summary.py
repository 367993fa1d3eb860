"""The numbers of a report: per-variant summaries, comparisons and the tables that show them.

Everything here reads the :class:`~asi_design.runs.store.RunStore`, never the simulator, so a
report of a resumed or a cluster batch is the same as of one run in a single go. Rates are in
percent, as the reference study reports them (the store keeps fractions); the ANOVA and Tukey
tests run on the percentages, which changes no F or p value. Plugin metrics (see
:mod:`asi_design.runs.metrics`) are summarised, compared and tabled like the rates, in their
own units.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from asi_design.analysis import stats as st
from asi_design.analysis.intervals import NONNEGATIVE, RATE_BOUNDS, Bounds, bounded_summary, clip_interval
from asi_design.runs.metrics import BUILTIN_COLUMNS, METRICS, Metric
from asi_design.runs.variant import Batch, Variant
from asi_design.sim.config import SimConfig
from asi_design.sim.records import OUTCOMES, EpisodeRecord

if TYPE_CHECKING:  # annotations only
    from asi_design.analysis.document import Doc

__all__ = [
    "COUNTS",
    "OUTCOME_RATES",
    "RATES",
    "STOREY_OUTCOMES",
    "TIMES",
    "VariantRuns",
    "by_storey",
    "common_runs",
    "compare",
    "compared_metrics",
    "extra_metrics",
    "fmt_ci",
    "fmt_pm",
    "incident_limit_s",
    "load_runs",
    "metric_bounds",
    "metric_kind",
    "metric_label",
    "outcome_lines",
    "shared_values",
    "summarise",
    "summary_from_dict",
    "summary_table",
    "tukey_table",
]

#: Rate metrics reported, with their labels: the four outcomes every occupant ends a run in.
RATES = {
    "evacuation_rate": "evacuation rate",
    "harm_rate": "harm rate",
    "sheltered_rate": "sheltered rate",
    "in_building_rate": "in-building rate",
}
#: Each rate's outcome (a key of :data:`asi_design.sim.records.OUTCOMES`).
OUTCOME_RATES = {
    "evacuation_rate": "evacuated",
    "harm_rate": "harmed",
    "sheltered_rate": "sheltered",
    "in_building_rate": "in_building",
}
#: Per-run times summarised over the runs that have them (seconds).
TIMES = {
    "time_to_first_harm": "time to first harm",
    "evacuated_50_s": "50 % of evacuees out",
    "evacuated_90_s": "90 % of evacuees out",
    "duration": "incident length",
}
#: Per-run counts of occupants (``exits_used``: the evacuees through one exit), each within 0 and
#: the run's occupants.
COUNTS = ("occupants", "evacuated", "harmed", "sheltered", "in_building", "reached_hiding", "exits_used")


def outcome_lines() -> list[str]:
    """One line per outcome state, as every report defines them."""
    return [f"**{k.replace('_', ' ')}**: {v}." for k, v in OUTCOMES.items()]


def metric_kind(name: str) -> str | None:
    """How a metric's CI is bounded: ``rate`` (0-100 %), ``nonnegative`` or ``None`` (see :mod:`.intervals`).

    Needs only the name, so a time gets the bound every time has (0); :func:`metric_bounds`
    adds its upper bound, the variant's incident limit.
    """
    if name in RATES:
        return "rate"
    if name in TIMES:
        return "nonnegative"
    m = dict(METRICS.items()).get(name)
    return "nonnegative" if m is not None and m.nonnegative else None


def incident_limit_s(sim: SimConfig) -> float:
    """The longest an incident can last under ``sim``, in seconds: the time cap or the armed
    response, whichever comes first, on the step grid as the simulator counts it (so that no
    stored ``duration`` exceeds it by round-off)."""
    steps = sim.cap_steps if sim.response_steps is None else min(sim.cap_steps, sim.response_steps)
    return round(max(1, steps) * sim.dt, 9)


def metric_bounds(name: str, vr: VariantRuns) -> Bounds | None:
    """The range a metric's per-run values, and so its mean and CI, lie in for ``vr``'s runs.

    Rates 0-100 (percent); the times of :data:`TIMES` 0 to :func:`incident_limit_s` of the
    variant's configuration (nothing happens after an incident ends); the counts of
    :data:`COUNTS` 0 to the most occupants a run had; a plugin metric that cannot be negative
    0 and up; anything else ``None`` (no bound: the t interval).
    """
    if name in RATES:
        return RATE_BOUNDS
    if name in TIMES:
        return Bounds(0.0, incident_limit_s(vr.variant.sim))
    if name in COUNTS:
        return Bounds(0.0, float(max((m["occupants"] for m in vr.metrics), default=0)))
    return NONNEGATIVE if metric_kind(name) == "nonnegative" else None


@dataclass(frozen=True, kw_only=True, eq=False)
class VariantRuns:
    """One variant's stored runs: per-run metrics always, full episode records when loaded."""

    variant: Variant
    seed: int
    metrics: list[dict[str, Any]]
    records: list[EpisodeRecord] | None = None
    run_indices: list[int] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.variant.name

    @property
    def n(self) -> int:
        return len(self.metrics)

    def pct(self, metric: str) -> np.ndarray:
        """A rate metric per run, in percent."""
        return np.array([m[metric] * 100.0 for m in self.metrics], float)

    def values(self, metric: str) -> np.ndarray:
        """A metric per run in its own unit (plugin metrics: occupant-seconds, metres...)."""
        return np.array([m[metric] for m in self.metrics], float)

    def has(self, metric: str) -> bool:
        """Whether every run carries ``metric`` (sight metrics need ``track_exposure``; NaN is stored as missing)."""
        return bool(self.metrics) and all(m.get(metric) is not None for m in self.metrics)

    def first_harm(self) -> np.ndarray:
        return self.present("time_to_first_harm")

    def present(self, metric: str) -> np.ndarray:
        """A metric over the runs that have it (time to first harm: the runs with harm)."""
        return np.array([m[metric] for m in self.metrics if m.get(metric) is not None], float)


def common_runs(runs: Sequence[VariantRuns]) -> list[list[int]]:
    """Per variant, the positions of the runs every variant has (paired by run index, in run order)."""
    indices = [vr.run_indices or list(range(vr.n)) for vr in runs]
    shared = set(indices[0]).intersection(*indices[1:]) if indices else set()
    return [[k for k, i in enumerate(idx) if i in shared] for idx in indices]


def shared_values(a: VariantRuns, b: VariantRuns, metric: str) -> tuple[np.ndarray, np.ndarray]:
    """Both variants' ``metric`` (rates in percent) over the run indices they share, in run order:
    the pairs of a paired comparison, also where ``--decide`` stopped one variant early."""
    ka, kb = common_runs([a, b])
    return metric_values(a, metric)[ka], metric_values(b, metric)[kb]


def load_runs(batch: Batch, store, *, records: bool | Sequence[str] = True) -> list[VariantRuns]:
    """Every variant's runs from the store, in batch order (only runs below ``batch.runs``).

    Args:
        records: decode full episode records (trajectories, harm positions) for every variant,
            none, or the named ones; figures need them, tables do not.
    """
    out = []
    for v in batch.variants:
        full = records is True or (not isinstance(records, bool) and v.name in records)
        rows = [r for r in store.runs(v.name, records=full) if r["run_index"] < batch.runs]
        out.append(
            VariantRuns(
                variant=v,
                seed=batch.variant_seed(v.name),
                metrics=[r["metrics"] for r in rows],
                records=[EpisodeRecord.from_dict(r["record"]) for r in rows] if full else None,
                run_indices=[r["run_index"] for r in rows],
            )
        )
    return out


def extra_metrics(runs: Sequence[VariantRuns]) -> list[Metric]:
    """The plugin metrics every run of ``runs`` carries, in plugin order.

    Read from the stored rows, not only the registry: a metric whose plugin is gone since the
    runs were made is still reported (under its name), and one added since is not.
    """
    if not runs or not all(vr.n for vr in runs):
        return []
    stored = [k for k in runs[0].metrics[0] if k not in BUILTIN_COLUMNS]
    known = dict(METRICS.in_order())
    order = [n for n in known if n in stored] + sorted(n for n in stored if n not in known)
    return [known.get(n) or Metric(name=n, function=_unknown) for n in order if all(vr.has(n) for vr in runs)]


def _unknown(ctx: Any) -> float:  # pragma: no cover - stands in for a metric whose plugin is gone
    return math.nan


def metric_label(name: str) -> str:
    """How tables and figures name a metric: ``evacuation rate``, ``sight exposure (occupant-s)``."""
    if name in RATES:
        return RATES[name]
    m = dict(METRICS.items()).get(name)
    return m.title if m is not None else name.replace("_", " ")


def compared_metrics(runs: Sequence[VariantRuns]) -> tuple[str, ...]:
    """The metrics a comparison tests: the four outcome rates, then every compared plugin metric all runs have."""
    return tuple(RATES) + tuple(m.name for m in extra_metrics(runs) if m.compare)


def metric_values(vr: VariantRuns, name: str) -> np.ndarray:
    """A metric's per-run values as reported: rates in percent, plugin metrics in their unit."""
    return vr.pct(name) if name in RATES else vr.values(name)


def tukey_table(doc: Doc, pairs: Sequence[Mapping[str, Any]]) -> None:
    """Tukey HSD pairs (as :func:`compare` lists them) as one report table."""
    doc.table(
        ["a", "b", "mean(b) − mean(a)", "95 % CI", "p adj", "differ"],
        [
            [
                t["a"],
                t["b"],
                f"{t['mean_diff']:+.2f}",
                f"[{t['ci95'][0]:.2f}, {t['ci95'][1]:.2f}]",
                st.format_p(t["p_adj"]).replace("p ", ""),
                "yes" if t["reject"] else "no",
            ]
            for t in pairs
        ],
    )


def summary_of(values, kind: str | None = None, *, bounds: tuple[float, float] | None = None) -> st.Summary:
    """Mean, SD and 95 % CI, the CI kept within the quantity's range: ``kind`` (see
    :func:`metric_kind`) or ``bounds`` (see :func:`metric_bounds`)."""
    return bounded_summary(values, kind=kind, bounds=bounds)


def summary_from_dict(d: Mapping[str, Any]) -> st.Summary:
    """A stored ``{n, mean, sd, ci95}`` (``None`` for a missing SD or CI) back as the summary figures draw."""
    lo, hi = d["ci95"]
    nan = math.nan
    return st.Summary(
        n=d["n"],
        mean=d["mean"],
        sd=nan if d["sd"] is None else d["sd"],
        ci_low=nan if lo is None else lo,
        ci_high=nan if hi is None else hi,
        min=nan,
        max=nan,
    )


def _summary(values, kind: str | None = None, *, bounds: tuple[float, float] | None = None) -> dict[str, Any]:
    s = summary_of(values, kind, bounds=bounds)
    return {"n": s.n, "mean": s.mean, "sd": s.sd, "ci95": [s.ci_low, s.ci_high], "min": s.min, "max": s.max}


def summarise(vr: VariantRuns) -> dict[str, Any]:
    """Per-metric summaries (rates in percent, plugin metrics in ``units``), the four outcomes'
    counts, times (first harm, 50 % and 90 % evacuated, incident length), exit usage, per-hiding-place
    outcomes and end reasons of one variant."""
    ms = vr.metrics
    out: dict[str, Any] = {"runs": len(ms)}
    if not ms:
        return out
    extra = extra_metrics([vr])
    out["metrics"] = {m: _summary(vr.pct(m), "rate") for m in RATES} | {
        m.name: _summary(vr.values(m.name), metric_kind(m.name)) for m in extra
    }
    out["units"] = dict.fromkeys(RATES, "%") | {m.name: m.unit for m in extra}
    out["outcomes_per_run"] = {o: float(np.mean([m[o] for m in ms])) for o in OUTCOMES}
    out["occupants_per_run"] = float(np.mean([m["occupants"] for m in ms]))
    fh = vr.first_harm()
    times = metric_bounds("duration", vr)  # every time lies within the incident: 0 to its limit
    out["time_to_first_harm"] = {"runs_with_harm": int(fh.size), **(_summary(fh, bounds=times) if fh.size else {})}
    for key, name in (("evacuated_50_s", "evacuated_50_s"), ("evacuated_90_s", "evacuated_90_s")):
        t = vr.present(key)
        out[name] = {"runs_with_evacuees": int(t.size), **(_summary(t, bounds=times) if t.size else {})}
    names = list(ms[0].get("exits_used", {}))
    out["exits_used"] = {
        n: {
            "mean_per_run": float(np.mean([m["exits_used"].get(n, 0) for m in ms])),
            "total": int(sum(m["exits_used"].get(n, 0) for m in ms)),
        }
        for n in names
    }
    hiding = list(ms[0].get("hiding_outcomes", {}))
    out["hiding_places"] = {
        h: {k: float(np.mean([m["hiding_outcomes"][h][k] for m in ms])) for k in ("sheltered", "harmed")}
        for h in hiding
    }
    out["end_reasons"] = dict(sorted(Counter(m["end_reason"] for m in ms).items()))
    out["duration_s"] = _summary([m["duration"] for m in ms], bounds=times)
    return out


def compare(
    groups: Mapping[str, Sequence[float]],
    *,
    tukey: bool = True,
    study_rounding: bool = True,
    bounds: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """One-way ANOVA (F, p, partial eta squared, f, d = 2 f) and Tukey HSD, as plain data.

    ``study_rounding`` (the exits study, set beside the paper) prints the reference study's d,
    from eta squared rounded to 3 decimals, and stores that d as ``d_printed``; ``False``
    (compare and batch) prints d from the unrounded eta squared, the stored ``d``. Either way
    every printed figure is a stored one. ``tukey=False`` leaves Tukey HSD out (it takes
    milliseconds, even for the 231 pairs of 22 groups). ``bounds``: the range a difference of
    two groups' means can take (rates in percent: -100..100); Tukey's intervals are cut to it,
    which keeps their simultaneous coverage (:mod:`asi_design.analysis.intervals`).
    """
    a = st.one_way_anova(groups)
    out: dict[str, Any] = {
        "F": a.F,
        "p": a.p,
        "df": [a.df_between, a.df_within],
        "eta_p2": a.eta_p2,
        "cohens_f": a.cohens_f,
        "d": a.d,
        "text": st.format_anova(a, study_rounding=study_rounding),
    }
    if study_rounding and not math.isnan(a.eta_p2):
        out["d_printed"] = st.effect_from_eta(round(a.eta_p2, st.STUDY_ETA_DECIMALS))[1]
    if tukey and all(len(v) >= 2 for v in groups.values()):
        out["tukey"] = [
            {
                "a": t.a,
                "b": t.b,
                "mean_diff": t.mean_diff,
                "p_adj": t.p_adj,
                "ci95": list(clip_interval(t.ci_low, t.ci_high, bounds, estimate=t.mean_diff)),
                "reject": t.reject,
            }
            for t in st.tukey_hsd(groups)
        ]
    return out


def fmt_pm(s: Mapping[str, Any] | st.Summary, digits: int = 2) -> str:
    """``44.99 ± 6.81`` (mean ± SD), the study's Table 2 style."""
    mean = s["mean"] if isinstance(s, Mapping) else s.mean
    sd = s["sd"] if isinstance(s, Mapping) else s.sd
    sd_txt = "–" if sd is None or (isinstance(sd, float) and math.isnan(sd)) else f"{sd:.{digits}f}"
    return f"{mean:.{digits}f} ± {sd_txt}"


def fmt_ci(s: Mapping[str, Any], digits: int = 2) -> str:
    """``[43.64, 46.34]``, or ``–`` when there is no interval (one run)."""
    lo, hi = s["ci95"]
    if lo is None or (isinstance(lo, float) and math.isnan(lo)):
        return "–"
    return f"[{lo:.{digits}f}, {hi:.{digits}f}]"


def summary_table(runs: Sequence[VariantRuns], *, sort: bool = False) -> tuple[list[str], list[list[str]]]:
    """Headers and rows: variant, runs, evacuation / harm mean ± SD and 95 % CI, sheltered and
    in-building mean ± SD, then each compared plugin metric (mean ± SD) that every run has."""
    order = list(runs)
    if sort:
        order.sort(key=lambda vr: -float(vr.pct("evacuation_rate").mean()) if vr.n else 0.0)
    headers = [
        "variant",
        "runs",
        "evacuation % (M ± SD)",
        "95 % CI",
        "harm % (M ± SD)",
        "95 % CI",
        "sheltered % (M ± SD)",
        "in building % (M ± SD)",
    ]
    extra = [m for m in extra_metrics(order) if m.compare]
    headers += [f"{m.label or m.name.replace('_', ' ')}{', ' + m.unit if m.unit else ''} (M ± SD)" for m in extra]
    rows = []
    for vr in order:
        s = summarise(vr)
        if not vr.n:
            rows.append([vr.name, "0"] + ["–"] * (len(headers) - 2))
            continue
        m = s["metrics"]
        rows.append(
            [
                vr.name,
                str(s["runs"]),
                fmt_pm(m["evacuation_rate"]),
                fmt_ci(m["evacuation_rate"]),
                fmt_pm(m["harm_rate"]),
                fmt_ci(m["harm_rate"]),
                fmt_pm(m["sheltered_rate"]),
                fmt_pm(m["in_building_rate"]),
            ]
            + [fmt_pm(m[x.name], x.digits) for x in extra]
        )
    return headers, rows


STOREY_OUTCOMES = ("evacuated", "harmed", "sheltered", "in_building")
"""What :func:`by_storey` counts of each storey's occupants, as percentages of them."""


def by_storey(records) -> dict[str, dict[str, float]]:
    """Per storey of origin: mean occupants per run and each outcome's share of them (percent)."""
    out: dict[str, dict[str, float]] = {}
    keys = list(records[0].storey_outcomes) if records else []
    for k in keys:
        tot = {o: sum(r.storey_outcomes[k][o] for r in records) for o in STOREY_OUTCOMES}
        n = sum(tot.values())
        out[k] = {"occupants": round(n / len(records), 2)} | {
            o: round(100.0 * tot[o] / n, 3) if n else 0.0 for o in STOREY_OUTCOMES
        }
    return out
