"""Rebuild the shipped shooter model (``asi_design/models/shooter.npz``, ``.pt``, ``.json``, ``.policy.npz``).

Twelve stages, as the shipped model was made (docs/shooter.md):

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
   ``mixed`` curriculum, clip 0.1 and entropy 0.001 (the model shipped before the imitation,
   kept as ``tests/data/shooter_rooms``);
5. **the insider's moves taught to stage 4** (``asi-design imitate --init-from STAGE4
   --curriculum mixed --layouts 200 --jobs 1``): behaviour cloning with two DAgger rounds
   (``asi_design.policy.imitate``), the actor only;
6. **10 M steps of PPO from stage 5** on the ``mixed`` curriculum (stage 4's settings);
7. **5 M steps on 40 buildings from stage 6** (``--curriculum buildings --layouts 40``): the
   imitation copies the insider's "sweep this storey first", and these steps win the stairs back;
8. **10 M steps on the ``storeys`` curriculum from stage 7** (``--curriculum storeys --layouts
   240``: the ``mixed`` layouts and 48 buildings in one run);
9. **5 M steps on 40 buildings from stage 8**, seed 2 (seed 1 of this stage was the other
   candidate, docs/shooter.md; the model shipped before the portals, kept as
   ``tests/data/shooter_taught``);
10. **10 M steps on the ``storeys`` curriculum from stage 9 with the room values aimed along the
    walk** (``--room-portals``: at the farthest doorway or corridor opening on the way the
    shooter can walk to in a straight line, not at the next part of the building's centre; the
    model shipped before the sight walk, kept as ``tests/data/shooter_aimed``);
11. **10 M steps on the ``storeys`` curriculum from stage 10 with the sighting aimed along the
    walk** (``--sight-walk``: round the counters and desks the rays see over, where the straight
    line to the person last seen is blocked; the model shipped before the ray walk, kept as
    ``tests/data/shooter_walked``);
12. **10 M steps on the ``storeys`` curriculum from stage 11 with the rays read as the walk sees
    them** (``--ray-walk``: a ray that sees a person over furniture the shooter cannot walk
    through reads as the furniture in the way), seed 1 (the model shipped before the furniture
    rays, kept as ``tests/data/shooter_rays``);
13. **10 M steps on the ``furnished`` curriculum from stage 12 with every ray read at the
    furniture in its way** (``--furniture-rays``: the ``storeys`` layouts with see-through counters
    and rows of tables in each one-storey plan), seed 1.

Then copies the model, its full policy and the learning curve of the stages into the package
and docs. ``--stage1 DIR`` skips stage 1 and starts from a model already trained; ``--stage2
DIR`` skips stages 1 and 2 (``stage3``: the third stage kept in the repository, less its stair
inputs, which is the second stage bit for bit); ``--stage3 DIR`` skips stages 1-3 (``stage3``:
the third stage as shipped before the rooms, ``tests/data/shooter_stage3``, whose weights'
hash the fourth stage records as its start); ``--stage4 DIR`` skips stages 1-4 (``rooms``: the
fourth stage, ``tests/data/shooter_rooms``, whose weights' hash the fifth records as its
start); ``--stage9 DIR`` skips stages 1-9 (``taught``: the ninth stage, ``tests/data/shooter_taught``,
whose weights' hash the tenth records as its start); ``--stage10 DIR`` skips stages 1-10
(``aimed``: the tenth stage, ``tests/data/shooter_aimed``, whose weights' hash the eleventh
records as its start); ``--stage11 DIR`` skips stages 1-11 (``walked``: the eleventh stage,
``tests/data/shooter_walked``, whose weights' hash the twelfth records as its start);
``--stage12 DIR`` skips stages 1-12 (``rays``: the twelfth stage, ``tests/data/shooter_rays``,
whose weights' hash the thirteenth records as its start). Stages 5-9 take about 45 minutes on
one core, the tenth about 17, the eleventh to the thirteenth 12-17 each. Run from the repository:

    .venv/bin/python examples/train_shooter.py [--out /tmp/asi-shooter] [--stage1 DIR] [--stage2 DIR] [--stage3 DIR] [--stage4 DIR] [--stage9 DIR] [--stage10 DIR] [--stage11 DIR] [--stage12 DIR] [--no-install]
"""

from __future__ import annotations

import argparse
import csv
import shutil
from pathlib import Path
from typing import NamedTuple

from asi_design.cli import main as cli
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
STAGE4_KEPT = ROOT / "tests" / "data" / "shooter_rooms"  # the fourth stage, shipped before the imitation
MEMORY = ("--memory-map", "--memory-sight", "--memory-stairs", "--memory-rooms")


