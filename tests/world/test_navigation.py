"""Navigation fields: path lengths through doors, exit blocking, sealed rooms, solver agreement."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
import shapely

from asi_design.plan.floorplan import MAIN_ENTRANCE, Door, Exit, FloorPlan, HidingPlace, Spawn, Wall
from asi_design.world.build import build_world, clear_world_cache, walking_distance, world_cache_info
from asi_design.world.building import named_rooms
from asi_design.world.check import reachability_issues
from asi_design.world.grid import GOAL_ENTRANCE, GOAL_EXIT, GOAL_HIDING
from asi_design.world.navigation import compute_fields, goal_distances, walk_csr, walk_graph
from asi_design.world.raster import rasterize

SQ2 = math.sqrt(2.0)


def _octile(dx: float, dy: float) -> float:
    dx, dy = abs(dx), abs(dy)
    return max(dx, dy) - min(dx, dy) + SQ2 * min(dx, dy)


def test_goal_order_and_kinds(small_plan):
    grid, nav = build_world(small_plan)
    assert nav.goal_names == grid.exit_names + grid.hiding_names == ("entrance", "exit-1", "hide-1")
    assert list(nav.goal_kind) == [GOAL_ENTRANCE, GOAL_EXIT, GOAL_HIDING]
    assert nav.dist.dtype == np.float32 and nav.next_hop.dtype == np.int32
    assert nav.dist.shape == (3,) + grid.shape and nav.sealed_cells == 0 and nav.unreachable_goals == ()
    # On goal cells the distance is 0 and the next hop is the cell itself.
    cells = np.flatnonzero(grid.exit_id.ravel() == 0)
    assert np.all(nav.dist[0].ravel()[cells] == 0)
    assert np.all(nav.next_hop[0].ravel()[cells] == cells)
    # Walls are unreachable: inf and -1.
    wall = grid.blocks_occupants
    assert np.isinf(nav.dist[:, wall]).all() and (nav.next_hop[:, wall] == -1).all() and (nav.nearest[wall] == -1).all()


def test_straight_path_through_door_has_geometric_length(small_plan):
    # (5, 5) -> (15, 5) runs straight through the door at (10, 5): 10 m.
    d = walking_distance(small_plan, (5.0, 5.0), (15.0, 5.0))
    assert d == pytest.approx(10.0, abs=0.25)


def test_detour_through_door_matches_octile_geometry(small_plan):
    # (5, 1.1) -> (15, 1.1): the path must rise to the door (rows 4.5 .. 5.5) and come back.
    d = walking_distance(small_plan, (5.1, 1.1), (15.1, 1.1))
    grid, _ = build_world(small_plan)
    a = grid.cell_to_world(grid.world_to_cell(np.array([5.1, 1.1])))
    door_y = 4.625  # lowest open door row centre
    predicted = 2 * _octile(10.125 - a[0] - 0.125, door_y - a[1]) + 0.25  # to the door cells, across, away
    assert d == pytest.approx(predicted, abs=0.25)
    # The straight line through the wall would be 10 m: the door detour is real.
    assert d > 10.0 + 1.0
    assert d < 2 * math.hypot(5.0, 3.4) * 1.09  # at most octile's 8 % over Euclidean


def test_next_hop_walks_the_distance(small_plan):
    grid, nav = build_world(small_plan)
    start = grid.world_to_cell(np.array([18.0, 9.0]))
    k = int(start[0] * grid.nx + start[1])
    for g in range(len(nav.goal_names)):
        flat_d, flat_h = nav.dist[g].ravel(), nav.next_hop[g].ravel()
        walked, cur, steps = 0.0, k, 0
        while flat_h[cur] != cur:
            nxt = int(flat_h[cur])
            (r0, c0), (r1, c1) = divmod(cur, grid.nx), divmod(nxt, grid.nx)
            assert max(abs(r1 - r0), abs(c1 - c0)) == 1
            if r1 != r0 and c1 != c0:  # no corner cutting
                assert not grid.blocks_occupants[r0, c1] and not grid.blocks_occupants[r1, c0]
            walked += grid.cell * (SQ2 if (r1 != r0 and c1 != c0) else 1.0)
            assert flat_d[nxt] < flat_d[cur]
            cur, steps = nxt, steps + 1
            assert steps < grid.nx * grid.ny
        assert walked == pytest.approx(float(flat_d[k]), abs=1e-3)


def test_csgraph_fields_equal_networkx_dijkstra(small_plan):
    grid = rasterize(small_plan, cell=0.5)
    nav = compute_fields(grid)
    g = walk_graph(grid)
    assert g.number_of_nodes() == int(grid.walkable.sum())
    for gi, name in enumerate(nav.goal_names):
        ids = grid.exit_names.index(name) if name in grid.exit_names else None
        layer = (grid.exit_id == ids) if ids is not None else (grid.hiding_id == grid.hiding_names.index(name))
        src = {tuple(rc) for rc in np.argwhere(layer & grid.walkable)}
        ref = nx.multi_source_dijkstra_path_length(g, src)
        got = nav.dist[gi]
        for (r, c), v in ref.items():
            assert got[r, c] == pytest.approx(v, abs=1e-4)
        assert np.isfinite(got).sum() == len(ref)


def test_blocking_an_exit_changes_fields_and_choices(small_plan):
    grid, nav = build_world(small_plan)
    near = grid.world_to_cell(np.array([15.0, 1.0]))
    assert nav.goal_names[nav.nearest[tuple(near)]] == "exit-1"
    before = goal_distances(grid, nav, (15.0, 1.0))
    assert before["exit-1"] < 1.0
    grid_b, nav_b = build_world(small_plan, blocked_exits=["exit-1"])
    assert nav_b.goal_names == ("entrance", "hide-1")
    after = goal_distances(grid_b, nav_b, (15.0, 1.0))
    assert nav_b.goal_names[nav_b.nearest[tuple(near)]] == "hide-1"
    assert after["hide-1"] == pytest.approx(before["hide-1"], abs=1e-4)
    assert np.nanmean(np.where(grid_b.walkable, nav_b.nearest_dist, np.nan)) > np.nanmean(
        np.where(grid.walkable, nav.nearest_dist, np.nan)
    )
    # Every cell that ran to exit-1 now runs to something else, further away.
    moved = (nav.nearest == 1) & grid.walkable & (grid.exit_id < 0)
    assert moved.sum() > 100
    assert (nav_b.nearest_dist[moved] > nav.nearest_dist[moved]).all()


def _sealed_plan() -> FloorPlan:
    """Box 30 x 10; x 10 | 20 walls; the west wall has a door, the east room none (hide-2 inside);
    a closet 2 x 2 walled off in the west room has no door."""
    return FloorPlan(
        name="sealed",
        outline=shapely.box(0, 0, 30, 10),
        walls=(
            Wall(path=((10, 0), (10, 10))),
            Wall(path=((20, 0), (20, 10))),
            Wall(path=((2, 10), (2, 8), (0, 8))),  # closet in the north-west corner
        ),
        doors=(Door(at=(10, 5), width=1.0),),
        exits=(Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 5), width=2.0), Exit(id="exit-1", at=(15, 0), width=1.0)),
        hiding_places=(
            HidingPlace(id="hide-1", area=shapely.box(12, 6, 16, 9)),
            HidingPlace(id="hide-2", area=shapely.box(23, 6, 27, 9)),
        ),
        shooter_spawn=Spawn(center=(3, 5)),
    )


def test_sealed_room_and_unreachable_hiding_place_are_reported():
    plan = _sealed_plan()
    grid, nav = build_world(plan)
    assert nav.unreachable_goals == ("hide-2",)
    # The closet is the only region with no goal (the east room holds hide-2).
    assert len(nav.sealed_regions) == 1
    x, y = nav.sealed_regions[0]
    assert 0.3 < x < 2 and 8 < y < 9.7
    assert nav.sealed_cells == int((grid.walkable & (nav.nearest < 0)).sum()) > 0
    issues = reachability_issues(plan)
    errors = [i for i in issues if i.level == "error"]
    assert [(i.where, i.code) for i in errors] == [("hiding_places[1]", "W211")]
    assert "hide-2" in errors[0].message and errors[0].at is not None
    # the closet is a sealed region: a warning (real floors have shafts), and nobody is placed there
    (sealed,) = [i for i in issues if "sealed region" in i.message]
    assert sealed.level == "warning" and sealed.at == (x, y) and "no occupants are placed there" in sealed.message
    assert sealed.code == "W301"  # 1.25 x 1.25 m of floor: a closet nobody would be in, not a room
    assert f"{nav.sealed_cells * grid.cell**2:.1f} m2" in sealed.message
    # both name the building graph's room they lie in, and say it has no door
    label, names = named_rooms(grid)
    closet, east = (names[label[tuple(grid.world_to_cell(np.asarray(p)))]] for p in ((1.0, 9.0), (25.0, 3.0)))
    assert closet != east and f": {closet} (1.25 x 1.25 m) has no door;" in sealed.message
    assert errors[0].message.endswith(f": {east} (9.25 x 9 m), where it lies, has no door")
    assert grid.sealed.sum() == nav.sealed_cells


def test_validate_cli_reports_reachability(tmp_path, run_cli):
    from asi_design.io.registry import save_plan

    path = tmp_path / "sealed.yaml"
    save_plan(_sealed_plan(), path)
    res = run_cli("validate", path)
    assert res.code == 2
    assert "hide-2" in res.out and "sealed region" in res.out


def test_unreachable_exit_is_reported():
    # exit-1 opens into the east room, which no door reaches.
    plan = _sealed_plan().replace(
        exits=(Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 5), width=2.0), Exit(id="exit-1", at=(25, 0), width=1.0))
    )
    issues = reachability_issues(plan)
    assert any(i.where == "exits[1]" and "'exit-1'" in i.message and i.at == (25.0, 0.0) for i in issues)


def test_world_cache_hits_and_read_only(small_plan):
    clear_world_cache()
    a = build_world(small_plan)
    b = build_world(small_plan.replace())
    assert a is b and world_cache_info()["hits"] == 1
    c = build_world(small_plan, blocked_exits=["exit-1"])
    assert c is not a and world_cache_info()["misses"] == 2
    assert build_world(small_plan, cell=0.5)[0].cell == 0.5
    with pytest.raises(ValueError):
        a[1].dist[0, 0, 0] = 1.0
    with pytest.raises(ValueError):
        a[0].blocks_occupants[0, 0] = False


def test_walk_graph_forbids_corner_cutting():
    plan = FloorPlan(
        name="corner",
        outline=shapely.box(0, 0, 4, 4),
        exits=(Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 2), width=1.0),),
    )
    grid = rasterize(plan, cell=1.0)
    wg = walk_csr(grid)
    m = wg.matrix.tocoo()
    for a, b, w in zip(m.row, m.col, m.data):
        (r0, c0), (r1, c1) = divmod(int(wg.node_cell[a]), grid.nx), divmod(int(wg.node_cell[b]), grid.nx)
        if r0 != r1 and c0 != c1:
            assert w == pytest.approx(SQ2)
            assert grid.walkable[r0, c1] and grid.walkable[r1, c0]
        else:
            assert w == pytest.approx(1.0)
    assert (abs(m.data - 1.0) < 1e-9).sum() > 0 and (m.data > 1.1).sum() > 0


def test_sealed_is_decided_with_every_exit_open():
    """A wing reached only through its own exit is not sealed when a variant blocks that exit:
    its occupants are still placed (and trapped), as the exits study needs; the closet is
    sealed either way."""
    plan = _sealed_plan().replace(
        exits=(Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 5), width=2.0), Exit(id="exit-1", at=(25, 0), width=1.0)),
        hiding_places=(HidingPlace(id="hide-1", area=shapely.box(12, 6, 16, 9)),),
    )
    open_grid, _ = build_world(plan)
    shut_grid, shut_nav = build_world(plan, blocked_exits=["exit-1"])
    assert np.array_equal(open_grid.sealed, shut_grid.sealed)
    closet = open_grid.world_to_cell(np.array([1.0, 9.0]))
    east = open_grid.world_to_cell(np.array([25.0, 5.0]))
    assert open_grid.sealed[tuple(closet)] and not open_grid.sealed[tuple(east)]
    assert shut_nav.nearest[tuple(east)] == -1  # with exit-1 blocked nobody there reaches anything
    # and the simulator still places occupants there
    from asi_design.sim import SimConfig, Simulator

    sim = Simulator((shut_grid, shut_nav), config=SimConfig(occupants=60), n_envs=8, seed=1)
    sim.reset()
    xs = np.concatenate([sim.occupants(i)["xy"][:, 0] for i in range(8)])
    assert (xs > 20.2).sum() > 0 and not any(
        shut_grid.sealed[tuple(shut_grid.world_to_cell(p))] for i in range(8) for p in sim.occupants(i)["xy"]
    )


SECURITY_DOOR = """\
asi_layout: 1
name: security door
footprint: {{outline: [[0, 0], [30, 0], [30, 10], [0, 10]]}}
walls:
  - [[20, 0], [20, 10]]
