"""Compile the simulator's kernels into numba's on-disk cache before the test workers start.

On a fresh clone nothing is cached, and every pytest-xdist worker would compile the same kernels
at the same time (numba's cache has no lock: both do the whole work). The session's controller
runs this once per build in two processes side by side, so each build is compiled once and the
workers load it. ``serial``: the serial and recording builds, then the PPO actor, the oracle and
the insider as ``run_episodes`` drives them. ``parallel``: the threaded builds. Then each takes
some of the shooters as ``asi_design.testing.check_shooter`` drives them (another compiled
signature of each: the first test to meet it paid 10-16 s), so that the two halves take about
as long as each other. Both compile the step itself (the first to need it; the threaded build
calls the same compiled step as the serial one). Only speed depends on it: a kernel not warmed
here is compiled by the first test that needs it, as before.

    python -m tests._warm_kernels serial|parallel
"""

from __future__ import annotations

import sys
from pathlib import Path


def main(which: str) -> int:
    from asi_design.io.registry import load_plan
    from asi_design.shooters import get_shooter
    from asi_design.sim import SimConfig, run_episodes
    from asi_design.world.build import build_world

    office = build_world(load_plan(Path(__file__).resolve().parents[1] / "layouts" / "office.yaml"))
    parallel = which == "parallel"
    for shooter in ("greedy",) if parallel else ("greedy", "ppo", "oracle", "insider"):
        run_episodes(office, get_shooter(shooter), n_runs=2, seed=0, n_envs=2, parallel=parallel)
    run_episodes(office, get_shooter("greedy"), n_runs=2, seed=0, n_envs=2, parallel=parallel, trajectories=1)
    run_episodes(
        office,
        get_shooter("greedy"),
        n_runs=2,
        seed=0,
        n_envs=2,
        parallel=parallel,
        config=SimConfig.preset("paper"),
    )
    from asi_design.shooters.registry import SHOOTERS
    from asi_design.testing import check_shooter

    for shooter in ("oracle", "ppo", "greedy") if parallel else ("insider",):
        check_shooter(SHOOTERS.get(shooter))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
