"""Verdicts and their error rates.

The statistics are checked against scipy (paired and Welch t, the one-sided tests of TOST),
the four verdicts on data with a known difference, the family-wise error on thousands of
synthetic experiments with no difference or one exactly at the margin (rates of whole
occupants, as the simulator gives them).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps

from asi_design.analysis.summary import VariantRuns
from asi_design.analysis.verdicts import (
    VerdictRules,
    design_verdict,
    resolution,
    runs_needed,
    verdict_sentences,
    verdicts,
)
from asi_design.runs.variant import make_variant
from tests.elements.test_simulation import corridor_plan

_VARIANT_CACHE: dict[str, object] = {}


def _variant(name: str):
    if name not in _VARIANT_CACHE:
        _VARIANT_CACHE[name] = make_variant(corridor_plan(), name=name, shooter="greedy")
    return _VARIANT_CACHE[name]


def runs_of(name: str, harm: np.ndarray, evac: np.ndarray, indices=None) -> VariantRuns:
    """A variant's runs with the given harm and evacuation rates in percent."""
    metrics = [{"harm_rate": h / 100.0, "evacuation_rate": e / 100.0} for h, e in zip(harm, evac)]
    return VariantRuns(
        variant=_variant(name),
        seed=0,
        metrics=metrics,
        run_indices=list(indices) if indices is not None else list(range(len(metrics))),
    )


def _rates(rng, n, p_harm, p_evac, occupants=100):
    """Per-run rates of whole occupants: a run-level probability that varies, then a binomial count."""
    ph = np.clip(rng.beta(4, 4 / p_harm - 4, n), 0, 1)
    pe = np.clip(rng.beta(8, 8 / p_evac - 8, n), 0, 1)
    return (100.0 * rng.binomial(occupants, ph) / occupants, 100.0 * rng.binomial(occupants, pe) / occupants)


def _one(v, name, metric):
    return next(t for t in v.tests if t.variant == name and t.metric == metric)


def test_p_values_match_scipy_paired_and_welch():
    rng = np.random.default_rng(4)
    h0, e0 = _rates(rng, 40, 0.2, 0.7)
    h1, e1 = h0 + rng.normal(-1.5, 4.0, 40), e0 + rng.normal(1.0, 5.0, 40)
    base, other = runs_of("a", h0, e0), runs_of("b", h1, e1)
    margin = 2.0
    v = verdicts([base, other], paired=True, rules=VerdictRules(margin=margin))
    t = _one(v, "b", "harm_rate")
    d = h1 - h0
    assert t.p_zero == pytest.approx(sps.ttest_rel(h1, h0).pvalue, rel=1e-9)
    beyond = 2 * min(
        sps.ttest_1samp(d, margin, alternative="greater").pvalue, sps.ttest_1samp(d, -margin, alternative="less").pvalue
    )
    assert t.p_difference == pytest.approx(min(1.0, beyond), rel=1e-9)  # the minimum-effect test
    lower = sps.ttest_1samp(d, -margin, alternative="greater").pvalue
    upper = sps.ttest_1samp(d, margin, alternative="less").pvalue
    assert t.p_equivalence == pytest.approx(max(lower, upper), rel=1e-9)
    assert t.ci95 == pytest.approx(tuple(sps.ttest_rel(h1, h0).confidence_interval()), rel=1e-9)
    w = verdicts([base, runs_of("b", h1[:25], e1[:25])], paired=False, rules=VerdictRules(margin=margin))
    tw = _one(w, "b", "evacuation_rate")
    assert tw.n == (40, 25)
    assert tw.p_zero == pytest.approx(sps.ttest_ind(e1[:25], e0, equal_var=False).pvalue, rel=1e-9)
    beyond = 2 * min(
        sps.ttest_ind(e1[:25] - margin, e0, equal_var=False, alternative="greater").pvalue,
        sps.ttest_ind(e1[:25] + margin, e0, equal_var=False, alternative="less").pvalue,
    )
    assert tw.p_difference == pytest.approx(min(1.0, beyond), rel=1e-9)
    lo = sps.ttest_ind(e1[:25] + margin, e0, equal_var=False, alternative="greater").pvalue
    hi = sps.ttest_ind(e1[:25] - margin, e0, equal_var=False, alternative="less").pvalue
    assert tw.p_equivalence == pytest.approx(max(lo, hi), rel=1e-9)