doors:
  - {{id: office-door, at: [20, 5], width: 1.0}}
exits:
  - {{id: entrance, role: main_entrance, at: [0, 5], width: 2}}
  - {{id: exit-1, at: [10, 0], width: 1}}
hiding_places:
  - {{id: hide-1, area: [[12, 6], [16, 6], [16, 9], [12, 9]]}}
obstacles:
  - {{kind: security_door, area: [[19.5, 4.2], [20.5, 4.2], [20.5, 5.8], [19.5, 5.8]], blocks_shooter: false,
     blocks_sight: false{after}}}
occupants: {{count: 20}}
"""


@pytest.mark.parametrize("after", [20, 0])
def test_messages_name_the_room_and_its_door(tmp_path, run_cli, after):
    # the east room's only door is a security door: closed from the start it seals the room, closing
    # at 20 s it traps whoever is still inside from then on; either way the message names the room
    # (as the building graph does, with its extent) and the door with what closes it
    from asi_design.io.registry import load_plan

    path = tmp_path / "security.yaml"
    path.write_text(SECURITY_DOOR.format(after=f", active_after: {after}" if after else ""), encoding="utf-8")
    plan = load_plan(path)
    grid = rasterize(plan)
    label, names = named_rooms(grid)
    r, c = grid.world_to_cell(np.asarray((25.0, 5.0)))
    east = names[label[r, c]]
    assert east.startswith("room ") and names[label[tuple(grid.world_to_cell(np.asarray((5.0, 5.0))))]] != east
    cols = np.nonzero((label == label[r, c]).any(axis=0))[0]
    width = (cols.max() - cols.min() + 1) * grid.cell
    assert 9.0 < width < 10.0  # x 20..30 less the walls
    issues = [i for i in reachability_issues(plan) if east in i.message]
    assert len(issues) == 1 and issues[0].level == "warning"
    msg = issues[0].message
    assert "\n" not in msg and f"{east} ({width:.3g} x " in msg
    if after:
        assert issues[0].where == "obstacles" and msg.startswith(f"{east} (")
        assert "no way to an exit, entrance or hiding place from 20 s" in msg
        assert "one door, 'office-door', closed by security_door from 20 s" in msg
    else:
        assert msg.startswith("sealed region of") and "one door, 'office-door', closed by security_door;" in msg
    res = run_cli("validate", path)
    assert res.code == 0 and east in res.out and "'office-door', closed by security_door" in res.out
