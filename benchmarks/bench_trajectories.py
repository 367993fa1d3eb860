"""What recording occupants' trajectories costs: the batched kernel and a batch of runs, off vs on.

Prints JSON: (a) env steps per second of the batched simulator (E = 320, 100 occupants, random
actions) with recording off and with every env's episodes recorded (``trajectories`` covering
them, frames every 5 steps), measured in alternating rounds so the machine's load hits both
alike; (b) the wall time of ``run_episodes`` for 50 office runs with the shipped PPO shooter,
off and with ``trajectories=5`` and ``=50``; (c) the recorded arrays' size and what the store
keeps of one run (zlib-compressed blobs). With recording off the simulator runs a build of
the kernel that has it compiled out; ``bench_env.py`` before and after the change gives that
path against the old kernel.

    .venv/bin/python benchmarks/bench_trajectories.py [--seconds 2] [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import zlib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_env import bench_batched

EVERY = 5


def _batched(world, cfg, E: int, seconds: float, trajectories: int) -> float:
    return bench_batched(world, cfg, E, seconds, trajectories=trajectories)[0]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--envs", type=int, default=320)
    args = ap.parse_args(argv)
    from asi_design.io.registry import load_plan
    from asi_design.shooters import get_shooter
    from asi_design.sim import SimConfig, run_episodes
    from asi_design.world.build import build_world

    world = build_world(load_plan(ROOT / "layouts" / "office.yaml"))
    cfg = SimConfig(occupants=100, trajectory_every=EVERY)
    E = args.envs
    off, on = [], []
    _batched(world, cfg, E, 0.2, E)  # compile both paths
    for _ in range(args.rounds):
        off.append(_batched(world, cfg, E, args.seconds, 0))
        on.append(_batched(world, cfg, E, args.seconds, E))
    ppo = get_shooter("ppo")
    run_cfg = SimConfig().replace(trajectory_every=EVERY, track_exposure=True)
    walls = {}
    run_episodes(world, ppo, n_runs=5, seed=0, config=run_cfg, trajectories=5)
    for n_traj in (0, 5, 50, 0):
        t0 = time.perf_counter()
        recs = run_episodes(world, ppo, n_runs=50, seed=0, config=run_cfg, trajectories=n_traj)
        walls.setdefault(str(n_traj), []).append(round(time.perf_counter() - t0, 3))
    t = (
        next(r.occupant_trajectory for r in recs if r.occupant_trajectory is not None)
        if any(r.occupant_trajectory is not None for r in recs)
        else None
    )
    if t is None:
        t = run_episodes(world, ppo, n_runs=1, seed=0, config=run_cfg, trajectories=1)[0].occupant_trajectory
    xy = np.stack([t.x, t.y], axis=-1).astype("<f4").tobytes()
    out = {
        "benchmark": "trajectories",
        "n_envs": E,
        "occupants_per_env": 100,
        "frame_every_steps": EVERY,
        "batched_steps_per_s_off": [round(v) for v in off],
        "batched_steps_per_s_recording_all": [round(v) for v in on],
        "recording_cost_pct_median": round(100 * (1 - np.median(on) / np.median(off)), 1),
        "run_episodes_50_office_ppo_s": walls,
        "one_run": {
            "frames": t.frames,
            "occupants": t.occupants,
            "raw_bytes": len(xy) + t.state.size,
            "stored_bytes": len(zlib.compress(xy, 6)) + len(zlib.compress(t.state.tobytes(), 6)),
        },
        "load_avg_1min": round(os.getloadavg()[0], 2),
    }
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
