"""Regenerate the numbers of docs/reproduction.md: the exits study on the reference office.

    .venv/bin/python examples/reproduce_study.py [--shooter ppo] [--runs 100] [--out reports/office-exits]

Runs (or resumes) ``asi-design study exits layouts/office.usda --blocked 0-2`` through the same
code, then prints the Markdown tables of docs/reproduction.md with our numbers beside the
study's (Liu et al., section 4 and Table 2). Paste the output between the REPRODUCTION markers.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# The study's numbers (section 4, Figure 5 text, Table 2): harm then evacuation, M and SD in %.
PAPER_BY_COUNT = {
    "full access": {"harm": (35.600, 10.852), "evac": (50.850, 7.651)},
    "5 available exits": {"harm": (38.190, 12.501), "evac": (46.058, 6.982)},
    "4 available exits": {"harm": (42.249, 13.846), "evac": (40.793, 7.385)},
}
PAPER_ANOVA = {
    ("by_count", "harm_rate"): "F(2, 2197) = 27.796, p < 0.001, eta_p2 = 0.025, d = 0.320",
    ("by_count", "evacuation_rate"): "F(2, 2197) = 177.466, p < 0.001, eta_p2 = 0.139, d = 0.804",
    ("1", "evacuation_rate"): "F(6, 693) = 13.233, p < 0.001, eta_p2 = 0.103, d = 0.678",
    ("1", "harm_rate"): "F(6, 693) = 2.308, p = 0.033, eta_p2 = 0.020, d = 0.286",
    ("2", "evacuation_rate"): "F(14, 1485) = 31.694, p < 0.001, eta_p2 = 0.230, d = 1.093",
    ("2", "harm_rate"): "F(14, 1485) = 3.622, p < 0.001, eta_p2 = 0.033, d = 0.370",
}
# Table 2, in the paper's order: blocked pair -> (evac M, SD), (harm M, SD)
PAPER_TABLE2 = {
    ("exit-4", "exit-6"): ((44.99, 6.81), (39.77, 14.02)),
    ("exit-3", "exit-4"): ((44.65, 5.39), (40.74, 13.04)),
    ("exit-3", "exit-6"): ((44.53, 6.45), (41.72, 12.39)),
    ("exit-1", "exit-4"): ((44.41, 6.74), (39.06, 11.12)),
    ("exit-1", "exit-6"): ((43.07, 7.96), (40.90, 11.23)),
    ("exit-1", "exit-3"): ((42.65, 8.37), (39.81, 10.54)),
    ("exit-1", "exit-5"): ((41.21, 6.38), (43.87, 12.16)),
    ("exit-3", "exit-5"): ((40.84, 5.64), (41.06, 14.97)),
    ("exit-2", "exit-4"): ((40.66, 5.25), (41.71, 14.73)),
    ("exit-2", "exit-3"): ((40.22, 5.19), (44.62, 12.69)),
    ("exit-2", "exit-6"): ((40.15, 8.66), (41.08, 15.25)),
    ("exit-4", "exit-5"): ((39.32, 6.61), (40.21, 14.41)),
    ("exit-2", "exit-5"): ((37.49, 5.70), (45.71, 15.39)),
    ("exit-1", "exit-2"): ((36.05, 5.59), (46.21, 11.81)),
    ("exit-5", "exit-6"): ((31.66, 5.54), (47.26, 18.97)),
}


def _pm(s) -> str:
    return f"{s['mean']:.2f} ± {s['sd']:.2f}"


def _paper_pm(t) -> str:
    return f"{t[0]:.2f} ± {t[1]:.2f}"


def tables(study: dict, shooter: str, runs: int, preset: str = "paper") -> str:
    """The Markdown of docs/reproduction.md's results section."""
    out = [
        f"Ours: `asi-design study exits layouts/office.usda --blocked 0-2 --runs {runs} --shooter {shooter} "
        f"--preset {preset}` (seed 0).",
        "",
        "### Number of exits (Figure 5)",
        "",
        "| scenario | evacuation % ours | evacuation % study | harm % ours | harm % study |",
        "|---|---:|---:|---:|---:|",
    ]
    for g in study["by_count"]["groups"]:
        p = PAPER_BY_COUNT.get(g["label"], {})
        out.append(
            f"| {g['label']} | {_pm(g['evacuation_rate'])} | {_paper_pm(p['evac']) if p else '–'} | "
            f"{_pm(g['harm_rate'])} | {_paper_pm(p['harm']) if p else '–'} |"
        )
    out += ["", "### ANOVAs", "", "| level | metric | ours | study |", "|---|---|---|---|"]
    levels = [("by_count", "number of exits", study["by_count"]["anova"])]
    levels += [
        (k, lev["label"] + (" + full access" if lev["includes_full_access"] else ""), lev["anova"])
        for k, lev in study["by_configuration"].items()
    ]
    for key, label, anova in levels:
        for m, name in (("evacuation_rate", "evacuation"), ("harm_rate", "harm")):
            ours = anova[m]["text"] if anova else "–"
            out.append(f"| {label} | {name} | {ours} | {PAPER_ANOVA.get((key, m), '–')} |")
    lev2 = study["by_configuration"].get("2")
    if lev2:
        ours = {tuple(r["blocked"]): r for r in lev2["table"]}
        rank = {tuple(r["blocked"]): i + 1 for i, r in enumerate(lev2["table"])}
        out += [
            "",
            "### Four available exits (Table 2, the study's order)",
            "",
            "| exit configuration | evacuation % ours (rank) | evacuation % study | harm % ours | harm % study |",
            "|---|---:|---:|---:|---:|",
        ]
        for pair, (ev, hm) in PAPER_TABLE2.items():
            r = ours.get(pair)
            if r is None:
                continue
            out.append(
                f"| {r['configuration']} | {_pm(r['evacuation_rate'])} ({rank[pair]}) | {_paper_pm(ev)} | "
                f"{_pm(r['harm_rate'])} | {_paper_pm(hm)} |"
            )
    out += _post_hoc(study)
    if study["exit_importance"]:
        out += [
            "",
            "### Which exits matter (Figure 6)",
            "",
            "Evacuation drop when one exit alone is blocked (percentage points vs full access, Welch 95 % CI); "
            "the study found exits 1, 2 and 5 the most important.",
            "",
            "| exit | evacuation drop | 95 % CI | harm increase |",
            "|---|---:|---:|---:|",
        ]
        for r in study["exit_importance"]:
            d, h = r["evacuation_drop"], r["harm_increase"]
            out.append(f"| {r['exit']} | {d[0]:+.2f} | [{d[1]:+.2f}, {d[2]:+.2f}] | {h[0]:+.2f} |")
    return "\n".join(out) + "\n"


