"""``run_search``: Optuna proposes designs, the race decides how many runs each gets, the store keeps them.

The loop, for ``trials`` candidates (``jobs`` of them at a time):

1. Optuna asks for a design (:meth:`~asi_design.search.space.DesignSpace.suggest`: TPE for one
   objective, NSGA-II for several). One that breaks an exclusion or the budget, fails the design
   check or a constraint is a failed trial with its reason, and is not simulated.
2. The race (:mod:`asi_design.search.race`): the candidate's first ``racing.start`` runs, then
   ``racing.step`` more a round, paired run by run with the baseline's (common random numbers);
   after each round its difference goes to Optuna as an intermediate value, and a candidate
   shown worse than the best so far is pruned (Optuna's pruner, :func:`_race_pruner`).
3. After the trials, the best designs (the Pareto front with several objectives) run on until
   each one's paired 95 % CI against the baseline is within +-``precision``.

Everything is resumable: the runs live in ``runs.sqlite`` (:class:`~asi_design.runs.store.RunStore`,
one variant per design, named by the design's key) and the trials in ``search.sqlite``
(Optuna's RDB storage). A trial that was running when the process died is asked again with the
same parameters; its stored runs are reused, so no run is simulated twice.
"""

from __future__ import annotations

import dataclasses
import hashlib
import logging
import math
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from asi_design.core.canonical import canonical_json
from asi_design.core.errors import PlanError
from asi_design.core.extras import import_extra
from asi_design.core.version import __version__
from asi_design.io.search_file import OBJECTIVES, SearchFile
from asi_design.plan.checks import ibc_occupant_limit
from asi_design.plan.floorplan import FloorPlan
from asi_design.runs.execute import run_batch
from asi_design.runs.metrics import plugin_metrics
from asi_design.runs.store import RunStore
from asi_design.runs.variant import Batch, Variant, make_variant
from asi_design.search.race import Interval, equivalent, paired_interval, race_step, worse_than
from asi_design.search.space import Design, DesignSpace, Invalid
from asi_design.world.build import build_world
from asi_design.world.check import design_check

__all__ = ["FullPrecision", "SearchResult", "TrialResult", "full_precision", "run_search"]

STUDY = "search"
_RATES = ("harm_rate", "evacuation_rate")


@dataclass(kw_only=True)
class TrialResult:
    """One trial as the report shows it."""

    number: int
    state: str
    design: Design | None
    runs: int = 0
    values: list[float] | None = None
    interval: Interval | None = None
    stop: str = ""
    reason: str = ""
    stored_after: int = 0  # runs in the store when the trial finished (the search's cost so far)

    def to_dict(self) -> dict[str, Any]:
        return {
            "number": self.number,
            "state": self.state,
            "design": self.design.to_dict() if self.design else None,
            "label": self.design.label() if self.design else None,
            "runs": self.runs,
            "values": self.values,
            "difference": self.interval.to_dict() if self.interval else None,
            "stop": self.stop,
            "reason": self.reason,
            "stored_after": self.stored_after,
        }


@dataclass(kw_only=True)
class SearchResult:
    """What a search found and what it cost."""

    file: SearchFile
    base: FloorPlan
    space: DesignSpace
    trials: list[TrialResult]
    top: list[TrialResult]
    seed: int
    precision: float
    store: Any
    variants: dict[str, list[Variant]]
    baseline_runs: int
    simulated_runs: int = 0
    simulation_s: float = 0.0
    wall_s: float = 0.0
    interrupted_trials: int = 0
    config: dict[str, Any] = field(default_factory=dict)


