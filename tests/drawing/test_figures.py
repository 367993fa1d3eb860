"""Figures of runs on a building: one panel per storey, each framed on its own storey."""

from __future__ import annotations

import numpy as np
import pytest

from asi_design.drawing import figures as fg
from asi_design.plan.building import compose
from asi_design.runs.catchment import Catchments
from asi_design.shooters import get_shooter
from asi_design.sim import run_episodes
from asi_design.world.build import build_world
from tests._buildings import three_storeys


@pytest.fixture(scope="module")
def building_runs():
    plan = compose(three_storeys(width=1.8, occupants=40))
    recs = run_episodes(build_world(plan), get_shooter("oracle"), n_runs=3, seed=2)
    return plan, recs


def _plan_axes(fig):
    """The plan panels, lowest on the page first."""
    return sorted((ax for ax in fig.axes if ax.get_aspect() == 1.0), key=lambda ax: ax.get_position().y0)


def _check_panels(plan, fig):
    axes = _plan_axes(fig)
    assert len(axes) == len(plan.levels) == 3
    # the ground floor lowest on the page, the highest storey on top
    for ax, lv in zip(axes, plan.levels):
        x0, x1 = ax.get_xlim()
        y0, y1 = ax.get_ylim()
        bx0, by0, bx1, by1 = lv.bounds
        # framed on its own storey (with a margin), and on no other storey's floor
        assert x0 < bx0 < bx1 < x1 and y0 < by0 < by1 < y1
        assert ax.get_title(loc="right").startswith(lv.name)
        for other in plan.levels:
            if other is not lv:
                assert other.bounds[2] < x0 or other.bounds[0] > x1
    assert axes[-1].get_legend() is not None and axes[0].get_legend() is None
    # each panel draws its own storey only: a label of an exit or a hiding place on its storey's panel
    from asi_design.plan.sheet import on_building

    items = [(e.id, e.at) for e in plan.exits] + [
        (h.id, h.area.representative_point().coords[0]) for h in plan.hiding_places
    ]
    storeys = on_building(plan, [a for _, a in items]).storey
    for (ident, _), k in zip(items, storeys):
        shown = [i for i, ax in enumerate(axes) if any(t.get_text().split("\n")[0] == ident for t in ax.texts)]
        assert shown in ([], [int(k)]), (ident, shown, int(k))


def test_trajectories_and_the_heat_map_of_a_building_have_a_panel_per_storey(building_runs):
    plan, recs = building_runs
    assert sum(len(r.harm_positions) for r in recs) > 0
    _check_panels(plan, fg.trajectories(plan, recs))
    fig = fg.harm_heatmap(plan, recs)
    _check_panels(plan, fig)
    # the harm the oracle did on storey 1 (it climbs) shows in storey 1's panel
    harms = np.array([p for r in recs for p in r.harm_positions])
    b = plan.levels[1].bounds
    assert ((harms[:, 0] >= b[0]) & (harms[:, 0] <= b[2])).any()


def test_catchments_of_a_building_have_a_panel_per_storey(building_runs):
    plan, _ = building_runs
    from asi_design.runs.catchment import exit_catchments as catchments_of
    from asi_design.runs.variant import make_variant

    c = catchments_of(make_variant(plan, name="b"))
    assert isinstance(c, Catchments)
    _check_panels(plan, fg.exit_catchments(plan, c.image, c.extent, c.exits))


def test_a_floor_keeps_its_one_panel(small_plan):
    recs = run_episodes(build_world(small_plan), get_shooter("greedy"), n_runs=2, seed=1)
    fig = fg.trajectories(small_plan, recs)
    assert len(_plan_axes(fig)) == 1


def test_the_evacuation_curve_marks_the_first_harm_the_alarm_and_the_response(small_plan):
    from asi_design.analysis.report import incident_marks
    from asi_design.sim import SimConfig

    cfg = SimConfig(time_cap=300.0)
    recs = run_episodes(build_world(small_plan), get_shooter("greedy"), n_runs=6, seed=1, config=cfg)
    marks = incident_marks(cfg, recs)
    firsts = sorted(r.time_to_first_harm for r in recs if r.time_to_first_harm is not None)
    assert marks["first harm (median)"] == firsts[len(firsts) // 2]
    assert marks[f"alarm (+{cfg.alarm_delay:g} s)"] == pytest.approx(firsts[len(firsts) // 2] + cfg.alarm_delay)
    assert marks["armed response"] == cfg.response_time == 300.0
    fig = fg.evacuation_curve(recs, marks=marks)
    ax = fig.axes[0]
    xs = sorted(line.get_xdata()[0] for line in ax.lines if len(set(line.get_xdata())) == 1)  # the vertical ones
    shown = [m for m in marks.values() if m <= max(r.duration for r in recs)]
    assert xs == pytest.approx(sorted(shown))
    assert {t.get_text() for t in ax.texts} >= {k for k, v in marks.items() if v in shown}
    # no responders in the study's rules: no such line
    assert "armed response" not in incident_marks(cfg.replace(response_time=None), recs)


def test_exit_usage_labels_sit_above_the_error_bars():
    from types import SimpleNamespace as Iv  # anything with mean, sd, ci_low, ci_high (fg.Interval)

    per = {
        "entrance": Iv(mean=3.0, sd=1.0, ci_low=2.0, ci_high=4.5),
        "exit-1": Iv(mean=10.0, sd=2.0, ci_low=8.0, ci_high=13.0),
    }
    fig = fg.exit_usage(per, runs=10)
    ax = fig.axes[0]
    fig.canvas.draw()
    labels = {t.get_text(): t for t in ax.texts}
    for name, text in (("entrance", "3.0"), ("exit-1", "10.0")):
        assert labels[text].xy[1] == pytest.approx(per[name].ci_high)  # anchored at the CI's upper end
