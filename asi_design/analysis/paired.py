"""Paired statistics: comparing designs that ran the same incidents.

In a paired batch run ``i`` of every variant shares its random draws (the same occupants at the
same places with the same speeds, the same shooter spawn and policy noise; see
:mod:`asi_design.runs.variant`), so the variants are compared run by run, as repeated measures:
the difference ``b_i - a_i`` removes the incident-to-incident spread the designs have in common,
and its CI is much narrower than that of two independent groups of the same size.

- two variants: the paired t-test on the differences, and the Wilcoxon signed-rank test
  (no normality assumed; zero differences dropped, as Wilcoxon 1945 does);
- more: the one-way repeated-measures ANOVA (runs as subjects, variants as the within factor;
  with the Greenhouse-Geisser epsilon and corrected p) and the Friedman test, then every pair
  by paired t-test with Holm-adjusted p values (Holm 1979);
- each variant against the baseline (the first): the mean paired difference with its t CI,
  beside the Welch CI the same runs would give analysed as independent groups.

Numbers agree with scipy (``ttest_rel``, ``wilcoxon``) and statsmodels (``AnovaRM``,
``multipletests(method="holm")``), and the Greenhouse-Geisser epsilon with a published worked
example; the tests check them. Friedman's test of three variants or more is scipy's
``friedmanchisquare`` itself. Degenerate data (every difference zero) give NaN statistics and
p values rather than errors: "the designs gave identical runs" is a result a report should show.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from asi_design.analysis._dist import chi2_sf, f_sf, t_ppf, t_sf
from asi_design.analysis.intervals import clip_interval
from asi_design.analysis.stats import StatsError

__all__ = [
    "PairedDifference",
    "RepeatedAnova",
    "WelchSE",
    "friedman",
    "holm",
    "paired_difference",
    "pairwise_paired",
    "rm_anova",
    "welch_interval",
    "welch_se",
    "wilcoxon_p",
]


@dataclass(frozen=True, kw_only=True)
class PairedDifference:
    """``b - a`` over paired runs.

    Attributes:
        n: pairs; ``mean``, ``sd``: of the differences; ``ci_low``, ``ci_high``: the paired t
            interval of the mean difference (cut to the ``bounds`` :func:`paired_difference` had).
        t, df, p: the paired t-test (two-sided); NaN when every difference is the same.
        p_wilcoxon: the Wilcoxon signed-rank test (two-sided); NaN when every difference is 0.
        welch_low, welch_high: the Welch interval of ``mean(b) - mean(a)`` treating the runs as
            independent groups (what an unpaired design of the same size would report), cut
            to the same bounds.
    """

    n: int
    mean: float
    sd: float
    ci_low: float
    ci_high: float
    t: float
    df: int
    p: float
    p_wilcoxon: float
    welch_low: float
    welch_high: float

    @property
    def half_width(self) -> float:
        return (self.ci_high - self.ci_low) / 2.0

    @property
    def width(self) -> float:
        return self.ci_high - self.ci_low

    @property
    def welch_width(self) -> float:
        return self.welch_high - self.welch_low


@dataclass(frozen=True, kw_only=True)
class RepeatedAnova:
    """One-way repeated-measures ANOVA: ``F(df1, df2)``, p, partial eta squared, sphericity.

    ``eta_p2 = SS_conditions / (SS_conditions + SS_error)``; ``epsilon`` is the
    Greenhouse-Geisser estimate and ``p_gg`` the p value with both dfs multiplied by it.
    """

    F: float
    df1: int
    df2: int
    p: float
    eta_p2: float
    epsilon: float
    p_gg: float


def _pairs(a: Sequence[float], b: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    a = np.asarray(a, float).ravel()
    b = np.asarray(b, float).ravel()
    if a.size != b.size:
        raise StatsError(f"paired values need equal counts, got {a.size} and {b.size}")
    if a.size < 2:
        raise StatsError(f"a paired comparison needs at least 2 pairs, got {a.size}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise StatsError("paired values must be finite (found NaN or inf)")
    return a, b


class WelchSE(NamedTuple):
    """The standard error of ``mean(b) - mean(a)`` for independent groups and Welch's degrees of freedom."""

    se: float
    df: float


def welch_se(a: np.ndarray, b: np.ndarray) -> WelchSE:
    """Welch's SE and Satterthwaite's df of ``mean(b) - mean(a)``; both groups need 2 values or more.

    With no spread in either group the SE is 0 and the df the pooled ``n_a + n_b - 2``.
    """
    va, vb = float(a.var(ddof=1)) / a.size, float(b.var(ddof=1)) / b.size
    se = math.sqrt(va + vb)
    if se == 0.0:
        return WelchSE(0.0, float(a.size + b.size - 2))
    return WelchSE(se, (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1)))


