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

from asi_design.analysis.comparison import comparison_report
from asi_design.analysis.report import evaluate_report, write_results
from asi_design.analysis.study import study_report
from asi_design.analysis.summary import load_runs, summarise
from asi_design.analysis.trajectories import write_trajectories

__all__ = ["comparison_report", "evaluate_report", "load_runs", "study_report", "summarise", "write_results",
           "write_trajectories"]
