"""The design search on the planted problem: does it find the planted place, better than random search,
and what does racing save?

    .venv/bin/python benchmarks/bench_search.py [--seeds 5] [--trials 30] [--incident 300]

The planted problem (``tests/search/planted.py``): a corridor plan where a wing wall at one of six
places (``by-the-entrance``) cuts the shooter's sight line down the corridor the crowd walks out
of, and the other five stand in the far corners of side rooms, where a stub changes nothing.
For each seed:

- **TPE** (``asi-design search``'s optimiser, racing on): 30 trials; found = its recommended
  design stands at the planted place; its best design's paired difference from the baseline;
  the runs it stored.
- **random** (Optuna's random sampler, the same racing) given the same run budget: as many
  trials as fit in the runs TPE used.

For the first seed also: the runs of running every trial TPE asked to full precision (each design
until its paired CI is within the precision), whether that finds the same best, and the split of
the search's wall time into the simulation (the batch runner: worlds, kernel, shooter, per-run
metrics, the run store; and ``run_episodes`` alone) and the rest (Optuna, the race's statistics,
the design checks, the report).

``--incident``: the incident's length in seconds. The tests cut it at 60 s (every harm of these
runs happens before: the same numbers); the benchmark runs the product's default, 300 s.
Prints one JSON object.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from asi_design.search import search
from asi_design.search.run import full_precision
from tests.search.planted import PLANTED, write_planted

SIM = {"density_speed": False, "door_flow": None, "awareness": False, "run_hide": False, "lock_shuts_out": False}


def _found(res) -> bool:
    return bool(res.top) and res.top[0].design.changes[0].values.get("place") == PLANTED


def _best(res) -> float | None:
    return round(res.top[0].interval.mean, 2) if res.top else None


BUDGETS = (200, 300, 400, 600, 800)
NEAR = -7.0  # a design within about 2 points of the best the planted place allows (-8.8..-9.2)


def _curve(res) -> dict[str, dict[str, object]]:
    """At each run budget: the best design so far (completed trials, their race's estimate) and
    whether it is the planted place at an effective length (NEAR points or better)."""
    out = {}
    for b in BUDGETS:
        done = [
            t
            for t in res.trials
            if t.state == "COMPLETE" and t.interval is not None and t.stored_after <= b and t.design.changes
        ]
        best = min(done, key=lambda t: t.interval.mean, default=None)
        near = best is not None and best.design.changes[0].values.get("place") == PLANTED and best.interval.mean <= NEAR
        out[str(b)] = {"best": None if best is None else round(best.interval.mean, 2), "planted_and_near": near}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--trials", type=int, default=30)
    ap.add_argument("--incident", type=float, default=300.0)
    args = ap.parse_args(argv)
    load_before = os.getloadavg()
    rows, first = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.seeds):
            d = Path(tmp) / f"tpe-{seed}"
            path = write_planted(d, trials_seed=seed, sim={**SIM, "time_cap": args.incident})
            timers = _timers() if seed == 0 else None
            t = time.perf_counter()
            res = search(path, trials=args.trials, out=d / "out", shooter="greedy")
            wall = time.perf_counter() - t
            stored = res.store.count()
            row = {
                "seed": seed,
                "tpe": {
                    "found": _found(res),
                    "best": _best(res),
                    "runs": stored,
                    "trials": len(res.trials),
                    "wall_s": round(wall, 1),
                    "by_budget": _curve(res),
                },
            }
            if seed == 0:
                _stop(timers)
                split = dict(timers[1])
                ref = full_precision(res)
                ours = res.variants[res.top[0].design.name][0].name
                first = {
                    "racing_runs": stored,
                    "full_precision_runs": ref.runs,
                    "fewer_runs_pct": round(100 * (1 - stored / ref.runs), 1),
                    "same_best": ref.best == ours,
                    "best_racing": res.top[0].design.label(),
                    "best_full_precision_difference": round(ref.best_interval.mean, 2),
                    "racing_best_at_full_precision": round(ref.intervals[ours].mean, 2),
                    "wall_s": round(wall, 2),
                    "batch_runner_s": round(split.get("run_batch", 0.0), 2),
                    "worlds_outside_the_batch_s": round(split.get("worlds", 0.0), 2),
                    "run_episodes_s": round(split.get("run_episodes", 0.0), 2),
                    "report_s": round(split.get("search_report", 0.0), 2),
                }
                sim = first["batch_runner_s"] + first["worlds_outside_the_batch_s"]
                first["not_simulation_pct"] = round(100 * (wall - sim) / wall, 1)
                first["not_run_episodes_pct"] = round(100 * (wall - first["run_episodes_s"]) / wall, 1)
            res.store.close()
            r = Path(tmp) / f"random-{seed}"
            rpath = write_planted(r, trials_seed=seed, sim={**SIM, "time_cap": args.incident})
            rres = search(
                rpath, trials=10 * args.trials, out=r / "out", shooter="greedy", random=True, run_budget=stored
            )
            row["random"] = {
                "found": _found(rres),
                "best": _best(rres),
                "runs": rres.store.count(),
                "trials": len(rres.trials),
                "by_budget": _curve(rres),
            }
            rres.store.close()
            rows.append(row)
            print(json.dumps(row), file=sys.stderr)
    tpe_found = sum(r["tpe"]["found"] for r in rows)
    rnd_found = sum(r["random"]["found"] for r in rows)
    print(
        json.dumps(
            {
                "benchmark": "asi-design search, planted problem",
                "trials": args.trials,
                "incident_s": args.incident,
                "seeds": rows,
                "tpe_found": f"{tpe_found} of {len(rows)}",
                "random_found_at_equal_runs": f"{rnd_found} of {len(rows)}",
                "near_best_by_budget": {
                    str(b): {
                        "tpe": sum(r["tpe"]["by_budget"][str(b)]["planted_and_near"] for r in rows),
                        "random": sum(r["random"]["by_budget"][str(b)]["planted_and_near"] for r in rows),
                    }
                    for b in BUDGETS
                },
                "tpe_better_or_equal_best": sum(
                    1
                    for r in rows
                    if r["tpe"]["best"] is not None
                    and (r["random"]["best"] is None or r["tpe"]["best"] <= r["random"]["best"])
                ),
                "first_seed": first,
                "load_average_before": [round(x, 2) for x in load_before],
                "load_average_after": [round(x, 2) for x in os.getloadavg()],
            },
            indent=2,
        )
    )
    return 0


def _timers():
    """Wrap the batch runner, ``run_episodes``, the candidates' world builds and the report with timers."""
    import asi_design.runs.execute as ex
    import asi_design.search.report as rep
    import asi_design.search.run as run

    totals: dict[str, float] = {}
    saved = []

    def wrap(mod, name, key):
        f = getattr(mod, name)
        saved.append((mod, name, f))

        @functools.wraps(f)
        def w(*a, **k):
            t = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                totals[key] = totals.get(key, 0.0) + time.perf_counter() - t

        setattr(mod, name, w)

    wrap(run, "run_batch", "run_batch")
    wrap(ex, "run_episodes", "run_episodes")
    wrap(run, "build_world", "worlds")  # the candidates' worlds, built before their runs (then cached)
    wrap(rep, "search_report", "search_report")  # search() imports it at call time: the wrapper
    return saved, totals


def _stop(timers) -> None:
    for mod, name, f in timers[0]:
        setattr(mod, name, f)


if __name__ == "__main__":
    sys.exit(main())