def welch_interval(
    a: Sequence[float], b: Sequence[float], *, confidence: float = 0.95, bounds: tuple[float, float] | None = None
) -> tuple[float, float]:
    """The Welch t interval of ``mean(b) - mean(a)`` for independent groups.

    Args:
        bounds: ``(lo, hi)``, the range the difference can take (a difference of rates in
            percent: -100..100; see :func:`~asi_design.analysis.intervals.difference_bounds`):
            the interval is cut to it. A t interval of few, spread runs can reach past it, which
            says something impossible; cutting a CI to the parameter space keeps its coverage,
            as the true difference always lies inside. ``None``: the plain Welch interval.

    Raises:
        StatsError: with ``bounds``, a difference of means outside them (the bounds are wrong).
    """
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    diff = float(b.mean() - a.mean())
    se, df = welch_se(a, b)
    if se == 0.0:
        return clip_interval(diff, diff, bounds, estimate=diff)
    half = t_ppf(0.5 + confidence / 2, df) * se
    return clip_interval(diff - half, diff + half, bounds, estimate=diff)


def wilcoxon_p(d: np.ndarray) -> float:
    """Two-sided Wilcoxon signed-rank p of differences ``d`` (zeros dropped); NaN if all are 0.

    The exact null distribution when the non-zero differences are at most 50 and untied, else
    the normal approximation with scipy's tie correction (scipy's "auto" would run a permutation
    test of about half a second for small tied samples; rates of whole occupants tie often).
    """
    nz = d[d != 0]
    if nz.size == 0:
        return math.nan
    exact = nz.size <= 50 and np.unique(np.abs(nz)).size == nz.size
    from scipy import stats as _st  # half a second to import: only comparisons of two variants need it

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "sample size too small for normal approximation"
        if exact:
            return float(_st.wilcoxon(nz, method="exact").pvalue)
        try:
            return float(_st.wilcoxon(nz, method="asymptotic").pvalue)
        except ValueError:  # scipy < 1.13 calls it "approx"
            return float(_st.wilcoxon(nz, method="approx").pvalue)


def paired_difference(
    a: Sequence[float], b: Sequence[float], *, confidence: float = 0.95, bounds: tuple[float, float] | None = None
) -> PairedDifference:
    """``b - a`` run by run: mean, paired t CI and test, Wilcoxon, and the unpaired Welch CI.

    Args:
        bounds: ``(lo, hi)``, the range the mean difference can take (rates in percent:
            -100..100): both the paired and the Welch interval are cut to it (see
            :func:`welch_interval` for why that keeps their coverage). The test statistics and
            p values do not change. ``None``: the plain t intervals.

    Raises:
        StatsError: unequal counts, fewer than 2 pairs, non-finite values; with ``bounds``, a
            mean difference outside them.
    """
    a, b = _pairs(a, b)
    d = b - a
    n = int(d.size)
    mean = float(d.mean())
    if d.min() == d.max():  # every run moved by exactly the same amount (often: not at all)
        sd = 0.0
        lo = hi = float(d[0])
        t = p = math.nan
    else:
        sd = float(d.std(ddof=1))
        se = sd / math.sqrt(n)
        half = t_ppf(0.5 + confidence / 2, n - 1) * se
        lo, hi = mean - half, mean + half
        t = mean / se
        p = 2.0 * t_sf(abs(t), n - 1)
    lo, hi = clip_interval(lo, hi, bounds, estimate=mean)
    w_lo, w_hi = welch_interval(a, b, confidence=confidence, bounds=bounds)
    return PairedDifference(
        n=n,
        mean=mean,
        sd=sd,
        ci_low=lo,
        ci_high=hi,
        t=float(t),
        df=n - 1,
        p=p,
        p_wilcoxon=wilcoxon_p(d),
        welch_low=w_lo,
        welch_high=w_hi,
    )


def _matrix(groups: Mapping[str, Sequence[float]]) -> np.ndarray:
    """``(n runs, k variants)`` from equally long groups."""
    arrs = [np.asarray(v, float).ravel() for v in groups.values()]
    if len(arrs) < 2:
        raise StatsError(f"a comparison needs at least 2 variants, got {len(arrs)}")
    n = arrs[0].size
    if any(a.size != n for a in arrs):
        raise StatsError(
            f"repeated measures need the same runs of every variant (counts {', '.join(str(a.size) for a in arrs)})"
        )
    if n < 2:
        raise StatsError(f"repeated measures need at least 2 runs, got {n}")
    m = np.column_stack(arrs)
    if not np.all(np.isfinite(m)):
        raise StatsError("values must be finite (found NaN or inf)")
    return m


