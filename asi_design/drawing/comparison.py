"""Figures that show where designs differ: per-variant harm maps, their difference, exits, hiding places.

A comparison report answers "which design, and why": these figures put the variants side by
side on one scale. :func:`harm_maps` draws each variant's harm density with one colour scale,
:func:`harm_difference_maps` each variant's density minus the baseline's (red: more harm there
than in the baseline, blue: less), :func:`exit_usage_by_variant` and
:func:`hiding_outcomes_by_variant` group bars per exit and per hiding place, and
:func:`paired_differences` is a forest plot of every variant's difference from the baseline
with its 95 % CI. Like :mod:`asi_design.drawing.figures` they take numbers already computed
(means, intervals, harm positions) and return an Agg :class:`~matplotlib.figure.Figure`.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from asi_design.drawing.changes import draw_changes, plan_changes
from asi_design.drawing.figures import _RC, COLORS, DPI, PAGE_IN, Interval, draw_harm_density, rate_colour
from asi_design.drawing.palette import COLOURS as PALETTE
from asi_design.drawing.palette import VARIANT_COLOURS
from asi_design.drawing.plan_view import OVERLAY_ZORDER, draw_plan, figure_size
from asi_design.elements.apply import apply_elements
from asi_design.plan.floorplan import FloorPlan
from asi_design.sim.records import EpisodeRecord

__all__ = [
    "Panel",
    "exit_usage_by_variant",
    "harm_density",
    "harm_difference_maps",
    "harm_maps",
    "hiding_outcomes_by_variant",
    "paired_differences",
]

#: One variant to draw: ``(label, plan, blocked exits, records)``.
Panel = tuple[str, FloorPlan, Sequence[str], Sequence[EpisodeRecord]]

_STYLE = {**_RC, "font.size": 8.5}  # the report figures' style, a little smaller for small multiples
_PALETTE = VARIANT_COLOURS


def _canvas(w: float, h: float) -> Figure:
    fig = Figure(figsize=(w, h), dpi=DPI)  # the drawing's resolution: labels measured once
    FigureCanvasAgg(fig)
    return fig


def _bounds(plans: Sequence[FloorPlan]) -> tuple[float, float, float, float]:
    b = np.array([p.outline.bounds for p in plans], float)
    return float(b[:, 0].min()), float(b[:, 1].min()), float(b[:, 2].max()), float(b[:, 3].max())


def harm_density(
    records: Sequence[EpisodeRecord], bounds: tuple[float, float, float, float], bin_m: float
) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """Harmed people per run per m² on ``bin_m`` cells over ``bounds``: ``(density[row, col], extent)``."""
    x0, y0, x1, y1 = bounds
    nx, ny = max(1, math.ceil((x1 - x0) / bin_m)), max(1, math.ceil((y1 - y0) / bin_m))
    pts = np.array([p for r in records for p in r.harm_positions], float).reshape(-1, 2)
    counts, _, _ = np.histogram2d(
        pts[:, 0], pts[:, 1], bins=(nx, ny), range=((x0, x0 + nx * bin_m), (y0, y0 + ny * bin_m))
    )
    dens = counts.T / max(len(records), 1) / (bin_m * bin_m)
    return dens, (x0, x0 + nx * bin_m, y0, y0 + ny * bin_m)


def _grid(n: int, plan: FloorPlan, columns: int, panel_w: float = 4.0) -> tuple[Figure, int, int]:
    cols = max(1, min(columns, n))
    rows = math.ceil(n / cols)
    w, h = figure_size(plan)
    aspect = (h - 0.95) / (w - 3.3)
    panel_w = min(panel_w, (PAGE_IN - 1.25) / cols)  # the panels and the colour bar within the page
    return _canvas(panel_w * cols + 1.25, (panel_w * aspect + 0.5) * rows), rows, cols


def _mark_blocked(ax, plan: FloorPlan, blocked: Sequence[str]) -> None:
    for e in plan.exits:
        if e.id in blocked:
            ax.plot(
                [e.at[0]],
                [e.at[1]],
                marker="X",
                markersize=9,
                color=PALETTE["blocked_exit"],
                markeredgecolor="white",
                markeredgewidth=0.8,
                zorder=7,
                linestyle="none",
            )


def _wrap(title: str, ax, size: float = 8.5) -> str:
    """``title`` broken into lines no wider than its panel (about half an em a character)."""
    width_pt = ax.get_position().width * ax.figure.get_size_inches()[0] * 72
    return "\n".join(textwrap.wrap(title, max(12, int(width_pt / (0.55 * size))))) or title


def _colour_bar(fig: Figure, im, label: str) -> None:
    """Panels to the left, one shared colour bar on the right, its ticks and label inside the canvas."""
    W, H = fig.get_size_inches()
    right = 1 - 1.2 / W  # 1.2 in for the bar (0.12), its tick labels and its label
    lines = max((ax.get_title(loc="left").count("\n") + 1 for ax in fig.axes), default=1)
    head = 0.1 + 0.17 * lines  # inches above each panel for its (wrapped) title
    rows = len({round(ax.get_position().y0, 3) for ax in fig.axes}) or 1
    panel_h = (H - 0.05 - head * rows) / rows
    fig.subplots_adjust(
        left=0.01, right=right, top=1 - head / H, bottom=0.05 / H, wspace=0.05, hspace=head / max(panel_h, 0.1)
    )
    cb = fig.colorbar(im, cax=fig.add_axes((right + 0.15 / W, 0.2, 0.12 / W, 0.6)))
    cb.set_label(label, fontsize=8)
    cb.ax.tick_params(labelsize=7.5)


def harm_maps(panels: Sequence[Panel], *, bin_m: float = 1.5, columns: int = 3) -> Figure:
    """Each variant's harm density (harmed per run per m²) on its plan, one colour scale for all."""
    plans = [apply_elements(p[1]) for p in panels]
    bounds = _bounds(plans)
    dens = [harm_density(p[3], bounds, bin_m) for p in panels]
    vmax = max([float(d.max()) for d, _ in dens] + [1e-9])
    with rc_context(_STYLE):
        fig, rows, cols = _grid(len(panels), plans[0], columns)
        im = None
        base_blocked = panels[0][2] if panels else ()
        for k, ((label, _plan, blocked, recs), plan, (d, ext)) in enumerate(zip(panels, plans, dens)):
            ax = fig.add_subplot(rows, cols, k + 1)
            draw_plan(ax, plan, labels=False, decorations=False)
            im = draw_harm_density(ax, np.ma.masked_less_equal(d, 0), ext, vmax)
            _mark_blocked(ax, plan, blocked)
            if k:  # what this variant changes against the first panel's plan, in the reserved colour
                draw_changes(ax, plan_changes(plans[0], plan, base_blocked=base_blocked, blocked=blocked))
            harmed = sum(r.harmed for r in recs)
            ax.set_title(
                _wrap(f"{label}: {harmed / max(len(recs), 1):.1f} harmed per run", ax), fontsize=8.5, loc="left"
            )
        _colour_bar(fig, im, "harmed per run per m²")
    return fig


