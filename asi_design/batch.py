"""Batches: design variants x seed blocks, simulated locally (joblib) or on Dask, into the store.

A batch is a list of :class:`Variant` (a plan with its elements applied, exits blocked, a sim
configuration and a shooter) and a number of runs per variant. Work is cut into
:class:`Task` blocks of consecutive run indices; a worker builds the variant's world once
(:func:`asi_design.world.build_world` caches it per process), simulates the block and returns
plain rows; only the parent process writes them into the :class:`~asi_design.store.RunStore`,
one transaction per block, as blocks finish. So a killed batch leaves whole blocks behind, and
the same command resumes with exactly the missing run indices.

Numbers never depend on how the work was cut: run ``i`` of variant ``v`` is a pure function of
(:func:`variant_seed` (batch seed, variant name), ``i``), so jobs, scheduler, block size and
interruptions change only the wall time. Each variant gets its own random stream (its seed is
derived from its name) because the study's ANOVAs compare independent groups.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
import zlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from asi_design.errors import AsiDesignError, ModelError, PlanError, SimulationError
from asi_design.floorplan import ElementSpec, FloorPlan
from asi_design.sim import EpisodeRecord, SimConfig

__all__ = [
    "DEFAULT_BLOCK",
    "METRICS",
    "Variant",
    "Batch",
    "Task",
    "BatchRun",
    "make_variant",
    "variant_seed",
    "plan_tasks",
    "run_batch",
    "simulate_block",
    "check_shooter",
    "episode_metrics",
    "batch_from_file",
    "default_jobs",
]

DEFAULT_BLOCK = 50
_IN_PROCESS_TASKS = 2
#: Per-run metrics stored in the run table (rates are fractions 0..1 of all occupants).
METRICS = ("evacuation_rate", "harm_rate", "sheltered_safe_rate", "sheltered_rate", "time_to_first_harm",
           "occupants", "evacuated", "harmed", "sheltered", "sheltered_safe", "duration", "steps", "end_reason",
           "total_reward", "exits_used", "exposure_s", "exposure_per_occupant_s", "visible_area_m2")


@dataclass(frozen=True, kw_only=True, eq=False)
class Variant:
    """One design alternative: what is simulated ``runs`` times.

    Attributes:
        name: unique within the batch; seeds derive from it.
        plan: the plan with design elements applied.
        blocked_exits: exit ids closed for this variant (sorted).
        preset, sim: the preset name and the full configuration it gave with overrides.
        overrides: the sim fields changed from the preset (for the report).
        shooter: a registered shooter name or a model folder; ``shooter_id`` fingerprints it.
    """

    name: str
    plan: FloorPlan
    blocked_exits: tuple[str, ...] = ()
    preset: str = "default"
    sim: SimConfig = field(default_factory=SimConfig)
    overrides: Mapping[str, Any] = field(default_factory=dict)
    shooter: str = "ppo"
    shooter_id: str | None = None
    cell: float = 0.25

    def config(self) -> dict[str, Any]:
        """What identifies the variant's numbers (hashed by the store; no file paths)."""
        return {
            "name": self.name,
            "plan": {"name": self.plan.name, "fingerprint": self.plan.fingerprint()},
            "blocked_exits": list(self.blocked_exits),
            "elements": [{"kind": e.kind, **dict(e.params)} for e in self.plan.elements],
            "preset": self.preset,
            "overrides": dict(self.overrides),
            "sim": self.sim.to_dict(),
            "shooter": self.shooter,
            "shooter_id": self.shooter_id,
            "cell": self.cell,
        }


@dataclass(frozen=True, kw_only=True, eq=False)
class Batch:
    """Variants, runs per variant and the seed: everything a store is opened for."""

    kind: str
    name: str
    variants: tuple[Variant, ...]
    runs: int
    seed: int = 0
    block: int = DEFAULT_BLOCK
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        names = [v.name for v in self.variants]
        if not names:
            raise AsiDesignError("a batch needs at least one variant")
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise AsiDesignError(f"duplicate variant names: {', '.join(sorted(dup))}")
        if self.runs < 1 or self.block < 1:
            raise AsiDesignError(f"runs and block must be >= 1 (got {self.runs}, {self.block})")

    def config(self) -> dict[str, Any]:
        """The store's batch config: kind, runs, seed, every variant (not block, jobs, scheduler)."""
        return {"asi_batch": 1, "kind": self.kind, "name": self.name, "runs": self.runs, "seed": self.seed,
                "meta": dict(self.meta), "variants": [v.config() for v in self.variants]}

    def variant(self, name: str) -> Variant:
        return next(v for v in self.variants if v.name == name)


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


