"""Covariate adjustment: narrower intervals from what a run's draws fix before the incident.

Part of a run's outcome is decided before anything moves: where the shooter starts and who
stands near it (:mod:`asi_design.runs.covariates` computes such numbers from a simulator reset).
A covariate ``x`` that does not depend on the design can take that part out of the spread of an
estimate without biasing it. Two estimators, each the right one for its design:

- **Independent groups** (the exits study, ``--independent``): :func:`independent_adjusted_difference`.
  Each group's mean is moved to where it would be had its covariates averaged the same, so the
  luck of one group drawing more people near the shooter no longer reads as a design effect.
  The variance falls by the share of the outcome's variance ``x`` explains (``1 - R^2``).
- **Paired runs** (compare, batch: common random numbers): :func:`paired_adjusted_difference`.
  Run ``i`` of every design shares its draws, so ``x_i`` is the same in both arms and its common
  effect already cancels in the difference ``d_i``: regressing ``d`` on ``x`` can only remove the
  part of ``x``'s effect that *differs* between the designs (blocking exit-5 makes the people
  near exit-5 matter), and only if the covariate's **population mean is known**. Centred on the
  sample's own mean the adjustment is exactly zero (the estimate stays ``mean(d)``) and the
  regression's smaller standard error would be wrong: it is conditional on the sample's
  covariates. The mean is known here, to any precision, because ``x`` is a function of the
  draws alone (:func:`asi_design.runs.covariates.covariate_mean` averages resets of other run
  indices): the classic control variate of simulation.

:func:`control_variate_mean` is the one-arm building block (a single design's rate).

Every estimator returns an :class:`Adjusted` with the plain estimate beside it and their
variance ratio, the factor by which the adjustment changes the runs a given CI width needs.
None of them can be biased by a covariate that does not depend on the design (the adjustment
has mean zero up to ``O(1/n)`` from the estimated slope); ``tests/analysis/test_adjust.py``
checks the bias and the coverage with known differences. A covariate measured after the
incident starts (the first room the shooter enters) is not such a covariate: the design moves
it, and adjusting for it biases the difference (``docs/variance.md``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from asi_design.analysis._dist import t_ppf
from asi_design.analysis.stats import StatsError

__all__ = ["Adjusted", "control_variate_mean", "independent_adjusted_difference", "paired_adjusted_difference"]


@dataclass(frozen=True, kw_only=True)
class Adjusted:
    """A covariate-adjusted mean or difference, with the plain one it replaces.

    Attributes:
        estimate: the adjusted mean (difference: variant minus baseline).
        se: its standard error.
        ci_low, ci_high: the t interval at the confidence asked.
        df: the interval's degrees of freedom (Welch-Satterthwaite for independent groups).
        plain, plain_se: the unadjusted estimate and its standard error (mean, paired t, Welch).
        variance_ratio: ``se**2 / plain_se**2``: the adjusted estimate needs this fraction of
            the plain one's runs for the same CI width (below 1: fewer runs).
        beta: the slopes used, per covariate (0 for a column dropped as constant or collinear);
            for a difference the variant's minus the baseline's (paired, or independent with a
            known mean) or the pooled slope (independent, no known mean).
        n: runs used (both arms of a difference of independent groups; pairs when paired).
        method: ``control variate``, ``paired control variate``, ``separate slopes`` or ``ancova``.
    """

    estimate: float
    se: float
    ci_low: float
    ci_high: float
    df: float
    plain: float
    plain_se: float
    variance_ratio: float
    beta: tuple[float, ...]
    n: int
    method: str


# ---------------------------------------------------------------------- the estimators
def control_variate_mean(y, x, *, x_mean, x_mean_cov=None, confidence: float = 0.95) -> Adjusted:
    """The mean of ``y`` adjusted to the covariates' known mean: ``mean(y) - beta (mean(x) - mu)``.

    ``beta`` is the least-squares slope of ``y`` on ``x``; the estimate is the regression's
    prediction at ``x = mu``. It is unbiased whatever the slope (the adjustment has mean zero
    when ``mean(x)`` does), and its variance is ``(1 - R^2)`` of the plain mean's plus the
    price of estimating ``beta`` (about ``k / n``) and of ``mu``'s own error (``x_mean_cov``).

    Args:
        y: ``(n,)`` outcomes of one design's runs.
        x: ``(n,)`` or ``(n, k)`` covariates of the same runs.
        x_mean: ``(k,)`` the covariates' population mean (``CovariateMean.mean``).
        x_mean_cov: ``(k, k)`` the covariance of ``x_mean`` as an estimate (``CovariateMean.cov``);
            ``None``: ``x_mean`` is exact.

    Raises:
        StatsError: mismatched lengths, non-finite values, or fewer runs than covariates + 2.
    """
    y, x, mu, mu_cov = _inputs(y, x, x_mean, x_mean_cov)
    fit = _fit_at(y, x, mu)
    var = fit.var + float(fit.beta @ mu_cov @ fit.beta)
    plain_se = _sd(y) / math.sqrt(y.size)
    return _result(
        fit.estimate, var, fit.df, float(y.mean()), plain_se, fit.beta, y.size, "control variate", confidence
    )


def paired_adjusted_difference(a, b, x, *, x_mean, x_mean_cov=None, confidence: float = 0.95) -> Adjusted:
    """``b - a`` run by run, with the paired differences adjusted to the covariates' known mean.

    :func:`control_variate_mean` of ``d = b - a``. With common random numbers ``x`` is the same
    for both arms (compute it on the baseline's world), and its effect common to both designs
    has already cancelled in ``d``; what is left to remove is the part of its effect the design
    changes (``beta`` here is the variant's slope minus the baseline's). Without a known mean
    there is nothing to gain (module docstring), hence ``x_mean`` is required. When the slopes
    are alike the ratio is about ``1 + k / n``: the adjustment costs a little, never much.

    Args:
        a, b: ``(n,)`` the baseline's and the variant's outcomes, run ``i`` with run ``i``.
        x: ``(n,)`` or ``(n, k)``: run ``i``'s covariates.
        x_mean, x_mean_cov: as for :func:`control_variate_mean`.

    Raises:
        StatsError: unequal counts, non-finite values, fewer pairs than covariates + 2.
    """
    a = np.asarray(a, float).ravel()
    b = np.asarray(b, float).ravel()
    if a.size != b.size:
        raise StatsError(f"paired values need equal counts, got {a.size} and {b.size}")
    r = control_variate_mean(b - a, x, x_mean=x_mean, x_mean_cov=x_mean_cov, confidence=confidence)
    return dataclasses.replace(r, method="paired control variate")


def independent_adjusted_difference(
    a, x_a, b, x_b, *, x_mean=None, x_mean_cov=None, confidence: float = 0.95
) -> Adjusted:
    """``mean(b) - mean(a)`` of independent groups, adjusted for the covariates.

    With ``x_mean`` (the covariates' known mean): each group's :func:`control_variate_mean`
    with its own slopes, and their difference ("separate slopes"; Lin 2013 when the mean is the
    pooled sample's). Separate slopes keep the estimate unbiased and efficient when the design
    changes a covariate's effect (the people near a blocked exit). Without ``x_mean``: the
    analysis of covariance, one slope pooled within the groups (CUPED), its difference
    ``(mean(b) - mean(a)) - beta (mean(x_b) - mean(x_a))``. Both remove what the groups' chance
    imbalance in ``x`` adds to the spread, the variance falling to about ``(1 - R^2)`` of Welch's.

    Args:
        a, b: the baseline's and the variant's outcomes (any lengths).
        x_a, x_b: their covariates, ``(n_a,)`` / ``(n_a, k)`` and ``(n_b,)`` / ``(n_b, k)``,
            computed the same way for both (on the baseline's world).
        x_mean, x_mean_cov: as for :func:`control_variate_mean`; ``None``: ANCOVA.

    Raises:
        StatsError: mismatched lengths, non-finite values, too few runs for the covariates.
    """
    a, xa, _, _ = _inputs(a, x_a, None, None)
    b, xb, _, _ = _inputs(b, x_b, None, None)
    if xa.shape[1] != xb.shape[1]:
        raise StatsError(f"both groups need the same covariates, got {xa.shape[1]} and {xb.shape[1]}")
    va, vb = _sd(a) ** 2 / a.size, _sd(b) ** 2 / b.size
    plain = float(b.mean() - a.mean())
    plain_se = math.sqrt(va + vb)
    n = a.size + b.size
    if x_mean is not None:
        _, _, mu, mu_cov = _inputs(a, xa, x_mean, x_mean_cov)
        fa, fb = _fit_at(a, xa, mu), _fit_at(b, xb, mu)
        dbeta = fb.beta - fa.beta
        var = fa.var + fb.var + float(dbeta @ mu_cov @ dbeta)
        df = (fa.var + fb.var) ** 2 / (fa.var**2 / fa.df + fb.var**2 / fb.df) if fa.var + fb.var > 0 else n - 2.0
        return _result(fb.estimate - fa.estimate, var, df, plain, plain_se, dbeta, n, "separate slopes", confidence)
    # ANCOVA: y = c + delta * group + beta (x - mean x) + e, one slope for both groups
    y = np.concatenate([a, b])
    g = np.concatenate([np.zeros(a.size), np.ones(b.size)])
    x = np.vstack([xa, xb])
    base = np.column_stack([np.ones(n), g])
    keep = _independent_columns(base, x - x.mean(axis=0))
    design = np.column_stack([base, x[:, keep] - x[:, keep].mean(axis=0)])
    df = n - design.shape[1]
    if df < 1:
        raise StatsError(f"{n} runs cannot fit {design.shape[1] - 2} covariates and two groups")
    coef, *_ = np.linalg.lstsq(design, y, rcond=None)
    resid = y - design @ coef
    s2 = float(resid @ resid) / df
    var = s2 * float(np.linalg.inv(design.T @ design)[1, 1])
    beta = np.zeros(x.shape[1])
    beta[keep] = coef[2:]
    return _result(float(coef[1]), var, df, plain, plain_se, beta, n, "ancova", confidence)


# ---------------------------------------------------------------------- helpers
@dataclass(frozen=True)
class _Fit:
    estimate: float  # the regression's prediction at x = mu
    var: float  # its variance given mu (s^2 (1/n + dx' Sxx^-1 dx))
    beta: np.ndarray  # (k,), zeros for dropped columns
    df: float


def _inputs(y, x, x_mean, x_mean_cov) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Checked float arrays: ``y (n,)``, ``x (n, k)``, ``mu (k,)``, ``mu_cov (k, k)``."""
    y = np.asarray(y, float).ravel()
    x = np.asarray(x, float)
    x = x.reshape(-1, 1) if x.ndim == 1 else x
    if x.ndim != 2 or x.shape[0] != y.size:
        raise StatsError(f"covariates need one row per run: {y.size} runs, covariates of shape {x.shape}")
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(x))):
        raise StatsError("outcomes and covariates must be finite (found NaN or inf)")
    k = x.shape[1]
    if y.size < k + 2:
        raise StatsError(f"{y.size} runs cannot fit {k} covariates (need at least {k + 2})")
    mu = np.zeros(k) if x_mean is None else np.asarray(x_mean, float).ravel()
    if mu.size != k:
        raise StatsError(f"the covariates' mean has {mu.size} values for {k} covariates")
    mu_cov = np.zeros((k, k)) if x_mean_cov is None else np.asarray(x_mean_cov, float).reshape(k, k)
    if not (np.all(np.isfinite(mu)) and np.all(np.isfinite(mu_cov))):
        raise StatsError("the covariates' mean must be finite")
    return y, x, mu, mu_cov


def _independent_columns(base: np.ndarray, xc: np.ndarray) -> list[int]:
    """Columns of ``xc`` that add rank to ``base`` and to those kept before them.

    A constant covariate (or one a sum of others) has no slope to estimate; kept, it would make
    the intercept, and with it the estimate, depend on how a solver splits the collinearity.
    """
    keep: list[int] = []
    cur = base
    rank = np.linalg.matrix_rank(cur)
    for j in range(xc.shape[1]):
        trial = np.column_stack([cur, xc[:, j]])
        r = np.linalg.matrix_rank(trial)
        if r > rank:
            keep.append(j)
            cur, rank = trial, r
    return keep


def _fit_at(y: np.ndarray, x: np.ndarray, mu: np.ndarray) -> _Fit:
    """Least squares of ``y`` on ``x`` (intercept), evaluated at ``x = mu``."""
    n = y.size
    xbar = x.mean(axis=0)
    xc = x - xbar
    keep = _independent_columns(np.ones((n, 1)), xc)
    xk = xc[:, keep]
    beta = np.zeros(x.shape[1])
    df = n - 1 - len(keep)
    if keep:
        sxx = xk.T @ xk
        b = np.linalg.solve(sxx, xk.T @ (y - y.mean()))
        beta[keep] = b
        resid = y - y.mean() - xk @ b
        dx = (xbar - mu)[keep]
        s2 = float(resid @ resid) / df
        var = s2 * (1.0 / n + float(dx @ np.linalg.solve(sxx, dx)))
    else:
        var = _sd(y) ** 2 / n
    estimate = float(y.mean() - beta @ (xbar - mu))
    return _Fit(estimate=estimate, var=var, beta=beta, df=float(df))


def _sd(y: np.ndarray) -> float:
    return float(y.std(ddof=1)) if y.size > 1 else 0.0


def _result(
    estimate: float,
    var: float,
    df: float,
    plain: float,
    plain_se: float,
    beta: np.ndarray,
    n: int,
    method: str,
    confidence: float,
) -> Adjusted:
    se = math.sqrt(max(var, 0.0))
    half = t_ppf(0.5 + confidence / 2, df) * se if se > 0 else 0.0
    ratio = se**2 / plain_se**2 if plain_se > 0 else math.nan
    return Adjusted(
        estimate=float(estimate),
        se=se,
        ci_low=float(estimate - half),
        ci_high=float(estimate + half),
        df=float(df),
        plain=float(plain),
        plain_se=float(plain_se),
        variance_ratio=float(ratio),
        beta=tuple(float(v) for v in beta),
        n=int(n),
        method=method,
    )
