"""Usage errors are one line and exit 2, like every other error; absurd sizes are refused up front."""

from __future__ import annotations

import pytest


@pytest.mark.parametrize(
    "args, fragment",
    [
        (("evaluate", "{plan}", "--runs", "0"), "--runs: expected a number >= 1, got 0"),
        (("evaluate", "{plan}", "--runs", "100000000000"), "--runs: expected at most 1,000,000"),
        (("evaluate", "{plan}", "--cell", "0.001"), "--cell: expected a cell size within 0.05-2 m"),
        (("evaluate", "{plan}", "--seed", "x"), "--seed: expected a whole number"),
        (("study", "exits"), "the following arguments are required: path"),
        (("frobnicate",), "invalid choice: 'frobnicate'"),
    ],
)
def test_usage_errors_are_one_line(run_cli, small_yaml, tmp_path, args, fragment):
    out = tmp_path / "out"
    res = (
        run_cli(*[str(a).replace("{plan}", str(small_yaml)) for a in args], "--out", out)
        if args[0] == "evaluate"
        else run_cli(*args)
    )
    assert res.code == 2
    assert len(res.err_lines) == 1 and fragment in res.err and "--help" in res.err, res.err
    assert not out.exists()


def test_help_and_version_exit_zero(run_cli):
    assert run_cli("--version").code == 0
    res = run_cli("evaluate", "--help")
    assert res.code == 0 and "--runs" in res.out
