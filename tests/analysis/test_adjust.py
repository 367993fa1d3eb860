"""Covariate adjustment: agreement with statsmodels, no bias and 95 % coverage with known
differences, less variance where the covariate predicts, none lost where it does not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from asi_design.analysis.adjust import (
    Adjusted,
    control_variate_mean,
    independent_adjusted_difference,
    paired_adjusted_difference,
)
from asi_design.analysis.stats import StatsError

REPS = 1500  # synthetic replications per check: coverage to about +-1.1 points (one SE)


def _covers(rs: list[Adjusted], truth: float) -> float:
    return float(np.mean([r.ci_low <= truth <= r.ci_high for r in rs]))


def _bias_z(rs: list[Adjusted], truth: float) -> float:
    est = np.array([r.estimate for r in rs])
    return float((est.mean() - truth) / (est.std(ddof=1) / math.sqrt(len(est))))


# ---------------------------------------------------------------------- the formula
def test_control_variate_mean_is_the_regression_prediction_at_the_known_mean():
    import statsmodels.api as sm  # here, not at the top: collection on every worker skips its 1 s import

    rng = np.random.default_rng(1)
    x = rng.normal(5, 2, (60, 2))
    y = 3 + x @ [0.7, -0.4] + rng.normal(0, 1, 60)
    mu = np.array([5.0, 5.0])
    r = control_variate_mean(y, x, x_mean=mu)
    ols = sm.OLS(y, sm.add_constant(x - mu)).fit()
    assert r.estimate == pytest.approx(ols.params[0], rel=1e-12)
    assert r.se == pytest.approx(ols.bse[0], rel=1e-10)
    lo, hi = ols.conf_int()[0]
    assert (r.ci_low, r.ci_high) == pytest.approx((lo, hi), rel=1e-10)
    assert r.beta == pytest.approx(ols.params[1:], rel=1e-10)
    assert r.plain == pytest.approx(y.mean()) and r.plain_se == pytest.approx(y.std(ddof=1) / math.sqrt(60))
    assert r.variance_ratio == pytest.approx(r.se**2 / r.plain_se**2)
    # the known mean's own error widens the interval by beta' cov beta
    cov = np.diag([0.01, 0.02])
    r2 = control_variate_mean(y, x, x_mean=mu, x_mean_cov=cov)
    b = np.array(r.beta)
    assert r2.se**2 == pytest.approx(r.se**2 + b @ cov @ b)


def test_ancova_is_the_pooled_slope_regression():
    import statsmodels.api as sm

    rng = np.random.default_rng(2)
    xa, xb = rng.normal(0, 1, 50), rng.normal(0.3, 1, 40)
    a = 1 + 2 * xa + rng.normal(0, 1, 50)
    b = 1.5 + 2 * xb + rng.normal(0, 1, 40)
    r = independent_adjusted_difference(a, xa, b, xb)
    g = np.r_[np.zeros(50), np.ones(40)]
    ols = sm.OLS(np.r_[a, b], sm.add_constant(np.column_stack([g, np.r_[xa, xb]]))).fit()
    assert r.method == "ancova"
    assert r.estimate == pytest.approx(ols.params[1], rel=1e-10)
    assert r.se == pytest.approx(ols.bse[1], rel=1e-10)
    assert r.df == 87


def test_paired_adjustment_needs_the_known_mean_to_do_anything():
    """Centred on the sample's own mean the paired adjustment is exactly zero: the estimate stays mean(d)."""
    rng = np.random.default_rng(3)
    x = rng.normal(0, 1, 80)
    a = x + rng.normal(0, 1, 80)
    b = a + 0.5 + 1.5 * x + rng.normal(0, 0.3, 80)
    r = paired_adjusted_difference(a, b, x, x_mean=[x.mean()])
    assert r.estimate == pytest.approx((b - a).mean(), abs=1e-12)
    assert r.method == "paired control variate" and r.n == 80


