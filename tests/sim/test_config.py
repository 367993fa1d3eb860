"""``SimConfig`` presets, overrides and validation; ``EpisodeRecord`` round trip."""

from __future__ import annotations

import json
import math

import pytest

from asi_design.core.errors import SimulationError, UnknownNameError
from asi_design.shooters import get_shooter
from asi_design.sim import EpisodeRecord, SimConfig, run_episodes
from asi_design.world.ascii import demo_office


def test_presets_differ_where_the_paper_does():
    d, p = SimConfig.preset("default"), SimConfig.preset("paper")
    assert d.harm_needs_sight and not p.harm_needs_sight
    assert p.speed_sd == 0.0 and d.speed_sd == pytest.approx(0.26)
    assert (d.dt, d.harm_radius, d.freeze_time) == (0.1, 2.7, 3.0)
    # the study's episode (paper) against the product's incident (default)
    assert (p.exterior_wall_ends, p.no_target_timeout, p.response_time, p.common_draws) == (True, 20.0, None, False)
    assert (d.exterior_wall_ends, d.no_target_timeout, d.response_time, d.common_draws) == (False, None, 300.0, True)
    assert d.timeout_steps == p.timeout_steps == 200  # the observation's scale is the same in both
    assert d.obs_dim == p.obs_dim  # one model serves both presets
    assert SimConfig.preset("paper", time_cap=60.0).time_cap == 60.0


def test_bad_names_and_values_fail_narrowly():
    with pytest.raises(UnknownNameError, match="did you mean 'paper'"):
        SimConfig.preset("papr")
    with pytest.raises(UnknownNameError, match="did you mean 'harm_radius'"):
        SimConfig.preset("default", harm_radus=3.0)
    with pytest.raises(SimulationError, match="dt must be a positive"):
        SimConfig(dt=0.0)
    with pytest.raises(SimulationError, match="n_rays"):
        SimConfig(n_rays=6)
    with pytest.raises(SimulationError, match="response_time must be a positive number or null"):
        SimConfig(response_time=0.0)
    with pytest.raises(SimulationError, match="exterior_wall_ends must be true or false"):
        SimConfig(exterior_wall_ends="yes")
    with pytest.raises(TypeError):
        SimConfig(0.1)  # keyword-only


def test_config_dict_round_trip():
    cfg = SimConfig(occupants_range=(20, 80), speed_sd=0.0)
    assert SimConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg


def test_record_fields_and_round_trip():
    world = demo_office(cell=0.5, occupants=40)
    (rec,) = run_episodes(world, get_shooter("greedy"), n_runs=1, seed=5, config=SimConfig(trajectory_every=5))
    assert rec.occupants == 40
    assert rec.evacuated + rec.harmed + rec.sheltered + rec.in_building == 40
    assert rec.reached_hiding >= rec.sheltered
    assert sum(rec.hiding_sheltered.values()) == rec.sheltered
    assert sum(rec.hiding_harmed.values()) == rec.reached_hiding - rec.sheltered  # harmed where they hid
    assert len(rec.evacuation_times) == rec.evacuated and list(rec.evacuation_times) == sorted(rec.evacuation_times)
    if rec.evacuated:
        assert rec.evacuated_by(1.0) == rec.evacuation_times[-1]
        assert rec.evacuated_by(0.5) == rec.evacuation_times[math.ceil(rec.evacuated / 2) - 1]
    assert rec.harm_rate == pytest.approx(rec.harmed / 40)
    assert sum(rec.exits_used.values()) == rec.evacuated and len(rec.exits_used) == 7
    assert len(rec.shooter_trajectory) == rec.steps // 5 + 1 and rec.trajectory_dt == pytest.approx(0.5)
    assert len(rec.harm_positions) == len(rec.harm_times) == rec.harmed
    if rec.harmed:
        assert rec.time_to_first_harm == pytest.approx(min(rec.harm_times))
    d = json.loads(json.dumps(rec.to_dict()))
    assert d["harm_rate"] == rec.harm_rate
    assert EpisodeRecord.from_dict(d) == rec
    # a record stored before the four outcomes ("sheltered" = reached, "sheltered_safe") still reads
    old = {k: v for k, v in d.items() if k not in ("in_building", "reached_hiding")}
    old["sheltered"], old["sheltered_safe"] = rec.reached_hiding, rec.sheltered
    assert EpisodeRecord.from_dict(old).sheltered == rec.sheltered
    assert EpisodeRecord.from_dict(old).in_building == rec.in_building


def test_occupant_count_can_be_randomised_per_episode():
    world = demo_office(cell=0.5)
    recs = run_episodes(
        world, get_shooter("random"), n_runs=12, seed=0, config=SimConfig(occupants_range=(5, 50), time_cap=5.0)
    )
    counts = {r.occupants for r in recs}
    assert len(counts) > 3 and min(counts) >= 5 and max(counts) <= 50
