"""Figures of a design search: the Pareto front, the search history and each recommended design on the plan.

The designs' changes are drawn in one colour that nothing else on a plan uses (a strong blue,
:data:`CHANGE_COLOUR`), thick and labelled, so a reader sees at once what a design adds.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib import rc_context
from matplotlib.patches import Patch

from asi_design.drawing.figures import _RC, COLORS, _figure, _margins, _plan_axes
from asi_design.drawing.palette import ACCENT, ACCENT_LABEL
from asi_design.drawing.plan_view import OVERLAY_ZORDER, add_geom, draw_plan
from asi_design.elements.apply import apply_elements
from asi_design.plan.floorplan import FloorPlan

__all__ = ["CHANGE_COLOUR", "design_figure", "history_figure", "pareto_figure"]

CHANGE_COLOUR = ACCENT  # the reserved colour of what a design changes


def pareto_figure(points: Sequence[dict[str, Any]], *, unit: str, metric: str, better: str):
    """Every simulated trial's cost against its difference from the baseline, the front joined.

    Args:
        points: ``{"cost", "difference", "low", "high", "state", "front", "rank"}`` per trial.
        unit: the objective's unit in the axis label (``points``); ``better``: ``lower`` or ``higher``.
    """
    with rc_context(_RC):
        fig = _figure(7.2, 4.4)
        ax = fig.add_subplot()
        _margins(fig, left=0.9, bottom=0.6, top=0.35, right=0.2)
        done = [p for p in points if p["state"] == "COMPLETE"]
        pruned = [p for p in points if p["state"] == "PRUNED"]
        if pruned:
            ax.scatter(
                [p["cost"] for p in pruned],
                [p["difference"] for p in pruned],
                marker="x",
                color="#9a9a9a",
                s=18,
                label="stopped early (worse than the best so far)",
            )
        if done:
            ax.scatter(
                [p["cost"] for p in done],
                [p["difference"] for p in done],
                color="#4d4d4d",
                s=16,
                label="completed",
            )
        front = sorted((p for p in points if p.get("front")), key=lambda p: p["cost"])
        if front:
            xs = [p["cost"] for p in front]
            ys = [p["difference"] for p in front]
            err = np.array([[p["difference"] - p["low"] for p in front], [p["high"] - p["difference"] for p in front]])
            ax.errorbar(
                xs, ys, yerr=err, fmt="o-", color=CHANGE_COLOUR, capsize=3, lw=1.4, label="recommended (95 % CI)"
            )
            for p in front:
                ax.annotate(
                    f"#{p['rank']}", (p["cost"], p["difference"]), textcoords="offset points", xytext=(6, 4), fontsize=8
                )
        ax.axhline(0.0, color="#777777", lw=0.8, ls="--")
        ax.set_xlabel("cost")
        ax.set_ylabel(f"{metric}: design − baseline ({unit})")
        ax.set_title(f"Designs by cost and effect ({better} is better)", fontsize=9, loc="left")
        ax.legend(fontsize=7.5, frameon=False, loc="best")
        return fig


def history_figure(values: Sequence[tuple[int, float | None, str]], *, unit: str, sign: int):
    """Each trial's difference from the baseline in trial order, and the best so far."""
    with rc_context(_RC):
        fig = _figure(7.2, 3.4)
        ax = fig.add_subplot()
        _margins(fig, left=0.9, bottom=0.6, top=0.3, right=0.2)
        xs = [n for n, v, s in values if v is not None and s == "COMPLETE"]
        ys = [v for n, v, s in values if v is not None and s == "COMPLETE"]
        px = [n for n, v, s in values if v is not None and s == "PRUNED"]
        py = [v for n, v, s in values if v is not None and s == "PRUNED"]
        fx = [n for n, v, s in values if s == "FAIL"]
        ax.scatter(xs, ys, s=14, color="#4d4d4d", label="completed")
        if px:
            ax.scatter(px, py, s=18, marker="x", color="#9a9a9a", label="stopped early")
        if fx:
            ax.scatter(fx, [0.0] * len(fx), s=18, marker="|", color=COLORS["harm"], label="not run (invalid)")
        best, line = 0.0, []
        for n, v, s in sorted(values):
            if v is not None and s == "COMPLETE" and sign * v < sign * best:
                best = v
            line.append((n, best))
        if line:
            ax.step(
                [a for a, _ in line],
                [b for _, b in line],
                where="post",
                color=CHANGE_COLOUR,
                lw=1.4,
                label="best so far",
            )
        ax.axhline(0.0, color="#777777", lw=0.8, ls="--")
        ax.set_xlabel("trial")
        ax.set_ylabel(f"design − baseline ({unit})")
        ax.legend(fontsize=7.5, frameon=False, loc="best")
        return fig


def design_figure(plan: FloorPlan, changes: Sequence[tuple[str, Any]], *, title: str):
    """``plan`` (with the design's changes made) with each change outlined and labelled in :data:`CHANGE_COLOUR`."""
    applied = apply_elements(plan)
    with rc_context(_RC):
        fig, ax = _plan_axes(applied, width_extra=3.2)
        arts = draw_plan(ax, applied, labels=True, decorations=True)
        for label, geom in changes:
            if geom is None or geom.is_empty:
                continue
            add_geom(
                ax,
                geom.buffer(0.25),
                facecolor=CHANGE_COLOUR,
                edgecolor=CHANGE_COLOUR,
                linewidth=2.0,
                alpha=0.55,
                zorder=OVERLAY_ZORDER + 2,
            )
            c = geom.centroid
            ax.annotate(
                label,
                (c.x, c.y),
                xytext=(8, 8),
                textcoords="offset points",
                fontsize=7,
                color=CHANGE_COLOUR,
                fontweight="bold",
                zorder=OVERLAY_ZORDER + 3,
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": CHANGE_COLOUR, "lw": 0.8},
            )
        handles = list(arts.legend_handles) + [
            Patch(facecolor=CHANGE_COLOUR, alpha=0.55, edgecolor=CHANGE_COLOUR, label=ACCENT_LABEL)
        ]
        fig.legend(handles=handles, loc="upper right", fontsize=7.5, frameon=False)
        width = int(fig.get_size_inches()[0] * 72 / (0.55 * 9))  # characters of 9 pt across the figure
        ax.set_title("\n".join(textwrap.wrap(title, width)) or title, fontsize=9, loc="left")
        return fig
