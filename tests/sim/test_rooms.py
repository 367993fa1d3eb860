"""The rooms an attacker who knows the plan reads: room cells and the node-to-node walking table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from asi_design.sim.pool import LF_CELL, LF_X0, LF_Y0, LI_CELL_OFF, LI_NNODES, LI_NODE_OFF, LayoutPool
from asi_design.sim.rooms import LINK_M, room_cells, room_graph, room_portals
from asi_design.world.build import build_world


@pytest.fixture(scope="module")
def small_pool():
    from tests.conftest import build_small_plan

    return LayoutPool.build([build_world(build_small_plan())])


def _tables(pool, l=0):
    g = room_graph(pool)
    N, noff = int(pool.lay_i[l, LI_NNODES]), int(pool.lay_i[l, LI_NODE_OFF])
    o = int(g.table_off[l])
    return g, N, noff, g.dist[o : o + N * N].reshape(N, N), g.succ[o : o + N * N].reshape(N, N)


def _nodes(pool, l=0):
    """Layout ``l``'s building-graph node per cell, as the grid's shape."""
    off = int(pool.lay_i[l, LI_CELL_OFF])
    ny, nx = pool.worlds[l][0].shape
    return pool.cell_node[off : off + ny * nx].reshape(ny, nx).astype(int)


def _node_of(pool, x, y, l=0):
    r, c = pool.worlds[l][0].world_to_cell(np.array([[x, y]]))[0]
    return int(_nodes(pool, l)[r, c])


def test_only_floor_people_start_on_is_a_room_and_its_cell_lies_in_it(small_pool):
    g, N, noff, _, _ = _tables(small_pool)
    nodes = _nodes(small_pool)
    goal = room_cells(small_pool)[noff : noff + N]
    assert np.array_equal(goal, g.goal[noff : noff + N])
    door = _node_of(small_pool, 10.0, 5.0)  # the interior door
    hide = _node_of(small_pool, 14.0, 7.5)
    entrance = _node_of(small_pool, 0.2, 5.0)
    for n in (door, hide, entrance):
        assert goal[n] == -1, n
    rooms = np.flatnonzero(goal >= 0)
    assert len(rooms) >= 2  # a room on either side of the wall
    for n in rooms:  # the room's cell lies in the room
        assert nodes.ravel()[goal[n]] == n


def test_the_walk_from_room_to_room_goes_through_the_door_and_adds_up(small_pool):
    _, N, noff, dist, succ = _tables(small_pool)
    x = small_pool.node_x[noff : noff + N].astype(float)
    y = small_pool.node_y[noff : noff + N].astype(float)
    door = _node_of(small_pool, 10.0, 5.0)
    west, east = _node_of(small_pool, 8.0, 7.5), _node_of(small_pool, 14.5, 4.5)
    assert np.allclose(np.diag(dist), 0) and np.array_equal(np.diag(succ), np.arange(N))
    assert np.allclose(dist, dist.T)
    # every walk from the west room to the east one passes the door: it is on the path
    n, path = west, [west]
    while n != east:
        n = int(succ[n, east])
        path.append(n)
        assert len(path) <= N
    assert door in path
    legs = sum(math.hypot(x[a] - x[b], y[a] - y[b]) for a, b in zip(path, path[1:]))
    assert dist[west, east] == pytest.approx(legs, rel=1e-5)
    # no shorter walk than the straight line, and none that skips the door: via the door is the shortest
    assert dist[west, east] >= math.hypot(x[west] - x[east], y[west] - y[east]) - 1e-6
    assert dist[west, east] == pytest.approx(dist[west, door] + dist[door, east], rel=1e-5)


def test_a_stair_link_joins_the_storeys_at_its_length():
    from asi_design.plan.building import compose
    from tests._buildings import three_storeys

    pool = LayoutPool.build([build_world(compose(three_storeys(width=1.8)))])
    dist = _tables(pool)[3]
    grid = pool.worlds[0][0]
    a = _node_of(pool, 15.0, 10.0)
    b = _node_of(pool, 15.0 + grid.level_offset[1], 10.0)
    assert a != b and np.isfinite(dist[a, b])  # storeys 0 and 1 are one walk apart
    assert dist[a, b] >= LINK_M  # and that walk takes a flight


def _portals(pool, l=0):
    p = room_portals(pool)
    g = room_graph(pool)
    N, o = int(pool.lay_i[l, LI_NNODES]), int(g.table_off[l])
    return p.x[o : o + N * N].reshape(N, N), p.y[o : o + N * N].reshape(N, N)


def _each_hop_has_its_opening(pool, l=0):
    """Every next node of every walk has an opening from the node before it, lying where the two
    touch (half a cell from a cell of each: the middle of one edge they share); the pairs that cross a stair link
    are counted, so the caller can ask for them."""
    _, N, _, dist, succ = _tables(pool, l)
    px, py = _portals(pool, l)
    nodes = _nodes(pool, l)
    cell, x0, y0 = (float(pool.lay_f[l, c]) for c in (LF_CELL, LF_X0, LF_Y0))
    near = cell / 2 + 1e-4
    rows, cols = np.indices(nodes.shape)
    xy = np.stack([x0 + (cols + 0.5) * cell, y0 + (rows + 0.5) * cell], axis=-1)
    hops = {(i, int(succ[i, j])) for i in range(N) for j in range(N) if i != j and np.isfinite(dist[i, j])}
    assert hops
    far = 0
    for i, k in hops:
        assert np.isfinite(px[i, k]) and np.isfinite(py[i, k]), (i, k)
        d = [np.hypot(*(xy[nodes == n] - (px[i, k], py[i, k])).T).min() for n in (i, k)]
        if d[0] <= near and d[1] <= near:
            continue
        far += 1  # a stair link: its opening is its entry cell on the side it is entered from
        assert d[0] <= 1e-4, (i, k, d)
    return far


def test_every_hop_of_a_walk_crosses_an_opening_where_the_two_touch(small_pool):
    assert _each_hop_has_its_opening(small_pool) == 0
    px, py = _portals(small_pool)
    touching = np.isfinite(px)
    assert np.array_equal(touching, touching.T) and np.allclose(px[touching], px.T[touching])  # no links here
    assert not touching[np.diag_indices_from(touching)].any()
    # the interior door's two openings lie on its two faces, a cell apart across the wall at x = 10
    door, west = _node_of(small_pool, 10.0, 5.0), _node_of(small_pool, 8.0, 7.5)
    east = _node_of(small_pool, 14.5, 4.5)
    assert px[west, door] < px[door, east] and 4.0 <= py[west, door] <= 6.0


def test_a_stair_links_opening_is_its_entry_cell():
    from asi_design.plan.building import compose
    from tests._buildings import three_storeys

    pool = LayoutPool.build([build_world(compose(three_storeys(width=1.8)))])
    assert _each_hop_has_its_opening(pool) > 0