class Later(NamedTuple):
    """One PPO stage after the imitation: ``steps`` on ``curriculum`` (``layouts`` of it) with ``seed``."""

    name: str
    steps: int
    curriculum: str
    layouts: int
    seed: int
    checkpoint_every: int
    portals: bool = False  # the room values aimed along the walk's openings (--room-portals)
    walk: bool = False  # the sighting aimed along the walk round furniture (--sight-walk)
    rays: bool = False  # the rays read as the furniture in front of people it cannot walk to (--ray-walk)
    furniture: bool = False  # every ray read at the furniture in its way (--furniture-rays)


#: Stage 4: the room values added to stage 3, every weight trained on one-storey plans.
STAGE4 = Later("stage4", STAGE4_STEPS, "mixed", 200, 1, 2_000_000)

#: Stages 6-9, in order, each from the one before (the settings of the commands recorded in each model).
LATER = (
    Later("stage6", 10_000_000, "mixed", 200, 1, 2_000_000),
    Later("stage7", 5_000_000, "buildings", 40, 1, 1_000_000),
    Later("stage8", 10_000_000, "storeys", 240, 1, 5_000_000),
    Later("stage9", 5_000_000, "buildings", 40, 2, 5_000_000),
)

#: Stage 10 on, from stage 9: the room values aimed along the walk, the sighting, the rays, every ray (the last is shipped).
AIMED = (
    Later("stage10", 10_000_000, "storeys", 240, 1, 5_000_000, portals=True),
    Later("stage11", 10_000_000, "storeys", 240, 1, 5_000_000, portals=True, walk=True),
    Later("stage12", 10_000_000, "storeys", 240, 1, 5_000_000, portals=True, walk=True, rays=True),
    Later("stage13", 10_000_000, "furnished", 240, 1, 5_000_000, portals=True, walk=True, rays=True, furniture=True),
)
STAGE9_KEPT = ROOT / "tests" / "data" / "shooter_taught"  # the ninth stage, shipped before the portals
STAGE10_KEPT = ROOT / "tests" / "data" / "shooter_aimed"  # the tenth stage, shipped before the sight walk
STAGE11_KEPT = ROOT / "tests" / "data" / "shooter_walked"  # the eleventh stage, shipped before the ray walk
STAGE12_KEPT = ROOT / "tests" / "data" / "shooter_rays"  # the twelfth stage, shipped before the furniture rays


