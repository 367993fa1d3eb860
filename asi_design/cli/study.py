"""``asi-design study exits PATH --blocked 0-2``: the reference paper's exits case study on any plan."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from asi_design.analysis.document import text_table
from asi_design.analysis.envelope import envelope
from asi_design.analysis.study import study_report
from asi_design.analysis.summary import RATES, fmt_pm
from asi_design.analysis.verdict_section import ranking_sentence
from asi_design.cli._adapt import adapted_result, prepare
from asi_design.cli._batch_options import add_run_arguments, execute, finish, print_envelope, run_settings, say
from asi_design.cli._common import add_plan_arguments, unmarked
from asi_design.cli._gate import load_checked, with_issues
from asi_design.runs.envelope import main_variants
from asi_design.runs.study import exit_study, parse_counts
from asi_design.shooters.registry import check_shooter

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "study",
        help="case studies (exits: block every combination of exits)",
        description="Reproduce the reference study's case study on a plan.",
    )
    sub = p.add_subparsers(dest="study", metavar="STUDY", required=True)
    e = sub.add_parser(
        "exits",
        help="every configuration with 0, 1, 2, ... exits blocked",
        description="Simulate every configuration with the given numbers of exits blocked (never the main "
        "entrance: 1 + 6 + 15 = 22 for 0-2 of six exits), then analyse them as the study did: ANOVA "
        "by number of available exits, ANOVA by configuration within each number, per-exit "
        "importance, Table-2-like tables and Figures 4-6. The report opens with each configuration's "
        "verdict against full access (safer, less safe, equivalent within --margin, not yet "
        "distinguishable); --decide runs the configurations paired, in rounds, until each is settled. "
        "Default folder: reports/<plan>-exits/.",
    )
    add_plan_arguments(e)
    e.add_argument(
        "--blocked",
        default="0-2",
        metavar="COUNTS",
        help="how many exits to block: a range or list, e.g. 0-2 or 0,2 (default 0-2)",
    )
    add_run_arguments(e, pairing="paired", decide=True)
    e.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check = load_checked(args, cell=args.cell)  # refuses what validate rejects, before anything is written
    plan = check.plan
    counts = parse_counts(args.blocked, len(plan.exit_ids))
    shooter_id = check_shooter(args.shooter)
    settings = run_settings(args)
    decide = {k: settings.pop(k) for k in ("decide", "max_runs", "margin") if k in settings}
    if decide.get("decide"):  # verdicts against full access settle with a fraction of the runs when paired
        settings["paired"] = True
    batch = exit_study(
        plan, counts=counts, preset=args.preset, shooter=args.shooter, shooter_id=shooter_id, cell=args.cell, **settings
    )
    batch = dataclasses.replace(batch, **decide)
    batch = dataclasses.replace(batch, variants=tuple(with_issues(v, check) for v in batch.variants))
    n_configs = len(batch.variants)
    out = Path(args.out or Path("reports") / f"{Path(args.path).stem}-exits")
    batch, adapted = prepare(batch, out, args)
    say(
        args,
        f"{n_configs} exit configurations x "
        + (f"up to {batch.max_runs} runs (--decide)" if batch.decide else f"{batch.runs} runs")
        + (f" x {len(batch.shooters)} shooters" if batch.shooters else ""),
    )
    ex = execute(batch, out, args)
    try:
        env = envelope(ex.batch, ex.store)
        res = study_report(ex.batch, ex.store, out, adapted=adapted, env=env, decision=ex.decision)
        return finish(
            args,
            out,
            ex.stats,
            ex.seconds,
            {"study": res} | ({"envelope": env} if env else {}) | adapted_result(adapted),
            lambda: (print_study(main_variants(ex.batch), res), print_envelope(env)),
        )
    finally:
        ex.store.close()


def print_study(batch, res: dict) -> None:
    for line in res["verdicts"]["sentences"]:
        print(unmarked(line))
    if "decide" in res:
        d = res["decide"]
        print(
            f"decide: {d['total_runs']:,} runs in {d['rounds']} rounds ({min(d['runs_per_design'].values())} to "
            f"{max(d['runs_per_design'].values())} per configuration); "
            + (f"{len(d['left_open'])} verdicts left open" if d["left_open"] else "every verdict settled")
        )
    for r in res.get("ranking", {}).values():
        print(ranking_sentence(r, what="configurations"))
    runs = "runs as decided" if "decide" in res else f"{batch.runs} runs"
    print(f"{batch.name}: {len(batch.variants)} configurations x {runs}, seed {batch.seed}")
    bc = res["by_count"]
    print(
        text_table(
            ["scenario", "runs", "evacuation %", "harm %"],
            [
                [g["label"], str(g["evacuation_rate"]["n"]), fmt_pm(g["evacuation_rate"]), fmt_pm(g["harm_rate"])]
                for g in bc["groups"]
            ],
        )
    )
    if bc["anova"]:
        for m in ("evacuation_rate", "harm_rate"):
            print(f"  by number of exits, {RATES[m]}: {bc['anova'][m]['text']}")
    for lev in res["by_configuration"].values():
        if lev["anova"]:
            for m in ("evacuation_rate", "harm_rate"):
                print(
                    f"  {lev['label']}{' (with full access)' if lev['includes_full_access'] else ''}, "
                    f"{RATES[m]}: {lev['anova'][m]['text']}"
                )
    if res["exit_importance"]:
        print(
            "exit importance (evacuation drop when blocked alone, points): "
            + ", ".join(f"{r['exit']} {r['evacuation_drop'][0]:+.1f}" for r in res["exit_importance"])
        )