def test_the_four_verdicts_on_known_differences():
    rng = np.random.default_rng(7)
    h0, e0 = _rates(rng, 60, 0.2, 0.7)
    base = runs_of("base", h0, e0)
    safer = runs_of("safer", np.clip(h0 - 8 + rng.normal(0, 2, 60), 0, 100), e0)  # 8 points fewer harmed
    worse = runs_of("worse", h0, np.clip(e0 - 10 + rng.normal(0, 3, 60), 0, 100))  # 10 points fewer out
    same = runs_of("same", h0.copy(), e0.copy())  # identical runs
    tiny = runs_of("tiny", h0 + 0.3 + rng.normal(0, 0.2, 60), e0 + rng.normal(0, 0.3, 60))  # real, below the margin
    noisy = runs_of("noisy", *_rates(rng, 60, 0.2, 0.7))  # unrelated runs
    v = verdicts([base, safer, worse, same, tiny, noisy], paired=True, rules=VerdictRules(margin=2.0))
    assert _one(v, "safer", "harm_rate").verdict == "safer"
    assert design_verdict(v.of("safer")) == "safer"
    assert _one(v, "worse", "evacuation_rate").verdict == "less safe"
    assert design_verdict(v.of("worse")) == "less safe"
    assert {t.verdict for t in v.of("same")} == {"equivalent"}
    t = _one(v, "tiny", "harm_rate")
    assert t.verdict == "equivalent" and t.p_zero < 1e-6  # a real difference, smaller than the margin
    assert "a real difference, smaller than the margin" in verdict_sentences(v)[3]
    n = _one(v, "noisy", "harm_rate")
    assert n.verdict == "not yet distinguishable"
    # the runs that would settle it follow the normal approximation at the family's Bonferroni level
    a = 0.05 / v.family
    gap = abs(abs(n.estimate) - 2.0)
    z = sps.norm.ppf(1 - a / (2 if abs(n.estimate) > 2.0 else 1)) + sps.norm.ppf(0.8)
    assert n.runs_to_settle == math.ceil((z * n.sd / gap) ** 2)
    assert n.runs_if_alike == math.ceil(((sps.norm.ppf(1 - a) + sps.norm.ppf(0.9)) * n.sd / 2.0) ** 2)
    assert v.family == 10
    lines = verdict_sentences(v)
    assert lines[0].startswith(
        "**safer** against base: safer (60 paired runs). Harm rate: safer, by more than 2 points (-"
    )
    assert "not yet distinguishable" in lines[-1] and "runs per design" in lines[-1]


def test_holm_over_the_family_withholds_a_verdict_one_test_alone_would_give():
    rng = np.random.default_rng(11)
    h0, e0 = _rates(rng, 50, 0.2, 0.7)
    d = rng.normal(0, 5, 50)
    d = (d - d.mean()) / d.std(ddof=1) * 5.0 - 2.6  # -2.6 points, SD 5: 2.1 points past a 0.5 margin
    base = runs_of("base", h0, e0)
    one = runs_of("one", h0 + d, e0)
    rules = VerdictRules(margin=0.5, metrics=("harm_rate",))
    alone = verdicts([base, one], paired=True, rules=rules)
    assert 0.0025 < _one(alone, "one", "harm_rate").p_difference < 0.05
    assert _one(alone, "one", "harm_rate").verdict == "safer"
    crowd = [runs_of(f"null{k}", h0 + rng.normal(0, 5, 50), e0) for k in range(19)]
    many = verdicts([base, one, *crowd], paired=True, rules=rules)
    assert many.family == 20
    assert _one(many, "one", "harm_rate").verdict == "not yet distinguishable"
    assert _one(many, "one", "harm_rate").p_difference_holm > 0.05


@pytest.mark.parametrize("paired", [True, False])
def test_no_false_verdict_beyond_alpha_when_designs_do_not_differ(paired):
    """2,000 experiments of two alike designs, 30 runs each, two rates: "safer" or "less safe" at most 5 % (+3 SE)."""
    rng = np.random.default_rng(2026 + paired)
    false = naive = 0
    trials = 2000
    for _ in range(trials):
        h0, e0 = _rates(rng, 30, 0.15, 0.8)
        h1, e1 = _rates(rng, 30, 0.15, 0.8)
        if paired:  # weakly correlated runs, as the learned shooter's are
            h1, e1 = 0.9 * h1 + 0.1 * h0, 0.9 * e1 + 0.1 * e0
        v = verdicts([runs_of("a", h0, e0), runs_of("b", h1, e1)], paired=paired, rules=VerdictRules())
        false += any(t.verdict in ("safer", "less safe") for t in v.tests)
        naive += any(t.p_zero < 0.05 for t in v.tests)  # what a report leading with p-values would flag
    assert false / trials <= 0.05 + 3 * math.sqrt(0.05 * 0.95 / trials)
    assert naive / trials > 0.08  # two uncorrected tests flag about a tenth of these alike designs