def harm_difference_maps(base: Panel, others: Sequence[Panel], *, bin_m: float = 1.5, columns: int = 3) -> Figure:
    """Each variant's harm density minus the baseline's, over the variant's plan.

    Red cells: more people harmed there per run than in the baseline; blue: fewer. One
    symmetric colour scale for every panel, so the strongest shift anywhere sets it.
    """
    plans = [apply_elements(p[1]) for p in (base, *others)]
    bounds = _bounds(plans)
    ref, ext = harm_density(base[3], bounds, bin_m)
    diffs = [harm_density(p[3], bounds, bin_m)[0] - ref for p in others]
    vmax = max([float(np.abs(d).max()) for d in diffs] + [1e-9])
    with rc_context(_STYLE):
        fig, rows, cols = _grid(len(others), plans[0], columns)
        im = None
        for k, ((label, _plan, blocked, recs), plan, d) in enumerate(zip(others, plans[1:], diffs)):
            ax = fig.add_subplot(rows, cols, k + 1)
            draw_plan(ax, plan, labels=False, decorations=False)
            im = ax.imshow(
                np.ma.masked_where(d == 0, d),
                origin="lower",
                extent=ext,
                cmap="PiYG_r",
                vmin=-vmax,
                vmax=vmax,
                alpha=0.9,
                zorder=OVERLAY_ZORDER,
                interpolation="nearest",
            )
            _mark_blocked(ax, plan, blocked)
            change = sum(r.harmed for r in recs) / max(len(recs), 1) - sum(r.harmed for r in base[3]) / max(
                len(base[3]), 1
            )
            ax.set_title(_wrap(f"{label} − {base[0]}: {change:+.1f} harmed per run", ax), fontsize=8.5, loc="left")
        _colour_bar(fig, im, "change in harmed per run per m²")
    return fig


