"""The ``asi-design`` command line.

Each subcommand lives in its own module under ``asi_design.cli`` and exposes
``register(subparsers)``, which adds its parser and sets ``func(args) -> int``. Errors derived
from :class:`~asi_design.core.errors.AsiDesignError` become one line on stderr and their exit code
(:data:`~asi_design.core.errors.EXIT_CODES`, listed by ``--help``); ``--disable-plugin NAME`` leaves
a plugin out of this command (as does the environment variable ``ASI_DESIGN_DISABLE_PLUGINS``).

Every command, and every sub-subcommand (``study exits``, ``plugins list``), takes the three
global flags before or after its name: ``--debug`` (tracebacks), ``--quiet`` (no progress bars
or messages, only results and errors) and ``--json`` (the result as one JSON object on stdout;
an error as ``{"ok": false, "error": ..., "exit_code": ...}`` there too).
"""

from __future__ import annotations

import argparse
import gc
import importlib
import json
import os
import sys
import traceback
import warnings

from asi_design.core.errors import EXIT_CODES, AsiDesignError
from asi_design.core.extras import missing_extra
from asi_design.core.version import __version__
from asi_design.plugins.manager import DISABLE_ENV, disable_plugins

__all__ = ["COMMANDS", "GLOBAL_FLAGS", "QUICK_START", "build_parser", "main", "run"]

# Module names under asi_design.cli, in the order `--help` lists them.
COMMANDS: tuple[str, ...] = (
    "evaluate",
    "compare",
    "batch",
    "study",
    "search",
    "simulate",
    "validate",
    "render",
    "convert",
    "generate",
    "train",
    "imitate",
    "export_model",
    "power",
    "plugins",
)


#: The three lines ``asi-design --help`` ends with: check a plan, evaluate it, compare a change.
QUICK_START = """quick start:
  asi-design validate layouts/office.usda                                 # is the plan usable?
  asi-design evaluate layouts/office.usda --out reports/office            # 100 runs, report.html
  asi-design compare layouts/office.yaml examples/office_wing_walls.yaml  # is the change safer?"""

GLOBAL_FLAGS: dict[str, str] = {
    "--debug": "show tracebacks on errors",
    "--quiet": "no progress bars or messages: only results and errors",
    "--json": 'print the result as one JSON object (errors too, as {"ok": false, ...})',
}


def exit_codes_text() -> str:
    """The exit-status table of ``asi-design --help``."""
    return "exit status:\n" + "\n".join(f"  {code:<4} {text}" for code, text in EXIT_CODES.items())


def _add_global_flags(parser: argparse.ArgumentParser, *, top: bool) -> None:
    """``--debug --quiet --json`` on ``parser`` and every parser below it.

    Below the top they default to ``SUPPRESS``, so ``asi-design --quiet evaluate`` and
    ``asi-design evaluate --quiet`` mean the same and neither undoes the other.
    """
    have = parser._option_string_actions
    for flag, text in GLOBAL_FLAGS.items():
        if flag not in have:
            parser.add_argument(flag, action="store_true", help=text, **({} if top else {"default": argparse.SUPPRESS}))
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                _add_global_flags(sub, top=False)


class _Parser(argparse.ArgumentParser):
    """Usage errors in one line, like every other error (``--help`` shows the usage)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The whole command line; with ``command`` (a name as typed: ``evaluate``, ``export-model``), that one only.

    Each command's module imports what its work needs (the report's figures, the simulator,
    training), so registering one command rather than thirteen spares the main job a few hundred
    milliseconds of imports. ``--help``, a missing or misspelled command get the whole parser.
    """
    parser = _Parser(
        prog="asi-design",
        description="How a floor plan fares in an active-shooter incident, before it is built.",
        epilog=exit_codes_text() + "\n\n--debug, --quiet and --json go before or after any command.\n\n" + QUICK_START,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"asi-design {__version__}")
    parser.add_argument(
        "--disable-plugin",
        action="append",
        default=[],
        metavar="NAME",
        help=f"leave the plugin NAME (its entry-point name, see 'plugins list') out of this command; "
        f"repeatable; {DISABLE_ENV}=a,b does the same",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    names = [_module_of(command)] if command is not None and _module_of(command) in COMMANDS else COMMANDS
    for name in names:
        module_name = f"asi_design.cli.{name}"
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name != module_name:  # a real missing dependency, not an absent command
                raise
            continue
        module.register(sub)
    _add_global_flags(parser, top=True)
    return parser


def _module_of(command: str) -> str:
    return command.replace("-", "_")


def _command_in(argv: list[str]) -> str | None:
    """The command ``argv`` names: its first word that is neither an option nor an option's value."""
    skip = False
    for word in argv:
        if skip:
            skip = False
        elif word == "--disable-plugin":
            skip = True
        elif word in ("--help", "-h", "--version"):
            return None  # before any command: the top-level help or version
        elif not word.startswith("-"):
            return word
    return None


def _json_error(exc: AsiDesignError, args) -> None:
    """With ``--json``, the error as a JSON object on stdout too (unless the command printed its own)."""
    if args is not None and getattr(args, "json", False) and not getattr(args, "json_printed", False):
        print(json.dumps({"ok": False, "error": str(exc), "exit_code": exc.exit_code}))


def _what(args, argv: list[str]) -> str:
    """``asi-design convert`` as the subject of a missing-extra sentence."""
    command = getattr(args, "command", None) or _command_in(argv)
    return f"asi-design {command}" if command else "asi-design"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    args = None
    try:
        parser = build_parser(_command_in(argv))
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # --help, --version and usage errors: argparse has printed them
            return exc.code if isinstance(exc.code, int) else 0
        env = [n for n in os.environ.get(DISABLE_ENV, "").split(",") if n.strip()]
        disable_plugins([*env, *args.disable_plugin] if args.disable_plugin else None)
        if not getattr(args, "func", None):
            parser.print_help()
            return 2
        with warnings.catch_warnings():
            if not debug:  # numpy and library warnings are not the user's business; --debug shows them
                warnings.simplefilter("ignore")
            return int(args.func(args) or 0)
    except (AsiDesignError, ModuleNotFoundError) as exc:
        err = exc if isinstance(exc, AsiDesignError) else missing_extra(exc, _what(args, argv))
        if err is None:  # not an optional extra: a broken install, shown as such
            raise
        if debug:
            traceback.print_exc()
        print(f"asi-design: error: {err}", file=sys.stderr)
        _json_error(err, args)
        return err.exit_code
    except KeyboardInterrupt:
        print("asi-design: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


def run(argv: list[str] | None = None) -> int:
    """The installed ``asi-design`` command: :func:`main`, then an exit without a last garbage collection.

    After a command the heap holds numba, scipy, matplotlib and the runs' records; CPython's
    final collection of it took 0.4-0.6 s of every command on the development machine
    (``benchmarks/bench_evaluate.py``, stage ``exit``). :func:`gc.freeze` takes those objects
    out of the collector's reach: the process is about to end and the operating system frees
    its memory, and every file and the run store are closed before :func:`main` returns.
    Call :func:`main` (as the tests do) to stay in a long-lived process.
    """
    code = main(argv)
    gc.freeze()
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run())
