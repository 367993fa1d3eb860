"""The vulnerability envelope in a report: each design against each shooter, side by side.

A design's numbers depend on who attacks it. With ``--shooters`` (see
:mod:`asi_design.runs.envelope`) every design ran against several shooters on the same
incidents; this module summarises, per design and shooter, the four outcome rates (how every
occupant ended), the time to first harm, and each shooter's harm as a fraction of the fully
informed ``oracle``'s (the worst case the simulator knows), with a paired 95 % CI. For the
learned shooter that fraction says how much of the worst case it finds; one minus it is what it
leaves on the table.

The ratio's CI is the delta method on paired runs (run ``i`` of each shooter is the same
incident): for ``R = mean(a) / mean(b)``, ``var(R) ~ (var(a) - 2 R cov(a, b) + R^2 var(b)) /
(n mean(b)^2)`` with a t quantile on ``n - 1`` degrees of freedom, kept at or above 0.
Everything is read from the store, so a resumed batch reports the same numbers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from asi_design.analysis._dist import t_ppf
from asi_design.analysis.document import Doc
from asi_design.analysis.summary import (
    RATES,
    VariantRuns,
    fmt_ci,
    fmt_pm,
    load_runs,
    shared_values,
    summary_from_dict,
    summary_of,
)
from asi_design.drawing import figures as fg
from asi_design.runs.envelope import is_learned, shooter_label
from asi_design.runs.variant import Batch

__all__ = ["REFERENCE", "envelope", "envelope_section", "envelope_sentences", "envelope_table", "harm_ratio"]

REFERENCE = "oracle"  #: the shooter every other one's harm is measured against
_FIGURE_MAX = 36  # (design, shooter) pairs up to which the section draws its figure


def harm_ratio(a: Sequence[float], b: Sequence[float]) -> dict[str, Any] | None:
    """``mean(a) / mean(b)`` of paired runs with its delta-method 95 % CI; ``None`` when ``b`` never harms."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = a.size
    if n == 0 or b.mean() <= 0:
        return None
    r = float(a.mean() / b.mean())
    if n < 2:
        return {"ratio": r, "ci95": [None, None], "n": int(n)}
    cov = np.cov(a, b, ddof=1)
    var = max(0.0, float(cov[0, 0] - 2 * r * cov[0, 1] + r * r * cov[1, 1])) / (n * b.mean() ** 2)
    half = t_ppf(0.975, n - 1) * math.sqrt(var)
    return {"ratio": r, "ci95": [max(0.0, r - half), r + half], "n": int(n)}


def _rate(vr: VariantRuns, key: str) -> dict[str, Any]:
    s = summary_of(vr.pct(key), "rate")
    return {"n": s.n, "mean": s.mean, "sd": s.sd, "ci95": [s.ci_low, s.ci_high]}


def envelope(batch: Batch, store) -> dict[str, Any] | None:
    """The envelope as plain data (what results.json carries under ``envelope``); ``None`` without ``--shooters``."""
    if not batch.shooters:
        return None
    runs = load_runs(batch, store, records=False)
    by_design: dict[str, dict[str, VariantRuns]] = {}
    for vr in runs:
        by_design.setdefault(vr.variant.design_name, {})[vr.variant.shooter] = vr
    shooters = list(batch.shooters)
    reference = REFERENCE if REFERENCE in shooters else None
    learned = [s for s in shooters if is_learned(s, next(iter(by_design.values()))[s].variant.shooter_id)]
    designs = []
    for design, per in by_design.items():
        main = next(vr.variant.shooter for vr in per.values() if vr.variant.design is None)
        rows = []
        for s in shooters:
            vr = per[s]
            fh = vr.first_harm()
            row = {
                "shooter": s,
                "label": shooter_label(s),
                "variant": vr.name,
                "main": s == main,
                "learned": s in learned,
                "runs": vr.n,
                **{k: _rate(vr, k) for k in RATES},
                "time_to_first_harm": {"runs_with_harm": int(fh.size), "mean": float(fh.mean()) if fh.size else None},
            }
            if reference is not None and s != reference:
                row["harm_vs_reference"] = harm_ratio(*shared_values(vr, per[reference], "harm_rate"))
            rows.append(row)
        designs.append({"design": design, "main": main, "shooters": rows})
    out: dict[str, Any] = {
        "shooters": shooters,
        "labels": [shooter_label(s) for s in shooters],
        "reference": reference,
        "learned": learned,
        "designs": designs,
        "ratio_method": "paired runs, delta-method 95 % CI",
    }
    if len(designs) > 1:  # every design weighs the same: the mean over designs of each shooter's mean
        out["overall"] = {
            s: {
                k: float(np.mean([next(r for r in d["shooters"] if r["shooter"] == s)[k]["mean"] for d in designs]))
                for k in RATES
            }
            for s in shooters
        }
        if reference is not None:
            ref = out["overall"][reference]["harm_rate"]
            for s in shooters:
                out["overall"][s]["harm_vs_reference"] = (out["overall"][s]["harm_rate"] / ref) if ref > 0 else None
    out["text"] = envelope_sentences(out)
    return out