def test_constant_and_collinear_covariates_are_dropped():
    rng = np.random.default_rng(4)
    y = rng.normal(0, 1, 30)
    x = np.column_stack([np.full(30, 7.0), rng.normal(0, 1, 30)])
    x = np.column_stack([x, 2 * x[:, 1]])  # a copy of column 1
    r = control_variate_mean(y, x, x_mean=[3.0, 0.0, 0.0])
    ref = control_variate_mean(y, x[:, 1], x_mean=[0.0])
    assert r.beta[0] == 0.0 and r.beta[2] == 0.0
    assert r.estimate == pytest.approx(ref.estimate) and r.se == pytest.approx(ref.se)


@pytest.mark.parametrize(
    "call",
    [
        lambda: control_variate_mean([1, 2, 3], [[1], [2]], x_mean=[0]),
        lambda: control_variate_mean([1, 2, 3], [1, 2, 3], x_mean=[0, 1]),
        lambda: control_variate_mean([1, 2], [1, 2], x_mean=[0]),
        lambda: control_variate_mean([1, np.nan, 3, 4], [1, 2, 3, 4], x_mean=[0]),
        lambda: paired_adjusted_difference([1, 2, 3], [1, 2], [1, 2, 3], x_mean=[0]),
        lambda: independent_adjusted_difference([1, 2, 3, 4], np.ones((4, 2)), [1, 2, 3, 4], np.ones((4, 1))),
    ],
)
def test_bad_inputs_are_refused(call):
    with pytest.raises(StatsError):
        call()


# ---------------------------------------------------------------------- known differences
def test_paired_control_variate_is_unbiased_and_covers_when_the_design_changes_the_slope():
    """Run i shares x_i; the variant's outcome depends on x more strongly (an exit's catchment when it is blocked)."""
    rng = np.random.default_rng(5)
    mu, delta, n = 10.0, 0.4, 50
    rs = []
    for _ in range(REPS):
        x = rng.normal(mu, 2, n)
        a = 0.2 * x + rng.normal(0, 1, n)
        b = a + delta + 0.5 * (x - mu) + rng.normal(0, 0.5, n)  # E[b - a] = delta at the population mean
        rs.append(paired_adjusted_difference(a, b, x, x_mean=[mu]))
    assert abs(_bias_z(rs, delta)) < 3.5
    assert 0.93 <= _covers(rs, delta) <= 0.97
    assert np.mean([r.variance_ratio for r in rs]) < 0.3  # R^2 of d on x: 1 / (1 + 0.25) = 0.8 -> ratio ~0.2
    plain = np.array([r.plain for r in rs])
    est = np.array([r.estimate for r in rs])
    assert est.var() / plain.var() < 0.3  # the ratio it reports is the one it achieves


def test_separate_slopes_is_unbiased_and_covers_with_a_known_mean():
    rng = np.random.default_rng(6)
    mu, delta = 0.0, -0.7
    rs = []
    for _ in range(REPS):
        xa, xb = rng.normal(mu, 1, 40), rng.normal(mu, 1, 60)
        a = 1.0 + 1.0 * xa + rng.normal(0, 1, 40)
        b = 1.0 + delta + 2.0 * xb + rng.normal(0, 1, 60)
        rs.append(independent_adjusted_difference(a, xa, b, xb, x_mean=[mu]))
    assert all(r.method == "separate slopes" for r in rs)
    assert abs(_bias_z(rs, delta)) < 3.5
    assert 0.93 <= _covers(rs, delta) <= 0.97
    ratio = np.mean([r.variance_ratio for r in rs])
    assert ratio < 0.5
    est, plain = np.array([r.estimate for r in rs]), np.array([r.plain for r in rs])
    assert est.var() / plain.var() == pytest.approx(ratio, rel=0.15)


def test_ancova_is_unbiased_and_covers_without_a_known_mean():
    rng = np.random.default_rng(7)
    delta = 2.0
    rs = []
    for _ in range(REPS):
        xa, xb = rng.exponential(3, 30), rng.exponential(3, 30)  # skewed covariate, same law in both groups
        a = 5 + 0.8 * xa + rng.normal(0, 2, 30)
        b = 5 + delta + 0.8 * xb + rng.normal(0, 2, 30)
        rs.append(independent_adjusted_difference(a, xa, b, xb))
    assert abs(_bias_z(rs, delta)) < 3.5
    assert 0.93 <= _covers(rs, delta) <= 0.97
    assert np.mean([r.variance_ratio for r in rs]) < 0.75  # R^2 = 5.76 / (5.76 + 4) = 0.59


