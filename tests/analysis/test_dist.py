"""The report's distribution functions are scipy.stats' own, to the last bit."""

from __future__ import annotations

import itertools

import pytest
from scipy import stats

from asi_design.analysis._dist import chi2_sf, f_sf, t_ppf, t_sf

DFS = [1, 2, 3, 4.5, 9, 19, 49, 99, 199, 999, 10_000]


@pytest.mark.parametrize("df", DFS)
def test_t_quantiles_equal_scipy_stats(df):
    for p in (0.5, 0.6, 0.8, 0.9, 0.95, 0.975, 0.99, 0.995, 0.9995):
        assert t_ppf(p, df) == float(stats.t.ppf(p, df)), p


@pytest.mark.parametrize("df", DFS)
def test_tail_probabilities_equal_scipy_stats(df):
    for x in (0.0, 0.1, 1.0, 1.96, 2.5, 10.0, 60.0):
        assert t_sf(x, df) == float(stats.t.sf(x, df)), x
        assert chi2_sf(x, df) == float(stats.chi2.sf(x, df)), x
    for x, df2 in itertools.product((0.2, 1.0, 3.1, 25.0), (1, 7, 98.5, 2_000)):
        assert f_sf(x, df, df2) == float(stats.f.sf(x, df, df2)), (x, df2)


def test_a_95_percent_t_quantile_has_the_textbook_value():
    assert t_ppf(0.975, 99) == pytest.approx(1.9842169515, abs=1e-9)
    assert t_sf(1.9842169515, 99) == pytest.approx(0.025, abs=1e-10)
