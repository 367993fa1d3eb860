"""The ``oracle`` shooter: shortest walkable paths to the nearest harmable occupant, never through walls.

Worlds are text maps (cell 0.5 m, :mod:`asi_design.world.ascii`) with occupants placed by hand who
never move (a freeze longer than the incident), so the fastest possible harm is known: the
shooter must walk to some cell within the harm radius of the occupant with a clear line of sight,
at 2 m/s. The bound is computed here independently of the oracle (scipy's Dijkstra on the
shooter grid, sight by sampling the segment).

Tolerances: the oracle walks straight lines between path cells (any angle), so it may beat the
8-connected grid distance by up to 1 - 1 / 1.0824 (7.6 %, the octile detour at 22.5 degrees),
and the bound measures from cell centres, which are up to half a cell diagonal (0.35 m, 0.18 s)
from where the shooter can actually stand: hence ``>= 0.92 * bound - 0.2 s``. Above the bound it
may lose the time to turn to its first heading (turn rate 120 deg/s) and, for turns on the way,
half a second (a 90-degree turn at a door costs 0.75 s on the spot, less when turned while moving).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from asi_design.core.errors import SimulationError
from asi_design.shooters import OracleShooter, get_shooter
from asi_design.sim import PolicyState, SimConfig, Simulator, run_episodes
from asi_design.sim.config import STUDY_OCCUPANTS
from asi_design.world.ascii import demo_office, world_from_ascii

SPEED = 2.0
RADIUS = 2.7
TURN = 120.0  # deg/s


def _box(width: int, height: int, inner=(), **kw):
    m = np.full((height, width), ".", dtype="<U1")
    m[0, :] = m[-1, :] = "#"
    m[:, 0] = m[:, -1] = "#"
    m[1:3, 1:3] = "S"
    for (r, c), ch in inner:
        m[r, c] = ch
    return world_from_ascii("\n".join("".join(row) for row in m[::-1]), cell=0.5, occupants=2, **kw)


def _walled(door: str = "."):
    """60 x 12 cells (30 x 6 m), an interior wall at x = 20 m with a door in its top metre (rows 9-10)."""
    return _box(
        60, 12, [((r, 40), door if r in (9, 10) else "w") for r in range(1, 11)], lock_at=2.0 if door == "L" else 0.0
    )


def _geodesic(grid, xy) -> np.ndarray:
    """Metres from ``xy``'s cell to every cell, 8-connected without corner cutting on the shooter grid."""
    walk = ~grid.blocks_shooter
    ny, nx = walk.shape
    idx = np.arange(ny * nx).reshape(ny, nx)
    rows, cols, w = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        r0, r1, c0, c1 = max(0, -dr), ny - max(0, dr), max(0, -dc), nx - max(0, dc)
        a = walk[r0:r1, c0:c1] & walk[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        if dr and dc:
            a &= walk[r0 + dr : r1 + dr, c0:c1] & walk[r0:r1, c0 + dc : c1 + dc]
        s, d = idx[r0:r1, c0:c1][a], idx[r0 + dr : r1 + dr, c0 + dc : c1 + dc][a]
        rows += [s, d]
        cols += [d, s]
        w.append(np.full(2 * s.size, math.hypot(dr, dc)))
    g = coo_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(ny * nx,) * 2).tocsr()
    r, c = grid.world_to_cell(np.asarray(xy, float))
    return dijkstra(g, indices=int(r * nx + c)).reshape(ny, nx) * grid.cell


def _fastest_harm(grid, start, occupant) -> float:
    """Seconds to the nearest cell (by walking) within the harm radius of ``occupant`` and in its sight."""
    geo = _geodesic(grid, start)
    best = math.inf
    for i, j in zip(*np.nonzero(np.isfinite(geo))):
        c = grid.cell_to_world(np.array([i, j]))
        if math.dist(c, occupant) > RADIUS:
            continue
        seg = grid.world_to_cell(c + np.linspace(0, 1, 100)[:, None] * (np.asarray(occupant) - c))
        if not grid.blocks_sight[seg[:, 0], seg[:, 1]].any():
            best = min(best, geo[i, j])
    return best / SPEED


