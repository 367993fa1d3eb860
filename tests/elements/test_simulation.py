"""Design elements judged in simulation: wing walls cut sight exposure, locked rooms protect.

The test building is a 48 x 12 m corridor plan built here in Python: a 2 m corridor along
y = 5..7 from the main entrance (west, where the shooter spawns) to one exit (east), six rooms
on each side with a 1 m door each, and the third north room (x 16..24) as hiding place
``safe-room``. Numbers come from the greedy shooter with fixed seeds, so every run of this file
sees the same episodes.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Point

from asi_design.elements.apply import apply_elements
from asi_design.plan.floorplan import MAIN_ENTRANCE, Door, ElementSpec, Exit, FloorPlan, HidingPlace, Spawn, Wall
from asi_design.plugins.manager import BUILTIN_ENTRY_POINT
from asi_design.runs.metrics import METRICS, RunContext, run_metrics
from asi_design.shooters import get_shooter
from asi_design.sim import SimConfig, Simulator, run_episodes
from asi_design.sim.config import STUDY_OCCUPANTS
from asi_design.world.build import build_world

LENGTH = 48.0
DOORS_X = tuple(4.0 + 8.0 * k for k in range(6))
ROOM = shapely.box(16.075, 7.075, 23.925, 11.85)  # the safe room's clear floor
# harm positions of sheltered occupants lie in its hiding cells, which overhang a little (from y = 7.0, the
# corridor wall's line; the corridor's clear floor ends at 6.925)
NEAR_ROOM = ROOM.buffer(0.3).intersection(shapely.box(0, 6.95, LENGTH, 12))
DELAY = 5.0
LOCK = ("lockable_room", {"hiding_place": "safe-room", "delay": DELAY})
#: Wing walls at the corridor's door junctions, alternating sides: a stub 1.2 m into the 1.85 m
#: clear corridor 2 m past every door, so no straight sight line runs down the corridor.
WING_WALLS = tuple(
    ("wing_wall", {"at": [x + 2.0, 5.0 if k % 2 else 7.0], "length": 1.2, "angle": 90.0 if k % 2 else -90.0})
    for k, x in enumerate(DOORS_X)
)


def corridor_plan(elements=()) -> FloorPlan:
    walls = [Wall(path=((0, 5), (LENGTH, 5))), Wall(path=((0, 7), (LENGTH, 7)))]
    for x in range(8, int(LENGTH), 8):
        walls += [Wall(path=((x, 0), (x, 5))), Wall(path=((x, 7), (x, 12)))]
    return FloorPlan(
        name="corridor with side rooms",
        outline=shapely.box(0, 0, LENGTH, 12),
        walls=tuple(walls),
        doors=tuple(Door(at=(x, y), width=1.0) for x in DOORS_X for y in (5, 7)),
        exits=(
            Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 6), width=1.8),
            Exit(id="exit-1", at=(LENGTH, 6), width=1.8),
        ),
        hiding_places=(HidingPlace(id="safe-room", area=ROOM),),
        shooter_spawn=Spawn(center=(1.5, 6.0), size=(2.0, 1.6)),
        occupant_count=40,
        elements=tuple(ElementSpec(kind=k, params=p) for k, p in elements),
    )


def _runs(elements, preset="default", n=40, seed=3, occupants="study"):
    # The elements' effects are measured on the study's occupants (everyone walks at 3 s, the
    # nearest goal, hiding places included): the product's occupants hide only from a shooter
    # they know of and mostly stay in their rooms, which leaves these contrasts to chance.
    extra = STUDY_OCCUPANTS if occupants == "study" else {}
    cfg = SimConfig.preset(preset, track_exposure=True, **extra)
    return run_episodes(build_world(corridor_plan(elements)), get_shooter("greedy"), n_runs=n, seed=seed, config=cfg)


# ---------------------------------------------------------------------- wing walls
def test_wing_walls_cut_the_shooters_sight_of_occupants():
    without = _runs(())
    with_walls = _runs(WING_WALLS)
    exp0 = np.array([r.exposure_s for r in without])
    exp1 = np.array([r.exposure_s for r in with_walls])
    area0 = np.array([r.visible_area_m2 for r in without])
    area1 = np.array([r.visible_area_m2 for r in with_walls])
    # measured: 25.0 -> 5.2 occupant-seconds, 15.3 -> 8.4 m2 visible (behavioural occupants); demand at least 40 % / 25 % less
    assert exp1.mean() < 0.6 * exp0.mean(), (exp0.mean(), exp1.mean())
    assert area1.mean() < 0.75 * area0.mean(), (area0.mean(), area1.mean())
    # and the difference is clear, not noise: Welch's t on the exposure well past 3
    se = math.sqrt(exp0.var(ddof=1) / exp0.size + exp1.var(ddof=1) / exp1.size)
    assert (exp0.mean() - exp1.mean()) / se > 3.0
    per_occupant = np.array([r.exposure_per_occupant_s for r in with_walls])
    assert np.allclose(per_occupant, exp1 / 40)


def test_zero_length_wing_walls_change_nothing():
    flat = tuple((k, {**p, "length": 0.0}) for k, p in WING_WALLS)
    a, b = _runs((), n=10), _runs(flat, n=10)
    assert [r.to_dict() for r in a] == [r.to_dict() for r in b]


# ---------------------------------------------------------------------- lockable rooms
@pytest.mark.parametrize("preset", ["paper", "default"])
def test_a_locked_room_protects_the_occupants_sheltered_in_it(preset):
    unlocked = _runs((), preset)
    locked = _runs((LOCK,), preset)
    # same seeds, same draws: as many people reach the room either way
    assert sum(r.reached_hiding for r in locked) > 100

    def harmed_in_room(runs, after=0.0):
        return sum(
            1
            for r in runs
            for p, t in zip(r.harm_positions, r.harm_times)
            if t >= after and NEAR_ROOM.contains(Point(p))
        )

    assert all(r.sheltered == r.reached_hiding - r.hiding_harmed["safe-room"] for r in locked)  # the only hiding place
    assert harmed_in_room(locked, after=DELAY) == 0
    assert harmed_in_room(unlocked) >= 10  # measured: 100 (paper: harm through walls), 40 (default)
    assert sum(r.reached_hiding - r.sheltered for r in unlocked) >= 10
    assert sum(r.hiding_harmed["safe-room"] for r in unlocked) == sum(r.reached_hiding - r.sheltered for r in unlocked)


def _walk_into_the_room(plan: FloorPlan, *, start_after: float) -> np.ndarray:
    """Stand still ``start_after`` seconds, then walk north through the safe room's door; the path."""
    cfg = SimConfig.preset("default", turn_rate=0.0, harm_radius=0.0, track_exposure=True)
    sim = Simulator(build_world(plan), config=cfg, n_envs=1, seed=0, max_episodes=1)
    sim.reset()
    for _ in range(int(round(start_after / cfg.dt))):
        sim.step(np.array([3]))  # turn on the spot: with turn_rate 0 nothing moves
    sim.set_shooter_pose(0, 20.0, 6.0, math.pi / 2)
    path = []
    for _ in range(30):
        sim.step(np.array([0]))  # forward
        path.append(sim.shooter_pose()[0, :2].copy())
    return np.array(path)


