"""Shooters on buildings of several storeys: harm, and how often the shooter leaves its first storey.

Held-out generated buildings (:func:`asi_design.world.generate_building.generate_building`, seeds
from 100,000 on, which no training uses): half offices, half schools, 2-4 storeys, 1-2 stairs.
Each shooter plays every building ``--runs`` times under the ``default`` incident, paired (the
same seeds for every shooter); the JSON gives per shooter the mean harm rate over the buildings
with a 95 % bootstrap CI over buildings, the ratio of each to greedy's (paired by building), and
the share of runs in which the shooter set foot on another storey than the one it started on.
Issue 27 asks PPO harm >= 1.2 x greedy's and the oracle's >= PPO's on 20 buildings x 100 runs.

    .venv/bin/python benchmarks/bench_buildings.py [--buildings 20] [--runs 100] [--shooters greedy,ppo,oracle] [--first 100000]

``--first`` moves the set: models are chosen among on another range (``--first 200000``, the
"validation" buildings), so that the held-out figures are measured once, on the chosen model.

A shooter may be ``LABEL=MODEL_DIR``, a trained PPO model under a label of its own (``--shooters
greedy,ppo,ppo-stage2=runs/stage2``); the JSON then also gives the paired difference of every
model from the shipped ``ppo`` (points, CI over buildings). Each building's entry carries every
shooter's own harm rate and share of runs off the first storey, so a model benchmarked in a later
call (same ``--first``, ``--runs`` and ``--seed``) still pairs with these building by building.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

HELD_OUT = 100_000


def _left_first_storey(grid, rec) -> bool:
    rc = grid.world_to_cell(np.asarray(rec.shooter_trajectory, float))
    rc = np.clip(rc, 0, [grid.ny - 1, grid.nx - 1])
    lv = grid.level_id[rc[:, 0], rc[:, 1]]
    on = lv[lv >= 0]
    return bool(len(on) and (on != on[0]).any())


def _ci(x: np.ndarray, rng: np.random.Generator, n: int = 2000) -> list[float]:
    idx = rng.integers(0, len(x), (n, len(x)))
    m = x[idx].mean(axis=1)
    return [round(float(np.percentile(m, 2.5)), 3), round(float(np.percentile(m, 97.5)), 3)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--buildings", type=int, default=20)
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--shooters", default="greedy,ppo,oracle")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--first",
        type=int,
        default=HELD_OUT,
        help="seed of the first building (100,000: the held-out set; another range to choose among models on)",
    )
    args = ap.parse_args(argv)

    from asi_design.shooters import get_shooter
    from asi_design.sim.config import SimConfig
    from asi_design.sim.simulator import run_episodes
    from asi_design.world.build import build_world
    from asi_design.world.generate_building import BuildingConfig, generate_building

    cfg = SimConfig.preset("default")
    kinds = ["office", "school"]
    plans = [generate_building(args.first + i, config=BuildingConfig(kind=kinds[i % 2])) for i in range(args.buildings)]
    worlds = [build_world(p) for p in plans]
    specs = dict(
        (part.split("=", 1)[0].strip(), part.split("=", 1)[1].strip()) if "=" in part else (part.strip(), None)
        for part in args.shooters.split(",")
        if part.strip()
    )
    names = list(specs)

    def make(name):
        return get_shooter("ppo", path=specs[name]) if specs[name] else get_shooter(name)

    harm = {n: np.zeros(len(plans)) for n in names}
    left = {n: np.zeros(len(plans)) for n in names}
    wall = {}
    for name in names:
        t0 = time.perf_counter()
        for b, world in enumerate(worlds):
            recs = run_episodes(world, make(name), n_runs=args.runs, seed=args.seed, config=cfg)
            harm[name][b] = 100.0 * np.mean([r.harmed / r.occupants for r in recs])
            left[name][b] = 100.0 * np.mean([_left_first_storey(world[0], r) for r in recs])
        wall[name] = round(time.perf_counter() - t0, 1)
    rng = np.random.default_rng(0)
    out = {
        "benchmark": "buildings",
        "buildings": [
            {
                "name": p.name,
                "storeys": p.storeys,
                "stairs": len({f.stair for f in p.flights}),
                "area_m2": round(p.area),
                # each shooter's own figures, so a later run of another model pairs with these by building
                "harm_rate": {n: round(float(harm[n][b]), 3) for n in names},
                "left_first_storey_percent": {n: round(float(left[n][b]), 2) for n in names},
            }
            for b, p in enumerate(plans)
        ],
        "first_building_seed": args.first,
        "runs_per_building": args.runs,
        "harm_rate": {
            n: {"mean": round(float(harm[n].mean()), 3), "ci95_over_buildings": _ci(harm[n], rng)} for n in names
        },
        "left_first_storey_percent_of_runs": {n: round(float(left[n].mean()), 2) for n in names},
        "wall_s": wall,
        "load_avg_1min": round(os.getloadavg()[0], 2),
    }
    if "greedy" in names:
        out["ratio_to_greedy"] = {}
        for n in names:
            if n == "greedy":
                continue
            r = harm[n] / np.maximum(harm["greedy"], 1e-9)
            out["ratio_to_greedy"][n] = {
                "of_means": round(float(harm[n].mean() / harm["greedy"].mean()), 3),
                "mean_per_building_ci95": _ci(r, rng),
            }
    if "ppo" in names and "oracle" in names:
        out["oracle_minus_ppo_points"] = {
            "mean": round(float((harm["oracle"] - harm["ppo"]).mean()), 3),
            "ci95_over_buildings": _ci(harm["oracle"] - harm["ppo"], rng),
        }
    models = [n for n in names if specs[n]]
    if "ppo" in names and models:
        out["minus_shipped_ppo_points"] = {
            n: {
                "mean": round(float((harm[n] - harm["ppo"]).mean()), 3),
                "ci95_over_buildings": _ci(harm[n] - harm["ppo"], rng),
                "model": specs[n],
            }
            for n in models
        }
    out["targets"] = {"ppo_vs_greedy": 1.2, "oracle_vs_ppo": 1.0}
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
