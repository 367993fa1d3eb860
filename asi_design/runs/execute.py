"""Executing a batch: seed blocks simulated locally (joblib) or on Dask, streamed into the store.

Work is cut into :class:`Task` blocks of consecutive run indices; a worker builds the variant's
world once (:func:`asi_design.world.build_world` caches it per process), simulates the block,
computes every run's metrics (the built-in columns and every plugin metric, see
:mod:`asi_design.runs.metrics`) and returns plain rows, each with its run's own key (the 64-bit
episode key its draws came from) as ``seed``; only the parent process writes them into
the :class:`~asi_design.runs.store.RunStore`, one transaction per block, as blocks finish
(with ``Batch.trajectories``, the first runs' occupants' trajectories go with their rows). So a
killed batch leaves whole blocks behind, and the same command resumes with exactly the missing
run indices. Numbers never depend on how the work was cut: jobs, scheduler, block size and
interruptions change only the wall time.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numba
from tqdm import tqdm

from asi_design.core.errors import AsiDesignError
from asi_design.core.extras import import_extra
from asi_design.plugins import manager
from asi_design.runs.metrics import Metric, RunContext, plugin_metrics, run_metrics
from asi_design.runs.variant import Batch, Variant
from asi_design.shooters.registry import shooter_from_spec, shooter_label
from asi_design.sim.simulator import run_episodes
from asi_design.world.build import build_world

__all__ = ["BatchRun", "Task", "default_jobs", "plan_tasks", "run_batch", "simulate_block"]

_IN_PROCESS_TASKS = 2


@dataclass(frozen=True)
class Task:
    """Runs ``first_run .. first_run + n_runs - 1`` of one variant."""

    variant: str
    first_run: int
    n_runs: int


@dataclass
class BatchRun:
    """What :func:`run_batch` did: new runs, tasks, and seconds spent."""

    new_runs: int = 0
    tasks: int = 0
    seconds: float = 0.0
    worker_seconds: float = 0.0
    world_seconds: float = 0.0
    resumed_runs: int = 0


def plan_tasks(batch: Batch, store) -> list[Task]:
    """Blocks of consecutive run indices still missing from ``store``, variant by variant."""
    tasks = []
    for v in batch.variants:
        missing = store.missing_runs(v.name, batch.runs, trajectories=batch.trajectories)
        start = prev = None
        for i in missing + [None]:
            if start is not None and prev is not None and (i is None or i != prev + 1 or i - start >= batch.block):
                tasks.append(Task(v.name, start, prev - start + 1))
                start = None
            if i is not None and start is None:
                start = i
            prev = i
    return tasks


@dataclass(frozen=True, kw_only=True, eq=False)
class _Job:
    """What travels to a worker: the variant (its plan without element specs), seed, range and metrics.

    The plugin metrics are resolved once in the parent, so every worker computes the same set
    (a worker process never rediscovers plugins, nor sees another ``--disable-plugin``).
    """

    variant: Variant
    seed: int
    task: Task
    metrics: tuple[Metric, ...] = ()
    threads: int | None = None
    trajectories: int = 0


_SHOOTER_CACHE: dict[tuple[int, str], tuple[Any, str]] = {}  # (plugin generation, spec) -> (shooter, label)


def simulate_block(
    job: _Job, progress: Callable[[float], None] | None = None
) -> tuple[str, list[dict[str, Any]], float, float]:
    """Worker side: simulate one task; returns ``(variant, rows, world_seconds, total_seconds)``.

    ``progress`` (in this process only): called with the block's runs done so far, as
    :func:`~asi_design.sim.simulator.run_episodes` reports them.
    """
    t0 = time.perf_counter()
    if job.threads:
        most = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]  # set at numba's import
        numba.set_num_threads(max(1, min(job.threads, most)))
    v = job.variant
    world = build_world(v.plan, cell=v.cell, blocked_exits=v.blocked_exits)
    t1 = time.perf_counter()
    key = (manager.generation(), v.shooter)
    cached = _SHOOTER_CACHE.get(key)
    if cached is None:  # plugins were rediscovered: a policy of the same name may be another one now
        for stale in [k for k in _SHOOTER_CACHE if k[0] != key[0]]:
            del _SHOOTER_CACHE[stale]
        cached = _SHOOTER_CACHE[key] = (shooter_from_spec(v.shooter), shooter_label(v.shooter))
    shooter, label = cached
    records = run_episodes(
        world,
        shooter,
        n_runs=job.task.n_runs,
        seed=job.seed,
        config=v.sim,
        first_run=job.task.first_run,
        trajectories=job.trajectories,
        label=label,
        progress=progress,
    )
    grid, nav = world
    rows = [
        {
            "run_index": r.run_index,
            "seed": r.episode_key,
            "record": r.to_dict(),
            "metrics": run_metrics(
                RunContext(
                    plan=v.plan,
                    grid=grid,
                    nav=nav,
                    config=v.sim,
                    record=r,
                    variant=v.name,
                    blocked_exits=v.blocked_exits,
                ),
                job.metrics,
            ),
            **({"trajectory": r.occupant_trajectory} if r.occupant_trajectory is not None else {}),
        }
        for r in records
    ]
    return v.name, rows, t1 - t0, time.perf_counter() - t0


def _jobs(batch: Batch, tasks: list[Task], threads: int | None) -> list[_Job]:
    # Element specs stay behind: their geometry is already in the plan, and ElementSpec params
    # (a mappingproxy) do not pickle with the standard pickler.
    light = {v.name: _ship(v) for v in batch.variants}
    metrics = plugin_metrics()
    return [
        _Job(
            variant=light[t.variant],
            seed=batch.variant_seed(t.variant),
            task=t,
            metrics=metrics,
            threads=threads,
            trajectories=batch.trajectories,
        )
        for t in tasks
    ]


def _ship(v: Variant) -> Variant:
    return dataclasses.replace(v, plan=v.plan.replace(elements=()))


def default_jobs() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def run_batch(
    batch: Batch,
    store,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool | None = None,
    on_block: Callable[[str, int], None] | None = None,
) -> BatchRun:
    """Simulate every run of ``batch`` missing from ``store`` and write them as blocks finish.

    Args:
        batch: the variants; the store must have been opened for ``batch.config()``.
        store: an open :class:`~asi_design.runs.store.RunStore`.
        jobs: local worker processes (default: all cores); 1 runs in this process.
        scheduler: a Dask scheduler address (``tcp://host:8786``); overrides ``jobs``.
        progress: show a tqdm bar on stderr (default: only when stderr is a terminal).
        on_block: called with ``(variant, n_new)`` after each block is stored.
    """
    t_start = time.perf_counter()
    for v in batch.variants:
        store.add_variant(v.name, config=v.config(), plan_fingerprint=v.plan.fingerprint())
    tasks = plan_tasks(batch, store)
    stats = BatchRun(tasks=len(tasks))
    total = len(batch.variants) * batch.runs
    todo = sum(t.n_runs for t in tasks)
    stats.resumed_runs = total - todo
    if not tasks:
        stats.seconds = time.perf_counter() - t_start
        return stats
    show = sys.stderr.isatty() if progress is None else progress
    bar = tqdm(
        total=total,
        initial=total - todo,
        unit="run",
        file=sys.stderr,
        disable=not show,
        desc=batch.name[:30],
        dynamic_ncols=True,
        leave=False,
    )
    done = total - todo

    def within(k: float) -> None:  # a block in this process: its runs as they advance
        bar.n = min(total, done + int(k))
        bar.refresh()

    try:
        for name, rows, world_s, work_s in _execute(
            batch, tasks, jobs=jobs, scheduler=scheduler, progress=within if show else None
        ):
            new = store.add_runs(name, rows)
            stats.new_runs += new
            stats.world_seconds += world_s
            stats.worker_seconds += work_s
            done += len(rows)
            bar.n = done
            bar.refresh()
            if on_block is not None:
                on_block(name, new)
    finally:
        bar.close()
    stats.seconds = time.perf_counter() - t_start
    return stats


def _execute(
    batch: Batch,
    tasks: list[Task],
    *,
    jobs: int | None,
    scheduler: str | None,
    progress: Callable[[float], None] | None = None,
):
    """Yield worker results in completion order, however the work is spread (``progress``: the
    runs of a block simulated in this process, as they advance; worker processes report per block)."""
    if scheduler:
        yield from _execute_dask(_jobs(batch, tasks, None), scheduler)
        return
    if jobs is None or jobs <= 0:
        # A batch of one or two blocks is done before worker processes have started; in this
        # process the compiled kernel already spreads each step over all cores.
        n = 1 if len(tasks) <= _IN_PROCESS_TASKS else default_jobs()
    else:
        n = int(jobs)
    n = min(n, len(tasks))
    if n <= 1:
        for job in _jobs(batch, tasks, None):
            yield simulate_block(job, progress)
        return
    from joblib import Parallel, delayed  # its process pool (loky, psutil) costs 0.2 s to import: only when used

    threads = max(1, default_jobs() // n)
    par = Parallel(n_jobs=n, backend="loky", return_as="generator_unordered", batch_size=1, pre_dispatch="2*n_jobs")
    yield from par(delayed(simulate_block)(job) for job in _jobs(batch, tasks, threads))


def _execute_dask(jobs: list[_Job], address: str):
    distributed = import_extra("distributed", "--scheduler (running on a Dask cluster)")  # about 1 s of imports
    Client, as_completed = distributed.Client, distributed.as_completed
    try:
        client = Client(address, timeout="20s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise AsiDesignError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        with client.as_current():
            futures = client.map(simulate_block, jobs, pure=False)
            for fut in as_completed(futures):
                yield fut.result()
    finally:
        client.close()
