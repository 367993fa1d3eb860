"""Pre-treatment covariates of runs: what a run's draws fix before the incident unfolds.

A run's outcome is partly decided before anything moves: where the shooter starts and where the
occupants stand. Numbers that depend only on those draws, and not on the design, can adjust a
comparison's estimate without biasing it (regression adjustment, control variates:
:mod:`asi_design.analysis.adjust`; measured in ``docs/variance.md``). This module computes them
from a simulator reset (no step is taken, no policy runs), so they cost a few milliseconds per
run and exist for any run index, simulated or not.

Every covariate is computed on **one world for every design** (the baseline's, no exit blocked):
then it is a function of the run's key alone, the same in every arm of a paired comparison and
identically distributed in every group of an independent one. Computed on each design's own
world it would be pre-treatment still, but not design-free: a wing wall that takes a floor cell
moves the occupant drawn there (about 0.2 occupants a run on the office), and blocking an exit
changes which exit is nearest.

The columns (:data:`COVARIATES`, then one per open exit):

- ``near_spawn``: the occupants near the shooter's start, each weighted by
  ``exp(-d / NEAR_SPAWN_M)`` with ``d`` its walking distance from the spawn area: the people the
  shooter meets first. On the office it predicts the harm rate best of the distance summaries
  tried (correlation 0.2-0.35).
- ``in_view``: occupants in line of sight of the shooter's start point (sight-blocking cells at
  the start) within the sensor's range (``SimConfig.ray_length``).
- ``exit:<id>``: occupants whose nearest open exit (entrance included) by walking distance is
  ``<id>``: those who lose their exit when ``<id>`` is blocked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import dijkstra

from asi_design.runs.variant import Variant
from asi_design.sim.config import SimConfig
from asi_design.sim.simulator import Simulator
from asi_design.world.build import build_world
from asi_design.world.grid import GOAL_HIDING, Grid, NavFields
from asi_design.world.navigation import walk_csr

__all__ = [
    "COVARIATES",
    "MEAN_FIRST_RUN",
    "NEAR_SPAWN_M",
    "CovariateMean",
    "RunCovariates",
    "covariate_mean",
    "run_covariates",
    "variant_covariates",
]

COVARIATES = ("near_spawn", "in_view")
"""The design-free covariates every world has (the ``exit:<id>`` columns follow them)."""

NEAR_SPAWN_M = 10.0
"""Length scale (m) of ``near_spawn``'s weights: 8-20 m predicted equally well on the office."""

MEAN_FIRST_RUN = 1 << 40
"""First run index of the resets :func:`covariate_mean` averages: far beyond any batch's runs,
so the known mean never reuses a draw of the runs it adjusts."""

_CHUNK = 500  # envs per reset: memory stays a few MB whatever the count


@dataclass(frozen=True, kw_only=True, eq=False)
class RunCovariates:
    """Covariates of consecutive runs of one seed.

    Attributes:
        names: column names (:data:`COVARIATES`, then ``exit:<id>`` per open exit of the world).
        values: float64 ``(runs, len(names))``.
        run_index: int64 ``(runs,)``.
        episode_key: uint64 ``(runs,)``: each run's own key, the store's and runs.csv's ``seed``
            column, to join covariates to stored rows.
    """

    names: tuple[str, ...]
    values: np.ndarray
    run_index: np.ndarray
    episode_key: np.ndarray

    def select(self, names: tuple[str, ...] | list[str] | str) -> np.ndarray:
        """The columns ``names`` as ``(runs, k)`` (one name: ``(runs, 1)``)."""
        names = (names,) if isinstance(names, str) else tuple(names)
        idx = [self.names.index(n) for n in names]
        return self.values[:, idx]


@dataclass(frozen=True, kw_only=True, eq=False)
class CovariateMean:
    """The covariates' population mean, estimated from ``n`` resets of their own run indices.

    Attributes:
        names: as :attr:`RunCovariates.names`.
        mean: float64 ``(k,)``.
        cov: float64 ``(k, k)``: the covariance of :attr:`mean` (sample covariance / ``n``), for the
            control-variate estimator's standard error.
        n: resets averaged.
    """

    names: tuple[str, ...]
    mean: np.ndarray
    cov: np.ndarray
    n: int

    def select(self, names: tuple[str, ...] | list[str] | str) -> tuple[np.ndarray, np.ndarray]:
        """``(mean, cov)`` of the columns ``names``."""
        names = (names,) if isinstance(names, str) else tuple(names)
        idx = [self.names.index(n) for n in names]
        return self.mean[idx], self.cov[np.ix_(idx, idx)]