def test_the_shooter_cannot_enter_a_locked_room():
    locked = corridor_plan((LOCK,))
    before = _walk_into_the_room(locked, start_after=1.0)  # the door is still open
    assert ROOM.contains(Point(before[-1]))
    after = _walk_into_the_room(locked, start_after=DELAY + 0.5)
    assert not any(ROOM.contains(Point(p)) for p in after)
    assert after[:, 1].max() < 7.0  # stopped at the door, in the corridor
    unlocked_late = _walk_into_the_room(corridor_plan(), start_after=DELAY + 0.5)
    assert ROOM.contains(Point(unlocked_late[-1]))
    # and in full episodes the greedy shooter never stands in the locked room after the lock
    for r in _runs((LOCK,), "paper", n=20):
        k0 = int(math.ceil(DELAY / r.trajectory_dt))
        assert not any(ROOM.contains(Point(p)) for p in r.shooter_trajectory[k0:])


IN_ROOM = np.array([[18.0, 9.0], [20.0, 9.0], [22.0, 9.0], [19.0, 10.5], [21.0, 10.5]])
FAR_AWAY = (44.0, 2.0)  # a bystander who stays put out of reach, so the episode goes on


def _visit_the_sheltered(plan: FloorPlan, *, visit_at: float) -> list[str]:
    """Five occupants shelter in the safe room at the freeze time (3 s) while the shooter stands
    still at the entrance; at ``visit_at`` it appears inside the room for 0.5 s (paper preset:
    anyone within the harm radius is harmed). Returns the five statuses afterwards."""
    cfg = SimConfig.preset("paper", turn_rate=0.0)
    sim = Simulator(build_world(plan), config=cfg, n_envs=1, seed=0, max_episodes=1)
    sim.reset()
    room = sim.pool.worlds[0][1].goal_names.index("safe-room")
    sim.set_occupants(0, np.vstack([IN_ROOM, FAR_AWAY]), goals=np.array([room] * len(IN_ROOM) + [-1]))
    sim.set_shooter_pose(0, 1.5, 6.0, 0.0)
    for _ in range(int(round(visit_at / cfg.dt))):
        sim.step(np.array([3]))  # turn on the spot: with turn_rate 0 nothing moves
    assert list(sim.occupants(0)["status"][:5]) == ["sheltered"] * 5
    sim.set_shooter_pose(0, 20.0, 9.8, math.pi / 2)
    for _ in range(5):
        sim.step(np.array([3]))
    assert sim.alive[0]  # the bystander keeps the episode running
    return list(sim.occupants(0)["status"][:5])


