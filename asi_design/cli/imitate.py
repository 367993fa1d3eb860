"""``asi-design imitate``: teach a shooter model's actor the moves of a scripted shooter (the insider)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numba

from asi_design.cli._common import add_jobs_argument, capped, command_line, emit_json, say
from asi_design.core.errors import AsiDesignError, ConfigError
from asi_design.core.registry import suggest
from asi_design.policy.config import CURRICULA, TrainConfig
from asi_design.policy.imitate import ImitateConfig

__all__ = ["register"]


def _numbers(text: str) -> tuple[int, ...]:
    """``4,6`` as ``(4, 6)`` (``--epochs``, ``--layouts``)."""
    try:
        return tuple(int(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected whole numbers separated by commas, got {text!r}") from None


def _names(text: str) -> tuple[str, ...]:
    names = tuple(x.strip() for x in text.split(",") if x.strip())
    for n in names or (text,):
        if n not in CURRICULA:
            raise argparse.ArgumentTypeError(
                f"unknown curriculum {n!r}{suggest(n, CURRICULA)} (known: {', '.join(CURRICULA)})"
            )
    return names


def register(sub: argparse._SubParsersAction) -> None:
    d, t = ImitateConfig(), TrainConfig()
    p = sub.add_parser(
        "imitate",
        help="teach a shooter model the moves of a scripted shooter (the insider)",
        description="Behaviour cloning with DAgger (asi_design.policy.imitate): the teacher plays generated "
        "training layouts, the model's actor is fitted to its actions, and each later round the fitted "
        "model drives most steps while the teacher labels them. Writes OUT/shooter.pt, .npz, .json and "
        ".policy.npz (the actor taught, the critic kept), ready for 'asi-design train --init-from OUT'.",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (the model)")
    p.add_argument(
        "--init-from",
        metavar="MODEL",
        default="shipped",
        help="the model whose actor is taught (a folder, or 'shipped'; default shipped): its inputs, "
        "normaliser and critic stay",
    )
    p.add_argument("--teacher", default="insider", help="the registered shooter copied (default insider)")
    p.add_argument(
        "--epochs",
        type=_numbers,
        default=d.epochs,
        metavar="E1,E2,...",
        help=f"passes over the data after each round, one number per round (default {','.join(map(str, d.epochs))})",
    )
    p.add_argument("--runs", type=int, default=d.runs, help=f"episodes per round (default {d.runs})")
    p.add_argument(
        "--teacher-share",
        type=float,
        default=d.teacher_share,
        metavar="P",
        help=f"after the first round, the share of steps the teacher drives (default {d.teacher_share})",
    )
    p.add_argument("--learning-rate", type=float, default=d.learning_rate, metavar="LR")
    p.add_argument("--batch-size", type=int, default=d.batch_size)
    p.add_argument("--n-envs", type=int, default=d.n_envs)
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument(
        "--curriculum",
        type=_names,
        default=(t.curriculum,),
        metavar="NAME[,NAME...]",
        help=f"which layouts, as train's (one of {', '.join(CURRICULA)}), or several, comma-separated: "
        f"every episode draws one of all their layouts (default {t.curriculum})",
    )
    p.add_argument(
        "--layouts",
        type=_numbers,
        default=(t.layouts,),
        metavar="N[,N...]",
        help=f"generated layouts of each curriculum (default {t.layouts})",
    )
    p.add_argument("--layout-seed", type=int, default=t.layout_seed, help="seed of the first layout of each")
    p.add_argument("--preset", default=t.preset)
    p.add_argument("--episode", choices=("incident", "study"), default=t.episode, help="as train's --episode")
    add_jobs_argument(p, "threads for the simulator (default: all cores); the numbers do not depend on it")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from asi_design.policy.imitate import imitate
    from asi_design.policy.model import load_model
    from asi_design.policy.train import training_sim_config, training_worlds
    from asi_design.shooters import get_shooter

    cfg = ImitateConfig(
        epochs=tuple(args.epochs),
        runs=capped(args, "runs", args.runs, "--runs"),
        teacher_share=args.teacher_share,
        learning_rate=args.learning_rate,
        batch_size=args.batch_size,
        n_envs=capped(args, "envs", args.n_envs, "--n-envs"),
        seed=args.seed,
    )
    if len(args.layouts) != len(args.curriculum):
        raise ConfigError(
            f"imitate: --layouts gives {len(args.layouts)} count(s) for {len(args.curriculum)} curricula; one each"
        )
    mix = [
        TrainConfig(
            layouts=capped(args, "layouts", n, "--layouts"),
            layout_seed=args.layout_seed,
            curriculum=name,
            preset=args.preset,
            episode=args.episode,
        )
        for name, n in zip(args.curriculum, args.layouts, strict=True)
    ]
    train_cfg = mix[0]
    if args.jobs:
        numba.set_num_threads(min(args.jobs, numba.config.NUMBA_NUM_THREADS))
    base = None if args.init_from == "shipped" else args.init_from
    load_model(base)  # a missing or damaged model is one line now, not after minutes of layouts
    teacher = get_shooter(args.teacher)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise AsiDesignError(f"{out}: exists and is not a folder")
    sim_cfg = training_sim_config(train_cfg)
    cap = capped(args, "time_cap", int(sim_cfg.time_cap), "the incident (s)")
    if cap < sim_cfg.time_cap:
        sim_cfg = sim_cfg.replace(time_cap=float(cap))
    if sim_cfg.shooter_present is False:
        raise ConfigError(f"imitate: preset {args.preset!r} has no shooter to learn from")
    command = command_line(args)
    t0 = time.perf_counter()
    worlds = []
    for c in mix:
        say(args, f"building {c.layouts} {c.curriculum} layouts")
        worlds += training_worlds(c.layouts, seed=c.layout_seed, curriculum=c.curriculum)
    shown: dict[str, float] = {}

    def progress(what: str, done: float, total: float) -> None:
        if getattr(args, "quiet", False) or not sys.stderr.isatty():
            return
        if done >= total or done - shown.get(what, -1e9) >= total / 20:
            shown[what] = done
            print(f"\r{what} {done:,.0f}/{total:,.0f}", end="\n" if done >= total else "", file=sys.stderr)

    path, rounds = imitate(
        base,
        teacher,
        worlds,
        sim_cfg,
        cfg,
        out,
        record={
            "command": command,
            "teacher": args.teacher,
            "layouts": [{"curriculum": c.curriculum, "n": c.layouts, "first_seed": c.layout_seed} for c in mix],
            "preset": args.preset,
            "episode": args.episode,
        },
        progress=progress,
    )
    total = time.perf_counter() - t0
    if args.json:
        emit_json(args, {"ok": True, "model": path, "rounds": rounds, "total_s": round(total, 1)})
        return 0
    print(f"model: {path}")
    for r in rounds:
        print(
            f"round {r['round']}: teacher drove {100 * r['teacher_share']:.0f} % of {r['steps']:,} steps "
            f"({r['episodes']} episodes, harm {100 * r['harm_rate']:.1f} %); the actor agrees with it on "
            f"{100 * r['agreement']:.1f} % of held-back steps (was {100 * r['agreement_before']:.1f} %)"
        )
    print(f"{total:.0f} s in all; go on with: asi-design train --init-from {out} (and the model's memory options)")
    return 0
