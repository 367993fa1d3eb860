"""The procedural office generator: valid, varied, deterministic plans."""

from __future__ import annotations

import pytest

from asi_design.core.errors import AsiDesignError
from asi_design.plan.checks import check_plan
from asi_design.world.generate import SHAPES, generate_plan, generate_plans


def test_same_seed_same_plan_and_seeds_differ():
    a, b, c = generate_plan(7), generate_plan(7), generate_plan(8)
    assert a.fingerprint() == b.fingerprint()
    assert a.fingerprint() != c.fingerprint()


@pytest.mark.parametrize("shape", SHAPES)
def test_every_shape_is_valid(shape):
    plans = [generate_plan(s, shape=shape) for s in range(6)]
    for p in plans:
        errors = [i for i in check_plan(p) if i.level == "error"]
        assert errors == [], (p.name, errors)
        assert 2 <= len(p.exit_ids) <= 8
        assert p.entrance is not None
        assert 1 <= len(p.hiding_places) <= 4
        assert p.occupant_count <= max(30, int(p.area / 13.94))
        assert p.shooter_spawn is not None and p.inner_floor.contains(p.shooter_spawn.polygon.centroid)
    if shape == "courtyard":
        assert all(len(p.outline.interiors) == 1 for p in plans)
    else:
        assert all(len(p.outline.interiors) == 0 for p in plans)


def test_plans_vary_in_size_and_layout():
    plans = generate_plans(40, seed=100)
    areas = sorted(p.area for p in plans)
    assert areas[0] < 0.5 * areas[-1]
    assert len({len(p.exit_ids) for p in plans}) >= 4
    assert len({p.fingerprint() for p in plans}) == 40


def test_unknown_shape_suggests():
    with pytest.raises(AsiDesignError, match="did you mean 'courtyard'"):
        generate_plan(0, shape="courtyrd")


def test_counters_are_long_see_through_and_walkable_around_and_off_by_default():
    from shapely.geometry import Point

    from asi_design.world.generate import GeneratorConfig

    cfg = GeneratorConfig(counters=(1, 4))
    plans = [generate_plan(s, config=cfg) for s in range(12)]
    counters = [(p, o) for p in plans for o in p.obstacles if o.kind == "counter"]
    assert len(counters) >= 12  # about one and a half a plan
    for p, o in counters:
        x0, y0, x1, y1 = o.area.bounds
        assert not o.blocks_sight and 3.0 - 1e-6 <= max(x1 - x0, y1 - y0) <= 8.0 + 1e-6
        assert 0.6 - 1e-6 <= min(x1 - x0, y1 - y0) <= 1.2 + 1e-6
        assert p.inner_floor.buffer(-1.0).contains(o.area)  # clear of the walls: there is a way around
        assert not any(o.area.intersects(h.area) for h in p.hiding_places)
    for p in plans:  # and every plan with them still passes the checks (reachability included)
        assert [i for i in check_plan(p) if i.level == "error"] == [], p.name
    # the lobby gets the first: one counter lies within a few metres of the spawn in most plans
    near = sum(
        any(o.area.distance(Point(p.shooter_spawn.center)) < 15 for o in p.obstacles if o.kind == "counter")
        for p in plans
    )
    assert near >= 6
    # off by default: the default config draws nothing more, so every plan is the one it always was
    assert all(o.kind != "counter" for s in range(12) for o in generate_plan(s).obstacles)
    assert generate_plan(5).fingerprint() == generate_plan(5, config=GeneratorConfig(counters=(0, 0))).fingerprint()