class _Runs:
    """The runs of every design variant, simulated on demand and read back as arrays."""

    def __init__(self, sf: SearchFile, store: RunStore, *, seed: int, jobs, scheduler, progress: bool):
        self.sf, self.store, self.seed = sf, store, seed
        self.jobs, self.scheduler, self.progress = jobs, scheduler, progress
        self.cache: dict[str, dict[str, np.ndarray]] = {}
        self.simulated = 0
        self.seconds = 0.0

    def ensure(self, wanted: list[tuple[Variant, int]]) -> None:
        """Every variant simulated up to its run count (grouped by count: one batch each)."""
        by_n: dict[int, list[Variant]] = {}
        for v, n in wanted:
            if self.store.count(v.name) < n:
                by_n.setdefault(n, []).append(v)
        for n, vs in sorted(by_n.items()):
            unique = list({v.name: v for v in vs}.values())
            batch = Batch(kind="search", name=self.sf.name, variants=tuple(unique), runs=n, seed=self.seed, paired=True)
            t = time.perf_counter()
            stats = run_batch(batch, self.store, jobs=self.jobs, scheduler=self.scheduler, progress=self.progress)
            self.seconds += time.perf_counter() - t
            self.simulated += stats.new_runs

    def values(self, v: Variant, metric: str, n: int) -> np.ndarray:
        """``metric`` of ``v``'s runs ``0 .. n-1`` (rates in percent; a time that never came: the incident's end)."""
        got = self.cache.setdefault(v.name, {})
        have = got.get(metric, np.zeros(0))
        if len(have) < n:  # only the runs not read yet (a stored run never changes); ensure() stored 0 .. n-1
            raw = self.store.numbers(v.name, metric, start=len(have), stop=n)
            fill = float(v.sim.time_cap)
            arr = np.array([fill if x is None or math.isnan(x) else float(x) for x in raw], float)
            got[metric] = have = np.concatenate([have, arr * 100.0 if metric in _RATES else arr])
        return have[:n]

    def series(self, vs: list[Variant], n: int, metric: str, *, sign: int, against: str) -> np.ndarray:
        """A design's objective per run over its shooters' variants ``vs``: their mean, or the worst
        shooter's (the one whose mean is worst; ``sign`` +1 where lower is better)."""
        rows = np.stack([self.values(v, metric, n) for v in vs])
        if len(vs) == 1 or against == "mean":
            return rows.mean(axis=0)
        return rows[int(np.argmax(sign * rows.mean(axis=1)))]


def _optuna():
    optuna = import_extra("optuna", "asi-design search (the optimiser)")
    logging.getLogger("optuna").setLevel(logging.WARNING)
    return optuna


def _sampler(optuna, sf: SearchFile, seed: int, random: bool):
    """Random, NSGA-II (several objectives) or TPE: multivariate and grouped, since a change's
    values exist only when its switch is on (a conditional space)."""
    if random:
        return optuna.samplers.RandomSampler(seed=seed)
    if len(sf.objectives) > 1:
        return optuna.samplers.NSGAIISampler(seed=seed, population_size=8)
    with warnings.catch_warnings():  # multivariate and group are marked experimental
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return optuna.samplers.TPESampler(seed=seed, n_startup_trials=6, multivariate=True, group=True)


def search_config(sf: SearchFile, plan: FloorPlan, seed: int, precision: float, random: bool) -> dict[str, Any]:
    """What identifies a search's numbers (the store's batch config; a changed file starts no mixed store)."""
    return {
        "asi_batch": 1,
        "kind": "search",
        "version": 1,
        "name": sf.name,
        "base": {"name": plan.name, "fingerprint": plan.fingerprint()},
        "seed": seed,
        "precision": precision,
        "sampler": "random" if random else ("nsga2" if len(sf.objectives) > 1 else "tpe"),
        "objectives": list(sf.objectives),
        "shooters": list(sf.shooters or (sf.shooter,)),
        "against": sf.against,
        "preset": sf.preset,
        "sim": dict(sf.sim),
        "cell": sf.cell,
        "budget": sf.budget,
        "racing": dataclasses.asdict(sf.racing),
        "constraints": dict(sf.constraints),
        "changes": [dataclasses.asdict(c) | {"where": None} for c in sf.changes],
    }


