"""Sight exposure (``SimConfig.track_exposure``): who and how much floor the shooter sees.

Scenes are hand-built so every number is known: occupants frozen in place, a shooter that
cannot turn (``turn_rate=0``) standing where it is put, and nobody harmed (``harm_radius=0``),
so each episode lasts exactly ``no_target_timeout`` (200 steps of 0.1 s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from asi_design.core.errors import SimulationError
from asi_design.shooters import get_shooter
from asi_design.sim import SimConfig, Simulator, run_episodes
from asi_design.world.ascii import demo_office
from tests.sim.conftest import STILL, room

FROZEN = dict(harm_radius=0.0, freeze_time=1000.0, turn_rate=0.0, no_target_timeout=20.0, track_exposure=True)


def _episode(world, pose, occupants, **overrides):
    cfg = SimConfig.preset("default", **{**FROZEN, **overrides})
    sim = Simulator(world, config=cfg, n_envs=1, seed=0, max_episodes=1)
    sim.reset()
    sim.set_shooter_pose(0, *pose)
    sim.set_occupants(0, occupants)
    while sim.alive.any():
        sim.step(np.array([STILL]))
    (rec,) = sim.pop_records()
    return rec


def test_exposure_counts_occupants_in_the_cone_in_range_and_in_sight():
    # 30 x 10 m box; an interior wall at x = 20..20.5 from y = 0.5 to 4.5.
    world = room(60, 20, inner={(r, 40): "w" for r in range(1, 9)})
    occupants = [
        (10.0, 5.0),  # straight ahead, 7 m: seen
        (15.0, 8.0),  # 14 deg left, 12.4 m: seen
        (5.0, 9.0),  # 63 deg left, 4.5 m: seen
        (4.0, 9.0),  # 76 deg left: outside the +-70 deg cone
        (2.0, 5.0),  # behind
        (26.0, 5.0),  # 23 m: beyond the 20 m range
        (22.0, 2.0),  # 19.2 m, 9 deg right, but behind the wall
    ]
    rec = _episode(world, (3.0, 5.0, 0.0), occupants)
    assert rec.steps == 200 and rec.harmed == 0
    assert rec.exposure_s == pytest.approx(3 * 200 * 0.1)
    assert rec.exposure_per_occupant_s == pytest.approx(60.0 / 7)
    # turned around, only the one behind is in view
    back = _episode(world, (3.0, 5.0, math.pi), occupants)
    assert back.exposure_s == pytest.approx(1 * 200 * 0.1)


def test_visible_area_is_the_view_cone_clipped_by_walls():
    world = room(60, 20)  # floor x 0.5..29.5, y 0.5..9.5
    x, y, h = 3.0, 5.0, math.radians(10.0)
    rec = _episode(world, (x, y, h), [(1.0, 1.0)])
    angles = np.linspace(h - math.radians(70), h + math.radians(70), 2001)
    sector = shapely.Polygon([(x, y)] + [(x + 20 * math.cos(a), y + 20 * math.sin(a)) for a in angles])
    expected = sector.intersection(shapely.box(0.5, 0.5, 29.5, 9.5)).area
    assert rec.visible_area_m2 == pytest.approx(expected, rel=0.02)
    # in a big open hall the whole cone is visible: 70 deg in radians x 20 m squared
    hall = room(100, 100)
    rec = _episode(hall, (25.0, 25.0, 0.3), [(1.0, 1.0)])
    assert rec.visible_area_m2 == pytest.approx(math.radians(70) * 400, rel=1e-6)


def test_tracking_changes_no_record_field_and_is_off_by_default():
    world = demo_office(occupants=60)
    off = run_episodes(world, get_shooter("greedy"), n_runs=12, seed=5, config=SimConfig.preset("paper"))
    on = run_episodes(
        world, get_shooter("greedy"), n_runs=12, seed=5, config=SimConfig.preset("paper", track_exposure=True)
    )
    assert all(r.exposure_s is None and r.visible_area_m2 is None for r in off)
    for a, b in zip(off, on):
        da, db = a.to_dict(), b.to_dict()
        assert {k: v for k, v in db.items() if k not in ("exposure_s", "visible_area_m2")} == {
            k: v for k, v in da.items() if k not in ("exposure_s", "visible_area_m2")
        }
    assert sum(r.exposure_s for r in on) > 0 and all(r.visible_area_m2 > 0 for r in on)


def test_serial_and_parallel_builds_measure_the_same():
    world = demo_office(occupants=40)
    cfg = SimConfig(track_exposure=True, isovist_every=3)
    a = run_episodes(world, get_shooter("greedy"), n_runs=10, seed=2, config=cfg, n_envs=3, parallel=False)
    b = run_episodes(world, get_shooter("greedy"), n_runs=10, seed=2, config=cfg, n_envs=10, parallel=True)
    assert [(r.exposure_s, r.visible_area_m2) for r in a] == [(r.exposure_s, r.visible_area_m2) for r in b]


@pytest.mark.parametrize(
    "field, value", [("isovist_every", 0), ("isovist_rays", 0), ("isovist_rays", 2.5), ("track_exposure", "yes")]
)
def test_bad_exposure_settings_are_refused(field, value):
    with pytest.raises(SimulationError, match=field):
        SimConfig(**{field: value})
