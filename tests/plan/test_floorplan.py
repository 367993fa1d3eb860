"""The interior wall union leaves out walls lying wholly on larger ones, and is the same union."""

from __future__ import annotations

import numpy as np
import shapely

from asi_design.plan.floorplan import Wall, _uncovered


def _with(plan, *walls):
    return plan.replace(walls=plan.walls + tuple(walls))


def test_walls_lying_on_a_wall_add_nothing_and_are_left_out(small_plan):
    host = next(w for w in small_plan.walls if w.path is not None)
    (x0, y0), (x1, y1) = host.path[0], host.path[1]
    on = Wall(path=((x0 + 0.25 * (x1 - x0), y0 + 0.25 * (y1 - y0)), (x0 + 0.5 * (x1 - x0), y0 + 0.5 * (y1 - y0))))
    astride = Wall(path=((x0 - 1.0, y0 - 1.0), (x0 + 1.0, y0 + 1.0)))  # crosses the host: not covered
    twin_a = Wall(path=((2.0, 2.0), (4.0, 2.0)))
    twin_b = Wall(path=((2.0, 2.0), (4.0, 2.0)))  # equal walls cover each other: one must stay
    plan = _with(small_plan, on, astride, twin_a, twin_b)
    parts = np.asarray(plan.wall_geometries, dtype=object)
    kept = _uncovered(parts)
    n = len(small_plan.walls)
    assert len(kept) == len(parts) - 1  # only `on`
    assert not any(k is parts[n] for k in kept)
    assert shapely.union_all(kept).equals(shapely.union_all(parts))
    assert plan.interior_wall_solid.equals(shapely.union_all(parts).intersection(plan.outline))
    assert plan.interior_wall_solid.area > small_plan.interior_wall_solid.area  # astride and the twins add floor


def test_a_plan_without_covered_walls_unites_them_all(small_plan):
    parts = np.asarray(small_plan.wall_geometries, dtype=object)
    assert len(_uncovered(parts)) == len(parts)
