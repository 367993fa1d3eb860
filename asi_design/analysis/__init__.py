"""Analysis: the study's statistics, and the reports a batch's stored runs become.

:mod:`~asi_design.analysis.stats` holds the study's tests (ANOVA, effect sizes, Tukey HSD,
power), :mod:`~asi_design.analysis.paired` the paired ones (paired t, Wilcoxon, repeated-measures
ANOVA, Friedman, Holm), :mod:`~asi_design.analysis.intervals` CIs that stay within a quantity's
range, :mod:`~asi_design.analysis.summary` the per-variant numbers and tables,
:mod:`~asi_design.analysis.differences` each variant against the baseline,
:mod:`~asi_design.analysis.precision` running until the CIs are narrow enough,
:mod:`~asi_design.analysis.document` the Markdown/HTML renderer, :mod:`~asi_design.analysis.report`
the report files of evaluate, :mod:`~asi_design.analysis.comparison` those of compare and batch,
and :mod:`~asi_design.analysis.study` the exits study's analysis.
"""

import importlib

__all__ = [
    "comparison_report",
    "evaluate_report",
    "load_runs",
    "study_report",
    "summarise",
    "write_results",
    "write_trajectories",
]

# Each name's module loads on first use: the report of one design (``evaluate``) then never
# imports the comparison's and the study's statistics (scipy.stats alone is half a second).
_HOME = {
    "comparison_report": "comparison",
    "evaluate_report": "report",
    "write_results": "report",
    "study_report": "study",
    "load_runs": "summary",
    "summarise": "summary",
    "write_trajectories": "trajectories",
}


def __getattr__(name: str):
    if name in _HOME:
        return getattr(importlib.import_module(f"asi_design.analysis.{_HOME[name]}"), name)
    raise AttributeError(f"module 'asi_design.analysis' has no attribute {name!r}")
