"""Which designs can be told apart (compact letters) and how likely each is the safest (bootstrap)."""

from __future__ import annotations

import numpy as np
import pytest

from asi_design.analysis import paired as pr
from asi_design.analysis import stats as st
from asi_design.analysis.ranking import letters_from_pairs, prob_best, ranking
from tests.analysis.test_verdicts import runs_of


def test_letters_follow_the_pairs_that_differ():
    # a < b < c < d; a-c, a-d, b-d differ: the classic staircase a, ab, bc, c
    assert letters_from_pairs(list("abcd"), [("a", "c"), ("a", "d"), ("b", "d")]) == {
        "a": "a",
        "b": "ab",
        "c": "bc",
        "d": "c",
    }
    assert letters_from_pairs(list("abc"), []) == {"a": "a", "b": "a", "c": "a"}
    assert letters_from_pairs(list("abc"), [("a", "b"), ("a", "c"), ("b", "c")]) == {"a": "a", "b": "b", "c": "c"}
    # a non-staircase: only b-c differ, a overlaps both
    assert letters_from_pairs(list("abc"), [("b", "c")]) == {"a": "ab", "b": "a", "c": "b"}


def test_prob_best_sums_to_one_and_finds_a_clear_winner():
    rng = np.random.default_rng(1)
    common = rng.normal(20, 5, 200)
    vals = [common + rng.normal(0, 1, 200), common - 3 + rng.normal(0, 1, 200), common + rng.normal(0, 1, 200)]
    p = prob_best(vals, paired=True, lower_is_better=True, seed=0)
    assert sum(p) == pytest.approx(1.0) and p[1] > 0.99
    # unpaired, the common spread hides the same 3 points less well but still favours it
    q = prob_best(vals, paired=False, lower_is_better=True, seed=0)
    assert sum(q) == pytest.approx(1.0) and 0.5 < q[1] < p[1] + 1e-9
    # identical designs share the win
    same = prob_best([common, common.copy()], paired=True, lower_is_better=False, seed=0)
    assert same == pytest.approx([0.5, 0.5])
    assert prob_best(vals, paired=True, lower_is_better=True, seed=0) == p  # same seed, same numbers


@pytest.mark.parametrize("paired", [True, False])
def test_ranking_orders_safest_first_and_letters_agree_with_the_pairwise_tests(paired):
    rng = np.random.default_rng(12)
    base = rng.normal(20, 5, 80)
    harm = {"a": base + rng.normal(0, 2, 80), "b": base - 6 + rng.normal(0, 2, 80), "c": base + rng.normal(0.3, 2, 80)}
    runs = [runs_of(k, np.clip(v, 0, 100), np.full(80, 70.0)) for k, v in harm.items()]
    r = ranking(runs, "harm_rate", paired=paired, seed=0)
    assert next(row["variant"] for row in r["rows"]) == "b"  # 6 points less harm: safest
    assert r["rows"][0]["p_safest"] > 0.99 and sum(row["p_safest"] for row in r["rows"]) == pytest.approx(1.0)
    groups = {k: np.clip(v, 0, 100) for k, v in harm.items()}
    if paired:
        differ = {(p["a"], p["b"]) for p in pr.pairwise_paired(groups) if p["reject"]}
    else:
        differ = {(p.a, p.b) for p in st.tukey_hsd(groups) if p.reject}
    letters = {row["variant"]: row["letters"] for row in r["rows"]}
    for a in harm:
        for b in harm:
            if a < b:
                assert ((a, b) in differ) == (not set(letters[a]) & set(letters[b]))
    assert r["cannot_tell_from_safest"] == ["b"]


def test_ranking_of_paired_designs_stopped_at_different_counts_uses_the_runs_each_pair_shares():
    rng = np.random.default_rng(21)
    base = rng.normal(20, 5, 200)
    a = runs_of("a", np.clip(base + rng.normal(0, 1, 200), 0, 100), np.full(200, 70.0))
    b = runs_of("b", np.clip(base[:50] - 4 + rng.normal(0, 1, 50), 0, 100), np.full(50, 70.0), indices=range(50))
    c = runs_of("c", np.clip(base + 0.2 + rng.normal(0, 1, 200), 0, 100), np.full(200, 70.0))
    r = ranking([a, b, c], "harm_rate", paired=True, seed=0)
    assert "each pair shares" in r["test"]
    assert [row["n"] for row in r["rows"]] == [50, 200, 200]  # b first, with its own 50 runs
    ref = pr.paired_difference(a.pct("harm_rate")[:50], b.pct("harm_rate"))
    assert ref.p < 1e-6 and set(r["rows"][0]["letters"]).isdisjoint(r["rows"][1]["letters"])
    assert sum(row["p_safest"] for row in r["rows"]) == pytest.approx(1.0)
    assert r["p_safest_runs"] == 50  # P(safest) over the runs all three have, resampled together
