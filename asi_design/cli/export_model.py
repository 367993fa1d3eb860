"""``asi-design export-model DIR``: the shooter as a stable-baselines3 zip that loads and goes on training."""

from __future__ import annotations

import argparse

from asi_design.cli._common import emit_json
from asi_design.core.errors import ConfigError

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "export-model",
        help="write the shooter as a stable-baselines3 model (PPO.load)",
        description="Write a shooter model (default: the shipped one) as a stable-baselines3 zip that PPO.load opens "
        "and can continue training, with the observation normaliser as VecNormalize statistics "
        "(vecnormalize.pkl) and export.json saying what is in it. The shipped model keeps actor and critic; "
        "a model that kept its actor only (those shipped before) exports with a freshly initialised "
        "critic. See docs/shooter.md.",
    )
    p.add_argument("dir", nargs="?", metavar="DIR", help="folder to write (or --out DIR)")
    p.add_argument("--out", metavar="DIR", help="folder to write (the same as DIR)")
    p.add_argument(
        "--model",
        metavar="MODEL_DIR",
        help="a trained model folder or file (shooter.pt/.npz/.json; default: the shipped model)",
    )
    p.add_argument("--policy", default="ppo", metavar="CLASS", help="SB3 policy class to export as (default: ppo)")
    p.add_argument("--seed", type=int, default=0, help="seed of a fresh critic's initialisation (default 0)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.dir and args.out and args.dir != args.out:
        raise ConfigError(f"two output folders: {args.dir} and --out {args.out}; give one")
    target = args.dir or args.out
    if not target:
        raise ConfigError("export-model needs an output folder: asi-design export-model DIR")
    from asi_design.policy.export import export_model  # loads torch and stable-baselines3 (2-4 s)

    done = export_model(args.model, target, policy=args.policy, seed=args.seed)
    if args.json:
        emit_json(
            args,
            {
                "ok": True,
                "zip": done.zip,
                "vecnormalize": done.vecnormalize,
                "info": done.info,
                "policy": done.policy,
                "critic": done.critic,
            },
        )
    elif not args.quiet:
        print(f"wrote {done.zip} ({done.policy}, critic {done.critic}), {done.vecnormalize}, {done.info}")
    return 0