def _chase(world, start, heading, occupants, **cfg):
    """One episode of the oracle from a set pose against occupants who never move; returns
    the record and how many steps the shooter bumped into something."""
    config = SimConfig(freeze_time=1000.0, response_time=None, time_cap=60.0, **cfg)
    sim = Simulator(world, config=config, n_envs=1, seed=0, max_episodes=1)
    sim.reset()
    sim.set_shooter_pose(0, *start, heading)
    sim.set_occupants(0, np.asarray(occupants, float))
    obs = sim.observe()
    oracle = OracleShooter()
    oracle.reset(1)
    bumped = config.n_rays * 5 + 1  # the observation's "bumped last step" value
    bumps = 0
    for _ in range(config.cap_steps + 1):
        obs, _, te, tr = sim.step(oracle.act(obs, sim.policy_state))
        done = bool(te[0] or tr[0])
        bumps += int((sim.terminal_obs if done else obs)[0, bumped] > 0)
        if done:
            break
    (rec,) = sim.pop_records()
    return rec, bumps


@pytest.mark.parametrize("heading", [0.0, math.pi / 2, math.pi])
def test_reaches_a_visible_occupant_by_the_straight_path(heading):
    world = _box(60, 12)
    start, occ = (2.25, 3.25), (25.25, 3.25)
    rec, bumps = _chase(world, start, heading, [occ])
    bound = _fastest_harm(world[0], start, occ)
    assert bound == pytest.approx((23.0 - RADIUS) / SPEED, abs=0.2)  # straight down the room
    assert rec.harm_positions == (occ,) and bumps == 0
    turn = abs(heading) / math.radians(TURN)  # the occupant lies due east
    assert 0.92 * bound - 0.2 <= rec.harm_times[0] <= bound + turn + 0.3


def test_reaches_a_hidden_occupant_through_the_door_before_a_farther_visible_one():
    world = _walled()
    start, hidden, visible = (15.25, 1.25), (21.25, 1.25), (2.25, 1.25)
    rec, bumps = _chase(world, start, 0.0, [hidden, visible])
    t_hidden = _fastest_harm(world[0], start, hidden)
    t_visible = _fastest_harm(world[0], start, visible)
    assert t_hidden < t_visible  # 6 m away behind the wall, yet nearer by walking than the one in sight
    assert rec.harm_positions[0] == hidden and rec.harmed == 2 and bumps == 0
    assert 0.92 * t_hidden - 0.2 <= rec.harm_times[0] <= t_hidden + 0.5
    # the path it walked: no longer than the grid's shortest walk to where it stood when it harmed
    traj = np.array(rec.shooter_trajectory)
    k = int(round(rec.harm_times[0] / rec.trajectory_dt))
    walked = np.linalg.norm(np.diff(traj[: k + 1], axis=0), axis=1).sum()
    geo = _geodesic(world[0], start)
    r, c = world[0].world_to_cell(traj[k])
    assert walked <= geo[r, c] + 0.5 and walked >= 0.92 * geo[r, c] - 0.5


def test_a_door_that_locks_before_it_gets_there_is_a_wall():
    world = _walled(door="L")  # locks at 2 s; the door is 3 s away
    start, hidden, visible = (15.25, 1.25), (21.25, 1.25), (2.25, 1.25)
    rec, bumps = _chase(world, start, 0.0, [hidden, visible])
    assert rec.harm_positions == (visible,) and bumps == 0
    t_visible = _fastest_harm(world[0], start, visible)
    assert 0.92 * t_visible - 0.2 <= rec.harm_times[0] <= t_visible + math.pi / math.radians(TURN) + 0.3
    assert rec.end_reason == "time_cap"  # the one behind the locked door stays harmable but out of reach


