"""Stairs in the simulator: egress from three storeys against the SFPE hydraulic hand calculation.

The building (``tests/_buildings.py``): three storeys of 100 occupants, two stairs, exits only on
the ground floor; nobody shoots and everyone starts at once (awareness off, no freeze), as in the
door-capacity acceptance case (``test_congestion.py``). docs/occupants.md, "Stairs", writes the
hand calculation out; :func:`hand_calculation` is that text in code.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from asi_design.plan.building import compose
from asi_design.shooters import get_shooter
from asi_design.sim.config import SimConfig
from asi_design.sim.simulator import run_episodes
from asi_design.world.build import build_world
from tests._buildings import three_storeys

RUNS = 6
CFG = SimConfig.preset("default", awareness=False, freeze_time=0.0, time_cap=900)
SFPE_A, SFPE_PEAK = 0.266, 1.88  # the hydraulic model's density constant and the density of peak flow


def _egress(width: float):
    grid, nav = build_world(compose(three_storeys(width=width)))
    recs = run_episodes((grid, nav), get_shooter("none"), n_runs=RUNS, seed=0, config=CFG, trajectories=RUNS)
    return grid, nav, recs


@pytest.fixture(scope="module")
def wide():
    return _egress(1.8)


@pytest.fixture(scope="module")
def narrow():
    return _egress(0.9)


def hand_calculation(grid, nav, width: float, cfg: SimConfig = CFG) -> float:
    """The last person out, by the SFPE hydraulic method (docs/occupants.md, "Stairs").

    Each stair serves half the building; its flight from storey 1 to the ground carries the
    upper storeys' half, ``N = 2 x 100 / 2``, at its capacity ``Fc = stair_flow x (width - 2
    stair_boundary)`` from the start (storey 1's people reach it at once, storey 2's arrive
    before they are missed). The last of them then walks the flight at the speed of peak flow,
    ``S = k (1 - 0.266 x 1.88)`` with ``k = stair_speed / 0.85``, and from its foot to the exit at
    ``occupant_speed``.
    """
    n = 2 * 100 / 2
    fc = cfg.stair_flow * (width - 2 * cfg.stair_boundary)
    k = cfg.stair_speed / 0.85
    s = k * (1 - SFPE_A * SFPE_PEAK)
    flight = grid.flight_names.index("west:0-1")
    length = compose(three_storeys(width=width)).flights[flight].length
    feet = np.flatnonzero((grid.link.ravel() >= 0) & (grid.level_id.ravel() == 0))
    walk = float(nav.dist.reshape(len(nav.goal_names), -1)[:, feet].min(axis=0).mean())
    return n / fc + length / s + walk / cfg.occupant_speed


def _last_out(recs) -> np.ndarray:
    return np.array([max(r.evacuation_times) for r in recs])


@pytest.mark.parametrize("which", ["wide", "narrow"])
def test_the_last_person_out_is_within_15_percent_of_the_hand_calculation(which, request):
    grid, nav, recs = request.getfixturevalue(which)
    width = 1.8 if which == "wide" else 0.9
    assert all(r.evacuated == 300 and r.end_reason == "nobody_left" for r in recs)
    expected = hand_calculation(grid, nav, width)
    got = float(_last_out(recs).mean())
    assert abs(got - expected) / expected < 0.15, (got, expected)


def test_halving_the_stair_width_lengthens_the_evacuation_as_calculated(wide, narrow):
    ratio_sim = _last_out(narrow[2]).mean() / _last_out(wide[2]).mean()
    ratio_hand = hand_calculation(narrow[0], narrow[1], 0.9) / hand_calculation(wide[0], wide[1], 1.8)
    assert ratio_hand > 2.0  # the capacity halves and more (the boundary layers stay)
    assert abs(ratio_sim - ratio_hand) / ratio_hand < 0.15, (ratio_sim, ratio_hand)


def _flight_entries(grid, rec) -> dict[str, np.ndarray]:
    """Per flight, the times occupants first stand on it (s), sorted."""
    tr = rec.occupant_trajectory
    rc = grid.world_to_cell(np.stack([tr.x, tr.y], -1))
    rc = np.clip(rc, 0, [grid.ny - 1, grid.nx - 1])
    on = grid.flight_id[rc[..., 0], rc[..., 1]]
    out = {}
    for f, name in enumerate(grid.flight_names):
        inside = on == f
        has = inside.any(axis=0)
        out[name] = np.sort(np.argmax(inside, axis=0)[has] * tr.frame_dt)
    return out


@pytest.mark.parametrize("which", ["wide", "narrow"])
def test_no_stair_passes_more_than_its_capacity_in_any_5_second_window(which, request):
    grid, _nav, recs = request.getfixturevalue(which)
    width = 1.8 if which == "wide" else 0.9
    fc = CFG.stair_flow * (width - 2 * CFG.stair_boundary)
    allowed = math.floor(5.0 * fc) + 1  # one passage every 1 / Fc s: floor(5 Fc) + 1 can start in 5 s
    busiest = 0
    for rec in recs:
        for name, t in _flight_entries(grid, rec).items():
            assert len(t) > 0, name
            counts = np.searchsorted(t, t + 5.0, side="left") - np.arange(len(t))
            busiest = max(busiest, int(counts.max()))
    assert busiest <= allowed, (busiest, allowed)
    assert busiest >= allowed - 1  # the stairs are the bottleneck: they run at capacity


def test_every_storey_starts_with_its_own_occupants_and_nobody_on_a_stair(wide):
    grid, _nav, recs = wide
    for rec in recs:
        tr = rec.occupant_trajectory
        rc = grid.world_to_cell(np.stack([tr.x[0], tr.y[0]], -1))
        assert (grid.flight_id[rc[:, 0], rc[:, 1]] < 0).all()
        assert np.bincount(grid.level_id[rc[:, 0], rc[:, 1]], minlength=3).tolist() == [100, 100, 100]


def test_the_upper_storeys_leave_by_the_stairs(wide):
    grid, _nav, recs = wide
    for rec in recs:
        entries = _flight_entries(grid, rec)
        assert len(entries["west:1-2"]) + len(entries["east:1-2"]) == 100  # storey 2 takes the flights to 1
        assert len(entries["west:0-1"]) + len(entries["east:0-1"]) == 200  # and both storeys down to the ground


# ---------------------------------------------------------------------- sound through the slabs
def _heard_across(listeners: list[tuple[int, float, float]], **over) -> list[str]:
    """A shot at (15, 2.5) on the ground floor (its victim beside the shooter); listeners as
    ``(storey, x, y)`` in the building's coordinates. Which hear it in the next step?"""
    from tests.sim.conftest import STILL, make_sim, run_steps

    plan = compose(three_storeys())
    world = build_world(plan)
    where = [(x + plan.levels[k].offset[0], y) for k, x, y in listeners]
    sim = make_sim(
        world,
        occupants=1 + len(where),
        study_occupants=False,
        **{"premove_sigma": 0.0, "speed_sd": 0.0, "alarm_delay": None, **over},
    )
    sim.set_shooter_pose(0, 15.0, 2.5, 0.0)
    sim.set_occupants(0, [(16.0, 2.5), *where])
    run_steps(sim, STILL, 2)
    occ = sim.occupants(0)
    assert occ["status"][0] == "harmed"
    return occ["cue"][1:].tolist()


