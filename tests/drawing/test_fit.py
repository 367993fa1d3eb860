"""Figures for the report page: measured text, what runs off the canvas, and the width fitted."""

from __future__ import annotations

import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from asi_design.drawing.figures import DPI, PAGE_PX
from asi_design.drawing.fit import render_for_page


def _fig(w: float, h: float = 2.0) -> Figure:
    fig = Figure(figsize=(w, h), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def test_a_figure_that_fits_is_drawn_as_it_is_and_its_smallest_text_measured():
    fig = _fig(6.0)
    ax = fig.add_axes((0.15, 0.2, 0.7, 0.6))
    ax.plot([0, 1], [0, 1])
    ax.set_title("a title", fontsize=11)
    ax.tick_params(labelsize=8)
    r = render_for_page(fig)
    assert r.dpi == DPI and r.clipped == ()
    assert r.min_text_px == pytest.approx(8 * DPI / 72)  # the tick labels, 14.4 px
    assert r.pixels.shape[1] < 6.0 * DPI


def test_text_and_a_colour_bar_off_the_canvas_are_caught():
    fig = _fig(5.0)
    ax = fig.add_axes((0.1, 0.2, 0.8, 0.6))
    ax.text(1.08, 0.5, "-0.15 and more", transform=ax.transAxes, fontsize=9)  # past the right edge
    r = render_for_page(fig)
    assert r.clipped and r.clipped[0].startswith("-0.15")
    assert "something runs off the right edge" in r.clipped
    fig = _fig(5.0)
    ax = fig.add_axes((0.1, 0.2, 0.93, 0.6))  # the axes (and its frame) past the right edge
    assert render_for_page(fig).clipped == ("something runs off the right edge",)


def test_a_figure_wider_than_the_page_is_drawn_at_the_resolution_that_fits_and_its_text_shrinks():
    fig = _fig(20.0)
    ax = fig.add_axes((0.05, 0.2, 0.9, 0.6))
    ax.plot([0, 1], [0, 1])
    ax.tick_params(labelsize=9)
    r = render_for_page(fig)
    assert r.pixels.shape[1] <= PAGE_PX
    assert r.dpi < DPI / 2  # 20 in (its crop some 18) does not fit 1,100 px at 130 dpi
    assert r.min_text_px == pytest.approx(9 * r.dpi / 72) and r.min_text_px < 12  # the page test fails it