def rm_anova(groups: Mapping[str, Sequence[float]]) -> RepeatedAnova:
    """One-way repeated-measures ANOVA over runs (subjects) and variants (conditions).

    ``SS_conditions = n sum_j (mean_j - grand)^2``, ``SS_subjects = k sum_i (mean_i - grand)^2``,
    ``SS_error = SS_total - SS_conditions - SS_subjects``; ``F = (SS_c / (k-1)) / (SS_e / ((n-1)(k-1)))``.
    No error variance (every run moved by the same amount): F = inf, p = 0 when the means
    differ; all NaN when they do not.
    """
    m = _matrix(groups)
    n, k = m.shape
    grand = m.mean()
    ss_c = float(n * ((m.mean(axis=0) - grand) ** 2).sum())
    ss_s = float(k * ((m.mean(axis=1) - grand) ** 2).sum())
    ss_t = float(((m - grand) ** 2).sum())
    ss_e = max(ss_t - ss_c - ss_s, 0.0)
    df1, df2 = k - 1, (n - 1) * (k - 1)
    tiny = 1e-24 * (float(np.abs(m).max()) or 1.0) ** 2 * m.size  # round-off of identical values is no spread
    ss_c, ss_e = (0.0 if x <= tiny else x for x in (ss_c, ss_e))
    if ss_e == 0.0:
        F = math.inf if ss_c > 0 else math.nan
        p = 0.0 if ss_c > 0 else math.nan
        return RepeatedAnova(F=F, df1=df1, df2=df2, p=p, eta_p2=1.0 if ss_c > 0 else math.nan, epsilon=math.nan, p_gg=p)
    F = (ss_c / df1) / (ss_e / df2)
    p = f_sf(F, df1, df2)
    eps = _gg_epsilon(m)
    p_gg = f_sf(F, df1 * eps, df2 * eps) if math.isfinite(eps) else p
    return RepeatedAnova(F=float(F), df1=df1, df2=df2, p=p, eta_p2=ss_c / (ss_c + ss_e), epsilon=eps, p_gg=p_gg)


def _gg_epsilon(m: np.ndarray) -> float:
    """Greenhouse-Geisser epsilon from the double-centred covariance of the conditions."""
    k = m.shape[1]
    if k < 3:
        return 1.0  # one difference: sphericity holds trivially
    s = np.cov(m, rowvar=False)
    c = s - s.mean(axis=0) - s.mean(axis=1)[:, None] + s.mean()
    denom = (k - 1) * float((c**2).sum())
    if denom <= 0:
        return math.nan
    return float(min(1.0, max(1.0 / (k - 1), np.trace(c) ** 2 / denom)))


def friedman(groups: Mapping[str, Sequence[float]]) -> tuple[float, int, float]:
    """Friedman's rank test over runs and variants: ``(chi2, df, p)``; NaN when every run ties.

    Three variants or more: scipy's ``friedmanchisquare`` (with its tie correction). It refuses
    two, where Friedman's statistic with that tie correction reduces to the sign test's
    chi-square, ``(W - L)^2 / (W + L)`` over the runs that differ (W: ``b`` above ``a``,
    L: below), so two variants are counted directly. Every run tied across the variants has no
    ranks to compare: NaN, as scipy's 0/0 would be, without its warning.
    """
    m = _matrix(groups)
    k = m.shape[1]
    if np.all(m == m[:, :1]):
        return math.nan, k - 1, math.nan
    if k == 2:
        d = m[:, 1] - m[:, 0]
        wins, losses = int((d > 0).sum()), int((d < 0).sum())
        chi2 = (wins - losses) ** 2 / (wins + losses)
        return float(chi2), 1, chi2_sf(chi2, 1)
    from scipy.stats import friedmanchisquare  # half a second to import: only the tests over variants need it

    res = friedmanchisquare(*m.T)
    return float(res.statistic), k - 1, float(res.pvalue)


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p values, in the input order; NaN stays NaN and is not counted."""
    p = np.asarray(p_values, float)
    out = np.full(p.size, math.nan)
    idx = np.flatnonzero(np.isfinite(p))
    m = idx.size
    if m == 0:
        return out.tolist()
    order = idx[np.argsort(p[idx], kind="stable")]
    running = 0.0
    for rank, j in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[j]))
        out[j] = running
    return out.tolist()


def pairwise_paired(
    groups: Mapping[str, Sequence[float]], *, alpha: float = 0.05, bounds: tuple[float, float] | None = None
) -> list[dict]:
    """Every pair (a before b, input order) by paired t-test, Holm-adjusted over the pairs.

    Returns dicts with ``a``, ``b``, ``mean_diff`` (b - a), ``ci95`` (unadjusted paired t CI,
    cut to ``bounds`` as :func:`paired_difference` does), ``p``, ``p_holm`` and ``reject``
    (``p_holm < alpha``).
    """
    _matrix(groups)
    names = list(groups)
    rows = []
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            d = paired_difference(groups[names[i]], groups[names[j]], bounds=bounds)
            rows.append({"a": names[i], "b": names[j], "mean_diff": d.mean, "ci95": [d.ci_low, d.ci_high], "p": d.p})
    for row, adj in zip(rows, holm([r["p"] for r in rows])):
        row["p_holm"] = adj
        row["reject"] = bool(adj < alpha) if math.isfinite(adj) else False
    return rows
