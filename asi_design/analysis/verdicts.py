"""Verdicts: what a comparison's runs can tell, in words an architect acts on.

A p-value answers "is there any difference at all?", which is not the architect's question, and
a report that leads with one reads noise as a finding. Every comparison instead ends each design
against the baseline, for the harm and the evacuation rate, in one of four verdicts, set by the
equivalence margin ``M``, the smallest difference that matters:

- **safer** / **less safe**: the design differs from the baseline by more than the margin: the
  minimum-effect test (Murphy & Myors 1999) rejects "the difference is within ±M" (the paired
  t-test on run-by-run differences in a paired batch, Welch's test in an independent one, shifted
  by M), after Holm's correction over the family of tests the report states;
- **equivalent within ±M points**: both one-sided tests of the two one-sided tests procedure
  (TOST, Schuirmann 1987) reject "the difference is M points or more" in either direction,
  Holm-corrected over the same family;
- **not yet distinguishable**: neither. The verdict then says how many runs per design would
  settle it at the difference seen, and how many would show the designs equivalent were they
  alike (normal approximation, the family's Bonferroni level, 80 % power, the spread of the
  per-run differences seen so far). A difference that is real (its CI clear of 0) but not yet
  shown to exceed the margin is said to be so.

The three claims concern disjoint ranges of the true difference (below -M, within ±M, above M),
so for any true difference but exactly ±M the runs converge on one verdict, whichever test
happens to pass first: two seeds, or a rerun with more runs, cannot settle the same design one
way and then the other, except by the tests' error. A real difference smaller than the margin is
*equivalent*: smaller than anything the margin says matters.

"Safer" means a lower harm rate or a higher evacuation rate. ``M`` defaults to :data:`MARGIN`
percentage points: about a sixth of the reference office's harm rate and a fortieth of its
evacuation rate, smaller than any design change worth building and a difference a few hundred
runs per design can resolve (``--margin`` sets it).

Error rates: within one family, the chance of any false "safer" or "less safe" is at most
``alpha`` (Holm controls the family-wise error rate under any dependence), and so is the chance
of any false "equivalent". With ``--decide`` the level is spent across the rounds
(:mod:`asi_design.analysis.decide`).

>>> rules = VerdictRules(margin=2.0)
>>> rules.safer_sign("harm_rate"), rules.safer_sign("evacuation_rate")
(-1, 1)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import special

from asi_design.analysis._dist import t_ppf, t_sf
from asi_design.analysis.intervals import RATE_BOUNDS, clip_interval, difference_bounds
from asi_design.analysis.paired import holm, welch_se
from asi_design.analysis.summary import VariantRuns, metric_label, metric_values, shared_values
from asi_design.core.defaults import EQUIVALENCE_MARGIN

__all__ = [
    "ALPHA",
    "MARGIN",
    "VERDICTS",
    "Test",
    "VerdictRules",
    "Verdicts",
    "design_verdict",
    "resolution",
    "rules_sentence",
    "runs_needed",
    "tally",
    "verdict_sentences",
    "verdicts",
]

MARGIN = EQUIVALENCE_MARGIN
"""Default equivalence margin, in percentage points of the harm and the evacuation rate."""

ALPHA = 0.05
"""Family-wise error rate of the verdicts."""

VERDICTS = ("safer", "less safe", "equivalent", "not yet distinguishable")
"""The four verdicts, in the order reports list them."""

_DIFFERENCE = difference_bounds(RATE_BOUNDS, RATE_BOUNDS)  # a difference of two rates: -100..100 points
_SAFER = {"harm_rate": -1, "evacuation_rate": 1, "sheltered_rate": 1, "in_building_rate": -1}


@dataclass(frozen=True, kw_only=True)
class VerdictRules:
    """How verdicts are reached.

    Attributes:
        margin: the equivalence margin M, percentage points (> 0).
        alpha: family-wise error rate of each kind of claim.
        power: the power the "runs needed" figures are sized for.
        metrics: the rates a verdict covers.
    """

    margin: float = MARGIN
    alpha: float = ALPHA
    power: float = 0.8
    metrics: tuple[str, ...] = ("harm_rate", "evacuation_rate")

    def __post_init__(self) -> None:
        if not (isinstance(self.margin, (int, float)) and math.isfinite(self.margin) and 0 < self.margin < 100):
            raise ValueError(f"the equivalence margin must be between 0 and 100 points, got {self.margin!r}")
        if not 0 < self.alpha < 0.5:
            raise ValueError(f"alpha must be in (0, 0.5), got {self.alpha!r}")
        unknown = [m for m in self.metrics if m not in _SAFER]
        if unknown:
            raise ValueError(f"verdicts cover rates only, not {', '.join(unknown)}")

    @staticmethod
    def safer_sign(metric: str) -> int:
        """+1 where a higher value is safer (evacuation), -1 where a lower one is (harm)."""
        return _SAFER[metric]

    def to_dict(self) -> dict[str, Any]:
        return {
            "margin_points": float(self.margin),
            "alpha": float(self.alpha),
            "power": float(self.power),
            "metrics": list(self.metrics),
        }


@dataclass(frozen=True, kw_only=True)
class Test:
    """One design against the baseline on one rate: the numbers behind its verdict.

    Attributes:
        variant, metric: what is compared (``metric`` a rate, in percentage points).
        n: runs per design used (paired: the pairs; independent: ``(baseline, variant)``).
        estimate: mean(variant) - mean(baseline).
        sd: SD of one run's difference (paired: of the differences; independent: the root of
            the two variances' sum), what the runs-needed figures scale with.
        se, df: the estimate's standard error and degrees of freedom (t, or Welch's).
        ci95: the estimate's unadjusted 95 % CI, clipped to the possible range [-100, 100].
        p_difference: two-sided p of the minimum-effect test ("the difference is within ±M");
            ``p_equivalence``: the TOST p ("at least M points apart"); ``*_holm``: Holm-adjusted
            over the family; ``p_zero``: the plain two-sided p of "no difference at all".
        verdict: one of :data:`VERDICTS`; ``level``: the family-wise level it was reached at.
        runs_to_settle: runs per design that would settle the verdict were the true difference
            the one seen (``None``: no spread to scale, or a difference of exactly ±M);
            ``runs_if_alike``: runs per design that would show the designs equivalent were they
            alike (``None``: no spread).
        look: the round (``--decide``) in which the verdict was reached; 1 for a fixed count.
    """

    variant: str
    metric: str
    n: int | tuple[int, int]
    estimate: float
    sd: float
    se: float
    df: float
    ci95: tuple[float, float]
    p_difference: float
    p_equivalence: float
    p_difference_holm: float
    p_equivalence_holm: float
    p_zero: float
    verdict: str
    level: float
    runs_to_settle: int | None
    runs_if_alike: int | None
    look: int = 1

    @property
    def settled(self) -> bool:
        return self.verdict != "not yet distinguishable"

    @property
    def runs(self) -> int:
        """Runs of the variant behind the verdict."""
        return self.n if isinstance(self.n, int) else self.n[1]

    def to_dict(self) -> dict[str, Any]:
        return {
            "variant": self.variant,
            "metric": self.metric,
            "verdict": self.verdict,
            "n": list(self.n) if isinstance(self.n, tuple) else self.n,
            "difference": self.estimate,
            "sd_per_run": self.sd,
            "se": self.se,
            "df": self.df,
            "ci95": list(self.ci95),
            "p_difference": _nan_none(self.p_difference),
            "p_equivalence": _nan_none(self.p_equivalence),
            "p_difference_holm": _nan_none(self.p_difference_holm),
            "p_equivalence_holm": _nan_none(self.p_equivalence_holm),
            "p_zero": _nan_none(self.p_zero),
            "level": self.level,
            "runs_to_settle": self.runs_to_settle,
            "runs_if_alike": self.runs_if_alike,
            "look": self.look,
        }


@dataclass(frozen=True, kw_only=True)
class Verdicts:
    """Every design's verdicts against the baseline, with the rules and the family they came from."""

    baseline: str
    paired: bool
    rules: VerdictRules
    tests: tuple[Test, ...]
    family: int
    alpha_spent: str = ""

    def of(self, variant: str) -> list[Test]:
        return [t for t in self.tests if t.variant == variant]

    @property
    def variants(self) -> list[str]:
        return list(dict.fromkeys(t.variant for t in self.tests))

    def to_dict(self) -> dict[str, Any]:
        return {
            "baseline": self.baseline,
            "design": "paired" if self.paired else "independent",
            "rules": self.rules.to_dict(),
            "family": self.family,
            "correction": "Holm",
            **({"alpha_spending": self.alpha_spent} if self.alpha_spent else {}),
            "designs": [
                {
                    "variant": v,
                    "verdict": design_verdict(self.of(v)),
                    "rates": {t.metric: t.to_dict() for t in self.of(v)},
                }
                for v in self.variants
            ],
            "sentences": verdict_sentences(self),
        }