def test_a_shot_is_heard_through_one_slab_and_not_through_two():
    # 160 dB - 60 dB threshold - 20 log10(r) - 50 dB per slab: one storey up, 5 m and 25 m across
    # (r = 6.1 and 25.2 m: margins +34 and +22 dB) hear it; two storeys up, right above (r = 7.0 m,
    # margin -17 dB) or 10 m across, do not
    cues = _heard_across([(1, 15.0, 7.5), (1, 15.0, 17.5), (2, 15.0, 2.5), (2, 15.0, 12.5)])
    assert cues == ["sound", "sound", "none", "none"]
    assert _heard_across([(2, 15.0, 2.5)], slab_loss_db=20.0) == ["sound"]  # a lighter floor: -17 + 60 dB


def test_walls_decide_on_the_shooters_storey_and_slabs_across_storeys():
    # walls so thick that no shot crosses one: the ground floor's enclosure (behind its wall)
    # hears nothing, the storey above (one slab, its walls not counted) still does
    assert _heard_across([(0, 2.0, 10.0), (1, 15.0, 7.5)], wall_loss_db=200.0) == ["none", "sound"]


def test_outcomes_by_storey_of_origin_add_up_to_the_runs(wide):
    _grid, _nav, recs = wide
    for rec in recs:
        so = rec.storey_outcomes
        assert list(so) == ["0", "1", "2"]
        assert [sum(v.values()) for v in so.values()] == [100, 100, 100]
        assert sum(v["evacuated"] for v in so.values()) == rec.evacuated == 300
        d = rec.to_dict()
        assert d["storey_outcomes"] == so and type(rec).from_dict(d).storey_outcomes == so


def test_the_oracle_climbs_to_the_people_and_greedy_cannot_see_the_stairs():
    """Everyone on storey 1: the oracle plans through the stairs (and harms); greedy, which sees
    only its rays, stays on the ground floor (its observation holds no stair)."""
    b = three_storeys(width=1.2, occupants=0)
    storeys = list(b.storeys)
    storeys[1] = dataclasses.replace(storeys[1], plan=storeys[1].plan.replace(occupant_count=30))
    grid, nav = build_world(compose(dataclasses.replace(b, storeys=tuple(storeys))))
    cfg = SimConfig.preset("default", time_cap=120)
    for name, climbs in (("oracle", True), ("greedy", False)):
        recs = run_episodes((grid, nav), get_shooter(name), n_runs=3, seed=0, config=cfg)
        for rec in recs:
            rc = grid.world_to_cell(np.asarray(rec.shooter_trajectory))
            levels = set(grid.level_id[rc[:, 0], rc[:, 1]].tolist()) - {-1}
            assert (1 in levels) is climbs, (name, levels)
            assert (rec.storey_outcomes["1"]["harmed"] > 0) is climbs
