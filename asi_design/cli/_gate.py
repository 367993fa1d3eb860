"""The design check as the simulating commands run it: before anything is written, refuse or go on.

``evaluate``, ``compare``, ``batch``, ``study`` and ``simulate`` read each plan with its errors
kept (:func:`~asi_design.plan.checks.deferred_validation`), run the same
:func:`~asi_design.world.check.design_check` that ``validate`` prints, and refuse a plan with
errors with exactly the line ``validate`` ends with (exit 2), before a report folder or a
``runs.sqlite`` exists. ``--force`` runs such a plan anyway when the simulator can (an exit or
hiding place that nobody can reach), and the report then opens with the errors in a box.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from asi_design.cli._common import plan_options
from asi_design.core.defaults import BLOCK
from asi_design.io.registry import BUILTIN_SUFFIXES, load_plan
from asi_design.plan.checks import MAX_EXTENT_M, deferred_validation
from asi_design.plan.floorplan import FloorPlan
from asi_design.runs.variant import Batch, Variant
from asi_design.world.check import DesignCheck, design_check
from asi_design.world.cost import Cost, check_cost

__all__ = ["add_force_argument", "checked", "fits_memory", "load_checked", "tell_batch", "with_issues"]


def add_force_argument(group) -> None:
    group.add_argument(
        "--force",
        action="store_true",
        help="simulate a plan that fails the design check (asi-design validate) when the simulator "
        "can; the report then opens with the errors",
    )


def _tell(args: argparse.Namespace, check: DesignCheck, name: str) -> None:
    """One stderr line about what the check let through (nothing with --quiet)."""
    if getattr(args, "quiet", False):
        return
    errors, warnings = check.errors, check.warnings
    if errors:
        print(
            f"asi-design: warning: {name}: --force: simulating despite {len(errors)} design-check error"
            f"{'s' if len(errors) > 1 else ''}, first: [{errors[0].code}] {errors[0].where + ': ' if errors[0].where else ''}"
            f"{errors[0].message}",
            file=sys.stderr,
        )
    if warnings:
        print(
            f"{name}: design check: {len(warnings)} warning{'s' if len(warnings) > 1 else ''} "
            "(asi-design validate lists them; the report too)",
            file=sys.stderr,
        )


def checked(plan: FloorPlan, *, cell: float) -> DesignCheck:
    """:func:`~asi_design.world.check.design_check`, its ``where`` fit for the file the plan came from.

    The plan's own checks (``P``) and its elements' (``D``) name key paths of the plan's YAML form
    (``occupants.count``, ``elements[0].kind``), which a YAML, USD or IFC user can find (``convert``
    writes that form). A file a plugin's loader read has no such keys: there those findings name no
    place, and what the plugin's loader and checkers said (``F``, ``X``) keeps its own ``where``.
    """
    check = design_check(plan, cell=cell)
    suffix = Path(plan.source).suffix.lower() if plan.source else ".yaml"
    if suffix in BUILTIN_SUFFIXES:
        return check
    issues = tuple(dataclasses.replace(i, where="") if i.code[:1] in "PD" else i for i in check.issues)
    return dataclasses.replace(check, issues=issues)


def fits_memory(
    args: argparse.Namespace, plan: FloorPlan, *, cell: float, fields: bool = True, processes: int | None = None
) -> Cost | None:
    """Refuse ``plan`` before it is rasterised when its world would not fit the memory budget (issue 32).

    ``processes`` defaults to ``--jobs`` (all cores when unset): each worker process builds its
    own world. A plan wider than the plan check's limit is left to that check's own line.

    Raises:
        PlanTooLargeError: the estimate, the budget (``--memory-limit``) and the way out; exit 2.
    """
    x0, y0, x1, y1 = plan.outline.bounds
    if max(x1 - x0, y1 - y0) > MAX_EXTENT_M:
        return None
    if processes is None:
        from asi_design.runs.execute import default_jobs

        processes = getattr(args, "jobs", None) or default_jobs()
    envs = _envs(args) if fields else 0
    return check_cost(
        plan, cell=cell, fields=fields, envs=envs, jobs=processes, limit=getattr(args, "memory_limit", None)
    )


def _envs(args: argparse.Namespace) -> int:
    """The environments a simulating command holds at once in each process, as ``run_episodes`` sizes
    them: ``simulate``'s ``--envs`` (default ``min(runs, 320)``); elsewhere a block of runs (``--block``)."""
    runs = getattr(args, "runs", None)
    if hasattr(args, "envs"):  # simulate: all its runs in one batch
        return int(args.envs or min(runs or BLOCK, 320))
    return int(min(runs or BLOCK, getattr(args, "block", None) or BLOCK, 320))


def load_checked(
    args: argparse.Namespace, path: str | None = None, *, cell: float, processes: int | None = None
) -> DesignCheck:
    """Read ``path`` (default ``args.path``) with the command's import options and gate it.

    The memory estimate (:func:`fits_memory`, ``processes`` worlds at once) comes first: a plan
    too large for the machine is refused in milliseconds, before the design check rasterises it.

    Raises:
        PlanTooLargeError: the world would not fit the memory budget.
        PlanError: what ``validate`` says about the plan (unless ``--force`` and it can run).
    """
    path = str(path or args.path)
    with deferred_validation():
        plan = load_plan(path, **plan_options(args))
    fits_memory(args, plan, cell=cell, processes=processes)
    check = checked(plan, cell=cell)
    check.raise_for_errors(force=getattr(args, "force", False))
    _tell(args, check, path)
    return check


def with_issues(variant: Variant, check: DesignCheck) -> Variant:
    """``variant`` carrying what the check found, for its report."""
    return dataclasses.replace(variant, issues=check.issues)


def tell_batch(args: argparse.Namespace, batch: Batch) -> None:
    """What the design check let through in a batch file's variants, once per distinct finding."""
    seen = set()
    for v in batch.variants:
        if v.issues and v.issues not in seen:
            seen.add(v.issues)
            _tell(
                args, DesignCheck(plan=v.plan, issues=v.issues), f"{v.plan.source or v.plan.name} (variant {v.name!r})"
            )