def variant_seed(seed: int, name: str) -> int:
    """The 63-bit seed of variant ``name`` in a batch seeded with ``seed``."""
    ss = np.random.SeedSequence([int(seed), zlib.crc32(name.encode("utf-8"))])
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


# ---------------------------------------------------------------------- building variants
def check_shooter(spec: str) -> str | None:
    """Check that ``spec`` (a shooter name or model folder) can be built; return its fingerprint.

    Raises:
        ModelError: ``ppo`` is not available in this installation (suggests ``--shooter greedy``).
        UnknownNameError: an unknown name (with "did you mean").
    """
    shooter = _make_shooter(spec)
    meta = getattr(shooter, "meta", None)
    if isinstance(meta, Mapping):
        from asi_design.store import config_hash

        return config_hash({k: v for k, v in meta.items() if k not in ("created",)})[:16]
    return None


def _make_shooter(spec: str):
    from asi_design.shooters import SHOOTERS, get_shooter

    if spec not in SHOOTERS:
        import asi_design.policy  # noqa: F401  - the learned shooter registers itself on import
    if spec in SHOOTERS:
        return get_shooter(spec)
    if Path(spec).is_dir() or Path(spec).suffix == ".pt":
        if "ppo" not in SHOOTERS:
            raise ModelError(f"{spec}: cannot load a model folder: the PPO shooter is not available in this "
                             "installation; use --shooter greedy")
        return get_shooter("ppo", path=spec)
    if spec == "ppo":
        raise ModelError("the shipped PPO shooter is not available (shooter 'ppo' is not registered); "
                         "use --shooter greedy")
    return get_shooter(spec)  # raises "unknown shooter policy ... (did you mean ...)"


def make_variant(plan: FloorPlan, *, name: str, blocked: Iterable[str] = (), elements: Sequence[Mapping] = (),
                 preset: str = "default", sim: Mapping[str, Any] | None = None, shooter: str = "ppo",
                 shooter_id: str | None = None, cell: float = 0.25) -> Variant:
    """A variant of ``plan``: ``elements`` appended and applied, ``blocked`` checked, sim resolved.

    Sight exposure is tracked (``track_exposure``) unless ``sim`` sets it: reports show it, and
    it never changes an episode's other numbers.

    Raises:
        PlanError: an unknown element kind or bad parameter (key path ``elements[i]`` of the plan),
            an unknown or entrance exit id.
        SimulationError: an unknown preset or sim field.
    """
    from asi_design.elements import apply_elements
    from asi_design.raster import check_blocked_exits

    if elements:
        specs = tuple(ElementSpec(kind=str(e["kind"]), params={k: v for k, v in e.items() if k != "kind"})
                      for e in elements)
        plan = plan.replace(elements=plan.elements + specs)
    plan = apply_elements(plan)
    blocked = check_blocked_exits(plan, blocked)
    overrides = dict(sim or {})
    config = SimConfig.preset(preset, **overrides)
    if "track_exposure" not in overrides:  # reports show sight exposure unless the user turned it off
        config = config.replace(track_exposure=True)
    return Variant(name=name, plan=plan, blocked_exits=blocked, preset=preset, sim=config, overrides=overrides,
                   shooter=shooter, shooter_id=shooter_id, cell=float(cell))


