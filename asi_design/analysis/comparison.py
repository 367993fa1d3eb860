"""The report of a comparison (``compare``, ``batch``): which design is better, by how much, and where.

It opens with one sentence per variant against the baseline (the first variant), then the
per-variant means with CIs, every variant's difference from the baseline per metric with its CI
(paired, with the unpaired width beside it, in the default paired design), the omnibus tests,
and the figures that show where designs differ: harm maps per variant on one scale, the
difference of each from the baseline, exit usage and hiding-place outcomes per variant,
trajectories. Everything is read from the store (see :mod:`asi_design.analysis.report`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from asi_design.analysis import stats as st
from asi_design.analysis.differences import analyse_differences, headlines, pairing_note
from asi_design.analysis.document import Doc
from asi_design.analysis.egress import egress_differences, egress_rows
from asi_design.analysis.envelope import envelope, envelope_section
from asi_design.analysis.issues_box import issues_box
from asi_design.analysis.layer import LayerWriter, variant_folders, write_layers
from asi_design.analysis.report import (
    adapted_paragraph,
    definitions,
    ended_by,
    incident_marks,
    replay_section,
    setup_paragraph,
    write_results,
)
from asi_design.analysis.summary import (
    RATES,
    VariantRuns,
    compared_metrics,
    load_runs,
    metric_bounds,
    metric_label,
    metric_values,
    summarise,
    summary_of,
    summary_table,
    tukey_table,
)
from asi_design.analysis.trajectories import TRAJECTORY_FOLDER, export_variant
from asi_design.analysis.verdict_section import ranking_section, rankings_data, verdict_data, verdict_section
from asi_design.core.heap import quietly
from asi_design.drawing import comparison as cf
from asi_design.drawing import figures as fg
from asi_design.drawing.replay import replay_scene
from asi_design.runs.envelope import main_variants
from asi_design.runs.replays import replay_run_indices, with_replay_trajectories
from asi_design.runs.rooms import room_labels
from asi_design.runs.variant import Batch

__all__ = ["comparison_report", "difference_rows"]

_GRID_MAX = 12  # variants up to which a comparison draws one panel each (maps, trajectories)


def _fmt(x: float | None, digits: int = 2, sign: bool = False) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return f"{x:+.{digits}f}" if sign else f"{x:.{digits}f}"


def _p(p: float | None) -> str:
    if p is None or (isinstance(p, float) and math.isnan(p)):
        return "–"
    return st.format_p(p).removeprefix("p = ").removeprefix("p ")


def difference_rows(analysis: Mapping[str, Any], metrics: Sequence[str]) -> tuple[list[str], list[list[str]]]:
    """Headers and rows of the differences-from-baseline table (one row per metric and variant)."""
    paired = analysis["design"] == "paired"
    headers = ["metric", "variant", f"difference from {analysis['baseline']}", "95 % CI", "p"]
    headers += ["Wilcoxon p", "CI width", "CI width unpaired"] if paired else ["CI width"]
    rows = []
    for m in metrics:
        digits = 2
        for r in analysis[m]["vs_baseline"]:
            row = [
                metric_label(m),
                r["variant"],
                _fmt(r["mean_diff"], digits, True),
                f"[{_fmt(r['ci95'][0], digits, True)}, {_fmt(r['ci95'][1], digits, True)}]",
                _p(r["p"]),
            ]
            row += (
                [_p(r["p_wilcoxon"]), _fmt(r["ci_width"]), _fmt(r["ci_width_unpaired"])]
                if paired
                else [_fmt(r["ci_width"])]
            )
            rows.append(row)
    return headers, rows


def _omnibus(doc: Doc, analysis: Mapping[str, Any], tested: Sequence[str], k: int) -> None:
    paired = analysis["design"] == "paired"
    if paired:
        title = "Paired t-test and Wilcoxon signed-rank test" if k == 2 else "Repeated-measures ANOVA and Friedman test"
    else:
        title = "One-way ANOVA (independent groups)"
    doc.h(f"Are the differences real? {title}")
    doc.table(
        ["metric", "test", "significant (alpha 0.05)"],
        [[metric_label(m), analysis[m]["text"], _significant(analysis[m], paired)] for m in tested],
    )
    if paired and k > 2:
        doc.p(
            "Runs are the subjects and variants the repeated factor; the Greenhouse-Geisser epsilon corrects the "
            "degrees of freedom for unequal variances of the differences. d = 2 f from partial eta squared, as the "
            "reference study converts it. Pairs: paired t-tests, p values Holm-adjusted over the pairs."
        )
        for m in tested:
            pairs = analysis[m]["pairwise"]
            if all(t["mean_diff"] == 0 and t["ci95"][0] == t["ci95"][1] for t in pairs):
                continue  # identical in every run of every variant: the omnibus line says so
            doc.h(f"Pairs, {metric_label(m)} (paired t, Holm)", 3)
            doc.table(
                ["a", "b", "mean(b) − mean(a)", "95 % CI", "p", "p Holm", "differ"],
                [
                    [
                        t["a"],
                        t["b"],
                        _fmt(t["mean_diff"], 2, True),
                        f"[{_fmt(t['ci95'][0], 2, True)}, {_fmt(t['ci95'][1], 2, True)}]",
                        _p(t["p"]),
                        _p(t["p_holm"]),
                        "yes" if t["reject"] else "no",
                    ]
                    for t in pairs
                ],
            )
    elif not paired:
        for m in tested:
            tk = analysis[m]["anova"].get("tukey", [])
            doc.h(f"Tukey HSD, {metric_label(m)}", 3)
            if not tk:
                doc.p("Not computed (a variant has fewer than two runs).")
                continue
            doc.p(f"{sum(t['reject'] for t in tk)} of {len(tk)} pairs differ at alpha 0.05.")
            tukey_table(doc, tk)


def _significant(entry: Mapping[str, Any], paired: bool) -> str:
    p = entry["test"]["p"] if paired else entry["anova"]["p"]
    return "–" if p is None or math.isnan(p) else "yes" if p < 0.05 else "no"


@quietly
def comparison_report(
    batch: Batch,
    store,
    out_dir: Path,
    *,
    precision: Any = None,
    layer: LayerWriter | None = None,
    adapted: Mapping[str, Any] | None = None,
    env: Mapping[str, Any] | None = None,
    decision: Any = None,
) -> dict[str, Any]:
    """The report of several variants; returns the comparison as stored in results.json.

    With ``layer``, each variant's ``variants/<folder>/results.usda`` is written too
    (:func:`~asi_design.analysis.layer.variant_folders`), listed in results.json as its ``layer``.
    With ``--shooters``, each design's runs against the other shooters go to the envelope;
    ``adapted`` (``--adapt``'s record) goes to results.json and under the set-up; ``env`` is the
    envelope when the caller has it already (worked out here otherwise).
    """
    full = batch
    batch = main_variants(full)  # each design once, with its main shooter; the envelope has the others
    many = len(batch.variants) <= _GRID_MAX
    runs = load_runs(batch, store, records=True if layer is not None else many)
    tested = compared_metrics(runs)
    analysis = analyse_differences(runs, tested, paired=batch.paired)
    comparison: dict[str, Any] = dict(analysis)
    if not batch.paired:
        comparison["sensitivity_f"] = st.sensitivity_f(len(runs), sum(vr.n for vr in runs))
    extra = {
        "comparison": comparison,
        "headlines": headlines(analysis),
        "verdicts": verdict_data(runs, batch, decision),
    }
    comparison["verdicts"] = extra["verdicts"]
    comparison["egress"] = egress_differences(runs, paired=batch.paired)  # the times, with CIs as the rates have
    rankings = rankings_data(runs, batch)
    if rankings:
        comparison["ranking"] = extra["ranking"] = rankings
    if precision is not None:
        extra["precision"] = precision.to_dict()
    if decision is not None:
        extra["decide"] = comparison["decide"] = decision.to_dict()
    folders = variant_folders([vr.name for vr in runs])
    layers = {n: f"variants/{f}/results.usda" for n, f in folders.items()} if layer is not None else None
    env = envelope(full, store) if env is None else env
    if env is not None:
        extra["envelope"] = env
    if adapted:
        extra["adapted_shooter"] = dict(adapted)
    exported = {}
    for k, vr in enumerate(runs):  # each variant's recorded occupants (--trajectories) as PedPy files
        runs[k], folder = export_variant(Path(out_dir) / "variants" / folders[vr.name] / TRAJECTORY_FOLDER, vr, store)
        if folder is not None:
            exported[vr.name] = f"variants/{folders[vr.name]}/{TRAJECTORY_FOLDER}/trajectories.json"
    if exported:
        extra["trajectories"] = exported
    write_results(out_dir, full, store, runs, extra, layers)

    doc = Doc(title=f"{batch.name}: comparison of {len(runs)} variants")
    issues_box(doc, batch)
    verdict_section(doc, extra["verdicts"], decision=decision)
    ranking_section(doc, rankings)
    doc.h("Set-up")
    doc.p(setup_paragraph(batch))
    if adapted:
        doc.p(adapted_paragraph(adapted))
    if precision is not None:
        doc.p(precision.sentence(comparison=True))
    definitions(doc)
    doc.h("Variants, sorted by evacuation rate")
    doc.table(*summary_table(runs, sort=True))
    doc.h(f"Differences from the baseline ({runs[0].name})")
    for line in extra["headlines"]:
        doc.p(line)
    doc.table(*difference_rows(analysis, tested))
    paired_word = "paired t" if batch.paired else "Welch"
    doc.p(
        f"Differences are mean(variant) − mean({runs[0].name}) in percentage points (plugin metrics in their "
        f"unit), with {paired_word} 95 % CIs" + (" over the runs' pairs" if batch.paired else "") + "."
    )
    notes = [n for n in (pairing_note(analysis, m) for m in tested) if n]
    for n in notes:
        doc.p(n)
    envelope_section(doc, env)
    _omnibus(doc, analysis, tested, len(runs))
    if not batch.paired:
        doc.p(
            f"With {len(runs)} variants and N = {sum(vr.n for vr in runs)} runs the ANOVA has 80 % power "
            f"to detect effects of Cohen's f = {comparison['sensitivity_f']:.3f} or larger (alpha 0.05); "
            "d = 2 f as the reference study reports it."
        )
    order = sorted(runs, key=lambda vr: -vr.pct("evacuation_rate").mean())
    drawn = [m for m in tested if any(np.any(metric_values(vr, m) != 0) for vr in runs)]
    skipped = [metric_label(m) for m in tested if m not in drawn]
    note = f" Not drawn, zero in every run: {', '.join(skipped)}." if skipped else ""
    panels = {
        metric_label(m): [summary_of(metric_values(vr, m), bounds=metric_bounds(m, vr)) for vr in order] for m in drawn
    }
    doc.figure("means_ci", fg.means_ci([vr.name for vr in order], panels), "Means with 95 % CI per variant." + note)
    doc.figure(
        "differences",
        cf.paired_differences(
            [vr.name for vr in runs[1:]],
            {
                metric_label(m) + (" (points)" if m in RATES else ""): [
                    (r["mean_diff"], *r["ci95"]) for r in analysis[m]["vs_baseline"]
                ]
                for m in drawn
            },
            baseline=runs[0].name,
            title=f"Difference from {runs[0].name} ({'paired' if batch.paired else 'Welch'} 95 % CI)",
        ),
        "Each variant's difference from the baseline with its 95 % CI; an interval clear of 0 is a real difference."
        + note,
    )
    if many:
        shown = replay_run_indices(runs[0].records or []) if batch.paired else None
        replay_section(
            doc,
            replay_scene(
                [  # each variant's typical and worst runs with occupants (paired: the baseline's, in every variant)
                    (
                        vr.name,
                        vr.variant.plan,
                        vr.variant.blocked_exits,
                        with_replay_trajectories(batch, vr.name, vr.records, run_indices=shown),
                    )
                    for vr in runs
                ],
                runs=2,
                same_runs=batch.paired,
                marks=incident_marks(runs[0].variant.sim, runs[0].records),
                rooms={vr.name: room_labels(vr.variant) for vr in runs},
            ),
            same_runs=batch.paired,
        )
    _where(doc, runs, many)
    doc.h("How the incidents ended")
    summaries = {vr.name: summarise(vr) for vr in runs}
    doc.table(
        [
            "variant",
            "incident length, s (M ± SD)",
            "time to first harm, s",
            "50 % evacuated by, s",
            "90 % evacuated by, s",
            "ended by",
        ],
        [
            [
                vr.name,
                _pm(summaries[vr.name]["duration_s"]),
                _pm(summaries[vr.name]["time_to_first_harm"]),
                _pm(summaries[vr.name]["evacuated_50_s"]),
                _pm(summaries[vr.name]["evacuated_90_s"]),
                ended_by(summaries[vr.name]),
            ]
            for vr in runs
        ],
    )
    egress = comparison["egress"]
    if egress:
        doc.h("Egress times against the baseline")
        doc.table(
            ["variant", "time", f"{runs[0].name}, s", "variant, s", "variant − baseline, s (95 % CI)", "runs"],
            egress_rows(egress),
        )
        doc.p(
            ("Paired run by run over the runs where both designs had evacuees" if batch.paired else "Welch's interval")
            + "; a positive difference is a later egress. The times are of the eventual evacuees: a design "
            "that lets fewer out can empty sooner."
        )
    if many:
        doc.h("Shooter trajectories per variant")
        doc.figure(
            "trajectories",
            fg.trajectory_grid([(vr.name, vr.variant.plan, vr.variant.blocked_exits, vr.records) for vr in runs]),
            "Shooter trajectories, one panel per variant.",
        )
    doc.write(out_dir)
    write_layers(layer, out_dir, runs, {vr.name: summarise(vr) for vr in runs}, layers or {})
    return comparison


def _pm(s: Mapping[str, Any]) -> str:
    if "mean" not in s:
        return "–"
    sd = s.get("sd")
    return f"{s['mean']:.1f} ± {'–' if sd is None or math.isnan(sd) else f'{sd:.1f}'}"


def _where(doc: Doc, runs: Sequence[VariantRuns], many: bool) -> None:
    """Harm maps, their differences from the baseline, exit usage and hiding-place outcomes per variant."""
    summaries = {vr.name: summarise(vr) for vr in runs}
    if many:
        panels = [(vr.name, vr.variant.plan, vr.variant.blocked_exits, vr.records) for vr in runs]
        doc.h("Where people were harmed")
        doc.figure(
            "harm_maps",
            cf.harm_maps(panels),
            "Harmed occupants per run per square metre, one colour scale for every variant.",
        )
        if len(panels) > 1:
            doc.figure(
                "harm_difference",
                cf.harm_difference_maps(panels[0], panels[1:]),
                f"Harm density minus the baseline's ({runs[0].name}): red where more people were harmed per "
                "run, blue where fewer.",
            )
    doc.h("Which exits people used")
    exits = list(dict.fromkeys(e for vr in runs for e in summaries[vr.name]["exits_used"]))
    blocked = {vr.name: vr.variant.blocked_exits for vr in runs}
    per_variant = {
        vr.name: {
            e: summary_of([m["exits_used"].get(e, 0) for m in vr.metrics], bounds=metric_bounds("exits_used", vr))
            for e in exits
        }
        for vr in runs
    }
    doc.figure(
        "exit_usage",
        cf.exit_usage_by_variant(exits, per_variant, blocked=blocked),
        "Evacuees per run through each exit and variant (mean, 95 % CI).",
    )
    doc.table(
        ["exit", *[vr.name for vr in runs]],
        [
            [e, *[("blocked" if e in blocked[vr.name] else f"{per_variant[vr.name][e].mean:.2f}") for vr in runs]]
            for e in exits
        ],
    )
    places = list(dict.fromkeys(h for vr in runs for h in summaries[vr.name]["hiding_places"]))
    if places:
        doc.h("Hiding places")
        hp = {vr.name: summaries[vr.name]["hiding_places"] for vr in runs}
        doc.figure(
            "hiding_places",
            cf.hiding_outcomes_by_variant(places, hp),
            "People per run who ended sheltered (unharmed) in each hiding place, and who were harmed there.",
        )
        doc.table(
            ["hiding place", *[f"{vr.name}: sheltered / harmed" for vr in runs]],
            [
                [
                    h,
                    *[
                        f"{hp[vr.name].get(h, {}).get('sheltered', 0):.2f} / {hp[vr.name].get(h, {}).get('harmed', 0):.2f}"
                        for vr in runs
                    ],
                ]
                for h in places
            ],
        )
