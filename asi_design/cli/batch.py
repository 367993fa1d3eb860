"""``asi-design batch FILE.yaml``: many variants from one batch file, with the study's statistics."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from asi_design.analysis.comparison import comparison_report
from asi_design.analysis.envelope import envelope
from asi_design.analysis.report import evaluate_report
from asi_design.cli._adapt import adapted_result, add_adapt_argument, prepare
from asi_design.cli._batch_options import (
    add_run_arguments,
    add_shooters_argument,
    execute,
    finish,
    print_envelope,
    run_settings,
    usd_layer,
)
from asi_design.cli._common import add_memory_argument, capped
from asi_design.cli._gate import fits_memory, tell_batch
from asi_design.cli.compare import print_comparison
from asi_design.cli.evaluate import print_summary
from asi_design.core.defaults import BLOCK
from asi_design.runs.envelope import main_variants
from asi_design.runs.variant import batch_from_file

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "batch",
        help="simulate the variants a batch file lists and compare them",
        description="Read a batch file (asi_batch: 1; a base plan, variants with blocked exits, added design "
        "elements, sim overrides, shooters and sweeps), simulate every variant and compare them with "
        "the first as `compare` does (paired by default; --independent for independent groups). "
        "Default report folder: reports/<file>/. See docs/usage.md for the format.",
    )
    p.add_argument("file", metavar="FILE.yaml", help="the batch file")
    add_run_arguments(p, sim=False, pairing="independent", precision=True, decide=True, trajectories=True)
    p.add_argument(
        "--shooter",
        default="ppo",
        metavar="NAME|MODEL_DIR",
        help="shooter for variants whose file names none (default: ppo)",
    )
    add_shooters_argument(p)
    add_adapt_argument(p)
    add_memory_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    settings = run_settings(args, file_runs=True)
    # every plan and variant through the design check: refused as validate would, before anything is written
    batch = batch_from_file(
        args.file,
        shooter=args.shooter,
        runs=args.runs,
        seed=args.seed,
        block=args.block or BLOCK,
        paired=settings.get("paired", True),
        force=args.force,
        fits=lambda plan, cell: fits_memory(args, plan, cell=cell),  # before each plan is rasterised
    )
    batch = dataclasses.replace(batch, runs=capped(args, "runs", batch.runs, "runs per variant"))
    if "precision" in settings:
        batch = dataclasses.replace(
            batch, runs=settings["runs"], precision=settings["precision"], max_runs=settings["max_runs"]
        )
    if settings.get("decide"):
        batch = dataclasses.replace(batch, runs=settings["runs"], decide=True, max_runs=settings["max_runs"])
    if "margin" in settings:
        batch = dataclasses.replace(batch, margin=settings["margin"])
    batch = dataclasses.replace(batch, trajectories=settings.get("trajectories", 0))
    out = Path(args.out or Path("reports") / Path(args.file).stem)
    batch, adapted = prepare(batch, out, args)
    tell_batch(args, batch)
    ex = execute(batch, out, args)
    try:
        env = envelope(ex.batch, ex.store)
        tail = ({"envelope": env} if env else {}) | adapted_result(adapted)
        if len(main_variants(ex.batch).variants) == 1:
            summary = evaluate_report(
                ex.batch, ex.store, out, precision=ex.precision, layer=usd_layer, adapted=adapted, env=env
            )
            return finish(
                args,
                out,
                ex.stats,
                ex.seconds,
                {"summary": summary} | tail,
                lambda: (print_summary(ex.batch, summary, precision=ex.precision), print_envelope(env)),
            )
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
            {"comparison": comparison} | tail,
            lambda: (
                print_comparison(ex.batch, ex.store, comparison, precision=ex.precision, decision=ex.decision),
                print_envelope(env),
            ),
        )
    finally:
        ex.store.close()
