"""``asi-design generate``: procedural office plans (the shooter's training distribution)."""

from __future__ import annotations

import argparse
from pathlib import Path

from joblib import Parallel, delayed

from asi_design.cli._common import add_jobs_argument, emit_json
from asi_design.core.errors import AsiDesignError
from asi_design.io.registry import save_plan
from asi_design.runs.execute import default_jobs
from asi_design.world.generate import generate_plan

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "generate",
        help="generate a random office floor plan",
        description="Generate procedural office plans (rect, L, T, U, courtyard footprints).",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the first plan (default 0)")
    p.add_argument("--count", type=int, default=1, help="number of plans (seeds seed..seed+count-1)")
    p.add_argument("--shape", help="force a footprint shape: rect, L, T, U, courtyard")
    p.add_argument(
        "--building",
        choices=("office", "school"),
        help="a building of 2-4 storeys joined by 1-2 stairs (YAML format 2) instead of one floor",
    )
    p.add_argument(
        "--out",
        "-o",
        required=True,
        metavar="FILE|DIR",
        help="output file (.yaml/.usda/...) or, with --count > 1, a folder",
    )
    add_jobs_argument(p, "worker processes (default: all cores from 20 plans on, else 1); the files are the same")
    p.set_defaults(func=_run)


def _one(seed: int, shape: str | None, target: Path, building: str | None = None) -> dict:
    if building is not None:
        from asi_design.world.generate_building import BuildingConfig, generate_building

        plan = generate_building(seed, config=BuildingConfig(kind=building))
    else:
        plan = generate_plan(seed, shape=shape)
    save_plan(plan, target)
    return {
        "path": target,
        "name": plan.name,
        "area_m2": round(plan.area, 1),
        "storeys": plan.storeys,
        "stairs": len({f.stair for f in plan.flights}),
        "exits": len(plan.exit_ids),
        "hiding_places": len(plan.hiding_places),
        "occupants": plan.occupant_count,
    }


def _run(args: argparse.Namespace) -> int:
    if args.count < 1 or args.count > 100_000:
        raise AsiDesignError(f"--count must be between 1 and 100000, got {args.count}")
    out = Path(args.out)
    if args.building and args.shape:
        raise AsiDesignError("--shape applies to one floor; a --building draws its floor's shape itself")
    if args.count == 1 and out.suffix:
        targets = [out]
    else:
        out.mkdir(parents=True, exist_ok=True)
        stem = args.building or "office"
        targets = [out / f"{stem}-{args.seed + i:05d}.yaml" for i in range(args.count)]
    jobs = min(args.jobs or (default_jobs() if len(targets) >= 20 else 1), len(targets))
    work = [(args.seed + i, args.shape, t, args.building) for i, t in enumerate(targets)]
    if jobs > 1:  # each plan is a pure function of its seed: any order, any process, the same files
        done = Parallel(n_jobs=jobs, backend="loky", return_as="generator")(delayed(_one)(*w) for w in work)
    else:
        done = (_one(*w) for w in work)
    made = []
    for info in done:
        made.append(info)
        if not (args.json or args.quiet):
            storeys = f"{info['storeys']} storeys, {info['stairs']} stair(s), " if info["storeys"] > 1 else ""
            print(
                f"{info['path']}: {info['name']}, {info['area_m2']:.0f} m2, {storeys}{info['exits']} exits + entrance, "
                f"{info['hiding_places']} hiding places, {info['occupants']} occupants"
            )
    if args.json:
        emit_json(args, {"ok": True, "plans": made})
    return 0
