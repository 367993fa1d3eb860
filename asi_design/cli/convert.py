"""``asi-design convert A B``: rewrite a plan in another format (by suffix: .yaml, .usda, .usd, .usdc)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from asi_design.cli._common import add_plan_arguments, emit_json, load_from_args, output_file
from asi_design.core.errors import ConfigError, PlanError, PlanFormatError
from asi_design.io.registry import save_plan

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "convert",
        help="convert a floor plan between formats",
        description="Read a plan and write it in the format the output suffix names "
        "(.yaml/.yml, .usda/.usd/.usdc). The output appears only when complete.",
    )
    add_plan_arguments(p)
    p.add_argument("output", nargs="?", help="file to write; its suffix picks the format (or --out)")
    p.add_argument("--out", metavar="FILE|DIR", help="file to write, or a folder for <plan>.<--to>")
    p.add_argument("--to", choices=("yaml", "usda", "usdc", "usd"), help="format when --out is a folder")
    p.set_defaults(func=run)


def _same_file(a: Path, b: Path) -> bool:
    if b.exists():
        try:
            return os.path.samefile(a, b)
        except OSError:
            pass
    return a.resolve() == b.resolve()


def run(args: argparse.Namespace) -> int:
    if args.output and args.out:
        raise ConfigError(f"two outputs: {args.output} and --out {args.out}; give one")
    if not (args.output or args.out):
        raise ConfigError("convert needs an output: asi-design convert PLAN OUT.usda (or --out)")
    src = Path(args.path)
    dst = output_file(args.output or args.out, src.stem, f".{args.to}" if args.to else None, option="--to")
    if _same_file(src, dst):
        raise PlanFormatError("output is the input file; refusing to overwrite it", path=str(dst))
    plan = load_from_args(args)
    try:
        save_plan(plan, dst)
    except PlanError as exc:
        raise exc.located(path=str(dst)) from exc
    if args.json:
        emit_json(
            args,
            {
                "ok": True,
                "output": dst,
                "plan": plan.name,
                "walls": len(plan.walls),
                "exits": len(plan.exits),
                "hiding_places": len(plan.hiding_places),
            },
        )
    elif not args.quiet:
        print(
            f"wrote {dst} ({plan.name}: {len(plan.walls)} walls, {len(plan.exits)} exits, "
            f"{len(plan.hiding_places)} hiding places)"
        )
    return 0