def run_search(
    sf: SearchFile,
    base: FloorPlan,
    space: DesignSpace,
    out: Path,
    *,
    trials: int,
    shooter_ids: dict[str, str | None],
    jobs: int | None = None,
    scheduler: str | None = None,
    precision: float | None = None,
    seed: int | None = None,
    progress: bool = False,
    racing: bool = True,
    random: bool = False,
    run_budget: int | None = None,
    on_trial: Callable[[TrialResult], None] | None = None,
) -> SearchResult:
    """Search ``space`` for ``trials`` trials, writing ``runs.sqlite`` and ``search.sqlite`` in ``out``.

    Args:
        racing: ``False`` runs every candidate until settled or capped (no pruning): the
            reference the race's savings are measured against.
        random: Optuna's random sampler instead of TPE / NSGA-II (the comparison docs/search.md gives).
        run_budget: stop asking for trials once the store holds this many runs (the trials
            asked so far finish their race): searches compared at an equal run budget.
        on_trial: called with each finished trial (the command's progress line).
    """
    optuna = _optuna()
    t_start = time.perf_counter()
    seed = sf.seed if seed is None else int(seed)
    precision = sf.precision if precision is None else float(precision)
    shooters = list(sf.shooters or (sf.shooter,))
    metric = next(o for o in sf.objectives if o != "cost")
    sign = 1 if OBJECTIVES[metric] == "minimize" else -1
    config = search_config(sf, base, seed, precision, random) | {"racing_on": racing}
    out.mkdir(parents=True, exist_ok=True)
    store = RunStore(out / "runs.sqlite")
    store.open_batch(config, command="search")
    runs = _Runs(sf, store, seed=seed, jobs=jobs, scheduler=scheduler, progress=progress)

    def variants_of(design: Design, plan: FloorPlan) -> list[Variant]:
        return [
            make_variant(
                plan,
                name=design.name if len(shooters) == 1 else f"{design.name} @ {s}",
                preset=sf.preset,
                sim=sf.sim,
                shooter=s,
                shooter_id=shooter_ids.get(s),
                cell=sf.cell,
            )
            for s in shooters
        ]

    base_variants = variants_of(Design(changes=(), cost=0.0), base)
    variants: dict[str, list[Variant]] = {"baseline": base_variants}
    # Designs whose worlds are the same raster (a wall 1.55 or 1.6 m long at 0.25 m cells) have the
    # same runs: simulated once, under the first such design's name. Not with plugin metrics, which
    # may read the plan itself.
    same_world: dict[str, list[Variant]] | None = {} if not plugin_metrics() else None
    if same_world is not None:
        same_world[_world_key(base_variants[0])] = base_variants

    def alias(vs: list[Variant]) -> list[Variant]:
        if same_world is None:
            return vs
        return same_world.setdefault(_world_key(vs[0]), vs)

    def series(vs: list[Variant], n: int) -> np.ndarray:
        return runs.series(vs, n, metric, sign=sign, against=sf.against)

    pruner = _race_pruner(optuna)
    storage = _storage(optuna, out / "search.sqlite")
    directions = [OBJECTIVES[o] for o in sf.objectives]
    study = optuna.create_study(
        study_name=STUDY,
        storage=storage,
        load_if_exists=True,
        directions=directions,
        sampler=_sampler(optuna, sf, seed, random),
        pruner=pruner,
    )
    TrialState = optuna.trial.TrialState
    interrupted = 0
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):  # the process before this one died
        study.enqueue_trial(t.params, user_attrs={"resumed_from": t.number})
        storage.set_trial_user_attr(t._trial_id, "interrupted", True)
        storage.set_trial_state_values(t._trial_id, state=TrialState.FAIL)
        interrupted += 1

    def counted(t) -> bool:
        return t.state in (TrialState.COMPLETE, TrialState.PRUNED) or (
            t.state == TrialState.FAIL and not t.user_attrs.get("interrupted")
        )

    results: dict[int, TrialResult] = {}
    # The designs the race measures candidates against: the baseline (no change, cost 0) and
    # every completed one, as (cost, sign * difference, variants, runs).
    done_designs: list[tuple[float, float, list[Variant], int]] = [(0.0, 0.0, base_variants, 0)]
    by_cost = "cost" in sf.objectives

    def best_series(cost: float, n: int) -> np.ndarray:
        """The best design so far (with several objectives: the best that costs no more), its runs."""
        pool = [d for d in done_designs if not by_cost or d[0] <= cost + 1e-9]
        _c, _v, vs, runs_b = min(pool, key=lambda d: d[1])
        return series(vs, max(runs_b, n) if vs is base_variants else runs_b)

    def remember(tr: TrialResult, vs: list[Variant] | None) -> None:
        results[tr.number] = tr
        if vs is not None:
            variants[tr.design.name] = vs
        if tr.state == "COMPLETE" and tr.interval is not None and vs is not None:
            done_designs.append((tr.design.cost, sign * tr.interval.mean, vs, tr.runs))

    # Trials finished before a restart: their numbers, from the stored runs.
    for t in study.get_trials(deepcopy=False):
        if not counted(t):
            continue
        tr = _stored_trial(t, space, sf)
        vs = None
        if tr.design is not None and tr.state != "FAIL":
            vs = alias(variants_of(tr.design, space.plan_of(tr.design))) if tr.design.changes else base_variants
        if vs is not None and tr.runs:
            tr.interval = paired_interval(series(base_variants, tr.runs), series(vs, tr.runs), alpha=sf.racing.alpha)
        remember(tr, vs)

    rc = sf.racing
    screen = (
        rc.screen if rc.screen is not None else 2.0 * precision
    )  # a candidate's race; the final designs get `precision`
    width = max(1, int(jobs or 1))
    done = sum(1 for t in study.get_trials(deepcopy=False) if counted(t))
    bar = tqdm(
        total=trials,
        initial=min(done, trials),
        unit="trial",
        desc="search",
        disable=not progress,
        file=sys.stderr,
        leave=False,
    )
    try:
        while done < trials and (run_budget is None or store.count() < run_budget):
            generation = []
            for _ in range(min(width, trials - done)):
                trial = study.ask()
                try:
                    design = space.suggest(trial)
                    _plan, vs = _candidate(space, design, sf, variants_of)
                    vs = alias(vs) if vs is not None else None
                except Invalid as exc:
                    trial.set_user_attr("reason", str(exc))
                    study.tell(trial, state=TrialState.FAIL)
                    tr = TrialResult(number=trial.number, state="FAIL", design=None, reason=str(exc))
                    tr.stored_after = store.count()
                    remember(tr, None)
                    _finished(tr, bar, on_trial)
                    done += 1
                    continue
                trial.set_user_attr("design", design.to_dict())
                generation.append([trial, design, vs or base_variants, rc.start])  # no change: the baseline
            active = list(generation)
            while active:
                runs.ensure([(v, n) for _, _, vs, n in active for v in vs + base_variants])
                still = []
                for item in active:
                    trial, design, vs, n = item
                    cand = series(vs, n)
                    base_s = series(base_variants, n)
                    iv = paired_interval(base_s, cand, alpha=rc.alpha)
                    step = race_step(
                        base_s,
                        cand,
                        best_series(design.cost, n) if racing else None,
                        sign=sign,
                        precision=screen,
                        max_runs=rc.max_runs,
                        alpha=rc.alpha,
                    )
                    if len(directions) == 1:
                        trial.report(iv.mean, step=n)
                        if step == "worse":
                            pruner.worse.add(trial.number)
                        if trial.should_prune():
                            step = "worse"
                    if step == "more":
                        item[3] = min(n + rc.step, rc.max_runs)
                        still.append(item)
                        continue
                    trial.set_user_attr("runs", n)
                    if step == "worse":
                        study.tell(trial, state=TrialState.PRUNED)
                        tr = TrialResult(
                            number=trial.number,
                            state="PRUNED",
                            design=design,
                            runs=n,
                            interval=iv,
                            stop="worse than the best so far",
                        )
                    else:
                        values = _values(sf, design, iv)
                        study.tell(trial, values)
                        tr = TrialResult(
                            number=trial.number,
                            state="COMPLETE",
                            design=design,
                            runs=n,
                            values=values,
                            interval=iv,
                            stop=step,
                        )
                    tr.stored_after = store.count()
                    remember(tr, vs)
                    _finished(tr, bar, on_trial)
                    done += 1
                active = still
    finally:
        bar.close()

    # The final race: every completed design runs on until it is known to within +-precision, or
    # until it is shown worse than one that is better on its mean (and, with cost an objective,
    # costs no more). The recommended designs are the best of those left.
    finals: dict[str, list] = {}
    for tr in _front(sf, list(results.values())):  # designs of the same world race once (the cheapest, first)
        vs = variants[tr.design.name]
        if vs[0].name not in finals or tr.design.cost < finals[vs[0].name][0].design.cost:
            finals[vs[0].name] = [tr, vs, tr.runs]
    dropped: set[str] = set()
    while True:
        live = [f for k, f in finals.items() if k not in dropped]
        for f in live:
            f[0].interval = paired_interval(series(base_variants, f[2]), series(f[1], f[2]), alpha=0.05)
            f[0].runs = f[2]
        todo = []
        for f in live:
            tr, vs, n = f
            rank = (sign * tr.interval.mean, tr.design.cost, tr.number)
            rivals = [
                g
                for g in live
                if g is not f
                and g[1][0].name not in dropped
                and (not by_cost or g[0].design.cost <= tr.design.cost + 1e-9)
                and (sign * g[0].interval.mean, g[0].design.cost, g[0].number) < rank
            ]
            if racing and any(worse_than(series(g[1], g[2]), series(vs, n), sign=sign, alpha=rc.alpha) for g in rivals):
                dropped.add(vs[0].name)
                tr.stop = "final race: shown worse than a better design"
                continue
            twin = next(
                (
                    g
                    for g in rivals
                    if racing and equivalent(series(g[1], g[2]), series(vs, n), margin=precision, alpha=rc.alpha)
                ),
                None,
            )
            if twin is not None:  # no better than a design it cannot be told from: a duplicate
                dropped.add(vs[0].name)
                tr.stop = f"final race: equivalent (within ±{precision:g}) to trial {twin[0].number}, which is no worse"
                continue
            if tr.interval.half_width > precision and n < rc.final_max_runs:
                f[2] = min(n + rc.step, rc.final_max_runs)
                todo.append(f)
        if not todo:
            break
        runs.ensure([(v, n) for _, vs, n in todo for v in vs + base_variants])
    top = _front(sf, [f[0] for k, f in finals.items() if k not in dropped])[: sf.top]
    baseline_runs = max([rc.start] + [tr.runs for tr in results.values() if tr.design is not None])
    return SearchResult(
        file=sf,
        base=base,
        space=space,
        trials=sorted(results.values(), key=lambda r: r.number),
        top=top,
        seed=seed,
        precision=precision,
        store=store,
        variants=variants,
        baseline_runs=baseline_runs,
        simulated_runs=runs.simulated,
        simulation_s=runs.seconds,
        wall_s=time.perf_counter() - t_start,
        interrupted_trials=interrupted,
        config=config | {"package_version": __version__},
    )


