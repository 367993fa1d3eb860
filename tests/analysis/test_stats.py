"""asi_design.analysis.stats against the study's reported figures, scipy and statsmodels; the power CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import stats as st

from asi_design.analysis.stats import (
    AnovaResult,
    StatsError,
    anova_power,
    describe,
    effect_from_F,
    format_anova,
    format_p,
    one_way_anova,
    sensitivity_f,
    tukey_hsd,
)
from asi_design.cli import main
from asi_design.core.errors import AsiDesignError

# (F, df1, df2, eta_p2, d) as printed in the study, sections 3-4.
STUDY = [
    (27.796, 2, 2197, 0.025, 0.320),
    (177.466, 2, 2197, 0.139, 0.804),
    (31.694, 14, 1485, 0.230, 1.093),
    (13.233, 6, 693, 0.103, 0.678),
    (2.308, 6, 693, 0.020, 0.286),
    (3.622, 14, 1485, 0.033, 0.370),
]
# Which d values each rule reproduces to 3 decimals (see effect_from_F's docstring):
# exact d misses 27.796 (0.318), 13.233 (0.677) and 2.308 (0.283); d from the 3-decimal eta_p2
# misses only 3.622 (0.369).
EXACT_D_MATCHES = {177.466, 31.694, 3.622}
ROUNDED_ETA_D_MATCHES = {27.796, 177.466, 31.694, 13.233, 2.308}


def _groups(rng, spec):
    return {name: rng.normal(mu, sd, n) for name, mu, sd, n in spec}


@pytest.mark.parametrize("F, df1, df2, eta, d", STUDY)
def test_study_effect_sizes(F, df1, df2, eta, d):
    eta_x, f_x, d_x = effect_from_F(F, df1, df2)
    assert round(eta_x, 3) == pytest.approx(eta)  # every eta_p2 matches exactly
    assert d_x == pytest.approx(2 * f_x)
    assert f_x == pytest.approx(math.sqrt(F * df1 / df2))  # f^2 = eta/(1-eta) = F df1 / df2
    assert (round(d_x, 3) == pytest.approx(d)) == (F in EXACT_D_MATCHES)
    eta_r, _, d_r = effect_from_F(F, df1, df2, eta_decimals=3)
    assert eta_r == pytest.approx(eta)
    assert (round(d_r, 3) == pytest.approx(d)) == (F in ROUNDED_ETA_D_MATCHES)


def test_design_vectors_print_like_the_study():
    lines = []
    for F, df1, df2, _, _ in STUDY[:3]:
        eta, f, d = effect_from_F(F, df1, df2)
        res = AnovaResult(
            F=F,
            p=float(st.f.sf(F, df1, df2)),
            df_between=df1,
            df_within=df2,
            eta_p2=eta,
            cohens_f=f,
            d=d,
            ss_between=math.nan,
            ss_within=math.nan,
        )
        lines.append(format_anova(res))
    assert lines == [
        "F(2, 2197) = 27.796, p < 0.001, eta_p2 = 0.025, d = 0.320",
        "F(2, 2197) = 177.466, p < 0.001, eta_p2 = 0.139, d = 0.804",
        "F(14, 1485) = 31.694, p < 0.001, eta_p2 = 0.230, d = 1.093",
    ]
    # The harm-rate line of section 3.2 has p = 0.033, printed with three decimals.
    F, df1, df2 = 2.308, 6, 693
    eta, f, d = effect_from_F(F, df1, df2)
    res = AnovaResult(
        F=F,
        p=float(st.f.sf(F, df1, df2)),
        df_between=df1,
        df_within=df2,
        eta_p2=eta,
        cohens_f=f,
        d=d,
        ss_between=math.nan,
        ss_within=math.nan,
    )
    assert format_anova(res) == "F(6, 693) = 2.308, p = 0.033, eta_p2 = 0.020, d = 0.286"
    assert format_anova(res, study_rounding=False).endswith("d = 0.283")


def test_anova_matches_scipy_and_statsmodels_on_unequal_groups():
    pytest.importorskip("statsmodels")
    import statsmodels.api as sm
    from statsmodels.formula.api import ols

    rng = np.random.default_rng(20240601)
    groups = _groups(
        rng, [("full", 0.36, 0.11, 37), ("five", 0.38, 0.12, 52), ("four", 0.42, 0.14, 23), ("one", 0.40, 0.10, 1)]
    )
    res = one_way_anova(groups)
    ref = st.f_oneway(*groups.values())
    assert pytest.approx(ref.statistic, rel=1e-10) == res.F
    assert res.p == pytest.approx(ref.pvalue, rel=1e-9)
    assert (res.df_between, res.df_within) == (3, 113 - 4)

    import pandas as pd

    df = pd.DataFrame(
        {"y": np.concatenate(list(groups.values())), "g": np.concatenate([[k] * len(v) for k, v in groups.items()])}
    )
    table = sm.stats.anova_lm(ols("y ~ C(g)", data=df).fit(), typ=2)
    ss_b, ss_w = table.loc["C(g)", "sum_sq"], table.loc["Residual", "sum_sq"]
    assert pytest.approx(table.loc["C(g)", "F"], rel=1e-9) == res.F
    assert res.p == pytest.approx(table.loc["C(g)", "PR(>F)"], rel=1e-8)
    assert res.eta_p2 == pytest.approx(ss_b / (ss_b + ss_w), rel=1e-10)
    assert res.cohens_f == pytest.approx(math.sqrt(res.eta_p2 / (1 - res.eta_p2)))
    assert res.d == pytest.approx(2 * res.cohens_f)
    # The effect sizes recovered from F alone agree with those from the sums of squares.
    assert effect_from_F(res.F, res.df_between, res.df_within)[0] == pytest.approx(res.eta_p2, rel=1e-10)
    assert res.groups["five"].n == 52 and res.groups["one"].n == 1


def test_anova_same_input_same_numbers_and_order_free():
    rng = np.random.default_rng(7)
    groups = _groups(rng, [("a", 0, 1, 10), ("b", 1, 1, 12), ("c", 0.2, 2, 8)])
    a = one_way_anova(groups)
    b = one_way_anova(dict(reversed(list(groups.items()))))
    assert (a.F, a.p, a.eta_p2) == pytest.approx((b.F, b.p, b.eta_p2), rel=1e-12)
    assert list(a.groups) == ["a", "b", "c"]


def test_tukey_matches_statsmodels():
    pytest.importorskip("statsmodels")
    from statsmodels.stats.multicomp import pairwise_tukeyhsd

    rng = np.random.default_rng(3)
    groups = _groups(rng, [("a", 0.0, 1.0, 15), ("b", 0.9, 1.0, 21), ("c", 0.2, 1.5, 11), ("d", 1.4, 0.8, 30)])
    ours = tukey_hsd(groups, alpha=0.05)
    values = np.concatenate(list(groups.values()))
    labels = np.concatenate([[k] * len(v) for k, v in groups.items()])
    ref = pairwise_tukeyhsd(values, labels, alpha=0.05)
    assert [(p.a, p.b) for p in ours] == [("a", "b"), ("a", "c"), ("a", "d"), ("b", "c"), ("b", "d"), ("c", "d")]
    np.testing.assert_allclose([p.mean_diff for p in ours], ref.meandiffs, rtol=1e-10)
    np.testing.assert_allclose([p.p_adj for p in ours], ref.pvalues, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose([[p.ci_low, p.ci_high] for p in ours], ref.confint, rtol=1e-6)
    assert [p.reject for p in ours] == list(ref.reject)
    assert any(p.reject for p in ours) and not all(p.reject for p in ours)  # both outcomes exercised
    assert ours[2].mean_diff == pytest.approx(groups["d"].mean() - groups["a"].mean())


def _scipy_tukey(groups, alpha=0.05):
    """The slow reference: scipy's tukey_hsd (one adaptive double integral per pair)."""
    res = st.tukey_hsd(*groups.values())
    ci = res.confidence_interval(confidence_level=1 - alpha)
    k = len(groups)
    pairs = [(i, j) for i in range(k) for j in range(i + 1, k)]
    return (
        np.array([res.statistic[j, i] for i, j in pairs]),
        np.array([res.pvalue[i, j] for i, j in pairs]),
        np.array([[ci.low[j, i], ci.high[j, i]] for i, j in pairs]),
    )


