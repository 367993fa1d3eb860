"""Options and plumbing shared by the commands that simulate: evaluate, compare, batch, study."""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from asi_design.analysis.decide import DecisionResult, run_to_decision
from asi_design.analysis.document import text_table
from asi_design.analysis.envelope import envelope_table
from asi_design.analysis.precision import PrecisionResult, run_to_precision
from asi_design.cli._adapt import add_adapt_argument
from asi_design.cli._common import (
    add_cell_argument,
    add_jobs_argument,
    capped,
    command_line,
    emit_json,
    note_first_compile,
    positive_int,
    say,
    whole_number,
)
from asi_design.cli._gate import add_force_argument
from asi_design.core.defaults import (
    BLOCK,
    EQUIVALENCE_MARGIN,
    MAX_RUNS,
    MAX_TRAJECTORIES,
    PRECISION_MAX_RUNS,
    RUNS,
    SEED,
    smoke_cap,
)
from asi_design.core.errors import ConfigError
from asi_design.runs.envelope import parse_shooters
from asi_design.runs.execute import BatchRun, default_jobs, run_batch
from asi_design.runs.store import RunStore
from asi_design.runs.variant import Batch

__all__ = [
    "Execution",
    "add_run_arguments",
    "add_shooters_argument",
    "execute",
    "finish",
    "parse_blocked",
    "print_envelope",
    "run_settings",
    "say",
    "usd_layer",
]


@dataclass
class Execution:
    """What :func:`execute` did: the open store, the batch as simulated (its run count reached, in
    precision and decide mode), run statistics, seconds, the precision reached and the decision
    reached (each ``None`` outside its mode)."""

    store: RunStore
    batch: Batch
    stats: BatchRun
    seconds: float
    precision: PrecisionResult | None = None
    decision: DecisionResult | None = None


def add_run_arguments(
    p: argparse.ArgumentParser,
    *,
    runs: bool = True,
    sim: bool = True,
    pairing: str | None = None,
    precision: bool = False,
    decide: bool = False,
    trajectories: bool = False,
) -> None:
    """``--runs --seed --preset --shooter`` (when ``sim``), pairing and precision options, and execution.

    Args:
        pairing: ``"independent"`` adds ``--independent`` (compare, batch: paired by default),
            ``"paired"`` adds ``--paired`` (the exits study: independent by default).
        precision: add ``--precision`` and ``--max-runs``.
        decide: add ``--decide``, ``--margin`` and ``--max-runs`` (compare, batch, study).
        trajectories: add ``--trajectories N`` (evaluate, compare, batch).
    """
    g = p.add_argument_group("simulation")
    if runs:
        g.add_argument("--runs", type=_positive, default=None, metavar="N", help=f"runs per variant (default {RUNS})")
        g.add_argument(
            "--seed",
            type=_seed,
            default=None,
            metavar="S",
            help=f"batch seed; same seed, same numbers (default {SEED})",
        )
    if precision:
        g.add_argument(
            "--precision",
            type=_points,
            default=None,
            metavar="P",
            help="instead of a fixed run count, add runs (--block at a time) until the 95 %% CI half-width "
            "of every rate (of a comparison: of every difference from the baseline) is at most P "
            "percentage points",
        )
    if decide:
        g.add_argument(
            "--decide",
            action="store_true",
            help="instead of a fixed run count, add runs (--block at a time) to the baseline and every "
            "design whose verdict is still open, until each design is safer, less safe or "
            "equivalent within --margin on harm and evacuation, or --max-runs is reached",
        )
        g.add_argument(
            "--margin",
            type=_points,
            default=None,
            metavar="M",
            help=f"equivalence margin of the verdicts, percentage points (default {EQUIVALENCE_MARGIN:g})",
        )
    if precision or decide:
        g.add_argument(
            "--max-runs",
            type=_positive,
            default=None,
            metavar="N",
            help=f"with --precision{' or --decide' if decide else ''}: the most runs per variant "
            f"(default {PRECISION_MAX_RUNS})",
        )
    if pairing == "independent":
        g.add_argument(
            "--independent",
            action="store_true",
            help="independent groups: each variant's seed from its name, one-way ANOVA and Tukey HSD "
            "(default: paired: every variant runs the same incidents, compared run by run)",
        )
    elif pairing == "paired":
        g.add_argument(
            "--paired",
            action="store_true",
            help="run every configuration with the same seed (common random numbers) and analyse "
            "differences run by run (default: independent groups, as the study's ANOVAs assume; "
            "--decide always runs paired)",
        )
    if trajectories:
        g.add_argument(
            "--trajectories",
            type=_count,
            default=0,
            metavar="N",
            help="record every occupant's position and state every 0.5 s in the first N runs of each "
            "design: exported for PedPy (trajectories/ in the report folder) and drawn in the "
            "report's replay; changes no number (default 0: none)",
        )
    if sim:
        g.add_argument("--preset", default="default", help="simulation preset: default or paper (default: default)")
        g.add_argument(
            "--shooter",
            default="ppo",
            metavar="NAME|MODEL_DIR",
            help="shooter policy: a registered name (ppo, greedy, random, insider, oracle; none: nobody shoots, "
            "an evacuation with the alarm at 0 s) or a trained model folder (default: ppo, the shipped model)",
        )
        add_shooters_argument(g)
        add_adapt_argument(g)
        add_cell_argument(g)
    e = p.add_argument_group("execution")
    e.add_argument("--out", metavar="DIR", help="report folder (holds runs.sqlite; rerun to resume)")
    add_jobs_argument(e, "local worker processes (default: all cores); changes no number")
    e.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run the blocks on this Dask scheduler instead")
    e.add_argument(
        "--block",
        type=_positive,
        default=None,
        metavar="N",
        help=f"runs per task (default {BLOCK}); does not change any number",
    )
    e.add_argument(
        "--restart",
        action="store_true",
        help="discard the runs stored in the folder when they were made for another configuration",
    )
    add_force_argument(e)