def _ratio_text(r: Mapping[str, Any] | None) -> str:
    if r is None:
        return "–"
    lo, hi = r["ci95"]
    return f"{r['ratio']:.2f}" + ("" if lo is None else f" [{lo:.2f}, {hi:.2f}]")


def envelope_table(env: Mapping[str, Any], *, ci: bool = True) -> tuple[list[str], list[list[str]]]:
    """Headers and rows: one row per design and shooter, the four rates, time to first harm, harm / oracle's."""
    many = len(env["designs"]) > 1
    headers = (["design"] if many else []) + ["shooter"]
    for k in RATES:
        headers += [f"{RATES[k].removesuffix(' rate')} % (M ± SD)"] + (["95 % CI"] if ci else [])
    headers += ["first harm, s"]
    if env["reference"]:
        headers += [f"harm / {env['reference']}'s" + (" [95 % CI]" if ci else "")]
    rows = []
    for d in env["designs"]:
        for r in d["shooters"]:
            name = r["label"] + (" (main)" if r["main"] and many else "")
            row = ([d["design"]] if many else []) + [name]
            for k in RATES:
                row += [fmt_pm(r[k])] + ([fmt_ci(r[k])] if ci else [])
            fh = r["time_to_first_harm"]["mean"]
            row += ["–" if fh is None else f"{fh:.1f}"]
            if env["reference"]:
                q = r.get("harm_vs_reference")
                if r["shooter"] == env["reference"]:
                    row.append("1 (reference)")
                else:
                    row.append(_ratio_text(q if ci or q is None else {**q, "ci95": [None, None]}))
            rows.append(row)
    return headers, rows


_PER_DESIGN_MAX = 3  # designs up to which the envelope speaks of each one; beyond, of the range over them


