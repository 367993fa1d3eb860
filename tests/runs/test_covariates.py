"""Pre-treatment covariates: the runs' own keys, no dependence on batching or blocked exits."""

from __future__ import annotations

import numpy as np
import pytest

from asi_design.runs.covariates import COVARIATES, MEAN_FIRST_RUN, covariate_mean, run_covariates, variant_covariates
from asi_design.runs.variant import make_variant
from asi_design.shooters.registry import get_shooter
from asi_design.sim.config import SimConfig
from asi_design.sim.simulator import run_episodes
from asi_design.world.build import build_world

CFG = SimConfig(occupants=12, time_cap=10.0)


@pytest.fixture
def world(small_plan):
    return build_world(small_plan)


def test_columns_and_keys_are_the_runs_own(world):
    cov = run_covariates(world, CFG, seed=3, n_runs=6, first_run=4)
    assert cov.names[:2] == COVARIATES
    assert cov.names[2:] == ("exit:entrance", "exit:exit-1")
    assert cov.values.shape == (6, 4)
    assert cov.run_index.tolist() == list(range(4, 10))
    recs = run_episodes(world, get_shooter("random"), n_runs=6, seed=3, config=CFG, first_run=4)
    assert cov.episode_key.tolist() == [r.episode_key for r in recs]
    # every occupant has a nearest exit on this floor; none is in view beyond the sensor's reach
    assert (cov.select(["exit:entrance", "exit:exit-1"]).sum(axis=1) == 12).all()
    assert ((cov.select("in_view") >= 0) & (cov.select("in_view") <= 12)).all()
    assert (cov.select("near_spawn") > 0).all()
    blind = run_covariates(world, CFG.replace(ray_length=0.01), seed=3, n_runs=6, first_run=4)
    assert (blind.select("in_view") == 0).all()


def test_a_run_has_the_same_covariates_however_the_runs_are_cut(world):
    whole = run_covariates(world, CFG, seed=1, n_runs=8)
    part = run_covariates(world, CFG, seed=1, n_runs=3, first_run=5)
    np.testing.assert_array_equal(whole.values[5:], part.values)


def test_blocking_an_exit_moves_nobody(small_plan):
    """Blocked exits change no start: the exits study's covariates are design-free on any world."""
    v_open = make_variant(small_plan, name="open", sim={"occupants": 12})
    v_shut = make_variant(small_plan, name="shut", blocked=["exit-1"], sim={"occupants": 12})
    a = run_covariates(build_world(v_open.plan), v_open.sim, seed=2, n_runs=5)
    b = run_covariates(build_world(v_shut.plan, blocked_exits=v_shut.blocked_exits), v_shut.sim, seed=2, n_runs=5)
    np.testing.assert_array_equal(a.select(COVARIATES), b.select(COVARIATES))
    assert variant_covariates(v_shut, seed=2, n_runs=5).names == a.names  # on the plan with no exit blocked


def test_the_known_mean_comes_from_other_runs(world):
    m = covariate_mean(world, CFG, n_runs=200)
    assert m.n == 200 and m.mean.shape == (4,) and m.cov.shape == (4, 4)
    assert np.all(np.linalg.eigvalsh(m.cov) >= -1e-12)
    ref = run_covariates(world, CFG, seed=0, n_runs=200, first_run=MEAN_FIRST_RUN)
    np.testing.assert_allclose(m.mean, ref.values.mean(axis=0))
    mu, cov = m.select(COVARIATES)
    assert mu.shape == (2,) and cov.shape == (2, 2)
