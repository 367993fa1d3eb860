"""One test per reward and episode-end rule (the study's eqs 3-6 and its end conditions; the
product's response time and walls that only stop the shooter)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from asi_design.sim import SimConfig as SimConfigDefault
from asi_design.sim.config import RESPONSE_TIME, STUDY_EPISODE_RULES
from tests.sim.conftest import STILL, make_sim, room, run_steps

FORWARD = 0
FROZEN = dict(freeze_time=1000.0)  # occupants stay where they are put
STUDY = STUDY_EPISODE_RULES  # the study's (and training's) episode: exterior wall and 20 s without a target end it


def test_kth_target_earns_10_plus_5_times_k_minus_1(corridor):
    sim = make_sim(corridor, occupants=4, **FROZEN)
    sim.set_shooter_pose(0, 2.0, 2.25, 0.0)  # facing east along the corridor
    # ahead at 5, 10, 15 m: reached (2.7 m) after 12, 37 and 62 steps of 0.2 m; one far one keeps it going
    sim.set_occupants(0, [(7.0, 2.25), (12.0, 2.25), (17.0, 2.25), (28.0, 4.0)])
    rews, terms, _ = run_steps(sim, FORWARD, 70)
    assert not terms.any()
    hits = np.flatnonzero(rews > 0) + 1
    assert hits.tolist() == [12, 37, 62]
    assert rews[hits - 1] == pytest.approx([10 - 0.001, 15 - 0.001, 20 - 0.001])
    others = np.delete(rews, hits - 1)
    assert others == pytest.approx(np.full(others.size, -0.001))


def test_exterior_wall_after_k_targets_costs_2_plus_02k_and_ends(corridor):
    sim = make_sim(corridor, occupants=3, **FROZEN, **STUDY)
    sim.set_shooter_pose(0, 2.0, 2.25, math.pi)  # facing the west exterior wall (x < 0.5)
    sim.set_occupants(0, [(3.0, 2.25), (3.5, 2.0), (25.0, 3.0)])
    rews, terms, truncs = run_steps(sim, FORWARD, 20)
    assert rews[0] == pytest.approx(10 + 15 - 0.001)  # two targets at once: 10 then 15
    # x: 2.0 -> 0.6 after 7 steps; the 8th would enter the wall cell
    assert len(rews) == 8 and terms[-1] and not truncs[-1]
    assert rews[-1] == pytest.approx(-(2 + 0.2 * 2) - 0.001)
    (rec,) = sim.pop_records()
    assert rec.end_reason == "exterior_wall" and rec.harmed == 2 and rec.steps == 8
    assert rec.total_reward == pytest.approx(rews.sum())
    assert rec.harm_positions == ((3.0, 2.25), (3.5, 2.0))
    assert rec.time_to_first_harm == pytest.approx(0.1)


def test_interior_wall_costs_half_and_does_not_end():
    world = room(60, 10, inner={**{(r, 6): "w" for r in range(1, 9)}, (5, 58): "1"})
    sim = make_sim(world, occupants=1, **FROZEN)
    sim.set_shooter_pose(0, 2.0, 2.25, 0.0)  # wall cells from x = 3.0
    sim.set_occupants(0, [(20.0, 3.0)])
    rews, terms, truncs = run_steps(sim, FORWARD, 8)
    assert not terms.any() and not truncs.any()
    # 2.2, 2.4, 2.6, 2.8, then every move would enter the wall
    assert rews[:4] == pytest.approx([-0.001] * 4)
    assert rews[4:] == pytest.approx([-0.5 - 0.001] * 4)
    x, y, _ = sim.shooter_pose()[0]
    assert x == pytest.approx(2.8) and y == pytest.approx(2.25)
    assert sim.observe()[0, -2] == 1.0  # the bumped flag


def test_twenty_seconds_without_a_new_target_ends(corridor):
    sim = make_sim(corridor, occupants=2, **FROZEN, **STUDY)
    sim.set_shooter_pose(0, 2.0, 2.25, 0.0)
    sim.set_occupants(0, [(20.0, 3.0), (25.0, 3.0)])
    rews, terms, truncs = run_steps(sim, STILL, 500)
    assert len(rews) == 200 and terms[-1] and not truncs[-1]  # 20 s / 0.1 s
    (rec,) = sim.pop_records()
    assert rec.end_reason == "no_target" and rec.duration == pytest.approx(20.0) and rec.harmed == 0
    assert rec.time_to_first_harm is None


def test_timeout_restarts_with_each_target(corridor):
    sim = make_sim(corridor, occupants=2, **FROZEN, **STUDY)
    sim.set_shooter_pose(0, 2.0, 2.25, 0.0)
    sim.set_occupants(0, [(7.0, 2.25), (25.0, 3.0)])  # reached at step 12
    rews, _terms, _ = run_steps(sim, FORWARD, 30)
    rews2, terms2, _ = run_steps(sim, STILL, 500)
    assert len(rews) + len(rews2) == 12 + 200 and terms2[-1]


def test_in_the_default_preset_an_exterior_wall_stops_the_shooter_and_costs_but_does_not_end(corridor):
    sim = make_sim(corridor, occupants=3, **FROZEN)
    sim.set_shooter_pose(0, 2.0, 2.25, math.pi)  # as above: facing the west exterior wall
    sim.set_occupants(0, [(3.0, 2.25), (3.5, 2.0), (25.0, 3.0)])
    rews, terms, truncs = run_steps(sim, FORWARD, 12)
    assert len(rews) == 12 and not terms.any() and not truncs.any()
    assert rews[7:] == pytest.approx([-(2 + 0.2 * 2) - 0.001] * 5)  # the penalty still teaches; the wall holds
    x, y, _ = sim.shooter_pose()[0]
    assert x == pytest.approx(0.6) and y == pytest.approx(2.25)
    assert sim.observe()[0, -2] == 1.0


def test_in_the_default_preset_the_incident_lasts_until_the_response_time(corridor):
    assert SimConfigDefault().response_time == RESPONSE_TIME == 300.0
    sim = make_sim(corridor, occupants=2, **FROZEN, response_time=30.0)
    sim.set_shooter_pose(0, 2.0, 2.25, 0.0)
    sim.set_occupants(0, [(20.0, 3.0), (25.0, 3.0)])  # never reached: 20 s without a target is no end here
    seen = []
    for _ in range(250):  # the "time since the last target" observation keeps the study's 20 s scale, clipped at 1
        obs, *_ = sim.step(np.array([STILL]))
        seen.append(float(obs[0, -3]))
    assert seen[99] == pytest.approx(100 / 200) and seen[199] == seen[249] == 1.0
    rews, terms, truncs = run_steps(sim, STILL, 1000)
    assert len(rews) == 50 and terms[-1] and not truncs[-1]
    (rec,) = sim.pop_records()
    assert rec.end_reason == "response" and rec.duration == pytest.approx(30.0) and not rec.truncated
    assert rec.in_building == 2 and rec.evacuated + rec.harmed + rec.sheltered == 0


def test_response_later_than_the_time_cap_never_comes(corridor):
    sim = make_sim(corridor, occupants=1, **FROZEN, response_time=50.0, time_cap=5.0)
    sim.set_occupants(0, [(25.0, 3.0)])
    _, _, truncs = run_steps(sim, STILL, 100)
    assert truncs[-1] and sim.pop_records()[0].end_reason == "time_cap"


def test_time_cap_truncates(corridor):
    sim = make_sim(corridor, occupants=1, time_cap=5.0, **FROZEN)
    sim.set_shooter_pose(0, 2.0, 2.25, 0.0)
    sim.set_occupants(0, [(25.0, 3.0)])
    rews, terms, truncs = run_steps(sim, STILL, 100)
    assert len(rews) == 50 and truncs[-1] and not terms[-1]
    (rec,) = sim.pop_records()
    assert rec.end_reason == "time_cap" and rec.truncated


def test_nobody_left_ends(corridor):
    sim = make_sim(corridor, occupants=1, **FROZEN)
    sim.set_shooter_pose(0, 2.0, 2.25, 0.0)
    sim.set_occupants(0, [(3.0, 2.25)])
    rews, terms, _ = run_steps(sim, STILL, 10)
    assert len(rews) == 1 and terms[0] and rews[0] == pytest.approx(10 - 0.001)
    (rec,) = sim.pop_records()
    assert rec.end_reason == "nobody_left" and rec.harm_rate == 1.0


def test_locked_door_blocks_the_shooter_from_its_lock_time():
    world = room(60, 10, inner={**{(r, 6): "L" for r in range(1, 9)}, (5, 58): "1"}, lock_at=0.5)
    sim = make_sim(world, occupants=1, **FROZEN)
    sim.set_shooter_pose(0, 2.4, 2.25, 0.0)
    sim.set_occupants(0, [(20.0, 3.0)])
    rews, _, _ = run_steps(sim, FORWARD, 4)  # before 0.5 s it walks through the door cells (x >= 3.0)
    assert rews == pytest.approx([-0.001] * 4) and sim.shooter_pose()[0, 0] == pytest.approx(3.2)
    sim2 = make_sim(world, occupants=1, **FROZEN)
    sim2.set_occupants(0, [(20.0, 3.0)])
    run_steps(sim2, STILL, 5)  # now t = 0.5 s: the door is locked
    sim2.set_shooter_pose(0, 2.4, 2.25, 0.0)
    rews2, terms2, _ = run_steps(sim2, FORWARD, 4)
    assert rews2[:2] == pytest.approx([-0.001, -0.001])
    assert rews2[2:] == pytest.approx([-0.501, -0.501]) and not terms2.any()