def _nan_none(x: float) -> float | None:
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else float(x)


def _z(p: float) -> float:
    return float(special.ndtri(p))


def runs_needed(sd: float, gap: float, *, alpha: float, power: float, sides: int = 2) -> int | None:
    """Runs per design for a level-``alpha`` test to clear a distance ``gap`` with ``power``.

    ``n = ((z(1 - alpha/sides) + z(power)) sd / gap)^2`` with ``sd`` the SD of one run's
    difference (normal approximation; ``None`` when ``sd`` or ``gap`` is zero or not finite).
    ``sides=2`` for the two-sided minimum-effect test, 1 for one of TOST's one-sided tests.

    >>> runs_needed(7.0, 2.0, alpha=0.05, power=0.8)
    97
    """
    if not (math.isfinite(sd) and math.isfinite(gap)) or sd <= 0 or gap <= 0:
        return None
    n = ((_z(1 - alpha / sides) + _z(power)) * sd / gap) ** 2
    return max(2, math.ceil(n))


def _settle_runs(sd: float, estimate: float, margin: float, *, alpha: float, power: float) -> int | None:
    """Runs per design to settle the verdict at a true difference ``estimate``: past the margin
    (minimum-effect test) when it lies beyond, inside it (TOST's nearer one-sided test) when within."""
    if not math.isfinite(estimate):
        return None
    if abs(estimate) > margin:
        return runs_needed(sd, abs(estimate) - margin, alpha=alpha, power=power)
    return runs_needed(sd, margin - abs(estimate), alpha=alpha, power=power, sides=1)