@pytest.mark.parametrize("preset", ["default", "paper"])
def test_never_walks_through_walls_nor_bumps(preset):
    world = demo_office(cell=0.5, occupants=40)
    grid = world[0]
    cfg = SimConfig.preset(preset, time_cap=60.0)
    sim = Simulator(world, config=cfg, n_envs=6, seed=3, max_episodes=12)
    obs = sim.reset()
    oracle = get_shooter("oracle")
    bumped = cfg.n_rays * 5 + 1
    bumps = 0
    while sim.alive.any():
        obs, _, te, tr = sim.step(oracle.act(obs, sim.policy_state))
        done = te | tr
        bumps += int((np.where(done[:, None], sim.terminal_obs, obs)[:, bumped] > 0).sum())
    recs = sim.pop_records()
    assert len(recs) == 12 and bumps == 0
    assert all(r.end_reason != "exterior_wall" for r in recs)
    for r in recs:
        rc = grid.world_to_cell(np.array(r.shooter_trajectory))
        assert not grid.blocks_shooter[rc[:, 0], rc[:, 1]].any()
        step = np.abs(np.diff(rc, axis=0))
        diag = (step == 1).all(axis=1)
        assert step.max() <= 1
        a, b = rc[:-1][diag], rc[1:][diag]  # a diagonal step needs both cells beside the corner free
        assert not (grid.blocks_shooter[a[:, 0], b[:, 1]] | grid.blocks_shooter[b[:, 0], a[:, 1]]).any()


def test_harms_more_than_greedy_and_depends_on_nothing_but_the_episode():
    world = demo_office(cell=0.5, occupants=60)
    # The study's occupants (moving after 3 s, whoever is near): in this small office the behavioural
    # ones see the shooter and are out before any pursuit matters (both shooters harm ~15 %); the
    # CLI test (tests/cli/test_simulate.py) checks the oracle against greedy under the default rules.
    cfg = SimConfig(time_cap=120.0, **STUDY_OCCUPANTS)
    oracle = run_episodes(world, get_shooter("oracle"), n_runs=12, seed=5, config=cfg, n_envs=12)
    greedy = run_episodes(world, get_shooter("greedy"), n_runs=12, seed=5, config=cfg, n_envs=12)
    diff = np.array([o.harm_rate - g.harm_rate for o, g in zip(oracle, greedy)])  # the same incidents, paired
    assert diff.mean() > 0.05 and (diff > 0).sum() >= 9
    narrow = run_episodes(world, get_shooter("oracle"), n_runs=12, seed=5, config=cfg, n_envs=5, parallel=False)
    assert [r.to_dict() for r in narrow] == [r.to_dict() for r in oracle]


def test_needs_the_simulator_state_and_checks_its_settings():
    with pytest.raises(SimulationError, match="whole simulator state"):
        OracleShooter().act(np.zeros((2, 38), np.float32), PolicyState(np.zeros(2, np.uint64), np.zeros(2, np.int64)))
    with pytest.raises(SimulationError, match="replan_every"):
        OracleShooter(replan_every=0)


def test_the_world_view_cannot_be_written_and_says_who_can_be_harmed():
    world = _box(20, 8, [((5, 10), "a")], protected=("hide-a",))
    sim = Simulator(world, config=SimConfig(freeze_time=1000.0), n_envs=1, seed=0)
    sim.reset()
    view = sim.policy_state.world
    with pytest.raises(ValueError):
        view.occupant_x[0, 0] = 1.0
    sim.set_occupants(0, np.array([[2.25, 2.25], [5.25, 2.75]]))
    assert view.harmable()[0, :2].tolist() == [True, True]
    sim._ost[0, 1] = 1  # sheltered in the protected place: out of the harm rule's reach
    sim._ogoal[0, 1] = list(world[1].goal_names).index("hide-a")
    assert view.harmable()[0, :2].tolist() == [True, False]
