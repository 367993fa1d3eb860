"""The main job, ``asi-design evaluate PLAN``, in a fresh process, timed by stage.

    .venv/bin/python benchmarks/bench_evaluate.py [--plan layouts/office.usda] [--runs 100]
                                                  [--shooter ppo] [--jobs N] [--keep DIR]

The command runs in a new Python process (so its imports count, as they do for a user) through
``asi_design.cli.run`` (the installed ``asi-design`` entry point), with timers wrapped around the functions each stage calls; the
numbers it computes are the command's own. Prints one JSON object:

- ``wall_s``: the subprocess from start to exit, measured here;
- ``stages_s``: ``startup`` (interpreter and site packages until the command's first line),
  ``imports`` (``asi_design.cli`` and every command's parser), ``plan_reading`` (``load_plan``),
  ``design_check`` (the gate every simulating command runs before writing anything), ``shooter`` (checking and loading the model, in the parent and the
  worker), ``world`` (raster and navigation fields), ``simulation`` (``run_episodes``: the
  kernel and the policy), ``metrics`` (per-run metrics, plugins included), ``store`` (the rest
  of the batch: SQLite writes), ``report`` (results.json, runs.csv, Markdown, HTML with the
  replay, results.usda) of which ``figures`` (building and drawing the figures; their PNGs are compressed on a
  background thread meanwhile)
  and ``results_layer`` (writing results.usda), ``exit`` (the interpreter
  shutting down after the command returned) and ``other`` (argument parsing, printing);
- ``ratio_wall_to_simulation`` against ``target_ratio`` (2.0), and the same against the batch
  time the command prints (``N new runs in X s``: world, shooter, simulation, metrics, store);
- ``torch_loaded``: whether torch was imported at any point (it should not be for evaluation);
- the load average before and after, since the machine may be shared.

The package's bytecode is compiled before the command starts, as pip does when it installs a
wheel and Python does on any first run: where ``PYTHONDONTWRITEBYTECODE`` is set (this project's
build machines set it) an editable install would otherwise compile every module on every start,
a cost no installed user pays.
"""

from __future__ import annotations

import argparse
import compileall
import contextlib
import functools
import io
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_RATIO = 2.0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plan", default=str(ROOT / "layouts" / "office.usda"))
    ap.add_argument("--runs", type=int, default=None, help="runs (default: the command's, 100)")
    ap.add_argument("--shooter", default="ppo")
    ap.add_argument("--jobs", type=int, default=None)
    ap.add_argument("--keep", help="write the report here instead of a temporary folder")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        return _child(args)
    compileall.compile_dir(ROOT / "asi_design", quiet=1)
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.keep or Path(tmp) / "report")
        if out.exists() and (out / "runs.sqlite").exists():
            (out / "runs.sqlite").unlink()  # always simulate every run
        timings = Path(tmp) / "timings.json"
        cmd = [
            sys.executable,
            str(Path(__file__).resolve()),
            "--child",
            str(timings),
            "--plan",
            args.plan,
            "--shooter",
            args.shooter,
            "--keep",
            str(out),
        ]
        cmd += ["--runs", str(args.runs)] if args.runs else []
        cmd += ["--jobs", str(args.jobs)] if args.jobs else []
        t_spawn = time.time()
        t = time.perf_counter()
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        wall = time.perf_counter() - t
        t_exit = time.time()
        if proc.returncode != 0:
            sys.stderr.write(proc.stdout + proc.stderr)
            return proc.returncode
        child = json.loads(timings.read_text())
    s = child["stages"]
    stages = {
        "startup": child["t_start"] - t_spawn,
        "imports": s["imports"],
        "plan_reading": s["plan_reading"],
        "design_check": s["design_check"],
        "shooter": s["shooter"],
        "world": s["world"],
        "simulation": s["simulation"],
        "metrics": s["metrics"],
        "store": s["batch"] - s["world"] - s["simulation"] - s["metrics"] - s["shooter_worker"],
        "report": s["report"],
        "figures": s["figures"],  # this and the two below are parts of the report's time
        "replay_runs": s["replay_runs"],
        "room_table": s["room_table"],
    }
    stages["exit"] = t_exit - child["t_end"]
    accounted = sum(v for k, v in stages.items() if k not in ("figures", "replay_runs", "room_table"))
    stages["other"] = wall - accounted
    sim = max(s["simulation"], 1e-9)
    print(
        json.dumps(
            {
                "benchmark": "asi-design evaluate",
                "plan": Path(args.plan).name,
                "runs": child["runs"],
                "shooter": args.shooter,
                "wall_s": round(wall, 2),
                "stages_s": {k: round(v, 3) for k, v in stages.items()},
                "batch_s": round(s["batch"], 2),
                "ratio_wall_to_simulation": round(wall / sim, 2),
                "ratio_wall_to_batch": round(wall / max(s["batch"], 1e-9), 2),
                "target_ratio": TARGET_RATIO,
                "met": wall / sim <= TARGET_RATIO,
                "torch_loaded": child["torch_loaded"],
                "heavy_modules_loaded": child["heavy"],
                "evacuation_pct": child["evacuation_pct"],
                "load_average_before": [round(x, 2) for x in load_before],
                "load_average_after": [round(x, 2) for x in os.getloadavg()],
                "cores": os.cpu_count(),
                "python": platform.python_version(),
            },
            indent=2,
        )
    )
    return 0