def _alike_runs(sd: float, margin: float, *, alpha: float, power: float) -> int | None:
    """Runs per design for TOST to show two alike designs equivalent (both one-sided tests at once)."""
    return runs_needed(sd, margin, alpha=alpha, power=1 - (1 - power) / 2, sides=1)


def _raw(base: np.ndarray, other: np.ndarray, *, variant: str, metric: str, paired: bool, margin: float) -> Test:
    """The test statistics of one design and rate, before the family's correction (a Test still open)."""
    if paired:
        d = other - base
        n = int(d.size)
        est = float(d.mean()) if n else math.nan
        sd = float(d.std(ddof=1)) if n >= 2 else math.nan
        se = sd / math.sqrt(n) if n >= 2 else math.nan
        df = float(n - 1)
        size: int | tuple[int, int] = n
    else:
        na, nb = int(base.size), int(other.size)
        est = float(other.mean() - base.mean()) if na and nb else math.nan
        if na >= 2 and nb >= 2:
            sd = math.sqrt(float(base.var(ddof=1)) + float(other.var(ddof=1)))
            se, df = welch_se(base, other)
        else:
            sd = se = df = math.nan
        size = (na, nb)
    if not math.isfinite(se):  # fewer than two runs: nothing can be told
        return _open(
            variant=variant,
            metric=metric,
            n=size,
            estimate=est,
            sd=sd,
            se=se,
            df=df,
            ci95=(math.nan, math.nan),
            p_difference=math.nan,
            p_equivalence=math.nan,
            p_zero=math.nan,
        )
    if se == 0.0:  # every run moved by the same amount (identical designs: by none)
        p_zero = 0.0 if est != 0 else 1.0
        p_diff = 0.0 if abs(est) > margin else 1.0
        p_eq = 0.0 if abs(est) < margin else 1.0
        ci = (est, est)
    else:
        p_zero = min(1.0, 2.0 * t_sf(abs(est) / se, df))
        # minimum-effect test: beyond +M, or beyond -M (two-sided)
        p_diff = min(1.0, 2.0 * min(t_sf((est - margin) / se, df), t_sf((-margin - est) / se, df)))
        p_eq = max(t_sf((est + margin) / se, df), t_sf((margin - est) / se, df))
        half = t_ppf(0.975, df) * se
        ci = clip_interval(est - half, est + half, _DIFFERENCE)
    return _open(
        variant=variant,
        metric=metric,
        n=size,
        estimate=est,
        sd=sd,
        se=se,
        df=df,
        ci95=ci,
        p_difference=p_diff,
        p_equivalence=p_eq,
        p_zero=p_zero,
    )


def _open(**numbers: Any) -> Test:
    return Test(
        **numbers,
        p_difference_holm=math.nan,
        p_equivalence_holm=math.nan,
        verdict="not yet distinguishable",
        level=math.nan,
        runs_to_settle=None,
        runs_if_alike=None,
    )


