"""The exits study's analysis and report: the reference paper's two ANOVA levels and exit importance.

Runs are analysed on two levels with one-way ANOVAs (see :mod:`asi_design.runs.study` for the
design): by number of exits available, runs pooled within each count, and by configuration
within a count; per-exit importance is the drop in evacuation (and rise in harm) when that exit
alone is blocked, against full access, with a Welch 95 % CI.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from asi_design.analysis import stats as st
from asi_design.analysis.document import Doc
from asi_design.analysis.envelope import envelope, envelope_section
from asi_design.analysis.intervals import RATE_BOUNDS, bounded_summary, difference_bounds
from asi_design.analysis.issues_box import issues_box
from asi_design.analysis.paired import welch_interval
from asi_design.analysis.report import adapted_paragraph, definitions, setup_paragraph, write_results
from asi_design.analysis.study_paired import paired_section, paired_study
from asi_design.analysis.summary import (
    RATES,
    VariantRuns,
    compare,
    fmt_pm,
    load_runs,
    summary_from_dict,
    tukey_table,
)
from asi_design.analysis.verdict_section import ranking_section, rankings_data, verdict_data, verdict_section
from asi_design.core.heap import quietly
from asi_design.drawing import figures as fg
from asi_design.runs.envelope import main_variants
from asi_design.runs.study import config_label, count_label
from asi_design.runs.variant import Batch

__all__ = ["analyse", "mean_difference", "study_report"]

_METRICS = ("evacuation_rate", "harm_rate")
_POINTS = difference_bounds(RATE_BOUNDS, RATE_BOUNDS)  # a difference of two rates: -100..100 points
_TUKEY_ROWS = 21  # a level with more pairs lists only its clearest differences in the report


def mean_difference(
    a: Sequence[float], b: Sequence[float], *, confidence: float = 0.95, bounds: tuple[float, float] | None = None
) -> tuple[float, float, float]:
    """mean(a) - mean(b) with a Welch t interval: ``(estimate, low, high)``.

    ``bounds``: the range the difference can take (rates in percent: -100..100); the interval
    is cut to it, which keeps its coverage (see :mod:`asi_design.analysis.intervals`).
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    diff = float(a.mean() - b.mean())
    if a.size < 2 or b.size < 2:
        return diff, math.nan, math.nan
    return (diff, *welch_interval(b, a, confidence=confidence, bounds=bounds))  # mean(a) - mean(b)


def _level(groups: Mapping[str, Mapping[str, np.ndarray]]) -> dict[str, Any] | None:
    """ANOVA and Tukey HSD per metric of one analysis level, or None with fewer than two groups.

    Tukey HSD is part of every level, since "which configurations differ" is the study's
    question (all levels together take about 0.2 s of statistics, ``benchmarks/bench_study.py``).
    """
    if len(next(iter(groups.values()))) < 2:
        return None
    return {m: compare(g, bounds=_POINTS) for m, g in groups.items()}


def analyse(batch: Batch, runs: Sequence[VariantRuns]) -> dict[str, Any]:
    """Both ANOVA levels, the configuration tables and per-exit importance, as plain data."""
    exits = list(batch.meta["exits"])
    n_exits = len(exits)
    by_k: dict[int, list[VariantRuns]] = {}
    for vr in runs:
        by_k.setdefault(len(vr.variant.blocked_exits), []).append(vr)
    out: dict[str, Any] = {"exits": exits, "counts": sorted(by_k)}
    # level 1: number of exits available, runs pooled
    pooled = {
        m: {count_label(k, n_exits): np.concatenate([vr.pct(m) for vr in vrs]) for k, vrs in sorted(by_k.items())}
        for m in _METRICS
    }
    out["by_count"] = {
        "groups": [
            {
                "label": count_label(k, n_exits),
                "blocked": k,
                "configurations": len(vrs),
                **{m: _sum(pooled[m][count_label(k, n_exits)]) for m in _METRICS},
            }
            for k, vrs in sorted(by_k.items())
        ],
        "anova": _level(pooled),
    }
    # level 2: configurations within each count (the one-blocked level includes full access)
    levels = {}
    for k, vrs in sorted(by_k.items()):
        if k == 0:
            continue
        members = (by_k.get(0, []) + vrs) if k == 1 else vrs
        groups = {m: {vr.name: vr.pct(m) for vr in members} for m in _METRICS}
        table = sorted(members, key=lambda vr: -vr.pct("evacuation_rate").mean())
        levels[str(k)] = {
            "label": count_label(k, n_exits),
            "includes_full_access": k == 1 and 0 in by_k,
            "anova": _level(groups),
            "table": [
                {
                    "configuration": config_label(vr.variant.blocked_exits),
                    "variant": vr.name,
                    "blocked": list(vr.variant.blocked_exits),
                    **{m: _sum(vr.pct(m)) for m in _METRICS},
                }
                for vr in table
            ],
        }
    out["by_configuration"] = levels
    # per-exit importance against full access
    full = by_k.get(0, [None])[0]
    singles = {vr.variant.blocked_exits[0]: vr for vr in by_k.get(1, [])}
    imp = []
    if full is not None and singles:
        for e in exits:
            if e not in singles:
                continue
            vr = singles[e]
            drop = mean_difference(full.pct("evacuation_rate"), vr.pct("evacuation_rate"), bounds=_POINTS)
            rise = mean_difference(vr.pct("harm_rate"), full.pct("harm_rate"), bounds=_POINTS)
            row = {"exit": e, "evacuation_drop": list(drop), "harm_increase": list(rise)}
            pairs = [p for p in by_k.get(2, []) if e in p.variant.blocked_exits]
            if pairs:
                row["mean_evacuation_with_pairs"] = float(np.mean([p.pct("evacuation_rate").mean() for p in pairs]))
            imp.append(row)
        imp.sort(key=lambda r: -r["evacuation_drop"][0])
    out["exit_importance"] = imp
    n_total = sum(vr.n for vr in runs)
    if len(runs) >= 2 and n_total > len(runs):
        out["sensitivity_f"] = st.sensitivity_f(len(runs), n_total)
    return out


