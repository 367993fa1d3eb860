"""Report figures: where the shooter went and harmed, which exits people used, how variants differ.

Every function returns a matplotlib :class:`~matplotlib.figure.Figure` on the Agg canvas (no
pyplot, no display, the caller's backend untouched); :func:`png_bytes` turns one into PNG bytes
for the report folder and the self-contained HTML. The figures follow the reference study:
:func:`trajectories` is its Figure 4 (every run's shooter path overlaid on the plan),
:func:`means_ci` its Figures 5-6 (means with 95 % CI error bars per group, evacuation and harm).
Rates arrive in percent; means and intervals arrive computed (any object with ``mean``, ``sd``,
``ci_low`` and ``ci_high``, such as :class:`asi_design.analysis.stats.Summary`): figures draw
numbers, they do not make them.
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from typing import Protocol

import numpy as np
from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from asi_design.drawing.changes import accent_handle, draw_changes, element_changes, plan_changes
from asi_design.drawing.palette import ACCENT_LABEL, HARM_CMAP
from asi_design.drawing.palette import COLOURS as PALETTE
from asi_design.drawing.plan_view import OVERLAY_ZORDER, PlanArtists, draw_plan, figure_size
from asi_design.elements.apply import apply_elements
from asi_design.plan.building import SHEET_GAP, storey_sheets
from asi_design.plan.floorplan import FloorPlan
from asi_design.plan.sheet import on_building
from asi_design.sim.records import EpisodeRecord

__all__ = [
    "COLORS",
    "DPI",
    "Interval",
    "draw_harm_density",
    "draw_rgba",
    "encode_png",
    "evacuation_curve",
    "exit_catchments",
    "exit_importance",
    "exit_usage",
    "figure_pixels",
    "harm_heatmap",
    "means_ci",
    "png_bytes",
    "rate_distributions",
    "split_at_jumps",
    "trajectories",
    "trajectory_grid",
]


class Interval(Protocol):
    """A mean with its SD and 95 % CI, as the statistics hand them to a figure."""

    mean: float
    sd: float
    ci_low: float
    ci_high: float


COLORS = {  # the palette's colours under the names the figures draw by
    "evacuation": PALETTE["evacuated"],
    "harm": PALETTE["harmed"],
    "sheltered": PALETTE["sheltered"],
    "in_building": PALETTE["in_building"],
    "shooter": PALETTE["shooter"],
    "neutral": PALETTE["neutral"],
}


def rate_colour(label: str) -> str:
    """The palette's colour of an outcome rate by its label (``evacuation rate``, ``harm rate``,
    ``sheltered``, ``in building``...); neutral grey for anything else."""
    key = label.lower()
    for word, name in (("evac", "evacuation"), ("harm", "harm"), ("shelter", "sheltered"), ("building", "in_building")):
        if word in key:
            return COLORS[name]
    return COLORS["neutral"]


# Glyphs unhinted: FreeType's auto-hinter is a tenth of a report's figure time, and at the
# figures' resolution unhinted text reads as well (it is how matplotlib's own image tests draw).
_RC = {
    "font.size": 9,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "svg.hashsalt": "asi-design",
    "text.hinting": "no_hinting",
}


DPI = 130  # the reports' figures are drawn at this resolution
#: The report page's content width in CSS pixels, and the widest a report's figure is laid out in
#: inches at :data:`DPI` (:mod:`asi_design.drawing.fit` checks and fits what is drawn).
PAGE_PX = 1100
PAGE_IN = PAGE_PX / DPI


def _figure(w: float, h: float) -> Figure:
    # Made at the resolution it is drawn at: the labels measured while the figure is built
    # (plan_view._fit_texts) keep their layouts for the drawing, on the same renderer.
    fig = Figure(figsize=(w, h), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def _margins(fig: Figure, *, left: float, bottom: float, top: float, right: float = 0.15, between: float = 0.0) -> None:
    """Place the subplots with fixed margins in inches (``between``: the gap between panels).

    For figures of a fixed size this replaces ``tight_layout``, which measures every text with a
    full layout pass (a fifth of a report's figure time); :func:`png_bytes` crops what is left.
    """
    w, h = fig.get_size_inches()
    n = max(len(fig.axes), 1)
    panel = (w - left - right - between * (n - 1)) / n
    fig.subplots_adjust(
        left=left / w, right=1 - right / w, bottom=bottom / h, top=1 - top / h, wspace=between / panel if n > 1 else 0.2
    )


def png_bytes(fig: Figure, *, dpi: int = DPI, pad: float = 0.12) -> bytes:
    """The figure as PNG, cropped to what is drawn plus ``pad`` inches (no metadata: equal figures, equal bytes).

    :func:`figure_pixels` then :func:`encode_png`; a report encodes in the background while it
    draws the next figure (:class:`asi_design.analysis.document.Doc`).
    """
    return encode_png(figure_pixels(fig, dpi=dpi, pad=pad))


def figure_pixels(fig: Figure, *, dpi: int = DPI, pad: float = 0.12) -> np.ndarray:
    """The figure drawn once at ``dpi``, as RGB ``(h, w, 3)`` uint8, its blank margin cut to ``pad`` inches.

    The crop is matplotlib's ``bbox_inches="tight"`` done on the pixels: that option draws the
    whole figure twice (once to measure every text), which was a third of the report's figure
    time. The figure is opaque, so RGB (10 % smaller PNGs than RGBA).
    """
    rgba, _ = draw_rgba(fig, dpi=dpi)
    return np.ascontiguousarray(_crop(rgba, round(pad * dpi))[..., :3])


def draw_rgba(fig: Figure, *, dpi: float = DPI, measure=None):
    """``(rgba, measured)``: the figure drawn once at ``dpi`` (RGBA uint8, uncropped) and, with
    ``measure``, ``measure(fig, renderer)`` taken while the drawing's layout holds (else None)."""
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    before = fig.dpi
    with rc_context(_RC):
        fig.set_dpi(dpi)
        try:
            canvas.draw()
            rgba = np.asarray(canvas.buffer_rgba())
            measured = measure(fig, canvas.get_renderer()) if measure is not None else None
        finally:
            fig.set_dpi(before)
    return rgba, measured


def encode_png(rgb: np.ndarray) -> bytes:
    """RGB pixels as PNG bytes (PIL, matplotlib's own writer; it lets go of the GIL while it compresses)."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(rgb).save(buf, format="png")
    return buf.getvalue()


def _crop(rgba: np.ndarray, pad: int) -> np.ndarray:
    """``rgba`` cut to the bounding box of the pixels unlike its corner (the figure's background), plus ``pad``."""
    px = np.ascontiguousarray(rgba).view(np.uint32)[..., 0]  # one 32-bit word a pixel: 30x faster than per channel
    ink = px != px[0, 0]
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    if rows.size == 0:
        return rgba
    h, w = ink.shape
    return rgba[
        max(rows[0] - pad, 0) : min(rows[-1] + 1 + pad, h), max(cols[0] - pad, 0) : min(cols[-1] + 1 + pad, w)
    ].copy()


def _blocked_marks(ax, plan: FloorPlan, blocked: Sequence[str]) -> list:
    handles = []
    for e in plan.exits:
        if e.id in blocked:
            ax.plot(
                [e.at[0]],
                [e.at[1]],
                marker="X",
                markersize=11,
                color=PALETTE["blocked_exit"],
                markeredgecolor="white",
                markeredgewidth=1.0,
                zorder=7,
                linestyle="none",
            )
    if blocked:
        handles.append(
            Line2D(
                [], [], marker="X", color=PALETTE["blocked_exit"], linestyle="none", markersize=8, label="blocked exit"
            )
        )
    return handles


def _own_changes(axes: Sequence, plan: FloorPlan) -> list:
    """``plan``'s design elements drawn in the accent on every panel (one design's report: the
    elements are the change its architect made); their legend entry, or none without elements."""
    changes = element_changes(plan)
    for ax in axes:
        draw_changes(ax, changes, legend=False)
    return [accent_handle(f"{ACCENT_LABEL}: " + ", ".join(dict.fromkeys(c.label for c in changes)))] if changes else []


def _plan_axes(plan: FloorPlan, *, width_extra: float = 3.0):
    """A figure holding the plan at its aspect plus a column on the right for legend and colour bar."""
    w, h = figure_size(plan)
    plot_w, plot_h = w - 3.3, h - 0.95
    if plot_w + width_extra + 0.2 > PAGE_IN:  # the plan smaller, its text as it is: the page's width
        f = (PAGE_IN - width_extra - 0.2) / plot_w
        plot_w, plot_h = plot_w * f, plot_h * f
    W, H = plot_w + width_extra + 0.2, plot_h + 0.75
    fig = _figure(W, H)
    ax = fig.add_axes((0.1 / W, 0.1 / H, plot_w / W, plot_h / H))
    return fig, ax


def _panel_axes(plan: FloorPlan, *, width_extra: float = 3.0):
    """``(fig, axes)``: one axes for a floor; for a building, one panel per storey, the highest on top.

    Each panel draws its own storey (:func:`_draw_panels`) and overlays in the sheet's
    coordinates; :func:`_frame_storeys` then frames it. The legend column is beside the top panel.
    """
    if not plan.levels:
        fig, ax = _plan_axes(plan, width_extra=width_extra)
        return fig, [ax]
    boxes = _storey_boxes(plan)
    gap, top, left = 0.42, 0.75, 0.9  # left: room for an exit's label beyond the panel (cropped if blank)
    plot_w = min(8.0, PAGE_IN - left - width_extra - 0.2)  # within the report's page
    heights = [min(max(plot_w * (b[3] - b[1]) / (b[2] - b[0]), 2.2), 7.0) for b in boxes]
    W, H = left + plot_w + width_extra + 0.2, sum(heights) + gap * (len(heights) - 1) + top + 0.1
    fig = _figure(W, H)
    axes, y = [], H - top
    for h in reversed(heights):  # the highest storey first, as a section reads
        y -= h
        axes.append(fig.add_axes((left / W, y / H, plot_w / W, h / H)))
        y -= gap
    axes.reverse()  # axes[k] is storey k's
    return fig, axes


def _storey_boxes(plan: FloorPlan) -> list[tuple[float, float, float, float]]:
    """Each storey's bounds on the sheet with a margin for its labels and exit marks (across, short
    of the next storey's outline, whose overlays would show)."""
    m = max(3.0, 0.08 * max(max(lv.bounds[2] - lv.bounds[0], lv.bounds[3] - lv.bounds[1]) for lv in plan.levels))
    mx = min(m, SHEET_GAP - 0.1)
    return [(lv.bounds[0] - mx, lv.bounds[1] - m, lv.bounds[2] + mx, lv.bounds[3] + m) for lv in plan.levels]


def _frame_storeys(plan: FloorPlan, axes: Sequence) -> None:
    """Frame each panel of :func:`_panel_axes` on its storey and name it (nothing for a floor)."""
    if not plan.levels:
        return
    for ax, lv, (x0, y0, x1, y1) in zip(axes, plan.levels, _storey_boxes(plan)):
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_title(f"{lv.name} (+{lv.elevation:g} m)", loc="right", fontsize=9, fontweight="bold")


def _draw_panels(axes: Sequence, plan: FloorPlan, **options) -> list[PlanArtists]:
    """:func:`draw_plan` on each panel: a floor on its one axes, each storey of a building on its own.

    A storey's panel draws that storey alone (:func:`~asi_design.plan.building.storey_sheets`),
    its labels and marks sized for it; overlays go on in the sheet's coordinates, as before.
    """
    subs = storey_sheets(plan)
    if not subs:
        return [draw_plan(ax, plan, **options) for ax in axes]
    return [draw_plan(ax, sub, decorations=False, **options) for ax, sub in zip(axes, subs)]


def _legend_handles(arts: Sequence[PlanArtists]) -> list:
    """The panels' legend handles, each kind once (a storey's panel lists only what it shows)."""
    seen: set[str] = set()
    out = []
    for art in arts:
        for h in art.legend_handles:
            if h.get_label() not in seen:
                seen.add(h.get_label())
                out.append(h)
    return out


def split_at_jumps(xy: np.ndarray, gap: float = 3.0) -> list[np.ndarray]:
    """A path cut where consecutive points lie more than ``gap`` m apart: a stair link moves the
    shooter between storeys drawn side by side, which no line should join."""
    if len(xy) < 2:
        return [xy]
    cut = np.flatnonzero(np.hypot(*np.diff(xy, axis=0).T) > gap) + 1
    return [p for p in np.split(xy, cut) if len(p) > 1]


def trajectories(
    plan: FloorPlan, records: Sequence[EpisodeRecord], *, blocked: Sequence[str] = (), title: str | None = None
) -> Figure:
    """Every run's shooter path on the plan, thin and translucent, as the study's Figure 4.

    Dense bundles show where the shooter goes in most runs; a single faint line is one run.
    """
    own, plan = plan, apply_elements(plan)
    n = len(records)
    alpha = float(np.clip(6.0 / max(n, 1) ** 0.75, 0.06, 0.6))
    segs = [
        part
        for r in records
        if len(r.shooter_trajectory) > 1
        for part in split_at_jumps(np.asarray(r.shooter_trajectory, float))
    ]
    # a building's panel draws its own storey's pieces (a path is cut where a stair link jumps)
    owner = on_building(plan, [p[0] for p in segs]).storey if plan.levels and segs else np.zeros(len(segs), int)
    with rc_context(_RC):
        fig, axes = _panel_axes(plan)
        arts = _draw_panels(axes, plan)
        for k, ax in enumerate(axes):
            mine = [p for p, o in zip(segs, owner) if o == k]
            if mine:
                ax.add_collection(
                    LineCollection(
                        mine,
                        colors=COLORS["shooter"],
                        linewidths=0.7,
                        alpha=alpha,
                        zorder=OVERLAY_ZORDER,
                        capstyle="round",
                        joinstyle="round",
                    )
                )
                starts = np.array([p[0] for p in mine])
                ends = np.array([p[-1] for p in mine])
                ax.scatter(
                    starts[:, 0],
                    starts[:, 1],
                    s=2.5,
                    color="black",
                    alpha=0.6,
                    zorder=OVERLAY_ZORDER + 0.1,
                    linewidths=0,
                )
                ax.scatter(
                    ends[:, 0],
                    ends[:, 1],
                    s=9,
                    marker="x",
                    color=COLORS["shooter"],
                    linewidths=0.7,
                    zorder=OVERLAY_ZORDER + 0.1,
                )
            marks = _blocked_marks(ax, plan, blocked)
        changed = _own_changes(axes, own)
        _frame_storeys(plan, axes)
        top = axes[-1]
        handles = (
            _legend_handles(arts)
            + changed
            + [
                Line2D([], [], color=COLORS["shooter"], linewidth=1.2, label=f"shooter path ({n} runs)"),
                Line2D([], [], marker="o", color="black", linestyle="none", markersize=3, label="start"),
                Line2D([], [], marker="x", color=COLORS["shooter"], linestyle="none", markersize=5, label="end"),
            ]
            + marks
        )
        top.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7.5, frameon=False)
        top.set_title(title or f"Shooter trajectories, {plan.name} (N = {n})", loc="left", fontsize=11)
    return fig


def trajectory_grid(
    panels: Sequence[tuple[str, FloorPlan, Sequence[str], Sequence[EpisodeRecord]]], *, columns: int = 3
) -> Figure:
    """Small multiples of :func:`trajectories`, one panel per variant (label, plan, blocked, runs)."""
    n = len(panels)
    cols = min(columns, n)
    rows = math.ceil(n / cols)
    w, h = figure_size(panels[0][1])
    aspect = (h - 0.95) / (w - 3.3)
    pw = min(4.2, (PAGE_IN - 0.1) / cols)  # the panels within the report's page
    with rc_context(_RC):
        fig = _figure(pw * cols, (pw * aspect + 0.45) * rows)
        first = apply_elements(panels[0][1])
        for k, (label, plan, blocked, recs) in enumerate(panels):
            ax = fig.add_subplot(rows, cols, k + 1)
            plan = apply_elements(plan)
            draw_plan(ax, plan, labels=False, decorations=False)
            if k:  # what the variant changes against the first panel's, in the reserved colour
                draw_changes(ax, plan_changes(first, plan, base_blocked=panels[0][2], blocked=blocked))
            segs = [np.asarray(r.shooter_trajectory, float) for r in recs if len(r.shooter_trajectory) > 1]
            alpha = float(np.clip(6.0 / max(len(recs), 1) ** 0.75, 0.06, 0.6))
            if segs:
                ax.add_collection(
                    LineCollection(segs, colors=COLORS["shooter"], linewidths=0.5, alpha=alpha, zorder=OVERLAY_ZORDER)
                )
            _blocked_marks(ax, plan, blocked)
            ax.set_title(label, fontsize=8.5, loc="left")
        fig.subplots_adjust(left=0.01, right=0.99, top=0.95, bottom=0.01, wspace=0.04, hspace=0.12)
    return fig


def draw_harm_density(ax, density, extent, vmax: float):
    """``density`` (cells with no harm masked) over a drawn plan, yellow to red from 0 to ``vmax``.

    One look for every harm map (the report's heat map, the comparison's panels), so that their
    colours read the same.
    """
    return ax.imshow(
        density,
        origin="lower",
        extent=extent,
        cmap=HARM_CMAP,
        vmin=0,
        vmax=vmax,
        alpha=0.85,
        zorder=OVERLAY_ZORDER,
        interpolation="nearest",
    )


def harm_heatmap(
    plan: FloorPlan,
    records: Sequence[EpisodeRecord],
    *,
    blocked: Sequence[str] = (),
    bin_m: float = 1.5,
    title: str | None = None,
) -> Figure:
    """Where occupants were harmed: harmed people per run per square metre, over the plan."""
    own, plan = plan, apply_elements(plan)
    pts = np.array([p for r in records for p in r.harm_positions], float).reshape(-1, 2)
    x0, y0, x1, y1 = plan.outline.bounds
    nx, ny = max(1, math.ceil((x1 - x0) / bin_m)), max(1, math.ceil((y1 - y0) / bin_m))
    H, xe, ye = np.histogram2d(
        pts[:, 0], pts[:, 1], bins=(nx, ny), range=((x0, x0 + nx * bin_m), (y0, y0 + ny * bin_m))
    )
    dens = H.T / max(len(records), 1) / (bin_m * bin_m)
    masked = np.ma.masked_less_equal(dens, 0)
    vmax = float(dens.max()) if dens.max() > 0 else 1.0
    with rc_context(_RC):
        fig, axes = _panel_axes(plan, width_extra=3.6)
        arts = _draw_panels(axes, plan)
        for ax in axes:
            im = draw_harm_density(ax, masked, (xe[0], xe[-1], ye[0], ye[-1]), vmax)
            marks = _blocked_marks(ax, plan, blocked)
        changed = _own_changes(axes, own)
        _frame_storeys(plan, axes)
        top = axes[-1]
        pos, W = top.get_position(), fig.get_size_inches()[0]
        cax = fig.add_axes((pos.x1 + 0.3 / W, pos.y0 + 0.03 * pos.height, 0.14 / W, 0.4 * pos.height))
        cb = fig.colorbar(im, cax=cax)
        cb.set_label("harmed per run per m\u00b2", fontsize=8)
        cb.ax.tick_params(labelsize=7)
        handles = _legend_handles(arts) + changed + marks
        top.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7.5, frameon=False)
        total = len(pts)
        top.set_title(
            title or f"Where people were harmed ({total} harmed over {len(records)} runs, {bin_m:g} m cells)",
            loc="left",
            fontsize=11,
        )
    return fig