def verdicts(
    runs: Sequence[VariantRuns],
    *,
    paired: bool,
    rules: VerdictRules = VerdictRules(),
    level: float | None = None,
    look: int = 1,
    settled: Mapping[tuple[str, str], Test] | None = None,
    alpha_spent: str = "",
) -> Verdicts:
    """Each variant of ``runs[1:]`` against ``runs[0]`` on each of ``rules.metrics``.

    Args:
        runs: the baseline first. Paired batches pair run ``i`` with run ``i`` (the runs both have).
        paired: paired t and TOST on run-by-run differences, else Welch's.
        level: the family-wise level of this look (``rules.alpha`` for a fixed run count).
        look: the round number, recorded on the verdicts reached now.
        settled: verdicts reached in earlier rounds (``--decide``), kept as they were; their
            designs' current numbers still take part in the Holm correction.
    """
    level = rules.alpha if level is None else level
    base = runs[0]
    raws = [
        _raw(
            *(shared_values(base, vr, m) if paired else (metric_values(base, m), metric_values(vr, m))),
            variant=vr.name,
            metric=m,
            paired=paired,
            margin=rules.margin,
        )
        for vr in runs[1:]
        for m in rules.metrics
    ]
    family = len(raws)
    adj_diff = holm([r.p_difference for r in raws])
    adj_eq = holm([r.p_equivalence for r in raws])
    bonferroni = rules.alpha / max(family, 1)
    tests = []
    for r, pd, pe in zip(raws, adj_diff, adj_eq):
        kept = (settled or {}).get((r.variant, r.metric))
        if kept is not None:
            tests.append(kept)
            continue
        if math.isfinite(pe) and pe <= level:
            verdict = "equivalent"
        elif math.isfinite(pd) and pd <= level:
            verdict = "safer" if r.estimate * VerdictRules.safer_sign(r.metric) > 0 else "less safe"
        else:
            verdict = "not yet distinguishable"
        tests.append(
            dataclasses.replace(
                r,
                p_difference_holm=pd,
                p_equivalence_holm=pe,
                verdict=verdict,
                level=level,
                look=look,
                runs_to_settle=_settle_runs(r.sd, r.estimate, rules.margin, alpha=bonferroni, power=rules.power),
                runs_if_alike=_alike_runs(r.sd, rules.margin, alpha=bonferroni, power=rules.power),
            )
        )
    return Verdicts(
        baseline=base.name, paired=paired, rules=rules, tests=tuple(tests), family=family, alpha_spent=alpha_spent
    )


def design_verdict(tests: Sequence[Test]) -> str:
    """One word for a design over its rates: safer, less safe, mixed, equivalent, not yet distinguishable."""
    words = {t.verdict for t in tests}
    if "safer" in words and "less safe" in words:
        return "mixed"
    if "safer" in words:
        return "safer"
    if "less safe" in words:
        return "less safe"
    if words == {"equivalent"}:
        return "equivalent"
    return "not yet distinguishable"


def _clause(t: Test, margin: float) -> str:
    lo, hi = t.ci95
    ci = "" if math.isnan(lo) else f" [{lo:+.1f}, {hi:+.1f}]"
    num = f"{t.estimate:+.1f} points{ci}"
    label = metric_label(t.metric)
    clear = not math.isnan(lo) and (lo > 0 or hi < 0)  # the unadjusted CI is clear of 0
    if t.verdict == "equivalent":
        return (
            f"{label}: equivalent within ±{margin:g} points ({num}"
            + ("; its CI is clear of 0: a real difference, smaller than the margin" if clear else "")
            + ")"
        )
    if t.verdict in ("safer", "less safe"):
        return f"{label}: {t.verdict}, by more than {margin:g} points ({num})"
    if math.isnan(t.se):
        return f"{label}: not yet distinguishable (fewer than two runs)"
    need = []
    if clear:
        side = "safer" if t.estimate * VerdictRules.safer_sign(t.metric) > 0 else "less safe"
        need.append(f"{side} than the baseline, not yet shown to differ by more than ±{margin:g} points")
    if t.runs_to_settle is not None:
        need.append(f"at this difference about {t.runs_to_settle:,} runs per design would settle it")
    if t.runs_if_alike is not None:
        need.append(f"were the designs alike, about {t.runs_if_alike:,} would show them equivalent")
    return f"{label}: not yet distinguishable ({num}" + (f"; {'; '.join(need)}" if need else "") + ")"


def _n_text(t: Test, paired: bool) -> str:
    if isinstance(t.n, tuple):
        return f"{t.n[1]} runs against {t.n[0]}"
    return f"{t.n} paired runs"


def verdict_sentences(v: Verdicts) -> list[str]:
    """One sentence per design against the baseline, the verdict first.

    >>> # "**wing walls** against office: not yet distinguishable (30 paired runs). Harm rate: ..."
    """
    out = []
    for name in v.variants:
        tests = v.of(name)
        word = design_verdict(tests)
        if word == "equivalent":
            word = f"equivalent within ±{v.rules.margin:g} points"
        runs = sorted({_n_text(t, v.paired) for t in tests})
        clauses = "; ".join(_clause(t, v.rules.margin) for t in tests)
        out.append(f"**{name}** against {v.baseline}: {word} ({', '.join(runs)}). {clauses[0].upper()}{clauses[1:]}.")
    return out