def test_no_false_claim_beyond_alpha_at_the_margin():
    """The true difference exactly at the margin: "equivalent", and "less safe" (beyond it), each at most 5 % (+3 SE)."""
    rng = np.random.default_rng(5)
    trials, equivalent, beyond = 2000, 0, 0
    for _ in range(trials):
        h0 = rng.normal(20, 6, 80)
        h1 = h0 + rng.normal(2.0, 6, 80)  # exactly M = 2 points more harm
        v = verdicts(
            [runs_of("a", h0, h0), runs_of("b", h1, h0)],
            paired=True,
            rules=VerdictRules(margin=2.0, metrics=("harm_rate",)),
        )
        equivalent += v.tests[0].verdict == "equivalent"
        beyond += v.tests[0].verdict == "less safe"
    bound = 0.05 + 3 * math.sqrt(0.05 * 0.95 / trials)
    assert equivalent / trials <= bound and beyond / trials <= bound
    assert beyond / trials > 0.005 and equivalent / trials > 0.005  # at the boundary the tests do err, rarely


def test_verdicts_converge_on_one_answer_for_a_real_difference_inside_the_margin():
    """+1 point of harm with a 2-point margin: more runs may settle it as equivalent, never as less safe
    (the claims concern disjoint ranges of the true difference), whichever seed."""
    for seed in range(30):
        rng = np.random.default_rng(seed)
        h0 = rng.normal(20, 6, 2000)
        h1 = h0 + rng.normal(1.0, 6, 2000)
        for n in (50, 200, 800, 2000):
            v = verdicts(
                [runs_of("a", h0[:n], h0[:n]), runs_of("b", h1[:n], h0[:n])],
                paired=True,
                rules=VerdictRules(margin=2.0, metrics=("harm_rate",)),
            )
            assert v.tests[0].verdict in ("equivalent", "not yet distinguishable")
    assert v.tests[0].verdict == "equivalent" and v.tests[0].p_zero < 1e-6


def test_runs_needed_formula_and_degenerate_spread():
    assert runs_needed(7.0, 2.0, alpha=0.05, power=0.8) == math.ceil(((1.959964 + 0.841621) * 3.5) ** 2)
    assert runs_needed(0.0, 2.0, alpha=0.05, power=0.8) is None
    assert runs_needed(5.0, 0.0, alpha=0.05, power=0.8) is None


def test_fewer_than_two_runs_is_not_yet_distinguishable_with_no_numbers():
    v = verdicts(
        [runs_of("a", np.array([10.0]), np.array([80.0])), runs_of("b", np.array([30.0]), np.array([60.0]))],
        paired=True,
    )
    assert {t.verdict for t in v.tests} == {"not yet distinguishable"}
    assert "fewer than two runs" in verdict_sentences(v)[0]


def test_paired_verdicts_use_the_runs_both_designs_have():
    rng = np.random.default_rng(3)
    h, e = _rates(rng, 100, 0.2, 0.7)
    base = runs_of("a", h, e)
    other = runs_of("b", h[:40] - 5, e[:40], indices=range(40))  # stopped after 40 runs (--decide)
    t = _one(verdicts([base, other], paired=True), "b", "harm_rate")
    assert t.n == 40 and t.estimate == pytest.approx(-5.0) and t.verdict == "safer"


def test_resolution_of_one_design():
    rng = np.random.default_rng(8)
    h, e = _rates(rng, 100, 0.12, 0.8)
    r = resolution(runs_of("a", h, e))
    sd = h.std(ddof=1)
    z = sps.norm.ppf(1 - 0.05 / 4) + sps.norm.ppf(0.8)
    assert r["rates"]["harm_rate"]["resolves_points"] == pytest.approx(2.0 + z * math.sqrt(2) * sd / 10.0)
    tost = sps.norm.ppf(1 - 0.05 / 2) + sps.norm.ppf(0.9)
    assert r["rates"]["harm_rate"]["runs_if_alike"] == math.ceil((tost * math.sqrt(2) * sd / 2.0) ** 2)
    assert r["rates"]["harm_rate"]["half_width"] == pytest.approx(sps.t.ppf(0.975, 99) * sd / 10.0)
    assert r["sentence"].startswith("What 100 runs can tell: harm rate")


def test_rules_are_checked():
    with pytest.raises(ValueError, match="margin"):
        VerdictRules(margin=0)
    with pytest.raises(ValueError, match="rates only"):
        VerdictRules(metrics=("exposure_s",))
