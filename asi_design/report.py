"""Reports: a batch's stored runs -> results.json, runs.csv, report.md, report.html and figures.

Everything here reads the :class:`~asi_design.store.RunStore`, never the simulator, so a
report of a resumed or a cluster batch is the same as of one run in a single go: same rows,
same numbers, same bytes (results.json, runs.csv and report.md hold no timestamps or timings).

Rates are reported in percent, as the reference study does (the store keeps fractions); the
ANOVA and Tukey tests run on the percentages, which changes no F or p value. A report is a
list of blocks (headings, paragraphs, tables, figures) rendered twice: Markdown with figures
as PNG files under ``figures/``, and one self-contained HTML file with the same PNGs embedded
as base64, so it can be mailed or archived without its folder.
"""

from __future__ import annotations

import base64
import html
import json
import math
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from asi_design import stats as st
from asi_design.batch import Batch, Variant, variant_seed
from asi_design.sim import EpisodeRecord

__all__ = [
    "RATES",
    "SIGHT",
    "RESULTS_FORMAT",
    "VariantRuns",
    "Doc",
    "load_runs",
    "summarise",
    "compare",
    "compared_metrics",
    "write_results",
    "evaluate_report",
    "comparison_report",
    "summary_table",
    "fmt_pm",
    "setup_paragraph",
    "text_table",
    "tukey_table",
]

RESULTS_FORMAT = 1
_GRID_MAX = 12  # variants up to which a comparison draws one trajectory panel each
#: Rate metrics reported, with their labels.
RATES = {"evacuation_rate": "evacuation rate", "harm_rate": "harm rate", "sheltered_safe_rate": "sheltered-safe rate"}
#: Sight metrics (``SimConfig.track_exposure``), with their labels; in their own units, not percent.
SIGHT = {"exposure_s": "sight exposure (occupant-s)", "exposure_per_occupant_s": "sight exposure per occupant (s)",
         "visible_area_m2": "visible area (m2)"}


@dataclass(frozen=True, kw_only=True, eq=False)
class VariantRuns:
    """One variant's stored runs: per-run metrics always, full episode records when loaded."""

    variant: Variant
    seed: int
    metrics: list[dict[str, Any]]
    records: list[EpisodeRecord] | None = None

    @property
    def name(self) -> str:
        return self.variant.name

    @property
    def n(self) -> int:
        return len(self.metrics)

    def pct(self, metric: str) -> np.ndarray:
        """A rate metric per run, in percent."""
        return np.array([m[metric] * 100.0 for m in self.metrics], float)

    def values(self, metric: str) -> np.ndarray:
        """A metric per run in its own unit (sight metrics: occupant-seconds, seconds, m2)."""
        return np.array([m[metric] for m in self.metrics], float)

    def has(self, metric: str) -> bool:
        """Whether every run carries ``metric`` (sight metrics need ``track_exposure``)."""
        return bool(self.metrics) and all(m.get(metric) is not None for m in self.metrics)

    def first_harm(self) -> np.ndarray:
        return np.array([m["time_to_first_harm"] for m in self.metrics if m.get("time_to_first_harm") is not None],
                        float)


def load_runs(batch: Batch, store, *, records: bool | Sequence[str] = True) -> list[VariantRuns]:
    """Every variant's runs from the store, in batch order (only runs below ``batch.runs``).

    Args:
        records: decode full episode records (trajectories, harm positions) for every variant,
            none, or the named ones; figures need them, tables do not.
    """
    out = []
    for v in batch.variants:
        full = records is True or (not isinstance(records, bool) and v.name in records)
        rows = [r for r in store.runs(v.name, records=full) if r["run_index"] < batch.runs]
        out.append(VariantRuns(variant=v, seed=variant_seed(batch.seed, v.name), metrics=[r["metrics"] for r in rows],
                               records=[EpisodeRecord.from_dict(r["record"]) for r in rows] if full else None))
    return out


# ---------------------------------------------------------------------- numbers
_LABELS = {**RATES, **SIGHT}


def tukey_table(doc: "Doc", pairs: Sequence[Mapping[str, Any]]) -> None:
    """Tukey HSD pairs (as :func:`compare` lists them) as one report table."""
    doc.table(["a", "b", "mean(b) − mean(a)", "95 % CI", "p adj", "differ"],
              [[t["a"], t["b"], f"{t['mean_diff']:+.2f}", f"[{t['ci95'][0]:.2f}, {t['ci95'][1]:.2f}]",
                st.format_p(t["p_adj"]).replace("p ", ""), "yes" if t["reject"] else "no"] for t in pairs])


