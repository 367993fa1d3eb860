"""Procedural office generation: 1,000 distinct valid plans (target <= 60 s on two cores).

Every plan is generated and validated (``check_plan``, reachability included). Prints JSON.

    python benchmarks/bench_generate.py [--n 1000] [--jobs -1]
"""

from __future__ import annotations

import argparse
import collections
import json
import time


def main() -> None:
    from asi_design.plan.checks import check_plan
    from asi_design.world.generate import generate_plans

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--jobs", type=int, default=-1)
    args = ap.parse_args()
    t0 = time.perf_counter()
    plans = generate_plans(args.n, seed=0, n_jobs=args.jobs)
    t_gen = time.perf_counter() - t0
    t1 = time.perf_counter()
    errors = sum(1 for p in plans for i in check_plan(p) if i.level == "error")
    t_check = time.perf_counter() - t1
    shapes = collections.Counter(p.name.rsplit("(", 1)[-1].rstrip(")") for p in plans)
    print(
        json.dumps(
            {
                "benchmark": "generate",
                "plans": len(plans),
                "distinct": len({p.fingerprint() for p in plans}),
                "invalid": errors,
                "generate_and_validate_s": round(t_gen, 2),
                "target_s": 60,
                "recheck_all_s": round(t_check, 2),
                "jobs": args.jobs,
                "shapes": dict(shapes),
                "area_m2": {"min": round(min(p.area for p in plans)), "max": round(max(p.area for p in plans))},
                "exits": dict(collections.Counter(len(p.exit_ids) for p in plans)),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
