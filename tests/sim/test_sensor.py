"""Harm line of sight and the ray sensor, against geometry computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from asi_design.sim import SimConfig
from tests.sim.conftest import STILL, make_sim, room, run_steps

FROZEN = dict(freeze_time=1000.0)
WALL_COL = {(r, 6): "w" for r in range(1, 9)}  # interior wall cells x 3.0..3.5
GLASS_COL = {(r, 6): "g" for r in range(1, 9)}


@pytest.mark.parametrize(
    "preset, column, harmed",
    [
        ("default", WALL_COL, False),  # sight required, a wall in between
        ("paper", WALL_COL, True),  # the study: no line-of-sight test
        ("default", GLASS_COL, True),  # glass blocks movement, not sight
        ("default", {}, True),
    ],
)
def test_wall_between_shooter_and_occupant(preset, column, harmed):
    world = room(60, 10, inner={**column, (5, 58): "1"})
    sim = make_sim(world, preset=preset, occupants=2, **FROZEN)
    sim.set_shooter_pose(0, 2.0, 2.25, 0.0)
    sim.set_occupants(0, [(4.25, 2.25), (25.0, 4.0)])  # 2.25 m away, behind the column
    rews, _, _ = run_steps(sim, STILL, 1)
    assert (sim.occupants(0)["status"][0] == "harmed") == harmed
    assert rews[0] == pytest.approx(10 - 0.001 if harmed else -0.001)


def _rays(obs, cfg):
    return obs[: cfg.n_rays * 5].reshape(cfg.n_rays, 5)


def test_wall_straight_ahead_at_known_distance():
    world = room(20, 12, inner={(5, 10): "w"})  # one interior cell x 5.0..5.5, y 2.5..3.0
    sim = make_sim(world, occupants=1, ray_radius=0.0, **FROZEN)
    cfg = sim.config
    sim.set_occupants(0, [(1.0, 5.0)])  # behind the fan
    sim.set_shooter_pose(0, 2.0, 2.75, 0.0)
    rays = _rays(sim.observe()[0], cfg)
    assert rays[0] == pytest.approx([0, 1, 0, 0, 3.0 / 20])  # interior wall, 3 m
    sim.set_shooter_pose(0, 2.0, 2.25, 0.0)  # passes below the cell: east exterior wall at x 9.5
    rays = _rays(sim.observe()[0], cfg)
    assert rays[0] == pytest.approx([1, 0, 0, 0, 7.5 / 20])
    # ray 1 is +23.33 deg (left): it would meet the north wall (y 5.5) only at x 9.52, so the
    # east wall (x 9.5) comes first, after 7.5 / cos(a)
    a = math.radians(70 / 3)
    assert cfg.ray_angles_deg[1] == pytest.approx(70 / 3) and cfg.ray_angles_deg[2] == pytest.approx(-70 / 3)
    assert 2.0 + (5.5 - 2.25) / math.tan(a) > 9.5
    assert rays[1] == pytest.approx([1, 0, 0, 0, 7.5 / math.cos(a) / 20], abs=1e-6)
    # ray 2 (-23.33 deg, right): the south wall's inner face at y 0.5
    assert rays[2] == pytest.approx([1, 0, 0, 0, (2.25 - 0.5) / math.sin(a) / 20], abs=1e-6)
    assert sim.observe()[0, -3:] == pytest.approx([0, 0, 0])


def test_occupant_at_a_known_angle():
    world = room(40, 20)
    for ray_radius in (0.0, 0.5):
        sim = make_sim(world, occupants=1, ray_radius=ray_radius, **FROZEN)
        cfg = sim.config
        a = math.radians(70 / 3)
        sim.set_shooter_pose(0, 4.0, 4.0, 0.3)
        sim.set_occupants(0, [(4.0 + 3 * math.cos(0.3 + a), 4.0 + 3 * math.sin(0.3 + a))])
        rays = _rays(sim.observe()[0], cfg)
        assert rays[1] == pytest.approx([0, 0, 1, 0, (3.0 - 0.25 - ray_radius) / 20], abs=1e-6)
        assert rays[0, 2] == 0 and rays[2, 2] == 0  # the neighbours see walls


def test_a_miss_reads_as_full_length():
    world = room(40, 20)
    sim = make_sim(world, occupants=1, ray_length=5.0, **FROZEN)
    sim.set_occupants(0, [(15.0, 8.0)])
    sim.set_shooter_pose(0, 4.0, 4.0, 0.0)
    rays = _rays(sim.observe()[0], sim.config)
    assert rays[0] == pytest.approx([0, 0, 0, 1, 1])  # the east wall is 15.5 m away


def test_harmed_occupants_disappear_from_the_sensor():
    world = room(40, 20)
    sim = make_sim(world, occupants=2, ray_radius=0.0, **FROZEN)
    sim.set_shooter_pose(0, 4.0, 4.0, 0.0)
    sim.set_occupants(0, [(6.0, 4.0), (12.0, 4.0)])
    assert _rays(sim.observe()[0], sim.config)[0] == pytest.approx([0, 0, 1, 0, 1.75 / 20])
    obs, _, _, _ = sim.step(np.array([0]))  # moves to 4.2: the first is harmed; the second shows
    assert _rays(obs[0], sim.config)[0] == pytest.approx([0, 0, 1, 0, (12 - 4.2 - 0.25) / 20], abs=1e-6)


def test_observation_dimensions_follow_the_config():
    assert SimConfig().obs_dim == 38
    assert SimConfig(n_rays=3).obs_dim == 18
    assert SimConfig().ray_angles_deg == pytest.approx((0, 70 / 3, -70 / 3, 140 / 3, -140 / 3, 70, -70))


def test_self_values_time_since_target_bump_and_elapsed():
    world = room(60, 10, inner={(5, 58): "1", (3, 10): "w"})  # an interior wall cell x 5.0..5.5, y 1.5..2.0
    sim = make_sim(world, occupants=2, time_cap=50.0, no_target_timeout=20.0, **FROZEN)
    sim.set_shooter_pose(0, 2.0, 2.25, 0.0)
    sim.set_occupants(0, [(4.25, 2.25), (25.0, 4.0)])  # the first is 2.25 m ahead: harmed at once
    run_steps(sim, STILL, 1)
    obs, *_ = sim.step(np.array([STILL]))
    # after 2 steps of 0.1 s: last target at step 1, so 1 step of the 200-step timeout; 2 of 500
    assert obs[0, -3:] == pytest.approx([1 / 200, 0.0, 2 / 500])
    sim.set_shooter_pose(0, 5.6, 1.75, math.pi)  # 0.1 m east of the wall cell, facing it: the move bumps
    obs, rew, term, _ = sim.step(np.array([0]))
    assert not term[0] and rew[0] == pytest.approx(-0.5 - 0.001)
    assert obs[0, -3:] == pytest.approx([2 / 200, 1.0, 3 / 500])
    obs, *_ = sim.step(np.array([STILL]))
    assert obs[0, -2] == 0.0
