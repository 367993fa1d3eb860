"""The walk to the last sighting: the sight values aim round furniture the rays see over."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from shapely.geometry import box

from asi_design.core.errors import AsiDesignError
from asi_design.plan.floorplan import Obstacle
from asi_design.policy.config import TrainConfig
from asi_design.policy.memory import SIGHT_VALUES, MemoryMap, VisitMemory
from asi_design.policy.sight_walk import WalkScratch, sight_aim
from asi_design.sim.config import RAY_VALUES
from asi_design.sim.pool import LF_CELL, LF_X0, LF_Y0, LI_CELL_OFF, LI_NX, LI_NY, LayoutPool
from asi_design.sim.straight import segment_clear
from asi_design.world.build import build_world

COUNTER = Obstacle(area=box(5.5, 2.0, 6.0, 8.5), blocks_sight=False, kind="counter")  # a gap above and below
LOCK = Obstacle(area=box(9.7, 4.3, 10.3, 5.7), blocks_occupants=False, active_after=5.0, kind="lock")  # the door
COLUMN = Obstacle(area=box(14.0, 2.0, 15.0, 3.0), kind="column")  # solid, 1 m across


@pytest.fixture(scope="module")
def pool():
    import dataclasses

    from tests.conftest import build_small_plan

    plan = build_small_plan()
    plan = dataclasses.replace(plan, obstacles=(*plan.obstacles, COUNTER, LOCK, COLUMN))
    return LayoutPool.build([build_world(plan)])


def _grid(pool):
    ny, nx, off = (int(pool.lay_i[0, c]) for c in (LI_NY, LI_NX, LI_CELL_OFF))
    cell, x0, y0 = (float(pool.lay_f[0, c]) for c in (LF_CELL, LF_X0, LF_Y0))
    return SimpleNamespace(off=off, ny=ny, nx=nx, cell=cell, x0=x0, y0=y0, flags=pool.cell_flags, lock=pool.cell_lock)


def _aim(pool, a, b, t=0.0):
    g = _grid(pool)
    s = WalkScratch(g.ny * g.nx)
    reach = int(math.ceil(8.0 / g.cell))
    return sight_aim(
        *a, *b, g.flags, g.lock, g.off, g.ny, g.nx, g.cell, g.x0, g.y0, t, reach, 8.0 / g.cell, s.work
    )  # fmt: skip


def _clear(pool, a, b, t=0.0):
    g = _grid(pool)
    return segment_clear(*a, *b, 0.0, g.flags, g.lock, g.off, g.ny, g.nx, g.cell, g.x0, g.y0, t)


def test_a_clear_line_aims_at_the_sighting_itself(pool):
    assert _aim(pool, (3.0, 5.0), (4.5, 7.0)) == (4.5, 7.0)


def test_it_walks_round_a_counter_the_straight_line_cannot_pass(pool):
    start, seen = (3.0, 5.0), (8.0, 5.0)
    assert not _clear(pool, start, seen)  # the counter stands on the line
    ax, ay = _aim(pool, start, seen)
    assert _clear(pool, start, (ax, ay))  # the aim is walkable straight
    assert ay < 2.2 and ax > 4.0, (ax, ay)  # toward the lower gap (the shorter way round), not into the counter
    # Following the aim half a metre at a time reaches the sighting; the straight line stops at the counter.
    at = np.array(start)
    for _ in range(60):
        aim = np.array(_aim(pool, tuple(at), seen))
        step = aim - at
        at = at + step / max(np.linalg.norm(step), 1e-9) * min(0.5, np.linalg.norm(step))
        if np.hypot(*(at - seen)) < 0.3:
            break
    assert np.hypot(*(at - seen)) < 0.3, at


def test_it_never_walks_through_a_door_that_has_locked(pool):
    start, seen = (8.0, 8.0), (12.0, 8.0)  # the wall between; the only way through is the door at (10, 5)
    ax, ay = _aim(pool, start, seen, t=0.0)
    assert ay < 7.0 and _clear(pool, start, (ax, ay)), (ax, ay)  # toward the door while it is open
    # After it locks (5 s) no walk is left in reach: the aim stays the straight line, as without the walk.
    assert _aim(pool, start, seen, t=10.0) == seen


def test_a_sighting_inside_something_solid_keeps_the_straight_line(pool):
    """Nothing beside the point can be stood on, so no walk reaches it: the aim is the straight line."""
    start, seen, edge = (12.0, 2.5), (14.5, 2.5), (14.5, 2.95)  # the column's middle; its last row of cells
    assert not _clear(pool, start, seen) and not _clear(pool, start, edge)
    assert _aim(pool, start, seen) == seen
    assert _aim(pool, start, edge) != edge  # a cell beside it is free: the walk goes there


def _sighting_world(pool, shooter, seen_at):
    """One env whose rays see one occupant at ``seen_at`` (ray 0 straight ahead)."""
    x, y = shooter
    heading = math.atan2(seen_at[1] - y, seen_at[0] - x)
    cfg = SimpleNamespace(dt=0.1, ray_angles_deg=(0.0,), ray_length=20.0, n_rays=1, shooter_speed=2.0)
    obs = np.zeros((1, RAY_VALUES + 1), np.float32)
    obs[0, 2] = 1.0  # an occupant on ray 0
    obs[0, 4] = math.hypot(seen_at[0] - x, seen_at[1] - y) / 20.0
    obs[0, RAY_VALUES] = 1.0  # no harm this step
    world = SimpleNamespace(pool=pool, shooter=np.array([[x, y, heading]]), layout=np.array([0]), config=cfg)
    return world, obs


def test_the_sight_values_turn_round_the_counter_and_keep_their_length(pool):
    straight = MemoryMap(visits=False, sight=True)
    walked = MemoryMap(visits=False, sight=True, sight_walk=True)
    assert walked.dim == straight.dim == SIGHT_VALUES and np.array_equal(walked.low, straight.low)
    for seen, turned in (((8.0, 5.0), True), ((4.5, 7.0), False)):
        world, obs = _sighting_world(pool, (3.0, 5.0), seen)
        a = VisitMemory(straight, 1).features(world, np.array([1]), obs)[0]
        b = VisitMemory(walked, 1).features(world, np.array([1]), obs)[0]
        assert np.array_equal(a[2:], b[2:])  # distance, freshness, remembered: the same
        assert np.hypot(*a[:2]) == pytest.approx(np.hypot(*b[:2]), abs=1e-6)
        if turned:  # ahead falls, and the aim turns right (the lower gap, the shooter facing +x)
            assert b[0] < a[0] - 0.05 and b[1] > 0.05, (a, b)
        else:
            assert np.array_equal(a, b)


@pytest.mark.parametrize(
    ("field", "says"),
    [
        ("sight_walk", "--sight-walk aims the sighting's direction"),
        ("ray_walk", "--ray-walk reads the rays beside the sighting"),  # asi_design.policy.ray_walk
        ("furniture_rays", "--furniture-rays reads the rays beside the sighting"),  # the same, every ray
    ],
)
def test_the_flag_needs_the_sight_and_old_records_stay_as_written(field, says):
    with pytest.raises(ValueError, match=r"needs? the sight memory"):
        MemoryMap(rooms=True, **{field: True})
    walked = MemoryMap(visits=True, sight=True, **{field: True})
    assert field not in MemoryMap(visits=True, sight=True).to_dict()
    without = getattr(walked, f"without_{field}")()
    assert MemoryMap.from_dict(walked.to_dict()) == walked and without == MemoryMap(sight=True)
    assert walked.dim == without.dim  # the same values, aimed or read otherwise
    with pytest.raises(AsiDesignError, match=rf"^train: {says}: it needs --memory-sight$"):
        TrainConfig(memory_map=True, **{field: True})
    config = TrainConfig(memory_sight=True, **{field: True})
    assert getattr(config.memory(), field) and config.to_dict()[field] is True
    assert field not in TrainConfig(memory_sight=True).to_dict()


def test_a_model_that_walks_to_its_sightings_plays_whole_incidents_the_same_in_any_batch():
    """The search's work arrays are shared by the envs of a batch (marked per search, never
    cleared): what one env's walk leaves in them must not move another's."""
    from asi_design.policy.train import training_worlds
    from asi_design.shooters.ppo import PPOShooter
    from asi_design.sim import SimConfig, run_episodes
    from tests.policy._models import random_model

    model = random_model(MemoryMap(visits=False, sight=True, sight_walk=True), seed=7, steer=SIGHT_VALUES)
    world = training_worlds(1, curriculum="furnished")[0]
    cfg = SimConfig.preset("default", response_time=30.0)
    a = run_episodes(world, PPOShooter(model), n_runs=6, seed=2, config=cfg)
    b = run_episodes(world, PPOShooter(model), n_runs=6, seed=2, config=cfg, n_envs=2)
    assert [r.harm_rate for r in a] == [r.harm_rate for r in b]
    assert all(np.array_equal(x.shooter_trajectory, y.shooter_trajectory) for x, y in zip(a, b))
    assert (
        len({round(float(np.ptp(np.asarray(r.shooter_trajectory)[:, 0])), 1) for r in a}) > 1
    )  # it moved, differently


@pytest.mark.parametrize(
    ("flags", "says"),
    [
        (
            ["--room-portals", "--sight-walk", "--ray-walk"],
            "it reads every ray at the furniture in its way; add --furniture-rays to go on training it "
            "(without it the same inputs would say something else)",
        ),
        (
            ["--room-portals", "--sight-walk", "--furniture-rays"],
            "it reads its rays as the walk sees them; add --ray-walk to go on training it "
            "(without it the same inputs would say something else)",
        ),
        (
            ["--room-portals", "--ray-walk", "--furniture-rays"],
            "it aims its sighting along the walk round furniture; add --sight-walk to go on training it "
            "(without it the same inputs would say something else)",
        ),
        (
            [],
            "it aims its room values along the walk's openings and its sighting along the walk round furniture "
            "and reads its rays as the walk sees them and every ray at the furniture in its way; add "
            "--room-portals and --sight-walk and --ray-walk and --furniture-rays to go on training it "
            "(without them the same inputs would say something else)",
        ),
    ],
)
def test_going_on_from_the_shipped_model_without_its_aims_says_what_to_add(tmp_path, capsys, flags, says):
    from asi_design.cli import main

    argv = ["train", "--init-from", "shipped", "--memory-map", "--memory-sight", "--memory-stairs", "--memory-rooms"]
    argv += [*flags, "--steps", "2048", "--n-envs", "16", "--layouts", "2", "--out", str(tmp_path / "run"), "--quiet"]
    assert main(argv) != 0
    assert capsys.readouterr().err.strip().splitlines()[-1] == f"asi-design: error: shipped model: {says}"
    assert not (tmp_path / "run").exists() or not any((tmp_path / "run").iterdir())
