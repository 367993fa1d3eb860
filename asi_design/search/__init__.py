"""Design search: which changes cut harm most, within a budget, and how sure that is.

A search file (:mod:`asi_design.io.search_file`, docs/search.md) lists candidate changes (design
elements at named places, lockable rooms, added exits, door widths) with costs and a budget;
Optuna proposes designs, statistical racing (:mod:`asi_design.search.race`) gives each as many
paired runs as it takes to know it, and the best designs run on to the requested precision.

>>> from asi_design.search import search                      # doctest: +SKIP
>>> result = search("examples/office_search.yaml", trials=20, out="reports/search")  # doctest: +SKIP
>>> result.top[0].design.label()                              # doctest: +SKIP
'lobby wing wall (place=lobby-west, length=2)'

:func:`search` is what ``asi-design search`` runs: it checks everything before it writes a
thing (the file, the plan's design check, every change against the plan), then searches and
writes the report folder.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from asi_design.io.registry import load_plan
from asi_design.io.search_file import SearchFile, SearchFileError, read_search_file
from asi_design.plan.checks import deferred_validation
from asi_design.search.race import Interval, paired_interval, race_step
from asi_design.search.space import Chosen, Design, DesignSpace, Invalid
from asi_design.shooters.registry import check_shooter
from asi_design.world.check import design_check

__all__ = [
    "Chosen",
    "Design",
    "DesignSpace",
    "Interval",
    "Invalid",
    "SearchFile",
    "SearchFileError",
    "paired_interval",
    "prepare",
    "race_step",
    "read_search_file",
    "search",
]


def prepare(path: str | Path, *, shooter: str = "ppo", shooters: tuple[str, ...] | None = None):
    """Read and check a search file against its base plan: ``(file, plan, space, shooter ids)``.

    ``shooters`` (``--shooters``) replaces the file's: each design then meets each of them, and
    the objective is the worst or the mean (the file's ``against``).

    Raises:
        SearchFileError: the file's shape, or what it names that the plan or the registries lack.
        PlanError: the base plan fails the design check (as ``validate`` says).
    """
    sf = read_search_file(path, shooter=shooter)
    if shooters:
        sf = dataclasses.replace(sf, shooters=tuple(shooters))
    if not sf.base.exists():
        raise SearchFileError(f"the base plan {sf.base} does not exist", path=str(sf.path), where="base")
    with deferred_validation():
        plan = load_plan(sf.base)
    design_check(plan, cell=sf.cell).raise_for_errors(force=False)
    space = DesignSpace(sf, plan)
    ids = {s: check_shooter(s) for s in (sf.shooters or (sf.shooter,))}
    return sf, plan, space, ids


def search(
    path: str | Path,
    *,
    trials: int,
    out: str | Path,
    jobs: int | None = None,
    scheduler: str | None = None,
    precision: float | None = None,
    seed: int | None = None,
    shooter: str = "ppo",
    progress: bool = False,
    racing: bool = True,
    random: bool = False,
    run_budget: int | None = None,
):
    """Run the search of ``path`` for ``trials`` trials and write its report folder ``out``.

    Returns the :class:`~asi_design.search.run.SearchResult` (its store still open: close it
    with ``result.store.close()``). A second call with the same folder resumes.
    """
    # the loop and the report (Optuna, the batch runner, matplotlib) load when a search runs
    from asi_design.search.report import search_report
    from asi_design.search.run import run_search

    sf, plan, space, ids = prepare(path, shooter=shooter)
    res = run_search(
        sf,
        plan,
        space,
        Path(out),
        trials=trials,
        shooter_ids=ids,
        jobs=jobs,
        scheduler=scheduler,
        precision=precision,
        seed=seed,
        progress=progress,
        racing=racing,
        random=random,
        run_budget=run_budget,
    )
    res.result = search_report(res, Path(out))
    return res
