"""Rebuild the shipped shooter model (``asi_design/models/shooter.npz``, ``.pt`` and ``.json``).

Trains PPO for 40 M steps (the shipped model's count) with ``TrainConfig``'s defaults: the
study's Table 1 settings, the ``default`` preset's own incident (armed response at 300 s, the
behavioural occupants) and the ``mixed`` curriculum of 200 generated layouts (offices, large
floors up to 5,000 m2, open-plan halls, sparse occupancy). About 14 minutes on two quiet cores
(``asi-design train`` prints the steps/s and the total). Then copies the model, its full policy
and the learning curve into the package and docs. Run from the repository:

    .venv/bin/python examples/train_shooter.py [--out /tmp/shooter] [--no-install]
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from asi_design.policy.train import TrainConfig, train

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="/tmp/asi-shooter", help="training folder (checkpoints, curve)")
    ap.add_argument("--steps", type=int, default=40_000_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-install", action="store_true", help="do not copy the model into asi_design/models/")
    args = ap.parse_args()
    cfg = TrainConfig(steps=args.steps, seed=args.seed, checkpoint_every=10_000_000)
    cmd = f"asi-design train --steps {args.steps} --seed {args.seed} --out {args.out} --checkpoint-every 10000000"
    model = train(cfg, args.out, progress=True, command=cmd)
    print(f"trained: {model}")
    if not args.no_install:
        dest = ROOT / "asi_design" / "models"
        dest.mkdir(exist_ok=True)
        for suffix in (".npz", ".pt", ".json", ".policy.npz"):  # .policy.npz: the critic too (export-model, --adapt)
            shutil.copy(model.with_name(model.stem + suffix), dest / f"shooter{suffix}")
        shutil.copy(Path(args.out) / "progress.csv", ROOT / "docs" / "shooter_progress.csv")
        shutil.copy(Path(args.out) / "learning_curve.png", ROOT / "docs" / "learning_curve.png")
        print(f"installed into {dest}; learning curve in docs/learning_curve.png")


if __name__ == "__main__":
    main()
