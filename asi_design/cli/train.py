"""``asi-design train``: retrain the PPO shooter on generated layouts."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path

import numba

from asi_design.cli._common import add_jobs_argument, capped, emit_json
from asi_design.core.errors import AsiDesignError
from asi_design.io.registry import load_plan
from asi_design.policy.config import CURRICULA, TrainConfig
from asi_design.world.build import build_world

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    d = TrainConfig()
    p = sub.add_parser(
        "train",
        help="train the PPO shooter on generated layouts",
        description="Train a PPO shooter (stable-baselines3, the study's Table 1 settings) on "
        "procedurally generated offices. Writes OUT/shooter.pt + shooter.json, "
        "progress.csv and learning_curve.png (a row every 50,000 steps: none below that) and checkpoints.",
    )
    p.add_argument("--steps", type=int, default=d.steps, help=f"environment steps (default {d.steps:,})")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (model, progress, curve, checkpoints)")
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--layouts", type=int, default=d.layouts, help=f"generated training layouts (default {d.layouts})")
    p.add_argument("--layout-seed", type=int, default=d.layout_seed, help="seed of the first training layout")
    p.add_argument("--n-envs", type=int, default=d.n_envs)
    p.add_argument("--preset", default=d.preset)
    p.add_argument(
        "--episode",
        choices=("incident", "study"),
        default=d.episode,
        help=f"'incident': the preset's own incident (armed response, walls are walls), as evaluate runs it; "
        f"'study': the study's training episode (an exterior-wall touch or 20 s without a new target "
        f"ends it) (default {d.episode})",
    )
    p.add_argument(
        "--curriculum",
        choices=tuple(CURRICULA),
        default=d.curriculum,
        help=f"the training layouts: 'office' (the generator's range), 'mixed' (adds large floors up to "
        f"5,000 m2, open-plan halls and sparse occupancy), 'halls' (more open-plan and courtyard floors), "
        f"'buildings' (offices and schools of 2-4 storeys and 1-2 stairs) or 'storeys' ('mixed' and "
        f"'buildings' in one run, a fifth of the layouts buildings) (default {d.curriculum})",
    )
    p.add_argument(
        "--memory-map",
        action="store_true",
        default=d.memory_map,
        help="the policy also sees a 5 x 5 map of where it has been (3 m cells, turned with its heading, "
        "fading over 60 s; asi_design.policy.memory)",
    )
    p.add_argument(
        "--memory-sight",
        action="store_true",
        default=d.memory_sight,
        help="the policy also remembers where it last saw an occupant (ahead, right, distance, freshness "
        "over 30 s; asi_design.policy.memory)",
    )
    p.add_argument(
        "--memory-stairs",
        action="store_true",
        default=d.memory_stairs,
        help="the policy also knows the nearest way up and down a storey (direction of the first step, "
        "walking distance) and its storey (all 0 on one storey; asi_design.policy.memory)",
    )
    p.add_argument(
        "--memory-rooms",
        action="store_true",
        default=d.memory_rooms,
        help="the policy also knows the plan's rooms as an insider does: the next leg of the walk to the two "
        "rooms with the most people at the start per second of walking that it has not entered, their "
        "distance and people, and the share of people left in such rooms (asi_design.policy.room_memory)",
    )
    p.add_argument(
        "--room-portals",
        action="store_true",
        default=d.room_portals,
        help="with --memory-rooms: aim the rooms' directions along the walk, at the farthest doorway or "
        "corridor opening on the way it can walk to in a straight line, not at the next part of the "
        "building's point (which is often around a corner; asi_design.policy.room_memory)",
    )
    p.add_argument(
        "--sight-walk",
        action="store_true",
        default=d.sight_walk,
        help="with --memory-sight: where a counter or desk blocks the straight line to the occupant last "
        "seen, aim the sighting's direction along the shortest walk there (asi_design.policy.sight_walk)",
    )
    p.add_argument(
        "--ray-walk",
        action="store_true",
        default=d.ray_walk,
        help="with a memory: a ray that sees a person the shooter cannot walk to in a straight line (a "
        "counter or a locked door between them) reads as the furniture in the way (asi_design.policy.ray_walk)",
    )
    p.add_argument(
        "--furniture-rays",
        action="store_true",
        default=d.furniture_rays,
        help="with --memory-sight: every ray that passes over furniture the shooter cannot walk through (a desk, "
        "a counter) before what it hit reads as the furniture (asi_design.policy.ray_walk)",
    )
    p.add_argument(
        "--tune",
        choices=("all", "new-inputs"),
        default=d.tune,
        help="with --init-from: train every weight, or only the actor's weights that read the inputs the "
        "model lacked (its other weights and normaliser stay bit for bit, so where the new inputs are 0 it "
        f"plays as before) (default {d.tune})",
    )
    p.add_argument(
        "--frame-stack",
        type=int,
        default=d.frame_stack,
        metavar="K",
        help=f"the policy sees its last K observations (memory; default {d.frame_stack})",
    )
    p.add_argument(
        "--init-from",
        metavar="MODEL",
        default=None,
        help="start from this trained model (a folder, or 'shipped') instead of from scratch: its actor, "
        "critic and normaliser carry over and the weights that read a memory it lacked start at zero, "
        "so step 0 plays as it does; clip 0.1 and entropy 0.001 unless given (asi_design.policy.warm_start)",
    )
    p.add_argument(
        "--learning-rate",
        type=float,
        default=None,
        metavar="LR",
        help=f"starting learning rate, linear to 0 (default {d.learning_rate:g})",
    )
    p.add_argument(
        "--ent-coef",
        type=float,
        default=None,
        metavar="C",
        help=f"starting entropy coefficient, linear to 0 (default {d.ent_coef:g}; 0.001 with --init-from)",
    )
    p.add_argument(
        "--layout",
        action="append",
        default=[],
        metavar="PATH",
        help="train on this plan instead of generated ones (repeatable): a site-specific "
        "shooter, as the study trained on its own building",
    )
    p.add_argument("--checkpoint-every", type=int, default=d.checkpoint_every)
    p.add_argument("--resume", action="store_true", help="continue from the newest checkpoint in --out")
    add_jobs_argument(
        p,
        f"threads for the simulator and torch (default {d.torch_threads}); recorded in the model, "
        "as torch's sums may differ by thread count",
    )
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from asi_design.policy.train import train

    if args.steps > 1_000_000_000:
        raise AsiDesignError(f"--steps {args.steps} is absurd (at most 1e9)")
    n_envs = capped(args, "envs", args.n_envs, "--n-envs")
    batch = min(2048, n_envs * 64)
    schedules = {k: v for k, v in (("learning_rate", args.learning_rate), ("ent_coef", args.ent_coef)) if v is not None}
    make = TrainConfig.fine_tune if args.init_from else TrainConfig
    cfg = make(
        steps=capped(args, "steps", args.steps, "--steps"),
        seed=args.seed,
        layouts=capped(args, "layouts", args.layouts, "--layouts"),
        layout_seed=args.layout_seed,
        n_envs=n_envs,
        batch_size=batch,
        preset=args.preset,
        episode=args.episode,
        frame_stack=args.frame_stack,
        curriculum=args.curriculum,
        memory_map=args.memory_map,
        memory_sight=args.memory_sight,
        memory_stairs=args.memory_stairs,
        memory_rooms=args.memory_rooms,
        room_portals=args.room_portals,
        sight_walk=args.sight_walk,
        ray_walk=args.ray_walk,
        furniture_rays=args.furniture_rays,
        tune=args.tune,
        init_from=args.init_from,
        checkpoint_every=args.checkpoint_every,
        **schedules,
        **({"torch_threads": args.jobs} if args.jobs else {}),
    )
    if args.jobs:  # the simulator's threads; torch's are the config's torch_threads
        numba.set_num_threads(min(args.jobs, numba.config.NUMBA_NUM_THREADS))
    if args.init_from:  # a missing or damaged model is one line now, not after minutes of building layouts
        from asi_design.policy.model import load_model

        load_model(None if args.init_from == "shipped" else args.init_from)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise AsiDesignError(f"{out}: exists and is not a folder")
    command = (
        "asi-design " + " ".join(shlex.quote(a) for a in sys.argv[1:])
        if sys.argv[1:2] == ["train"]
        else "asi-design train"
    )
    worlds = None
    if args.layout:
        worlds = [build_world(load_plan(p)) for p in args.layout]
    t0 = time.perf_counter()
    started = time.time()
    path = train(
        cfg, out, resume=args.resume, progress=not args.quiet and sys.stderr.isatty(), command=command, worlds=worlds
    )
    total = time.perf_counter() - t0
    meta = json.loads(path.with_suffix(".json").read_text())
    speed = meta.get("train_steps_per_s")
    curve = _written(out / "learning_curve.png", started)
    progress_csv = out / "progress.csv" if (out / "progress.csv").exists() else None  # a new run starts it afresh
    if args.json:
        emit_json(
            args,
            {
                "ok": True,
                "model": path,
                "learning_curve": curve,
                "progress": progress_csv,
                "steps": meta.get("steps"),
                "steps_per_s": speed,
                "train_s": meta.get("train_wall_s"),
                "total_s": round(total, 1),
            },
        )
    else:
        print(
            f"model: {path}\n"
            + (
                f"learning curve: {curve}\n"
                if curve is not None
                else f"no learning curve or progress.csv: progress.csv gets a row every {cfg.summary_every:,} "
                f"steps and the curve is drawn from it; {meta.get('steps'):,} steps gave none\n"
            )
            + f"{meta.get('steps'):,} steps in {meta.get('train_wall_s')} s of training"
            + (f" ({speed:,.0f} steps/s)" if speed else "")
            + f", {total:.0f} s in all with the layouts"
        )
    return 0


def _written(path: Path, since: float) -> Path | None:
    """``path`` when this run wrote it (a curve left by an earlier run in the folder is not this run's)."""
    try:
        return path if path.stat().st_mtime >= since - 1.0 else None
    except FileNotFoundError:
        return None