def envelope_sentences(env: Mapping[str, Any]) -> list[str]:
    """What the envelope says in words: how far each shooter, the learned one above all, is from the oracle."""
    ref = env["reference"]
    label = dict(zip(env["shooters"], env["labels"]))
    if ref is None:
        return [
            f"The fully informed `{REFERENCE}` was not among the shooters, so nothing here bounds what an "
            f"attacker could do; add it to --shooters for the worst case."
        ]
    designs = env["designs"]
    out = []
    for s in [x for x in env["shooters"] if x != ref]:
        kind = "learned" if s in env["learned"] else "scripted"
        pairs = [
            (
                d,
                next(x for x in d["shooters"] if x["shooter"] == s),
                next(x for x in d["shooters"] if x["shooter"] == ref),
            )
            for d in designs
        ]
        if len(designs) > _PER_DESIGN_MAX:
            known = [(d["design"], r["harm_vs_reference"]["ratio"]) for d, r, _o in pairs if r.get("harm_vs_reference")]
            overall = env["overall"][s].get("harm_vs_reference")
            if known and overall is not None:
                lo, hi = min(known, key=lambda t: t[1]), max(known, key=lambda t: t[1])
                out.append(
                    f"Over the {len(designs)} designs the {kind} shooter `{label[s]}` harms {overall:.2f} times "
                    f"as many people as the fully informed `{ref}` (means over designs, each weighing the "
                    f"same), from {lo[1]:.2f} on {lo[0]} to {hi[1]:.2f} on {hi[0]}."
                )
            continue
        for d, r, o in pairs:
            q = r.get("harm_vs_reference")
            where = f" on {d['design']}" if len(designs) > 1 else ""
            if q is None:
                out.append(
                    f"The `{ref}` harmed nobody{where}, so the {kind} shooter `{label[s]}` has no worst case "
                    f"to be measured against."
                )
                continue
            lo, hi = q["ci95"]
            ci = "" if lo is None else f" (95 % CI {lo:.2f}–{hi:.2f})"
            sentence = (
                f"The {kind} shooter `{label[s]}` harms {q['ratio']:.2f} times as many people as the fully "
                f"informed `{ref}`{where}{ci}: {r['harm_rate']['mean']:.1f} % against "
                f"{o['harm_rate']['mean']:.1f} % of the occupants"
            )
            if kind == "learned":
                sentence += (
                    f"; it finds {100 * q['ratio']:.0f} % of the worst case and leaves "
                    f"{100 * max(0.0, 1 - q['ratio']):.0f} % of it on the table"
                )
            out.append(sentence + ".")
    return out


def envelope_section(doc: Doc, env: Mapping[str, Any] | None) -> None:
    """The report's envelope section: what it is, the side-by-side table, the sentences, a figure."""
    if env is None:
        return
    label = dict(zip(env["shooters"], env["labels"]))
    doc.h("Against which attacker: the vulnerability envelope")
    doc.p(
        "Every design ran against each of these shooters on the same incidents (run i of every shooter had the "
        "same occupants, speeds, reaction times and shooter spawn): "
        + "; ".join(_describe(s, label[s], s in env["learned"]) for s in env["shooters"])
        + ". "
        + (
            f"The other sections are for `{label[env['designs'][0]['main']]}`."
            if len(env["designs"]) == 1
            else "The other sections are for each design's main shooter, marked (main)."
        )
        + (
            f" Harm / {env['reference']}'s is the ratio of mean harm rates over the paired runs (delta-method 95 % CI)."
            if env["reference"]
            else ""
        )
    )
    doc.table(*envelope_table(env))
    for line in env["text"]:
        doc.p(line)
    pairs = [(d, r) for d in env["designs"] for r in d["shooters"]]
    if len(pairs) <= _FIGURE_MAX:
        many = len(env["designs"]) > 1
        names = [f"{d['design']} · {r['label']}" if many else r["label"] for d, r in pairs]
        panels = {RATES[k]: [summary_from_dict(r[k]) for _d, r in pairs] for k in ("harm_rate", "evacuation_rate")}
        doc.figure(
            "envelope", fg.means_ci(names, panels), "Harm and evacuation per design and shooter (means, 95 % CI)."
        )


def _describe(spec: str, label: str, learned: bool) -> str:
    if spec == REFERENCE:
        return (
            f"`{label}`, the fully informed worst case (it knows where everyone is at every moment and walks "
            "the shortest path to the nearest occupant it can still harm)"
        )
    if spec == "greedy":
        return f"`{label}`, a naive scripted shooter that chases whoever its rays see"
    if spec == "insider":
        return (
            f"`{label}`, a scripted insider who knows the plan and how many people sat in each room at the start "
            "(not where they move): it sweeps the rooms by expected victims per walking time and chases whom "
            "it sees or hears"
        )
    if spec == "random":
        return f"`{label}`, a random walk"
    if learned and label == "ppo-adapted":  # the folder --adapt writes (asi_design.policy.adapted.ADAPTED_NAME)
        return f"`{label}`, the learned shooter fine-tuned on this site before the runs (`--adapt`)"
    return f"`{label}`, " + (
        "a learned shooter (a trained model acting on its ray sensor)" if learned else "a plugin's shooter"
    )