@pytest.mark.parametrize("paired", [True, False])
def test_an_uninformative_covariate_costs_almost_nothing(paired):
    """x independent of the outcome: the ratio is about 1 + k / n, the coverage stays 95 %."""
    rng = np.random.default_rng(8 + paired)
    n, delta, mu = 100, 0.3, 5.0
    rs = []
    for _ in range(REPS):
        x = rng.normal(mu, 1, (n, 2))
        a, b = rng.normal(0, 1, n), delta + rng.normal(0, 1, n)
        if paired:
            rs.append(paired_adjusted_difference(a, b, x, x_mean=[mu, mu]))
        else:
            rs.append(independent_adjusted_difference(a, x, b, rng.normal(mu, 1, (n, 2)), x_mean=[mu, mu]))
    ratio = np.mean([r.variance_ratio for r in rs])
    assert 0.98 <= ratio <= 1.06
    est, plain = np.array([r.estimate for r in rs]), np.array([r.plain for r in rs])
    assert est.var() / plain.var() < 1.06
    assert abs(_bias_z(rs, delta)) < 3.5
    assert 0.93 <= _covers(rs, delta) <= 0.97


def test_paired_adjustment_gains_nothing_when_the_covariate_acts_alike_in_both_designs():
    """The common effect of x has already cancelled in b - a: the wing-wall comparison's case."""
    rng = np.random.default_rng(10)
    rs = []
    for _ in range(300):
        x = rng.normal(0, 1, 100)
        a = 2 * x + rng.normal(0, 1, 100)
        b = 2 * x + 0.1 + rng.normal(0, 1, 100)
        rs.append(paired_adjusted_difference(a, b, x, x_mean=[0.0]))
    assert np.mean([r.variance_ratio for r in rs]) == pytest.approx(1.0, abs=0.05)
    # while as independent groups the same covariate halves the variance and more
    ind = independent_adjusted_difference(a, x, b, x, x_mean=[0.0])
    assert ind.variance_ratio < 0.4


# ---------------------------------------------------------------------- a tiny real simulation
def test_real_runs_identical_designs_have_no_difference_beyond_the_interval(small_plan):
    """Two copies of one design under independent seeds: the true difference is 0."""
    from asi_design.runs.covariates import covariate_mean, run_covariates
    from asi_design.shooters.registry import get_shooter
    from asi_design.sim.config import SimConfig
    from asi_design.sim.simulator import run_episodes
    from asi_design.world.build import build_world

    world = build_world(small_plan)
    cfg = SimConfig(occupants=20, time_cap=30.0)
    shooter = get_shooter("greedy")
    n = 40
    ya, yb = ([r.harm_rate for r in run_episodes(world, shooter, n_runs=n, seed=s, config=cfg)] for s in (1, 2))
    xa = run_covariates(world, cfg, seed=1, n_runs=n).select(("near_spawn", "in_view"))
    xb = run_covariates(world, cfg, seed=2, n_runs=n).select(("near_spawn", "in_view"))
    mean = covariate_mean(world, cfg, n_runs=400)
    mu, mu_cov = mean.select(("near_spawn", "in_view"))
    r = independent_adjusted_difference(ya, xa, yb, xb, x_mean=mu, x_mean_cov=mu_cov)
    assert math.isfinite(r.se) and r.se > 0
    assert abs(r.estimate) < 4 * r.se
    # the same design paired with itself: every difference is 0, and so is the adjusted one
    p = paired_adjusted_difference(ya, ya, xa, x_mean=mu)
    assert p.estimate == pytest.approx(0.0, abs=1e-12) and p.se == pytest.approx(0.0, abs=1e-12)
