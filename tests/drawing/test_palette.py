"""The reserved accent colour: a variant's change is drawn in it, and nothing of the baseline is."""

from __future__ import annotations

import numpy as np
from matplotlib.colors import to_rgb

from asi_design.drawing import comparison as cf
from asi_design.drawing.figures import figure_pixels
from asi_design.drawing.palette import ACCENT, plan_changes
from asi_design.drawing.plan_view import _C
from asi_design.io.registry import load_plan
from asi_design.shooters import get_shooter
from asi_design.sim import SimConfig, run_episodes
from asi_design.world.build import build_world
from tests.io.test_usd_results import ROOT


def _accent_pixels(rgb: np.ndarray) -> np.ndarray:
    """Pixels of the accent at the overlay's alpha over the plan's floor (within a few levels)."""
    want = 0.6 * np.array(to_rgb(ACCENT)) + 0.4 * np.array(to_rgb(_C["floor"]))
    return (np.abs(rgb.astype(float) / 255.0 - want) < 0.035).all(axis=-1)


def test_the_variants_change_is_drawn_in_the_accent_colour_and_the_baseline_has_none():
    base = load_plan(ROOT / "layouts" / "office.yaml")
    walls = load_plan(ROOT / "examples" / "office_wing_walls.yaml")
    changes = plan_changes(base, walls)
    assert len(changes) == 10 and {c.label for c in changes} == {"wing wall"}  # the file's ten wing walls
    assert plan_changes(base, base) == []
    cfg = SimConfig(time_cap=20.0)
    recs = [run_episodes(build_world(p), get_shooter("greedy"), n_runs=2, seed=0, config=cfg) for p in (base, walls)]
    fig = cf.harm_maps([("office", base, (), recs[0]), ("wing walls", walls, (), recs[1])])
    rgb = figure_pixels(fig, pad=10.0)  # no crop: the panels keep their place on the canvas
    h = rgb.shape[0]
    counts = []
    for ax in fig.axes[:2]:
        x0, y0, x1, y1 = (ax.get_window_extent().extents).round().astype(int)
        counts.append(int(_accent_pixels(rgb[h - y1 : h - y0, x0:x1]).sum()))
    assert counts[0] == 0, counts  # nothing of the baseline is in the reserved colour
    assert counts[1] > 100, counts  # the ten wing walls are (188 pixels of the exact blend at 130 dpi)
    # and a blocked exit is a change too
    blocked = plan_changes(base, base, blocked=["exit-5"])
    assert [c.label for c in blocked] == ["exit-5 blocked"]