def compared_metrics(runs: Sequence[VariantRuns]) -> tuple[str, ...]:
    """The metrics a comparison tests: evacuation and harm rates, and sight exposure when every run has it."""
    base = ("evacuation_rate", "harm_rate")
    return base + (("exposure_s",) if runs and all(vr.has("exposure_s") for vr in runs) else ())


def _summary(values) -> dict[str, Any]:
    s = st.describe(values)
    return {"n": s.n, "mean": s.mean, "sd": s.sd, "ci95": [s.ci_low, s.ci_high], "min": s.min, "max": s.max}


def summarise(vr: VariantRuns) -> dict[str, Any]:
    """Per-metric summaries, time to first harm, exit usage and end reasons of one variant."""
    ms = vr.metrics
    out: dict[str, Any] = {"runs": len(ms)}
    if not ms:
        return out
    out["metrics"] = {m: _summary(vr.pct(m)) for m in RATES}
    sight = {k: _summary(vr.values(k)) for k in SIGHT if vr.has(k)}
    if sight:
        out["sight"] = sight
    fh = vr.first_harm()
    out["time_to_first_harm"] = {"runs_with_harm": int(fh.size), **(_summary(fh) if fh.size else {})}
    names = list(ms[0].get("exits_used", {}))
    out["exits_used"] = {n: {"mean_per_run": float(np.mean([m["exits_used"].get(n, 0) for m in ms])),
                             "total": int(sum(m["exits_used"].get(n, 0) for m in ms))} for n in names}
    out["end_reasons"] = dict(sorted(Counter(m["end_reason"] for m in ms).items()))
    out["duration_s"] = _summary([m["duration"] for m in ms])
    return out


def compare(groups: Mapping[str, Sequence[float]], *, tukey: bool = True) -> dict[str, Any]:
    """One-way ANOVA (F, p, partial eta squared, f, d = 2 f) and Tukey HSD, as plain data.

    Tukey's studentized-range integrals cost about 0.1 s per pair, so a 22-group study skips them.
    """
    a = st.one_way_anova(groups)
    out: dict[str, Any] = {
        "F": a.F, "p": a.p, "df": [a.df_between, a.df_within], "eta_p2": a.eta_p2, "cohens_f": a.cohens_f,
        "d": a.d, "text": st.format_anova(a),
    }
    if tukey and all(len(v) >= 2 for v in groups.values()):
        out["tukey"] = [{"a": t.a, "b": t.b, "mean_diff": t.mean_diff, "p_adj": t.p_adj,
                         "ci95": [t.ci_low, t.ci_high], "reject": t.reject} for t in st.tukey_hsd(groups)]
    return out


def fmt_pm(s: Mapping[str, Any] | st.Summary, digits: int = 2) -> str:
    """``44.99 ± 6.81`` (mean ± SD), the study's Table 2 style."""
    mean = s["mean"] if isinstance(s, Mapping) else s.mean
    sd = s["sd"] if isinstance(s, Mapping) else s.sd
    sd_txt = "–" if sd is None or (isinstance(sd, float) and math.isnan(sd)) else f"{sd:.{digits}f}"
    return f"{mean:.{digits}f} ± {sd_txt}"


def _ci(s: Mapping[str, Any]) -> str:
    lo, hi = s["ci95"]
    if lo is None or (isinstance(lo, float) and math.isnan(lo)):
        return "–"
    return f"[{lo:.2f}, {hi:.2f}]"


def summary_table(runs: Sequence[VariantRuns], *, sort: bool = False) -> tuple[list[str], list[list[str]]]:
    """Headers and rows: variant, runs, evacuation / harm / sheltered-safe mean ± SD and 95 % CI."""
    order = list(runs)
    if sort:
        order.sort(key=lambda vr: -float(vr.pct("evacuation_rate").mean()) if vr.n else 0.0)
    headers = ["variant", "runs", "evacuation % (M ± SD)", "95 % CI", "harm % (M ± SD)", "95 % CI",
               "sheltered-safe % (M ± SD)"]
    exposure = bool(order) and all(vr.has("exposure_s") for vr in order)
    if exposure:
        headers.append("exposure, occupant-s (M ± SD)")
    rows = []
    for vr in order:
        s = summarise(vr)
        if not vr.n:
            rows.append([vr.name, "0"] + ["–"] * (len(headers) - 2))
            continue
        m = s["metrics"]
        rows.append([vr.name, str(s["runs"]), fmt_pm(m["evacuation_rate"]), _ci(m["evacuation_rate"]),
                     fmt_pm(m["harm_rate"]), _ci(m["harm_rate"]), fmt_pm(m["sheltered_safe_rate"])]
                    + ([fmt_pm(s["sight"]["exposure_s"], 1)] if exposure else []))
    return headers, rows