def batch_from_file(path: str | Path, *, shooter: str = "ppo", runs: int | None = None,
                    seed: int | None = None, block: int = DEFAULT_BLOCK) -> Batch:
    """Read a batch file and resolve every variant against its plan and the simulator.

    Raises:
        BatchFileError: naming the batch file and the variant's key path for any problem,
            including those found while loading plans or applying elements.
    """
    from asi_design.errors import UnknownNameError
    from asi_design.io import load_plan
    from asi_design.io.batch_file import BatchFileError, read_batch_file

    bf = read_batch_file(path, shooter=shooter)
    plans: dict[Path, FloorPlan] = {}
    shooters: dict[str, str | None] = {}
    variants = []
    for spec in bf.variants:
        def fail(where: str, exc: Exception) -> BatchFileError:
            msg = exc.message if isinstance(exc, PlanError) else str(exc)
            return BatchFileError(msg, path=str(bf.path), where=f"{spec.where}{where}")

        if spec.plan not in plans:
            try:
                plans[spec.plan] = load_plan(spec.plan)
            except PlanError as exc:
                raise BatchFileError(str(exc), path=str(bf.path), where=f"{spec.where}.plan") from None
        base = plans[spec.plan]
        if spec.shooter not in shooters:
            try:
                shooters[spec.shooter] = check_shooter(spec.shooter)
            except (UnknownNameError, ModelError) as exc:
                raise fail(".shooter", exc) from None
        _check_sim(spec, fail)
        try:
            v = make_variant(base, name=spec.name, blocked=spec.blocked, elements=spec.elements, preset=spec.preset,
                             sim=spec.sim, shooter=spec.shooter, shooter_id=shooters[spec.shooter], cell=bf.cell)
        except PlanError as exc:
            where = exc.where or ""
            n0 = len(base.elements)
            if where.startswith("elements["):
                i = int(where[len("elements["):where.index("]")])
                where = f".elements[{i - n0}]{where[where.index(']') + 1:]}" if i >= n0 else f".plan ({where})"
            elif where == "blocked_exits":
                where = ".blocked"
            else:
                where = f".{where}" if where else ""
            raise fail(where, exc) from None
        except UnknownNameError as exc:  # an unknown exit id to block
            raise fail(".blocked", exc) from None
        variants.append(v)
    return Batch(kind="batch", name=bf.name, variants=tuple(variants), runs=int(runs or bf.runs),
                 seed=int(bf.seed if seed is None else seed), block=block, meta={"file": bf.path.name})


def _check_sim(spec, fail) -> None:
    """The variant's preset and sim overrides, checked with the key path of the culprit."""
    from asi_design.registry import suggest
    from asi_design.sim import PRESETS

    if spec.preset not in PRESETS:
        raise fail(".preset", AsiDesignError(f"unknown sim preset {spec.preset!r}{suggest(spec.preset, list(PRESETS))}"))
    names = [f.name for f in dataclasses.fields(SimConfig)]
    for key in spec.sim:
        if key not in names:
            raise fail(f".sim.{key}", AsiDesignError(f"unknown sim field {key!r}{suggest(key, names)}"))
    try:
        SimConfig.preset(spec.preset, **spec.sim)
    except (SimulationError, TypeError) as exc:
        raise fail(".sim", AsiDesignError(str(exc).removeprefix("sim config: "))) from None


# ---------------------------------------------------------------------- tasks and workers
def plan_tasks(batch: Batch, store) -> list[Task]:
    """Blocks of consecutive run indices still missing from ``store``, variant by variant."""
    tasks = []
    for v in batch.variants:
        missing = store.missing_runs(v.name, batch.runs)
        start = prev = None
        for i in missing + [None]:
            if start is not None and (i is None or i != prev + 1 or i - start >= batch.block):
                tasks.append(Task(v.name, start, prev - start + 1))
                start = None
            if i is not None and start is None:
                start = i
            prev = i
    return tasks


@dataclass(frozen=True, kw_only=True, eq=False)
class _Job:
    """What travels to a worker: the variant (its plan without element specs), seed and range."""

    variant: Variant
    seed: int
    task: Task
    threads: int | None = None


_SHOOTER_CACHE: dict[str, Any] = {}


