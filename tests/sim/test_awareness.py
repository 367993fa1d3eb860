"""Awareness cues (sight, sound through walls, alarm) and re-routing at a lock and at a door that closes.

``premove_sigma = 0`` makes every pre-movement time its median (3 s after a threat cue, 42 s
after the alarm), so each occupant's start time is known to the step.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests.sim.conftest import STILL, make_sim, room, run_steps

# the product's occupants, exact pre-movement times, nobody harmed unless a test places a victim
CUES = dict(study_occupants=False, premove_sigma=0.0, speed_sd=0.0, alarm_delay=None)


def _walls(cols, width=120, height=10, **kw):
    """A ``width`` x ``height`` cell box with full-height interior walls at ``cols`` (rooms side by side)."""
    return room(width, height, inner={(r, c): "w" for c in cols for r in range(1, height - 1)}, **kw)


def test_sight_cue_within_range_and_line_of_sight_only():
    world = _walls([40], width=120)  # wall at x = 20 m
    sim = make_sim(world, occupants=3, harm_radius=0.0, **CUES)
    sim.set_shooter_pose(0, 2.25, 2.25, 0.0)
    # in sight 10 m away, in sight 17 m away and off the shooter's axis, behind the wall 19 m away
    sim.set_occupants(0, [(12.25, 2.25), (19.25, 4.25), (21.25, 2.25)])
    run_steps(sim, STILL, 1)
    occ = sim.occupants(0)
    assert occ["cue"].tolist() == ["sight", "sight", "none"]
    assert occ["reaction"][:2] == pytest.approx([3.0, 3.0])  # seen at 0 s, median 3 s
    assert np.isinf(occ["reaction"][2])
    run_steps(sim, STILL, 60)  # 6 s: those in sight walk, the one behind the wall never learns
    occ = sim.occupants(0)
    assert occ["cue"][2] == "none" and occ["xy"][2] == pytest.approx((21.25, 2.25))


def test_sight_cue_has_a_range():
    world = room(120, 10)
    for dist, seen in ((29.0, True), (31.0, False)):
        sim = make_sim(world, occupants=1, harm_radius=0.0, **CUES)
        sim.set_shooter_pose(0, 2.25, 2.25, 0.0)
        sim.set_occupants(0, [(2.25 + dist, 2.25)])
        run_steps(sim, STILL, 11)
        assert (sim.occupants(0)["cue"][0] == "sight") is seen, dist


def _shot_heard(world, listeners, **over):
    """A victim next to the shooter is harmed at 0 s (a shot); which listeners hear it in the next step?"""
    sim = make_sim(world, occupants=1 + len(listeners), **{**CUES, **over})
    sim.set_shooter_pose(0, 2.25, 2.25, 0.0)
    sim.set_occupants(0, [(3.25, 2.25)] + listeners)
    run_steps(sim, STILL, 2)
    occ = sim.occupants(0)
    assert occ["status"][0] == "harmed"
    return occ["cue"][1:].tolist(), occ["reaction"][1:]


def test_a_shot_is_heard_one_wall_away_at_any_distance_in_a_building():
    # 160 dB at 1 m, -20 log10(r), -30 dB per wall, heard from 60 dB: one wall leaves 70 dB of
    # spreading, i.e. 3 km; 47 m away behind one wall is heard
    world = _walls([10], width=120)
    cues, react = _shot_heard(world, [(49.75, 2.25), (49.75, 3.75)])
    assert cues == ["sound", "sound"]
    assert react == pytest.approx([0.1 + 3.0] * 2)  # heard in the step after the shot, 3 s to respond
    # a louder background (threshold 100 dB) leaves 60 - 33.6 dB at 47.5 m: less than one wall's 30 dB
    cues, _ = _shot_heard(world, [(49.75, 2.25)], hearing_threshold_db=100.0)
    assert cues == ["none"]


def test_a_shot_is_not_heard_through_enough_walls_at_distance():
    # walls at x = 5, 6 and 7 m: two walls within 100 m are heard, three walls only within 3.2 m
    world = _walls([10, 12, 14], width=120)
    cues, _ = _shot_heard(world, [(6.75, 2.25), (7.75, 2.25), (30.25, 2.25)])
    assert cues == ["sound", "none", "none"]  # 4.5 m two walls; 5.5 m and 28 m three walls
    # with walls that stop nothing (0 dB), all of them hear it
    cues, _ = _shot_heard(world, [(6.75, 2.25), (7.75, 2.25), (30.25, 2.25)], wall_loss_db=0.0)
    assert cues == ["sound", "sound", "sound"]


def test_the_alarm_sounds_alarm_delay_after_the_first_shot():
    world = _walls([10, 12, 14], width=120)
    listeners = [(40.25, 2.25), (50.25, 4.25)]  # three walls and 38-48 m away: no shot reaches them
    sim = make_sim(world, occupants=3, **{**CUES, "alarm_delay": 10.0})
    sim.set_shooter_pose(0, 2.25, 2.25, 0.0)
    sim.set_occupants(0, [(3.25, 2.25)] + listeners)
    run_steps(sim, STILL, 100)  # up to 10.0 s: harm at 0.1 s, the alarm due at 10.1 s
    occ = sim.occupants(0)
    assert occ["cue"][1:].tolist() == ["none", "none"] and np.isinf(occ["reaction"][1:]).all()
    run_steps(sim, STILL, 2)
    occ = sim.occupants(0)
    assert occ["cue"][1:].tolist() == ["alarm", "alarm"]
    assert occ["reaction"][1:] == pytest.approx([10.1 + 42.0] * 2)  # then the alarm's median, 42 s
    # no alarm configured: nobody out of earshot ever learns
    sim = make_sim(world, occupants=3, **CUES)
    sim.set_shooter_pose(0, 2.25, 2.25, 0.0)
    sim.set_occupants(0, [(3.25, 2.25)] + listeners)
    run_steps(sim, STILL, 200)
    assert sim.occupants(0)["cue"][1:].tolist() == ["none", "none"]


def test_without_a_shooter_the_alarm_is_everyones_cue_at_once():
    sim = make_sim(
        room(60, 10, inner={(4, 59): "1"}), occupants=5, shooter_present=False, **{**CUES, "alarm_delay": 60.0}
    )
    run_steps(sim, STILL, 1)
    occ = sim.occupants(0)
    assert occ["cue"].tolist() == ["alarm"] * 5 and occ["reaction"] == pytest.approx([42.0] * 5)


# --- re-routing ---------------------------------------------------------------------------------------
def test_occupants_re_route_when_their_hiding_place_locks():
    # hide-a 5 m east, exit-1 25 m east: the nearest goal is the hiding place, which locks at 2 s,
    # before a walker at 1.34 m/s gets there; it then heads on to the exit
    grid, nav = room(60, 10, inner={(4, 14): "a", (4, 59): "1"}, protected=("hide-a",))
    world = (dataclasses.replace(grid, hiding_protect_time=(2.0,)), nav)
    ends = {}
    for shut in (True, False):
        sim = make_sim(
            world, occupants=1, harm_radius=0.0, awareness=False, freeze_time=0.0, speed_sd=0.0, lock_shuts_out=shut
        )
        sim.set_occupants(0, [(2.25, 2.25)])
        assert sim.occupants(0)["goal"][0] == 1
        run_steps(sim, STILL, 30)  # 3 s: past the lock
        goal = sim.occupants(0)["goal"][0]
        run_steps(sim, STILL, 400)  # to the episode's end
        rec = sim.pop_records()[0]
        ends[shut] = (goal, rec.evacuated, rec.sheltered, rec.end_reason)
    assert ends[True] == (0, 1, 0, "nobody_left")  # re-routed to exit-1 and out
    assert ends[False] == (1, 0, 1, "nobody_left")  # the study's rule: anyone gets in


def test_a_door_that_closes_at_t_blocks_occupants_from_t_and_they_re_route():
    # two rooms joined by a closing door X (x = 10 m) and by a long way round; exit-1 in the east room
    # 'X' closes at 4 s: those who have not reached it by then take the long way (through the D door)
    inner = {(r, 20): "w" for r in range(1, 19)}
    inner.update({(4, 20): "X", (5, 20): "X", (17, 20): "D"})
    inner[(4, 59)] = "1"
    world = room(60, 20, inner=inner, close_at=4.0)
    grid, _nav = world
    xcells = grid.world_to_cell(np.array([[10.25, 2.25], [10.25, 2.75]]))
    near, far = (8.25, 2.25), (2.25, 2.25)  # 2 m and 8 m from the door: one passes before 4 s, one not
    sim = make_sim(world, occupants=2, harm_radius=0.0, awareness=False, freeze_time=0.0, speed_sd=0.0)
    sim.set_occupants(0, [near, far])
    seen_in_door_after = False
    far_max_y = 0.0
    for k in range(400):
        _, _, te, tr = sim.step(np.array([STILL]))  # the move of step k starts at k x 0.1 s
        if te[0] or tr[0]:
            break
        xy = sim.occupants(0)["xy"]
        far_max_y = max(far_max_y, xy[1, 1])
        rc = grid.world_to_cell(xy)
        if k >= 40 and any((rc == xc).all(axis=1).any() for xc in xcells):
            seen_in_door_after = True
    rec = sim.pop_records()[0]
    assert rec.evacuated == 2 and rec.end_reason == "nobody_left"
    assert not seen_in_door_after
    assert far_max_y > 8.0  # the far one went round by the north door
    near_t, far_t = rec.evacuation_times
    assert near_t < 25.0 < far_t  # 21 m straight vs about 2 x 9 m more round


def test_a_door_that_closes_at_t_blocks_the_shooter_from_t():
    inner = {(r, 20): "w" for r in range(1, 9)}
    inner.update({(4, 20): "X", (5, 20): "X", (4, 59): "1"})
    world = room(60, 10, inner=inner, close_at=4.0)
    for start_s, passes in ((0.0, True), (4.0, False)):
        sim = make_sim(world, occupants=1, harm_radius=0.0)
        sim.set_occupants(0, [(28.0, 4.0)])
        run_steps(sim, STILL, int(start_s / 0.1))
        sim.set_shooter_pose(0, 9.0, 2.5, 0.0)  # 1 m west of the door, heading east at 2 m/s
        run_steps(sim, 0, 15)
        x = float(sim._e_f[0, 0])
        assert (x > 11.5) is passes, (start_s, x)
