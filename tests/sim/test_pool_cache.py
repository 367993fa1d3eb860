"""Simulators on the same world share its layout pool: a second one plays exactly as a fresh one."""

from __future__ import annotations

import copy

from asi_design.io.registry import load_plan
from asi_design.plan.floorplan import ElementSpec
from asi_design.shooters import get_shooter
from asi_design.sim import SimConfig, run_episodes
from asi_design.sim import simulator as sim_mod
from asi_design.world.build import build_world
from tests.io.test_usd_results import ROOT


def test_a_shared_pool_plays_as_a_fresh_one_after_runs_with_locks_and_harm():
    plan = load_plan(ROOT / "layouts" / "office.yaml")
    plan = plan.replace(elements=(ElementSpec(kind="lockable_room", params={"hiding_place": "hide-3", "delay": 10}),))
    world = build_world(plan)
    cfg = SimConfig(time_cap=120.0)
    first = run_episodes(world, get_shooter("greedy"), n_runs=6, seed=3, config=cfg)
    assert sum(r.harmed for r in first) > 0  # the runs shot at people and locked the room
    key = (id(world),)
    assert key in sim_mod._POOLS  # the pool is kept for the next simulator on this world
    again = run_episodes(world, get_shooter("greedy"), n_runs=6, seed=3, config=cfg, first_run=0)
    fresh_world = copy.deepcopy(world)  # another object: a pool built anew
    fresh = run_episodes(fresh_world, get_shooter("greedy"), n_runs=6, seed=3, config=cfg)
    assert again == first == fresh
    assert sim_mod._pool([world]) is sim_mod._pool([world]) and sim_mod._pool([fresh_world]) is not sim_mod._pool(
        [world]
    )
