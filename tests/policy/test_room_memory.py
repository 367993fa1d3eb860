"""The room memory: what an insider knows of the plan, as nine values a learned policy reads."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from asi_design.policy.memory import ROOM_VALUES, MemoryMap, VisitMemory
from asi_design.sim.pool import LI_CELL_OFF, LI_NNODES, LayoutPool
from asi_design.sim.rooms import room_graph
from asi_design.world.build import build_world

ROOMS = MemoryMap(visits=False, sight=False, rooms=True)


@pytest.fixture(scope="module")
def pool():
    from tests.conftest import build_small_plan

    return LayoutPool.build([build_world(build_small_plan())])


def _node_of(pool, x, y):
    grid = pool.worlds[0][0]
    r, c = grid.world_to_cell(np.array([[x, y]]))[0]
    return int(pool.cell_node[int(pool.lay_i[0, LI_CELL_OFF]) + r * grid.shape[1] + c])


def _world(pool, shooter, people):
    """One env of the small box: the shooter's pose and the occupants' (start) points."""
    xy = np.array(people, np.float32).reshape(-1, 2)
    return SimpleNamespace(
        pool=pool,
        shooter=np.array([shooter], np.float64),
        layout=np.array([0]),
        n_occupants=np.array([len(xy)]),
        occupant_x=xy[None, :, 0].copy(),
        occupant_y=xy[None, :, 1].copy(),
        config=SimpleNamespace(dt=0.1, shooter_speed=2.0),
    )


def test_the_memory_shape_puts_the_rooms_last_and_old_models_keep_their_fields():
    full = MemoryMap(visits=True, sight=True, stairs=True, rooms=True)
    assert ROOMS.dim == ROOM_VALUES == 9
    assert full.dim == 25 + 5 + 9 + 9 and full.room_dim == 9
    assert full.low[-9:].tolist() == [-1, -1, 0, 0, -1, -1, 0, 0, 0]
    assert full.low[-18:-9].tolist() == [-1, -1, 0, 0, -1, -1, 0, 0, 0]  # the stairs' bounds before them
    assert full.without_rooms() == MemoryMap(visits=True, sight=True, stairs=True)
    # a memory without rooms writes the fields it always wrote: stored models' hashes stay
    assert "rooms" not in MemoryMap(sight=True).to_dict() and "room_range" not in MemoryMap().to_dict()
    assert MemoryMap.from_dict(full.to_dict()) == full
    # the portals change where the directions aim, not the values' count or bounds
    aimed = MemoryMap(visits=True, sight=True, stairs=True, rooms=True, room_portals=True)
    assert aimed.dim == full.dim and np.array_equal(aimed.low, full.low)
    assert "room_portals" not in full.to_dict() and MemoryMap.from_dict(aimed.to_dict()) == aimed
    assert aimed.without_portals() == full and aimed.without_rooms() == full.without_rooms()
    with pytest.raises(ValueError, match="need the rooms"):
        MemoryMap(room_portals=True)


def test_the_portals_aim_where_the_shooter_can_walk_straight():
    """On the office, from every 11th cell the shooter may enter, with one person in every room: the
    room direction with the portals leads into a free straight metre more often than toward the
    next node's point (which is often around a corner). Fixed geometry, no draws: the shares are exact."""
    from asi_design.io.registry import load_plan
    from asi_design.sim.pool import F_SHOOTER, LF_CELL, LF_X0, LF_Y0, LI_NX, LI_NY
    from asi_design.sim.straight import segment_clear

    pool = LayoutPool.build([build_world(load_plan("layouts/office.yaml"))])
    goals = room_graph(pool).goal
    goals = goals[goals >= 0]
    ny, nx, off = (int(pool.lay_i[0, c]) for c in (LI_NY, LI_NX, LI_CELL_OFF))
    cell, x0, y0 = (float(pool.lay_f[0, c]) for c in (LF_CELL, LF_X0, LF_Y0))
    cells = np.arange(off, off + ny * nx)
    free = np.flatnonzero(((pool.cell_flags[cells] & F_SHOOTER) == 0) & (pool.cell_node[cells] >= 0))[::11]
    E = len(free)
    x, y, h = x0 + (free % nx + 0.5) * cell, y0 + (free // nx + 0.5) * cell, np.linspace(-3.0, 3.0, E)
    people = np.c_[x0 + (goals % nx + 0.5) * cell, y0 + (goals // nx + 0.5) * cell].astype(np.float32)
    world = _world(pool, (0.0, 0.0, 0.0), people)
    world.shooter, world.layout = np.c_[x, y, h], np.zeros(E, np.int64)
    world.n_occupants = np.full(E, len(people))
    world.occupant_x, world.occupant_y = (np.tile(people[:, k], (E, 1)) for k in (0, 1))
    share = {}
    for portals in (False, True):
        spec = MemoryMap(visits=False, sight=False, rooms=True, room_portals=portals)
        f = VisitMemory(spec, E).features(world, np.zeros(E, np.int64))
        assert np.allclose(np.hypot(f[:, 0], f[:, 1]), 1.0, atol=1e-5)  # a direction everywhere
        dx = f[:, 0] * np.cos(h) + f[:, 1] * np.sin(h)  # back from (ahead, right) to the floor's axes
        dy = f[:, 0] * np.sin(h) - f[:, 1] * np.cos(h)
        flags, lock = pool.cell_flags, pool.cell_lock
        clear = [
            segment_clear(x[i], y[i], x[i] + dx[i], y[i] + dy[i], 0.0, flags, lock, off, ny, nx, cell, x0, y0, 0.0)
            for i in range(E)
        ]
        share[portals] = float(np.mean(clear))
    assert E > 2000
    assert share[True] >= 0.95 and share[True] >= share[False] + 0.03, share


def test_it_points_the_next_leg_to_the_fullest_room_and_forgets_a_room_once_entered(pool):
    door = (9.875, 4.875)
    assert _node_of(pool, *door) == _node_of(pool, 10.0, 5.0)
    west, east = (8.1, 7.9), (14.6, 4.6)
    people = [east] * 5 + [(2.1, 2.1)]  # five in the east room, one in the west room's far corner
    mem = VisitMemory(ROOMS, 1)
    # at the start, in the west room by the door, facing east (+x)
    f = mem.features(_world(pool, (*west, 0.0), people), np.array([0]))[0]
    ahead, right, walk, crowd = f[:4]
    # the next leg of the walk to the five is the door: ahead and to the right (south-east)
    dx, dy = door[0] - west[0], door[1] - west[1]
    assert ahead == pytest.approx(dx / math.hypot(dx, dy), abs=1e-5)
    assert right == pytest.approx(-dy / math.hypot(dx, dy), abs=1e-5) and right > 0
    assert crowd == pytest.approx(0.5)  # five people at 10 a unit
    g = room_graph(pool)
    N = int(pool.lay_i[0, LI_NNODES])
    d_door = float(g.dist[int(g.table_off[0]) + _node_of(pool, *door) * N + _node_of(pool, *east)])
    assert walk == pytest.approx((math.hypot(dx, dy) + d_door) / ROOMS.room_range, rel=1e-5)
    assert f[7] == pytest.approx(0.1)  # the second: the one in the far corner
    assert f[8] == pytest.approx(1.0)  # everyone sat in rooms it has not entered (it stands in another segment)
    # facing north: the same leg turns with the shooter (the door is now to its right, behind)
    g2 = VisitMemory(ROOMS, 1).features(_world(pool, (*west, math.pi / 2), people), np.array([0]))[0]
    assert g2[0] == pytest.approx(dy / math.hypot(dx, dy), abs=1e-5) and g2[1] == pytest.approx(dx / math.hypot(dx, dy))
    # in the east room: that room is entered; only the west corner is left, a sixth of the people
    f = mem.features(_world(pool, (*east, 0.0), people), np.array([50]))[0]
    assert f[3] == pytest.approx(0.1) and f[4:8].tolist() == [0, 0, 0, 0]
    assert f[8] == pytest.approx(1 / 6)
    # the occupants moving after the start changes nothing: counts are read at step 0 only
    moved = [(2.1, 2.1)] * 6
    assert np.array_equal(mem.features(_world(pool, (*east, 0.0), moved), np.array([51]))[0], f)
    # a new episode counts again: all six in the west corner, none entered yet
    f = mem.features(_world(pool, (*east, 0.0), moved), np.array([0]))[0]
    assert f[3] == pytest.approx(0.6) and f[7] == 0.0 and f[8] == pytest.approx(1.0)


def test_nobody_in_a_room_gives_zeros(pool):
    f = VisitMemory(ROOMS, 1).features(_world(pool, (3.0, 5.0, 0.0), [(14.0, 7.5)]), np.array([0]))[0]
    assert (f == 0).all()  # the one occupant starts in the hiding place: no room holds anyone


def test_a_run_with_rooms_starts_from_a_model_without_them():
    from asi_design.policy.warm_start import _prefixes

    full = MemoryMap(visits=True, sight=True, stairs=True, rooms=True)
    ok = _prefixes(full)
    assert MemoryMap(visits=True, sight=True, stairs=True) in ok and full in ok
    # stairs come before the rooms: a model without stairs is no prefix of a run with both
    assert MemoryMap(visits=True, sight=True, rooms=True) not in ok
    assert MemoryMap(visits=True, sight=True) not in ok
    assert MemoryMap(visits=True, sight=True) in _prefixes(MemoryMap(visits=True, sight=True, stairs=True))
    # a run with the portals starts from the same memory without them (same values, aimed anew), not the reverse
    aimed = MemoryMap(visits=True, sight=True, stairs=True, rooms=True, room_portals=True)
    assert full in _prefixes(aimed) and aimed not in _prefixes(full)


def test_going_on_from_a_model_with_portals_without_them_says_what_to_add(tmp_path, capsys):
    from asi_design.cli import main

    aimed = str(Path(__file__).resolve().parents[1] / "data" / "shooter_aimed")  # the tenth stage: portals alone
    argv = ["train", "--init-from", aimed, "--memory-map", "--memory-sight", "--memory-stairs", "--memory-rooms"]
    argv += ["--steps", "2048", "--n-envs", "16", "--layouts", "2", "--out", str(tmp_path / "run"), "--quiet"]
    assert main(argv) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == (
        f"asi-design: error: {aimed}: it aims its room values along the walk's openings; add --room-portals "
        "to go on training it (without it the same inputs would say something else)"
    )
    assert not (tmp_path / "run" / "shooter.json").exists()


@pytest.mark.parametrize("portals", [False, True])
def test_a_model_with_rooms_plays_whole_incidents_the_same_in_any_batch(portals):
    from asi_design.policy.train import training_worlds
    from asi_design.shooters.ppo import PPOShooter
    from asi_design.sim import SimConfig, run_episodes
    from tests.policy._models import random_model

    spec = MemoryMap(visits=True, sight=True, rooms=True, room_portals=portals)
    model = random_model(spec, seed=5, steer=ROOM_VALUES)  # only the rooms steer it
    world = training_worlds(1)[0]
    cfg = SimConfig.preset("default", response_time=30.0)
    a = run_episodes(world, PPOShooter(model), n_runs=6, seed=2, config=cfg)
    b = run_episodes(world, PPOShooter(model), n_runs=6, seed=2, config=cfg, n_envs=2)
    assert [r.to_dict() for r in a] == [r.to_dict() for r in b]
    # and the rooms do steer it: a model reading them differently walks elsewhere
    model.layers[0][0][:, -ROOM_VALUES:] *= -1
    c = run_episodes(world, PPOShooter(model), n_runs=6, seed=2, config=cfg)
    assert [r.to_dict() for r in a] != [r.to_dict() for r in c]
