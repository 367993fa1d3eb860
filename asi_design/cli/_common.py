"""Arguments and helpers shared by the subcommands that read a plan."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path
from typing import Any

from asi_design.core.canonical import plain
from asi_design.core.defaults import CELL, CELL_RANGE, SMOKE_ENV, cell_problem, smoke_cap
from asi_design.core.errors import ConfigError
from asi_design.io.registry import load_plan
from asi_design.plan.floorplan import FloorPlan

__all__ = [
    "add_cell_argument",
    "add_jobs_argument",
    "add_memory_argument",
    "add_plan_arguments",
    "capped",
    "cell_size",
    "command_line",
    "emit_json",
    "load_from_args",
    "memory_size",
    "output_file",
    "plan_options",
    "positive_int",
    "say",
    "unmarked",
    "whole_number",
]


def add_plan_arguments(parser: argparse.ArgumentParser, *, nargs: str | None = None) -> None:
    """``PATH`` plus the import options some formats take (IFC: storey, entrance; IFC and USD: hiding rooms, sidecar)."""
    parser.add_argument("path", nargs=nargs, help="floor plan: .yaml, .usda/.usd/.usdc, .ifc or .dxf")
    g = parser.add_argument_group("import options (IFC, USD from other tools)")
    g.add_argument(
        "--storey", help="IFC: evaluate this storey alone (default: every storey the stairs join to the ground floor)"
    )
    g.add_argument("--entrance", help="id, name or GlobalId of the door to use as main entrance")
    g.add_argument(
        "--hiding-space",
        action="append",
        default=[],
        metavar="NAME",
        help="room (IfcSpace or USD space prim: LongName, Name, GlobalId) to use as a hiding place (repeatable)",
    )
    g.add_argument(
        "--hiding-usage",
        action="append",
        default=[],
        metavar="WORD",
        help="use every room whose LongName, Name, ObjectType or category contains WORD as a hiding "
        "place, e.g. office (repeatable)",
    )
    g.add_argument(
        "--sidecar",
        help="YAML file with hiding places and overrides for an IFC model or a foreign USD stage, "
        "or the layer mapping of a DXF drawing (default: PLAN.dxf.yaml beside it)",
    )


def plan_options(args: argparse.Namespace) -> dict:
    """The loader options the user set, leaving out those left at their defaults."""
    opts = {
        "storey": getattr(args, "storey", None),
        "entrance": getattr(args, "entrance", None),
        "hiding_spaces": tuple(getattr(args, "hiding_space", None) or ()) or None,
        "hiding_usage": tuple(getattr(args, "hiding_usage", None) or ()) or None,
        "sidecar": getattr(args, "sidecar", None),
    }
    return {k: v for k, v in opts.items() if v is not None}


def load_from_args(args: argparse.Namespace, path: str | None = None) -> FloorPlan:
    return load_plan(path or args.path, **plan_options(args))


def cell_size(text: str) -> float:
    """``--cell``: a cell size within :data:`~asi_design.core.defaults.CELL_RANGE`, as argparse wants it."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a cell size in metres, got {text!r}") from None
    problem = cell_problem(value)
    if problem is not None:
        raise argparse.ArgumentTypeError(problem)
    return value


def add_cell_argument(group) -> None:
    """``--cell`` with the shared default and range."""
    lo, hi = CELL_RANGE
    group.add_argument(
        "--cell",
        type=cell_size,
        default=CELL,
        metavar="M",
        help=f"grid cell size in metres, {lo:g}-{hi:g} (default {CELL:g})",
    )
    add_memory_argument(group)


