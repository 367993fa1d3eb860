"""``asi-design render PATH --out plan.png``: draw a floor plan as PNG, SVG or PDF (``--out DIR`` names it after the plan)."""

from __future__ import annotations

import argparse
from pathlib import Path

from asi_design.cli._common import add_cell_argument, add_plan_arguments, emit_json, load_from_args, output_file
from asi_design.drawing.grid_view import grid_overlay
from asi_design.drawing.render import check_image_path, render_plan
from asi_design.elements.apply import apply_elements
from asi_design.world.build import build_world

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "render",
        help="draw a floor plan (PNG, SVG or PDF)",
        description="Draw walls, doors, exits, the main entrance, hiding places, obstacles, design elements "
        "(wing walls, glazed partitions, lockable doors, ...) and the shooter spawn, with scale bar, "
        "north arrow and legend. The image appears only when complete.",
    )
    add_plan_arguments(p)
    p.add_argument(
        "--out",
        "-o",
        "--output",
        dest="out",
        required=True,
        metavar="IMAGE|DIR",
        help="image to write, its suffix picks the format (.png, .svg, .pdf); or a folder, to write "
        "<plan>.<--format> there (-o and --output are the same)",
    )
    p.add_argument(
        "--format",
        choices=("png", "svg", "pdf"),
        default="png",
        help="image format when --out is a folder (default png)",
    )
    p.add_argument("--dpi", type=int, default=150, help="pixels per inch for PNG (default 150)")
    p.add_argument("--title", help="title (default: the plan's name)")
    g = p.add_argument_group("simulation grid")
    g.add_argument(
        "--grid",
        nargs="?",
        const="nearest",
        choices=("nearest", "distance", "layers"),
        help="overlay the rasterised world: catchment areas by nearest goal (default), "
        "distance to the nearest goal, or the raster layers",
    )
    add_cell_argument(g)
    g.add_argument(
        "--blocked", action="append", default=[], metavar="IDS", help="exit ids to block, comma-separated or repeated"
    )
    p.set_defaults(func=run)


def _overlays(args: argparse.Namespace, plan) -> list:
    """Layers drawn on top of the plan, each ``f(ax, artists)``; options that add one go here."""
    overlays = []
    if getattr(args, "grid", None):
        blocked = [b.strip() for arg in args.blocked for b in arg.split(",") if b.strip()]
        from asi_design.cli._gate import fits_memory  # the memory estimate (issue 32): before rasterising

        fits_memory(args, plan, cell=args.cell, processes=1)
        grid, nav = build_world(plan, cell=args.cell, blocked_exits=blocked)
        overlays.append(grid_overlay(grid, nav, field=args.grid))
    return overlays


def run(args: argparse.Namespace) -> int:
    out = check_image_path(output_file(args.out, Path(args.path).stem, f".{args.format}", option="--format"))
    # checked before loading: a typo in --out should not cost a parse

    plan = apply_elements(load_from_args(args))  # draw the design elements the plan file lists
    render_plan(plan, out, title=args.title, dpi=args.dpi, overlays=_overlays(args, plan))
    if args.json:
        emit_json(args, {"ok": True, "output": out, "plan": plan.name})
    elif not args.quiet:
        print(f"wrote {out}")
    return 0
