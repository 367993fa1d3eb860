"""Statistics the way the reference study reports them: ANOVA, effect sizes, Tukey HSD, power.

The study (Liu et al., sections 3-4) compares exit configurations with one-way ANOVAs and
reports each as ``F(df1, df2) = F, p, eta_p2, d``, where ``d = 2 f`` is Cohen's d derived from
Cohen's f. It sized its experiment with a G*Power sensitivity analysis. This module reproduces
those numbers with numpy/scipy only, so a design comparison made with asi-design can be read
side by side with the paper.

Degenerate data follow one rule: data that make a test meaningless (fewer than two groups, an
empty group, no within-group degrees of freedom, non-finite values) raise :class:`StatsError`;
data that make it well-defined but extreme (zero within-group variance) give ``inf``/``NaN`` as
documented on each function, because "every run of design A harmed exactly 30 people" is a
legitimate, if odd, outcome that a batch report should show rather than crash on.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import special

from asi_design.analysis._dist import f_sf, t_ppf
from asi_design.core.errors import AsiDesignError

__all__ = [
    "STUDY_ETA_DECIMALS",
    "AnovaResult",
    "PairwiseResult",
    "StatsError",
    "Summary",
    "anova_power",
    "describe",
    "effect_from_F",
    "effect_from_eta",
    "format_anova",
    "format_p",
    "one_way_anova",
    "sensitivity_f",
    "tukey_hsd",
]

# The study prints eta_p2 with three decimals and its d values are consistent with d being
# computed from that printed eta_p2 (see effect_from_F); this is the rounding format_anova copies.
STUDY_ETA_DECIMALS = 3


class StatsError(AsiDesignError):
    """The data cannot support the requested test (too few groups or runs, non-finite values)."""

    exit_code = 2


@dataclass(frozen=True, kw_only=True)
class Summary:
    """Mean, SD and t-based 95 % CI of one variant's metric.

    With ``n == 1`` the SD and CI are ``NaN`` (one run says nothing about spread); with zero
    spread the CI collapses onto the mean.
    """

    n: int
    mean: float
    sd: float
    ci_low: float
    ci_high: float
    min: float
    max: float


@dataclass(frozen=True, kw_only=True)
class AnovaResult:
    """A one-way ANOVA with the study's effect sizes.

    Attributes:
        F, p: the F statistic and its upper-tail p value.
        df_between, df_within: ``k - 1`` and ``N - k``.
        eta_p2: partial eta squared, SS_between / (SS_between + SS_within) (equal to eta
            squared in a one-way design).
        cohens_f: sqrt(eta_p2 / (1 - eta_p2)).
        d: 2 f, the study's conversion of f to Cohen's d.
        groups: per-group :class:`Summary`, in the order the groups were given.
    """

    F: float
    p: float
    df_between: int
    df_within: int
    eta_p2: float
    cohens_f: float
    d: float
    ss_between: float
    ss_within: float
    groups: dict[str, Summary] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class PairwiseResult:
    """One Tukey HSD comparison; ``mean_diff`` is mean(b) - mean(a), as statsmodels reports it."""

    a: str
    b: str
    mean_diff: float
    p_adj: float
    ci_low: float
    ci_high: float
    reject: bool


def _as_values(values, name: str = "values") -> np.ndarray:
    arr = np.asarray(values, dtype=float).ravel()
    if not np.all(np.isfinite(arr)):
        raise StatsError(f"group {name!r}: values must be finite (found NaN or inf)")
    return arr


def _as_groups(groups: Mapping[str, Sequence[float]], *, min_size: int) -> dict[str, np.ndarray]:
    if not isinstance(groups, Mapping):
        raise StatsError("groups must be a mapping of group name -> values")
    out = {str(k): _as_values(v, str(k)) for k, v in groups.items()}
    if len(out) < 2:
        raise StatsError(f"a comparison needs at least 2 groups, got {len(out)} ({', '.join(out) or 'none'})")
    for name, arr in out.items():
        if arr.size < min_size:
            raise StatsError(f"group {name!r} has {arr.size} value(s); this test needs at least {min_size}")
    return out


def describe(values: Sequence[float], *, confidence: float = 0.95) -> Summary:
    """Summarise one metric over the runs of one variant.

    The CI is the t interval mean +- t_{n-1} * sd / sqrt(n): runs are independent draws and their
    count (typically 100) is too small to pretend the SD is known.

    Raises:
        StatsError: no values, or a NaN/inf among them (a metric that could not be computed
            should be dropped by the caller, not silently averaged).
    """
    arr = _as_values(values)
    n = int(arr.size)
    if n == 0:
        raise StatsError("cannot describe an empty set of values")
    mean = float(arr.mean())
    if n == 1:
        sd = lo = hi = math.nan
    elif arr.min() == arr.max():  # exact, not round-off spread from summing identical values
        mean, sd, lo, hi = float(arr[0]), 0.0, float(arr[0]), float(arr[0])
    else:
        sd = float(arr.std(ddof=1))
        half = t_ppf(0.5 + confidence / 2, n - 1) * sd / math.sqrt(n)
        lo, hi = mean - half, mean + half
    return Summary(n=n, mean=mean, sd=sd, ci_low=lo, ci_high=hi, min=float(arr.min()), max=float(arr.max()))


def effect_from_eta(eta_p2: float) -> tuple[float, float]:
    """Cohen's f and the study's d = 2 f from partial eta squared (``inf`` when eta_p2 == 1)."""
    if math.isnan(eta_p2):
        return math.nan, math.nan
    if eta_p2 >= 1.0:
        return math.inf, math.inf
    f = math.sqrt(eta_p2 / (1.0 - eta_p2))
    return f, 2.0 * f


def effect_from_F(F: float, df1: int, df2: int, *, eta_decimals: int | None = None) -> tuple[float, float, float]:
    """Effect sizes from a reported F: ``(eta_p2, f, d)`` with eta_p2 = F df1 / (F df1 + df2).

    This is how the paper's figures can be checked from its text alone. Exactly, all six of the
    study's eta_p2 values are reproduced to three decimals, but three of its d values are not:
    F(2,2197)=27.796 gives d = 0.318 (paper 0.320), F(6,693)=13.233 gives 0.677 (paper 0.678),
    F(6,693)=2.308 gives 0.283 (paper 0.286). Those three match when d is computed from eta_p2
    *as printed* (three decimals): pass ``eta_decimals=3``. That rule in turn moves one other
    value: F(14,1485)=3.622 then gives d = 0.369 (paper 0.370, which the exact rule matches).
    F(2,2197)=177.466 (0.139, 0.804) and F(14,1485)=31.694 (0.230, 1.093) agree either way. So
    the study's d most likely came from its rounded eta_p2, with 3.622 the exception; no single
    rule reproduces all six.

    Args:
        F, df1, df2: the statistic and its degrees of freedom.
        eta_decimals: round eta_p2 to this many decimals before deriving f and d (the study's
            apparent convention is 3); ``None`` keeps full precision.
    """
    if df1 < 1 or df2 < 1:
        raise StatsError(f"degrees of freedom must be >= 1, got ({df1}, {df2})")
    if math.isnan(F):
        return math.nan, math.nan, math.nan
    if math.isinf(F):
        eta = 1.0
    else:
        eta = F * df1 / (F * df1 + df2)
    if eta_decimals is not None:
        eta = round(eta, eta_decimals)
    f, d = effect_from_eta(eta)
    return eta, f, d


def one_way_anova(groups: Mapping[str, Sequence[float]]) -> AnovaResult:
    """One-way between-groups ANOVA of a metric across variants, with the study's effect sizes.

    Groups may differ in size (a resumed or partly failed batch). A group of one run is allowed
    as long as some group has spread (df_within >= 1).

    Zero within-group variance (every run of every variant gave the same value per variant):
    F = inf, p = 0, eta_p2 = 1, f = d = inf when the means differ; all NaN when they do not.

    Raises:
        StatsError: fewer than 2 groups, an empty group, non-finite values, or no within-group
            degrees of freedom (every group a single run).
    """
    arrs = _as_groups(groups, min_size=1)
    k = len(arrs)
    n_total = sum(a.size for a in arrs.values())
    df_b, df_w = k - 1, n_total - k
    if df_w < 1:
        raise StatsError(f"ANOVA needs more values than groups ({n_total} values in {k} groups)")
    pooled = np.concatenate(list(arrs.values()))
    grand = pooled.mean()
    ss_b = float(sum(a.size * (a.mean() - grand) ** 2 for a in arrs.values()))
    ss_w = float(sum(((a - a.mean()) ** 2).sum() for a in arrs.values()))
    # Round-off can leave a few ulps of spread in identical values; treat that as zero.
    scale = (float(np.abs(pooled).max()) or 1.0) ** 2 * n_total
    if ss_w <= 1e-28 * scale:
        ss_w = 0.0
    if ss_b <= 1e-28 * scale:
        ss_b = 0.0
    if ss_w == 0.0:
        F = math.inf if ss_b > 0 else math.nan
        p = 0.0 if ss_b > 0 else math.nan
    else:
        F = (ss_b / df_b) / (ss_w / df_w)
        p = f_sf(F, df_b, df_w)
    total = ss_b + ss_w
    eta = ss_b / total if total > 0 else math.nan
    f, d = effect_from_eta(eta)
    return AnovaResult(
        F=float(F),
        p=p,
        df_between=df_b,
        df_within=df_w,
        eta_p2=eta,
        cohens_f=f,
        d=d,
        ss_between=ss_b,
        ss_within=ss_w,
        groups={name: describe(a) for name, a in arrs.items()},
    )


def tukey_hsd(groups: Mapping[str, Sequence[float]], *, alpha: float = 0.05) -> list[PairwiseResult]:
    """Tukey-Kramer HSD for every pair of groups, in input order (a before b).

    The numbers of :func:`scipy.stats.tukey_hsd` (Tukey-Kramer for unequal sizes), reported the
    way statsmodels' ``pairwise_tukeyhsd`` does: ``mean_diff = mean(b) - mean(a)`` with its
    ``1 - alpha`` simultaneous CI, ``reject`` when ``p_adj < alpha``. The studentized range
    distribution is integrated here, vectorised over all pairs (:func:`_studentized_range_cdf`),
    instead of by scipy's one adaptive double integral per pair: 0.1 s a pair there, a few
    milliseconds for all pairs here, with p values and critical values that agree with scipy's
    to about 1e-12 (``tests/analysis/test_stats.py`` compares the two on the study's group sizes).

    With zero pooled variance, a pair with different means gets p_adj = 0 and a zero-width CI,
    a pair with equal means p_adj = NaN and ``reject=False``.

    Raises:
        StatsError: fewer than 2 groups, a group with fewer than 2 values, non-finite values.
    """
    if not 0.0 < alpha < 1.0:
        raise StatsError(f"alpha must be in (0, 1), got {alpha}")
    arrs = _as_groups(groups, min_size=2)
    names = list(arrs)
    k = len(names)
    sizes = np.array([a.size for a in arrs.values()])
    means = np.array([np.mean(a) for a in arrs.values()])
    df = int(sizes.sum()) - k
    # scipy.stats.tukey_hsd's arithmetic, in its order, so the statistics match it bit for bit.
    mse = np.sum(np.array([np.var(a, ddof=1) for a in arrs.values()]) * (sizes - 1)) / df
    i, j = np.triu_indices(k, 1)
    normalize = 2 / sizes[0] if np.unique(sizes).size == 1 else 1 / sizes[j] + 1 / sizes[i]
    with np.errstate(divide="ignore", invalid="ignore"):
        stand_err = np.sqrt(normalize * mse / 2) * np.ones(i.size)
        diff = means[j] - means[i]
        t_stat = np.abs(means[i] - means[j]) / stand_err
    p = np.full(i.size, np.nan)
    ok = np.isfinite(t_stat)
    p[np.isinf(t_stat)] = 0.0
    p[ok] = 1.0 - _studentized_range_cdf(t_stat[ok], k, df)
    p = np.clip(p, 0.0, 1.0)
    radius = _studentized_range_ppf(1.0 - alpha, k, df) * stand_err
    return [
        PairwiseResult(
            a=names[a],
            b=names[b],
            mean_diff=float(d),
            p_adj=float(pv),
            ci_low=float(d - r),
            ci_high=float(d + r),
            reject=bool(pv < alpha) if not math.isnan(pv) else False,
        )
        for a, b, d, pv, r in zip(i, j, diff, p, radius)
    ]


# The studentized range distribution (Tukey 1953; Lund & Lund 1983, the double integral scipy
# also evaluates): P(Q <= q) = int_0^inf f_df(s) W(q s) ds, with f_df the density of
# chi_df / sqrt(df) and W(w) = k int phi(z) [Phi(z) - Phi(z - w)]^(k-1) dz the distribution of the
# range of k standard normals. Both integrals are composite Gauss-Legendre rules fixed in
# advance, so every pair of a Tukey test is one array operation: the z rule covers |z| <= 8.5
# (phi below 1e-16 of its peak) in 12 panels, the s rule works in u = log s (where the density
# is close to a normal of SD 1 / sqrt(2 df)) over the span where it exceeds e^-46 of its peak, in
# panels of 2 SD (4 SD from df = 100 on, where the normal shape is closer). Against scipy for
# k = 2-22, df = 1-99,999, q = 0.05-30: within 5e-12 at df = 1 and about 1e-13 from df = 2 on
# (scipy's own tolerance is 1e-11); halving every panel moves no value by more than 1e-15. From
# df = 100,000 on, scipy (and so this) takes df as infinite: W(q) alone.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_ASYMPTOTIC_DF = 100_000
_CHUNK = 2_000_000  # array elements per block of pairs


def _composite_rule(lo: float, hi: float, panels: int) -> tuple[np.ndarray, np.ndarray]:
    edges = np.linspace(lo, hi, panels + 1)
    half, mid = np.diff(edges)[:, None] / 2, (edges[:-1] + edges[1:])[:, None] / 2
    return (mid + half * _GL_X).ravel(), (half * _GL_W).ravel()


_Z, _Z_W = _composite_rule(-8.5, 8.5, 12)
_Z_PHI_W = _Z_W * np.exp(-_Z * _Z / 2) / math.sqrt(2 * math.pi)
_Z_PHI = special.ndtr(_Z)


def _range_cdf(w: np.ndarray, k: int) -> np.ndarray:
    """W(w): P(range of k standard normals <= w), elementwise over ``w`` (any shape)."""
    d = _Z_PHI - special.ndtr(_Z - w[..., None])
    np.maximum(d, 0.0, out=d)
    return k * (d ** (k - 1)) @ _Z_PHI_W


@functools.lru_cache(maxsize=64)
def _scale_rule(df: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes s and weights of the density of chi_df / sqrt(df), normalised on the nodes."""

    def log_f(u: float) -> float:  # log density of u = log s, less its value at the mode u = 0
        return df * u - df * (math.exp(2 * u) - 1) / 2

    lo, hi = -1.0, 1.0
    while log_f(lo) > -46.0:
        lo *= 2
    while log_f(hi) > -46.0:
        hi *= 2
    from scipy import optimize  # imported where it runs: only Tukey's test and power need a root

    u_lo = optimize.brentq(lambda u: log_f(u) + 46.0, lo, 0.0)
    u_hi = optimize.brentq(lambda u: log_f(u) + 46.0, 0.0, hi)
    sd = 1.0 / math.sqrt(2.0 * df)  # the u density is close to normal with this SD, the closer the larger df
    u, w = _composite_rule(u_lo, u_hi, math.ceil((u_hi - u_lo) / ((2.0 if df < 100 else 4.0) * sd)))
    f = w * np.exp(df * u - df * (np.exp(2 * u) - 1) / 2)
    return np.exp(u), f / f.sum()


def _studentized_range_cdf(q: np.ndarray, k: int, df: int) -> np.ndarray:
    """P(Q <= q) of the studentized range of ``k`` means with ``df`` degrees of freedom, for each ``q``."""
    q = np.asarray(q, float).ravel()
    if df >= _ASYMPTOTIC_DF:
        return np.clip(_range_cdf(q, k), 0.0, 1.0)
    s, f = _scale_rule(int(df))
    out = np.empty(q.size)
    step = max(1, _CHUNK // (s.size * _Z.size))
    for a in range(0, q.size, step):
        out[a : a + step] = _range_cdf(q[a : a + step, None] * s, k) @ f
    return np.clip(out, 0.0, 1.0)


def _studentized_range_ppf(p: float, k: int, df: int) -> float:
    """The ``p`` quantile of the studentized range (Brent's method on the CDF, to scipy's 1e-14)."""
    from scipy import optimize

    hi = 1.0
    while _studentized_range_cdf(np.array([hi]), k, df)[0] < p:
        hi *= 2.0
    return float(optimize.brentq(lambda x: _studentized_range_cdf(np.array([x]), k, df)[0] - p, 0.0, hi, xtol=1e-14))


def _check_design(k: int, n_total: int, alpha: float) -> None:
    if int(k) != k or k < 2:
        raise StatsError(f"need at least 2 groups, got {k}")
    if int(n_total) != n_total or n_total <= k:
        raise StatsError(f"total sample size must exceed the number of groups ({n_total} <= {k})")
    if not 0.0 < alpha < 1.0:
        raise StatsError(f"alpha must be in (0, 1), got {alpha}")


def anova_power(f: float, k: int, n_total: int, alpha: float = 0.05) -> float:
    """Power of a one-way ANOVA to detect Cohen's ``f`` with ``k`` groups and ``n_total`` runs.

    G*Power's "ANOVA: fixed effects, omnibus, one-way" model: noncentrality lambda = f^2 N,
    df1 = k - 1, df2 = N - k, power = P(F' > F_crit) under the noncentral F. f = 0 gives alpha
    exactly (scipy's ``ncf`` mishandles a noncentrality of exactly 0, so the central F is used).
    """
    _check_design(k, n_total, alpha)
    if not (f >= 0.0):
        raise StatsError(f"effect size f must be >= 0, got {f}")
    df1, df2 = k - 1, n_total - k
    from scipy import stats as _st  # the noncentral F: only power analyses need scipy.stats

    crit = _st.f.isf(alpha, df1, df2)
    lam = f * f * n_total
    if lam == 0.0:
        return float(alpha)
    return float(min(1.0, max(0.0, _st.ncf.sf(crit, df1, df2, lam))))


def sensitivity_f(k: int, n_total: int, alpha: float = 0.05, power: float = 0.8) -> float:
    """The smallest Cohen's f a one-way ANOVA detects with the given power (a sensitivity analysis).

    The study's sizing: 22 configurations x 100 runs, alpha 0.05, power 0.8 gives f = 0.099
    (G*Power 3.1). The paper's text says "an alpha of 0.5"; that is a typo for 0.05 (alpha 0.5
    would give f of about 0.05, and 0.05 reproduces the reported 0.099).

    Solved with Brent's method on ``anova_power(f) - power``, which is strictly increasing in f.
    """
    _check_design(k, n_total, alpha)
    if not alpha < power < 1.0:
        raise StatsError(f"power must be in (alpha, 1) = ({alpha}, 1), got {power}")
    from scipy import optimize

    g = lambda f: anova_power(f, k, n_total, alpha) - power
    hi = 1.0
    while g(hi) < 0:  # tiny designs need large f
        hi *= 2.0
        if hi > 1e6:
            raise StatsError(f"no effect size reaches power {power} with {k} groups and N = {n_total}")
    return float(optimize.brentq(g, 0.0, hi, xtol=1e-12, rtol=1e-12))


def format_p(p: float) -> str:
    """``p < 0.001`` below a thousandth, else ``p = 0.033``, as the study prints p values."""
    if math.isnan(p):
        return "p = nan"
    return "p < 0.001" if p < 0.001 else f"p = {p:.3f}"


def format_anova(result: AnovaResult, *, study_rounding: bool = True) -> str:
    """One ANOVA in the study's style: ``F(2, 2197) = 27.796, p < 0.001, eta_p2 = 0.025, d = 0.320``.

    Args:
        result: the ANOVA to print.
        study_rounding: derive the printed d from the printed (3-decimal) eta_p2, as the study
            evidently did, so the line is internally consistent and comparable with the paper;
            ``False`` prints d at full precision (see :func:`effect_from_F` for the difference).
    """
    eta = result.eta_p2
    d = result.d
    if study_rounding and not math.isnan(eta):
        eta = round(eta, STUDY_ETA_DECIMALS)
        d = effect_from_eta(eta)[1]
    return (
        f"F({result.df_between}, {result.df_within}) = {result.F:.3f}, {format_p(result.p)}, "
        f"eta_p2 = {eta:.3f}, d = {d:.3f}"
    )