def memory_size(text: str) -> int:
    """``--memory-limit``: a size (``2GB``, ``500MB``, a plain number of MiB) in bytes, as argparse wants it."""
    from asi_design.world.cost import parse_memory

    try:
        return parse_memory(text)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_memory_argument(group) -> None:
    """``--memory-limit``: the budget the plan's estimated memory must fit (every command with ``--cell``)."""
    from asi_design.world.cost import BUDGET_SHARE

    group.add_argument(
        "--memory-limit",
        type=memory_size,
        default=None,
        metavar="SIZE",
        help="refuse, before any work, a plan whose estimated peak memory exceeds SIZE (2GB, 500MB, "
        f"or MiB; default {BUDGET_SHARE * 100:.0f} %% of the memory available)",
    )


def add_jobs_argument(group, what: str = "local worker processes (default: all cores)") -> None:
    """``--jobs N``: how much runs at once; every command whose work runs in parallel takes it."""
    group.add_argument("--jobs", type=positive_int, default=None, metavar="N", help=what)


def whole_number(text: str) -> int:
    """``int(text)``, or argparse's one-line refusal; the option types below bound it."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None


def positive_int(text: str) -> int:
    """A whole number >= 1, as argparse wants it (``--jobs``, ``--runs``)."""
    n = whole_number(text)
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected a number >= 1, got {n}")
    return n


def output_file(out: str, stem: str, suffix: str | None, *, option: str) -> Path:
    """``--out``: a file (its suffix picks the format), or a folder (made if missing) for ``stem + suffix``.

    A path that is an existing folder, ends in a slash or has no suffix is a folder; a folder
    needs ``suffix`` (from the command's format ``option``), else a :class:`ConfigError` says so.
    """
    p = Path(out)
    if p.is_dir() or out.endswith(("/", "\\")) or not p.suffix:
        if suffix is None:
            raise ConfigError(f"--out {out} is a folder: name the format with {option}, or give a file name")
        p.mkdir(parents=True, exist_ok=True)
        return p / f"{stem}{suffix}"
    return p


def emit_json(args: argparse.Namespace, obj: Any) -> None:
    """``--json``: ``obj`` as one JSON document on stdout (NaN as null); marks it printed for ``main``."""
    sys.stdout.write(json.dumps(plain(obj), indent=2, ensure_ascii=False) + "\n")
    args.json_printed = True


def unmarked(text: str) -> str:
    """A report line for the terminal: without Markdown's bold and italics."""
    return text.replace("**", "").replace("*", "")


def say(args: argparse.Namespace, text: str) -> None:
    """A progress line on stderr, unless ``--quiet``."""
    if not getattr(args, "quiet", False):
        print(text, file=sys.stderr)


FIRST_COMPILE = (
    "compiling the simulator for this machine, once: a minute or two on two cores "
    "(every later command starts in seconds)"
)


def note_first_compile(args: argparse.Namespace) -> None:
    """Say :data:`FIRST_COMPILE` on stderr (unless ``--quiet``) when the compiled kernel is not cached yet."""
    from asi_design.sim.compiled import compiled_before  # numba's cache layout, read only here

    if compiled_before() is False:
        say(args, FIRST_COMPILE)


def capped(args: argparse.Namespace, what: str, value: int, label: str) -> int:
    """``value`` cut to the smoke-test size when :data:`~asi_design.core.defaults.SMOKE_ENV` is set, saying so.

    ``what`` is a key of :data:`~asi_design.core.defaults.SMOKE`; ``label`` names the count in the
    line on stderr (``runs per variant``, ``--steps``).
    """
    out = smoke_cap(what, value)
    said = getattr(args, "smoke_said", set())
    if out != value and (label, value) not in said:
        args.smoke_said = said | {(label, value)}
        say(args, f"{SMOKE_ENV} is set: {label} {value:,} cut to {out:,} (smoke-test size; the numbers mean nothing)")
    return out


def command_line(args: argparse.Namespace) -> str:
    """The command as typed (``asi-design ...``), for the records a command leaves."""
    prog = Path(sys.argv[0]).name if sys.argv else ""
    if prog in ("asi-design", "__main__.py"):
        return shlex.join(["asi-design", *sys.argv[1:]])
    return f"asi-design {getattr(args, 'command', '')}".strip()