def add_shooters_argument(group) -> None:
    """``--shooters A,B,C``: the vulnerability envelope (every design against each shooter, the same runs)."""
    group.add_argument(
        "--shooters",
        type=_shooter_list,
        default=None,
        metavar="A,B,...",
        help="also run every design against each of these shooters on the same runs (common random "
        "numbers) and show them side by side, e.g. greedy,ppo,insider,oracle: a naive, a learned, an "
        "insider (the plan and where people sat, not where they go) and a fully informed attacker; "
        "the main sections stay with --shooter when it is listed, "
        "else with the first one listed",
    )


def _shooter_list(text: str) -> tuple[str, ...]:
    try:
        return parse_shooters(text)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--shooters ")) from None


def print_envelope(env: dict[str, Any] | None) -> None:
    """The envelope on the terminal: one row per design and shooter, then what it says."""
    if env is None:
        return
    print("against each shooter (same runs):")
    print(text_table(*envelope_table(env, ci=False)))
    for line in env["text"]:
        print(line.replace("`", ""))


def _positive(text: str) -> int:
    n = positive_int(text)
    if n > MAX_RUNS:
        raise argparse.ArgumentTypeError(f"expected at most {MAX_RUNS:,}, got {n:,}")
    return n


def _count(text: str) -> int:
    n = whole_number(text)
    if not 0 <= n <= MAX_TRAJECTORIES:
        raise argparse.ArgumentTypeError(f"expected 0 to {MAX_TRAJECTORIES:,} runs, got {n:,}")
    return n


def _seed(text: str) -> int:
    n = whole_number(text)
    if not 0 <= n < 2**63:
        raise argparse.ArgumentTypeError(f"expected a seed in 0..2^63-1, got {n}")
    return n


