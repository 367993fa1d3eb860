"""run_episodes reports its progress in runs as the incident advances, and that changes no number."""

from __future__ import annotations

from asi_design.shooters import get_shooter
from asi_design.sim import SimConfig, run_episodes
from asi_design.world.build import build_world


def test_progress_comes_at_least_every_ten_runs_and_changes_nothing(small_plan):
    world = build_world(small_plan)
    cfg = SimConfig(time_cap=60.0)
    seen: list[float] = []
    with_progress = run_episodes(world, get_shooter("greedy"), n_runs=40, seed=5, config=cfg, progress=seen.append)
    without = run_episodes(world, get_shooter("greedy"), n_runs=40, seed=5, config=cfg)
    assert [r.to_dict() for r in with_progress] == [r.to_dict() for r in without]
    assert len(seen) >= 10
    assert seen == sorted(seen) and seen[0] >= 0.0 and seen[-1] <= 40.0
    steps = [b - a for a, b in zip([0.0, *seen], [*seen, 40.0])]
    assert max(steps) <= 10.0, steps  # never more than ten runs between two reports (or the end)
