"""Plan images: :func:`render_plan` draws a whole figure of a plan and writes it as PNG, SVG or PDF.

The plan itself is drawn by :func:`asi_design.drawing.plan_view.draw_plan` (walls, doors, exits,
labels, scale bar); this adds the legend and title and writes the file atomically. No pyplot and no display: figures are built on the Agg canvas directly, so this
works on headless machines and never changes the caller's matplotlib backend.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from asi_design.core.errors import AsiDesignError
from asi_design.core.files import atomic_output
from asi_design.drawing.plan_view import Overlay, PlanArtists, draw_plan, figure_size
from asi_design.elements.apply import apply_elements
from asi_design.plan.floorplan import FloorPlan

__all__ = ["IMAGE_SUFFIXES", "RenderError", "check_image_path", "plan_figure", "render_plan"]

IMAGE_SUFFIXES = (".png", ".svg", ".pdf")


class RenderError(AsiDesignError):
    """An image cannot be written where or how it was asked for (unknown suffix, no folder)."""

    exit_code = 2


def check_image_path(out_path: str | Path) -> Path:
    """Fail early, before any work, if ``out_path`` cannot take an image."""
    p = Path(out_path)
    suffix = p.suffix.lower()
    if suffix not in IMAGE_SUFFIXES:
        raise RenderError(
            f"{p}: unknown image format {suffix or '(no suffix)'!r} (expected {', '.join(IMAGE_SUFFIXES)})"
        )
    if not p.parent.is_dir():
        raise RenderError(f"{p}: output folder {str(p.parent)!r} does not exist")
    return p


def render_plan(
    plan: FloorPlan,
    out_path: str | Path,
    *,
    title: str | None = None,
    dpi: int = 150,
    labels: bool = True,
    overlays: Iterable[Overlay] = (),
) -> Path:
    """Draw ``plan`` with legend and title and write it as PNG, SVG or PDF (by suffix).

    The file appears only when complete (written beside it, then renamed). The plan's design
    elements are applied first (a no-op if they already were), so the drawing shows the
    building the simulator sees.

    Args:
        title: first title line; default the plan's name. The second line gives area and counts.
        dpi: pixels per inch for PNG (the figure is :func:`figure_size` inches).
        overlays: callables ``f(ax, artists)`` drawn after the plan, before the legend.
    """
    p = check_image_path(out_path)
    if not 10 <= int(dpi) <= 1200:
        raise RenderError(f"{p}: dpi must be between 10 and 1200, got {dpi}")
    fig, _ = plan_figure(plan, title=title, dpi=dpi, labels=labels, overlays=overlays)
    fmt = p.suffix.lower()[1:]
    # SVG keeps labels as text, so they stay searchable and editable in a drawing program. No
    # dates and a fixed id salt: the same plan gives the same bytes.
    metadata = {"svg": {"Date": None}, "pdf": {"CreationDate": None}}.get(fmt)
    with atomic_output(p) as tmp, rc_context({"svg.fonttype": "none", "svg.hashsalt": "asi-design"}):
        fig.savefig(tmp, format=fmt, dpi=dpi, metadata=metadata)
    return p


def plan_figure(
    plan: FloorPlan, *, title: str | None = None, dpi: int = 150, labels: bool = True, overlays: Iterable[Overlay] = ()
) -> tuple[Figure, PlanArtists]:
    """The figure :func:`render_plan` writes (on an Agg canvas), and what :func:`draw_plan` put on it.

    Every label lies inside the plan's axes, which lie inside the figure: nothing is cut off at
    the image edge and no label runs into the legend.
    """
    plan = apply_elements(plan)
    fig = Figure(figsize=figure_size(plan), dpi=dpi)
    FigureCanvasAgg(fig)
    w_in, h_in = fig.get_size_inches()
    ax = fig.add_axes((0.15 / w_in, 0.15 / h_in, 1 - 3.45 / w_in, 1 - 0.95 / h_in))
    artists = draw_plan(ax, plan, labels=labels)
    for overlay in overlays:
        overlay(ax, artists)
    ax.legend(
        handles=artists.legend_handles,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=8,
        frameon=False,
        borderaxespad=0.0,
        handlelength=2.2,
    )
    ax.set_title(_title(plan, title), fontsize=11, loc="left")
    return fig, artists


# ---------------------------------------------------------------------------------- pieces
def _title(plan: FloorPlan, title: str | None) -> str:
    def n(count: int, noun: str) -> str:
        return f"{count} {noun}{'' if count == 1 else 's'}"

    entrance = " + main entrance" if plan.entrance is not None else ""
    facts = (
        f"{plan.area:,.0f} m\u00b2  \u00b7  {n(len(plan.exit_ids), 'exit')}{entrance}  \u00b7  "
        f"{n(len(plan.hiding_places), 'hiding place')}  \u00b7  {n(plan.occupant_count, 'occupant')}"
    )
    return f"{title or plan.name}\n{facts}"
