"""Environment throughput: a one-env gymnasium loop vs the batched simulator, same run.

Prints JSON: env steps per second with 100 occupants per env for (a) ``gym.make`` of
``asi_design/Shooter-v0`` stepped one env at a time with random actions, (b) the batched
:class:`~asi_design.sim.Simulator` at E = 320 with random actions and in-kernel auto-reset,
(c) the same batch through the SB3 ``ShooterVecEnv`` adapter; and the ratio b / a. For
reading the ratio it also times (d) a ``Simulator`` with E = 1 stepped directly (a without
gymnasium's wrappers, ``Discrete.sample`` and the env class). The world is
the reference office (``layouts/office.yaml``) when it loads, else the built-in demo office.
Target: b >= 100,000 steps/s on 2 cores and b / a >= 20.

Issue 15: (b) runs the product's occupant model (``behavioural``: congestion, awareness, run or
hide); ``batched_study_occupants_steps_per_s`` times the same batch with the study's occupants
(``STUDY_OCCUPANTS``) in alternating rounds of this run, and ``ratio_occupant_model_vs_study``
is the first over the second (target >= 0.5). The model keeps people in play longer (they wait
for a cue, queue at doors, walk slower in a crowd), so it also prints how many occupants were in
play per env step and the ratio per occupant in play (the cost of the rules themselves).

    .venv/bin/python benchmarks/bench_env.py [--seconds 3] [--envs 320]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _world(occupants: int):
    from asi_design.sim import SimConfig

    cfg = SimConfig(occupants=occupants)
    try:
        from asi_design.io.registry import load_plan
        from asi_design.world.build import build_world

        plan = load_plan(ROOT / "layouts" / "office.yaml")
        return build_world(plan), cfg, plan.name
    except Exception as exc:
        from asi_design.world.ascii import demo_office

        print(f"bench_env: reference office unavailable ({exc}); using the demo office", file=sys.stderr)
        return demo_office(occupants=occupants), cfg, "demo-office"


def bench_gym(world, cfg, seconds: float) -> float:
    import gymnasium as gym

    import asi_design.policy.envs  # noqa: F401

    env = gym.make("asi_design/Shooter-v0", worlds=world, config=cfg)
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(200):  # warm-up (and compilation, if the cache is cold)
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            env.reset()
    n = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(500):
            _, _, term, trunc, _ = env.step(env.action_space.sample())
            if term or trunc:
                env.reset()
        n += 500
    return n / (time.perf_counter() - t0)


def bench_one_sim(world, cfg, seconds: float) -> float:
    from asi_design.sim import Simulator

    sim = Simulator(world, config=cfg, n_envs=1, seed=0, record=True)
    sim.reset()
    rng = np.random.default_rng(0)
    acts = [rng.integers(0, 5, 1) for _ in range(500)]
    for a in acts[:200]:
        sim.step(a)
    n = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for a in acts:
            sim.step(a)
            sim.pop_records()
        n += len(acts)
    return n / (time.perf_counter() - t0)


def bench_batched(
    world, cfg, E: int, seconds: float, live: list | None = None, trajectories: int = 0
) -> tuple[float, int]:
    """Env steps per second of ``E`` envs (and episodes finished); ``live`` (a list) gets the mean
    number of occupants in play per env step; ``trajectories`` records the occupants of that many
    episodes (``bench_trajectories.py``), which needs an episode count."""
    from asi_design.sim import Simulator
    from asi_design.sim._state import EI_NLIVE

    sim = Simulator(
        world,
        config=cfg,
        n_envs=E,
        seed=0,
        record=True,
        max_episodes=10**9 if trajectories else None,
        trajectories=trajectories,
    )
    sim.reset()
    rng = np.random.default_rng(0)
    for _ in range(20):
        sim.step(rng.integers(0, 5, E))
    n = 0
    sim.pop_records()
    done0 = sim.episodes_finished
    t0 = time.perf_counter()
    in_play = 0
    while time.perf_counter() - t0 < seconds:
        for _ in range(20):
            sim.step(rng.integers(0, 5, E))
            sim.pop_records()
        n += 20
        in_play += int(sim._e_i[:, EI_NLIVE].sum())  # sampled every 20th step: outside the kernel's time
    dt = time.perf_counter() - t0
    if live is not None:
        live.append(in_play / (n / 20 * E))
    return n * E / dt, sim.episodes_finished - done0


def bench_vecenv(world, cfg, E: int, seconds: float) -> float:
    from asi_design.policy.vecenv import ShooterVecEnv

    venv = ShooterVecEnv(world, n_envs=E, seed=0, config=cfg)
    venv.reset()
    rng = np.random.default_rng(0)
    for _ in range(20):
        venv.step(rng.integers(0, 5, E))
    n = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(20):
            venv.step(rng.integers(0, 5, E))
        n += 20
    return n * E / (time.perf_counter() - t0)


def bench_building(path: str, office, cfg, E: int, seconds: float) -> dict:
    """A building of several storeys against the office, per occupant, in alternating rounds.

    Each runs its own plan's occupants (the school's 300 over three storeys, the office's 100):
    env steps/s times occupants per env is the work the kernel does per second, and its ratio
    the issue-27 target (the school's at least half the office's).
    """
    from asi_design.io.registry import load_plan
    from asi_design.world.build import build_world

    plan = load_plan(path)
    world = build_world(plan)
    plain = cfg.replace(occupants=None)
    n_office = int(office[0].meta.get("occupant_count", 100))
    n_building = int(plan.occupant_count)
    rounds: dict[str, list[float]] = {"office": [], "building": []}
    for _ in range(3):
        rounds["office"].append(bench_batched(office, plain, E, seconds / 2)[0])
        rounds["building"].append(bench_batched(world, plain, E, seconds / 2)[0])
    best = {k: max(v) for k, v in rounds.items()}
    per = {"office": best["office"] * n_office, "building": best["building"] * n_building}
    return {
        "plan": plan.name,
        "storeys": plan.storeys,
        "occupants": {"office": n_office, "building": n_building},
        "steps_per_s": {k: round(v) for k, v in best.items()},
        "occupant_steps_per_s": {k: round(v) for k, v in per.items()},
        "ratio_per_occupant": round(per["building"] / per["office"], 3),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0, help="measuring time per variant")
    ap.add_argument("--envs", type=int, default=320)
    ap.add_argument("--occupants", type=int, default=100)
    ap.add_argument(
        "--building",
        default=str(ROOT / "layouts" / "school.yaml"),
        help="a building of several storeys, timed against the office per occupant ('' to skip)",
    )
    args = ap.parse_args(argv)
    import numba

    world, cfg, name = _world(args.occupants)
    gym_sps = bench_gym(world, cfg, args.seconds)
    one_sim_sps = bench_one_sim(world, cfg, args.seconds)
    batched_sps, episodes = bench_batched(world, cfg, args.envs, args.seconds)
    vec_sps = bench_vecenv(world, cfg, args.envs, args.seconds)
    from asi_design.sim.config import STUDY_OCCUPANTS

    study_cfg = cfg.replace(**STUDY_OCCUPANTS)
    rounds = {"behavioural": [], "study": []}
    live = {"behavioural": [], "study": []}
    for _ in range(3):  # alternating rounds: the shared machine's load hits both alike
        rounds["study"].append(bench_batched(world, study_cfg, args.envs, args.seconds / 2, live["study"])[0])
        rounds["behavioural"].append(bench_batched(world, cfg, args.envs, args.seconds / 2, live["behavioural"])[0])
    best = {k: max(v) for k, v in rounds.items()}
    in_play = {k: sum(v) / len(v) for k, v in live.items()}
    building = bench_building(args.building, world, cfg, args.envs, args.seconds) if args.building else None
    out = {
        "benchmark": "env",
        "world": name,
        "occupants_per_env": args.occupants,
        "n_envs": args.envs,
        "gym_one_env_steps_per_s": round(gym_sps),
        "simulator_one_env_steps_per_s": round(one_sim_sps),
        "batched_steps_per_s": round(batched_sps),
        "vecenv_steps_per_s": round(vec_sps),
        "ratio_batched_vs_gym": round(batched_sps / gym_sps, 2),
        "occupant_model": cfg.occupant_model,
        "batched_occupant_model_steps_per_s": round(best["behavioural"]),
        "batched_study_occupants_steps_per_s": round(best["study"]),
        "ratio_occupant_model_vs_study": round(best["behavioural"] / best["study"], 3),
        "rounds_steps_per_s": {k: [round(x) for x in v] for k, v in rounds.items()},
        "occupants_in_play_per_env_step": {k: round(v, 1) for k, v in in_play.items()},
        "ratio_per_occupant_in_play": round(
            best["behavioural"] * in_play["behavioural"] / (best["study"] * in_play["study"]), 3
        ),
        "us_per_step": {
            "gym_one_env": round(1e6 / gym_sps, 2),
            "simulator_one_env": round(1e6 / one_sim_sps, 2),
            "batched_per_env_step": round(1e6 / batched_sps, 3),
        },
        "episodes_finished_batched": episodes,
        "numba_threads": numba.get_num_threads(),
        "cpu_count": os.cpu_count(),
        "load_avg_1min": round(os.getloadavg()[0], 2),
        "omp_wait": {k: os.environ.get(k) for k in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT", "KMP_BLOCKTIME")},
        "building": building,
        "targets": {
            "batched_steps_per_s": 100_000,
            "ratio_batched_vs_gym": 20,
            "ratio_occupant_model_vs_study": 0.5,
            "building_ratio_per_occupant": 0.5,
        },
    }
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