def text_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A plain aligned table for the terminal."""
    widths = [max(len(str(h)), *(len(str(r[i])) for r in rows)) if rows else len(str(h))
              for i, h in enumerate(headers)]
    line = lambda cells: "  ".join(str(c).ljust(w) if i == 0 else str(c).rjust(w)  # noqa: E731
                                   for i, (c, w) in enumerate(zip(cells, widths)))
    return "\n".join([line(headers), "  ".join("-" * w for w in widths), *(line(r) for r in rows)])


# ---------------------------------------------------------------------- documents
@dataclass
class Doc:
    """A report as blocks, rendered to Markdown (figures as files) and self-contained HTML."""

    title: str
    blocks: list[tuple] = field(default_factory=list)

    def h(self, text: str, level: int = 2) -> None:
        self.blocks.append(("h", level, text))

    def p(self, text: str) -> None:
        self.blocks.append(("p", text))

    def table(self, headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
        self.blocks.append(("table", list(headers), [[str(c) for c in r] for r in rows]))

    def figure(self, name: str, fig, caption: str) -> None:
        from asi_design.figures import png_bytes

        self.blocks.append(("figure", name, png_bytes(fig), caption))

    def markdown(self) -> str:
        out = [f"# {self.title}", ""]
        for b in self.blocks:
            if b[0] == "h":
                out += ["#" * b[1] + " " + b[2], ""]
            elif b[0] == "p":
                out += [b[1], ""]
            elif b[0] == "table":
                out.append("| " + " | ".join(_md(c) for c in b[1]) + " |")
                out.append("|" + "|".join("---" if i == 0 else "---:" for i in range(len(b[1]))) + "|")
                out += ["| " + " | ".join(_md(c) for c in r) + " |" for r in b[2]]
                out.append("")
            elif b[0] == "figure":
                out += [f"![{b[3]}](figures/{b[1]}.png)", "", f"*{b[3]}*", ""]
        return "\n".join(out).rstrip() + "\n"

    def html(self) -> str:
        parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(self.title)}"
                 f"</title><style>{_CSS}</style></head><body><main>", f"<h1>{html.escape(self.title)}</h1>"]
        for b in self.blocks:
            if b[0] == "h":
                parts.append(f"<h{b[1]}>{html.escape(b[2])}</h{b[1]}>")
            elif b[0] == "p":
                parts.append(f"<p>{_inline(b[1])}</p>")
            elif b[0] == "table":
                head = "".join(f"<th>{html.escape(c)}</th>" for c in b[1])
                body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in b[2])
                parts.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
            elif b[0] == "figure":
                data = base64.b64encode(b[2]).decode("ascii")
                parts.append(f"<figure><img alt='{html.escape(b[3], quote=True)}' src='data:image/png;base64,{data}'>"
                             f"<figcaption>{html.escape(b[3])}</figcaption></figure>")
        parts.append("</main></body></html>\n")
        return "\n".join(parts)

    def write(self, out_dir: Path) -> list[Path]:
        """Write report.md, report.html and figures/NAME.png; each file appears only when complete."""
        from asi_design.io import atomic_output

        out_dir = Path(out_dir)
        figdir = out_dir / "figures"
        figdir.mkdir(parents=True, exist_ok=True)
        written = []
        for b in self.blocks:
            if b[0] == "figure":
                with atomic_output(figdir / f"{b[1]}.png") as tmp:
                    tmp.write_bytes(b[2])
                written.append(figdir / f"{b[1]}.png")
        for name, text in (("report.md", self.markdown()), ("report.html", self.html())):
            with atomic_output(out_dir / name) as tmp:
                tmp.write_text(text, encoding="utf-8")
            written.append(out_dir / name)
        return written


_CSS = ("body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;color:#222;background:#fafafa;margin:0}"
        "main{max-width:1100px;margin:0 auto;padding:1.5rem 2rem;background:#fff}"
        "h1{font-size:1.6rem;margin-top:0}h2{font-size:1.25rem;border-bottom:1px solid #ddd;padding-bottom:.2rem;"
        "margin-top:2rem}table{border-collapse:collapse;margin:.8rem 0;font-size:.88rem}"
        "th,td{border:1px solid #ddd;padding:.3rem .6rem;text-align:right}th:first-child,td:first-child"
        "{text-align:left}thead{background:#f0f0f0}figure{margin:1rem 0}img{max-width:100%;height:auto}"
        "figcaption{font-size:.85rem;color:#555;font-style:italic}code{background:#f3f3f3;padding:0 .2rem}")


def _md(c: str) -> str:
    return str(c).replace("|", "\\|")


def _inline(text: str) -> str:
    """Markdown-ish inline text to HTML: ``code`` and **bold**, everything else escaped."""
    import re

    t = html.escape(text)
    t = re.sub(r"`([^`]+)`", r"<code>\1</code>", t)
    return re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", t)


# ---------------------------------------------------------------------- files
def write_results(out_dir: Path, batch: Batch, store, runs: Sequence[VariantRuns], extra: Mapping[str, Any]) -> Path:
    """results.json (seed, configuration, version, fingerprints, summaries, comparisons) and runs.csv."""
    from asi_design import __version__
    from asi_design.io import atomic_output
    from asi_design.store import canonical_json, config_hash

    info = store.batch() or {}
    data = {
        "asi_design": {"version": __version__, "results_format": RESULTS_FORMAT},
        "kind": batch.kind, "name": batch.name, "seed": batch.seed, "runs_per_variant": batch.runs,
        "rate_unit": "percent of occupants", "command": info.get("command", ""),
        "config_hash": config_hash(batch.config()), "config": batch.config(),
        "variants": [{"name": vr.name, "seed": vr.seed, "plan": {"name": vr.variant.plan.name,
                      "fingerprint": vr.variant.plan.fingerprint(), "source": vr.variant.plan.source},
                      "blocked_exits": list(vr.variant.blocked_exits), "shooter": vr.variant.shooter,
                      "preset": vr.variant.preset, **summarise(vr)} for vr in runs],
        **extra,
    }
    out = Path(out_dir) / "results.json"
    with atomic_output(out) as tmp:
        tmp.write_text(json.dumps(json.loads(canonical_json(data)), indent=2, sort_keys=True, ensure_ascii=False)
                       + "\n", encoding="utf-8")
    store.to_csv(Path(out_dir) / "runs.csv")
    return out


def setup_paragraph(batch: Batch) -> str:
    v = batch.variants[0]
    changed = ", ".join(f"{k} = {val}" for k, val in v.overrides.items())
    sim = v.sim
    return (f"{batch.runs} runs per variant, shooter `{v.shooter}`, preset `{v.preset}`"
            f"{' (' + changed + ')' if changed else ''}, seed {batch.seed}. Occupants freeze "
            f"{sim.freeze_time:g} s, then walk at {sim.occupant_speed:g} m/s (SD {sim.speed_sd:g}) to the nearest "
            f"exit, entrance or hiding place; harm within {sim.harm_radius:g} m"
            f"{' with line of sight' if sim.harm_needs_sight else ''}. Rates are percent of all occupants; "
            "± is one standard deviation over runs, CIs are t intervals of the mean.")


def evaluate_report(batch: Batch, store, out_dir: Path) -> dict[str, Any]:
    """The report of one design: summaries, trajectories, harm heat map, exit usage, distributions."""
    from asi_design import figures as fg

    (vr,) = load_runs(batch, store)
    v = vr.variant
    s = summarise(vr)
    write_results(out_dir, batch, store, [vr], {})
    doc = Doc(title=f"{v.plan.name}: active-shooter evaluation")
    doc.p(setup_paragraph(batch))
    doc.h("Outcomes")
    m = s["metrics"]
    rows = [[f"{RATES[k]} (%)", fmt_pm(m[k]), _ci(m[k]), f"{m[k]['min']:.1f}–{m[k]['max']:.1f}"] for k in RATES]
    fh = s["time_to_first_harm"]
    if fh["runs_with_harm"]:
        rows.append([f"time to first harm, s ({fh['runs_with_harm']} runs with harm)", fmt_pm(fh, 1), _ci(fh),
                     f"{fh['min']:.1f}–{fh['max']:.1f}"])
    for k, sm in s.get("sight", {}).items():
        rows.append([SIGHT[k], fmt_pm(sm), _ci(sm), f"{sm['min']:.1f}–{sm['max']:.1f}"])
    doc.table(["metric", "M ± SD", "95 % CI", "range"], rows)
    if "sight" in s:
        doc.p("Sight exposure: occupant-seconds in which unharmed occupants still in the building were in the "
              "shooter's view cone and line of sight; visible area: the mean floor area the shooter could see. "
              "Lower is safer.")
    ends = ", ".join(f"{k.replace('_', ' ')} {n}" for k, n in s["end_reasons"].items())
    doc.p(f"Episodes ended by: {ends}.")
    doc.h("Where the shooter went")
    doc.figure("trajectories", fg.trajectories(v.plan, vr.records, blocked=v.blocked_exits),
               f"Shooter trajectories over {len(vr.records)} runs (each line one run).")
    doc.h("Where people were harmed")
    doc.figure("harm_heatmap", fg.harm_heatmap(v.plan, vr.records, blocked=v.blocked_exits),
               "Harmed occupants per run per square metre.")
    doc.h("Which exits people used")
    order = [e.id for e in v.plan.exits]
    doc.figure("exit_usage", fg.exit_usage([m["exits_used"] for m in vr.metrics], exit_order=order, blocked=v.blocked_exits),
               "Evacuees per run through each exit (mean and 95 % CI).")
    doc.table(["exit", "evacuees per run", "total"],
              [[n, f"{u['mean_per_run']:.2f}", str(u["total"])] for n, u in s["exits_used"].items()])
    doc.h("Distribution over runs")
    doc.figure("distributions", fg.rate_distributions({RATES[k]: vr.pct(k) for k in RATES}),
               "Per-run rates; the line is the mean, the band its 95 % CI.")
    doc.write(out_dir)
    return s


def comparison_report(batch: Batch, store, out_dir: Path) -> dict[str, Any]:
    """The report of several variants: ANOVA and Tukey per metric, Table-2-like table, CI figures."""
    from asi_design import figures as fg

    runs = load_runs(batch, store, records=len(batch.variants) <= _GRID_MAX)
    tested = compared_metrics(runs)
    groups = {m: {vr.name: vr.pct(m) if m in RATES else vr.values(m) for vr in runs} for m in tested}
    comparison = {m: compare(g) for m, g in groups.items()}
    comparison["sensitivity_f"] = st.sensitivity_f(len(runs), sum(vr.n for vr in runs))
    write_results(out_dir, batch, store, runs, {"comparison": comparison})
    doc = Doc(title=f"{batch.name}: comparison of {len(runs)} variants")
    doc.p(setup_paragraph(batch))
    doc.h("Variants, sorted by evacuation rate")
    doc.table(*summary_table(runs, sort=True))
    doc.h("Are the differences real? One-way ANOVA")
    doc.table(["metric", "ANOVA", "significant (alpha 0.05)"],
              [[_LABELS[m], comparison[m]["text"], "yes" if comparison[m]["p"] < 0.05 else "no"] for m in tested])
    doc.p(f"With {len(runs)} variants and N = {sum(vr.n for vr in runs)} runs the ANOVA has 80 % power "
          f"to detect effects of Cohen's f = {comparison['sensitivity_f']:.3f} or larger (alpha 0.05); "
          "d = 2 f as the reference study reports it.")
    order = sorted(runs, key=lambda vr: -vr.pct("evacuation_rate").mean())
    labels = [vr.name for vr in order]
    panels = {_LABELS[m]: [st.describe(groups[m][vr.name]) for vr in order] for m in tested}
    doc.figure("means_ci", fg.means_ci(labels, panels), "Means with 95 % CI per variant.")
    for m in tested:
        tk = comparison[m].get("tukey", [])
        sig = [t for t in tk if t["reject"]]
        doc.h(f"Tukey HSD, {_LABELS[m]}", 3)
        if not tk:
            doc.p("Not computed (a variant has fewer than two runs).")
            continue
        doc.p(f"{len(sig)} of {len(tk)} pairs differ at alpha 0.05.")
        tukey_table(doc, tk)
    if len(runs) <= _GRID_MAX:
        doc.h("Shooter trajectories per variant")
        doc.figure("trajectories", fg.trajectory_grid(
            [(vr.name, vr.variant.plan, vr.variant.blocked_exits, vr.records) for vr in runs]),
            "Shooter trajectories, one panel per variant.")
    doc.write(out_dir)
    return comparison
