"""The few distribution functions every report needs, from ``scipy.special`` alone.

``scipy.stats`` takes about half a second to import, a tenth of the main job's wall time, and a
report of one design needs nothing from it but t quantiles. These are the functions
``scipy.stats`` itself evaluates (``t.ppf`` is ``special.stdtrit``, ``t.sf`` is ``stdtr`` of the
negated value, ``f.sf`` is ``fdtrc``, ``chi2.sf`` is ``chdtrc``), so the numbers are the same to
the last bit (``tests/analysis/test_dist.py`` checks it). Tests that need more of
``scipy.stats`` (Wilcoxon, ranks, the noncentral F) import it where they run.
"""

from __future__ import annotations

from scipy import special

__all__ = ["chi2_sf", "f_sf", "t_ppf", "t_sf"]


def t_ppf(p: float, df: float) -> float:
    """The ``p`` quantile of Student's t with ``df`` degrees of freedom (``scipy.stats.t.ppf``)."""
    return float(special.stdtrit(df, p))


def t_sf(x: float, df: float) -> float:
    """P(T > x) for Student's t (``scipy.stats.t.sf``)."""
    return float(special.stdtr(df, -x))


def f_sf(x: float, df1: float, df2: float) -> float:
    """P(F > x) for Fisher's F (``scipy.stats.f.sf``)."""
    return float(special.fdtrc(df1, df2, x))


def chi2_sf(x: float, df: float) -> float:
    """P(X > x) for chi squared (``scipy.stats.chi2.sf``)."""
    return float(special.chdtrc(df, x))
