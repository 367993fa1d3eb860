"""Egress times against the baseline: when half and nine in ten of the evacuees were out, with CIs.

A comparison's rates come with verdicts; its egress times (``evacuated_50_s``, ``evacuated_90_s``)
need the same treatment, or a reader sees "99.6 s with wing walls against 85.4 s without" and
cannot tell a delay from noise. Paired batches compare run ``i`` with run ``i`` over the runs
where both designs had evacuees (a run with none has no such time); independent batches give
Welch's interval of the two means.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from asi_design.analysis.paired import paired_difference, welch_interval
from asi_design.analysis.summary import VariantRuns, common_runs

__all__ = ["EGRESS_TIMES", "egress_differences", "egress_lines", "egress_rows"]

#: The egress times compared, with their labels.
EGRESS_TIMES = {"evacuated_50_s": "50 % out", "evacuated_90_s": "90 % out"}


def egress_differences(runs: Sequence[VariantRuns], *, paired: bool) -> list[dict[str, Any]]:
    """Each variant of ``runs[1:]`` against ``runs[0]``: per egress time the mean difference
    (variant - baseline, seconds), its 95 % CI and the runs it rests on.

    ``difference`` is ``None`` where fewer than two runs (pairs) have the time on both sides.
    """
    base = runs[0]
    out = []
    for vr in runs[1:]:
        for key, label in EGRESS_TIMES.items():
            a, b = base.values(key), vr.values(key)
            if paired:
                ka, kb = common_runs([base, vr])
                a, b = a[ka], b[kb]
                ok = np.isfinite(a) & np.isfinite(b)
                a, b = a[ok], b[ok]
            else:
                a, b = a[np.isfinite(a)], b[np.isfinite(b)]
            row: dict[str, Any] = {"variant": vr.name, "time": key, "label": label, "runs": int(min(len(a), len(b)))}
            if min(len(a), len(b)) < 2:
                row.update(difference=None, ci95=[None, None], baseline_s=None, variant_s=None)
            elif paired:
                d = paired_difference(a, b)
                row.update(difference=d.mean, ci95=[d.ci_low, d.ci_high])
            else:
                lo, hi = welch_interval(a, b)
                row.update(difference=float(b.mean() - a.mean()), ci95=[lo, hi])
            if row["difference"] is not None:
                row.update(baseline_s=float(a.mean()), variant_s=float(b.mean()))
            out.append(row)
    return out


def egress_rows(rows: Sequence[dict[str, Any]]) -> list[list[str]]:
    """The report table's rows: variant, time, baseline, variant, difference with CI, runs."""

    def s(x: float | None) -> str:
        return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.1f}"

    return [
        [
            r["variant"],
            r["label"],
            s(r["baseline_s"]),
            s(r["variant_s"]),
            "-" if r["difference"] is None else f"{r['difference']:+.1f} [{r['ci95'][0]:+.1f}, {r['ci95'][1]:+.1f}]",
            str(r["runs"]),
        ]
        for r in rows
    ]


def egress_lines(rows: Sequence[dict[str, Any]], *, baseline: str) -> list[str]:
    """The terminal's lines: ``egress times, walls against corridor: 50 % out +6.5 s [+2.5, +10.4] ...``."""
    by: dict[str, list[str]] = {}
    for r in rows:
        text = (
            f"{r['label']} no runs to compare"
            if r["difference"] is None
            else f"{r['label']} {r['difference']:+.1f} s [{r['ci95'][0]:+.1f}, {r['ci95'][1]:+.1f}] ({r['runs']} runs)"
        )
        by.setdefault(r["variant"], []).append(text)
    return [f"egress times, {v} against {baseline}: " + "; ".join(parts) for v, parts in by.items()]