def run_covariates(
    world: tuple[Grid, NavFields], config: SimConfig, *, seed: int, n_runs: int, first_run: int = 0
) -> RunCovariates:
    """Covariates of runs ``first_run .. first_run + n_runs - 1`` seeded ``seed`` on ``world``.

    Resets a simulator (no step, no shooter) and reads the starts; the same ``(seed, run)``
    gives the run's starts exactly as the batch drew them (``SimConfig.common_draws`` keys them
    by the run alone). Pass the baseline's world for every design (module docstring).
    """
    grid, nav = world
    spawn_dist = _spawn_distance(grid)
    exits = [g for g, kind in enumerate(nav.goal_kind) if kind != GOAL_HIDING]
    nearest_exit = np.full(grid.shape, -1, np.int64)
    if exits:
        d = nav.dist[exits]
        nearest_exit = np.where(np.isfinite(d.min(axis=0)), d.argmin(axis=0), -1)
    names = COVARIATES + tuple(f"exit:{nav.goal_names[g]}" for g in exits)
    values = np.zeros((n_runs, len(names)))
    keys = np.zeros(n_runs, np.uint64)
    for lo in range(0, n_runs, _CHUNK):
        n = min(_CHUNK, n_runs - lo)
        sim = Simulator(
            world, config=config, n_envs=n, seed=seed, max_episodes=n, first_episode=first_run + lo, record=False
        )
        sim.reset()
        keys[lo : lo + n] = sim.policy_state.episode_key
        pose = sim.shooter_pose()
        for i in range(n):
            xy = sim.occupants(i)["xy"]
            rc = grid.world_to_cell(xy)
            values[lo + i, 0] = float(np.exp(-spawn_dist[rc[:, 0], rc[:, 1]] / NEAR_SPAWN_M).sum())
            values[lo + i, 1] = float(_in_view(grid, pose[i, :2], xy, config.ray_length).sum())
            near = nearest_exit[rc[:, 0], rc[:, 1]]
            values[lo + i, 2:] = np.bincount(near[near >= 0], minlength=len(exits))[: len(exits)]
    return RunCovariates(
        names=names, values=values, run_index=np.arange(first_run, first_run + n_runs), episode_key=keys
    )


def covariate_mean(
    world: tuple[Grid, NavFields], config: SimConfig, *, n_runs: int = 4000, seed: int = 0
) -> CovariateMean:
    """The covariates' mean over ``n_runs`` resets from :data:`MEAN_FIRST_RUN` on.

    A covariate is a function of a run's draws, and every run index draws from the same
    distribution whatever the seed, so its population mean is known to any precision at the
    cost of resets (4,000 take about 2 s on the office, against 7 s for 100 simulated runs).
    That known mean is what lets a control variate narrow a *paired* difference
    (:func:`asi_design.analysis.adjust.paired_adjusted_difference`).
    """
    cov = run_covariates(world, config, seed=seed, n_runs=n_runs, first_run=MEAN_FIRST_RUN)
    x = cov.values
    c = np.atleast_2d(np.cov(x, rowvar=False)) / len(x) if len(x) > 1 else np.zeros((x.shape[1],) * 2)
    return CovariateMean(names=cov.names, mean=x.mean(axis=0), cov=c, n=len(x))


def variant_covariates(variant: Variant, *, seed: int, n_runs: int, first_run: int = 0) -> RunCovariates:
    """:func:`run_covariates` of ``variant``'s runs on its plan with no exit blocked.

    For a design that adds elements, pass the baseline's variant instead: its world is the one
    every design's covariates must come from.
    """
    world = build_world(variant.plan, cell=variant.cell)
    return run_covariates(world, variant.sim, seed=seed, n_runs=n_runs, first_run=first_run)


def _spawn_distance(grid: Grid) -> np.ndarray:
    """Walking distance (m) of every cell from the nearest walkable spawn cell; ``inf`` off the floor."""
    wg = walk_csr(grid)
    src = wg.cell_node[np.flatnonzero(grid.spawn.ravel())]
    src = src[src >= 0]
    out = np.full(grid.shape[0] * grid.shape[1], np.inf)
    if len(src):
        d = dijkstra(wg.matrix, directed=False, indices=src, min_only=True)
        out[wg.node_cell] = d
    return out.reshape(grid.shape)


def _in_view(grid: Grid, origin: np.ndarray, xy: np.ndarray, reach: float) -> np.ndarray:
    """Bool per point of ``xy``: within ``reach`` of ``origin`` with no sight-blocking cell between."""
    rel = xy - origin
    dist = np.hypot(rel[:, 0], rel[:, 1])
    out = dist <= reach
    idx = np.flatnonzero(out)
    if not len(idx):
        return out
    steps = max(2, math.ceil(reach / (0.5 * grid.cell)) + 1)
    t = np.linspace(0.0, 1.0, steps)[None, :, None]
    pts = origin[None, None, :] + t * rel[idx, None, :]
    rc = grid.world_to_cell(pts)
    r = np.clip(rc[..., 0], 0, grid.ny - 1)
    c = np.clip(rc[..., 1], 0, grid.nx - 1)
    out[idx] = ~grid.blocks_sight[r, c].any(axis=1)
    return out