_TOTALS: dict[str, float] = {}


def _timed(key: str, fn):
    @functools.wraps(fn)
    def wrapper(*a, **k):
        t = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            _TOTALS[key] = _TOTALS.get(key, 0.0) + time.perf_counter() - t

    return wrapper


def _child(args: argparse.Namespace) -> int:
    t_start = time.time()
    t = time.perf_counter()
    import asi_design.cli as cli  # the command's own imports: what a user waits for before anything runs

    cli.build_parser("evaluate")  # what `asi-design evaluate` builds: the one command's parser
    imports = time.perf_counter() - t

    import asi_design.analysis.document as document
    import asi_design.cli._gate as gate
    import asi_design.cli.evaluate as evaluate
    import asi_design.drawing.figures as figures
    import asi_design.runs.execute as runs_execute

    gate.load_plan = _timed("plan_reading", gate.load_plan)
    gate.design_check = _timed("design_check", gate.design_check)
    evaluate.usd_layer = _timed("results_layer", evaluate.usd_layer)
    evaluate.check_shooter = _timed("shooter", evaluate.check_shooter)
    evaluate.execute = _timed("batch", evaluate.execute)
    evaluate.evaluate_report = _timed("report", evaluate.evaluate_report)
    runs_execute.build_world = _timed("world", runs_execute.build_world)
    runs_execute.shooter_from_spec = _timed("shooter_worker", runs_execute.shooter_from_spec)
    runs_execute.run_episodes = _timed("simulation", runs_execute.run_episodes)
    runs_execute.run_metrics = _timed("metrics", runs_execute.run_metrics)
    for name in ("trajectories", "harm_heatmap", "exit_usage", "rate_distributions"):
        setattr(figures, name, _timed("figures", getattr(figures, name)))
    document.render_for_page = _timed(
        "figures", document.render_for_page
    )  # PNG compression runs beside it, on a thread
    import asi_design.analysis.room_section as rooms
    import asi_design.runs.replays as replays

    replays.run_episodes = _timed("replay_runs", replays.run_episodes)  # the replay's runs, simulated again
    rooms.room_table = _timed("room_table", rooms.room_table)

    argv = ["evaluate", args.plan, "--out", args.keep, "--quiet", "--shooter", args.shooter]
    argv += ["--runs", str(args.runs)] if args.runs else []
    argv += ["--jobs", str(args.jobs)] if args.jobs else []
    with contextlib.redirect_stdout(io.StringIO()):
        rc = getattr(cli, "run", cli.main)(argv)  # what the installed command runs (main before it existed)
    if rc != 0:
        print(f"asi-design evaluate exited with {rc}", file=sys.stderr)
        return rc
    results = json.loads((Path(args.keep) / "results.json").read_text())
    variant = results["variants"][0]
    stages = {
        k: _TOTALS.get(k, 0.0)
        for k in (
            "plan_reading",
            "design_check",
            "shooter",
            "batch",
            "report",
            "world",
            "shooter_worker",
            "simulation",
            "metrics",
            "figures",
            "replay_runs",
            "room_table",
        )
    }
    stages["imports"] = imports
    stages["shooter"] += stages["shooter_worker"]
    heavy = sorted(
        m
        for m in (
            "torch",
            "stable_baselines3",
            "scipy",
            "matplotlib",
            "pxr",
            "ifcopenshell",
            "numba",
            "shapely",
            "dask",
            "networkx",
            "pandas",
        )
        if m in sys.modules
    )
    Path(args.child).write_text(
        json.dumps(
            {
                "t_start": t_start,
                "t_end": time.time(),
                "stages": stages,
                "runs": results["runs_per_variant"],
                "torch_loaded": "torch" in sys.modules,
                "heavy": heavy,
                "evacuation_pct": round(variant["metrics"]["evacuation_rate"]["mean"], 2),
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
