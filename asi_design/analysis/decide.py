"""Run until the comparison knows: ``--decide`` adds runs until every verdict is settled.

A fixed run count either wastes runs on designs whose verdict was clear after fifty, or leaves
a difference unresolved. :func:`run_to_decision` runs in rounds of ``--block`` runs (default 50),
as ``--precision`` does: after each round it reaches the verdicts of
:mod:`asi_design.analysis.verdicts` for every design against the baseline, keeps each verdict
that is settled (safer, less safe, equivalent within the margin) as it stands, and gives the
next round only to the baseline and the designs with a rate still *not yet distinguishable*,
until none is left or ``--max-runs`` is reached.

Looking after every round and stopping when a test passes would make a nominal 5 % test wrong
far more often than 5 % of the time. The level is therefore *spent* across the rounds (Lan &
DeMets, *Discrete sequential boundaries for clinical trials*, Biometrika 1983) with the
Pocock-type spending function ``alpha(t) = alpha ln(1 + (e - 1) t)``, ``t`` the share of
``--max-runs`` reached: round ``k`` tests at level ``alpha(t_k) - alpha(t_(k-1))``, Holm over the
family within the round, so the chances of any false claim over all rounds add up to at most
``alpha`` (by Bonferroni's inequality over the rounds: conservative, and valid whatever the
correlation between rounds). Pocock's function spends more of the level early, where most
verdicts are reached.

Each round is a pure function of the seed and the stored runs: an interrupted run resumes with
the same rounds, the same verdicts and the same counts, and a rerun of a finished one simulates
nothing.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from asi_design.analysis.summary import load_runs, metric_label
from asi_design.analysis.verdicts import Test, VerdictRules, Verdicts, verdicts
from asi_design.runs.envelope import main_variants
from asi_design.runs.variant import Batch

__all__ = ["DecisionResult", "decide_verdicts", "run_to_decision", "spent"]


def spent(n: int, max_runs: int, alpha: float) -> float:
    """The level spent by ``n`` of ``max_runs`` runs: ``alpha ln(1 + (e - 1) t)``, ``t = n / max_runs``.

    >>> round(spent(50, 1000, 0.05), 5), spent(1000, 1000, 0.05)
    (0.00412, 0.05)
    """
    t = min(1.0, n / max_runs)
    return alpha if t >= 1.0 else alpha * math.log1p((math.e - 1.0) * t)


@dataclass(frozen=True, kw_only=True)
class DecisionResult:
    """Where a ``--decide`` run stopped: the verdicts, the rounds, the runs each design took."""

    verdicts: Verdicts
    max_runs: int
    step: int
    rounds: int
    runs: dict[str, int]

    @property
    def open(self) -> list[Test]:
        return [t for t in self.verdicts.tests if not t.settled]

    @property
    def total_runs(self) -> int:
        return sum(self.runs.values())

    def to_dict(self) -> dict[str, Any]:
        return {
            "margin_points": self.verdicts.rules.margin,
            "max_runs": self.max_runs,
            "step": self.step,
            "rounds": self.rounds,
            "runs_per_design": dict(self.runs),
            "total_runs": self.total_runs,
            "settled": not self.open,
            "left_open": [
                {"variant": t.variant, "metric": t.metric, "why": _why(t, self.max_runs, self.verdicts.rules.margin)}
                for t in self.open
            ],
        }

    def sentence(self) -> str:
        values = list(self.runs.values())
        usual = max(set(values), key=values.count)
        others = [f"{k} {v}" for k, v in self.runs.items() if v != usual]
        per = f"{usual} runs per design" + (f" except {'; '.join(others)}" if others else "")
        head = (
            f"Decide mode: runs were added {self.step} at a time, each design until its verdicts were settled, "
            f"up to --max-runs {self.max_runs}; {self.rounds} round{'s' if self.rounds != 1 else ''}, "
            f"{self.total_runs:,} runs in all ({per})."
        )
        if not self.open:
            return head + " Every verdict is settled."
        if len(self.open) <= 3:
            left = "; ".join(
                f"{t.variant}, {metric_label(t.metric)}: {_why(t, self.max_runs, self.verdicts.rules.margin)}"
                for t in self.open
            )
        else:  # one entry per design: the sentences above give each rate's numbers and the runs it would take
            by: dict[str, list[str]] = {}
            for t in self.open:
                by.setdefault(t.variant, []).append(metric_label(t.metric).removesuffix(" rate"))
            left = "; ".join(f"{k} ({' and '.join(v)})" for k, v in by.items()) + (
                "; the verdicts above give the runs each would take"
            )
        return head + f" **Left open** ({len(self.open)} of {len(self.verdicts.tests)} verdicts): {left}."


def _why(t: Test, max_runs: int, margin: float) -> str:
    lo, hi = t.ci95
    need = f"; about {t.runs_to_settle:,} runs per design would settle it" if t.runs_to_settle is not None else ""
    return (
        f"at --max-runs {max_runs} the CI [{lo:+.1f}, {hi:+.1f}] still reaches both inside and past "
        f"±{margin:g} points{need}"
    )


def _alpha_note(max_runs: int, step: int, rounds: int, alpha: float) -> str:
    return (
        f"The level {alpha:g} was spent across the rounds (Pocock-type spending, alpha ln(1 + (e - 1) t) at "
        f"the share t of --max-runs {max_runs} reached; {rounds} round{'s' if rounds != 1 else ''} of "
        f"{step}), so the chance of any false claim over all rounds stays within {alpha:g}."
    )


def decide_verdicts(
    batch: Batch, store, run: Callable[[Batch], Any] | None = None
) -> tuple[int, Verdicts, dict[str, int]]:
    """Replay (and with ``run``, extend) the rounds of a decide batch; returns ``(rounds, verdicts, runs)``.

    Without ``run`` nothing is simulated: the rounds are replayed from the stored runs alone,
    which is how a report re-reads a finished decide batch.
    """
    main = main_variants(batch)
    base, others = main.variants[0], main.variants[1:]
    rules = VerdictRules(margin=float(batch.margin))
    step, max_runs = batch.block, int(batch.max_runs)
    settled: dict[tuple[str, str], Test] = {}
    open_names = [v.name for v in others]
    k, n, before = 0, 0, 0.0
    while True:
        k += 1
        n = min(k * step, max_runs)
        if run is not None:
            run(dataclasses.replace(batch, variants=(base, *[v for v in others if v.name in open_names]), runs=n))
        runs = load_runs(dataclasses.replace(main, runs=n), store, records=False)
        now = spent(n, max_runs, rules.alpha)
        res = verdicts(
            runs,
            paired=batch.paired,
            rules=rules,
            level=now - before,
            look=k,
            settled=settled,
            alpha_spent=_alpha_note(max_runs, step, k, rules.alpha),
        )
        before = now
        for t in res.tests:
            if t.settled:
                settled.setdefault((t.variant, t.metric), t)
        open_names = [v for v in open_names if any((v, m) not in settled for m in rules.metrics)]
        if not open_names or n >= max_runs:
            break
    counts = {vr.name: vr.n for vr in runs}
    return k, res, counts


def run_to_decision(batch: Batch, store, run: Callable[[Batch], Any]) -> tuple[Batch, DecisionResult]:
    """Simulate ``batch`` in rounds until its verdicts are settled; returns the batch at the count reached.

    Args:
        batch: with ``decide`` and ``max_runs`` set; ``block`` is the step.
        store: the open run store the rounds write into.
        run: simulates a batch's missing runs into ``store`` (``run_batch`` with the user's options).
    """
    if not batch.decide or batch.max_runs is None:
        raise ValueError("run_to_decision needs a batch with decide and max_runs")
    rounds, res, counts = decide_verdicts(batch, store, run)
    reached = max(counts.values())
    return dataclasses.replace(batch, runs=reached), DecisionResult(
        verdicts=res, max_runs=int(batch.max_runs), step=batch.block, rounds=rounds, runs=counts
    )
