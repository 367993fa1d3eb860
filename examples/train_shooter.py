"""Rebuild the shipped shooter model (``asi_design/models/shooter.npz``, ``.pt``, ``.json``, ``.policy.npz``).

Four stages, as the shipped model was made (docs/shooter.md):

1. **40 M steps without memory** (``asi-design train --steps 40000000``): ``TrainConfig``'s
   defaults, the study's Table 1 settings, the ``default`` preset's own incident (armed response
   at 300 s, the behavioural occupants) and the ``mixed`` curriculum of 200 generated layouts
   (offices, large floors up to 5,000 m2, open-plan halls, sparse occupancy);
2. **10 M steps with memory, started from stage 1** (``asi-design train --init-from STAGE1
   --memory-map --memory-sight --steps 10000000 --seed 1 --jobs 1``): the visit map and the last
   sighting added with their weights at zero (``asi_design.policy.warm_start``), clip 0.1 and
   entropy 0.001; one torch thread, as the shipped model was trained (torch's sums may differ
   by thread count);
3. **40 M steps on buildings, started from stage 2** (``asi-design train --init-from STAGE2
   --memory-map --memory-sight --memory-stairs --tune new-inputs --curriculum buildings
   --layouts 40 --ent-coef 0.01 --learning-rate 2e-3 --steps 40000000``): the stair values
   added (the nearest way up and down, the storey), and only the weights that read them
   trained, on 40 generated offices and schools of 2-4 storeys, with an entropy bonus so that
   the model tries the stairs at all; every other weight and the normaliser stay stage 2's, so
   on one storey the model plays exactly as stage 2 does;
4. **10 M steps with the rooms, started from stage 3** (``asi-design train --init-from STAGE3
   --memory-map --memory-sight --memory-stairs --memory-rooms --steps 10000000 --seed 1 --jobs
   1``): the room values added (what an insider knows: the walk to the rooms where most people
   sat that it has not entered, ``asi_design.policy.room_memory``), every weight trained, on the
   ``mixed`` curriculum, clip 0.1 and entropy 0.001.

Then copies the model, its full policy and the learning curve of the stages into the package
and docs. ``--stage1 DIR`` skips stage 1 and starts from a model already trained; ``--stage2
DIR`` skips stages 1 and 2 (``stage3``: the third stage kept in the repository, less its stair
inputs, which is the second stage bit for bit); ``--stage3 DIR`` skips stages 1-3 (``stage3``:
the third stage as shipped before the rooms, ``tests/data/shooter_stage3``, whose weights'
hash the shipped model records as its start). Run from the repository:

    .venv/bin/python examples/train_shooter.py [--out /tmp/asi-shooter] [--stage1 DIR] [--stage2 DIR] [--stage3 DIR] [--no-install]
"""

from __future__ import annotations

import argparse
import csv
import shutil
from pathlib import Path

from asi_design.policy.train import TrainConfig, plot_learning_curve, train
from asi_design.policy.warm_start import without_stairs

ROOT = Path(__file__).resolve().parents[1]
STAGE1_STEPS = 40_000_000
STAGE2_STEPS = 10_000_000
STAGE3_STEPS = 40_000_000
STAGE3_LEARNING_RATE = 2e-3
STAGE3_ENT_COEF = 0.01
STAGE3_LAYOUTS = 40
STAGE4_STEPS = 10_000_000
STAGE3_KEPT = ROOT / "tests" / "data" / "shooter_stage3"  # the third stage, shipped before the rooms


def _joined_progress(stage1: Path, stage2: Path, out: Path) -> int:
    """Both stages' progress.csv as one, stage 2's steps after stage 1's last; returns where stage 2 begins."""
    first = list(csv.DictReader((stage1 / "progress.csv").open()))
    second = list(csv.DictReader((stage2 / "progress.csv").open())) if (stage2 / "progress.csv").exists() else []
    offset = int(first[-1]["step"]) if first else 0
    for row in second:
        row["step"] = str(int(row["step"]) + offset)
    out.mkdir(parents=True, exist_ok=True)
    with (out / "progress.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(first[0] if first else second[0]))
        w.writeheader()
        w.writerows(first + second)
    return offset


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="/tmp/asi-shooter", help="training folder (stage1/, stage2/, joined/)")
    ap.add_argument("--stage1", default=None, metavar="DIR", help="a stage-1 model already trained (skips stage 1)")
    ap.add_argument(
        "--stage2", default=None, metavar="DIR", help="a stage-2 model already trained, or 'stage3' (skips 1 and 2)"
    )
    ap.add_argument(
        "--stage3", default=None, metavar="DIR", help="a stage-3 model already trained, or 'stage3' (skips 1-3)"
    )
    ap.add_argument("--no-install", action="store_true", help="do not copy the model into asi_design/models/")
    args = ap.parse_args()
    out = Path(args.out)
    if args.stage3:
        model = _stage4(out, str(STAGE3_KEPT) if args.stage3 == "stage3" else args.stage3)
    elif args.stage2:
        model = _stage4(out, str(_stage3(out, args.stage2)))
    else:
        model = _stage4(out, str(_stages(out, args.stage1)))
    if not args.no_install:
        dest = ROOT / "asi_design" / "models"
        dest.mkdir(exist_ok=True)
        for suffix in (".npz", ".pt", ".json", ".policy.npz"):  # .policy.npz: the critic too (export-model, --adapt)
            shutil.copy(model.with_name(model.stem + suffix), dest / f"shooter{suffix}")
        print(f"installed into {dest}")


