"""The exits study run paired (``--paired``): every configuration sees the same incidents.

By default the study gives each exit configuration its own seed, because its one-way ANOVAs
assume independent groups (:mod:`asi_design.analysis.study`). With ``--paired`` every
configuration runs with the batch seed, so run ``i`` has the same occupants, spawn and policy
draws in all 22 configurations, and the right analysis compares them run by run:

- by number of exits: per run, the mean over the configurations of each count, compared across
  counts by repeated-measures ANOVA and Friedman;
- by configuration within a count: repeated-measures ANOVA and Friedman over the configurations
  (the one-blocked level with full access, as the study groups it), Holm-adjusted paired pairs;
- per exit: the paired drop in evacuation (and rise in harm) when it alone is blocked, with its
  paired CI and, beside it, the Welch CI the same runs would give as independent groups.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from asi_design.analysis import paired as pr
from asi_design.analysis.differences import analyse_differences
from asi_design.analysis.intervals import RATE_BOUNDS, difference_bounds
from asi_design.analysis.stats import format_p
from asi_design.analysis.summary import RATES, VariantRuns, shared_values
from asi_design.runs.study import config_label, count_label
from asi_design.runs.variant import Batch

__all__ = ["paired_section", "paired_study"]

_METRICS = ("evacuation_rate", "harm_rate")
_POINTS = difference_bounds(RATE_BOUNDS, RATE_BOUNDS)  # a difference of two rates: -100..100 points


def paired_study(batch: Batch, runs: Sequence[VariantRuns]) -> dict[str, Any]:
    """The paired analysis of a study batch, as plain data (results.json's ``study_paired``)."""
    exits = list(batch.meta["exits"])
    by_k: dict[int, list[VariantRuns]] = {}
    for vr in runs:
        by_k.setdefault(len(vr.variant.blocked_exits), []).append(vr)
    out: dict[str, Any] = {"levels": {}, "exit_importance": []}
    if len(by_k) >= 2:
        n = min(vr.n for vr in runs)
        per_count = {
            m: {
                count_label(k, len(exits)): np.mean([vr.pct(m)[:n] for vr in vrs], axis=0)
                for k, vrs in sorted(by_k.items())
            }
            for m in _METRICS
        }
        out["by_count"] = {m: _omnibus(g) for m, g in per_count.items()}
    for k, vrs in sorted(by_k.items()):
        members = (by_k.get(0, []) + vrs) if k == 1 else vrs
        if k == 0 or len(members) < 2:
            continue
        res = analyse_differences(members, _METRICS, paired=True)
        out["levels"][str(k)] = {
            "label": count_label(k, len(exits)),
            "includes_full_access": k == 1 and 0 in by_k,
            **{m: {key: res[m][key] for key in ("test", "friedman", "text") if key in res[m]} for m in _METRICS},
        }
    full = by_k.get(0, [None])[0]
    singles = {vr.variant.blocked_exits[0]: vr for vr in by_k.get(1, [])}
    if full is not None:
        for e in exits:
            if e not in singles:
                continue
            vr = singles[e]
            # the runs both have: --decide stops a settled configuration before full access
            drop = pr.paired_difference(*shared_values(vr, full, "evacuation_rate"), bounds=_POINTS)
            rise = pr.paired_difference(*shared_values(full, vr, "harm_rate"), bounds=_POINTS)
            out["exit_importance"].append(
                {
                    "exit": e,
                    "configuration": config_label((e,)),
                    "evacuation_drop": [drop.mean, drop.ci_low, drop.ci_high],
                    "p": drop.p,
                    "evacuation_drop_unpaired_ci": [drop.welch_low, drop.welch_high],
                    "harm_increase": [rise.mean, rise.ci_low, rise.ci_high],
                    "harm_p": rise.p,
                }
            )
        out["exit_importance"].sort(key=lambda r: -r["evacuation_drop"][0])
    return out


def _omnibus(groups: Mapping[str, np.ndarray]) -> dict[str, Any]:
    a = pr.rm_anova(groups)
    chi2, df, p = pr.friedman(groups)
    return {
        "F": a.F,
        "df": [a.df1, a.df2],
        "p": a.p,
        "eta_p2": a.eta_p2,
        "epsilon_gg": a.epsilon,
        "p_gg": a.p_gg,
        "friedman": {"chi2": chi2, "df": df, "p": p},
    }


def _fmt(x: float, digits: int = 2) -> str:
    return "–" if x is None or x != x else f"{x:+.{digits}f}"


def paired_section(doc, res: Mapping[str, Any]) -> None:
    """The paired analysis in the study's report."""
    doc.h("Paired analysis (every configuration ran the same incidents)")
    doc.p(
        "With --paired, run i of every configuration had the same occupants, shooter spawn and policy draws, so "
        "configurations are compared run by run. The independent-groups ANOVAs and Welch intervals above do not "
        "use that pairing; the tests here do."
    )
    rows = []
    for m, a in res.get("by_count", {}).items():
        rows.append(
            [
                "number of exits (mean per run over each count's configurations)",
                RATES[m],
                f"F({a['df'][0]}, {a['df'][1]}) = {a['F']:.3f}, {format_p(a['p'])}, eta_p2 = {a['eta_p2']:.3f}; "
                f"Friedman {format_p(a['friedman']['p'])}",
            ]
        )
    for lev in res["levels"].values():
        label = lev["label"] + (" + full access" if lev["includes_full_access"] else "")
        rows += [[label, RATES[m], lev[m]["text"]] for m in _METRICS]
    if rows:
        doc.table(["level", "metric", "repeated-measures test"], rows)
    imp = res["exit_importance"]
    if imp:
        doc.p(
            "Evacuation drop and harm increase when one exit alone is blocked, against full access (percentage "
            "points, paired 95 % CI; the unpaired Welch CI of the same runs beside it), most important first."
        )
        doc.table(
            ["exit", "evacuation drop", "paired 95 % CI", "unpaired 95 % CI", "p", "harm increase", "paired 95 % CI"],
            [
                [
                    r["exit"],
                    _fmt(r["evacuation_drop"][0]),
                    f"[{_fmt(r['evacuation_drop'][1])}, {_fmt(r['evacuation_drop'][2])}]",
                    f"[{_fmt(r['evacuation_drop_unpaired_ci'][0])}, {_fmt(r['evacuation_drop_unpaired_ci'][1])}]",
                    format_p(r["p"]).removeprefix("p = ").removeprefix("p "),
                    _fmt(r["harm_increase"][0]),
                    f"[{_fmt(r['harm_increase'][1])}, {_fmt(r['harm_increase'][2])}]",
                ]
                for r in imp
            ],
        )
