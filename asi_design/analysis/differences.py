"""How the variants of a comparison differ from the baseline, paired or as independent groups.

The baseline is the first variant (the first plan of ``compare``, the first variant of a batch
file). For every compared metric this module gives each other variant's difference from it with
a 95 % CI and p values, the omnibus test over all variants, and the sentences a report opens
with. A paired batch (the default) is analysed run by run (:mod:`asi_design.analysis.paired`);
an independent one (``--independent``, the exits study) with Welch intervals, the one-way ANOVA
and Tukey HSD (:mod:`asi_design.analysis.summary`). The precision a batch reached, the widest
95 % CI half-width among its rates' differences, is measured here too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from asi_design.analysis import paired as pr
from asi_design.analysis import stats as st
from asi_design.analysis.intervals import difference_bounds
from asi_design.analysis.summary import (
    RATES,
    VariantRuns,
    common_runs,
    compare,
    metric_bounds,
    metric_kind,
    metric_label,
    metric_values,
    shared_values,
    summary_of,
)

__all__ = ["analyse_differences", "half_widths", "headlines", "omnibus_text", "pairing_note"]


def _values(runs: Sequence[VariantRuns], metric: str, keep: list[list[int]]) -> dict[str, np.ndarray]:
    return {vr.name: metric_values(vr, metric)[k] for vr, k in zip(runs, keep)}


def analyse_differences(runs: Sequence[VariantRuns], metrics: Sequence[str], *, paired: bool) -> dict[str, Any]:
    """Per metric: ``vs_baseline`` (one entry per other variant), the omnibus test and its text.

    Paired: the mean paired difference with its t CI, paired t p, Wilcoxon p and the Welch CI
    the same runs would give unpaired; with two variants the omnibus is the paired t-test, with
    more the repeated-measures ANOVA, the Friedman test and Holm-adjusted pairwise paired
    t-tests. Independent: the Welch difference and CI; the one-way ANOVA and Tukey HSD.
    """
    keep = common_runs(runs) if paired else [list(range(vr.n)) for vr in runs]
    out: dict[str, Any] = {
        "design": "paired" if paired else "independent",
        "baseline": runs[0].name,
        "pairs": len(keep[0]) if paired else None,
    }
    for m in metrics:
        groups = _values(runs, m, keep)
        base = groups[runs[0].name]
        rows = []
        for _j, vr in enumerate(runs[1:], start=1):
            other = groups[vr.name]
            if paired:
                d = pr.paired_difference(*shared_values(runs[0], vr, m), bounds=_range(m, runs[0], vr))
                rows.append(
                    {
                        "variant": vr.name,
                        "n": d.n,
                        "mean_diff": d.mean,
                        "sd_diff": d.sd,
                        "ci95": [d.ci_low, d.ci_high],
                        "p": d.p,
                        "p_wilcoxon": d.p_wilcoxon,
                        "ci95_unpaired": [d.welch_low, d.welch_high],
                        "ci_width": d.width,
                        "ci_width_unpaired": d.welch_width,
                        "dz": d.mean / d.sd if d.sd > 0 else math.nan,
                    }
                )
            else:
                lo, hi = pr.welch_interval(base, other, bounds=_range(m, runs[0], vr))
                rows.append(
                    {
                        "variant": vr.name,
                        "n": int(other.size),
                        "mean_diff": float(other.mean() - base.mean()),
                        "ci95": [lo, hi],
                        "p": _welch_p(base, other),
                        "ci_width": hi - lo,
                    }
                )
        entry: dict[str, Any] = {"vs_baseline": rows}
        if paired:
            entry.update(_paired_omnibus(groups, bounds=_range(m, runs[0], runs[0])))
        else:
            entry["anova"] = compare(
                groups,
                study_rounding=False,
                tukey=all(len(v) >= 2 for v in groups.values()),
                bounds=_range(m, runs[0], runs[0]),
            )
        entry["text"] = omnibus_text(entry, paired=paired, k=len(runs))
        out[m] = entry
    return out


def _welch_p(a: np.ndarray, b: np.ndarray) -> float:
    if a.var() == 0 and b.var() == 0:
        return 0.0 if a.mean() != b.mean() else math.nan
    from scipy.stats import ttest_ind  # half a second to import: only the --independent comparison needs it

    return float(ttest_ind(b, a, equal_var=False).pvalue)


def _range(metric: str, a: VariantRuns, b: VariantRuns):
    """The range of ``b``'s mean minus ``a``'s in ``metric`` (-100..100 points for a rate): CIs are cut to it."""
    r = difference_bounds(metric_bounds(metric, a), metric_bounds(metric, b))
    return None if r is None or not (math.isfinite(r.lo) or math.isfinite(r.hi)) else r


def _paired_omnibus(groups: Mapping[str, np.ndarray], *, bounds=None) -> dict[str, Any]:
    names = list(groups)
    if len(names) == 2:
        d = pr.paired_difference(groups[names[0]], groups[names[1]])
        return {"test": {"name": "paired t-test", "t": d.t, "df": d.df, "p": d.p, "p_wilcoxon": d.p_wilcoxon}}
    a = pr.rm_anova(groups)
    chi2, df, p = pr.friedman(groups)
    f, dval = st.effect_from_eta(a.eta_p2)
    return {
        "test": {
            "name": "repeated-measures ANOVA",
            "F": a.F,
            "df": [a.df1, a.df2],
            "p": a.p,
            "eta_p2": a.eta_p2,
            "cohens_f": f,
            "d": dval,
            "epsilon_gg": a.epsilon,
            "p_gg": a.p_gg,
        },
        "friedman": {"chi2": chi2, "df": df, "p": p},
        "pairwise": pr.pairwise_paired(groups, bounds=bounds),
    }


def _num(x: float, digits: int = 3) -> str:
    return "nan" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def omnibus_text(entry: Mapping[str, Any], *, paired: bool, k: int) -> str:
    """The omnibus test in one line, with exactly the stored numbers."""
    if not paired:
        return entry["anova"]["text"]
    t = entry["test"]
    if (
        all(r["mean_diff"] == 0 and r["ci95"][0] == r["ci95"][1] == 0 for r in entry["vs_baseline"])
        and all(r.get("sd_diff", 0) == 0 for r in entry["vs_baseline"])
        and math.isnan(t["p"])
    ):
        return "identical in every run of every variant: nothing to test"
    if t["name"] == "paired t-test":
        return f"paired t({t['df']}) = {_num(t['t'])}, {st.format_p(t['p'])}; Wilcoxon {st.format_p(t['p_wilcoxon'])}"
    fr = entry["friedman"]
    return (
        f"repeated-measures F({t['df'][0]}, {t['df'][1]}) = {_num(t['F'])}, {st.format_p(t['p'])}, "
        f"eta_p2 = {_num(t['eta_p2'])}, d = {_num(t['d'])} (Greenhouse-Geisser epsilon {_num(t['epsilon_gg'])}, "
        f"{st.format_p(t['p_gg'])}); Friedman chi2({fr['df']}) = {_num(fr['chi2'])}, {st.format_p(fr['p'])}"
    )


_VERBS = {
    "evacuation_rate": ("more evacuated", "fewer evacuated"),
    "harm_rate": ("more harmed", "fewer harmed"),
    "sheltered_rate": ("more sheltered", "fewer sheltered"),
    "in_building_rate": ("more still inside", "fewer still inside"),
}


def _phrase(metric: str, row: Mapping[str, Any], *, paired: bool) -> str:
    d, (lo, hi) = row["mean_diff"], row["ci95"]
    test = "paired p" if paired else "Welch p"
    p = st.format_p(row["p"]).replace("p ", f"{test} ", 1)
    if metric in _VERBS:
        more, fewer = _VERBS[metric]
        unit = "points"
    else:
        more, fewer = (f"more {metric_label(metric)}", f"less {metric_label(metric)}")
        unit = ""
    if d == 0 and lo == hi == 0:
        return f"the same {metric_label(metric)} in every run"
    if d >= 0:
        return f"{d:.1f}{' ' + unit if unit else ''} {more} [{lo:.1f}, {hi:.1f}], {p}"
    return f"{-d:.1f}{' ' + unit if unit else ''} {fewer} [{-hi:.1f}, {-lo:.1f}], {p}"


def headlines(analysis: Mapping[str, Any], *, metrics: Sequence[str] = ("evacuation_rate", "harm_rate")) -> list[str]:
    """One sentence per variant against the baseline: "exit-5 blocked: 15.2 points fewer evacuated
    [12.9, 17.5], paired p < 0.001; 3.1 points more harmed [...]"."""
    paired = analysis["design"] == "paired"
    metrics = [m for m in metrics if m in analysis]
    if not metrics:
        return []
    out = []
    for k, row in enumerate(analysis[metrics[0]]["vs_baseline"]):
        parts = [_phrase(m, analysis[m]["vs_baseline"][k], paired=paired) for m in metrics]
        out.append(f"**{row['variant']}** against {analysis['baseline']}: " + "; ".join(parts) + ".")
    return out