def _joined_progress(stages: list[Path], out: Path) -> list[int]:
    """The stages' progress.csv as one, each stage's steps after the last one's; returns where each begins."""
    rows: list[dict[str, str]] = []
    starts = []
    for stage in stages:
        offset = int(rows[-1]["step"]) if rows else 0
        starts.append(offset)
        path = stage / "progress.csv"
        for row in csv.DictReader(path.open()) if path.exists() else ():
            rows.append({**row, "step": str(int(row["step"]) + offset)})
    out.mkdir(parents=True, exist_ok=True)
    with (out / "progress.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return starts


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
    ap.add_argument(
        "--stage4", default=None, metavar="DIR", help="a stage-4 model already trained, or 'rooms' (skips 1-4)"
    )
    ap.add_argument(
        "--stage9", default=None, metavar="DIR", help="a stage-9 model already trained, or 'taught' (skips 1-9)"
    )
    ap.add_argument(
        "--stage10", default=None, metavar="DIR", help="a stage-10 model already trained, or 'aimed' (skips 1-10)"
    )
    ap.add_argument(
        "--stage11", default=None, metavar="DIR", help="a stage-11 model already trained, or 'walked' (skips 1-11)"
    )
    ap.add_argument(
        "--stage12", default=None, metavar="DIR", help="a stage-12 model already trained, or 'rays' (skips 1-12)"
    )
    ap.add_argument("--no-install", action="store_true", help="do not copy the model into asi_design/models/")
    args = ap.parse_args()
    out = Path(args.out)
    if args.stage12:
        model = _later_stages(out, STAGE12_KEPT if args.stage12 == "rays" else Path(args.stage12), AIMED[3:])
    elif args.stage11:
        model = _later_stages(out, STAGE11_KEPT if args.stage11 == "walked" else Path(args.stage11), AIMED[2:])
    elif args.stage10:
        model = _later_stages(out, STAGE10_KEPT if args.stage10 == "aimed" else Path(args.stage10), AIMED[1:])
    elif args.stage9:
        model = _aimed(out, STAGE9_KEPT if args.stage9 == "taught" else Path(args.stage9))
    else:
        model = _aimed(out, _through_stage9(args, out))
    if not args.no_install:
        dest = ROOT / "asi_design" / "models"
        dest.mkdir(exist_ok=True)
        for suffix in (".npz", ".pt", ".json", ".policy.npz"):  # .policy.npz: the critic too (export-model, --adapt)
            shutil.copy(model.with_name(model.stem + suffix), dest / f"shooter{suffix}")
        print(f"installed into {dest}")


def _through_stage9(args, out: Path) -> Path:
    """Stages 1-9 (less those a given earlier stage skips); returns stage 9's folder."""
    if args.stage4:
        stage4 = STAGE4_KEPT if args.stage4 == "rooms" else Path(args.stage4)
    elif args.stage3:
        stage4 = _stage4(out, str(STAGE3_KEPT) if args.stage3 == "stage3" else args.stage3).parent
    elif args.stage2:
        stage4 = _stage4(out, str(_stage3(out, args.stage2))).parent
    else:
        stage4 = _stage4(out, str(_stages(out, args.stage1))).parent
    return _taught(out, stage4).parent


def _aimed(out: Path, stage9: Path) -> Path:
    """Stage 10 on: the room values aimed along the walk, the sighting, the rays, every ray, PPO from stage 9; returns the last model."""
    return _later_stages(out, stage9, AIMED)


def _later_stages(out: Path, start: Path, stages: tuple[Later, ...]) -> Path:
    """PPO stages one after another, each from the one before (the first from ``start``); returns the last model."""
    before, model = start, start / "shooter.npz"
    for later in stages:
        here = out / later.name
        cfg, cmd = stage_config(later, str(before)), stage_command(later, str(before), here)
        model = train(cfg, here, progress=True, command=cmd)
        print(f"trained: {model}")
        before = here
    return model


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
    stage4 = out / STAGE4.name
    cfg, cmd = stage_config(STAGE4, stage3), stage_command(STAGE4, stage3, stage4)
    model = train(cfg, stage4, progress=True, command=cmd)
    shutil.copy(stage4 / "learning_curve.png", ROOT / "docs" / "learning_curve_rooms.png")
    shutil.copy(stage4 / "progress.csv", ROOT / "docs" / "shooter_progress_rooms.csv")
    print(f"trained: {model}")
    return model


def stage_config(later: Later, init_from: str) -> TrainConfig:
    """The training settings of stage 4 or one of the stages from 6 on, started from ``init_from``."""
    return TrainConfig.fine_tune(
        steps=later.steps,
        seed=later.seed,
        init_from=init_from,
        memory_map=True,
        memory_sight=True,
        memory_stairs=True,
        memory_rooms=True,
        room_portals=later.portals,
        sight_walk=later.walk,
        ray_walk=later.rays,
        furniture_rays=later.furniture,
        checkpoint_every=later.checkpoint_every,
        torch_threads=1,
        **({} if later.curriculum == "mixed" else {"curriculum": later.curriculum, "layouts": later.layouts}),
    )


def stage_command(later: Later, init_from: str, out: Path) -> str:
    """The ``asi-design train`` command :func:`stage_config` stands for, as the model records it."""
    where = "" if later.curriculum == "mixed" else f"--curriculum {later.curriculum} --layouts {later.layouts} "
    memory = " ".join(
        [
            *MEMORY,
            *(["--room-portals"] if later.portals else []),
            *(["--sight-walk"] if later.walk else []),
            *(["--ray-walk"] if later.rays else []),
            *(["--furniture-rays"] if later.furniture else []),
        ]
    )
    return (
        f"asi-design train --init-from {init_from} {memory} {where}--steps {later.steps} "
        f"--seed {later.seed} --jobs 1 --checkpoint-every {later.checkpoint_every} --out {out}"
    )


def _taught(out: Path, stage4: Path) -> Path:
    """Stages 5-9: the insider's moves taught to stage 4, then PPO on floors, buildings and both."""
    stage5 = out / "stage5"
    argv = ["imitate", "--init-from", str(stage4), "--curriculum", "mixed", "--layouts", "200"]
    if cli([*argv, "--jobs", "1", "--out", str(stage5)]) != 0:
        raise SystemExit(f"imitate failed: {stage5}")
    model = _later_stages(out, stage5, LATER)
    joined = out / "joined-taught"
    starts = _joined_progress([out / later.name for later in LATER], joined)
    plot_learning_curve(joined, marks={start: later.curriculum for start, later in zip(starts, LATER, strict=True)})
    shutil.copy(joined / "progress.csv", ROOT / "docs" / "shooter_progress_taught.csv")
    shutil.copy(joined / "learning_curve.png", ROOT / "docs" / "learning_curve_taught.png")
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
    offset = _joined_progress([stage1, stage2], joined)[1]
    plot_learning_curve(joined, marks={offset: "memory added"})
    shutil.copy(joined / "progress.csv", ROOT / "docs" / "shooter_progress.csv")
    shutil.copy(joined / "learning_curve.png", ROOT / "docs" / "learning_curve.png")
    return _stage3(out, str(stage2))


if __name__ == "__main__":
    main()
