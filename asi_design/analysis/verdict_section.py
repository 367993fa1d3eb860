"""The verdicts and the ranking as report sections: what every comparing report opens with.

``compare``, ``batch`` and ``study`` reports open with one verdict sentence per design against
the baseline (:mod:`asi_design.analysis.verdicts`), how the verdicts were reached and, in
``--decide`` mode, the runs each design took (:mod:`asi_design.analysis.decide`); with three or
more designs, which of them can be told apart and how likely each is the safest
(:mod:`asi_design.analysis.ranking`). The statistics tables follow, unchanged.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from asi_design.analysis.document import Doc
from asi_design.analysis.ranking import ranking
from asi_design.analysis.summary import VariantRuns, metric_label
from asi_design.analysis.verdicts import VerdictRules, rules_sentence, tally, verdicts
from asi_design.runs.variant import Batch

__all__ = ["ranking_section", "ranking_sentence", "rankings_data", "verdict_data", "verdict_section"]


def verdict_section(doc: Doc, verdicts_data: Mapping[str, Any], *, decision: Any = None) -> None:
    """The report's opening: one verdict sentence per design, how they were reached, the runs used."""
    doc.h("Verdicts")
    if verdicts_data.get("tally"):
        doc.p(verdicts_data["tally"])
    for line in verdicts_data["sentences"]:
        doc.p(line)
    if decision is not None:
        doc.p(decision.sentence())
    doc.p(verdicts_data["rules_text"])


def ranking_section(doc: Doc, rankings: Mapping[str, Mapping[str, Any]], *, what: str = "variants") -> None:
    """Which designs can be told apart (compact letter display) and how likely each is the safest."""
    if not rankings:
        return
    doc.h("Which can be told apart")
    for r in rankings.values():
        doc.p(ranking_sentence(r, what=what))
    metrics = list(rankings)
    order = [row["variant"] for row in rankings[metrics[0]]["rows"]]
    by = {m: {row["variant"]: row for row in rankings[m]["rows"]} for m in metrics}
    headers = [what.rstrip("s")]
    for m in metrics:
        headers += [f"{metric_label(m)} %", "group", "P(safest)"]
    doc.table(
        headers,
        [
            [name]
            + [
                x
                for m in metrics
                for x in (f"{by[m][name]['mean']:.2f}", by[m][name]["letters"], f"{by[m][name]['p_safest']:.2f}")
            ]
            for name in order
        ],
    )
    r0 = rankings[metrics[0]]
    doc.p(
        f"Sorted by {metric_label(metrics[0])}, safest first. Designs that share a group letter cannot be told "
        f"apart by the pairwise tests at alpha 0.05 ({r0['test']}); P(safest) is the share of "
        f"{r0['bootstrap_draws']:,} bootstrap resamples of the runs in which the design had the best mean "
        f"(lowest harm, highest evacuation)"
        + (
            f", over the {r0['p_safest_runs']} runs every design has (--decide stopped some earlier)"
            if r0.get("p_safest_runs")
            else ""
        )
        + "."
    )


def ranking_sentence(r: Mapping[str, Any], *, what: str = "variants") -> str:
    """One rate's ranking in words: how many groups, who cannot be told from the safest, how sure the top is."""
    rows = r["rows"]
    tied = r["cannot_tell_from_safest"]
    top = rows[0]
    label = metric_label(r["metric"])
    others = [t for t in tied if t != top["variant"]]
    tie = (
        f"{len(others)} of the other {len(rows) - 1} {what} cannot be told apart from it "
        f"({'; '.join(others[:8])}{'; ...' if len(others) > 8 else ''})"
        if others
        else f"every other one of the {len(rows) - 1} differs from it"
    )
    return (
        f"{label[0].upper()}{label[1:]}: {r['pairs_differ']} of {r['pairs']} pairs differ; the {len(rows)} {what} "
        f"form {r['groups']} overlapping group{'s' if r['groups'] != 1 else ''}. Safest by its mean: "
        f"{top['variant']} ({top['mean']:.1f} %, P(safest) {top['p_safest']:.2f}); {tie}."
    )


def verdict_data(
    runs: Sequence[VariantRuns], batch: Batch, decision: Any = None, *, what: str = "designs"
) -> dict[str, Any]:
    """Verdicts as results.json stores them (``--decide``'s when given, else at the batch's run count)."""
    v = (
        decision.verdicts
        if decision is not None
        else verdicts(runs, paired=batch.paired, rules=VerdictRules(margin=float(batch.margin)))
    )
    return (
        v.to_dict()
        | {"rules_text": rules_sentence(v)}
        | ({"tally": tally(v, what=what)} if len(v.variants) > 1 else {})
    )


def rankings_data(runs: Sequence[VariantRuns], batch: Batch) -> dict[str, Any]:
    """Per rate, the letters and P(safest) of every variant; empty for fewer than three variants."""
    if len(runs) < 3 or not all(vr.n >= 2 for vr in runs):
        return {}
    return {m: ranking(runs, m, paired=batch.paired, seed=batch.seed) for m in VerdictRules().metrics}
