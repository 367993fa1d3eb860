"""A search's outputs: the report, results.json, runs.csv, the designs as plan files and one USD variant set.

The report leads with what to do: the recommended designs, each with its change, its cost, its
paired difference from the baseline with the 95 % CI and a plain verdict (safer, less safe,
equivalent within the margin, not yet distinguishable), then the Pareto front of effect against
cost, the search history and every trial.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from asi_design.analysis.document import Doc
from asi_design.analysis.summary import load_runs
from asi_design.analysis.verdicts import VerdictRules, design_verdict, verdicts
from asi_design.core.canonical import canonical_json
from asi_design.core.files import atomic_output
from asi_design.drawing.search_figures import design_figure, history_figure, pareto_figure
from asi_design.io.registry import save_plan
from asi_design.io.search_file import OBJECTIVES
from asi_design.runs.variant import Batch
from asi_design.search.run import SearchResult

__all__ = ["search_report"]

_UNITS = {"harm_rate": "points", "evacuation_rate": "points", "evacuated_90_s": "s"}
_NAMES = {"harm_rate": "harm", "evacuation_rate": "evacuation", "evacuated_90_s": "time for 90 % out"}


def _metric(res: SearchResult) -> str:
    return next(o for o in res.file.objectives if o != "cost")


def _verdicts(res: SearchResult) -> dict[str, str]:
    """Each top design's verdict against the baseline (rates only), by its design name.

    Against several shooters, one verdict per shooter (Holm over the top designs), joined as
    ``safer (greedy), equivalent (ppo)`` where they differ.
    """
    metric = _metric(res)
    if metric not in ("harm_rate", "evacuation_rate") or not res.top:
        return {}
    n = max([res.baseline_runs] + [t.runs for t in res.top])
    words: dict[str, list[tuple[str, str]]] = {t.design.name: [] for t in res.top}
    for j, base in enumerate(res.variants["baseline"]):
        tops = [res.variants[t.design.name][j] for t in res.top]
        unique = list({v.name: v for v in tops}.values())  # designs of one world share a variant
        batch = Batch(kind="search", name=res.file.name, variants=(base, *unique), runs=n, seed=res.seed)
        v = verdicts(load_runs(batch, res.store, records=False), paired=True, rules=VerdictRules(metrics=(metric,)))
        for t, var in zip(res.top, tops):
            words[t.design.name].append((design_verdict(v.of(var.name)), base.shooter))
    out = {}
    for name, said in words.items():
        kinds = {w for w, _ in said}
        out[name] = said[0][0] if len(kinds) == 1 else ", ".join(f"{w} ({s})" for w, s in said)
    return out


def search_report(res: SearchResult, out: Path) -> dict[str, Any]:
    """Write the search's report folder; returns what results.json holds."""
    out = Path(out)
    metric = _metric(res)
    unit = _UNITS[metric]
    sign = 1 if OBJECTIVES[metric] == "minimize" else -1
    words = _verdicts(res)
    folder = out / "designs"
    folder.mkdir(parents=True, exist_ok=True)
    plans: dict[str, Path] = {"baseline": save_plan(res.base, folder / "baseline.usda")}
    top_rows, recommended = [], []
    for rank, tr in enumerate(res.top, 1):
        plan = res.space.plan_of(tr.design)
        name = f"design-{rank}"
        save_plan(plan, folder / f"{name}.yaml")
        plans[name] = save_plan(plan, folder / f"{name}.usda")
        iv = tr.interval
        verdict = words.get(tr.design.name, "")
        recommended.append(
            {
                "rank": rank,
                "name": name,
                "variant": tr.design.name,
                "trial": tr.number,
                "label": tr.design.label(),
                "cost": tr.design.cost,
                "runs": tr.runs,
                "difference": iv.mean,
                "ci95": [iv.low, iv.high],
                "half_width": iv.half_width,
                "precision_met": iv.half_width <= res.precision,
                "verdict": verdict,
                "files": {"yaml": f"designs/{name}.yaml", "usd": f"designs/{name}.usda"},
            }
        )
        top_rows.append(
            [
                str(rank),
                tr.design.label(),
                f"{tr.design.cost:g}",
                f"{iv.mean:+.1f} {unit} [{iv.low:+.1f}, {iv.high:+.1f}]",
                str(tr.runs),
                verdict or "-",
            ]
        )
    from asi_design.io.usd_variants import write_design_variants  # pxr only where a USD file is written

    write_design_variants(out / "designs.usda", dict(plans.items()), default="design-1" if res.top else "baseline")
    res.store.to_csv(out / "runs.csv")

    doc = Doc(title=f"{res.file.name}: design search")
    doc.h("Recommendation")
    if res.top:
        best = recommended[0]
        doc.p(
            f"**Best design: {best['label']}** (cost {best['cost']:g}): {_NAMES[metric]} {best['difference']:+.1f} {unit} "
            f"against the baseline, 95 % CI [{best['ci95'][0]:+.1f}, {best['ci95'][1]:+.1f}] over {best['runs']} paired runs"
            + (f": **{best['verdict']}**." if best["verdict"] else ".")
        )
    else:
        doc.p("No candidate completed: every trial was invalid or stopped early (the trials table says why).")
    doc.table(["#", "design", "cost", f"{_NAMES[metric]} − baseline (95 % CI)", "runs", "verdict"], top_rows)
    doc.p(
        f"Every design met the same incidents as the baseline (run i of each is the same draw: paired runs, "
        f"seed {res.seed}); each recommended design ran on until its CI was within ±{res.precision:g} {unit} "
        f"(at most {res.file.racing.final_max_runs} runs). Plan files: designs/design-N.yaml and .usda; "
        "designs.usda holds the baseline and these designs as one variant set ('design') to switch in usdview."
    )
    for rec, tr in zip(recommended, res.top):
        doc.figure(
            rec["name"],
            design_figure(
                res.space.plan_of(tr.design),
                [(c.change, g) for c, g in res.space.geometry_of(tr.design)],
                title=f"#{rec['rank']}: {rec['label']}" + (f" ({rec['verdict']})" if rec["verdict"] else ""),
            ),
            f"Design {rec['rank']}: its changes in blue. {_NAMES[metric]} {rec['difference']:+.1f} {unit} "
            f"[{rec['ci95'][0]:+.1f}, {rec['ci95'][1]:+.1f}] against the baseline"
            + (f": {rec['verdict']}" if rec["verdict"] else "")
            + f"; cost {rec['cost']:g}.",
        )
    front_names = {t.design.name: i + 1 for i, t in enumerate(res.top)}
    points = [
        {
            "cost": t.design.cost,
            "difference": t.interval.mean,
            "low": t.interval.low,
            "high": t.interval.high,
            "state": t.state,
            "front": t.design.name in front_names and t in res.top,
            "rank": front_names.get(t.design.name, 0),
        }
        for t in res.trials
        if t.design is not None and t.interval is not None and t.design.changes
    ]
    doc.h("Effect against cost")
    doc.figure(
        "pareto",
        pareto_figure(points, unit=unit, metric=_NAMES[metric], better="lower" if sign > 0 else "higher"),
        "Every simulated design: its cost and its difference from the baseline; the recommended ones with their 95 % CI.",
    )
    doc.h("The search")
    states = [t.state for t in res.trials]
    doc.p(
        f"{len(res.trials)} trials ({states.count('COMPLETE')} completed, {states.count('PRUNED')} stopped early as worse "
        f"than the best so far, {states.count('FAIL')} not run: invalid), {res.simulated_runs} runs simulated in this "
        f"process ({res.simulation_s:.1f} s of {res.wall_s:.1f} s)"
        + (
            f"; {res.interrupted_trials} trial(s) interrupted earlier were asked again"
            if res.interrupted_trials
            else ""
        )
        + f". Optimiser: Optuna's {res.config['sampler'].upper()} sampler, seed {res.seed}; racing: "
        f"{res.file.racing.start} runs first, {res.file.racing.step} more a round up to {res.file.racing.max_runs}."
    )
    doc.figure(
        "history",
        history_figure(
            [(t.number, t.interval.mean if t.interval else None, t.state) for t in res.trials], unit=unit, sign=sign
        ),
        "Each trial's difference from the baseline, and the best so far.",
    )
    doc.table(
        ["trial", "state", "design", "cost", "runs", f"{_NAMES[metric]} − baseline", "why it stopped"],
        [
            [
                str(t.number),
                t.state.lower(),
                t.design.label() if t.design else "-",
                f"{t.design.cost:g}" if t.design else "-",
                str(t.runs),
                f"{t.interval.mean:+.1f} [{t.interval.low:+.1f}, {t.interval.high:+.1f}]" if t.interval else "-",
                t.stop or t.reason or "-",
            ]
            for t in res.trials
        ],
    )
    doc.write(out)
    result = {
        "format": 1,
        "kind": "search",
        "name": res.file.name,
        "search_file": str(res.file.path),
        "seed": res.seed,
        "objectives": list(res.file.objectives),
        "precision": res.precision,
        "config": res.config,
        "recommended": recommended,
        "trials": [t.to_dict() for t in res.trials],
        "simulated_runs": res.simulated_runs,
        "simulation_s": round(res.simulation_s, 3),
        "wall_s": round(res.wall_s, 3),
        "interrupted_trials": res.interrupted_trials,
    }
    with atomic_output(out / "results.json") as tmp:
        Path(tmp).write_text(json.dumps(json.loads(canonical_json(result)), indent=2) + "\n")
    return result