def episode_metrics(r: EpisodeRecord) -> dict[str, Any]:
    """The per-run metrics row of one episode (rates as fractions)."""
    return {
        "evacuation_rate": r.evacuation_rate, "harm_rate": r.harm_rate,
        "sheltered_safe_rate": r.sheltered_safe_rate,
        "sheltered_rate": r.sheltered / r.occupants if r.occupants else 0.0,
        "time_to_first_harm": r.time_to_first_harm, "occupants": r.occupants, "evacuated": r.evacuated,
        "harmed": r.harmed, "sheltered": r.sheltered, "sheltered_safe": r.sheltered_safe, "duration": r.duration,
        "steps": r.steps, "end_reason": r.end_reason, "total_reward": r.total_reward,
        "exits_used": dict(r.exits_used), "exposure_s": r.exposure_s,
        "exposure_per_occupant_s": r.exposure_per_occupant_s, "visible_area_m2": r.visible_area_m2,
    }


def simulate_block(job: _Job) -> tuple[str, list[dict[str, Any]], float, float]:
    """Worker side: simulate one task; returns ``(variant, rows, world_seconds, total_seconds)``."""
    from asi_design.sim import run_episodes
    from asi_design.world import build_world

    t0 = time.perf_counter()
    if job.threads:
        import numba

        numba.set_num_threads(max(1, min(job.threads, numba.config.NUMBA_NUM_THREADS)))
    v = job.variant
    world = build_world(v.plan, cell=v.cell, blocked_exits=v.blocked_exits)
    t1 = time.perf_counter()
    shooter = _SHOOTER_CACHE.get(v.shooter)
    if shooter is None:
        shooter = _SHOOTER_CACHE[v.shooter] = _make_shooter(v.shooter)
    records = run_episodes(world, shooter, n_runs=job.task.n_runs, seed=job.seed, config=v.sim,
                           first_run=job.task.first_run)
    rows = [{"run_index": r.run_index, "seed": job.seed, "metrics": episode_metrics(r), "record": r.to_dict()}
            for r in records]
    return v.name, rows, t1 - t0, time.perf_counter() - t0


def _jobs(batch: Batch, tasks: list[Task], threads: int | None) -> list[_Job]:
    # Element specs stay behind: their geometry is already in the plan, and ElementSpec params
    # (a mappingproxy) do not pickle with the standard pickler.
    light = {v.name: _ship(v) for v in batch.variants}
    return [_Job(variant=light[t.variant], seed=variant_seed(batch.seed, t.variant), task=t, threads=threads)
            for t in tasks]


def _ship(v: Variant) -> Variant:
    from dataclasses import replace

    return replace(v, plan=v.plan.replace(elements=()))


def default_jobs() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def run_batch(batch: Batch, store, *, jobs: int | None = None, scheduler: str | None = None,
              progress: bool | None = None, on_block: Callable[[str, int], None] | None = None) -> BatchRun:
    """Simulate every run of ``batch`` missing from ``store`` and write them as blocks finish.

    Args:
        batch: the variants; the store must have been opened for ``batch.config()``.
        store: an open :class:`~asi_design.store.RunStore`.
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
    from tqdm import tqdm

    bar = tqdm(total=total, initial=total - todo, unit="run", file=sys.stderr, disable=not show,
               desc=batch.name[:30], dynamic_ncols=True, leave=False)
    try:
        for name, rows, world_s, work_s in _execute(batch, tasks, jobs=jobs, scheduler=scheduler):
            new = store.add_runs(name, rows)
            stats.new_runs += new
            stats.world_seconds += world_s
            stats.worker_seconds += work_s
            bar.update(len(rows))
            if on_block is not None:
                on_block(name, new)
    finally:
        bar.close()
    stats.seconds = time.perf_counter() - t_start
    return stats


def _execute(batch: Batch, tasks: list[Task], *, jobs: int | None, scheduler: str | None):
    """Yield worker results in completion order, however the work is spread."""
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
            yield simulate_block(job)
        return
    from joblib import Parallel, delayed

    threads = max(1, default_jobs() // n)
    par = Parallel(n_jobs=n, backend="loky", return_as="generator_unordered", batch_size=1, pre_dispatch="2*n_jobs")
    yield from par(delayed(simulate_block)(job) for job in _jobs(batch, tasks, threads))


def _execute_dask(jobs: list[_Job], address: str):
    try:
        from distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - a declared dependency
        raise AsiDesignError(f"--scheduler needs dask.distributed: {exc}") from None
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
