"""``--debug``, ``--quiet`` and ``--json`` on every command, before or after it; exit codes listed.

The README says every command takes them: that must hold for every command ``build_parser``
knows, sub-commands included (``study exits``, ``plugins list``), so a new command cannot forget.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from asi_design.cli import COMMANDS, GLOBAL_FLAGS, build_parser
from asi_design.core.errors import EXIT_CODES

ROOT = Path(__file__).resolve().parents[2]

# the smallest argument list each command parses with (files need not exist to parse)
MINIMAL = {
    "evaluate": ["p.yaml"],
    "compare": ["a.yaml", "b.yaml"],
    "batch": ["b.yaml"],
    "study": ["exits", "p.yaml"],
    "search": ["s.yaml"],
    "simulate": ["p.yaml"],
    "validate": ["p.yaml"],
    "render": ["p.yaml", "-o", "x.png"],
    "convert": ["a.yaml", "b.yaml"],
    "generate": ["-o", "x.yaml"],
    "train": ["--out", "d"],
    "imitate": ["--out", "d"],
    "power": ["-k", "2", "-n", "3"],
    "plugins": ["list"],
    "export_model": ["d"],
}
#: commands that write files (all take --out DIR) and those whose work runs in parallel (--jobs N)
WRITES = (
    "evaluate",
    "compare",
    "batch",
    "study",
    "search",
    "render",
    "convert",
    "generate",
    "train",
    "imitate",
    "export_model",
)
PARALLEL = ("evaluate", "compare", "batch", "study", "search", "simulate", "generate", "train", "imitate")


def _name(module: str) -> str:
    return module.replace("_", "-")  # export_model is `asi-design export-model`


def _sub(parser, command: str):
    action = next(a for a in parser._actions if a.dest == "command")
    sub = action.choices[_name(command)]
    if command == "study":
        sub = next(a for a in sub._actions if a.dest == "study").choices["exits"]
    return sub


FLAGS = {flag.lstrip("-"): flag for flag in GLOBAL_FLAGS}


def test_every_command_has_a_minimal_invocation_here():
    assert set(MINIMAL) == set(COMMANDS)


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("where", ["before", "after", "none"])
def test_flags_parse_before_or_after_every_command(command, where):
    parser = build_parser()
    flags = list(GLOBAL_FLAGS)
    name = _name(command)
    argv = {
        "before": flags + [name, *MINIMAL[command]],
        "after": [name, *MINIMAL[command], *flags],
        "none": [name, *MINIMAL[command]],
    }[where]
    args = parser.parse_args(argv)
    for dest in FLAGS:
        assert getattr(args, dest) is (where != "none"), (command, where, dest)


def test_one_vocabulary_out_and_jobs():
    parser = build_parser()
    for command in COMMANDS:
        opts = _sub(parser, command)._option_string_actions
        assert ("--out" in opts) == (command in WRITES or command == "study"), command
        assert ("--jobs" in opts) == (command in PARALLEL), command
        if "--out" in opts:
            assert opts["--out"].metavar and "DIR" in opts["--out"].metavar, command
    # the old spellings still work
    assert parser.parse_args(["render", "p.yaml", "--output", "x.png"]).out == "x.png"
    assert parser.parse_args(["render", "p.yaml", "-o", "x.png"]).out == "x.png"
    assert parser.parse_args(["generate", "-o", "x.yaml"]).out == "x.yaml"
    assert parser.parse_args(["convert", "a.yaml", "b.usda"]).output == "b.usda"


def test_out_dir_names_the_file_after_the_plan(run_cli, small_yaml, tmp_path):
    res = run_cli("render", small_yaml, "--out", tmp_path / "img", "--format", "svg", "--json")
    assert res.code == 0 and json.loads(res.out)["output"] == str(tmp_path / "img" / "small.svg")
    assert (tmp_path / "img" / "small.svg").read_text().lstrip().startswith("<?xml")
    res = run_cli("convert", small_yaml, "--out", tmp_path / "conv", "--to", "usda", "--json")
    assert res.code == 0 and json.loads(res.out)["output"] == str(tmp_path / "conv" / "small.usda")
    res = run_cli("convert", small_yaml, "--out", tmp_path / "conv2")
    assert res.code == 2 and res.err_lines == [
        f"asi-design: error: --out {tmp_path / 'conv2'} is a folder: name the format with --to, or give a file name"
    ]
    res = run_cli("generate", "--count", 2, "--out", tmp_path / "gen", "--jobs", 2, "--json")
    assert res.code == 0 and [p["path"] for p in json.loads(res.out)["plans"]] == [
        str(tmp_path / "gen" / "office-00000.yaml"),
        str(tmp_path / "gen" / "office-00001.yaml"),
    ]
    serial = run_cli("generate", "--count", 2, "--out", tmp_path / "gen1", "--jobs", 1, "--quiet")
    assert serial.code == 0
    assert (tmp_path / "gen" / "office-00001.yaml").read_text() == (tmp_path / "gen1" / "office-00001.yaml").read_text()


def test_one_flag_before_and_another_after_both_hold():
    args = build_parser().parse_args(["--quiet", "plugins", "show", "wing_wall", "--json"])
    assert args.quiet and args.json and not args.debug


def test_debug_after_the_command_shows_the_traceback(run_cli, tmp_path):
    missing = tmp_path / "missing.yaml"
    plain = run_cli("validate", missing)
    debug = run_cli("validate", missing, "--debug")
    assert plain.code == debug.code == 2
    assert plain.err_lines == [f"asi-design: error: {missing}: file not found"]
    assert "Traceback (most recent call last)" in debug.err and debug.err_lines[-1] == plain.err_lines[0]


def test_json_everywhere_prints_one_object(run_cli, small_yaml, tmp_path):
    out = tmp_path / "plan.png"
    res = run_cli("render", small_yaml, "-o", out, "--json")
    assert res.code == 0 and json.loads(res.out) == {"ok": True, "output": str(out), "plan": "Small box"}
    res = run_cli("--json", "convert", small_yaml, tmp_path / "copy.usda")
    assert res.code == 0 and json.loads(res.out)["exits"] == 2
    res = run_cli("generate", "-o", tmp_path / "gen.yaml", "--json")
    assert res.code == 0 and json.loads(res.out)["plans"][0]["path"] == str(tmp_path / "gen.yaml")
    res = run_cli("power", "-k", "22", "-n", "100", "--json")
    assert res.code == 0 and json.loads(res.out)["f"] == pytest.approx(0.099, abs=1e-3)
    # an error: the one line on stderr, and a JSON object on stdout for scripts
    res = run_cli("render", tmp_path / "nope.yaml", "-o", out, "--json")
    assert res.code == 2 and len(res.err_lines) == 1
    assert json.loads(res.out) == {"ok": False, "error": f"{tmp_path / 'nope.yaml'}: file not found", "exit_code": 2}


def test_quiet_everywhere_leaves_only_results(run_cli, small_yaml, tmp_path):
    res = run_cli("render", small_yaml, "-o", tmp_path / "p.png", "--quiet")
    assert res.code == 0 and res.out == "" and res.err == ""
    res = run_cli("--quiet", "power", "-k", "22", "-n", "100")
    assert res.code == 0 and float(res.out) == pytest.approx(0.099, abs=1e-3) and len(res.out.split()) == 1
    res = run_cli("plugins", "list", "--quiet")
    assert res.code == 0 and "element wing_wall" in res.out.splitlines()
    res = run_cli("validate", small_yaml, "--quiet")
    assert res.code == 0 and res.out.strip() == "OK"
    res = run_cli("simulate", small_yaml, "--runs", "2", "--quiet")
    assert res.code == 0 and res.err == "" and "evacuated" in res.out and "in building" in res.out


def test_every_exit_code_is_listed_in_help_and_usage(run_cli):
    res = run_cli("--help")
    assert res.code == 0
    listed = {int(m) for m in re.findall(r"^\s+(\d+)\s{2,}\S", res.out.split("exit status:")[1], re.M)}
    assert listed == set(EXIT_CODES)
    usage = (ROOT / "docs" / "usage.md").read_text(encoding="utf-8")
    table = usage.split("| exit | meaning |")[1]
    assert {int(m) for m in re.findall(r"^\| (\d+) \|", table, re.M)} == set(EXIT_CODES)
    # and the codes the error classes carry are all among them
    from asi_design.core import errors

    codes = {
        cls.exit_code
        for cls in vars(errors).values()
        if isinstance(cls, type) and issubclass(cls, errors.AsiDesignError)
    }
    assert codes <= set(EXIT_CODES)


def test_help_ends_with_the_quick_start_and_no_help_shows_a_doubled_percent(capsys):
    from asi_design.cli import QUICK_START

    parser = build_parser()
    text = parser.format_help()
    assert text.rstrip().endswith(QUICK_START.splitlines()[-1].rstrip())
    assert len([ln for ln in QUICK_START.splitlines() if ln.startswith("  asi-design ")]) == 3
    for command in COMMANDS:
        shown = _sub(parser, command).format_help()
        assert "%%" not in shown, command  # argparse %-formats help= strings, not descriptions
    assert "95 % CI" in _sub(parser, "compare").format_help()
