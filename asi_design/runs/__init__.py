"""Runs: design variants and batches, their execution (local or Dask), the run store, metrics.

:mod:`~asi_design.runs.variant` says what is simulated, :mod:`~asi_design.runs.execute` simulates
it into a :class:`~asi_design.runs.store.RunStore`, :mod:`~asi_design.runs.metrics` turns every
run into a row (the built-in columns and every plugin metric), and
:mod:`~asi_design.runs.study` sets up the reference study's exits case study.
"""

from asi_design.runs.execute import BatchRun, Task, run_batch
from asi_design.runs.metrics import METRICS, Metric, RunContext
from asi_design.runs.store import RunStore
from asi_design.runs.study import exit_study
from asi_design.runs.variant import Batch, Variant, batch_from_file, make_variant, variant_seed

__all__ = [
    "METRICS",
    "Batch",
    "BatchRun",
    "Metric",
    "RunContext",
    "RunStore",
    "Task",
    "Variant",
    "batch_from_file",
    "exit_study",
    "make_variant",
    "run_batch",
    "variant_seed",
]
