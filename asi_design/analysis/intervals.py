"""Confidence intervals of a mean that respect the quantity's bounds.

A plain t interval of a mean can reach below zero: the 95 % CI of time to first harm over a
handful of runs, of sight exposure in a design where the shooter rarely sees anyone, or of a
harm rate near 0 %. Such an interval says something impossible. Here the interval is computed
on a scale where the bound is unreachable and mapped back (the delta method, Casella & Berger,
*Statistical Inference*, 2002, section 5.5.4):

- a quantity that cannot be negative (a time, a count, an exposure): on the log scale of the
  mean, ``mean x/÷ exp(t SE / mean)``, so the interval lies above zero;
- a rate in percent (0-100): on the logit scale of the mean fraction ``p``,
  ``expit(logit p ± t SE / (p (1 - p)))``, so it lies within 0-100 %.

Far from the bound both agree with the t interval to a few hundredths of a point (evacuation
70 ± 9 % over 100 runs: t [68.21, 71.79], logit [68.18, 71.75]); near it they stretch away from
the bound instead of crossing it. A mean exactly at a bound (every run 0 %) gives the interval
[bound, bound]. Differences of means can be negative and keep the t interval.
"""

from __future__ import annotations

import math
from collections.abc import Sequence


from asi_design.analysis._dist import t_ppf
from asi_design.analysis.stats import Summary, describe

__all__ = ["bounded_summary", "BOUNDS_NOTE"]

BOUNDS_NOTE = ("CIs of rates are computed on the logit scale and those of times and other quantities that "
               "cannot be negative on the log scale (delta method), so no interval leaves the possible range.")


def bounded_summary(values: Sequence[float], *, kind: str | None, confidence: float = 0.95) -> Summary:
    """:func:`~asi_design.analysis.stats.describe` with the CI on the scale ``kind`` asks for.

    Args:
        values: one metric over runs.
        kind: ``"rate"`` (percent, 0-100: logit scale), ``"nonnegative"`` (log scale) or ``None``
            (the t interval, for quantities that may be negative).
    """
    s = describe(values, confidence=confidence)
    if kind is None or s.n < 2 or math.isnan(s.sd) or s.sd == 0.0:
        return s
    t = t_ppf(0.5 + confidence / 2, s.n - 1)
    se = s.sd / math.sqrt(s.n)
    if kind == "nonnegative":
        if s.mean <= 0.0:
            return s if s.mean < 0 else _at(s, 0.0)
        f = math.exp(t * se / s.mean)
        return _with(s, s.mean / f, s.mean * f)
    if kind == "rate":
        p = s.mean / 100.0
        if p <= 0.0 or p >= 1.0:
            return _at(s, s.mean)
        half = t * (se / 100.0) / (p * (1.0 - p))
        logit = math.log(p / (1.0 - p))
        return _with(s, 100.0 * _expit(logit - half), 100.0 * _expit(logit + half))
    raise ValueError(f"unknown interval kind {kind!r}")


def _expit(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-x)) if x >= 0 else math.exp(x) / (1.0 + math.exp(x))


def _with(s: Summary, lo: float, hi: float) -> Summary:
    return Summary(n=s.n, mean=s.mean, sd=s.sd, ci_low=lo, ci_high=hi, min=s.min, max=s.max)


def _at(s: Summary, bound: float) -> Summary:
    return _with(s, bound, bound)
