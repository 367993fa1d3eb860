"""Does the attacker a design is judged against change the ranking of designs? (issue 31, item 3)

The exits study ranks a plan's exit configurations (0, 1 or 2 exits blocked, never the main
entrance) by harm. This plays the study against several shooters on the same incidents
(``asi-design study exits PLAN --paired --shooters ...``, common random numbers) at two seeds,
on the reference office and on one held-out generated plan, and prints JSON:

- **repeat**: per shooter, the Spearman correlation of the configurations' harm rates between
  the two seeds: how well that shooter's own ranking repeats at this run count. A cross-shooter
  correlation means little unless both shooters' own rankings repeat.
- **between**: per pair of shooters, the Spearman correlation of the configurations' harm rates
  (each the mean over both seeds' runs), with the configurations that change places most
  (rank by one shooter against rank by the other).
- **harm**: every configuration's harm rate per shooter (%, both seeds pooled).

    python benchmarks/bench_ranking.py [--runs 200] [--seeds 0,1] [--shooters greedy,ppo,insider,oracle]
                                       [--held-out-seed 1000011] [--cache DIR] [--out FILE]

``--cache DIR`` keeps each study's folder, so a rerun with the same settings resumes its runs
instead of simulating them again (the store refuses a folder of other settings). ``--reuse
FILE`` takes the shooters that an earlier run of the same runs, seeds and plans measured and
this one does not (its ``harm`` and ``repeat``) from that run's JSON: a new PPO model is then
measured alone, and compared with the scripted shooters on the same incidents, run by run
(their harm as that JSON rounds it, to 0.01 points).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

OFFICE = ROOT / "layouts" / "office.usda"
HELD_OUT = 1_000_011  # a held-out generated plan with four exits beside its main entrance: 11 configurations


def _study(plan: Path, seed: int, runs: int, shooters: list[str], folder: Path) -> dict[str, dict[str, float]]:
    """Harm rate (%) per shooter per configuration of one paired exits study."""
    cmd = [
        sys.executable,
        "-m",
        "asi_design",
        "study",
        "exits",
        str(plan),
        "--paired",
        "--runs",
        str(runs),
        "--seed",
        str(seed),
        "--shooter",
        shooters[0],
        "--shooters",
        ",".join(shooters),
        "--out",
        str(folder),
        "--quiet",
    ]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip()[-2000:]}")
    results = json.loads((folder / "results.json").read_text())
    out: dict[str, dict[str, float]] = {s: {} for s in shooters}
    for design in results["envelope"]["designs"]:
        for row in design["shooters"]:
            out[row["label"]][design["design"]] = row["harm_rate"]["mean"]
    return out


def _spearman(a: dict[str, float], b: dict[str, float]) -> float:
    from scipy.stats import spearmanr

    keys = sorted(a)
    return float(spearmanr([a[k] for k in keys], [b[k] for k in keys]).statistic)


def _moves(a: dict[str, float], b: dict[str, float], n: int = 4) -> list[dict]:
    """The configurations whose rank (1 = most harm) differs most between two shooters."""
    from scipy.stats import rankdata

    keys = sorted(a)
    ra = dict(zip(keys, rankdata([-a[k] for k in keys])))
    rb = dict(zip(keys, rankdata([-b[k] for k in keys])))
    worst = sorted(keys, key=lambda k: -abs(ra[k] - rb[k]))[:n]
    return [{"configuration": k, "ranks": [float(ra[k]), float(rb[k])]} for k in worst if ra[k] != rb[k]]


def _held_out_plan(seed: int, folder: Path) -> Path:
    from asi_design.io.registry import save_plan
    from asi_design.world.generate import generate_plan

    path = folder / f"held_out_{seed}.yaml"
    save_plan(generate_plan(seed), path)
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200, help="runs per configuration, shooter and seed")
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--shooters", default="greedy,ppo,insider,oracle")
    ap.add_argument("--held-out-seed", type=int, default=HELD_OUT)
    ap.add_argument("--plans", default="office,held_out", help="office, held_out or both")
    ap.add_argument("--cache", type=Path, default=None, help="keep the studies' folders here (resumable)")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument(
        "--reuse", type=Path, default=None, help="an earlier run's JSON: the shooters it has and this run lacks"
    )
    args = ap.parse_args(argv)
    shooters = [s.strip() for s in args.shooters.split(",") if s.strip()]
    seeds = [int(s) for s in args.seeds.split(",")]
    if len(seeds) != 2:
        ap.error("--seeds takes two seeds: the repeat correlation compares them")
    earlier = json.loads(args.reuse.read_text()) if args.reuse else None
    if earlier is not None:
        mine = {"runs_per_configuration": args.runs, "seeds": seeds, "held_out_seed": args.held_out_seed}
        theirs = {k: earlier.get(k) for k in mine}
        if theirs != mine:
            ap.error(f"--reuse {args.reuse}: measured with {theirs}, this run is {mine}")
    every = [*shooters, *(s for s in (earlier or {}).get("shooters", []) if s not in shooters)]
    tmp = tempfile.TemporaryDirectory()
    cache = args.cache or Path(tmp.name)
    cache.mkdir(parents=True, exist_ok=True)
    plans = {"office": OFFICE, "held_out": _held_out_plan(args.held_out_seed, cache)}
    result: dict = {
        "benchmark": "ranking",
        "runs_per_configuration": args.runs,
        "seeds": seeds,
        "shooters": every,
        "reused": {"from": str(args.reuse), "shooters": every[len(shooters) :]} if earlier is not None else None,
        "held_out_seed": args.held_out_seed,
        "load_average_1min": [round(os.getloadavg()[0], 2)],
        "plans": {},
    }
    t0 = time.perf_counter()
    for key in [p.strip() for p in args.plans.split(",") if p.strip()]:
        per_seed = [
            _study(plans[key], s, args.runs, shooters, cache / f"{key}-seed{s}-runs{args.runs}-{'-'.join(shooters)}")
            for s in seeds
        ]
        pooled = {sh: {c: (per_seed[0][sh][c] + per_seed[1][sh][c]) / 2 for c in per_seed[0][sh]} for sh in shooters}
        repeat = {sh: round(_spearman(per_seed[0][sh], per_seed[1][sh]), 3) for sh in shooters}
        for sh in every[len(shooters) :]:  # from --reuse: the same incidents, measured before
            pooled[sh] = earlier["plans"][key]["harm"][sh]
            repeat[sh] = earlier["plans"][key]["repeat"][sh]
            if set(pooled[sh]) != set(pooled[shooters[0]]):
                ap.error(f"--reuse {args.reuse}: {key} has other configurations for {sh}")
        result["plans"][key] = {
            "plan": str(plans[key].relative_to(ROOT)) if plans[key].is_relative_to(ROOT) else plans[key].name,
            "configurations": len(pooled[shooters[0]]),
            "repeat": {sh: repeat[sh] for sh in every},
            "between": {
                f"{a}~{b}": {
                    "spearman": round(_spearman(pooled[a], pooled[b]), 3),
                    "moves": _moves(pooled[a], pooled[b]),
                }
                for a, b in itertools.combinations(every, 2)
            },
            "harm": {sh: {c: round(v, 2) for c, v in sorted(pooled[sh].items())} for sh in every},
            "mean_harm": {sh: round(float(np.mean(list(pooled[sh].values()))), 2) for sh in every},
        }
        result["load_average_1min"].append(round(os.getloadavg()[0], 2))
        print(f"{key}: done after {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    result["seconds"] = round(time.perf_counter() - t0, 1)
    text = json.dumps(result, indent=1)
    if args.out:
        args.out.write_text(text + "\n")
    print(text)
    tmp.cleanup()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