def _world_key(v: Variant) -> str:
    """A digest of what a variant's runs depend on: its world's every layer, the sim config, the
    shooter, the seed's use (paired) and the occupant count."""
    grid, _nav = build_world(v.plan, cell=v.cell, blocked_exits=v.blocked_exits)
    h = hashlib.sha256()
    for f in dataclasses.fields(grid):
        value = getattr(grid, f.name)
        h.update(f.name.encode())
        if isinstance(value, np.ndarray):
            h.update(str((value.dtype.str, value.shape)).encode())
            h.update(np.ascontiguousarray(value).tobytes())
        else:
            h.update(repr(value).encode())
    h.update(canonical_json({"sim": v.sim.to_dict(), "shooter": v.shooter, "id": v.shooter_id}).encode())
    h.update(repr((v.plan.occupant_count, tuple(lv.occupant_count for lv in v.plan.levels))).encode())
    return h.hexdigest()


def _storage(optuna, path: Path):
    """Optuna's RDB storage on a SQLite file, in WAL mode with ``synchronous=NORMAL``: each ask,
    report and tell is a commit, and a commit that waits for the disk costs more than the trial's
    bookkeeping. WAL keeps every committed trial through a killed process (not through a power cut)."""
    from sqlalchemy import event  # Optuna's own dependency: there only when the [search] extra is

    storage = optuna.storages.RDBStorage(f"sqlite:///{path.resolve()}", engine_kwargs={"connect_args": {"timeout": 60}})

    def pragmas(conn, _record) -> None:
        cur = conn.cursor()
        cur.execute("PRAGMA journal_mode=WAL")
        cur.execute("PRAGMA synchronous=NORMAL")
        cur.close()

    event.listen(storage.engine, "connect", pragmas)
    storage.engine.dispose()  # the connections made while the schema was set up go; new ones get the pragmas
    return storage