def pairing_note(analysis: Mapping[str, Any], metric: str) -> str | None:
    """Paired beside unpaired CI widths of one metric's differences, or None when unpaired."""
    if analysis.get("design") != "paired" or metric not in analysis:
        return None
    rows = analysis[metric]["vs_baseline"]
    if all(r["ci_width_unpaired"] == 0 for r in rows):
        return None  # no spread at all (every run 0 %): nothing to compare
    parts = [
        f"{r['variant']}: {r['ci_width']:.2f} paired vs {r['ci_width_unpaired']:.2f} unpaired"
        + (
            f" (unpaired {r['ci_width_unpaired'] / r['ci_width']:.2f} times the paired width)"
            if r["ci_width"] > 0
            else ""
        )
        for r in rows
    ]
    return (
        f"95 % CI width of the difference in {metric_label(metric)}, paired vs the same runs analysed as "
        f"independent groups (Welch): " + "; ".join(parts) + "."
    )


def half_widths(runs: Sequence[VariantRuns], *, paired: bool) -> dict[str, float]:
    """The widest 95 % CI half-width per rate (percentage points): of each variant's rate for one
    variant, else of each variant's difference from the baseline (paired or Welch)."""
    if len(runs) == 1:
        vr = runs[0]
        out = {}
        for m in RATES:
            s = summary_of(vr.pct(m), metric_kind(m))
            out[m] = (s.ci_high - s.ci_low) / 2.0 if vr.n >= 2 else math.inf
        return out
    res = analyse_differences(runs, tuple(RATES), paired=paired) if all(vr.n >= 2 for vr in runs) else None
    if res is None:
        return dict.fromkeys(RATES, math.inf)
    return {m: max((r["ci95"][1] - r["ci95"][0]) / 2.0 for r in res[m]["vs_baseline"]) for m in RATES}
