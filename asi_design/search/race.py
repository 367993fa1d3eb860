"""Statistical racing: how many runs a candidate design gets, from its paired differences alone.

Every candidate meets the same incidents as the baseline (run ``i`` of each is the same draw of
occupants, spawn and policy: common random numbers), so a candidate's difference from the
baseline, and from the best design so far, is measured run by run. A candidate starts with a
few runs and gets ``step`` more a round; it stops

- **worse**: its paired CI against the best design so far lies wholly on the worse side (the
  race's pruning: it can no longer be the best, so more runs on it are wasted);
- **settled**: its paired CI against the baseline is within +-``precision`` (the number is
  known as well as the search was asked to know it);
- **capped**: it reached ``max_runs``.

The functions are pure (arrays in, numbers out); :mod:`asi_design.search.run` keeps the runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from asi_design.analysis._dist import t_ppf

__all__ = ["Interval", "equivalent", "paired_interval", "race_step", "worse_than"]


@dataclass(frozen=True, kw_only=True)
class Interval:
    """A paired mean difference ``b - a`` with its two-sided CI over ``n`` pairs."""

    n: int
    mean: float
    low: float
    high: float

    @property
    def half_width(self) -> float:
        return (self.high - self.low) / 2.0

    def to_dict(self) -> dict[str, float | int]:
        return {"n": self.n, "mean": self.mean, "ci95": [self.low, self.high]}


def paired_interval(a: np.ndarray, b: np.ndarray, *, alpha: float = 0.05) -> Interval:
    """``b - a`` over the runs both have (the first ``min(len)``): mean and t interval.

    Fewer than two pairs give an infinite interval; pairs that all differ by the same amount a
    zero-width one (identical designs: no spread to estimate, and none to find).
    """
    n = int(min(len(a), len(b)))
    if n == 0:
        return Interval(n=0, mean=math.nan, low=-math.inf, high=math.inf)
    d = np.asarray(b[:n], float) - np.asarray(a[:n], float)
    mean = float(d.mean())
    if n < 2:
        return Interval(n=n, mean=mean, low=-math.inf, high=math.inf)
    sd = float(d.std(ddof=1))
    half = t_ppf(1.0 - alpha / 2.0, n - 1) * sd / math.sqrt(n)
    return Interval(n=n, mean=mean, low=mean - half, high=mean + half)


def worse_than(best: np.ndarray, cand: np.ndarray, *, sign: int, alpha: float = 0.05) -> bool:
    """Whether ``cand`` is shown worse than ``best`` (paired, at ``alpha``); ``sign`` +1 where lower is better."""
    iv = paired_interval(best, cand, alpha=alpha)
    return (iv.low > 0) if sign > 0 else (iv.high < 0)


def equivalent(a: np.ndarray, b: np.ndarray, *, margin: float, alpha: float = 0.05) -> bool:
    """Two one-sided tests, paired: ``b - a`` lies within ``+-margin`` (the ``1 - 2 alpha`` interval inside it)."""
    iv = paired_interval(a, b, alpha=2 * alpha)
    return iv.n >= 2 and -margin < iv.low and iv.high < margin


def race_step(
    base: np.ndarray,
    cand: np.ndarray,
    best: np.ndarray | None,
    *,
    sign: int,
    precision: float,
    max_runs: int,
    alpha: float = 0.05,
) -> str:
    """What the race does with a candidate now: ``"worse"``, ``"settled"``, ``"capped"`` or ``"more"``.

    Args:
        base, cand, best: per-run values (run 0 first) of the baseline, the candidate and the best
            design so far (``None``: none yet).
        sign: +1 where a lower value is better (harm, time), -1 where higher is (evacuation).
        precision: the CI half-width (the objective's unit) that settles a candidate.
    """
    if best is not None and worse_than(best, cand, sign=sign, alpha=alpha):
        return "worse"
    if paired_interval(base, cand, alpha=alpha).half_width <= precision:
        return "settled"
    if len(cand) >= max_runs:
        return "capped"
    return "more"
