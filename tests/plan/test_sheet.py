"""``on_building``: sheet points back in the building (storey, x-y, height)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import box

from asi_design.io.registry import load_plan
from asi_design.plan.floorplan import Exit, FloorPlan
from asi_design.plan.sheet import ON_FLIGHT, on_building

SCHOOL = Path(__file__).resolve().parents[2] / "layouts" / "school.yaml"


def test_a_one_storey_plan_is_itself_at_height_zero():
    plan = FloorPlan(name="f", outline=box(0, 0, 10, 5), exits=(Exit(id="e", at=(0, 2), width=1.0),))
    xy = np.array([[1.0, 2.0], [9.5, 4.5]])
    at = on_building(plan, xy)
    assert at.storey.tolist() == [0, 0] and at.flight.tolist() == [-1, -1]
    assert np.array_equal(at.xy, xy) and at.z.tolist() == [0.0, 0.0]


def test_storey_points_lose_their_offset_and_rise_to_their_elevation():
    plan = load_plan(SCHOOL)
    assert len(plan.levels) == 3
    rng = np.random.default_rng(0)
    for i, lv in enumerate(plan.levels):
        x0, y0, x1, y1 = lv.bounds
        xy = np.column_stack([rng.uniform(x0, x1, 50), rng.uniform(y0, y1, 50)])
        at = on_building(plan, xy)
        assert (at.storey == i).all() and (at.flight == -1).all()
        assert np.allclose(at.xy, xy - lv.offset) and np.allclose(at.z, lv.elevation)


@pytest.mark.parametrize("frac", [0.0, 0.25, 0.5, 1.0])
def test_a_flight_point_goes_along_the_stair_between_its_mouths(frac):
    plan = load_plan(SCHOOL)
    levels = {lv.id: lv for lv in plan.levels}
    for k, f in enumerate(plan.flights):
        a, b = np.mean(f.lower_end, axis=0), np.mean(f.upper_end, axis=0)
        at = on_building(plan, [a + frac * (b - a)])
        lo, hi = levels[f.lower], levels[f.upper]
        assert at.storey[0] == ON_FLIGHT and at.flight[0] == k
        assert at.z[0] == pytest.approx(lo.elevation + frac * (hi.elevation - lo.elevation))
        start = np.mean(f.lower_mouth, axis=0) - lo.offset
        end = np.mean(f.upper_mouth, axis=0) - hi.offset
        assert np.allclose(at.xy[0], start + frac * (end - start))


def test_storey_sheets_are_the_storeys_as_the_sheet_holds_them():
    from asi_design.plan.building import storey_sheets

    plan = load_plan(SCHOOL)
    subs = storey_sheets(plan)
    assert len(subs) == len(plan.levels)
    for sub, lv in zip(subs, plan.levels):
        assert sub.outline.bounds == pytest.approx(lv.bounds)
        mine = [e.id for e in plan.exits if lv.bounds[0] - 1 <= e.at[0] <= lv.bounds[2] + 1]
        assert sorted(e.id for e in sub.exits) == sorted(mine)
    # together they hold every wall, door, exit and hiding place of the sheet (the flights aside)
    assert sum(len(s.exits) for s in subs) == len(plan.exits)
    assert sum(len(s.hiding_places) for s in subs) == len(plan.hiding_places)
    assert sum(len(s.doors) for s in subs) == len(plan.doors)
    assert storey_sheets(FloorPlan(name="f", outline=box(0, 0, 4, 4))) == []
