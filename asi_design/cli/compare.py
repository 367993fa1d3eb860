"""``asi-design compare A B ...``: designs side by side, the first as the baseline, compared run by run."""

from __future__ import annotations

import argparse
from pathlib import Path

from asi_design.analysis.comparison import comparison_report, difference_rows
from asi_design.analysis.differences import headlines, pairing_note
from asi_design.analysis.document import text_table
from asi_design.analysis.egress import egress_lines
from asi_design.analysis.envelope import envelope
from asi_design.analysis.summary import load_runs, metric_label, summary_table
from asi_design.analysis.verdict_section import ranking_sentence
from asi_design.cli._adapt import adapted_result, prepare
from asi_design.cli._batch_options import (
    add_run_arguments,
    execute,
    finish,
    print_envelope,
    run_settings,
    usd_layer,
)
from asi_design.cli._common import unmarked
from asi_design.cli._gate import load_checked, with_issues
from asi_design.core.errors import AsiDesignError, ConfigError
from asi_design.runs.envelope import main_variants
from asi_design.runs.variant import Batch, make_variant
from asi_design.shooters.registry import check_shooter

__all__ = ["print_comparison", "register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "compare",
        help="simulate several designs and say how they differ from the first",
        description="Simulate each plan N times with the same settings and compare them with the first (the "
        "baseline). By default the design is paired: run i of every plan has the same occupants, "
        "shooter spawn and policy draws as far as the geometry allows, so each plan's difference from "
        "the baseline is measured run by run (mean difference with 95 % CI, paired t and Wilcoxon; "
        "repeated-measures ANOVA, Friedman and Holm-adjusted pairs for three or more). --independent "
        "gives each plan its own seed and the one-way ANOVA with Tukey HSD instead. The report opens "
        "with one verdict per plan against the baseline on harm and evacuation (safer, less safe, "
        "equivalent within --margin, or not yet distinguishable, with the runs it would take); "
        "--decide runs until every verdict is settled. It shows harm maps, their differences, exit usage and "
        "hiding-place outcomes per plan. Default report folder: reports/compare-<A>-<B>.../",
    )
    p.add_argument("paths", nargs="+", metavar="PLAN", help="two or more floor plans (.yaml, .usda, .ifc)")
    add_run_arguments(p, pairing="independent", precision=True, decide=True, trajectories=True)
    p.set_defaults(func=run)


def _names(paths: list[str]) -> list[str]:
    """Each plan's name in the report: its stem, else its file name (office.yaml beside office.usda),
    else its path; the same file twice is a usage error, not two designs."""
    for name in (lambda p: Path(p).stem, lambda p: Path(p).name, lambda p: str(Path(p))):
        names = [name(p) for p in paths]
        if len(set(names)) == len(names):
            return names
    same = sorted({p for p in paths if paths.count(p) > 1})
    raise ConfigError(f"compare was given the same plan twice: {', '.join(same)}")


def run(args: argparse.Namespace) -> int:
    if len(args.paths) < 2:
        raise AsiDesignError("compare needs at least two plans (use evaluate for one)")
    shooter_id = check_shooter(args.shooter)
    names = _names(args.paths)
    checks = [load_checked(args, p, cell=args.cell) for p in args.paths]  # every plan, before anything is written
    variants = tuple(
        with_issues(
            make_variant(
                c.plan, name=n, preset=args.preset, shooter=args.shooter, shooter_id=shooter_id, cell=args.cell
            ),
            c,
        )
        for c, n in zip(checks, names)
    )
    out = Path(args.out or Path("reports") / ("compare-" + "-".join(Path(n).name for n in names))[:120])
    batch, adapted = prepare(
        Batch(kind="compare", name=" vs ".join(names), variants=variants, **run_settings(args)), out, args
    )
    ex = execute(batch, out, args)
    try:
        env = envelope(ex.batch, ex.store)
        comparison = comparison_report(
            ex.batch,
            ex.store,
            out,
            precision=ex.precision,
            layer=usd_layer,
            adapted=adapted,
            env=env,
            decision=ex.decision,
        )
        return finish(
            args,
            out,
            ex.stats,
            ex.seconds,
            {"comparison": comparison} | ({"envelope": env} if env else {}) | adapted_result(adapted),
            lambda: (
                print_comparison(ex.batch, ex.store, comparison, precision=ex.precision, decision=ex.decision),
                print_envelope(env),
            ),
        )
    finally:
        ex.store.close()


def print_comparison(batch, store, comparison: dict, *, precision=None, decision=None) -> None:
    """Terminal: the verdicts first, then the sorted table, the differences from the baseline, the tests."""
    for line in comparison["verdicts"]["sentences"]:
        print(unmarked(line))
    batch = main_variants(batch)
    headers, rows = summary_table(load_runs(batch, store, records=False), sort=True)
    design = "paired" if batch.paired else "independent groups"
    runs = "runs per variant as decided" if decision is not None else f"{batch.runs} runs per variant"
    print(f"{batch.name}: {runs}, seed {batch.seed}, {design}")
    if decision is not None:
        print(unmarked(decision.sentence()))
    print(unmarked(comparison["verdicts"]["rules_text"]))
    for r in comparison.get("ranking", {}).values():
        print(ranking_sentence(r))
    if precision is not None:
        print(precision.sentence(comparison=True).replace("**", ""))
    for line in headlines(comparison):
        print(line.replace("**", ""))
    print(text_table(headers, rows))
    metrics = [m for m, c in comparison.items() if isinstance(c, dict) and "vs_baseline" in c]
    print(text_table(*difference_rows(comparison, metrics)))
    for line in egress_lines(comparison.get("egress", []), baseline=batch.variants[0].name):
        print(line)
    for m in metrics:
        tk = comparison[m].get("anova", {}).get("tukey")
        tail = f"; Tukey HSD: {sum(t['reject'] for t in tk)} of {len(tk)} pairs differ" if tk is not None else ""
        print(f"{metric_label(m)}: {comparison[m]['text']}{tail}")
    for m in metrics:
        note = pairing_note(comparison, m)
        if note:
            print(note)
