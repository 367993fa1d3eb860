"""What the learned shooter costs next to a scripted one: N office runs with no shooter, greedy and ppo.

    .venv/bin/python benchmarks/bench_policy_cost.py [--runs 100] [--repeats 5] [--jobs 1]
                                                    [--plan layouts/office.yaml] [--numpy] [--model DIR]   # ~1 min

In one process, simulated as ``asi-design simulate PLAN --shooter NAME --runs N --jobs 1`` does
it: the plan read and its world built once, ``SimConfig.preset("default")`` with the plan's
occupant count, numba's threads set to ``--jobs``, a shooter built from the registry for each
repetition, and ``run_episodes`` timed alone (what the command prints on its "episode ends"
line). Each shooter first runs once untimed (numba's kernels loaded from its cache or compiled),
then ``--repeats`` rounds time every shooter in turn, in reverse order every other round, greedy
and ppo always one after the other, so that the other jobs of a shared machine weigh on the two
alike. ``--numpy`` adds ``ppo-numpy``: the same model through the numpy reference path
(``PPOShooter(compiled=False)``, what ``ppo`` cost before issue 24), whose records must equal
``ppo``'s.

Prints one JSON object: the seconds of each shooter in each round and their medians, ppo /
greedy in each round and the median of those (``ppo_over_greedy``, the figure the target is
judged on: at most 1.3) and of the medians, and the load average before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

TARGET = 1.3  # ppo's simulation time over greedy's, issue 24


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plan", default=str(ROOT / "layouts" / "office.yaml"))
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--jobs", type=int, default=1, help="numba threads, as simulate --jobs (default 1)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--model", default=None, help="model file or folder for ppo (default: the shipped model)")
    ap.add_argument("--numpy", action="store_true", help="also time the numpy reference path (ppo-numpy)")
    args = ap.parse_args(argv)

    import numba

    from asi_design.io.registry import load_plan
    from asi_design.shooters.ppo import PPOShooter
    from asi_design.shooters.registry import get_shooter
    from asi_design.sim import SimConfig, run_episodes
    from asi_design.world.build import build_world

    load_before = os.getloadavg()
    plan = load_plan(args.plan)
    world = build_world(plan)
    config = SimConfig.preset("default").replace(occupants=int(plan.occupant_count))
    numba.set_num_threads(min(args.jobs, numba.config.NUMBA_NUM_THREADS))
    makers = {
        "none": lambda: get_shooter("none"),
        "greedy": lambda: get_shooter("greedy"),
        "ppo": lambda: PPOShooter(path=args.model),
    }
    if args.numpy:
        makers["ppo-numpy"] = lambda: PPOShooter(compiled=False)

    def simulate(name: str) -> tuple[float, list]:
        shooter = makers[name]()
        t = time.perf_counter()
        records = run_episodes(world, shooter, n_runs=args.runs, seed=args.seed, config=config)
        return time.perf_counter() - t, records

    for name in makers:  # warm-up: compiled kernels loaded (or compiled) before anything is timed
        simulate(name)
    names = list(makers)
    seconds: dict[str, list[float]] = {n: [] for n in names}
    same_records = True
    for r in range(args.repeats):
        got = {}
        for name in names if r % 2 == 0 else names[::-1]:
            s, records = simulate(name)
            seconds[name].append(round(s, 3))
            got[name] = [rec.to_dict() for rec in records]
        if "ppo-numpy" in got:
            same_records &= got["ppo-numpy"] == got["ppo"]
    median = {n: round(statistics.median(v), 3) for n, v in seconds.items()}
    per_round = [p / g for p, g in zip(seconds["ppo"], seconds["greedy"])]
    ratio = statistics.median(per_round)
    out = {
        "benchmark": "policy cost",
        "plan": Path(args.plan).name,
        "model": args.model or "shipped",
        "runs": args.runs,
        "jobs": args.jobs,
        "repeats": args.repeats,
        "seconds": seconds,
        "median_s": median,
        "ppo_over_greedy": round(ratio, 3),
        "ppo_over_greedy_per_round": [round(x, 3) for x in per_round],
        "ppo_over_greedy_of_medians": round(median["ppo"] / median["greedy"], 3),
        "target": TARGET,
        "met": ratio <= TARGET,
        "load_average_before": [round(x, 2) for x in load_before],
        "load_average_after": [round(x, 2) for x in os.getloadavg()],
        "cores": os.cpu_count(),
        "python": platform.python_version(),
    }
    if args.numpy:
        out["ppo_numpy_over_greedy"] = round(median["ppo-numpy"] / median["greedy"], 3)
        out["ppo_numpy_records_equal_ppo"] = same_records
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
