"""How well the shipped PPO shooter attacks buildings it never saw, against greedy, the insider and the oracle.

Three sets of plans the model was never trained on: held-out generated layouts (seeds from
``HELD_OUT_SEED`` on; training used seeds below it), the reference office, and a family of plans
drawn by hand that the generator does not make (``tests/data/*.yaml``: a courtyard school, an
L-shaped clinic, an open-plan library). Every shooter runs ``--runs`` episodes on every plan with
the same seeds, so the shooters are paired run by run (common random numbers). Prints JSON
(and writes it with ``--out``): harm, evacuation and sheltered rates with 95 % CIs, per set and
per plan, PPO / greedy, PPO / insider and PPO / oracle harm ratios per set (ratio of mean harm
rates, delta-method 95 % CI over the paired runs), the insider's own over greedy's and the
oracle's, and a paired comparison of ppo vs greedy harm across held-out layouts; a table of the
same on stderr. The ``oracle`` (full information, shortest paths to the nearest occupant it can
harm) bounds what any shooter could do: PPO / oracle is how much of the worst case the learned
shooter finds. The ``insider`` (the plan and the starting rooms, a sweep of the rooms by expected
victims per second of walking, re-planned on sight and sound) is the informed attacker between
them: PPO / insider is how close the learned shooter comes to one who knows the building.

The shooters are judged in the preset's own incident (armed response at 300 s, walls are walls,
common draws), as ``asi-design evaluate`` runs it and as the shipped shooter learned it;
``--study-episode`` uses the study's training episode instead (an exterior-wall touch or 20 s
without a new target ends it, the study's occupant draws), the one models before the 40 M-step
model of docs/shooter.md learned in. (``--incident``, the default now, is still accepted.)

The targets are checked per set under ``targets`` (each with its ratio, 95 % CI and whether it is
met): issue 31's, PPO >= 1.2x greedy's harm on every set and >= 0.9x the insider's on the office
and the hand-drawn family, and the insider's harm between greedy's and the oracle's on every set
(insider / greedy >= 1, insider / oracle <= 1); and the earlier PPO >= 0.6x the oracle's. ``--adapt STEPS`` adds ``ppo-adapted``: the
model fine-tuned on each plan before its runs (as ``asi-design evaluate --adapt`` does).
``--deterministic`` plays ppo (and ppo-adapted) by its most likely action instead of a draw.

    python benchmarks/bench_policy.py [--layouts 50] [--runs 100] [--held-out-runs N] [--preset default]
                                      [--study-episode] [--shooters greedy,ppo,insider,oracle] [--model DIR]
                                      [--deterministic] [--adapt STEPS] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np


def _summary(values) -> dict:
    from asi_design.analysis.stats import describe

    s = describe(np.asarray(values, float) * 100)
    return {"mean": round(s.mean, 2), "sd": round(s.sd, 2), "ci95": [round(s.ci_low, 2), round(s.ci_high, 2)], "n": s.n}


def _run(world, shooter, runs, seed, cfg):
    from asi_design.sim import run_episodes

    return run_episodes(world, shooter, n_runs=runs, seed=seed, config=cfg)


def _rates(recs) -> dict:
    return {
        "harm_rate": _summary([r.harm_rate for r in recs]),
        "evacuation_rate": _summary([r.evacuation_rate for r in recs]),
        "sheltered_rate": _summary([r.sheltered_rate for r in recs]),
    }


_SCRIPTED = ("greedy", "insider", "oracle", "random")
_ALL_SETS = ("held_out", "office", "hand_drawn")
#: ratio key -> (bound, ">=" or "<=", the sets it applies to): issue 31's targets, and the earlier
#: PPO >= 0.6x the oracle's
TARGETS = {
    "ppo_over_greedy": (1.2, ">=", _ALL_SETS),
    "ppo_over_insider": (0.9, ">=", ("office", "hand_drawn")),
    "ppo_over_oracle": (0.6, ">=", _ALL_SETS),
    "insider_over_greedy": (1.0, ">=", _ALL_SETS),
    "insider_over_oracle": (1.0, "<=", _ALL_SETS),
}


def _learned(names) -> list[str]:
    """The learned shooters among ``names``: ``ppo`` and any other model (an adapted one, say)."""
    return [n for n in names if n not in _SCRIPTED]


def _ratios(harm: dict[str, list[float]]) -> dict:
    """Each learned shooter's harm over greedy's, the insider's and the oracle's on paired runs, and the
    insider's over greedy's and the oracle's, with delta-method CIs.

    Keys are ``<learned>_over_<other>`` (``ppo_over_greedy``, ``ppo_over_insider``, and
    ``ppo-adapted_over_oracle`` once a site-adapted model runs beside the shipped one), and
    ``insider_over_greedy``, ``insider_over_oracle``.
    """
    from asi_design.analysis.envelope import harm_ratio

    out = {}
    for name in [*_learned(harm), *(["insider"] if "insider" in harm else [])]:
        for other in ("greedy", "insider", "oracle", "ppo"):
            if other in harm and other != name:
                r = harm_ratio(np.asarray(harm[name]) * 100, np.asarray(harm[other]) * 100)
                out[f"{name}_over_{other}"] = (
                    None
                    if r is None
                    else {
                        "ratio": round(r["ratio"], 3),
                        "ci95": [None if c is None else round(c, 3) for c in r["ci95"]],
                    }
                )
    return out


def _adapted(world, cfg, args, seed: int):
    """``--adapt STEPS``: the model fine-tuned on this one plan (as ``asi-design evaluate --adapt`` does)."""
    import tempfile

    from asi_design.policy.adapt import adapt_model
    from asi_design.policy.config import AdaptConfig
    from asi_design.shooters.ppo import PPOShooter

    with tempfile.TemporaryDirectory() as tmp:
        done = adapt_model(
            args.model,
            [world],
            cfg,
            AdaptConfig(steps=args.adapt, seed=seed),
            Path(tmp) / "ppo-adapted",
            settings={"steps": args.adapt, "seed": seed},
            progress=False,
        )
        return PPOShooter(path=done.folder, deterministic=args.deterministic), done.info


def _play(plans, shooters, runs, args, episode, seed0) -> tuple[dict, list[dict]]:
    """Every shooter on every plan with the same seeds; the pooled set and each plan's own figures.

    ``shooters`` maps a name to a shooter that plays every plan; with ``--adapt`` the model
    fine-tuned on each plan joins them there as ``ppo-adapted``.
    """
    from asi_design.sim import SimConfig
    from asi_design.world.build import build_world

    pooled = {name: [] for name in shooters}
    per_plan = []
    for k, plan in enumerate(plans):
        world = build_world(plan)
        cfg = SimConfig.preset(args.preset, occupants=plan.occupant_count, **episode)
        row = {"plan": plan.name, "seed": seed0 + k, "shooters": {}}
        harm = {}
        plan_shooters = dict(shooters)
        if args.adapt:
            plan_shooters["ppo-adapted"], info = _adapted(world, cfg, args, seed0 + k)
            row["adapt"] = {k: info[k] for k in ("trained_steps", "train_wall_s", "weights_sha256")}
            pooled.setdefault("ppo-adapted", [])
        for name, sh in plan_shooters.items():
            t = time.perf_counter()
            recs = _run(world, sh, runs, seed0 + k, cfg)
            pooled[name] += recs
            harm[name] = [r.harm_rate for r in recs]
            row["shooters"][name] = {
                "harm_rate": round(100 * float(np.mean(harm[name])), 2),
                "evacuation_rate": round(100 * float(np.mean([r.evacuation_rate for r in recs])), 2),
                "seconds": round(time.perf_counter() - t, 2),
            }
        row["ratios"] = _ratios(harm)
        per_plan.append(row)
    summary = {name: _rates(recs) for name, recs in pooled.items()}
    summary["ratios"] = _ratios({name: [r.harm_rate for r in recs] for name, recs in pooled.items()})
    return summary, per_plan


def main() -> None:
    from scipy import stats as sps

    from asi_design.io.registry import load_plan
    from asi_design.policy.train import HELD_OUT_SEED
    from asi_design.shooters.ppo import PPOShooter
    from asi_design.shooters.registry import get_shooter
    from asi_design.world.generate import generate_plan

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layouts", type=int, default=50, help="held-out generated plans (default 50)")
    ap.add_argument("--runs", type=int, default=100, help="runs per plan and shooter (default 100)")
    ap.add_argument(
        "--held-out-runs",
        type=int,
        default=None,
        help="runs per held-out plan and shooter (default: --runs); the oracle's long episodes make "
        "the 50 held-out plans the slow part",
    )
    ap.add_argument("--preset", default="default")
    ap.add_argument(
        "--study-episode",
        action="store_true",
        help="the study's training episode and draws (default: the preset's own incident)",
    )
    ap.add_argument("--incident", action="store_true", help=argparse.SUPPRESS)  # the default; kept for old commands
    ap.add_argument(
        "--shooters", default="greedy,ppo,insider,oracle", help="comma-separated (default greedy,ppo,insider,oracle)"
    )
    ap.add_argument("--model", default=None, help="model file or folder for ppo (default: the shipped model)")
    ap.add_argument(
        "--deterministic",
        action="store_true",
        help="ppo takes its most likely action instead of sampling one (as it was trained and ships: "
        "sampling; docs/shooter.md measures both)",
    )
    ap.add_argument("--office", default="layouts/office.yaml")
    ap.add_argument("--hand-drawn", default="tests/data", help="folder of the hand-drawn plans (*.yaml)")
    ap.add_argument(
        "--adapt",
        type=int,
        default=None,
        metavar="STEPS",
        help="also fine-tune the model on each plan for STEPS steps (asi-design --adapt) and play it as "
        "ppo-adapted (held-out plans x STEPS: keep both small)",
    )
    ap.add_argument(
        "--sets",
        default="held_out,office,hand_drawn",
        help="which sets to play, comma-separated (default all three; --adapt on the 50 held-out plans "
        "is the slow part)",
    )
    ap.add_argument("--out", default=None, help="also write the JSON here")
    args = ap.parse_args()

    from asi_design.sim.config import STUDY_EPISODE_RULES

    episode = {"common_draws": False, **STUDY_EPISODE_RULES} if args.study_episode else {}
    names = [s.strip() for s in args.shooters.split(",") if s.strip()]
    shooters = {
        n: PPOShooter(path=args.model, deterministic=args.deterministic) if n == "ppo" else get_shooter(n)
        for n in names
    }
    held_runs = args.runs if args.held_out_runs is None else args.held_out_runs
    t0 = time.perf_counter()
    held = [generate_plan(HELD_OUT_SEED + i) for i in range(args.layouts)]
    drawn = [load_plan(p) for p in sorted(Path(args.hand_drawn).glob("*.yaml"))]
    ppo = shooters.get("ppo")
    result: dict = {
        "benchmark": "policy",
        "preset": args.preset,
        "episode": "study" if args.study_episode else "preset",
        "runs_per_plan": args.runs,
        "runs_per_held_out_plan": held_runs,
        "shooters": names + ["ppo-adapted"] * bool(args.adapt),
        "adapt_steps": args.adapt,
        "model": ppo.meta.get("command") if ppo else None,
        "model_steps": ppo.meta.get("steps") if ppo else None,
        "deterministic": bool(args.deterministic),
        "held_out_seeds": [HELD_OUT_SEED, HELD_OUT_SEED + args.layouts - 1],
        "hand_drawn": [p.name for p in drawn],
        "sets": {},
        "plans": {},
    }
    wanted = {s.strip() for s in args.sets.split(",") if s.strip()}
    unknown = wanted - {"held_out", "office", "hand_drawn"}
    if unknown:
        ap.error(f"unknown set(s) {', '.join(sorted(unknown))} (known: held_out, office, hand_drawn)")
    result["sets_played"] = [k for k in ("held_out", "office", "hand_drawn") if k in wanted]
    if "held_out" in wanted:
        result["sets"]["held_out"], result["plans"]["held_out"] = _play(
            held, shooters, held_runs, args, episode, 10_000
        )
    if "office" in wanted:
        result["sets"]["office"], result["plans"]["office"] = _play(
            [load_plan(args.office)], shooters, args.runs, args, episode, 20_000
        )
    if "hand_drawn" in wanted:
        result["sets"]["hand_drawn"], result["plans"]["hand_drawn"] = _play(
            drawn, shooters, args.runs, args, episode, 30_000
        )
    if "ppo" in shooters and "greedy" in shooters and args.layouts > 1 and "held_out" in wanted:
        a = [p["shooters"]["ppo"]["harm_rate"] for p in result["plans"]["held_out"]]
        b = [p["shooters"]["greedy"]["harm_rate"] for p in result["plans"]["held_out"]]
        diff = np.asarray(a) - np.asarray(b)
        result["held_out_ppo_minus_greedy_harm_pp"] = {
            "mean": round(float(diff.mean()), 2),
            "layouts_ppo_ahead": int((diff > 0).sum()),
            "layouts": len(diff),
            "paired_t_p": float(sps.ttest_rel(a, b).pvalue),
        }
    result["targets"] = {key: _targets(key, s["ratios"]) for key, s in result["sets"].items()}
    result["wall_s"] = round(time.perf_counter() - t0, 1)
    text = json.dumps(result, indent=2)
    print(text)
    _table(result)
    if args.out:
        Path(args.out).write_text(text + "\n")


def _targets(set_name: str, ratios: dict) -> dict:
    """The targets that apply to ``set_name`` and whose ratio was measured: bound, ratio, its CI, met."""
    out = {}
    for k, (goal, op, sets) in TARGETS.items():
        r = ratios.get(k)
        if set_name in sets and r:
            met = r["ratio"] >= goal if op == ">=" else r["ratio"] <= goal
            out[k] = {"target": f"{op} {goal}", "ratio": r["ratio"], "ci95": r["ci95"], "met": bool(met)}
    return out


def _table(result: dict) -> None:
    """Harm per set and shooter (mean [95 % CI], %), and the ratios, on stderr."""
    names = [n for n in result["shooters"] if any(n in s for s in result["sets"].values())]
    keys = [f"{n}_over_{o}" for n in _learned(names) for o in ("greedy", "insider", "oracle") if o in names]
    if "insider" in names:
        keys += [f"insider_over_{o}" for o in ("greedy", "oracle") if o in names]
    lines = [
        f"{'set':<12}"
        + "".join(f"{n + ' harm %':>22}" for n in names)
        + "".join(f"{k.replace('_over_', '/'):>22}" for k in keys)
    ]
    for key, s in result["sets"].items():
        cells = "".join(_harm_cell(s[n]["harm_rate"]) for n in names)
        rat = "".join(
            f"{'–':>22}"
            if s["ratios"].get(k) is None
            else f"{s['ratios'][k]['ratio']:>8.2f} [{s['ratios'][k]['ci95'][0]:.2f}, {s['ratios'][k]['ci95'][1]:.2f}]".rjust(
                22
            )
            for k in keys
        )
        lines.append(f"{key:<12}" + cells + rat)
    for p in result["plans"].get("hand_drawn", []):
        lines.append(f"  {p['plan'][:10]:<10}" + "".join(f"{p['shooters'][n]['harm_rate']:>22.2f}" for n in names))
    print("\n".join(lines), file=sys.stderr)


def _harm_cell(h: dict) -> str:
    return f"{h['mean']:.2f} [{h['ci95'][0]:.1f}, {h['ci95'][1]:.1f}]".rjust(22)


if __name__ == "__main__":
    main()