def _stage3(out: Path, stage2: str) -> Path:
    """Stage 3: the stair values, their weights alone trained on generated buildings.

    ``stage2`` may be ``stage3``: the third stage kept in the repository less its stair inputs,
    which is the second stage bit for bit (``asi_design.policy.warm_start.without_stairs``).
    """
    stage3 = out / "stage3"
    if stage2 == "stage3":
        stage2 = str(without_stairs(STAGE3_KEPT, out / "stage2-kept"))
    cfg = TrainConfig.fine_tune(
        steps=STAGE3_STEPS,
        init_from=stage2,
        memory_map=True,
        memory_sight=True,
        memory_stairs=True,
        tune="new-inputs",
        curriculum="buildings",
        layouts=STAGE3_LAYOUTS,
        learning_rate=STAGE3_LEARNING_RATE,
        ent_coef=STAGE3_ENT_COEF,
        checkpoint_every=10_000_000,
    )
    cmd = (
        f"asi-design train --init-from {stage2} --memory-map --memory-sight --memory-stairs --tune new-inputs "
        f"--curriculum buildings --layouts {STAGE3_LAYOUTS} --ent-coef {STAGE3_ENT_COEF} "
        f"--learning-rate {STAGE3_LEARNING_RATE} --steps {STAGE3_STEPS} --checkpoint-every 10000000 "
        f"--out {stage3}"
    )
    model = train(cfg, stage3, progress=True, command=cmd)
    shutil.copy(stage3 / "learning_curve.png", ROOT / "docs" / "learning_curve_stairs.png")
    shutil.copy(stage3 / "progress.csv", ROOT / "docs" / "shooter_progress_stairs.csv")
    print(f"trained: {model}")
    return stage3


def _stage4(out: Path, stage3: str) -> Path:
    """Stage 4: the room values added to stage 3, every weight trained on one-storey plans."""
    stage4 = out / "stage4"
    cfg = TrainConfig.fine_tune(
        steps=STAGE4_STEPS,
        seed=1,
        init_from=stage3,
        memory_map=True,
        memory_sight=True,
        memory_stairs=True,
        memory_rooms=True,
        checkpoint_every=2_000_000,
        torch_threads=1,
    )
    cmd = (
        f"asi-design train --init-from {stage3} --memory-map --memory-sight --memory-stairs --memory-rooms "
        f"--steps {STAGE4_STEPS} --seed 1 --jobs 1 --checkpoint-every 2000000 --out {stage4}"
    )
    model = train(cfg, stage4, progress=True, command=cmd)
    shutil.copy(stage4 / "learning_curve.png", ROOT / "docs" / "learning_curve_rooms.png")
    shutil.copy(stage4 / "progress.csv", ROOT / "docs" / "shooter_progress_rooms.csv")
    print(f"trained: {model}")
    return model


def _stages(out: Path, given_stage1: str | None) -> Path:
    """Stages 1 (unless given) and 2 on one-storey plans, then stage 3 from stage 2."""
    stage1 = Path(given_stage1) if given_stage1 else out / "stage1"
    if not given_stage1:
        cmd = f"asi-design train --steps {STAGE1_STEPS} --out {stage1} --checkpoint-every 10000000"
        train(TrainConfig(steps=STAGE1_STEPS, checkpoint_every=10_000_000), stage1, progress=True, command=cmd)
    stage2 = out / "stage2"
    cfg = TrainConfig.fine_tune(
        steps=STAGE2_STEPS,
        seed=1,
        init_from=str(stage1),
        memory_map=True,
        memory_sight=True,
        checkpoint_every=2_000_000,
        torch_threads=1,
    )
    cmd = (
        f"asi-design train --init-from {stage1} --memory-map --memory-sight --steps {STAGE2_STEPS} --seed 1 "
        f"--out {stage2} --jobs 1 --checkpoint-every 2000000"
    )
    train(cfg, stage2, progress=True, command=cmd)
    joined = out / "joined"
    offset = _joined_progress(stage1, stage2, joined)
    plot_learning_curve(joined, marks={offset: "memory added"})
    shutil.copy(joined / "progress.csv", ROOT / "docs" / "shooter_progress.csv")
    shutil.copy(joined / "learning_curve.png", ROOT / "docs" / "learning_curve.png")
    return _stage3(out, str(stage2))


if __name__ == "__main__":
    main()