def rules_sentence(v: Verdicts) -> str:
    """How the verdicts were reached, in one paragraph: the tests, the margin, the correction."""
    test = "paired t-tests on run-by-run differences" if v.paired else "Welch t-tests"
    spent = f" {v.alpha_spent}" if v.alpha_spent else ""
    m = f"{v.rules.margin:g}"
    return (
        f"Verdicts ({test}): 'safer' or 'less safe' where the difference is shown to exceed ±{m} points (the "
        f"minimum-effect test), 'equivalent within ±{m} points' where it is shown to lie inside them (the two "
        f"one-sided tests, TOST), each after Holm's correction over the {v.family} tests of this report "
        f"({len(v.variants)} design{'s' if len(v.variants) != 1 else ''} x {len(v.rules.metrics)} rates; "
        f"family-wise error {v.rules.alpha:g} for each kind of claim); otherwise 'not yet distinguishable', "
        f"with the runs per design that would settle it (80 % power, from the spread of the per-run "
        f"differences).{spent} Differences are the design's rate minus {v.baseline}'s in percentage points, "
        f"with unadjusted 95 % CIs; lower harm and higher evacuation are safer."
    )


def tally(v: Verdicts, *, what: str = "designs") -> str:
    """How the designs came out, counted: "21 configurations against full access: 3 less safe, 18 not yet ..."."""
    words = [design_verdict(v.of(n)) for n in v.variants]
    order = ("safer", "less safe", "mixed", "equivalent", "not yet distinguishable")
    parts = [
        f"{words.count(w)} {w if w != 'equivalent' else f'equivalent within ±{v.rules.margin:g} points'}"
        for w in order
        if words.count(w)
    ]
    return f"{len(words)} {what} against {v.baseline}: " + ", ".join(parts) + "."


def resolution(vr: VariantRuns, *, rules: VerdictRules = VerdictRules()) -> dict[str, Any]:
    """What one design's runs can tell: each rate's CI half-width, and what a comparison would resolve.

    Compared with another design at the same run count, the verdict would be *safer* or *less
    safe* (80 % power, the two rates' Bonferroni level) from a difference of about
    ``M + (z(1 - alpha/4) + z(power)) sqrt(2) SD / sqrt(n)`` points: the SD of one run's difference
    taken as that of two independent runs, since pairing narrows the learned shooter's differences
    little (docs/usage.md, "Pairing"). Two alike designs would be shown equivalent after the runs
    :func:`runs_needed` gives for TOST.
    """
    out: dict[str, Any] = {"runs": vr.n, "margin_points": rules.margin, "rates": {}}
    level = rules.alpha / len(rules.metrics)
    parts = []
    for m in rules.metrics:
        x = metric_values(vr, m)
        if x.size < 2:
            out["rates"][m] = {
                "mean": float(x.mean()) if x.size else math.nan,
                "half_width": math.nan,
                "resolves_points": math.nan,
                "runs_if_alike": None,
            }
            continue
        sd = float(x.std(ddof=1))
        half = t_ppf(0.975, x.size - 1) * sd / math.sqrt(x.size)
        resolves = rules.margin + (_z(1 - level / 2) + _z(rules.power)) * math.sqrt(2) * sd / math.sqrt(x.size)
        alike = _alike_runs(math.sqrt(2) * sd, rules.margin, alpha=level, power=rules.power)
        out["rates"][m] = {
            "mean": float(x.mean()),
            "half_width": half,
            "resolves_points": resolves,
            "runs_if_alike": alike,
        }
        parts.append(
            f"{metric_label(m)} {x.mean():.1f} % (±{half:.1f} points); against another design at {vr.n} "
            f"runs each, a difference of about {resolves:.1f} points would be called safer or less safe, "
            f"and two alike designs take about {alike:,} runs each to be shown equivalent within "
            f"±{rules.margin:g} points"
            if alike
            else f"{metric_label(m)} {x.mean():.1f} % (no spread over the runs)"
        )
    out["sentence"] = (
        (
            f"What {vr.n} runs can tell: " + "; ".join(parts) + ". To compare designs, `asi-design compare "
            "--decide` runs until each verdict is settled."
        )
        if parts
        else (f"{vr.n} run{'s' if vr.n != 1 else ''}: too few to tell anything (at least 2 are needed).")
    )
    return out