def _race_pruner(optuna):
    """Optuna's pruner over the race's verdicts: a trial is pruned once the race put it in ``worse``
    (shown worse than the best design so far)."""

    class RacePruner(optuna.pruners.BasePruner):
        def __init__(self):
            self.worse: set[int] = set()

        def prune(self, study, trial) -> bool:
            return trial.number in self.worse

    return RacePruner()


def _candidate(space: DesignSpace, design: Design, sf: SearchFile, variants_of):
    """The candidate's plan and variants, or :class:`Invalid` with the reason it may not run."""
    plan = space.plan_of(design)
    if not design.changes:
        return plan, None
    try:
        vs = variants_of(design, plan)
    except PlanError as exc:
        raise Invalid(f"the design check: {exc.message}") from None
    applied = vs[0].plan
    if sf.constraints.get("validate", True):
        try:
            build_world(applied, cell=sf.cell)  # the runs need it too: the check then reads its cached grid
        except PlanError as exc:
            raise Invalid(f"the design check: {exc.message}") from None
        check = design_check(applied, cell=sf.cell)
        if check.errors:
            e = check.errors[0]
            raise Invalid(f"the design check: [{e.code}] {e.where + ': ' if e.where else ''}{e.message}")
    if sf.constraints.get("ibc_occupant_limit"):
        limit = ibc_occupant_limit(applied)
        if limit is not None and applied.occupant_count > limit:
            raise Invalid(f"{applied.occupant_count} occupants exceed the IBC occupant load of {limit}")
    low = sf.constraints.get("min_exit_width")
    if low is not None:
        narrow = [e.id for e in applied.exits if e.width < low]
        if narrow:
            raise Invalid(f"exit {narrow[0]} is narrower than the minimum egress width of {low:g} m")
    return plan, vs


