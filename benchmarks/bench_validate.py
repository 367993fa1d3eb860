"""``asi-design validate`` against the number of walls: the reference office plus N short walls.

    .venv/bin/python benchmarks/bench_validate.py [--quick] [--repeats 3] [--counts 0,2000,...]

Prints one JSON object. Each plan is ``layouts/office.yaml`` with N extra interior walls 0.3 m
long laid on the centre lines of its own walls (what a CAD export that breaks every wall into
short strokes gives): the plan, its raster and its findings stay those of the office, so what
grows is only the cost of the walls themselves. Each plan is written to YAML once and validated
in a fresh process (``python -m asi_design validate``: reading, the plan checks, the design
check and its raster, as a user pays them), ``--repeats`` times; the median is reported.
Target (issue 32): validate on the office with 20,000 extra walls at most 5x the office's.

Extra walls laid over the office's own are the case the wall union can shed (a wall lying wholly
on a larger one adds nothing to it), so the office is also validated with its walls themselves
broken into about 20,000 consecutive strokes (``--strokes N``, 0 to skip): no wall covers another
there, and GEOS must node every one into the union.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from asi_design.io.registry import load_plan, save_plan
from asi_design.plan.floorplan import FloorPlan, Wall

OFFICE = ROOT / "layouts" / "office.yaml"
PIECE_M = 0.3
COUNTS = (0, 2_000, 5_000, 10_000, 20_000)


def office_with_walls(n: int, *, seed: int = 0, office: FloorPlan | None = None) -> FloorPlan:
    """The office with ``n`` extra walls ``PIECE_M`` long on its walls' centre lines.

    Each piece lies on a segment of an existing centre-line wall, chosen in proportion to its
    length, so it adds no solid the office lacks (doors still cut through them): the plan means
    the same and only its wall count grows.
    """
    plan = office if office is not None else load_plan(OFFICE)
    segments = [
        (np.asarray(a, float), np.asarray(b, float))
        for w in plan.walls
        if w.path is not None
        for a, b in zip(w.path[:-1], w.path[1:])
        if np.hypot(b[0] - a[0], b[1] - a[1]) > PIECE_M
    ]
    lengths = np.array([np.linalg.norm(b - a) for a, b in segments])
    rng = np.random.default_rng(seed)
    picks = rng.choice(len(segments), size=n, p=lengths / lengths.sum())
    starts = rng.random(n)
    extra = []
    for k, s in zip(picks, starts):
        a, b = segments[k]
        u = (b - a) / lengths[k]
        p0 = a + u * s * (lengths[k] - PIECE_M)
        p1 = p0 + u * PIECE_M
        extra.append(Wall(path=(tuple(np.round(p0, 3)), tuple(np.round(p1, 3)))))
    return plan.replace(walls=plan.walls + tuple(extra), name=f"{plan.name} + {n} walls")


def office_in_strokes(n: int, *, office: FloorPlan | None = None) -> FloorPlan:
    """The office with each of its centre-line walls broken into consecutive strokes, about ``n`` in all.

    Each segment gets strokes in proportion to its length (at least one); neighbours share their
    end points, so the walls and what they enclose are the office's.
    """
    plan = office if office is not None else load_plan(OFFICE)
    pieces = [
        (np.asarray(a, float), np.asarray(b, float), w.thickness)
        for w in plan.walls
        if w.path is not None
        for a, b in zip(w.path[:-1], w.path[1:])
    ]
    lengths = np.array([np.linalg.norm(b - a) for a, b, _ in pieces])
    counts = np.maximum(1, np.round(lengths / lengths.sum() * n).astype(int))
    walls = [w for w in plan.walls if w.path is None]
    for (a, b, thickness), k in zip(pieces, counts):
        ends = [a + (b - a) * t for t in np.linspace(0.0, 1.0, k + 1)]
        walls += [
            Wall(path=(tuple(np.round(p0, 4)), tuple(np.round(p1, 4))), thickness=thickness)
            for p0, p1 in zip(ends[:-1], ends[1:])
        ]
    return plan.replace(walls=tuple(walls), name=f"{plan.name} in {len(walls)} strokes")


def _validate_once(path: Path) -> tuple[float, int]:
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "asi_design", "validate", "--quiet", str(path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    return time.perf_counter() - t0, proc.returncode


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--counts", default=",".join(str(c) for c in COUNTS))
    ap.add_argument("--quick", action="store_true", help="counts 0 and 2,000, one repeat")
    ap.add_argument("--strokes", type=int, default=20_000, help="also the office in about N strokes (0: skip)")
    args = ap.parse_args(argv)
    counts = [0, 2_000] if args.quick else [int(c) for c in args.counts.split(",")]
    repeats = 1 if args.quick else args.repeats
    office = load_plan(OFFICE)
    load = [os.getloadavg()[0]]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in counts:
            path = Path(tmp) / f"office_{n}.yaml"
            save_plan(office_with_walls(n, office=office), path)
            times, codes = zip(*(_validate_once(path) for _ in range(repeats)))
            rows.append(
                {
                    "extra_walls": n,
                    "median_s": round(statistics.median(times), 3),
                    "times_s": [round(t, 3) for t in times],
                    "exit_status": sorted(set(codes)),
                }
            )
            load.append(os.getloadavg()[0])
        strokes = None
        if args.strokes and not args.quick:
            path = Path(tmp) / "office_strokes.yaml"
            plan = office_in_strokes(args.strokes, office=office)
            save_plan(plan, path)
            times, codes = zip(*(_validate_once(path) for _ in range(repeats)))
            strokes = {
                "walls": len(plan.walls),
                "median_s": round(statistics.median(times), 3),
                "times_s": [round(t, 3) for t in times],
                "exit_status": sorted(set(codes)),
            }
            load.append(os.getloadavg()[0])
    base = next((r["median_s"] for r in rows if r["extra_walls"] == 0), None)
    top = max(rows, key=lambda r: r["extra_walls"])
    out = {
        "benchmark": "validate",
        "python": platform.python_version(),
        "repeats": repeats,
        "rows": rows,
        "ratio_at_max": round(top["median_s"] / base, 2) if base else None,
        "max_extra_walls": top["extra_walls"],
        "target_ratio_at_20000": 5.0,
        "strokes": strokes,
        "strokes_ratio": round(strokes["median_s"] / base, 2) if strokes and base else None,
        "load_average_1min": [round(x, 2) for x in load],
    }
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
