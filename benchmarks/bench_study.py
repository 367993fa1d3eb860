"""The reference study's exits case study end to end: 22 configurations x 100 runs, timed by stage.

    .venv/bin/python benchmarks/bench_study.py [ppo|greedy|random|MODEL_DIR] [--runs 100] [--jobs N]
                                               [--plan layouts/office.yaml] [--keep DIR]

Runs what ``asi-design study exits`` runs, in this process, timed by stage: ``imports``,
``plan`` (reading the plan, checking the shooter, setting up the 22 configurations),
``simulation`` (every run through the batch runner and the run store; the workers rasterise
and solve each configuration's world as part of it: ``worker_world_s`` is their summed CPU
time for that), ``statistics`` (both ANOVA levels with Tukey HSD, importance) and ``report``
(figures, results.json, runs.csv, Markdown, HTML; the statistics the report repeats are taken
out). Prints one JSON object with the wall time (``wall_s``: plan to report, as the study
has always been timed here; ``wall_with_imports_s`` adds the imports a command pays), the
60 s target, and the shares against the study's targets: statistics at most 10 % of the wall
time, the wall time at most 1.25 x the simulation time (``targets``, each with ``met``).
The shooter defaults to ``ppo`` and falls back to ``greedy`` when the PPO model is not
available (``shooter_fallback`` says so).

``--occupant-models`` (issue 15) runs the whole study twice in this process, first with the
study's occupants (``SimConfig`` ``STUDY_OCCUPANTS``: the occupant model switched off) and then
with the product's (``behavioural``), and adds ``occupant_models``: both wall times and their
ratio against the 1.5x target. The main figures are then the behavioural run's.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_S = 60.0
STATS_SHARE_TARGET = 0.10  # statistics / wall
WALL_TO_SIM_TARGET = 1.25  # wall / simulation
OCCUPANT_MODEL_TARGET = 1.5  # wall with the occupant model / wall with the study's occupants


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("shooter", nargs="?", default="ppo")
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    ap.add_argument("--plan", default=str(ROOT / "layouts" / "office.yaml"))
    ap.add_argument("--preset", default="default")
    ap.add_argument("--keep", help="write the report here instead of a temporary folder")
    ap.add_argument(
        "--occupant-models",
        action="store_true",
        help="run the study with the study's occupants and with the occupant model; compare wall times",
    )
    args = ap.parse_args(argv)
    if args.occupant_models:
        from asi_design.sim.config import STUDY_OCCUPANTS

        off = _study(args, dict(STUDY_OCCUPANTS))
        on = _study(args, None)
        on["occupant_models"] = {
            "study_wall_s": off["wall_s"],
            "behavioural_wall_s": on["wall_s"],
            "study_simulation_s": off["stages_s"]["simulation"],
            "behavioural_simulation_s": on["stages_s"]["simulation"],
            "ratio": round(on["wall_s"] / off["wall_s"], 3),
            "target": OCCUPANT_MODEL_TARGET,
            "met": on["wall_s"] / off["wall_s"] <= OCCUPANT_MODEL_TARGET,
            "study_full_access": off["full_access"],
        }
        print(json.dumps(on, indent=2))
        return 0
    print(json.dumps(_study(args, None), indent=2))
    return 0


def _study(args, sim) -> dict:
    """One timed run of the exits study (``sim``: SimConfig overrides of every configuration)."""

    t0 = time.perf_counter()
    from asi_design.analysis.study import analyse, study_report
    from asi_design.analysis.summary import load_runs
    from asi_design.core.errors import ModelError
    from asi_design.elements.apply import apply_elements
    from asi_design.io.registry import load_plan
    from asi_design.runs.execute import default_jobs, run_batch
    from asi_design.runs.store import RunStore
    from asi_design.runs.study import exit_study
    from asi_design.shooters.registry import check_shooter

    t_import = time.perf_counter() - t0

    t_plan0 = time.perf_counter()
    shooter, fallback = args.shooter, None
    try:
        shooter_id = check_shooter(shooter)
    except ModelError as exc:
        if shooter != "ppo":
            raise
        fallback, shooter = str(exc), "greedy"
        shooter_id = check_shooter(shooter)

    plan = apply_elements(load_plan(args.plan))
    batch = exit_study(
        plan, counts=[0, 1, 2], runs=args.runs, preset=args.preset, sim=sim, shooter=shooter, shooter_id=shooter_id
    )
    t_plan = time.perf_counter() - t_plan0

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.keep or tmp)
        out.mkdir(parents=True, exist_ok=True)
        (out / "runs.sqlite").unlink(missing_ok=True)
        with RunStore(out / "runs.sqlite") as store:
            store.open_batch(batch.config(), command="bench_study")
            t = time.perf_counter()
            run = run_batch(batch, store, jobs=args.jobs, progress=False)
            t_sim = time.perf_counter() - t
            t = time.perf_counter()
            runs = load_runs(batch, store, records=[batch.variants[0].name])
            res = analyse(batch, runs)
            t_stats = time.perf_counter() - t
            t = time.perf_counter()
            study_report(batch, store, out)
            t_report = max(0.0, time.perf_counter() - t - t_stats)  # study_report repeats the statistics
    wall = t_plan + t_sim + t_stats + t_report
    wall_imports = wall + t_import
    total_runs = len(batch.variants) * batch.runs
    full = res["by_count"]["groups"][0]
    return {
        "benchmark": "exits study",
        "occupant_model": batch.variants[0].sim.occupant_model,
        "plan": Path(args.plan).name,
        "shooter": shooter,
        "shooter_fallback": fallback,
        "configurations": len(batch.variants),
        "runs_per_configuration": batch.runs,
        "total_runs": total_runs,
        "jobs": args.jobs or default_jobs(),
        "cores": os.cpu_count(),
        "wall_s": round(wall, 2),
        "wall_with_imports_s": round(wall_imports, 2),
        "target_s": TARGET_S,
        "ratio_to_target": round(wall / TARGET_S, 3),
        "runs_per_s": round(total_runs / max(t_sim, 1e-9), 1),
        "stages_s": {
            "imports": round(t_import, 2),
            "plan": round(t_plan, 2),
            "simulation": round(t_sim, 2),
            "statistics": round(t_stats, 2),
            "report": round(t_report, 2),
        },
        "worker_world_s": round(run.world_seconds, 2),
        "targets": {
            "statistics_share": {
                "value": round(t_stats / wall, 4),
                "with_imports": round(t_stats / wall_imports, 4),
                "target": STATS_SHARE_TARGET,
                "met": t_stats / wall_imports <= STATS_SHARE_TARGET,
            },
            "wall_to_simulation": {
                "value": round(wall / t_sim, 3),
                "with_imports": round(wall_imports / t_sim, 3),
                "target": WALL_TO_SIM_TARGET,
                "met": wall_imports / t_sim <= WALL_TO_SIM_TARGET,
            },
        },
        "full_access": {
            "evacuation_pct": round(full["evacuation_rate"]["mean"], 2),
            "harm_pct": round(full["harm_rate"]["mean"], 2),
        },
        "load_average": [round(x, 2) for x in os.getloadavg()],
        "python": platform.python_version(),
    }


if __name__ == "__main__":
    sys.exit(main())