def _values(sf: SearchFile, design: Design, iv: Interval) -> list[float]:
    return [float(design.cost) if o == "cost" else float(iv.mean) for o in sf.objectives]


def _finished(tr: TrialResult, bar, on_trial) -> None:
    bar.update(1)
    if on_trial is not None:
        on_trial(tr)


def _stored_trial(t, space: DesignSpace, sf: SearchFile) -> TrialResult:
    """A trial a previous process finished, rebuilt from Optuna's storage."""
    state = t.state.name
    d = t.user_attrs.get("design")
    design = _design_from(d, space) if d else None
    return TrialResult(
        number=t.number,
        state=state,
        design=design,
        runs=int(t.user_attrs.get("runs", 0)),
        values=list(t.values) if t.values is not None else None,
        stop="worse than the best so far" if state == "PRUNED" else "",
        reason=str(t.user_attrs.get("reason", "")),
    )


def _design_from(d: dict[str, Any], space: DesignSpace) -> Design:
    from asi_design.search.space import Chosen

    chosen = tuple(
        Chosen(change=c["change"], kind=c["kind"], values={k: v for k, v in c.items() if k not in ("change", "kind")})
        for c in d["changes"]
    )
    return Design(changes=chosen, cost=float(d["cost"]))


def _front(sf: SearchFile, trials: list[TrialResult]) -> list[TrialResult]:
    """The best completed designs: by the objective (one), or the Pareto front by objective then cost."""
    done = [t for t in trials if t.state == "COMPLETE" and t.design is not None and t.design.changes and t.values]
    signs = [1 if OBJECTIVES[o] == "minimize" else -1 for o in sf.objectives]
    for t in done:  # the latest numbers: the final race measures on after Optuna was told
        if t.interval is not None:
            t.values = _values(sf, t.design, t.interval)
    key = [tuple(s * v for s, v in zip(signs, t.values)) for t in done]
    if len(sf.objectives) == 1:
        order = sorted(range(len(done)), key=lambda i: (key[i], done[i].design.cost, done[i].number))
        unique, seen = [], set()
        for i in order:
            if done[i].design.name not in seen:
                seen.add(done[i].design.name)
                unique.append(done[i])
        return unique
    front = [
        t
        for i, t in enumerate(done)
        if not any(all(a <= b for a, b in zip(key[j], key[i])) and key[j] != key[i] for j in range(len(done)))
    ]
    front.sort(key=lambda t: (tuple(s * v for s, v in zip(signs, t.values)), t.number))
    unique, seen = [], set()
    for t in front:
        if t.design.name not in seen:
            seen.add(t.design.name)
            unique.append(t)
    return unique


