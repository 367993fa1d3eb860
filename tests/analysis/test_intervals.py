"""Intervals that respect their bounds: rates, times within an incident, counts, and differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import special
from scipy import stats as sps

from asi_design.analysis import paired as pr
from asi_design.analysis.intervals import (
    NONNEGATIVE,
    RATE_BOUNDS,
    Bounds,
    bounded_summary,
    clip_interval,
    difference_bounds,
)
from asi_design.analysis.stats import StatsError, describe
from asi_design.analysis.study import mean_difference

CAP = 300.0  # the default preset's armed response, s
NS = (2, 3, 5, 10)


def _logit_reference(values, lo, hi):
    """The two-sided interval written out independently: logit of the mean's place, delta method."""
    x = np.asarray(values, float)
    n, m, sd = x.size, x.mean(), x.std(ddof=1)
    p = (m - lo) / (hi - lo)
    h = sps.t.ppf(0.975, n - 1) * sd / math.sqrt(n) / (hi - lo) / (p * (1 - p))
    return lo + (hi - lo) * special.expit(special.logit(p) - h), lo + (hi - lo) * special.expit(special.logit(p) + h)


def _cases(n: int) -> dict[str, list[float]]:
    """Incident-like samples of ``n`` values within 0..CAP, at and near the bounds."""
    return {
        "all at 0": [0.0] * n,
        "all at the cap": [CAP] * n,
        "one at the cap, the rest low": [CAP] + [4.0 + k for k in range(n - 1)],
        "one at 0, the rest at the cap": [0.0] + [CAP] * (n - 1),
        "one short, the rest at the cap": [CAP - 120.0] + [CAP] * (n - 1),
        "at both bounds": [0.0, CAP] * (n // 2) + [CAP] * (n % 2),
        "just above 0": [0.2 * (k + 1) for k in range(n)],
        "just below the cap": [CAP - 0.3 * k for k in range(n)],
    }


@pytest.mark.parametrize("n", NS)
@pytest.mark.parametrize("case", list(_cases(2)))
def test_intervals_stay_within_the_bounds_and_contain_the_mean(n, case):
    values = _cases(n)[case]
    s, t = bounded_summary(values, bounds=(0.0, CAP)), describe(values)
    assert (s.n, s.mean, s.sd, s.min, s.max) == (t.n, t.mean, t.sd, t.min, t.max)
    assert 0.0 <= s.ci_low <= s.mean <= s.ci_high <= CAP
    if t.sd == 0:  # every run the same: nothing but the mean, even at a bound
        assert s.ci_low == s.ci_high == s.mean
        return
    assert s.ci_low < s.mean < s.ci_high  # spread gives a real interval, not one collapsed onto a bound
    assert (s.ci_low, s.ci_high) == pytest.approx(_logit_reference(values, 0.0, CAP), rel=1e-12)


@pytest.mark.parametrize("n", NS)
def test_the_t_interval_crosses_the_cap_where_the_bounded_one_does_not(n):
    values = _cases(n)["one short, the rest at the cap"]
    t, s = describe(values), bounded_summary(values, bounds=(0.0, CAP))
    assert t.ci_high > CAP  # the impossible interval this is about
    assert s.ci_high < CAP
    if n > 2:  # it stretches away from the cap instead (at n = 2 the t interval crosses 0 as well)
        assert 0.0 < s.ci_low < t.ci_low
    else:
        assert t.ci_low < 0.0 < s.ci_low
    low = _cases(n)["one at the cap, the rest low"]
    assert describe(low).ci_low < 0 < bounded_summary(low, bounds=(0.0, CAP)).ci_low


@pytest.mark.parametrize("n", NS)
def test_far_from_the_bounds_it_is_the_t_interval_to_a_few_hundredths(n):
    z = np.linspace(-1.0, 1.0, n)
    z = (z - z.mean()) / z.std(ddof=1)
    t_q = sps.t.ppf(0.975, n - 1)
    for centre in (100.0, 150.0, 200.0):
        values = centre + z * 4.0 * math.sqrt(n) / t_q  # a t half-width of 4 s at every n
        t, s = describe(values), bounded_summary(values, bounds=(0.0, CAP))
        assert t.ci_high - t.ci_low == pytest.approx(8.0)
        assert abs(s.ci_low - t.ci_low) < 0.05 and abs(s.ci_high - t.ci_high) < 0.05
    # and not merely because both are wide: the scale matters near a bound
    near = 285.0 + z * 5.0 * math.sqrt(n) / t_q
    assert bounded_summary(near, bounds=(0.0, CAP)).ci_low < describe(near).ci_low - 0.3


def test_the_interval_mirrors_with_the_quantity():
    x = np.array([300.0, 300.0, 280.0, 300.0, 170.0])
    s, m = bounded_summary(x, bounds=(0.0, CAP)), bounded_summary(CAP - x, bounds=(0.0, CAP))
    assert (s.ci_low, s.ci_high) == pytest.approx((CAP - m.ci_high, CAP - m.ci_low), rel=1e-12)
    # an upper bound alone is the log interval mirrored
    up, down = bounded_summary(-x, bounds=(-math.inf, 0.0)), bounded_summary(x, kind="nonnegative")
    assert (up.ci_low, up.ci_high) == pytest.approx((-down.ci_high, -down.ci_low), rel=1e-12)
    # shifting the quantity and its bounds together shifts the interval
    sh = bounded_summary(x + 1000.0, bounds=(1000.0, 1000.0 + CAP))
    assert (sh.ci_low - 1000.0, sh.ci_high - 1000.0) == pytest.approx((s.ci_low, s.ci_high), rel=1e-9)


def test_rate_and_nonnegative_numbers_are_the_ones_they_always_were():
    def expit(x):  # as the rate interval has always mapped back
        return 1.0 / (1.0 + math.exp(-x)) if x >= 0 else math.exp(x) / (1.0 + math.exp(x))

    for rates in ([0, 0, 0, 10, 0, 0, 20, 5.0], [70.0, 80.0, 60.0, 75.0], [100.0, 100.0, 90.0]):
        s = bounded_summary(rates, kind="rate")
        p, se = s.mean / 100.0, s.sd / math.sqrt(len(rates))
        half = sps.t.ppf(0.975, len(rates) - 1) * (se / 100.0) / (p * (1.0 - p))
        logit = math.log(p / (1.0 - p))
        assert (s.ci_low, s.ci_high) == (100.0 * expit(logit - half), 100.0 * expit(logit + half))  # to the bit
        assert bounded_summary(rates, bounds=RATE_BOUNDS) == s  # a rate is the two-sided kind on 0..100
    times = np.array([0.1, 0.1, 0.2, 0.1, 9.0, 0.3])
    t = describe(times)
    f = math.exp(sps.t.ppf(0.975, 5) * (t.sd / math.sqrt(6)) / t.mean)
    s = bounded_summary(times, kind="nonnegative")
    assert (s.ci_low, s.ci_high) == (t.mean / f, t.mean * f)
    assert bounded_summary(times, bounds=NONNEGATIVE) == s
    assert bounded_summary(times, bounds=(-math.inf, math.inf)) == describe(times) == bounded_summary(times, kind=None)


def test_edge_cases():
    one = bounded_summary([120.0], bounds=(0.0, CAP))
    assert one.n == 1 and math.isnan(one.sd) and math.isnan(one.ci_low) and math.isnan(one.ci_high)
    flat = bounded_summary([42.0] * 4, bounds=(0.0, CAP))
    assert (flat.ci_low, flat.ci_high, flat.sd) == (42.0, 42.0, 0.0)
    nobody = bounded_summary([0.0] * 3, bounds=(0.0, 0.0))  # no occupants to count: both bounds at once
    assert (nobody.mean, nobody.ci_low, nobody.ci_high) == (0.0, 0.0, 0.0)
    # round-off past a bound is on it; anything further is an error, not a wider interval
    edge = bounded_summary([CAP + 1e-10, CAP, CAP - 60.0], bounds=(0.0, CAP))
    assert edge.max == CAP and edge.ci_high <= CAP
    with pytest.raises(StatsError, match=r"outside the quantity's bounds \[0, 300\]"):
        bounded_summary([CAP + 0.1, 250.0], bounds=(0.0, CAP))
    with pytest.raises(StatsError, match="outside"):
        bounded_summary([-1.0, 3.0], kind="nonnegative")
    with pytest.raises(StatsError, match="outside"):
        bounded_summary([101.0, 3.0], kind="rate")
    with pytest.raises(StatsError, match="finite"):
        bounded_summary([math.nan, 3.0], bounds=(0.0, CAP))
    for kwargs in (
        {"bounds": (5.0, 1.0)},
        {"kind": "bounded"},
        {"kind": "rate", "bounds": (0, 1)},
        {"kind": "percent"},
    ):
        with pytest.raises(ValueError):
            bounded_summary([1.0, 2.0], **kwargs)


def test_difference_bounds():
    assert difference_bounds(RATE_BOUNDS, RATE_BOUNDS) == Bounds(-100.0, 100.0)
    assert difference_bounds((0.0, 300.0), (0.0, 120.0)) == (-300.0, 120.0)  # mean(b) - mean(a)
    assert difference_bounds(NONNEGATIVE, NONNEGATIVE) == (-math.inf, math.inf)
    assert difference_bounds(None, RATE_BOUNDS) is None


def test_clip_interval():
    assert clip_interval(-130.0, 40.0, (-100.0, 100.0)) == (-100.0, 40.0)
    assert clip_interval(-3.0, 4.0, (-100.0, 100.0)) == (-3.0, 4.0)
    assert clip_interval(-300.0, 500.0, None) == (-300.0, 500.0)
    lo, hi = clip_interval(math.nan, math.nan, (-100.0, 100.0))
    assert math.isnan(lo) and math.isnan(hi)
    with pytest.raises(StatsError):
        clip_interval(90.0, 130.0, (-100.0, 100.0), estimate=110.0)


@pytest.mark.parametrize("n", NS)
def test_paired_and_welch_intervals_are_cut_to_the_range_of_a_difference(n):
    # evacuation of two designs over n shared incidents: wildly different in one incident
    a = np.array([100.0] + [0.0] * (n - 1))
    b = np.array([0.0] + [100.0] * (n - 1))
    plain, cut = pr.paired_difference(a, b), pr.paired_difference(a, b, bounds=(-100.0, 100.0))
    assert plain.ci_high > 100.0 or plain.ci_low < -100.0  # the t interval says something impossible
    assert -100.0 <= cut.ci_low <= cut.mean <= cut.ci_high <= 100.0
    assert cut.ci_low == max(plain.ci_low, -100.0) and cut.ci_high == min(plain.ci_high, 100.0)
    assert -100.0 <= cut.welch_low <= cut.welch_high <= 100.0
    assert (cut.welch_low, cut.welch_high) == (max(plain.welch_low, -100.0), min(plain.welch_high, 100.0))
    assert (cut.mean, cut.sd, cut.t, cut.p, cut.p_wilcoxon) == (
        plain.mean,
        plain.sd,
        plain.t,
        plain.p,
        plain.p_wilcoxon,
    )
    assert pr.welch_interval(a, b, bounds=(-100.0, 100.0)) == (cut.welch_low, cut.welch_high)
    est, lo, hi = mean_difference(b, a, bounds=(-100.0, 100.0))
    _, plo, phi = mean_difference(b, a)
    assert (lo, hi) == (max(plo, -100.0), min(phi, 100.0)) and lo <= est <= hi <= 100.0
    assert phi > 100.0 or plo < -100.0


def test_tukey_and_pairwise_intervals_are_cut_to_the_range_of_a_difference():
    from asi_design.analysis.summary import compare

    groups = {"a": [0.0, 100.0], "b": [100.0, 100.0], "c": [0.0, 0.0]}  # two runs each, as far apart as rates go
    plain, cut = compare(groups, study_rounding=False), compare(groups, study_rounding=False, bounds=(-100.0, 100.0))
    assert any(t["ci95"][0] < -100.0 or t["ci95"][1] > 100.0 for t in plain["tukey"])
    for p, c in zip(plain["tukey"], cut["tukey"]):
        assert c["ci95"] == [max(p["ci95"][0], -100.0), min(p["ci95"][1], 100.0)]
        assert (c["mean_diff"], c["p_adj"], c["reject"]) == (p["mean_diff"], p["p_adj"], p["reject"])
    assert (cut["F"], cut["p"]) == (plain["F"], plain["p"])
    rows = pr.pairwise_paired(groups, bounds=(-100.0, 100.0))
    ref = pr.pairwise_paired(groups)
    assert any(r["ci95"][0] < -100.0 or r["ci95"][1] > 100.0 for r in ref)
    assert all(-100.0 <= r["ci95"][0] <= r["mean_diff"] <= r["ci95"][1] <= 100.0 for r in rows)
    assert np.array_equal([r["p_holm"] for r in rows], [r["p_holm"] for r in ref], equal_nan=True)


def test_differences_inside_their_range_are_left_alone():
    rng = np.random.default_rng(3)
    a = rng.normal(60, 5, 30)
    b = a + rng.normal(2, 1, 30)
    plain, cut = pr.paired_difference(a, b), pr.paired_difference(a, b, bounds=(-100.0, 100.0))
    assert (cut.ci_low, cut.ci_high, cut.welch_low, cut.welch_high) == (
        plain.ci_low,
        plain.ci_high,
        plain.welch_low,
        plain.welch_high,
    )
    assert mean_difference(a, b, bounds=(-100.0, 100.0)) == mean_difference(a, b)
    same = pr.paired_difference([100.0, 100.0], [100.0, 100.0], bounds=(-100.0, 100.0))
    assert (same.ci_low, same.ci_high) == (0.0, 0.0)
    with pytest.raises(StatsError):  # bounds that the data break are an error, not an empty interval
        pr.paired_difference([0.0, 0.0], [150.0, 160.0], bounds=(-100.0, 100.0))


# the case that started it: ten incidents of the default preset near its 300 s armed response,
# through the summary every report prints


def _incidents(durations, *, sim=None):
    from asi_design.analysis.summary import VariantRuns
    from asi_design.runs.variant import make_variant
    from tests.conftest import build_small_plan

    v = make_variant(build_small_plan(), name="small", shooter="greedy", sim=sim)
    metrics = []
    for k, d in enumerate(durations):
        evac = 10 - k % 3
        metrics.append(
            {
                "evacuation_rate": evac / 12,
                "harm_rate": (k % 3) / 12,
                "sheltered_rate": 2 / 12,
                "in_building_rate": 0.0,
                "occupants": 12,
                "evacuated": evac,
                "harmed": k % 3,
                "sheltered": 2,
                "in_building": 0,
                "reached_hiding": 2,
                "time_to_first_harm": d - 1.0 if k % 3 else None,
                "evacuated_50_s": min(d, 40.0 + k),
                "evacuated_90_s": d,
                "duration": d,
                "steps": int(round(d * 10)),
                "end_reason": "response" if d == 300 else "nobody_left",
                "total_reward": 0.0,
                "exits_used": {"entrance": evac - 1, "exit-1": 1},
                "hiding_outcomes": {},
            }
        )
    return VariantRuns(variant=v, seed=1, metrics=metrics, run_indices=list(range(len(metrics))))


def test_incident_length_near_the_cap_stays_below_it_in_the_report():
    from asi_design.analysis.report import outcome_rows
    from asi_design.analysis.summary import incident_limit_s, metric_bounds, summarise

    durations = [300.0] * 8 + [151.5, 205.0]
    vr = _incidents(durations)
    assert incident_limit_s(vr.variant.sim) == 300.0
    t = describe(durations)
    assert t.ci_high > 300.0  # what the report used to print
    s = summarise(vr)
    lo, hi = s["duration_s"]["ci95"]
    assert lo < t.ci_low and hi < 300.0 and lo < s["duration_s"]["mean"] == t.mean < hi
    assert (lo, hi) == pytest.approx(_logit_reference(durations, 0.0, 300.0), rel=1e-12)
    for key in ("time_to_first_harm", "evacuated_50_s", "evacuated_90_s"):
        assert 0.0 <= s[key]["ci95"][0] <= s[key]["mean"] <= s[key]["ci95"][1] <= 300.0, key
    (row,) = [r for r in outcome_rows(s) if r[0] == "incident length, s"]
    assert row[2] == f"[{lo:.1f}, {hi:.1f}]" and float(row[2].split(", ")[1].rstrip("]")) <= 300.0
    assert metric_bounds("exits_used", vr) == (0.0, 12.0) and metric_bounds("harm_rate", vr) == (0.0, 100.0)
    assert metric_bounds("exposure_s", vr) == (0.0, math.inf) and metric_bounds("no_such_metric", vr) is None


def test_the_cap_is_the_variants_own_incident_limit():
    from asi_design.analysis.summary import incident_limit_s, summarise
    from asi_design.sim.config import SimConfig

    assert incident_limit_s(SimConfig.preset("paper")) == 300.0  # nobody responds: the time cap
    assert incident_limit_s(SimConfig(response_time=None, time_cap=450.0)) == 450.0
    assert incident_limit_s(SimConfig(response_time=600.0)) == 300.0  # a response after the cap never comes
    durations = [120.0] * 7 + [64.0, 80.5, 101.0]  # responders at 120 s
    vr = _incidents(durations, sim={"response_time": 120.0})
    assert incident_limit_s(vr.variant.sim) == 120.0
    _lo, hi = summarise(vr)["duration_s"]["ci95"]
    assert describe(durations).ci_high > 120.0 and hi < 120.0
    with pytest.raises(StatsError, match="outside"):  # runs that outlast the limit are the wrong runs
        summarise(_incidents([130.0] * 3 + [90.0], sim={"response_time": 120.0}))


def test_an_unbounded_range_leaves_the_interval_as_it_is():
    """Differences of two quantities with no upper bound (plugin metrics that cannot be negative) span -inf..inf."""
    span = difference_bounds((0.0, math.inf), (0.0, math.inf))
    assert (span.lo, span.hi) == (-math.inf, math.inf)
    assert clip_interval(-5.0, 12.5, span, estimate=3.0) == (-5.0, 12.5)
