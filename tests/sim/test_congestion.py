"""Congestion: Weidmann's speed-density relation and door capacity (docs/occupants.md).

The acceptance case of issue 15: 100 people in one 30 m x 20 m room whose only way out is a 1 m
door. Free-flowing, they would all be out in about 40 s; through a door that passes 1.9
persons/s, the last cannot be out before 100 / 1.9 = 53 s, and the bottleneck experiments and
JuPedSim's models put it at 45-55 s; the SFPE design value (1.3 persons/s per metre of
effective width, 0.7 m of a 1 m door) would give about 110 s. The default follows the
bottleneck experiments (``DOOR_FLOW`` 1.9): the tool predicts what people do, and the SFPE
figure is a design value with a safety margin (docs/occupants.md); it measures 109.9 s here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from asi_design.shooters import get_shooter
from asi_design.sim import SimConfig, run_episodes
from tests.sim.conftest import STILL, make_sim, room

# nobody shoots, everybody starts at once: congestion alone sets the times
EGRESS = dict(awareness=False, freeze_time=0.0, shooter_present=False)


def _one_door_room():
    """30 x 20 m, exterior walls, one 1 m exit (two 0.5 m cells) in the middle of the east wall."""
    return room(60, 40, inner={(19, 59): "1", (20, 59): "1"}, occupants=100)


def _last_out(cfg: SimConfig, runs: int = 20) -> tuple[np.ndarray, list]:
    recs = run_episodes(_one_door_room(), get_shooter("none"), n_runs=runs, seed=1, config=cfg)
    assert all(r.evacuated == 100 and r.end_reason == "nobody_left" for r in recs)
    return np.array([r.evacuated_by(1.0) for r in recs]), recs


# The band the simulator gives this room, measured with this test's own configuration over seeds
# 0-199 (20 runs each, 4,000 evacuations): the last person out at 52.4-64.0 s (mean 54.3 s, SD
# 0.95 s); the mean of one seed's 20 runs at 53.9-55.0 s. The window's floor is the door itself:
# 99 people after the first cannot pass a 1.9 persons/s door in under 99 / 1.9 = 52.1 s, so a
# time below 52.0 s means the capacity leaks. Its ceiling is the slowest of the 4,000 plus 1 s
# (about one SD). The mean's window is the measured seed-to-seed range widened by 0.4 s on each
# side, about two SDs of a 20-run mean (0.21 s). Checked at seed 1: a door 5 % slower (1.805
# persons/s) gives a mean of 56.7 s instead of 54.1 s and fails, one 5 % faster (2.0) a first
# "last out" at 50.9 s and fails, where the old 45-110 s window let anything from a free walk to
# the SFPE design value (109.9 s) pass.
LAST_OUT_S = (52.0, 65.0)
MEAN_LAST_OUT_S = (53.5, 55.4)


def test_hundred_people_through_one_metre_door_take_about_54_s():
    last, recs = _last_out(SimConfig.preset("default", **EGRESS))
    assert LAST_OUT_S[0] <= last.min() and last.max() <= LAST_OUT_S[1], (last.min(), last.max())
    assert MEAN_LAST_OUT_S[0] <= last.mean() <= MEAN_LAST_OUT_S[1], last.mean()
    # the door, not the walk, sets the time: without its capacity they are out far sooner
    free, _ = _last_out(SimConfig.preset("default", **EGRESS, door_flow=None))
    assert free.mean() < last.mean() - 10.0, (free.mean(), last.mean())
    # and the flow never beats the door's capacity: 1.9 persons/s through 1 m
    for r in recs:
        t = np.array(r.evacuation_times)
        for t0 in np.arange(0.0, t.max(), 1.0):
            n = int(((t > t0) & (t <= t0 + 5.0)).sum())
            assert n <= math.ceil(1.9 * 5.0) + 1, (t0, n)
    # a queue forms: over the middle of the evacuation the door runs close to capacity
    t = np.array(recs[0].evacuation_times)
    flow = (90 - 10) / (t[89] - t[9])
    assert 1.5 <= flow <= 1.9 + 1e-9, flow


def test_a_narrower_capacity_slows_the_evacuation_in_proportion():
    fast, _ = _last_out(SimConfig.preset("default", **EGRESS), runs=6)
    slow, _ = _last_out(SimConfig.preset("default", **EGRESS, door_flow=0.95), runs=6)
    # half the capacity: the queue takes about twice as long (walking to the door is shared)
    assert 1.7 <= slow.mean() / fast.mean() <= 2.1, (fast.mean(), slow.mean())


def _weidmann(rho: float) -> float:
    """Weidmann 1993: v / v0 = 1 - exp(-1.913 (1/rho - 1/5.4)), floored at min_speed_factor 0.05."""
    if rho <= 0:
        return 1.0
    return max(0.05, 1.0 - math.exp(-1.913 * (1.0 / rho - 1.0 / 5.4))) if 1 / rho > 1 / 5.4 else 0.05


@pytest.mark.parametrize("others", [0, 2, 4, 7, 10, 14])
def test_speed_falls_with_the_density_ahead_along_weidmanns_curve(others):
    # one walker heading east along a free row; ``others`` people stand one cell ahead of the
    # cell it is heading for, inside its 1.5 m x 1.5 m window (2.25 m2 of floor)
    world = _one_door_room()
    cfg = dict(EGRESS, speed_sd=0.0)
    sim = make_sim(world, study_occupants=False, occupants=1 + others, **cfg)
    sim.set_occupants(0, [(10.25, 10.25)] + [(11.25, 10.25)] * others)
    sim.step(np.array([STILL]))
    moved = sim.occupants(0)["xy"][0] - (10.25, 10.25)
    assert moved[1] == pytest.approx(0.0, abs=1e-9)
    assert moved[0] == pytest.approx(1.34 * 0.1 * _weidmann(others / 2.25), abs=2e-6)


def test_density_speed_off_keeps_the_free_speed():
    sim = make_sim(_one_door_room(), study_occupants=False, occupants=11, **EGRESS, speed_sd=0.0, density_speed=False)
    sim.set_occupants(0, [(10.25, 10.25)] + [(11.25, 10.25)] * 10)
    sim.step(np.array([STILL]))
    assert sim.occupants(0)["xy"][0, 0] - 10.25 == pytest.approx(0.134, rel=1e-5)