def _tukey(anova: dict, metric: str) -> dict[tuple[str, str], dict]:
    return {(t["a"], t["b"]): t for t in anova[metric].get("tukey", [])} if anova else {}


def _p(t: dict | None) -> str:
    from asi_design.analysis.stats import format_p

    return "–" if t is None else format_p(t["p_adj"]).removeprefix("p = ").removeprefix("p ")


def _post_hoc(study: dict) -> list[str]:
    """Tukey HSD rows for the study's findings: each exit alone vs full access; the worst pair."""
    out: list[str] = []
    lev1 = study["by_configuration"].get("1")
    if lev1 and lev1["includes_full_access"] and lev1["anova"]:
        ev, hm = _tukey(lev1["anova"], "evacuation_rate"), _tukey(lev1["anova"], "harm_rate")
        out += [
            "",
            "### Post hoc: each exit blocked alone vs full access (Tukey HSD)",
            "",
            "| blocked | evacuation change (points) | p adj | harm change (points) | p adj |",
            "|---|---:|---:|---:|---:|",
        ]
        for r in sorted(lev1["table"], key=lambda r: r["variant"]):
            if not r["blocked"]:
                continue
            te, th = ev.get(("full access", r["variant"])), hm.get(("full access", r["variant"]))
            if te is None or th is None:
                continue
            out.append(
                f"| {', '.join(r['blocked'])} | {te['mean_diff']:+.2f} | {_p(te)} | {th['mean_diff']:+.2f} | {_p(th)} |"
            )
    lev2 = study["by_configuration"].get("2")
    if lev2 and lev2["anova"] and lev2["table"]:
        worst = lev2["table"][-1]  # lowest mean evacuation
        lines = []
        for m, name in (("evacuation_rate", "evacuation"), ("harm_rate", "harm")):
            tk = [t for t in lev2["anova"][m].get("tukey", []) if worst["variant"] in (t["a"], t["b"])]
            if tk:
                lines.append(
                    f"{name}: {sum(t['reject'] for t in tk)} of {len(tk)} (largest p adj "
                    f"{_p(max(tk, key=lambda t: t['p_adj']))})"
                )
        if lines:
            out += [
                "",
                f"Worst pair ({worst['configuration']}) against each of the other two-exit configurations, "
                f"Tukey HSD at alpha 0.05, pairs that differ: " + "; ".join(lines) + ".",
            ]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shooter", default="ppo")
    ap.add_argument("--preset", default="paper", help="simulation rules (default: the study's, `paper`)")
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--plan", default=str(ROOT / "layouts" / "office.usda"))
    ap.add_argument("--out", default=str(ROOT / "reports" / "office-exits"))
    args = ap.parse_args(argv)
    from asi_design.cli import main as cli

    code = cli(
        [
            "study",
            "exits",
            args.plan,
            "--blocked",
            "0-2",
            "--runs",
            str(args.runs),
            "--shooter",
            args.shooter,
            "--preset",
            args.preset,
            "--out",
            args.out,
            "--quiet",
        ]
    )
    if code:
        return code
    study = json.loads((Path(args.out) / "results.json").read_text())["study"]
    print("\n<!-- REPRODUCTION:BEGIN (generated by examples/reproduce_study.py) -->")
    print(tables(study, args.shooter, args.runs, args.preset), end="")
    print("<!-- REPRODUCTION:END -->")
    return 0


if __name__ == "__main__":
    sys.exit(main())