@dataclass(frozen=True, kw_only=True)
class FullPrecision:
    """What running every trial of a search to full precision takes (the race's reference)."""

    runs: int
    best: str
    best_interval: Interval
    intervals: dict[str, Interval]


def full_precision(res: SearchResult, *, jobs: int | None = None) -> FullPrecision:
    """Run every simulated design of ``res`` (completed or stopped early) on until its paired CI
    against the baseline is within the search's precision (or ``final_max_runs``), in the same store.

    Returns the runs that takes (each distinct design and the baseline once) and which design is
    then best: what racing is measured against (docs/search.md).
    """
    sf, rc = res.file, res.file.racing
    metric = next(o for o in sf.objectives if o != "cost")
    sign = 1 if OBJECTIVES[metric] == "minimize" else -1
    runs = _Runs(sf, res.store, seed=res.seed, jobs=jobs, scheduler=None, progress=False)
    base = res.variants["baseline"]

    def series(vs, n):
        return runs.series(vs, n, metric, sign=sign, against=sf.against)

    designs = {  # each distinct world once: designs of the same raster share their runs
        res.variants[t.design.name][0].name: res.variants[t.design.name]
        for t in res.trials
        if t.design is not None and t.design.changes and t.state != "FAIL"
    }
    designs.pop(base[0].name, None)
    n_of = dict.fromkeys(designs, rc.start)
    out: dict[str, Interval] = {}
    todo = list(designs)
    while todo:
        runs.ensure([(v, n_of[d]) for d in todo for v in designs[d] + base])
        nxt = []
        for d in todo:
            iv = paired_interval(series(base, n_of[d]), series(designs[d], n_of[d]), alpha=0.05)
            out[d] = iv
            if iv.half_width > res.precision and n_of[d] < rc.final_max_runs:
                n_of[d] = min(n_of[d] + rc.step, rc.final_max_runs)
                nxt.append(d)
        todo = nxt
    best = min(out, key=lambda d: sign * out[d].mean)
    total = len(base) * (sum(n_of.values()) + max(n_of.values(), default=0))  # every shooter's runs
    return FullPrecision(runs=total, best=best, best_interval=out[best], intervals=out)
