"""``asi-design simulate PATH``: run N incidents on one plan with a scripted (or named) shooter.

Prints the four outcome rates (evacuated, harmed, sheltered, still in the building: mean, SD,
95 % CI) and writes nothing: a quick look at a design, or a check of the simulator itself.
``evaluate`` is the full report with the trained shooter; with the same plan, seed, preset and
shooter both give the same runs (run ``i`` is keyed by the seed and ``i`` alone).
"""

from __future__ import annotations

import argparse
import math
import time

import numba

from asi_design.analysis.intervals import bounded_summary
from asi_design.cli._common import (
    add_cell_argument,
    add_jobs_argument,
    add_plan_arguments,
    capped,
    emit_json,
    note_first_compile,
)
from asi_design.cli._gate import add_force_argument, load_checked
from asi_design.core.defaults import RUNS, SEED
from asi_design.core.errors import SimulationError
from asi_design.shooters.registry import shooter_from_spec, shooter_label
from asi_design.sim import SimConfig, run_episodes
from asi_design.world.build import build_world

__all__ = ["register", "run"]

_METRICS = (
    ("evacuation_rate", "evacuated"),
    ("harm_rate", "harmed"),
    ("sheltered_rate", "sheltered"),
    ("in_building_rate", "in building"),
)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="run N incidents on a plan with a scripted shooter and print rates",
        description="Run N simulated incidents on one plan and print how the occupants ended (evacuated, harmed, "
        "sheltered unharmed in a hiding place, still in the building) with mean, SD and 95 % confidence "
        "interval (logit scale, within 0-100 %). Writes no files.",
    )
    add_plan_arguments(p)
    p.add_argument(
        "--shooter",
        default="greedy",
        help="shooter policy name (default: greedy; also: random, ppo, insider: knows the plan and how many "
        "sat in each room at the start, oracle: full information, the worst case, and none: nobody shoots, "
        "an evacuation with the alarm at 0 s), or a trained model's folder or file (played as ppo)",
    )
    p.add_argument("--runs", type=int, default=RUNS, help=f"number of episodes (default {RUNS})")
    p.add_argument("--seed", type=int, default=SEED, help=f"run seed (default {SEED}); same seed, same numbers")
    p.add_argument("--preset", default="default", help="simulation rules: default or paper")
    p.add_argument("--occupants", type=int, help="occupants per episode (default: the plan's count)")
    add_cell_argument(p)
    p.add_argument(
        "--blocked", action="append", default=[], metavar="IDS", help="exit ids to block, comma-separated or repeated"
    )
    p.add_argument("--envs", type=int, help="batch width (default min(runs, 320)); does not change results")
    add_jobs_argument(p, "threads the simulator steps the episodes on (default: all cores); changes no number")
    add_force_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.runs < 1:
        raise SimulationError(f"--runs must be >= 1, got {args.runs}")
    args.runs = capped(args, "runs", args.runs, "--runs")
    shooter = shooter_from_spec(args.shooter)
    config = SimConfig.preset(args.preset)
    check = load_checked(args, cell=args.cell, processes=1)  # what validate rejects is refused here too
    plan = check.plan
    config = config.replace(occupants=int(args.occupants if args.occupants is not None else plan.occupant_count))
    cap = capped(args, "time_cap", math.ceil(config.time_cap), "the incident (s)")
    if cap < config.time_cap:
        config = config.replace(time_cap=float(cap))
    blocked = [b.strip() for arg in args.blocked for b in arg.split(",") if b.strip()]
    world = build_world(plan, cell=args.cell, blocked_exits=blocked)
    if args.jobs:
        numba.set_num_threads(min(args.jobs, numba.config.NUMBA_NUM_THREADS))
    note_first_compile(args)
    t0 = time.perf_counter()
    records = run_episodes(
        world,
        shooter,
        n_runs=args.runs,
        seed=args.seed,
        config=config,
        n_envs=args.envs,
        label=shooter_label(args.shooter),
    )
    elapsed = time.perf_counter() - t0
    summary = {}
    for key, _label in _METRICS:
        s = bounded_summary([100.0 * getattr(r, key) for r in records], kind="rate")
        summary[key] = {"mean": s.mean / 100, "sd": s.sd / 100, "ci95": [s.ci_low / 100, s.ci_high / 100], "n": s.n}
    ttfh = [r.time_to_first_harm for r in records if r.time_to_first_harm is not None]
    out_by = {f"evacuated_{int(100 * f)}_s": _mean([r.evacuated_by(f) for r in records]) for f in (0.5, 0.9, 1.0)}
    ends: dict[str, int] = {}
    for r in records:
        ends[r.end_reason] = ends.get(r.end_reason, 0) + 1
    if args.json:
        out = {
            "plan": plan.name,
            "path": str(args.path),
            "shooter": args.shooter,
            "preset": args.preset,
            "runs": args.runs,
            "seed": args.seed,
            "blocked_exits": blocked,
            "occupants": config.occupants,
            "metrics": {
                k: {kk: (None if isinstance(vv, float) and math.isnan(vv) else vv) for kk, vv in v.items()}
                for k, v in summary.items()
            },
            "time_to_first_harm_mean": (sum(ttfh) / len(ttfh)) if ttfh else None,
            "end_reasons": ends,
            "seconds": round(elapsed, 3),
            "occupant_model": config.occupant_model,
            "evacuation_times_mean": out_by,
            "per_run": [
                {
                    "run_index": r.run_index,
                    "key": r.episode_key,
                    "evacuated": r.evacuated,
                    "harmed": r.harmed,
                    "sheltered": r.sheltered,
                    "in_building": r.in_building,
                    "duration": r.duration,
                    "end_reason": r.end_reason,
                    **({"storey_outcomes": r.storey_outcomes} if r.storey_outcomes else {}),
                }
                for r in records
            ],
            "design_check": [i.to_dict() for i in check.issues],
        }
        out["metrics"] = {
            k: {**v, "ci95": [None if math.isnan(x) else x for x in v["ci95"]]} for k, v in out["metrics"].items()
        }
        emit_json(args, out)
        return 0
    print(
        f"{plan.name}: {args.runs} runs, shooter {args.shooter}, preset {args.preset}, seed {args.seed}"
        + (f", blocked {', '.join(blocked)}" if blocked else "")
    )
    print(f"{'metric':<16}{'mean':>9}{'SD':>9}{'95% CI':>22}")
    for key, label in _METRICS:
        s = summary[key]
        lo, hi = s["ci95"]
        ci = "n/a" if math.isnan(lo) else f"[{100 * lo:6.2f}, {100 * hi:6.2f}]"
        sd = "n/a" if math.isnan(s["sd"]) else f"{100 * s['sd']:7.2f}%"
        print(f"{label:<16}{100 * s['mean']:8.2f}%{sd:>9}{ci:>22}")
    if ttfh:
        print(f"time to first harm: {sum(ttfh) / len(ttfh):.1f} s (mean of {len(ttfh)} runs with harm)")
    if out_by["evacuated_50_s"] is not None:
        print(
            "evacuees out (mean over runs with evacuees): 50 % by {:.1f} s, 90 % by {:.1f} s, all by {:.1f} s".format(
                *out_by.values()
            )
        )
    print(f"occupant model: {config.occupant_model}")
    print("episode ends: " + ", ".join(f"{k} {v}" for k, v in sorted(ends.items())) + f"  ({elapsed:.2f} s)")
    return 0


def _mean(values) -> float | None:
    vals = [v for v in values if v is not None]
    return round(sum(vals) / len(vals), 3) if vals else None
