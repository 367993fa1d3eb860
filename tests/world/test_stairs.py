"""A composed building on the grid: flights, links, storeys, and walking distance through stairs."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import box

from asi_design.core.errors import PlanError
from asi_design.plan.building import Building, Stair, Storey, compose
from asi_design.sim._state import DIR_JUMP
from asi_design.sim.pool import LayoutPool
from asi_design.world.build import build_world
from asi_design.world.navigation import walk_csr
from asi_design.world.raster import rasterize
from tests._buildings import storey_plan, three_storeys


@pytest.fixture(scope="module")
def world():
    plan = compose(three_storeys(width=1.8))
    grid, nav = build_world(plan)
    return plan, grid, nav


def test_links_pair_a_flight_end_with_a_storey_cell_both_ways(world):
    _plan, grid, _ = world
    link = grid.link.ravel()
    a = np.flatnonzero(link >= 0)
    assert len(a) == 4 * 2 * 2 * 6  # 4 flights, 2 ends, both directions, 6 cells across 1.8 m (1.5 m of cells)
    assert (link[link[a]] == a).all()
    on_flight = grid.flight_id.ravel()[a] >= 0
    assert on_flight.sum() == len(a) // 2
    assert (grid.level_id.ravel()[link[a[on_flight]]] >= 0).all()  # the other end lies on a storey
    assert (grid.flight_end.ravel()[a[on_flight]] >= 0).all()  # at a flight's end
    assert grid.flight_names == ("west:0-1", "west:1-2", "east:0-1", "east:1-2")
    assert grid.level_names == ("0", "1", "2") and grid.level_elevation == (0.0, 3.5, 7.0)


def test_no_storey_is_sealed_and_walking_down_costs_the_flights_length(world):
    plan, grid, nav = world
    assert not grid.sealed.any()
    fl = plan.flights[0]
    assert fl.length == pytest.approx(np.hypot(3.5 * 0.279 / 0.178, 3.5))
    d = nav.dist.min(axis=0)
    for k in range(3):
        on = (grid.level_id == k) & np.isfinite(d)
        assert on.any()
    # storey 2's floor is farther from every exit than storey 1's by at least one flight's length
    far1 = d[(grid.level_id == 1) & np.isfinite(d)].max()
    far2 = d[(grid.level_id == 2) & np.isfinite(d)].max()
    assert far2 - far1 >= fl.length


def test_the_kernel_tables_jump_through_links(world):
    _, grid, nav = world
    pool = LayoutPool.build([(grid, nav)])
    assert (pool.field_dir == DIR_JUMP).sum() > 0
    assert (pool.cell_link >= 0).sum() == (grid.link >= 0).sum()
    assert list(pool.level_i[:, 2]) == [100, 200, 300]  # occupants through each storey, cumulative


def test_the_walk_graph_has_one_edge_per_link_direction(world):
    _, grid, _ = world
    with_links = walk_csr(grid).matrix.nnz
    alone = walk_csr(grid.__class__(**{**vars(grid), "link": None})).matrix.nnz
    assert with_links - alone == int((grid.link >= 0).sum())


def test_a_building_of_one_storey_is_that_storeys_plan():
    plan = storey_plan(0)
    assert compose(Building(name="one", storeys=(Storey(id="g", plan=plan),))) is plan


def test_a_one_storey_plan_rasterises_without_stairs():
    grid = rasterize(storey_plan(0))
    assert grid.link is None and grid.level_id is None and grid.flight_names == ()


def _two(**stair):
    kw = {"id": "s", "storeys": ("0", "1"), "footprint": box(0.3, 6, 3.9, 14), "width": 1.2, **stair}
    return Building(
        name="b",
        storeys=(
            Storey(id="0", plan=storey_plan(0)),
            Storey(id="1", plan=storey_plan(1, ground=False), elevation=3.5),
        ),
        stairs=(Stair(**kw),),
    )


@pytest.mark.parametrize(
    ("stair", "message"),
    [
        ({"storeys": ("0", "2")}, "building 'b', stair 's': no storey '2'"),
        ({"storeys": ("0",)}, "joins ['0']; a stair joins two or more different storeys"),
        ({"width": 0.0}, "width 0.0 m; give the clear width in metres, above 0"),
        ({"footprint": box(40, 40, 45, 45)}, "its footprint lies outside storey '0''s floor"),
        ({"slope": 2.0}, "slope 2.0; a ramp's rise over run lies in (0, 1]"),
    ],
)
def test_compose_refuses_an_impossible_stair(stair, message):
    with pytest.raises(PlanError, match=None) as err:
        compose(_two(**stair))
    assert message in str(err.value)


def test_compose_refuses_two_shooter_spawns_and_a_repeated_exit_id():
    b = _two()
    twice = Building(
        name="b", storeys=(b.storeys[0], Storey(id="1", plan=storey_plan(1), elevation=3.5)), stairs=b.stairs
    )
    with pytest.raises(PlanError, match="shooter_spawn on storeys"):
        compose(twice)
    no_spawn = Storey(id="1", plan=storey_plan(1).replace(shooter_spawn=None), elevation=3.5)
    with pytest.raises(PlanError, match="exit id 'main' is used on storeys '0' and '1'"):
        compose(Building(name="b", storeys=(b.storeys[0], no_spawn), stairs=b.stairs))


def test_a_ramp_is_as_long_as_its_slope_says():
    plan = compose(_two(slope=1 / 12))
    assert plan.flights[0].kind == "ramp"
    assert plan.flights[0].length == pytest.approx(np.hypot(3.5 * 12, 3.5))
