"""Paired statistics against scipy and statsmodels on random data and against a published worked
example, and the bounded intervals."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from asi_design.analysis import paired as pr
from asi_design.analysis.intervals import bounded_summary
from asi_design.analysis.stats import StatsError, describe


@pytest.fixture
def runs():
    """Four designs over 40 shared incidents: a common incident effect plus a design effect and noise."""
    rng = np.random.default_rng(42)
    incident = rng.normal(60, 12, 40)
    return {
        name: incident + shift + rng.normal(0, 3, 40)
        for name, shift in (("base", 0.0), ("wall", 1.5), ("exit", -4.0), ("both", -2.0))
    }


def test_paired_difference_is_scipys_paired_t_with_its_interval(runs):
    a, b = runs["base"], runs["wall"]
    d = pr.paired_difference(a, b)
    ref = sps.ttest_rel(b, a)
    ci = ref.confidence_interval(0.95)
    assert d.mean == pytest.approx((b - a).mean()) and d.sd == pytest.approx((b - a).std(ddof=1))
    assert (d.t, d.p, d.df) == (pytest.approx(ref.statistic), pytest.approx(ref.pvalue), 39)
    assert (d.ci_low, d.ci_high) == (pytest.approx(ci.low), pytest.approx(ci.high))
    assert d.p_wilcoxon == pytest.approx(sps.wilcoxon(b - a).pvalue)
    welch = sps.ttest_ind(b, a, equal_var=False).confidence_interval(0.95)
    assert (d.welch_low, d.welch_high) == (pytest.approx(welch.low), pytest.approx(welch.high))
    # the shared incident effect (SD 12) cancels in the differences (SD about 4): pairing pays
    assert d.welch_width > 2.5 * d.width


def test_wilcoxon_with_ties_and_zeros_uses_the_normal_approximation():
    d = np.array([0, 0, 1, 1, 1, 2, -1, 3, 2, 2, 1, 0, 4, 1], float)  # whole occupants: ties everywhere
    got = pr.wilcoxon_p(d)
    ref = sps.wilcoxon(d[d != 0], method="asymptotic").pvalue
    assert got == pytest.approx(ref)
    assert math.isnan(pr.wilcoxon_p(np.zeros(5)))


def test_repeated_measures_anova_matches_statsmodels(runs):
    # statsmodels is imported in the tests that use it, not at the top: every pytest-xdist worker
    # collects this file, and its import is about a second
    from statsmodels.stats.anova import AnovaRM

    long = pd.DataFrame([{"run": i, "design": n, "y": y} for n, ys in runs.items() for i, y in enumerate(ys)])
    ref = AnovaRM(long, "y", "run", within=["design"]).fit().anova_table
    a = pr.rm_anova(runs)
    assert pytest.approx(ref["F Value"].iloc[0]) == a.F and a.p == pytest.approx(ref["Pr > F"].iloc[0])
    assert (a.df1, a.df2) == (int(ref["Num DF"].iloc[0]), int(ref["Den DF"].iloc[0])) == (3, 117)
    # partial eta squared from the same sums of squares: F df1 / (F df1 + df2)
    assert a.eta_p2 == pytest.approx(a.F * 3 / (a.F * 3 + 117))
    assert 1 / 3 <= a.epsilon <= 1.0 and a.p_gg >= a.p


# Field, Miles & Field (2012), Discovering Statistics Using R, Sage, chapter 13 (repeated-measures
# designs): the "Bushtucker" data, eight celebrities (rows) each timed to retching over four
# animals to eat (columns: stick insect, kangaroo testicle, fish eye, witchetty grub).
BUSHTUCKER = np.array(
    [[8, 7, 1, 6], [9, 5, 2, 5], [6, 2, 3, 8], [5, 3, 1, 9], [8, 4, 5, 8], [7, 5, 6, 7], [10, 2, 7, 2], [12, 6, 8, 1]],
    float,
)


def test_greenhouse_geisser_epsilon_matches_a_published_worked_example():
    """The book's ``ezANOVA`` output for the Bushtucker data: F(3, 21) = 3.79, p = .026; sphericity
    corrections GGe = 0.5328456, p[GG] = 0.06258412 (Field, Miles & Field 2012, chapter 13; the
    SPSS edition prints the same epsilon as .533 and p = .063).

    An epsilon well inside its range (1/3 .. 1 for four conditions), so a wrong formula cannot pass
    by being clamped to a bound: the range checks of the other tests cannot fail that way.
    """
    a = pr.rm_anova({name: BUSHTUCKER[:, j] for j, name in enumerate(("stick", "testicle", "eye", "grub"))})
    assert (a.df1, a.df2) == (3, 21) and round(a.F, 2) == 3.79 and round(a.p, 3) == 0.026  # as the book prints them
    assert a.epsilon == pytest.approx(0.5328456, abs=5e-8)
    assert a.p_gg == pytest.approx(0.06258412, abs=5e-9)


def test_greenhouse_geisser_epsilon_is_one_under_sphericity_and_small_without():
    rng = np.random.default_rng(3)
    spherical = {k: rng.normal(0, 1, 4000) for k in "abcd"}
    assert pr.rm_anova(spherical).epsilon == pytest.approx(1.0, abs=0.01)
    base = rng.normal(0, 1, 300)
    skewed = {"a": base, "b": base + rng.normal(0, 0.1, 300), "c": base + rng.normal(0, 5, 300)}
    assert pr.rm_anova(skewed).epsilon < 0.6


def test_friedman_is_scipys_and_gives_the_numbers_of_the_hand_written_version(runs):
    """Three variants or more: scipy's ``friedmanchisquare``. The numbers pinned here are what the
    rank sums written out by hand (this module before it called scipy) gave on the same data."""
    chi2, df, p = pr.friedman(runs)
    ref = sps.friedmanchisquare(*runs.values())
    assert (chi2, df, p) == (ref.statistic, 3, ref.pvalue)
    assert (chi2, p) == (pytest.approx(36.870000000000005, rel=1e-12), pytest.approx(4.902203011955516e-08, rel=1e-9))
    # tied whole-number data: scipy's tie correction, as the hand-written one applied it
    tied = {k: np.round(v / 10) for k, v in runs.items()}
    chi2, _, p = pr.friedman(tied)
    assert (chi2, p) == (pytest.approx(36.664864864864825, rel=1e-12), pytest.approx(5.4173309637292006e-08, rel=1e-9))
    assert pr.friedman({str(j): BUSHTUCKER[:, j] for j in range(4)})[0] == pytest.approx(11.526315789473673, rel=1e-12)
    every_run_ties = {k: np.ones(6) for k in "abc"}
    chi2, df, p = pr.friedman(every_run_ties)
    assert math.isnan(chi2) and df == 2 and math.isnan(p)


def test_friedman_of_two_variants_is_the_sign_tests_chi_square(runs):
    """scipy refuses two variants; Friedman's statistic with its tie correction is then
    ``(W - L)^2 / (W + L)``, ties dropped (the old rank sums gave 0.5000000000001138 on the tied data)."""
    two = {"a": runs["base"], "b": runs["wall"]}
    chi2, df, p = pr.friedman(two)
    wins = int((runs["wall"] > runs["base"]).sum())
    assert df == 1 and chi2 == pytest.approx((2 * wins - 40) ** 2 / 40) and p == pytest.approx(sps.chi2.sf(chi2, 1))
    tied = {"a": np.round(runs["base"] / 10), "b": np.round(runs["wall"] / 10)}  # 5 up, 3 down, 32 ties
    chi2, df, p = pr.friedman(tied)
    assert chi2 == pytest.approx(0.5000000000001138, rel=1e-12) and chi2 == (5 - 3) ** 2 / (5 + 3)
    assert math.isnan(pr.friedman({"a": np.ones(4), "b": np.ones(4)})[0])


def test_holm_matches_statsmodels():
    from statsmodels.stats.multitest import multipletests

    rng = np.random.default_rng(7)
    p = rng.uniform(0, 0.2, 12)
    assert pr.holm(p) == pytest.approx(multipletests(p, method="holm")[1].tolist())
    assert pr.holm([0.01, math.nan, 0.04])[1] != pr.holm([0.01, math.nan, 0.04])[1]  # NaN stays NaN
    assert pr.holm([0.01, math.nan, 0.04])[::2] == pytest.approx(multipletests([0.01, 0.04], method="holm")[1])


def test_pairwise_paired_tests_every_pair_and_adjusts(runs):
    from statsmodels.stats.multitest import multipletests

    rows = pr.pairwise_paired(runs)
    assert [(r["a"], r["b"]) for r in rows][:3] == [("base", "wall"), ("base", "exit"), ("base", "both")]
    assert len(rows) == 6
    raw = [sps.ttest_rel(runs[r["b"]], runs[r["a"]]).pvalue for r in rows]
    assert [r["p"] for r in rows] == pytest.approx(raw)
    assert [r["p_holm"] for r in rows] == pytest.approx(multipletests(raw, method="holm")[1].tolist())
    assert next(r for r in rows if r["b"] == "exit")["reject"]  # a 4-point drop over 40 pairs is clear


def test_degenerate_and_bad_input():
    same = np.arange(10.0)
    d = pr.paired_difference(same, same)
    assert d.mean == 0 and d.width == 0 and math.isnan(d.p) and math.isnan(d.p_wilcoxon)
    shifted = pr.paired_difference(same, same + 2)
    assert shifted.ci_low == shifted.ci_high == 2.0
    a = pr.rm_anova({"a": same, "b": same + 1})
    assert math.inf == a.F and a.p == 0.0
    assert math.isnan(pr.rm_anova({"a": same, "b": same}).F)
    with pytest.raises(StatsError, match="equal counts"):
        pr.paired_difference([1, 2, 3], [1, 2])
    with pytest.raises(StatsError, match="same runs"):
        pr.rm_anova({"a": [1, 2, 3], "b": [1, 2]})
    with pytest.raises(StatsError, match="finite"):
        pr.paired_difference([1, 2, math.nan], [1, 2, 3])


# ------------------------------------------------------------------ intervals that stay in range
def test_rate_intervals_are_logit_intervals_inside_0_100():
    low = np.array([0, 0, 0, 0, 0, 0, 0, 5.0])  # a harm rate near 0 %: one run of eight harmed 5 %
    t = describe(low)
    assert t.ci_low < 0  # the t interval says something impossible
    s = bounded_summary(low, kind="rate")
    assert 0 < s.ci_low < s.mean < s.ci_high < 100 and (s.mean, s.sd) == (t.mean, t.sd)
    p, se = s.mean / 100, s.sd / 100 / math.sqrt(8)
    half = sps.t.ppf(0.975, 7) * se / (p * (1 - p))
    assert s.ci_low == pytest.approx(100 / (1 + math.exp(-(math.log(p / (1 - p)) - half))))
    # far from the bounds it agrees with the t interval to a few hundredths (the module's example)
    mid = np.random.default_rng(2).normal(70, 9, 100)
    mid = 70 + (mid - mid.mean()) / mid.std(ddof=1) * 9
    s, t = bounded_summary(mid, kind="rate"), describe(mid)
    assert (round(t.ci_low, 2), round(t.ci_high, 2)) == (68.21, 71.79)
    assert (round(s.ci_low, 2), round(s.ci_high, 2)) == (68.18, 71.75)


def test_nonnegative_intervals_are_log_intervals_above_zero():
    times = np.array([0.1, 0.1, 0.2, 0.1, 9.0, 0.3])  # time to first harm in a few runs: skewed
    t = describe(times)
    assert t.ci_low < 0
    s = bounded_summary(times, kind="nonnegative")
    f = math.exp(sps.t.ppf(0.975, 5) * t.sd / math.sqrt(6) / t.mean)
    assert (s.ci_low, s.ci_high) == (pytest.approx(t.mean / f), pytest.approx(t.mean * f)) and s.ci_low > 0
    zeros = bounded_summary(np.zeros(5), kind="nonnegative")
    assert (zeros.ci_low, zeros.ci_high) == (0.0, 0.0)
    assert bounded_summary(np.array([3.0]), kind="rate").ci_low != bounded_summary(np.array([3.0]), kind="rate").ci_low


def test_welch_se_and_df_match_scipy_and_serve_every_welch_interval():
    """One Welch computation (paired.welch_se) behind welch_interval, the study's mean_difference and the verdicts."""
    from asi_design.analysis.study import mean_difference

    rng = np.random.default_rng(3)
    a, b = rng.normal(10, 2, 40), rng.normal(11, 5, 25)
    se, df = pr.welch_se(a, b)
    ref = sps.ttest_ind(b, a, equal_var=False)
    assert (b.mean() - a.mean()) / se == pytest.approx(ref.statistic, rel=1e-12)
    assert df == pytest.approx(ref.df, rel=1e-12)
    lo, hi = pr.welch_interval(a, b)
    assert (lo, hi) == pytest.approx(tuple(ref.confidence_interval()), rel=1e-12)
    d, dlo, dhi = mean_difference(b, a)  # mean(b) - mean(a), the same interval
    assert (dlo, dhi) == (lo, hi) and d == pytest.approx(b.mean() - a.mean())
    assert pr.welch_se(np.ones(5), np.full(3, 2.0)) == (0.0, 6.0)