@pytest.mark.parametrize(
    "sizes",
    [(100, 600, 1500), (100,) * 7, (100,) * 15, (100,) * 22],
    ids=["by-count", "one-blocked", "two-blocked", "all-22"],
)
def test_fast_tukey_equals_scipy_on_the_study_group_sizes(sizes):
    """The study's levels: exits available (3 pooled groups), one blocked (7), two blocked (15); all 22."""
    rng = np.random.default_rng(len(sizes))
    # whole-percent rates as 100 occupants give them, means spread so that p runs from ~0 to 1
    groups = {f"c{i}": np.clip(np.round(rng.normal(62 + 1.1 * i, 12, n)), 0, 100) for i, n in enumerate(sizes)}
    ours = tukey_hsd(groups)
    diff, p, ci = _scipy_tukey(groups)
    assert np.array_equal([t.mean_diff for t in ours], diff)  # same arithmetic, bit for bit
    np.testing.assert_allclose([t.p_adj for t in ours], p, rtol=0, atol=1e-10)
    np.testing.assert_allclose([[t.ci_low, t.ci_high] for t in ours], ci, rtol=0, atol=1e-9)
    assert [t.reject for t in ours] == list(p < 0.05)
    assert 0 < sum(t.reject for t in ours) < len(ours)  # significant and not: both ends of the integral used
    # what a report prints (p to 3 decimals, CI bounds to 2) is the same
    assert [format_p(t.p_adj) for t in ours] == [format_p(x) for x in p]
    assert [f"{t.ci_low:.2f} {t.ci_high:.2f}" for t in ours] == [f"{lo:.2f} {hi:.2f}" for lo, hi in ci]