def test_a_lockable_room_protects_only_once_it_is_locked():
    locked = corridor_plan((LOCK,))
    assert _visit_the_sheltered(locked, visit_at=DELAY - 1.0) == ["harmed_sheltered"] * 5  # door still open
    assert _visit_the_sheltered(locked, visit_at=DELAY + 0.5) == ["sheltered"] * 5
    # a plain protected hiding place (no lock) protects from the start, as before
    plain = corridor_plan()
    plain = dataclasses.replace(plain, hiding_places=(dataclasses.replace(plain.hiding_places[0], protected=True),))
    assert _visit_the_sheltered(plain, visit_at=DELAY - 1.0) == ["sheltered"] * 5
    assert _visit_the_sheltered(corridor_plan(), visit_at=DELAY + 0.5) == ["harmed_sheltered"] * 5


def _look_through_the_door(plan: FloorPlan, *, at: float) -> np.ndarray:
    """The centre ray (hit one-hot, miss, distance / length) of a shooter standing in the
    corridor looking north through the safe room's door at a bystander inside, at time ``at``."""
    cfg = SimConfig.preset("default", turn_rate=0.0, track_exposure=True)
    sim = Simulator(build_world(plan), config=cfg, n_envs=1, seed=0, max_episodes=1)
    sim.reset()
    sim.set_occupants(0, np.array([[20.0, 10.5], FAR_AWAY]), goals=np.array([-1, -1]))
    sim.set_shooter_pose(0, 20.0, 6.0, math.pi / 2)
    for _ in range(int(round(at / cfg.dt))):
        sim.step(np.array([3]))
    assert cfg.ray_angles_deg[0] == 0.0
    return sim.observe()[0, :5]


def test_the_shooter_sees_through_the_open_door_until_it_locks():
    locked = corridor_plan((LOCK,))
    early = _look_through_the_door(locked, at=DELAY - 1.0)
    # the occupant 4.5 m north, less its radius and the ray's: (4.5 - 0.75) / 20
    assert early[2] == 1.0 and early[4] == pytest.approx(3.75 / 20, abs=0.01)
    late = _look_through_the_door(locked, at=DELAY + 0.5)
    assert late[1] == 1.0 and late[4] < 1.5 / 20  # the locked door, an interior wall at the corridor's edge
    assert (_look_through_the_door(corridor_plan(), at=DELAY + 0.5) == early).all()  # never locked: still open
    # exposure over whole episodes: the lock cuts what the shooter sees only from the delay on
    late_lock = ("lockable_room", {"hiding_place": "safe-room", "delay": 1000.0})
    open_, never_locks = _runs((), n=10), _runs((late_lock,), n=10)
    assert [r.exposure_s for r in open_] == [r.exposure_s for r in never_locks]


# ---------------------------------------------------------------------- metrics hook
def test_sight_exposure_is_registered_as_plugin_metrics():
    (rec,) = _runs(WING_WALLS, n=1)
    plan = apply_elements(corridor_plan(WING_WALLS))
    grid, nav = build_world(plan)
    ctx = RunContext(plan=plan, grid=grid, nav=nav, config=SimConfig(track_exposure=True), record=rec)
    assert METRICS.get("exposure_s").function(ctx) == rec.exposure_s and METRICS.get("exposure_s").unit == "occupant-s"
    assert METRICS.get("exposure_per_occupant_s").function(ctx) == pytest.approx(rec.exposure_s / 40)
    assert METRICS.get("visible_area_m2").function(ctx) == rec.visible_area_m2
    assert METRICS.provider("exposure_s").name == BUILTIN_ENTRY_POINT
    row = run_metrics(ctx)
    assert row["exposure_s"] == rec.exposure_s and row["evacuated"] == rec.evacuated
    untracked = run_episodes(build_world(corridor_plan()), get_shooter("greedy"), n_runs=1, seed=0)[0]
    grid0, nav0 = build_world(corridor_plan())
    ctx0 = RunContext(plan=corridor_plan(), grid=grid0, nav=nav0, config=SimConfig(), record=untracked)
    assert math.isnan(METRICS.get("exposure_s").function(ctx0))
    assert math.isnan(METRICS.get("visible_area_m2").function(ctx0))
    row0 = run_metrics(ctx0)
    assert row0["exposure_s"] is None and row0["visible_area_m2"] is None  # stored as missing, never as 0


def test_wing_walls_keep_the_occupants_of_the_plain_corridor():
    """Common random numbers: adding elements moves only the occupants whose start they cover."""

    def starts(elements):
        sim = Simulator(build_world(corridor_plan(elements)), config=SimConfig(), n_envs=30, seed=8)
        sim.reset()
        return [sim.occupants(i) for i in range(30)], sim.shooter_pose()

    (plain, pose0), (walls, pose1) = starts(()), starts(WING_WALLS)
    same = np.mean([np.all(a["xy"] == b["xy"], axis=1).mean() for a, b in zip(plain, walls)])
    assert same > 0.97  # measured: six 1.2 m stubs cover about 1 % of the floor
    assert all(np.array_equal(a["speed"], b["speed"]) for a, b in zip(plain, walls))
    assert np.array_equal(pose0, pose1)