def exit_usage(
    per_exit: Mapping[str, Interval], *, runs: int, blocked: Sequence[str] = (), title: str | None = None
) -> Figure:
    """Evacuees per run through each exit (mean, 95 % CI); blocked exits shown as such.

    Args:
        per_exit: exit id -> evacuees per run (mean and CI), in display order.
        runs: how many runs the means are over (for the title).
    """
    names = list(per_exit)
    with rc_context(_RC):
        fig = _figure(max(5.0, 0.75 * len(names) + 2.0), 3.4)
        ax = fig.add_subplot(1, 1, 1)
        means, lows, highs, labels = [], [], [], []
        for name in names:
            s = per_exit[name]
            m = 0.0 if math.isnan(s.mean) else s.mean
            means.append(m)
            lows.append(0.0 if math.isnan(s.ci_low) else max(0.0, m - s.ci_low))
            highs.append(0.0 if math.isnan(s.ci_high) else max(0.0, s.ci_high - m))
            labels.append("main\nentrance" if name == "entrance" else name)
        x = np.arange(len(names))
        colors = [
            PALETTE["blocked_exit"] if n in blocked else (PALETTE["entrance"] if n == "entrance" else PALETTE["exit"])
            for n in names
        ]
        ax.bar(x, means, yerr=[lows, highs], color=colors, capsize=3, error_kw={"linewidth": 0.8})
        for xi, m, hi, n in zip(x, means, highs, names):  # above the CI's cap, never struck through by it
            ax.annotate(
                "blocked" if n in blocked else f"{m:.1f}",
                (xi, m + hi),
                ha="center",
                va="bottom",
                fontsize=7.5,
                xytext=(0, 4),
                textcoords="offset points",
            )
        ax.set_xticks(x, labels)
        ax.set_ylabel("evacuees per run")
        ax.margins(y=0.15)
        ax.set_title(title or f"Exit usage (mean over {runs} runs, 95 % CI)", loc="left", fontsize=10)
        _margins(fig, left=0.6, bottom=0.55, top=0.35)
    return fig


