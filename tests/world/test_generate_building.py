"""The building generator: valid, repeatable buildings of 2-4 storeys and 1-2 stairs within the area cap."""

from __future__ import annotations

import numpy as np
import pytest

from asi_design.core.errors import AsiDesignError
from asi_design.io.registry import load_plan, save_plan
from asi_design.plan.checks import check_plan
from asi_design.plan.diff import plan_differences
from asi_design.world.build import build_world
from asi_design.world.generate import generate_plan
from asi_design.world.generate_building import BuildingConfig, generate_building

SEEDS = range(3)


@pytest.fixture(scope="module", params=["office", "school"])
def buildings(request):
    return request.param, [generate_building(s, config=BuildingConfig(kind=request.param)) for s in SEEDS]


def test_every_building_is_valid_and_within_the_ranges(buildings):
    _kind, plans = buildings
    for p in plans:
        assert not [i for i in check_plan(p) if i.level == "error"], p.name
        assert 2 <= p.storeys <= 4 and p.area <= 10_000
        stairs = {f.stair for f in p.flights}
        assert 1 <= len(stairs) <= 2
        assert len(p.flights) == len(stairs) * (p.storeys - 1)  # every stair joins every storey
        assert [lv.elevation for lv in p.levels] == sorted(lv.elevation for lv in p.levels)
        assert all(e.at[0] <= p.levels[0].bounds[2] + 0.5 for e in p.exits)  # exits only on the ground floor


def test_every_storey_reaches_an_exit_through_the_stairs(buildings):
    _kind, plans = buildings
    for p in plans[:1]:
        grid, nav = build_world(p)
        d = nav.dist.min(axis=0)
        for k in range(p.storeys):
            assert np.isfinite(d[grid.level_id == k]).any(), (p.name, k)


def test_the_same_seed_gives_the_same_building_and_another_seed_another():
    a, b = generate_building(4), generate_building(4)
    assert a.fingerprint() == b.fingerprint()
    assert generate_building(5).fingerprint() != a.fingerprint()


def test_schools_are_denser_than_offices(buildings):
    kind, plans = buildings
    per_m2 = np.mean([p.occupant_count / p.area for p in plans])
    assert per_m2 > (1 / 14.0 if kind == "school" else 0) and per_m2 < (1 / 5.0 if kind == "school" else 1 / 13.9)


def test_a_cap_that_fits_no_building_is_a_clear_error():
    with pytest.raises(AsiDesignError, match="could not make a valid building for seed 0"):
        generate_building(0, config=BuildingConfig(max_area=500.0, max_tries=3))


def test_the_command_writes_a_building_that_reads_back_the_same(run_cli, tmp_path):
    out = tmp_path / "school.yaml"
    res = run_cli("generate", "--building", "school", "--seed", "2", "--out", out)
    assert res.code == 0, res.err
    assert "3 storeys, 2 stair(s)" in res.out
    assert load_plan(out).fingerprint() == generate_building(2, config=BuildingConfig(kind="school")).fingerprint()
    usd = tmp_path / "o.usda"
    assert run_cli("generate", "--building", "office", "--out", usd).code == 0
    back, made = load_plan(usd), generate_building(0)
    # what USD gives back differs from the generated floor as a one-storey generated plan's does
    # (its interior walls come back from the 1.2 m cut of their meshes), and in nothing else
    single = generate_plan(0)
    assert plan_differences(back, made) == plan_differences(load_plan(save_plan(single, tmp_path / "s.usda")), single)
    assert [lv.elevation for lv in back.levels] == [lv.elevation for lv in made.levels]
    assert [(f.id, round(f.length, 6)) for f in back.flights] == [(f.id, round(f.length, 6)) for f in made.flights]
