"""Confidence intervals of a mean that stay within the quantity's bounds.

A plain t interval of a mean, ``mean ± t SE`` (``SE = sd / sqrt(n)``, ``t`` the t quantile with
``n - 1`` degrees of freedom), can leave the range the quantity lives in: over a handful of runs
the interval of a harm rate near 0 % reaches below zero, and that of an incident length near the
incident's limit (the ``default`` preset's armed response) reaches past the limit, although no
run can. Such an interval says something impossible. Here the interval is computed on a scale
where the bounds are unreachable and mapped back (the delta method, Casella & Berger,
*Statistical Inference*, 2002, section 5.5.4); :class:`Bounds` says which scale:

- two finite bounds ``lo``, ``hi`` (a rate in percent, 0-100; a time within an incident, 0 to its
  limit; a count of occupants, 0 to their number): the logit scale of the mean's place between
  them, ``p = (mean - lo) / (hi - lo)``:
  ``lo + (hi - lo) expit(logit p ± t SE / ((hi - lo) p (1 - p)))``. The ``rate`` kind is this
  with 0 and 100;
- one finite bound (a plugin metric that cannot be negative: ``lo`` = 0, ``hi`` = inf): the log
  scale of the distance from it, ``lo + (mean - lo) x/÷ exp(t SE / (mean - lo))`` (mirrored for an
  upper bound alone);
- none: the t interval.

Far from the bounds these agree with the t interval to a few hundredths (evacuation 70 ± 9 % over
100 runs: t [68.21, 71.79], logit [68.18, 71.75]); near a bound they stretch away from it instead
of crossing it. Every interval contains the mean.

Edge cases, one rule each:

- one value: no interval (NaN), as :func:`~asi_design.analysis.stats.describe` gives;
- no spread (every run the same): ``[mean, mean]``, wherever the mean lies;
- a mean exactly at a bound (with the values inside the bounds, every run is then at it, so this
  is the case above): ``[bound, bound]``; bounds that coincide (no occupants to count) too;
- a value outside the bounds: :class:`~asi_design.analysis.stats.StatsError`. A bound is a fact
  about the quantity (no incident outlasts its limit), so a value past it means the bound or the
  data are wrong (runs made under another limit, a plugin that breaks its promise), and widening
  the interval to take it in would hide that. Values past a bound by floating-point round-off
  (:data:`ROUND_OFF` of the range) are taken as on it.

Differences of two bounded means (a rate difference lies within -100..100 points) keep their t
interval, paired or Welch, cut to the range the difference can take (:func:`clip_interval`;
:func:`difference_bounds` gives that range). Cutting a CI to the parameter space keeps its
coverage: the true difference always lies in that range, so it lies in the cut interval exactly
when it lies in the t interval.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from asi_design.analysis._dist import t_ppf
from asi_design.analysis.stats import StatsError, Summary, describe

__all__ = [
    "BOUNDS_NOTE",
    "NONNEGATIVE",
    "RATE_BOUNDS",
    "ROUND_OFF",
    "Bounds",
    "bounded_summary",
    "clip_interval",
    "difference_bounds",
]


class Bounds(NamedTuple):
    """The closed range ``lo..hi`` a quantity lies in; an infinite end is no bound on that side."""

    lo: float
    hi: float


#: A rate in percent.
RATE_BOUNDS = Bounds(0.0, 100.0)
#: A quantity that cannot be negative and has no upper bound (plugin metrics that say so).
NONNEGATIVE = Bounds(0.0, math.inf)
#: How far past a bound, as a fraction of the range (of the bound's size for a one-sided range,
#: at least 1), a value may lie and still count as on it: floating-point round-off, not data.
ROUND_OFF = 1e-9

_KINDS = {"rate": RATE_BOUNDS, "nonnegative": NONNEGATIVE}

BOUNDS_NOTE = (
    "CIs of rates (0-100 %), of times within an incident (0 to the incident's limit) and of counts of "
    "occupants (0 to their number) are computed on the logit scale of the mean's place between the "
    "bounds, and those of other quantities that cannot be negative on the log scale (delta method), "
    "so no interval leaves the possible range."
)


def bounded_summary(
    values: Sequence[float],
    *,
    kind: str | None = None,
    bounds: tuple[float, float] | None = None,
    confidence: float = 0.95,
) -> Summary:
    """:func:`~asi_design.analysis.stats.describe` with the CI kept within the quantity's bounds.

    Args:
        values: one metric over runs.
        kind: a shorthand for common bounds: ``"rate"`` (percent, 0-100), ``"nonnegative"``
            (0 and up), ``"bounded"`` (``bounds`` gives them) or ``None`` (``bounds`` if given,
            else the t interval, for quantities that may take any value).
        bounds: ``(lo, hi)``, either end possibly infinite; with ``kind`` ``None`` or ``"bounded"``.

    Raises:
        StatsError: a value outside the bounds (beyond round-off), or what ``describe`` raises.
        ValueError: an unknown kind, ``bounds`` beside a kind that fixes them, ``"bounded"``
            without them, or ``lo > hi``.
    """
    b = _resolve(kind, bounds)
    if b is None:
        return describe(values, confidence=confidence)
    arr = _within(values, b)
    s = describe(arr, confidence=confidence)
    if s.n < 2 or math.isnan(s.sd) or s.sd == 0.0:
        return s  # no interval, or none but the mean
    t = t_ppf(0.5 + confidence / 2, s.n - 1)
    lo, hi = _interval(s.mean, t, s.sd / math.sqrt(s.n), b)
    return Summary(n=s.n, mean=s.mean, sd=s.sd, ci_low=min(lo, s.mean), ci_high=max(hi, s.mean), min=s.min, max=s.max)


def clip_interval(
    low: float, high: float, bounds: tuple[float, float] | None, *, estimate: float | None = None
) -> tuple[float, float]:
    """``[low, high]`` cut to ``bounds`` (``None``: unchanged; a NaN interval stays NaN).

    Args:
        estimate: the interval's point estimate; checked to lie within ``bounds``.

    Raises:
        StatsError: ``estimate`` outside ``bounds`` (beyond round-off): the bounds are wrong.
        ValueError: ``lo > hi``.
    """
    if bounds is None:
        return low, high
    b = _check_bounds(bounds)
    if estimate is not None:
        _within([estimate], b)
    if math.isnan(low) or math.isnan(high):
        return low, high
    return min(max(low, b.lo), b.hi), max(min(high, b.hi), b.lo)


def difference_bounds(a: tuple[float, float] | None, b: tuple[float, float] | None) -> Bounds | None:
    """The range of ``mean(b) - mean(a)`` when ``a``'s values lie within ``a`` and ``b``'s within
    ``b``; ``None`` (no bound) when either is ``None``."""
    if a is None or b is None:
        return None
    a, b = _check_bounds(a), _check_bounds(b)
    return Bounds(b.lo - a.hi, b.hi - a.lo)


def _resolve(kind: str | None, bounds: tuple[float, float] | None) -> Bounds | None:
    if kind in _KINDS:
        if bounds is not None:
            raise ValueError(f"interval kind {kind!r} fixes its bounds; pass bounds with kind 'bounded' or None")
        return _KINDS[kind]
    if kind not in (None, "bounded"):
        raise ValueError(f"unknown interval kind {kind!r}")
    if kind == "bounded" and bounds is None:
        raise ValueError("interval kind 'bounded' needs bounds=(lo, hi)")
    if bounds is None:
        return None
    b = _check_bounds(bounds)
    return None if math.isinf(b.lo) and math.isinf(b.hi) else b  # no bound: describe's own t interval


def _check_bounds(bounds: tuple[float, float]) -> Bounds:
    lo, hi = (float(x) for x in bounds)
    if math.isnan(lo) or math.isnan(hi) or lo > hi:
        raise ValueError(f"bounds must be (lo, hi) with lo <= hi, got {tuple(bounds)!r}")
    return Bounds(lo, hi)


def _slack(b: Bounds) -> float:
    span = b.hi - b.lo
    if math.isfinite(span) and span > 0:
        return ROUND_OFF * span
    return ROUND_OFF * max([1.0, *(abs(x) for x in b if math.isfinite(x))])


def _within(values: Sequence[float], b: Bounds) -> np.ndarray:
    """The values as floats, round-off past a bound moved onto it; StatsError for any further out."""
    arr = np.asarray(values, dtype=float).ravel()
    slack = _slack(b)
    finite = arr[np.isfinite(arr)]  # non-finite values are describe's to reject
    out = finite[(finite < b.lo - slack) | (finite > b.hi + slack)]
    if out.size:
        raise StatsError(
            f"value {float(out[0]):g} lies outside the quantity's bounds [{b.lo:g}, {b.hi:g}] "
            f"({out.size} of {arr.size} values): the bounds or the data are wrong"
        )
    return np.clip(arr, b.lo, b.hi)


def _interval(mean: float, t: float, se: float, b: Bounds) -> tuple[float, float]:
    """The interval ``mean ± t se`` on the scale ``b`` calls for (in this order of operations,
    which the rate and log intervals have always used, so their numbers stay the same)."""
    if math.isfinite(b.lo) and math.isfinite(b.hi):
        span = b.hi - b.lo
        p = (mean - b.lo) / span if span > 0 else 0.0
        if p <= 0.0 or p >= 1.0:
            return (b.lo, b.lo) if p <= 0.0 else (b.hi, b.hi)
        h = t * (se / span) / (p * (1.0 - p))
        logit = math.log(p / (1.0 - p))
        return (max(b.lo, b.lo + span * _expit(logit - h)), min(b.hi, b.lo + span * _expit(logit + h)))
    if math.isfinite(b.lo):
        gap = mean - b.lo
        if gap <= 0.0:
            return b.lo, b.lo
        f = math.exp(t * se / gap)
        return b.lo + gap / f, b.lo + gap * f
    gap = b.hi - mean  # an upper bound alone (both infinite never get here)
    if gap <= 0.0:
        return b.hi, b.hi
    f = math.exp(t * se / gap)
    return b.hi - gap * f, b.hi - gap / f


def _expit(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-x)) if x >= 0 else math.exp(x) / (1.0 + math.exp(x))