def test_studentized_range_equals_scipy_over_k_df_and_q():
    from asi_design.analysis.stats import _studentized_range_cdf, _studentized_range_ppf

    q = np.array([0.05, 0.7, 2.0, 3.3, 4.5, 6.0, 9.0, 25.0])
    for k in (2, 5, 22):
        for df in (2, 9, 150, 2197, 200_000):
            np.testing.assert_allclose(
                _studentized_range_cdf(q, k, df),
                st.studentized_range.cdf(q, k, df),
                rtol=0,
                atol=1e-10,
                err_msg=f"k={k} df={df}",
            )
    for k, df in ((3, 2197), (7, 693), (15, 1485), (22, 2178), (4, 6)):
        assert _studentized_range_ppf(0.95, k, df) == pytest.approx(st.studentized_range.ppf(0.95, k, df), abs=1e-9)


def test_describe_matches_t_interval():
    x = np.array([0.31, 0.42, 0.35, 0.50, 0.28, 0.39])
    s = describe(x)
    lo, hi = st.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=st.sem(x))
    assert (s.n, s.mean, s.sd) == (6, pytest.approx(x.mean()), pytest.approx(x.std(ddof=1)))
    assert (s.ci_low, s.ci_high) == (pytest.approx(lo), pytest.approx(hi))
    assert (s.min, s.max) == (0.28, 0.50)
    one = describe([0.4])
    assert one.mean == 0.4 and math.isnan(one.sd) and math.isnan(one.ci_low)
    flat = describe([0.356] * 7)
    assert (flat.mean, flat.sd, flat.ci_low, flat.ci_high) == (0.356, 0.0, 0.356, 0.356)


def test_power_matches_statsmodels_and_is_monotone():
    pytest.importorskip("statsmodels")
    from statsmodels.stats.power import FTestAnovaPower

    assert anova_power(0.1, 22, 2200) == pytest.approx(
        FTestAnovaPower().power(effect_size=0.1, nobs=2200, alpha=0.05, k_groups=22), rel=1e-6
    )
    fs = [anova_power(f, 5, 250) for f in (0.0, 0.05, 0.1, 0.2, 0.3, 0.5)]
    assert fs[0] == pytest.approx(0.05) and all(a < b for a, b in zip(fs, fs[1:])) and fs[-1] > 0.99
    ns = [anova_power(0.15, 5, n) for n in (50, 100, 200, 400, 800)]
    assert all(a < b for a, b in zip(ns, ns[1:]))
    assert anova_power(0.15, 5, 250, alpha=0.01) < anova_power(0.15, 5, 250, alpha=0.05)


