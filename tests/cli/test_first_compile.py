"""The first command on a machine says it is compiling the simulator; later ones say nothing of it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from asi_design.cli._common import FIRST_COMPILE
from asi_design.sim.compiled import compiled_before

ROOT = Path(__file__).resolve().parents[2]


def test_the_kernel_is_cached_here_and_not_in_an_empty_cache(tmp_path, small_plan):
    from asi_design.shooters import get_shooter
    from asi_design.sim import SimConfig, run_episodes
    from asi_design.world.build import build_world

    run_episodes(build_world(small_plan), get_shooter("greedy"), n_runs=1, seed=0, config=SimConfig(time_cap=5.0))
    assert compiled_before() is True  # the kernel just ran: numba's cache holds it
    code = "from asi_design.sim.compiled import compiled_before; print(compiled_before())"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "empty")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "False"


def test_a_command_says_it_compiles_only_when_nothing_is_cached(run_cli, small_yaml, tmp_path, monkeypatch):
    import asi_design.sim.compiled as compiled

    args = ("evaluate", small_yaml, "--shooter", "greedy", "--runs", 2)
    monkeypatch.setattr(compiled, "compiled_before", lambda: False)
    first = run_cli(*args, "--out", tmp_path / "a")
    assert first.code == 0 and FIRST_COMPILE in first.err
    quiet = run_cli(*args, "--out", tmp_path / "b", "--quiet")
    assert quiet.code == 0 and FIRST_COMPILE not in quiet.err
    monkeypatch.setattr(compiled, "compiled_before", lambda: True)
    later = run_cli(*args, "--out", tmp_path / "c")
    assert later.code == 0 and FIRST_COMPILE not in later.err
