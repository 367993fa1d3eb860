"""The ``insider`` shooter: a sweep of the rooms by starting occupants per second of walking, re-planned on
sight and sound, never through a locked door.

Most worlds here are one text map (cell 0.5 m, :mod:`asi_design.world.ascii`), symmetric about x = 10.25 m:
a room either side (5.5 x 4.5 m, x < 6 and x > 14.5) of a corridor (the spawn), each behind a door in the
top metre of its wall. The shooter starts at the corridor's middle facing north (neither room favoured by
its heading), so the two rooms are equally far; occupants placed by hand in a room's bottom corner are out
of its sight (the wall hides them) and out of its hearing (more than 8 m of walking away) at the start,
and never move (a freeze longer than the incident).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from asi_design.core.errors import SimulationError
from asi_design.io.registry import load_plan
from asi_design.shooters import SHOOTERS, InsiderShooter, get_shooter
from asi_design.sim import PolicyState, SimConfig, Simulator, run_episodes
from asi_design.world.ascii import demo_office, world_from_ascii
from asi_design.world.build import build_world

ROOT = Path(__file__).resolve().parents[2]

START = (10.25, 2.25, math.pi / 2)
LEFT = [(1.25, 1.25), (1.75, 1.25), (1.25, 1.75), (1.75, 1.75), (1.25, 2.25)]  # the left room's bottom corner
RIGHT = [(19.25 - x + 1.25, y) for x, y in LEFT]  # the mirror image in the right room
FROZEN = {"freeze_time": 1000.0, "response_time": None}


def _rooms(left: str = "D", right: str = "D", *, occupants: int = 8, **kw):
    """41 x 11 cells: rooms at x 0.5-6 and 14.5-20, walls at x 6-6.5 and 14-14.5 with ``left`` / ``right``
    cells in their top metre (y 4-5), the corridor between them."""
    m = np.full((11, 41), ".", dtype="<U1")
    m[0, :] = m[-1, :] = "#"
    m[:, 0] = m[:, -1] = "#"
    for col, door in ((12, left), (28, right)):
        m[1:10, col] = "w"
        m[8:10, col] = door
    m[1:3, 19:22] = "S"
    return world_from_ascii("\n".join("".join(row) for row in m[::-1]), cell=0.5, occupants=occupants, **kw)


def _play(world, occupants, *, appear=None, time_cap=30.0, **options):
    """One episode of the insider from START against ``occupants`` who never move.

    ``appear``: ``(step, occupants)``: the occupants are replaced by these at that step (the insider
    counted the first ones at step 0). Returns the record, the shooter's pose at every step, its
    actions and how many steps it bumped into something.
    """
    config = SimConfig(**FROZEN, time_cap=time_cap)
    sim = Simulator(world, config=config, n_envs=1, seed=0, max_episodes=1)
    sim.reset()
    sim.set_shooter_pose(0, *START)
    sim.set_occupants(0, np.asarray(occupants, float))
    obs = sim.observe()
    insider = InsiderShooter(**options)
    insider.reset(1)
    bumped = config.n_rays * 5 + 1
    poses, actions, bumps = [], [], 0
    for step in range(config.cap_steps + 1):
        if appear is not None and step == appear[0]:
            sim.set_occupants(0, np.asarray(appear[1], float))
            obs = sim.observe()
        poses.append(sim.shooter_pose()[0])
        actions.append(int(insider.act(obs, sim.policy_state)[0]))
        obs, _, te, tr = sim.step(np.array([actions[-1]]))
        done = bool(te[0] or tr[0])
        bumps += int((sim.terminal_obs if done else obs)[0, bumped] > 0)
        if done:
            break
    (rec,) = sim.pop_records()
    return rec, np.array(poses), actions, bumps


def _rays_see(world, pose, occupants) -> bool:
    """Whether a ray of the shooter at ``pose`` reports one of ``occupants``."""
    config = SimConfig(**FROZEN)
    sim = Simulator(world, config=config, n_envs=1, seed=0, max_episodes=1)
    sim.reset()
    sim.set_shooter_pose(0, *pose)
    sim.set_occupants(0, np.asarray(occupants, float))
    return bool(sim.observe()[0, 2 : config.n_rays * 5 : 5].any())


def _first_room(poses) -> str:
    inside = np.flatnonzero((poses[:, 0] < 6.0) | (poses[:, 0] > 14.5))
    return "left" if poses[inside[0], 0] < 6.0 else "right"


@pytest.mark.parametrize(("n_left", "n_right"), [(3, 1), (1, 3), (1, 2)])
def test_walks_first_to_the_room_with_more_people_when_both_are_as_far(n_left, n_right):
    rec, poses, _, bumps = _play(_rooms(), LEFT[:n_left] + RIGHT[:n_right])
    more = "left" if n_left > n_right else "right"
    assert _first_room(poses) == more and bumps == 0
    # the fuller room's occupants are harmed first, then it goes on to the other room: everyone is harmed
    first = set(map(tuple, LEFT[:n_left] if more == "left" else RIGHT[:n_right]))
    assert set(rec.harm_positions[: len(first)]) == first and rec.harmed == n_left + n_right
    # the mirror image: the same times, to the step
    _, mirror, _, _ = _play(_rooms(), LEFT[:n_right] + RIGHT[:n_left])
    k = min(len(poses), len(mirror))
    assert np.allclose(mirror[:k, 0], 20.5 - poses[:k, 0], atol=1e-6) and np.allclose(mirror[:k, 1], poses[:k, 1])


def test_a_room_it_has_swept_leaves_the_plan():
    """Two people in the right room, one in the left: after the right room, the left one, then nobody is left."""
    rec, poses, _, _ = _play(_rooms(), LEFT[:1] + RIGHT[:2])
    assert _first_room(poses) == "right" and rec.harm_positions[2] == LEFT[0]
    assert rec.end_reason == "nobody_left"
    # in the right room until both there are harmed, in the left one when the third is
    k1, k2 = (int(round(t / 0.1)) - 1 for t in (rec.harm_times[1], rec.harm_times[2]))  # the step that harmed
    assert poses[k1, 0] > 12.0 and poses[k2, 0] < 8.0


def test_replans_on_sight():
    """Three people in the right room at the start; 0.1 s in, one appears ahead on the left, in view:
    the shooter turns to it at once instead of on to the right room, and harms it first."""
    newcomer = (8.5, 4.7)  # 3 m away, along the ray 47 degrees left of the heading at 0.1 s
    plain, p_poses, p_act, _ = _play(_rooms(), RIGHT[:3], hearing=0.0)
    seen, s_poses, s_act, bumps = _play(_rooms(), RIGHT[:3], appear=(1, RIGHT[:3] + [newcomer]), hearing=0.0)
    assert not _rays_see(_rooms(), s_poses[1], RIGHT[:3]) and _rays_see(_rooms(), s_poses[1], [newcomer])
    assert p_act[0] == s_act[0] == 4  # both turn right toward the right room's door at the start
    assert p_act[1] == 4 and s_act[1] in (1, 3)  # then it turns left, to the newcomer, in the step it appears
    assert plain.harm_positions[0] in set(RIGHT[:3]) and _first_room(p_poses) == "right"
    assert seen.harm_positions[0] == newcomer and bumps == 0
    k = int(round(seen.harm_times[0] / 0.1))
    assert k < 15 and (s_poses[: k + 1, 0] < 12.0).all()  # harmed within 1.5 s, before it went right
    assert set(seen.harm_positions[1:]) == set(RIGHT[:3])  # then the sweep again


def test_replans_on_what_it_hears():
    """The same newcomer behind the shooter (out of its rays, 3.6 m of walking away) is heard at the next
    listen (0.5 s) with the default hearing of 8 m, and never with hearing off."""
    newcomer = (7.0, 0.75)
    deaf, _, _, _ = _play(_rooms(), RIGHT[:3], appear=(1, RIGHT[:3] + [newcomer]), hearing=0.0)
    hears, poses, _, _ = _play(_rooms(), RIGHT[:3], appear=(1, RIGHT[:3] + [newcomer]))
    assert not _rays_see(_rooms(), poses[1], [newcomer]) and not _rays_see(_rooms(), poses[5], [newcomer])
    assert deaf.harm_positions[0] in set(RIGHT[:3])
    assert hears.harm_positions[0] == newcomer and hears.harm_times[0] < 3.0
    assert (poses[: int(round(hears.harm_times[0] / 0.1)) + 1, 0] < 12.0).all()


@pytest.mark.parametrize("lock_at", [0.0, 2.0])
def test_never_walks_through_a_locked_door(lock_at):
    """The right room holds five, behind a door locked from the start (or locking at 2 s, before the
    shooter could get there, about 2.5 s away): it goes to the one in the left room and never tries the door."""
    world = _rooms(right="L", lock_at=lock_at)
    locked = np.isfinite(world[0].lock_time)
    rec, poses, _, bumps = _play(world, LEFT[:1] + RIGHT[:5])
    rc = world[0].world_to_cell(poses[:, :2])
    assert not locked[rc[:, 0], rc[:, 1]].any() and (poses[:, 0] < 14.0).all()
    assert rec.harm_positions == (LEFT[0],) and bumps == 0
    assert rec.harm_times[0] < 8.0  # it went straight there (about 10 m of walking)
    assert rec.end_reason == "time_cap"  # the five stay out of its reach


@pytest.mark.parametrize("preset", ["default", "paper"])
def test_drawn_occupants_behind_a_locked_door_are_never_reached(preset):
    """Occupants drawn on the floor, some behind the locked door: every step of every episode, the shooter
    stands on no locked cell and beyond the wall never; it bumps into nothing."""
    world = _rooms(right="L", occupants=20)
    locked = np.isfinite(world[0].lock_time)
    cfg = SimConfig.preset(preset, time_cap=40.0)
    sim = Simulator(world, config=cfg, n_envs=4, seed=2, max_episodes=8)
    obs = sim.reset()
    insider = get_shooter("insider")
    bumped = cfg.n_rays * 5 + 1
    bumps = 0
    xs = []
    while sim.alive.any():
        pose = sim.shooter_pose()[sim.alive]
        rc = world[0].world_to_cell(pose[:, :2])
        assert not locked[rc[:, 0], rc[:, 1]].any()
        xs.append(pose[:, 0].max())
        obs, _, te, tr = sim.step(insider.act(obs, sim.policy_state))
        bumps += int((np.where((te | tr)[:, None], sim.terminal_obs, obs)[:, bumped] > 0).sum())
    recs = sim.pop_records()
    assert len(recs) == 8 and bumps == 0 and max(xs) < 14.0
    assert sum(r.harmed for r in recs) > 0
    assert all(r.end_reason != "exterior_wall" for r in recs)


def test_depends_on_nothing_but_the_episode():
    world = demo_office(cell=0.5, occupants=60)
    cfg = SimConfig(time_cap=90.0)
    wide = run_episodes(world, get_shooter("insider"), n_runs=12, seed=5, config=cfg, n_envs=12)
    narrow = run_episodes(world, get_shooter("insider"), n_runs=12, seed=5, config=cfg, n_envs=5, parallel=False)
    assert [r.to_dict() for r in narrow] == [r.to_dict() for r in wide]
    again = run_episodes(world, get_shooter("insider"), n_runs=12, seed=5, config=cfg, n_envs=12)
    assert [r.to_dict() for r in again] == [r.to_dict() for r in wide]
    assert sum(r.harmed for r in wide) > 0


def test_harms_between_greedy_and_the_oracle_on_the_office():
    """The reference office, the preset's incident cut to 2 minutes (the suite's time; the order of the
    three is the same at 5), the same 10 incidents for all three (paired)."""
    plan = load_plan(ROOT / "layouts" / "office.yaml")
    world = build_world(plan)
    cfg = SimConfig.preset("default", occupants=plan.occupant_count, response_time=120.0)
    harm = {
        s: np.array([r.harm_rate for r in run_episodes(world, get_shooter(s), n_runs=10, seed=2, config=cfg)])
        for s in ("greedy", "insider", "oracle")
    }
    assert harm["greedy"].mean() + 0.1 < harm["insider"].mean() < harm["oracle"].mean()
    assert (harm["insider"] > harm["greedy"]).sum() >= 8  # run by run


def test_is_registered_and_runs_from_the_command_line(run_cli, small_yaml):
    assert "insider" in SHOOTERS and isinstance(get_shooter("insider"), InsiderShooter)
    res = run_cli("simulate", small_yaml, "--runs", "6", "--seed", "4", "--shooter", "insider", "--json")
    assert res.code == 0, res.err
    out = json.loads(res.out)
    assert out["shooter"] == "insider" and out["runs"] == 6
    assert sum(r["harmed"] for r in out["per_run"]) > 0


def test_needs_the_simulator_state_and_checks_its_settings():
    with pytest.raises(SimulationError, match="world view"):
        InsiderShooter().act(np.zeros((2, 38), np.float32), PolicyState(np.zeros(2, np.uint64), np.zeros(2, np.int64)))
    with pytest.raises(SimulationError, match="hearing"):
        InsiderShooter(hearing=-1.0)
