"""``asi-design search SEARCH.yaml``: the design changes that cut harm most, within a budget."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from asi_design.cli._common import capped, emit_json, note_first_compile, say
from asi_design.core.errors import ConfigError

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "search",
        help="search a plan's candidate changes for the designs that cut harm most within a budget",
        description="Read a search file (asi_search: 1: a base plan, candidate changes with costs, a budget, "
        "objectives; docs/search.md), let Optuna propose designs (TPE for one objective, NSGA-II for several), "
        "race each against the baseline on paired runs (a design shown worse than the best so far stops "
        "early), run the best on until each difference has a 95 % CI within --precision, and write a "
        "report: the recommended designs with their verdicts, the Pareto front of effect against cost, the "
        "history, the designs as plan files and one USD variant set. Rerun the same command to resume.",
        epilog="example: asi-design search examples/office_search.yaml --trials 20 --out reports/office-search",
    )
    p.add_argument("file", metavar="SEARCH.yaml", help="the search file")
    p.add_argument("--trials", type=int, default=20, help="designs to try (default: 20)")
    p.add_argument("--out", metavar="DIR", help="report folder (default: reports/search-<file>/; rerun to resume)")
    p.add_argument(
        "--jobs", type=int, default=None, metavar="N", help="trials raced at once, their runs on this many processes"
    )
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run the simulations on this Dask cluster")
    p.add_argument(
        "--precision",
        type=float,
        default=None,
        help="CI half-width of the final designs (default: the file's, 3 points)",
    )
    p.add_argument("--seed", type=int, default=None, help="the search's seed (default: the file's)")
    p.add_argument("--shooter", default="ppo", metavar="NAME|MODEL_DIR", help="shooter when the file names none")
    p.add_argument(
        "--shooters",
        metavar="A,B,...",
        help="every design against each of these shooters (replaces the file's shooters:); the objective is "
        "the worst of them, or their mean with the file's against: mean",
    )
    p.set_defaults(func=run)


def _smoke(args: argparse.Namespace, sf):
    """The file's race and incident cut to the smoke-test size (``ASI_DESIGN_SMOKE``), saying so."""
    rc = sf.racing
    start = max(2, capped(args, "runs", rc.start, "racing.start"))
    racing = dataclasses.replace(
        rc,
        start=start,
        step=capped(args, "runs", rc.step, "racing.step"),
        max_runs=max(start, capped(args, "max_runs", rc.max_runs, "racing.max_runs")),
        final_max_runs=max(start, capped(args, "max_runs", rc.final_max_runs, "racing.final_max_runs")),
    )
    cap = capped(args, "time_cap", 300, "the incident (s)")
    sim = {**sf.sim, "time_cap": float(min(cap, sf.sim.get("time_cap", cap)))} if cap < 300 else sf.sim
    return dataclasses.replace(sf, racing=racing, sim=sim)


def run(args: argparse.Namespace) -> int:
    # `asi-design --help` imports every command's module: the search's own (Optuna among them) load here
    from asi_design.search import prepare
    from asi_design.search.report import search_report
    from asi_design.search.run import run_search

    if args.trials < 1 or args.trials > 10_000:
        raise ConfigError(f"--trials must be a whole number in 1..10000, got {args.trials}")
    if args.precision is not None and not 0 < args.precision < 100:
        raise ConfigError(f"--precision must be a number of points in (0, 100), got {args.precision}")
    if args.jobs is not None and args.jobs < 1:
        raise ConfigError(f"--jobs must be >= 1, got {args.jobs}")
    shooters = tuple(x.strip() for x in args.shooters.split(",") if x.strip()) if args.shooters else None
    sf, plan, space, ids = prepare(args.file, shooter=args.shooter, shooters=shooters)  # every check, before any write
    sf = _smoke(args, sf)
    trials = capped(args, "trials", args.trials, "--trials")
    jobs = None if args.jobs is None else capped(args, "jobs", args.jobs, "--jobs")
    out = Path(args.out or Path("reports") / f"search-{Path(args.file).stem}")
    quiet = getattr(args, "quiet", False)

    def tell(tr) -> None:
        if quiet or getattr(args, "json", False):
            return
        what = tr.design.label() if tr.design else tr.reason
        diff = f"{tr.interval.mean:+.1f} [{tr.interval.low:+.1f}, {tr.interval.high:+.1f}]" if tr.interval else ""
        print(
            f"trial {tr.number}: {tr.state.lower()} {diff} {tr.runs or ''} {'runs' if tr.runs else ''}: {what}".replace(
                "  ", " "
            ),
            file=sys.stderr,
        )

    note_first_compile(args)
    res = run_search(
        sf,
        plan,
        space,
        out,
        trials=trials,
        shooter_ids=ids,
        jobs=jobs,
        scheduler=args.scheduler,
        precision=args.precision,
        seed=args.seed,
        progress=not quiet and sys.stderr.isatty(),
        on_trial=tell,
    )
    try:
        result = search_report(res, out)
    finally:
        res.store.close()
    if getattr(args, "json", False):
        emit_json(args, {"ok": True, "report": out / "report.html", "results": out / "results.json", **result})
        return 0
    for r in result["recommended"]:
        print(
            f"#{r['rank']} {r['label']}: cost {r['cost']:g}, difference {r['difference']:+.1f} "
            f"[{r['ci95'][0]:+.1f}, {r['ci95'][1]:+.1f}] over {r['runs']} paired runs"
            + (f": {r['verdict']}" if r["verdict"] else "")
        )
    if not result["recommended"]:
        print("no design completed (see the report's trials table)")
    print(f"report: {out / 'report.html'}")
    say(args, f"{res.simulated_runs} new runs in {res.wall_s:.1f} s")
    return 0