def _grouped_bars(
    ax,
    groups: Sequence[str],
    series: Mapping[str, Sequence[float]],
    errors: Mapping[str, Sequence[float]] | None = None,
) -> None:
    n = len(series)
    width = 0.8 / max(n, 1)
    x = np.arange(len(groups))
    for k, (name, vals) in enumerate(series.items()):
        err = None if errors is None else errors[name]
        ax.bar(
            x - 0.4 + width * (k + 0.5),
            vals,
            width=width * 0.95,
            yerr=err,
            capsize=2,
            label=name,
            color=_PALETTE[k % len(_PALETTE)],
            error_kw={"linewidth": 0.7},
        )
    ax.set_xticks(x, ["main\nentrance" if g == "entrance" else g for g in groups])


def exit_usage_by_variant(
    exits: Sequence[str],
    per_variant: Mapping[str, Mapping[str, Interval]],
    *,
    blocked: Mapping[str, Sequence[str]] | None = None,
) -> Figure:
    """Evacuees per run through each exit (mean, 95 % CI), one bar per variant; blocked exits at 0."""
    blocked = blocked or {}
    series = {v: [per_variant[v][e].mean if e in per_variant[v] else 0.0 for e in exits] for v in per_variant}
    errors = {
        v: [
            (per_variant[v][e].ci_high - per_variant[v][e].mean)
            if e in per_variant[v] and not math.isnan(per_variant[v][e].ci_high)
            else 0.0
            for e in exits
        ]
        for v in per_variant
    }
    with rc_context(_STYLE):
        fig = _canvas(min(max(5.5, 0.45 * len(exits) * max(len(per_variant), 2) + 2.0) + 1.8, PAGE_IN), 3.4)
        ax = fig.add_subplot(1, 1, 1)
        _grouped_bars(ax, exits, series, errors)
        ax.set_ylabel("evacuees per run")
        ax.legend(fontsize=7.5, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        for k, v in enumerate(per_variant):
            for j, e in enumerate(exits):
                if e in blocked.get(v, ()):
                    n = len(per_variant)
                    ax.annotate("×", (j - 0.4 + 0.8 / n * (k + 0.5), 0), ha="center", va="bottom", fontsize=8)
        ax.set_title("Exit usage per variant (mean, 95 % CI; × blocked)", loc="left", fontsize=9.5)
        fig.tight_layout()
    return fig


def hiding_outcomes_by_variant(
    places: Sequence[str], per_variant: Mapping[str, Mapping[str, Mapping[str, float]]]
) -> Figure:
    """Per hiding place and variant: people per run sheltered there (unharmed) and harmed there.

    Args:
        places: hiding place ids; ``per_variant[v][place]`` has ``sheltered`` and ``harmed`` means.
    """
    variants = list(per_variant)
    n = len(variants)
    width = 0.8 / max(n, 1)
    x = np.arange(len(places))
    with rc_context(_STYLE):
        fig = _canvas(min(max(5.5, 0.5 * len(places) * max(n, 2) + 2.0) + 1.8, PAGE_IN), 3.4)
        ax = fig.add_subplot(1, 1, 1)
        handles = []
        for k, v in enumerate(variants):
            pos = x - 0.4 + width * (k + 0.5)
            sh = [per_variant[v].get(p, {}).get("sheltered", 0.0) for p in places]
            hm = [per_variant[v].get(p, {}).get("harmed", 0.0) for p in places]
            ax.bar(pos, sh, width=width * 0.95, color=_PALETTE[k % len(_PALETTE)])
            ax.bar(
                pos,
                hm,
                width=width * 0.95,
                bottom=sh,
                color=COLORS["harm"],
                alpha=0.85,
                hatch="///",
                edgecolor="white",
                linewidth=0,
            )
            handles.append(Patch(color=_PALETTE[k % len(_PALETTE)], label=f"{v}: sheltered"))
        handles.append(
            Patch(facecolor=COLORS["harm"], alpha=0.85, hatch="///", edgecolor="white", label="harmed there (on top)")
        )
        ax.set_xticks(x, list(places))
        ax.set_ylabel("people per run")
        ax.legend(handles=handles, fontsize=7.5, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.set_title(
            "Hiding places: who ended sheltered there unharmed, and who was harmed there", loc="left", fontsize=9.5
        )
        fig.tight_layout()
    return fig


def paired_differences(
    labels: Sequence[str],
    panels: Mapping[str, Sequence[tuple[float, float, float]]],
    *,
    baseline: str,
    title: str | None = None,
) -> Figure:
    """Forest plot: each variant's difference from ``baseline`` (estimate, 95 % CI) per metric.

    Args:
        labels: variants other than the baseline, in display order.
        panels: metric label (with its unit) -> one ``(estimate, ci_low, ci_high)`` per label.
    """
    keys = list(panels)
    n = len(labels)
    longest = max((len(s) for s in labels), default=4)
    label_w = 0.4 + 0.06 * longest
    cols = max(1, min(len(keys), int((PAGE_IN - label_w) // 2.7)))  # wrapped to fit the report's page
    rows = math.ceil(len(keys) / cols) if keys else 1
    with rc_context(_STYLE):
        fig = _canvas(label_w + 2.7 * cols, (1.1 + 0.3 * n) * rows + 0.35)
        for k, key in enumerate(keys):
            ax = fig.add_subplot(rows, cols, k + 1)
            vals = panels[key]
            est = np.array([v[0] for v in vals])
            lo = np.array([v[0] - v[1] if not math.isnan(v[1]) else 0.0 for v in vals])
            hi = np.array([v[2] - v[0] if not math.isnan(v[2]) else 0.0 for v in vals])
            pos = np.arange(n)
            color = rate_colour(key)
            ax.errorbar(est, pos, xerr=(lo, hi), fmt="o", color=color, capsize=3, markersize=4, linewidth=1)
            ax.ticklabel_format(axis="x", useOffset=False, style="plain")
            ax.axvline(0, color="black", linewidth=0.7)
            ax.set_yticks(pos, list(labels) if k % cols == 0 else [""] * n)
            ax.set_ylim(n - 0.5, -0.5)
            ax.set_xlabel(f"{key} − {baseline}")
            span = float(np.max(np.abs(np.concatenate([est - lo, est + hi])))) if n else 1.0
            ax.set_xlim(-1.15 * max(span, 1e-9), 1.15 * max(span, 1e-9))
        fig.suptitle(title or f"Difference from {baseline} (paired, 95 % CI)", x=0.01, ha="left", fontsize=9.5)
        fig.tight_layout()
    return fig