def rate_distributions(
    values: Mapping[str, Sequence[float]], summaries: Mapping[str, Interval], *, title: str | None = None
) -> Figure:
    """Histograms of per-run rates (percent), one panel per metric, mean and 95 % CI marked.

    Args:
        values: metric label -> per-run values; ``summaries`` the same labels' means and CIs.
    """
    keys = list(values)
    cols = max(1, min(len(keys), int(PAGE_IN // 3.3)))  # wrapped to fit the report's page
    rows = math.ceil(len(keys) / cols) if keys else 1
    with rc_context(_RC):
        fig = _figure(3.3 * cols, 2.9 * rows + (0.3 if title else 0.0))
        for k, key in enumerate(keys):
            ax = fig.add_subplot(rows, cols, k + 1)
            v = np.asarray(values[key], float)
            color = rate_colour(key)
            bins = _bins(v)
            ax.hist(v, bins=bins, color=color, alpha=0.75, edgecolor="white", linewidth=0.4)
            if v.size:
                s = summaries[key]
                ax.axvline(s.mean, color="black", linewidth=1.0)
                if not math.isnan(s.ci_low):
                    ax.axvspan(s.ci_low, s.ci_high, color="black", alpha=0.12, linewidth=0)
                lo, hi = float(v.min()), float(v.max())
                pad = max(5.0, 0.15 * (hi - lo))
                ax.set_xlim(max(0.0, lo - pad), min(100.0, hi + pad))
                ax.set_title(
                    f"{key}\nM = {s.mean:.1f} %, SD = {0.0 if math.isnan(s.sd) else s.sd:.1f}", fontsize=9, loc="left"
                )
            ax.set_xlabel("% of occupants")
            ax.set_ylabel("runs" if k % cols == 0 else "")
        if title:
            fig.suptitle(title, x=0.01, ha="left", fontsize=10)
        # fixed margins in inches (tight_layout would draw the figure once more to measure it)
        W, H = fig.get_size_inches()
        top = 0.55 + (0.3 if title else 0.0)
        panel_w, panel_h = (W - 0.75 - 0.55 * (cols - 1)) / cols, (H - top - 0.5 - 1.05 * (rows - 1)) / rows
        fig.subplots_adjust(
            left=0.6 / W,
            right=1 - 0.15 / W,
            bottom=0.5 / H,
            top=1 - top / H,
            wspace=0.55 / panel_w,
            hspace=1.05 / panel_h,
        )
    return fig


def _bins(v: np.ndarray) -> np.ndarray:
    """Bin edges centred on whole percents (100 occupants give whole-percent rates), <= ~30 bins."""
    if v.size == 0:
        return np.arange(0, 101, 5.0)
    lo, hi = math.floor(float(v.min())), math.ceil(float(v.max()))
    width = next(w for w in (1, 2, 4, 5, 10, 20) if (hi - lo) / w <= 30)
    start = lo - (lo % width) - 0.5
    return np.arange(start, hi + width + 0.5, width)


def means_ci(
    labels: Sequence[str],
    panels: Mapping[str, Sequence[Interval]],
    *,
    title: str | None = None,
    horizontal: bool | None = None,
) -> Figure:
    """Means with 95 % CI per group, one panel per metric (the study's Figures 5-6), as dots and whiskers.

    Each group is a row: the mean a dot, its CI the whisker, the value written clear of the
    whisker's end. The axis spans the values (not from zero, as bars would have to), so 83 % and
    82 % look as different as their CIs allow. Panels wrap into rows to fit the report's page,
    the group names on each row's first panel.

    Args:
        labels: group names in display order.
        panels: metric label -> one :class:`Interval` per group (values in percent, unless the
            label ends with its own unit in parentheses: ``visible area (m2)``).
        horizontal: kept for callers; the groups are always rows.
    """
    del horizontal
    n = len(labels)
    keys = list(panels)
    longest = max((len(s) for s in labels), default=4)
    label_w = min(0.35 + 0.062 * longest, 3.0)
    panel_w = 2.75
    cols = max(1, min(len(keys), int((PAGE_IN - label_w - 0.2) // panel_w)))
    rows = math.ceil(len(keys) / cols) if keys else 1
    row_h = 0.75 + 0.26 * n
    with rc_context(_RC):
        fig = _figure(label_w + panel_w * cols + 0.2, row_h * rows + (0.35 if title else 0.1))
        for k, key in enumerate(keys):
            ax = fig.add_subplot(rows, cols, k + 1)
            sums = panels[key]
            means = np.array([s.mean for s in sums])
            lo = np.array([s.ci_low if not math.isnan(s.ci_low) else s.mean for s in sums])
            hi = np.array([s.ci_high if not math.isnan(s.ci_high) else s.mean for s in sums])
            color = rate_colour(key)
            unit = "" if key.endswith(")") else " (%)"
            pos = np.arange(n)
            ax.errorbar(
                means,
                pos,
                xerr=(means - lo, hi - means),
                fmt="o",
                color=color,
                markersize=4.5,
                capsize=2.5,
                linewidth=1,
            )
            for p, m, h in zip(pos, means, hi):
                ax.annotate(f"{m:.1f}", (h, p), xytext=(4, 0), textcoords="offset points", va="center", fontsize=7.5)
            ax.set_yticks(pos, list(labels) if k % cols == 0 else [""] * n, fontsize=8)
            ax.set_ylim(n - 0.5, -0.5)
            low, high = (float(lo.min()), float(hi.max())) if n else (0.0, 1.0)
            span = max(high - low, 1.0)
            left, right = low - 0.08 * span, high + 0.32 * span  # room on the right for the values
            if unit and low >= 0:  # a rate: never below 0 %
                left = max(left, 0.0)
            ax.set_xlim(left, right)
            ax.set_xlabel(f"{key}{unit}", fontsize=8)
            ax.tick_params(axis="x", labelsize=7.5)
            ax.grid(axis="x", linewidth=0.4, alpha=0.4)
        if title:
            fig.suptitle(title, x=0.01, ha="left", fontsize=10)
        fig.tight_layout()
    return fig


def exit_importance(
    exits: Sequence[str],
    evac_drop: Sequence[tuple[float, float, float]],
    harm_rise: Sequence[tuple[float, float, float]],
    *,
    title: str | None = None,
) -> Figure:
    """Per exit: how much evacuation falls and harm rises when it alone is blocked (points, 95 % CI).

    ``evac_drop`` and ``harm_rise`` are ``(estimate, ci_low, ci_high)`` in percentage points.
    """
    n = len(exits)
    with rc_context(_RC):
        fig = _figure(8.0, 0.9 + 0.38 * n)
        for k, (vals, key, color) in enumerate(
            ((evac_drop, "evacuation drop", COLORS["evacuation"]), (harm_rise, "harm increase", COLORS["harm"]))
        ):
            ax = fig.add_subplot(1, 2, k + 1)
            est = np.array([v[0] for v in vals])
            lo = np.array([v[0] - v[1] for v in vals])
            hi = np.array([v[2] - v[0] for v in vals])
            pos = np.arange(n)
            ax.barh(
                pos, est, xerr=(lo, hi), color=color, alpha=0.8, capsize=2.5, height=0.6, error_kw={"linewidth": 0.8}
            )
            ax.axvline(0, color="black", linewidth=0.7)
            ax.set_yticks(pos, list(exits) if k == 0 else [""] * n)
            ax.invert_yaxis()
            ax.set_xlabel(f"{key} when blocked (percentage points)")
            ax.set_title(key, loc="left", fontsize=10)
        if title:
            fig.suptitle(title, x=0.01, ha="left", fontsize=10.5)
        fig.tight_layout()
    return fig


def evacuation_curve(
    records: Sequence[EpisodeRecord],
    *,
    title: str | None = None,
    step: float = 0.5,
    marks: Mapping[str, float] | None = None,
) -> Figure:
    """Evacuated over time: per run, the percent of its occupants out by each time (the records'
    ``evacuation_times``); the line is the mean over runs, the band the 10th-90th percentile.

    What an egress analysis draws to show how exits and doors meter the flow (a straight stretch
    is a queue at the door's capacity); it ends where the last run ended. ``marks``: label ->
    time, drawn as labelled vertical lines (the report passes the first harm, the alarm and the
    responders' arrival, which explain the curve's bends and its plateau).
    """
    end = max([r.duration for r in records] + [step])
    t = np.arange(0.0, end + step, step)
    curves = (
        np.array(
            [
                np.searchsorted(np.asarray(r.evacuation_times, float), t, side="right") / max(r.occupants, 1) * 100.0
                for r in records
            ]
        )
        if records
        else np.zeros((1, t.size))
    )
    with rc_context(_RC):
        fig = _figure(6.0, 3.2)
        ax = fig.add_subplot(1, 1, 1)
        lo, hi = np.percentile(curves, [10, 90], axis=0)
        ax.fill_between(t, lo, hi, color=COLORS["evacuation"], alpha=0.2, linewidth=0, label="10th-90th percentile")
        ax.plot(t, curves.mean(axis=0), color=COLORS["evacuation"], linewidth=1.6, label=f"mean of {len(records)} runs")
        ax.set_xlim(0.0, float(t[-1]))
        ax.set_ylim(0.0, 100.0)
        for k, (label, when) in enumerate((marks or {}).items()):
            if when is None or not math.isfinite(when) or not 0.0 <= when <= float(t[-1]):
                continue
            ax.axvline(when, color=COLORS["neutral"], linewidth=0.9, linestyle=(0, (3, 2)), zorder=1)
            right = when > 0.75 * float(t[-1])  # a label near the right edge reads leftwards, inside the axes
            ax.annotate(
                label,
                (when, 100.0),
                xytext=(-3 if right else 3, -4 - 11 * (k % 3)),
                textcoords="offset points",
                ha="right" if right else "left",
                va="top",
                fontsize=7.5,
                color=COLORS["neutral"],
            )
        ax.set_xlabel("time since the incident began, s")
        ax.set_ylabel("% of occupants evacuated")
        ax.grid(alpha=0.3, linewidth=0.5)
        ax.legend(fontsize=8, loc="lower right", frameon=False)
        if title:
            ax.set_title(title, fontsize=9, loc="left")
        _margins(fig, left=0.6, bottom=0.5, top=0.35 if title else 0.15)
    return fig


def exit_catchments(
    plan: FloorPlan,
    image: np.ndarray,
    extent: Sequence[float],
    exits: Sequence[str],
    *,
    blocked: Sequence[str] = (),
    title: str | None = None,
    labels: Sequence[tuple[str, float, float]] = (),
) -> Figure:
    """Each exit's catchment: the plan's floor coloured by the exit its rooms drain to.

    Args:
        image: per cell, the index in ``exits`` of the exit its room, corridor segment or door
            drains to, -1 elsewhere (:class:`asi_design.runs.catchment.Catchments`).
        extent: ``(xmin, xmax, ymin, ymax)`` of ``image`` in metres.
        exits: the open exits (and the entrance) in the order ``image`` numbers them.
        labels: ``(name, x, y)`` (m) of rooms to name on the plan, most important first
            (:func:`asi_design.runs.rooms.room_labels`), so the report's tables can be read off
            the figure; a label that would overlap one already written is left out.
    """
    plan = apply_elements(plan)
    colours = [_CATCH[i % len(_CATCH)] for i in range(max(len(exits), 1))]
    where = {e.id: e.at for e in plan.exits}
    named = [n for n in exits if n in where]  # each exit named on its own storey's panel (one for a floor)
    storey = on_building(plan, [where[n] for n in named]).storey if plan.levels and named else [0] * len(named)
    panel_of = {n: int(k) for n, k in zip(named, storey)}
    with rc_context(_RC):
        fig, axes = _panel_axes(plan, width_extra=3.0)
        arts = _draw_panels(axes, plan, labels=False)
        for k, ax in enumerate(axes):
            ax.imshow(
                np.ma.masked_less(image, 0),
                origin="lower",
                extent=tuple(extent),
                cmap=ListedColormap(colours),
                vmin=-0.5,
                vmax=len(colours) - 0.5,
                alpha=0.55,
                zorder=OVERLAY_ZORDER,
                interpolation="nearest",
            )
            for i, name in enumerate(exits):
                if name in where and panel_of.get(name, 0) == k:
                    x, y = where[name]
                    ax.annotate(
                        name,
                        (x, y),
                        fontsize=7.5,
                        ha="center",
                        va="center",
                        zorder=8,
                        bbox={"boxstyle": "round,pad=0.2", "fc": colours[i], "ec": "black", "lw": 0.6},
                    )
            marks = _blocked_marks(ax, plan, blocked)
        _frame_storeys(plan, axes)
        if labels:  # after the framing: the overlap test measures in the panels' final scale
            from matplotlib import patheffects

            halo = [patheffects.withStroke(linewidth=2.2, foreground="white")]
            on = on_building(plan, [(x, y) for _n, x, y in labels]).storey
            for ax in axes:
                ax.apply_aspect()
            # each label's box estimated from its length (DejaVu Sans: about 0.6 em a character),
            # not laid out: a school has two hundred names, and laying each out was a fifth of a second
            px = fig.dpi / 72.0
            taken: list = []
            for (name, x, y), k in zip(labels, on):
                if not 0 <= k < len(axes):
                    continue  # on a stair flight: no storey's panel
                cx, cy = axes[k].transData.transform((x, y))
                half_w, half_h = 0.6 * 7 * len(name) * px / 2 * 1.05, 7 * 1.25 * px / 2
                box = (cx - half_w, cy - half_h, cx + half_w, cy + half_h)
                if any(box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3] for b in taken):
                    continue
                taken.append(box)
                t = axes[k].text(x, y, name, fontsize=7, ha="center", va="center", zorder=7, clip_on=True)
                t.set_path_effects(halo)
        top = axes[-1]
        handles = [Patch(facecolor=colours[i], alpha=0.8, label=name) for i, name in enumerate(exits)]
        handles += _legend_handles(arts) + marks
        top.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7.5, frameon=False)
        top.set_title(title or "Exit catchments: the exit each room's occupants make for", loc="left", fontsize=11)
    return fig


_CATCH = (
    "#66c2a5",
    "#fc8d62",
    "#8da0cb",
    "#e78ac3",
    "#a6d854",
    "#ffd92f",
    "#e5c494",
    "#b3b3b3",
    "#1b9e77",
    "#d95f02",
    "#7570b3",
    "#e7298a",
)
