"""The room memory: what an insider knows of the plan, as nine values a learned policy reads."""

from __future__ import annotations

import math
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


def test_a_model_with_rooms_plays_whole_incidents_the_same_in_any_batch():
    from asi_design.policy.model import ShooterModel
    from asi_design.policy.train import training_worlds
    from asi_design.shooters.ppo import PPOShooter
    from asi_design.sim import SimConfig, run_episodes

    spec = MemoryMap(visits=True, sight=True, rooms=True)
    d = SimConfig().obs_dim + spec.dim
    rng = np.random.default_rng(5)
    w1 = np.zeros((16, d), np.float32)
    w1[:, -ROOM_VALUES:] = rng.normal(size=(16, ROOM_VALUES)) * 3  # only the rooms steer it
    layers = (
        (w1, np.zeros(16, np.float32)),
        (rng.normal(size=(5, 16)).astype(np.float32), np.zeros(5, np.float32)),
    )
    model = ShooterModel(
        layers=layers,
        obs_mean=np.zeros(d, np.float32),
        obs_var=np.ones(d, np.float32),
        clip_obs=10.0,
        epsilon=1e-8,
        meta={"memory_map": spec.to_dict()},
    )
    world = training_worlds(1)[0]
    cfg = SimConfig.preset("default", response_time=30.0)
    a = run_episodes(world, PPOShooter(model), n_runs=6, seed=2, config=cfg)
    b = run_episodes(world, PPOShooter(model), n_runs=6, seed=2, config=cfg, n_envs=2)
    assert [r.to_dict() for r in a] == [r.to_dict() for r in b]
    # and the rooms do steer it: a model reading them differently walks elsewhere
    w1[:, -ROOM_VALUES:] *= -1
    c = run_episodes(world, PPOShooter(model), n_runs=6, seed=2, config=cfg)
    assert [r.to_dict() for r in a] != [r.to_dict() for r in c]