def _points(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected percentage points, got {text!r}") from None
    if not (math.isfinite(v) and 0 < v < 100):
        raise argparse.ArgumentTypeError(f"expected percentage points between 0 and 100, got {text}")
    return v


def run_settings(args: argparse.Namespace, *, file_runs: bool = False) -> dict[str, Any]:
    """``runs``, ``seed``, ``block``, pairing and precision as the user gave them, the shared defaults otherwise.

    At the smoke-test size the run counts are cut (``ASI_DESIGN_SMOKE``); with ``file_runs`` (a
    batch file, whose ``runs:`` decides the count) the caller cuts its own.

    Raises:
        ConfigError: ``--precision`` together with ``--runs``, or ``--max-runs`` without ``--precision``.
    """
    out: dict[str, Any] = {
        "runs": args.runs or RUNS,
        "seed": SEED if args.seed is None else args.seed,
        "block": args.block or BLOCK,
    }
    if getattr(args, "trajectories", 0):
        out["trajectories"] = int(args.trajectories)
    if getattr(args, "independent", False):
        out["paired"] = False
    elif hasattr(args, "paired"):
        out["paired"] = bool(args.paired)
    precision = getattr(args, "precision", None)
    decide = getattr(args, "decide", False)
    if getattr(args, "margin", None) is not None:
        out["margin"] = float(args.margin)
    if precision is not None and decide:
        raise ConfigError("--decide and --precision each decide the run count: give one of them")
    if precision is not None or decide:
        flag = "--precision" if precision is not None else "--decide"
        if args.runs is not None:
            raise ConfigError(f"{flag} decides the run count: leave out --runs (cap it with --max-runs)")
        if precision is not None:
            out["precision"] = precision
        else:
            out["decide"] = True
        out["max_runs"] = capped(args, "max_runs", args.max_runs or PRECISION_MAX_RUNS, "--max-runs")
        out["runs"] = min(out["block"], out["max_runs"])
    elif getattr(args, "max_runs", None) is not None:
        raise ConfigError("--max-runs goes with --precision" + (" or --decide" if hasattr(args, "decide") else ""))
    elif not file_runs:
        out["runs"] = capped(args, "runs", out["runs"], "runs per variant")
    return out


def parse_blocked(values) -> list[str]:
    """``--blocked a,b --blocked c`` -> ``[a, b, c]``."""
    return [b.strip() for arg in values or () for b in str(arg).split(",") if b.strip()]


def execute(batch: Batch, out_dir: Path, args: argparse.Namespace) -> Execution:
    """Open (or resume) the folder's run store for ``batch`` and simulate what is missing.

    In precision mode (``batch.precision``) runs are added in rounds until the target holds
    (:func:`~asi_design.analysis.precision.run_to_precision`); ``Execution.batch`` then has the
    run count reached. The caller writes the report and closes ``Execution.store``.

    Nothing is left half-written: when the command fails (a plugin's error, Ctrl-C) before a
    single run is stored, the ``runs.sqlite`` it created is removed, and so are the folders it
    created for it (``--out DIR`` is then gone again, or stays empty when it existed before). A
    store that holds runs, or that was there before, stays: the same command resumes it.
    """
    t0 = time.perf_counter()
    note_first_compile(args)
    batch = _smoke_incidents(args, batch)
    out_dir = Path(out_dir)
    created = _missing_folders(out_dir)
    path = out_dir / "runs.sqlite"
    existed = path.exists()
    out_dir.mkdir(parents=True, exist_ok=True)
    try:
        store = RunStore(path)
    except BaseException:
        _discard(None, path, existed, created)
        raise
    try:
        info = store.open_batch(batch.config(), command=command_line(args), restart=getattr(args, "restart", False))
        if info.resumed:
            store.check()
            if batch.decide or batch.precision is not None:  # the count is an outcome: no total to give
                have = sum(store.count(v.name) for v in batch.variants)
                of = ""
            else:
                have = sum(min(store.count(v.name), batch.runs) for v in batch.variants)
                of = f" of {batch.runs * len(batch.variants)}"
            if have:
                say(args, f"resuming {out_dir / 'runs.sqlite'}: {have}{of} runs already stored")
        progress = False if getattr(args, "quiet", False) else None
        total = BatchRun()

        asked = args.jobs or default_jobs()
        jobs = args.jobs if smoke_cap("jobs", asked) == asked else smoke_cap("jobs", asked)  # smoke: in-process

        def run(b: Batch) -> BatchRun:
            st = run_batch(b, store, jobs=jobs, scheduler=args.scheduler, progress=progress)
            total.new_runs += st.new_runs
            total.tasks += st.tasks
            total.worker_seconds += st.worker_seconds
            total.world_seconds += st.world_seconds
            return st

        precision = decision = None
        if batch.decide:
            batch, decision = run_to_decision(batch, store, run)
            left = len(decision.open)
            say(
                args,
                f"decide: {decision.total_runs:,} runs in {decision.rounds} rounds; "
                + (
                    f"{left} verdict{'s' if left != 1 else ''} left open at --max-runs {decision.max_runs}"
                    if left
                    else "every verdict settled"
                ),
            )
        elif batch.precision is not None:
            batch, precision = run_to_precision(batch, store, run)
            say(
                args,
                f"precision ±{precision.target:g} points "
                + ("reached" if precision.met else "not reached")
                + f" with {batch.runs} runs per variant "
                f"(widest half-width ±{precision.reached:.2f})",
            )
        else:
            run(batch)
    except BaseException:
        _discard(store, path, existed, created)
        raise
    total.seconds = time.perf_counter() - t0
    if not getattr(args, "quiet", False) and sys.stderr.isatty():  # where the bar was: what comes next
        print("writing the report (figures, the replay, results.usda) ...", file=sys.stderr)
    return Execution(
        store=store, batch=batch, stats=total, seconds=total.seconds, precision=precision, decision=decision
    )


def _missing_folders(folder: Path) -> list[Path]:
    """``folder`` and those of its parents that do not exist yet, deepest first."""
    out = []
    for f in (folder, *folder.parents):
        if f.exists():
            break
        out.append(f)
    return out


def _discard(store: RunStore | None, path: Path, existed: bool, created: list[Path]) -> None:
    """Close ``store``; remove it and the ``created`` folders when this command made it and it holds no run."""
    empty = False
    if store is not None:
        try:
            empty = store.count() == 0
        except Exception:  # an unusable store: only a new one is ours to remove
            empty = True
        store.close()
    elif not existed:
        empty = True
    if existed or not empty:
        return
    for suffix in ("", "-wal", "-shm", "-journal"):
        path.with_name(path.name + suffix).unlink(missing_ok=True)
    for folder in created:
        try:
            folder.rmdir()  # only when empty: nothing of anyone else's is removed
        except OSError:
            break


def _smoke_incidents(args: argparse.Namespace, batch: Batch) -> Batch:
    """``batch`` with every variant's incident cut to the smoke-test size (``time_cap``) when that is set."""
    variants = []
    for v in batch.variants:
        cap = capped(args, "time_cap", math.ceil(v.sim.time_cap), "the incident (s)")
        variants.append(v if cap >= v.sim.time_cap else dataclasses.replace(v, sim=v.sim.replace(time_cap=float(cap))))
    return dataclasses.replace(batch, variants=tuple(variants))


def usd_layer(path: Path, plan, data: dict) -> Path:
    """The results layer writer the reports are handed (:data:`asi_design.analysis.layer.LayerWriter`)."""
    from asi_design.io.usd_results import write_results_layer  # pxr loads only when a layer is written

    return write_results_layer(path, plan, data)


def finish(
    args: argparse.Namespace, out: Path, stats, seconds: float, result: dict[str, Any], show: Callable[[], None]
) -> int:
    """How every simulating command ends: ``result`` as JSON (``--json``) or ``show()`` and the report's path, then the timing."""
    if args.json:
        emit_json(
            args,
            {
                "ok": True,
                "report": out / "report.html",
                "results": out / "results.json",
                "new_runs": stats.new_runs,
                **result,
            },
        )
    else:
        show()
        print(f"report: {out / 'report.html'}")
    say(args, f"{stats.new_runs} new runs in {seconds:.1f} s")
    return 0