def _sum(values: np.ndarray) -> dict[str, Any]:
    s = bounded_summary(values, kind="rate")  # rates in percent: the CI stays within 0-100 %
    return {"n": s.n, "mean": s.mean, "sd": s.sd, "ci95": [s.ci_low, s.ci_high]}


@quietly
def study_report(
    batch: Batch,
    store,
    out_dir: Path,
    *,
    adapted: Mapping[str, Any] | None = None,
    env: Mapping[str, Any] | None = None,
    decision: Any = None,
) -> dict[str, Any]:
    """results.json, runs.csv, report.md/html with the study's tables and Figures 4-6 (and ``--adapt``'s record).

    The report opens with each configuration's verdict against full access (``decision``: those
    ``--decide`` reached; else at the run count) and which configurations can be told apart.
    ``env``: the envelope when the caller has it already (the command line prints it too); worked
    out here otherwise.
    """
    full = batch
    batch = main_variants(full)  # each configuration once, with its main shooter; the envelope has the others
    runs = load_runs(batch, store, records=[batch.variants[0].name])
    res = analyse(batch, runs)
    res["verdicts"] = verdict_data(runs, batch, decision, what="configurations")
    rankings = rankings_data(runs, batch)
    if rankings:
        res["ranking"] = rankings
    if decision is not None:
        res["decide"] = decision.to_dict()
    paired = paired_study(batch, runs) if batch.paired else None  # --paired: every configuration, the same incidents
    env = envelope(full, store) if env is None else env
    write_results(
        out_dir,
        full,
        store,
        runs,
        {"study": res}
        | ({"study_paired": paired} if paired else {})
        | ({"envelope": env} if env is not None else {})
        | ({"adapted_shooter": dict(adapted)} if adapted else {}),
    )
    plan = batch.variants[0].plan
    doc = Doc(title=f"{plan.name}: exits study")
    issues_box(doc, batch)
    verdict_section(doc, res["verdicts"], decision=decision)
    ranking_section(doc, rankings, what="configurations")
    doc.h("Set-up")
    counts = res["counts"]
    doc.p(
        f"{len(runs)} exit configurations (blocked exits: {', '.join(map(str, counts))}; the main entrance always "
        f"open). " + setup_paragraph(batch)
    )
    if adapted:
        doc.p(adapted_paragraph(adapted))
    definitions(doc)
    if res.get("sensitivity_f"):
        doc.p(
            f"With {len(runs)} configurations and N = {sum(vr.n for vr in runs)} runs, an ANOVA has 80 % "
            f"power to detect Cohen's f = {res['sensitivity_f']:.3f} (alpha 0.05)."
        )
    first = runs[0]
    doc.h("Shooter trajectories" + (" in the full-access scenario" if not first.variant.blocked_exits else ""))
    doc.figure(
        "trajectories",
        fg.trajectories(plan, first.records, blocked=first.variant.blocked_exits),
        f"Shooter trajectories, {first.name} (N = {first.n}); the study's Figure 4.",
    )
    bc = res["by_count"]
    doc.h("Effect of the number of exits")
    _anova_table(doc, bc["anova"])
    _tukey_tables(doc, bc["anova"])
    doc.table(
        ["scenario", "configurations", "runs", "evacuation % (M ± SD)", "harm % (M ± SD)"],
        [
            [
                g["label"],
                str(g["configurations"]),
                str(g["evacuation_rate"]["n"]),
                fmt_pm(g["evacuation_rate"]),
                fmt_pm(g["harm_rate"]),
            ]
            for g in bc["groups"]
        ],
    )
    if len(bc["groups"]) >= 2:
        doc.figure(
            "by_count",
            fg.means_ci(
                [g["label"] for g in bc["groups"]],
                {RATES[m]: [summary_from_dict(g[m]) for g in bc["groups"]] for m in _METRICS},
            ),
            "Evacuation and harm rate by number of available exits (means, 95 % CI); the study's Figure 5.",
        )
    for k, lev in res["by_configuration"].items():
        title = f"Full access and {lev['label']}" if lev["includes_full_access"] else f"{lev['label'].capitalize()}"
        doc.h(f"{title}: which configuration matters")
        _anova_table(doc, lev["anova"])
        _tukey_tables(doc, lev["anova"])
        doc.table(
            ["exit configuration", "evacuation rate (%)", "harm rate (%)"],
            [[r["configuration"], fmt_pm(r["evacuation_rate"]), fmt_pm(r["harm_rate"])] for r in lev["table"]],
        )
        labels = [r["configuration"] for r in lev["table"]]
        doc.figure(
            f"configurations_{k}",
            fg.means_ci(labels, {RATES[m]: [summary_from_dict(r[m]) for r in lev["table"]] for m in _METRICS}),
            f"{title}, sorted by evacuation rate (means, 95 % CI)"
            + ("; the study's Figure 6." if k == "1" else "; the study's Table 2." if k == "2" else "."),
        )
    if res["exit_importance"]:
        imp = res["exit_importance"]
        doc.h("Which exits matter most")
        doc.p(
            "Evacuation drop and harm increase when one exit alone is blocked, against full access "
            "(percentage points, Welch 95 % CI), most important first."
        )
        rows = []
        for r in imp:
            d, h = r["evacuation_drop"], r["harm_increase"]
            rows.append(
                [
                    r["exit"],
                    f"{d[0]:+.2f}",
                    _ci(d),
                    f"{h[0]:+.2f}",
                    _ci(h),
                    f"{r['mean_evacuation_with_pairs']:.2f}" if "mean_evacuation_with_pairs" in r else "–",
                ]
            )
        doc.table(
            [
                "exit",
                "evacuation drop",
                "95 % CI",
                "harm increase",
                "95 % CI",
                "mean evacuation % when blocked with one other",
            ],
            rows,
        )
        doc.figure(
            "exit_importance",
            fg.exit_importance(
                [r["exit"] for r in imp], [r["evacuation_drop"] for r in imp], [r["harm_increase"] for r in imp]
            ),
            "Per-exit importance: what blocking each exit alone costs.",
        )
    if paired:
        paired_section(doc, paired)
    envelope_section(doc, env)
    doc.h("Where people were harmed" + (" (full access)" if not first.variant.blocked_exits else ""))
    doc.figure(
        "harm_heatmap",
        fg.harm_heatmap(plan, first.records, blocked=first.variant.blocked_exits),
        f"Harmed occupants per run per square metre, {first.name}.",
    )
    doc.write(out_dir)
    return res


