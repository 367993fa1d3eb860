"""Precision instead of a guessed run count: add runs until the CIs are as narrow as asked.

``--precision P`` says what an architect needs ("every rate within ±2 points"), not how many
runs that takes. :func:`run_to_precision` simulates one block of runs per variant (``--block``,
default 50), measures the widest 95 % CI half-width among the rates (of one design: each rate's;
of a comparison: each variant's difference from the baseline, paired or Welch as the batch is),
and adds a block at a time until that is at most ``P`` percentage points or ``--max-runs`` is
reached. Each round is a pure function of the seed and the run count, so the count reached and
every number are the same on a rerun, with any number of jobs, and when an interrupted run
resumes. Stopping when an interval first looks narrow enough makes the stopping time random;
with blocks of 50 runs the CI's coverage stays close to 95 % (the check happens rarely), and
the report states the count taken and the precision reached.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from asi_design.analysis.differences import half_widths
from asi_design.analysis.summary import RATES, load_runs, metric_label
from asi_design.runs.envelope import main_variants
from asi_design.runs.variant import Batch

__all__ = ["PrecisionResult", "run_to_precision"]


@dataclass(frozen=True, kw_only=True)
class PrecisionResult:
    """Where a precision run stopped: runs per variant, the half-widths reached, whether the target was met."""

    target: float
    max_runs: int
    step: int
    runs: int
    rounds: int
    half_widths: dict[str, float]

    @property
    def reached(self) -> float:
        return max(self.half_widths.values())

    @property
    def met(self) -> bool:
        return self.reached <= self.target

    def to_dict(self) -> dict[str, Any]:
        return {
            "target_points": self.target,
            "max_runs": self.max_runs,
            "step": self.step,
            "runs": self.runs,
            "rounds": self.rounds,
            "reached_points": self.reached,
            "met": self.met,
            "half_widths": {k: (None if math.isinf(v) else v) for k, v in self.half_widths.items()},
        }

    def sentence(self, *, comparison: bool) -> str:
        what = "every variant's difference from the baseline in each rate" if comparison else "each rate"
        widest = max(self.half_widths, key=self.half_widths.get)
        status = (
            f"reached after {self.runs} runs per variant"
            if self.met
            else f"**not reached**: stopped at --max-runs {self.max_runs}"
        )
        return (
            f"Precision mode: runs were added {self.step} at a time until the 95 % CI "
            f"half-width of {what} was at most {self.target:g} percentage points; {status} "
            f"({self.rounds} round{'s' if self.rounds != 1 else ''}). Widest half-width reached: "
            f"±{self.reached:.2f} points ({metric_label(widest)})."
        )


def run_to_precision(batch: Batch, store, run: Callable[[Batch], Any]) -> tuple[Batch, PrecisionResult]:
    """Simulate ``batch`` in rounds until its precision target holds; returns the batch at the count reached.

    Args:
        batch: with ``precision`` and ``max_runs`` set; ``block`` is the step.
        store: the open run store the rounds write into.
        run: simulates a batch's missing runs into ``store`` (``run_batch`` with the user's options).
    """
    if batch.precision is None or batch.max_runs is None:
        raise ValueError("run_to_precision needs a batch with precision and max_runs")
    step = batch.block
    n = min(max(step, 2), batch.max_runs)
    rounds = 0
    while True:
        current = dataclasses.replace(batch, runs=n)
        run(current)
        rounds += 1
        hw = half_widths(load_runs(main_variants(current), store, records=False), paired=batch.paired)
        if max(hw.values()) <= batch.precision or n >= batch.max_runs:
            break
        n = min(n + step, batch.max_runs)
    return current, PrecisionResult(
        target=float(batch.precision),
        max_runs=int(batch.max_runs),
        step=step,
        runs=n,
        rounds=rounds,
        half_widths={m: hw[m] for m in RATES},
    )
