"""Cost of sight-exposure tracking (``SimConfig.track_exposure``): kernel and end to end.

Prints JSON: batched-simulator env steps per second at E envs (default 320, 100 occupants per
env, reference office) with tracking off, on, and on without the isovist (occupant visibility
only), for the random and the greedy shooter, timed like ``bench_env.py`` (kernel calls only,
after a warm-up; best of ``--repeats`` interleaved rounds, since the machine is shared); and the
wall time of ``run_episodes`` (greedy, 320 runs at E = 320 and 100 runs at E = 50, what an
``evaluate`` block does) off and on. Overheads are ``1 - on / off`` of the same round.

    .venv/bin/python benchmarks/bench_exposure.py [--seconds 1] [--repeats 5] [--envs 320]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _steps_per_s(world, cfg, shooter_name: str, E: int, seconds: float) -> float:
    from asi_design.shooters.registry import get_shooter
    from asi_design.sim import Simulator

    sim = Simulator(world, config=cfg, n_envs=E, seed=0)
    obs = sim.reset()
    shooter = get_shooter(shooter_name)
    for _ in range(20):
        obs, *_ = sim.step(shooter.act(obs, sim.policy_state))
    n, busy = 0, 0.0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        a = shooter.act(obs, sim.policy_state)
        t1 = time.perf_counter()
        obs, *_ = sim.step(a)
        busy += time.perf_counter() - t1
        n += E
        if n % (E * 200) == 0:
            sim.pop_records()
    return n / busy


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=1.0)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--envs", type=int, default=320)
    args = ap.parse_args()
    from asi_design.io.registry import load_plan
    from asi_design.shooters import get_shooter
    from asi_design.sim import SimConfig, run_episodes
    from asi_design.world.build import build_world

    world = build_world(load_plan(ROOT / "layouts" / "office.yaml"))
    cases = {
        "off": {},
        "on": {"track_exposure": True},
        "on_no_isovist": {"track_exposure": True, "isovist_every": 10**9},
    }
    best: dict[str, float] = {}
    for _ in range(args.repeats):
        for shooter in ("random", "greedy"):
            for name, kw in cases.items():
                key = f"{shooter}/{name}"
                sps = _steps_per_s(world, SimConfig(occupants=100, **kw), shooter, args.envs, args.seconds)
                best[key] = max(best.get(key, 0.0), sps)
    wall: dict[str, float] = {}
    for rep in range(3):
        for n, E in ((320, 320), (100, 50)):
            for flag in (False, True):
                t0 = time.perf_counter()
                run_episodes(
                    world, get_shooter("greedy"), n_runs=n, seed=rep, config=SimConfig(track_exposure=flag), n_envs=E
                )
                key = f"run_episodes greedy {n} runs E={E} {'on' if flag else 'off'}"
                wall[key] = min(wall.get(key, 1e9), time.perf_counter() - t0)
    out = {
        "envs": args.envs,
        "load_average": round(os.getloadavg()[0], 2),
        "env_steps_per_s": {k: round(v) for k, v in best.items()},
        "kernel_overhead": {
            s: {
                "on": round(1 - best[f"{s}/on"] / best[f"{s}/off"], 3),
                "on_no_isovist": round(1 - best[f"{s}/on_no_isovist"] / best[f"{s}/off"], 3),
            }
            for s in ("random", "greedy")
        },
        "wall_s": {k: round(v, 3) for k, v in wall.items()},
    }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
