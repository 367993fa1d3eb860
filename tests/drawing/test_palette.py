"""The reserved accent colour: a variant's change is drawn in it, and nothing of the baseline is."""

from __future__ import annotations

import numpy as np
from matplotlib.colors import to_rgb

from asi_design.drawing import comparison as cf
from asi_design.drawing.changes import plan_changes
from asi_design.drawing.figures import figure_pixels
from asi_design.drawing.palette import ACCENT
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


def test_the_replay_and_the_figures_take_their_colours_from_the_palette(small_plan):
    import re
    from importlib import resources

    from matplotlib.colors import to_hex

    from asi_design.drawing import figures as fg
    from asi_design.drawing import plan_view
    from asi_design.drawing.palette import COLOURS, VARIANT_COLOURS
    from asi_design.drawing.replay import replay_scene

    player = resources.files("asi_design.drawing").joinpath("replay.js").read_text(encoding="utf-8")
    literals = re.findall(r"#[0-9a-fA-F]{3,8}\b|rgba?\(", player)
    assert literals == [], literals  # the player has no colour of its own
    assert len(re.findall(r"\bP\.[a-z_]+", player)) >= 20
    recs = run_episodes(
        build_world(small_plan), get_shooter("greedy"), n_runs=2, seed=0, config=SimConfig(time_cap=20.0)
    )
    scene = replay_scene([("p", small_plan, (), recs)])
    assert {k: scene["palette"][k] for k in COLOURS} == dict(COLOURS)
    assert scene["palette"]["accent"] == ACCENT and scene["palette"]["series"] == list(VARIANT_COLOURS)
    # the figures' own names for colours are the palette's colours
    assert set(plan_view._C.values()) <= set(COLOURS.values())
    assert set(fg.COLORS.values()) <= set(COLOURS.values())
    assert ACCENT not in COLOURS.values()
    # and what a figure draws carries them: exit bars in the exit's green, the entrance's darker, blocked grey
    stat = type("S", (), {"mean": 3.0, "sd": 1.0, "ci_low": 2.0, "ci_high": 4.0})
    fig = fg.exit_usage({"entrance": stat, "exit-1": stat, "exit-2": stat}, runs=10, blocked=["exit-2"])
    bars = [to_hex(p.get_facecolor()) for p in fig.axes[0].patches]
    assert bars == [COLOURS["entrance"], COLOURS["exit"], COLOURS["blocked_exit"]], bars
    assert fg.rate_colour("harm rate") == COLOURS["harmed"] == COLOURS["harm_marker"]
    assert fg.rate_colour("in-building rate") == COLOURS["in_building"]
