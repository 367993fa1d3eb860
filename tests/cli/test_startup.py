"""What the main job imports: the one command it runs, and no library it does not use.

``asi-design evaluate`` waits for its imports before anything happens (bench_evaluate's
``imports`` stage); each command's module, scipy.stats and joblib's process pool are a few
hundred milliseconds of them. Checked in a fresh interpreter, since the test process has them all.
"""

from __future__ import annotations

import json
import subprocess
import sys

from asi_design.cli import COMMANDS, build_parser, main

_PROBE = (
    "import sys, json\n"
    "from asi_design.cli import main\n"
    "rc = main({argv!r})\n"
    "print(json.dumps({{'rc': rc, 'modules': sorted(m for m in sys.modules if m.startswith(('asi_design.cli.', "
    "'scipy.stats', 'scipy.optimize', 'joblib', 'torch')))}}))\n"
)


def _imported(*argv) -> tuple[int, list[str]]:
    done = subprocess.run(
        [sys.executable, "-c", _PROBE.format(argv=[str(a) for a in argv])], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout.strip().splitlines()[-1])
    return out["rc"], out["modules"]


def test_evaluate_imports_its_own_command_and_no_scipy_stats_joblib_or_torch(small_yaml, tmp_path):
    """(scipy.optimize does come, with trimesh, which the plan readers use.)"""
    rc, modules = _imported("evaluate", small_yaml, "--runs", 3, "--quiet", "--out", tmp_path / "rep")
    assert rc == 0 and (tmp_path / "rep" / "report.html").exists()
    commands = {
        m.split(".")[2] for m in modules if m.startswith("asi_design.cli.") and not m.split(".")[2].startswith("_")
    }
    assert commands == {"evaluate"}
    assert not [m for m in modules if m.startswith(("scipy.stats", "joblib", "torch"))], modules


def test_the_whole_parser_still_lists_every_command(capsys):
    parser = build_parser()
    (sub,) = [a for a in parser._actions if a.dest == "command"]
    assert list(sub.choices) == [c.replace("_", "-") for c in COMMANDS]
    (one,) = [a for a in build_parser("export-model")._actions if a.dest == "command"]
    assert list(one.choices) == ["export-model"]
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    assert all(c.replace("_", "-") in text for c in COMMANDS)


def test_a_misspelled_command_gets_the_whole_parser_and_one_line(capsys):
    assert main(["evalute", "x.yaml"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "invalid choice: 'evalute'" in err[0] and "evaluate" in err[0]