def test_sensitivity_reproduces_study_gpower_value():
    f = sensitivity_f(22, 2200, alpha=0.05, power=0.8)
    assert round(f, 3) == 0.099
    assert anova_power(f, 22, 2200) == pytest.approx(0.8, abs=1e-9)
    assert round(sensitivity_f(22, 2200, alpha=0.5), 3) == 0.054  # what the paper's typo would give
    assert sensitivity_f(22, 4400) < f < sensitivity_f(22, 1100)
    assert sensitivity_f(2, 4) > 1.0  # tiny designs need enormous effects, still solved


@pytest.mark.parametrize(
    "groups, match",
    [
        ({"only": [1.0, 2.0, 3.0]}, "at least 2 groups"),
        ({}, "at least 2 groups"),
        ({"a": [1.0, 2.0], "b": []}, "'b' has 0"),
        ({"a": [1.0], "b": [2.0]}, "more values than groups"),
        ({"a": [1.0, float("nan")], "b": [2.0, 3.0]}, "finite"),
    ],
)
def test_anova_degenerate_inputs_raise(groups, match):
    with pytest.raises(StatsError, match=match) as info:
        one_way_anova(groups)
    assert isinstance(info.value, AsiDesignError) and "\n" not in str(info.value)


def test_zero_variance_gives_documented_inf_and_nan():
    res = one_way_anova({"a": [0.3] * 5, "b": [0.5] * 4})
    assert (res.F, res.p, res.eta_p2, res.d) == (math.inf, 0.0, 1.0, math.inf)
    same = one_way_anova({"a": [0.356] * 5, "b": [0.356] * 7})
    assert all(math.isnan(v) for v in (same.F, same.p, same.eta_p2, same.cohens_f, same.d))
    assert format_anova(same).startswith("F(1, 10) = nan, p = nan")
    pairs = tukey_hsd({"a": [0.3] * 3, "b": [0.5] * 3, "c": [0.3] * 4})
    assert pairs[0].p_adj == 0.0 and pairs[0].reject and pairs[0].mean_diff == pytest.approx(0.2)
    assert math.isnan(pairs[1].p_adj) and not pairs[1].reject


def test_tukey_and_power_degenerate_inputs_raise():
    with pytest.raises(StatsError, match="'a' has 1"):
        tukey_hsd({"a": [1.0], "b": [2.0, 3.0]})
    with pytest.raises(StatsError, match="at least 2 groups"):
        tukey_hsd({"a": [1.0, 2.0]})
    with pytest.raises(StatsError):
        anova_power(0.1, 1, 100)
    with pytest.raises(StatsError, match="exceed"):
        sensitivity_f(22, 22)
    with pytest.raises(StatsError, match="power"):
        sensitivity_f(3, 30, alpha=0.05, power=0.01)
    with pytest.raises(StatsError):
        anova_power(-0.1, 3, 30)
    with pytest.raises(StatsError):
        describe([])


def test_power_cli_text_and_json(capsys):
    assert main(["power", "--groups", "22", "--runs", "100"]) == 0
    out = capsys.readouterr().out
    assert "N = 2200" in out and "f = 0.099" in out and "d = 0.198" in out

    assert main(["power", "--groups", "3", "--runs", "100", "--alpha", "0.01", "--power", "0.9", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["n_total"] == 300 and (data["df_between"], data["df_within"]) == (2, 297)
    assert data["f"] == pytest.approx(sensitivity_f(3, 300, alpha=0.01, power=0.9))
    assert data["d"] == pytest.approx(2 * data["f"])
    assert data["eta_p2"] == pytest.approx(data["f"] ** 2 / (1 + data["f"] ** 2))

    assert main(["power", "--groups", "22", "--runs", "100", "--effect", "0.099", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["power"] == pytest.approx(0.8, abs=0.002)


def test_power_cli_bad_input_is_one_line(capsys):
    assert main(["power", "--groups", "1", "--runs", "100"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "at least 2 groups" in err and "Traceback" not in err
    # argparse rejects the value before any maths, also in one line
    assert main(["power", "--groups", "22", "--runs", "100", "--alpha", "1.5"]) == 2
    err = capsys.readouterr().err
    assert "between 0 and 1" in err and err.count("\n") == 1