def _ci(t: Sequence[float]) -> str:
    return "–" if t[1] is None or math.isnan(t[1]) else f"[{t[1]:+.2f}, {t[2]:+.2f}]"


def _anova_table(doc, anova: Mapping[str, Any] | None) -> None:
    if not anova:
        doc.p("Only one group at this level: no ANOVA.")
        return
    doc.table(
        ["metric", "one-way ANOVA", "significant (alpha 0.05)"],
        [[RATES[m], anova[m]["text"], "yes" if anova[m]["p"] < 0.05 else "no"] for m in _METRICS],
    )


def _tukey_tables(doc, anova: Mapping[str, Any] | None, *, show: int = _TUKEY_ROWS) -> None:
    """Tukey HSD per metric: every pair when there are few, else the differing ones by p."""
    if not anova:
        return
    for m in _METRICS:
        tk = anova[m].get("tukey")
        if not tk:
            continue
        sig = [t for t in tk if t["reject"]]
        rows = tk if len(tk) <= show else sorted(sig, key=lambda t: (t["p_adj"], -abs(t["mean_diff"])))[:show]
        note = f"{len(sig)} of {len(tk)} pairs differ at alpha 0.05" + (
            "." if len(tk) <= show else f"; the {len(rows)} clearest of them below, every pair in results.json."
        )
        doc.p(f"Tukey HSD, {RATES[m].lower()}: {note}")
        if rows:
            tukey_table(doc, rows)
