"""``asi-design evaluate PATH``: one design, N runs, a terminal summary and a report folder."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from asi_design.analysis.document import text_table
from asi_design.analysis.envelope import envelope
from asi_design.analysis.report import evaluate_report
from asi_design.analysis.summary import RATES, metric_label
from asi_design.cli._adapt import adapted_result, prepare
from asi_design.cli._batch_options import (
    add_run_arguments,
    execute,
    finish,
    parse_blocked,
    print_envelope,
    run_settings,
    usd_layer,
)
from asi_design.cli._common import add_plan_arguments, unmarked
from asi_design.cli._gate import load_checked, with_issues
from asi_design.runs.metrics import plugin_metrics
from asi_design.runs.variant import Batch, make_variant
from asi_design.shooters.registry import check_shooter
from asi_design.sim.records import OUTCOMES

__all__ = ["print_summary", "register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "evaluate",
        help="simulate one design N times and write a report",
        description="Simulate the plan with the shooter N times and report how every occupant ended (evacuated, "
        "harmed, sheltered in a hiding place, still in the building: mean, SD, 95 % CI), time to first "
        "harm, evacuation times, incident length, exit and hiding-place use, shooter trajectories and "
        "a harm heat map. The report folder (default reports/<plan>/) holds results.json, runs.csv, "
        "report.md, report.html, results.usda and runs.sqlite (with --trajectories N, trajectories/ too: the first "
        "N runs' occupants for PedPy); the same command again resumes an interrupted run. "
        "--precision P runs until every rate's 95 % CI is within ±P points.",
    )
    add_plan_arguments(p)
    add_run_arguments(p, precision=True, trajectories=True)
    p.add_argument(
        "--blocked", action="append", default=[], metavar="IDS", help="exit ids to block, comma-separated or repeated"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check = load_checked(args, cell=args.cell)  # refuses what validate rejects, before anything is written
    plan = check.plan
    shooter_id = check_shooter(args.shooter)
    name = Path(args.path).stem
    variant = with_issues(
        make_variant(
            plan,
            name=name,
            blocked=parse_blocked(args.blocked),
            preset=args.preset,
            shooter=args.shooter,
            shooter_id=shooter_id,
            cell=args.cell,
        ),
        check,
    )
    out = Path(args.out or Path("reports") / name)
    batch, adapted = prepare(
        Batch(kind="evaluate", name=plan.name, variants=(variant,), **run_settings(args)), out, args
    )
    ex = execute(batch, out, args)
    try:
        env = envelope(ex.batch, ex.store)
        summary = evaluate_report(
            ex.batch, ex.store, out, precision=ex.precision, layer=usd_layer, adapted=adapted, env=env
        )
        return finish(
            args,
            out,
            ex.stats,
            ex.seconds,
            {"summary": summary} | ({"envelope": env} if env else {}) | adapted_result(adapted),
            lambda: (print_summary(ex.batch, summary, precision=ex.precision), print_envelope(env)),
        )
    finally:
        ex.store.close()


def print_summary(batch, summary: dict, *, precision=None) -> None:
    """The terminal table: the four outcome rates (mean, SD, 95 % CI), times, plugin metrics, how runs ended."""
    v = batch.variants[0]
    print(
        f"{v.plan.name}: {summary['runs']} runs, shooter {v.shooter}, preset {v.preset}, seed {batch.seed}"
        + (f", blocked {', '.join(v.blocked_exits)}" if v.blocked_exits else "")
    )
    if "resolution" in summary:
        print(unmarked(summary["resolution"]["sentence"]).replace("`", ""))
    if precision is not None:
        print(precision.sentence(comparison=False).replace("**", ""))
    rows = []
    for key, label in RATES.items():
        m = summary["metrics"][key]
        rows.append([f"{label} (%)", f"{m['mean']:.2f}", _num(m["sd"]), _ci(m["ci95"])])
    for key, label, count in (
        ("time_to_first_harm", "time to first harm", "runs_with_harm"),
        ("evacuated_50_s", "50 % of evacuees out", "runs_with_evacuees"),
        ("evacuated_90_s", "90 % of evacuees out", "runs_with_evacuees"),
    ):
        t = summary[key]
        if t[count]:
            rows.append([f"{label} (s, {t[count]} runs)", f"{t['mean']:.1f}", _num(t["sd"], 1), _ci(t["ci95"], 1)])
    dur = summary["duration_s"]
    rows.append(["incident length (s)", f"{dur['mean']:.1f}", _num(dur["sd"], 1), _ci(dur["ci95"], 1)])
    digits = {m.name: m.digits for m in plugin_metrics()}
    for key, m in summary["metrics"].items():
        if key not in RATES:
            d = digits.get(key, 2)
            rows.append([metric_label(key), f"{m['mean']:.{d}f}", _num(m["sd"], d), _ci(m["ci95"], d)])
    print(text_table(["metric", "mean", "SD", "95 % CI"], rows))
    print("ended by: " + ", ".join(f"{k.replace('_', ' ')} {n}" for k, n in summary["end_reasons"].items()))
    print("  " + "\n  ".join(f"{k.replace('_', ' ')}: {v}" for k, v in OUTCOMES.items()))


def _num(x, digits: int = 2) -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def _ci(ci, digits: int = 2) -> str:
    lo, hi = ci
    if lo is None or (isinstance(lo, float) and math.isnan(lo)):
        return "–"
    return f"[{lo:.{digits}f}, {hi:.{digits}f}]"
