"""Figures drawn at the size a report shows them: the page's width, legible text, nothing clipped.

A report's page (:mod:`asi_design.analysis.document`) is :data:`PAGE_PX` CSS pixels wide; a
figure wider than that is shrunk by the browser, and its text with it (a 3,700 px figure shown at
1,100 px has 3 px text). So the report's figures are laid out to at most :data:`PAGE_IN` inches at
:data:`~asi_design.drawing.figures.DPI`, and :func:`render_for_page` draws each one, measures the
smallest text on it and any text that falls off the canvas, and, should a figure still come out
wider than the page, draws it again at the resolution that fits (its text smaller, as measured).
The measures travel into the page (``data-text-px``, ``data-clipped``) where the browser test
(``tests/browser.py``) checks them as the page shows the figure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure
from matplotlib.text import Text

from asi_design.drawing.figures import DPI, PAGE_IN, PAGE_PX, _crop, draw_rgba

__all__ = ["MIN_TEXT_PT", "PAGE_IN", "PAGE_PX", "Rendered", "render_for_page"]

#: The smallest text a figure may carry as shown: 9 pt, 12 CSS pixels.
MIN_TEXT_PT = 9.0


@dataclass(frozen=True, kw_only=True, eq=False)
class Rendered:
    """One figure's pixels as the report embeds them, with what the page checks.

    Attributes:
        pixels: RGB ``(h, w, 3)`` uint8, cropped to what is drawn plus the pad.
        dpi: the resolution it was drawn at (:data:`~asi_design.drawing.figures.DPI`, or less
            where the figure had to be fitted to the page).
        min_text_px: the smallest text's font size in the PNG's pixels (``nan`` with no text).
        clipped: the texts that fall partly off the canvas (their first 30 characters).
    """

    pixels: np.ndarray
    dpi: float
    min_text_px: float
    clipped: tuple[str, ...]


def render_for_page(fig: Figure, *, pad: float = 0.12) -> Rendered:
    """``fig`` drawn for the report page: cropped, measured, and no wider than :data:`PAGE_PX`."""
    out = _render(fig, DPI, pad)
    if out.pixels.shape[1] > PAGE_PX:  # a figure not laid out for the page: fit it, text and all
        out = _render(fig, math.floor(DPI * PAGE_PX / out.pixels.shape[1] * 100) / 100, pad)
    return out


def _render(fig: Figure, dpi: float, pad: float) -> Rendered:
    rgba, (sizes, clipped) = draw_rgba(fig, dpi=dpi, measure=_texts)
    return Rendered(
        pixels=np.ascontiguousarray(_crop(rgba, round(pad * dpi))[..., :3]),
        dpi=dpi,
        min_text_px=min(sizes) * dpi / 72.0 if sizes else math.nan,
        clipped=tuple(clipped) + _edges(rgba),
    )


def _texts(fig: Figure, renderer) -> tuple[list[float], list[str]]:
    """Font sizes (points) of every visible, non-empty text, and the titles, labels, legends and
    free texts that leave the canvas (tick labels are caught by :func:`_edges`)."""
    w, h = fig.canvas.get_width_height()
    sizes = [
        float(t.get_fontsize())
        for t in fig.findobj(Text)
        if t.get_visible() and t.get_text().strip() and t.get_alpha() != 0 and _on_axes_view(t)
    ]
    placed: list = [*fig.texts, *fig.legends]
    for ax in fig.axes:
        placed += [ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label, *ax.texts]
        placed += [ax.get_legend()] if ax.get_legend() is not None else []
    clipped = []
    for a in placed:
        if not a.get_visible() or (isinstance(a, Text) and (not a.get_text().strip() or not _on_axes_view(a))):
            continue
        box = a.get_window_extent(renderer)
        if box.x0 < -1 or box.y0 < -1 or box.x1 > w + 1 or box.y1 > h + 1:
            clipped.append(_name(a)[:30])
    return sizes, clipped


def _edges(rgba: np.ndarray) -> tuple[str, ...]:
    """The canvas's edges something is drawn across (ink unlike the background corner on the
    outermost row or column): what runs off the canvas there, a tick label or a colour bar's."""
    px = np.ascontiguousarray(rgba).view(np.uint32)[..., 0]
    bg = px[0, 0]
    sides = {"top": px[0], "bottom": px[-1], "left": px[:, 0], "right": px[:, -1]}
    return tuple(f"something runs off the {name} edge" for name, line in sides.items() if (line != bg).any())


def _name(a) -> str:
    """What to call an artist in a message: an axes by its title or x label, a text by itself."""
    if hasattr(a, "get_title"):
        return a.get_title(loc="left") or a.get_title() or a.get_xlabel() or "a panel"
    if hasattr(a, "get_text"):
        return a.get_text()
    return type(a).__name__


def _on_axes_view(t: Text) -> bool:
    """False for a text an axes clips away (a label outside a panel's view), which is not drawn."""
    if not t.get_clip_on() or t.axes is None or t.get_clip_box() is None:
        return True
    x, y = t.get_transform().transform(t.get_position())
    box = t.get_clip_box()
    return bool(box.x0 - 1 <= x <= box.x1 + 1 and box.y0 - 1 <= y <= box.y1 + 1)
