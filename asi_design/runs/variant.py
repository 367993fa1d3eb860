"""Variants and batches: the design alternatives a command simulates, and how many runs each.

A batch is a list of :class:`Variant` (a plan with its elements applied, exits blocked, a sim
configuration and a shooter) and a number of runs per variant; :mod:`asi_design.runs.execute`
simulates it into a :class:`~asi_design.runs.store.RunStore`. Run ``i`` of variant ``v`` is a
pure function of (:meth:`Batch.variant_seed`, ``i``). A *paired* batch (the default of
evaluate, compare and batch) runs every variant with the batch seed, so run ``i`` of each variant
draws the same occupants, speeds, reaction times, shooter spawn and policy noise as far as the
geometry allows (common random numbers, see ``SimConfig.common_draws``), and a variant's numbers
never depend on its name; the analysis then pairs run ``i`` with run ``i``. An *independent*
batch (the exits study's default, ``--independent``) derives each variant's seed from its name
(:func:`variant_seed`), giving the independent groups the study's ANOVAs assume.
"""

from __future__ import annotations

import dataclasses
import zlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from asi_design.core.defaults import BLOCK, CELL, EQUIVALENCE_MARGIN
from asi_design.core.diagnostics import Issue
from asi_design.core.errors import AsiDesignError, ConfigError, ModelError, PlanError, SimulationError, UnknownNameError
from asi_design.core.registry import suggest
from asi_design.elements.apply import apply_elements
from asi_design.io.batch_file import BatchFileError, read_batch_file
from asi_design.io.registry import load_plan
from asi_design.plan.checks import deferred_validation
from asi_design.plan.floorplan import ElementSpec, FloorPlan
from asi_design.shooters.registry import check_shooter
from asi_design.sim.config import PRESETS, SimConfig
from asi_design.world.check import DesignCheck, design_check
from asi_design.world.raster import check_blocked_exits

__all__ = ["BATCH_TRAJECTORY_EVERY", "Batch", "Variant", "batch_from_file", "make_variant", "variant_seed"]

#: Steps between stored points of the shooter's path in a batch's runs (0.5 s at the 0.1 s step).
BATCH_TRAJECTORY_EVERY = 5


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
        issues: what the design check found on the plan (warnings, and errors when the command
            ran with ``--force``), for the report; not part of :meth:`config` (the plan is).
        design: for a variant that plays design ``design`` against another shooter (the
            vulnerability envelope, :mod:`asi_design.runs.envelope`), that design's variant
            name: it takes that variant's seed, so every shooter meets the same incidents even in
            an independent batch. ``None``: the variant is a design of its own.
    """

    name: str
    plan: FloorPlan
    blocked_exits: tuple[str, ...] = ()
    preset: str = "default"
    sim: SimConfig = field(default_factory=SimConfig)
    overrides: Mapping[str, Any] = field(default_factory=dict)
    shooter: str = "ppo"
    shooter_id: str | None = None
    cell: float = CELL
    issues: tuple[Issue, ...] = ()
    design: str | None = None

    @property
    def design_name(self) -> str:
        """The design this variant plays: its own name, or the one it shares incidents with."""
        return self.name if self.design is None else self.design

    def config(self) -> dict[str, Any]:
        """What identifies the variant's numbers (hashed by the store; no file paths)."""
        out = {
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
        if self.design is not None:  # only then: stores made before the envelope keep their hash
            out["design"] = self.design
        return out


@dataclass(frozen=True, kw_only=True, eq=False)
class Batch:
    """Variants, runs per variant and the seed: everything a store is opened for.

    Attributes:
        paired: every variant runs with ``seed`` (common random numbers; paired analysis);
            ``False``: each variant's seed comes from its name (independent groups).
        precision: run to precision instead of a fixed count: runs are added ``block`` at a
            time until every rate's 95 % CI half-width (of a comparison: every paired
            difference's) is at most this many percentage points, up to ``max_runs``; ``runs``
            is then the count reached so far and is left out of :meth:`config`.
        max_runs: the most runs per variant a precision or decide batch may take.
        decide: run until every design's verdicts against the baseline are settled (safer, less
            safe, equivalent within ``margin``; :mod:`asi_design.analysis.decide`), adding
            ``block`` runs a round to the baseline and the designs still open, up to
            ``max_runs``; ``runs`` is then the count reached so far and is left out of :meth:`config`.
        margin: the equivalence margin of the verdicts, percentage points. Part of :meth:`config`
            only with ``decide``, where it decides the run counts; otherwise only the report reads it.
        shooters: the vulnerability envelope's shooters (``--shooters``), each design's variants
            against each of them (:func:`asi_design.runs.envelope.with_shooters`); empty: none.
        trajectories: record every occupant's position and state (every ``trajectory_every``
            steps) in runs ``0 .. trajectories - 1`` of each variant, into the store's
            trajectory table. Not part of :meth:`config`: it changes no number, and a store
            resumed with a larger count simulates only the runs still lacking a trajectory.
    """

    kind: str
    name: str
    variants: tuple[Variant, ...]
    runs: int
    seed: int = 0
    block: int = BLOCK
    meta: Mapping[str, Any] = field(default_factory=dict)
    paired: bool = True
    precision: float | None = None
    max_runs: int | None = None
    decide: bool = False
    margin: float = EQUIVALENCE_MARGIN
    shooters: tuple[str, ...] = ()
    trajectories: int = 0

    def __post_init__(self) -> None:
        names = [v.name for v in self.variants]
        if not names:
            raise AsiDesignError("a batch needs at least one variant")
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise AsiDesignError(f"duplicate variant names: {', '.join(sorted(dup))}")
        if self.runs < 1 or self.block < 1:
            raise AsiDesignError(f"runs and block must be >= 1 (got {self.runs}, {self.block})")
        if isinstance(self.trajectories, bool) or not isinstance(self.trajectories, int) or self.trajectories < 0:
            raise ConfigError(f"--trajectories must be a whole number >= 0, got {self.trajectories!r}")
        if self.precision is not None:
            if not (isinstance(self.precision, (int, float)) and 0 < self.precision < 100):
                raise ConfigError(
                    f"--precision must be a number of percentage points in (0, 100), got {self.precision!r}"
                )
            if self.max_runs is None or self.max_runs < 2:
                raise ConfigError(f"--max-runs must be >= 2, got {self.max_runs!r}")
        if not (isinstance(self.margin, (int, float)) and 0 < self.margin < 100):
            raise ConfigError(f"--margin must be a number of percentage points in (0, 100), got {self.margin!r}")
        if self.decide:
            if self.precision is not None:
                raise ConfigError("--decide and --precision each decide the run count: give one of them")
            if self.max_runs is None or self.max_runs < 2:
                raise ConfigError(f"--max-runs must be >= 2, got {self.max_runs!r}")
            if self.shooters:
                raise ConfigError(
                    "--decide runs each design against one shooter: leave out --shooters "
                    "(or run the envelope with a fixed --runs)"
                )

    def config(self) -> dict[str, Any]:
        """The store's batch config: kind, runs (or the precision target), seed, pairing, every
        variant (not jobs or scheduler; block only where it decides the run count)."""
        out = {
            "asi_batch": 1,
            "kind": self.kind,
            "name": self.name,
            "runs": self.runs,
            "seed": self.seed,
            "paired": self.paired,
            "meta": dict(self.meta),
            "variants": [v.config() for v in self.variants],
        }
        cap = int(self.max_runs or 0)  # set whenever precision or decide is (__post_init__ checks it)
        if self.precision is not None:  # the count is an outcome; what decides it is the target and the step
            out["runs"] = None
            out["precision"] = {"points": float(self.precision), "max_runs": cap, "step": self.block}
        if self.decide:  # the counts are outcomes of the verdicts, the margin and the step
            out["runs"] = None
            out["decide"] = {"margin": float(self.margin), "max_runs": cap, "step": self.block}
        if self.shooters:  # only then, as for Variant.design
            out["shooters"] = list(self.shooters)
        return out

    def variant(self, name: str) -> Variant:
        return next(v for v in self.variants if v.name == name)

    def variant_seed(self, name: str) -> int:
        """The seed variant ``name`` is simulated with: the batch seed when paired, else one from the
        name of its design (:attr:`Variant.design_name`: its own, unless it plays another's)."""
        if self.paired:
            return self.seed
        return variant_seed(self.seed, next((v.design_name for v in self.variants if v.name == name), name))


def variant_seed(seed: int, name: str) -> int:
    """The 63-bit seed of variant ``name`` in a batch seeded with ``seed``."""
    ss = np.random.SeedSequence([int(seed), zlib.crc32(name.encode("utf-8"))])
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


# ---------------------------------------------------------------------- building variants
def make_variant(
    plan: FloorPlan,
    *,
    name: str,
    blocked: Iterable[str] = (),
    elements: Sequence[Mapping] = (),
    preset: str = "default",
    sim: Mapping[str, Any] | None = None,
    shooter: str = "ppo",
    shooter_id: str | None = None,
    cell: float = CELL,
) -> Variant:
    """A variant of ``plan``: ``elements`` appended and applied, ``blocked`` checked, sim resolved.

    Sight exposure is tracked (``track_exposure``) unless ``sim`` sets it: reports show it, and
    it never changes an episode's other numbers. The shooter's path is kept every
    :data:`BATCH_TRAJECTORY_EVERY` steps (0.5 s) unless ``sim`` sets ``trajectory_every``: a
    5-minute incident at every 0.1 s step is 3,000 points a run, most of what storing and
    reporting a batch cost, for figures that look the same at 1 m resolution.

    Raises:
        PlanError: an unknown element kind or bad parameter (key path ``elements[i]`` of the plan),
            an unknown or entrance exit id.
        SimulationError: an unknown preset or sim field.
    """
    if elements:
        specs = tuple(
            ElementSpec(kind=str(e["kind"]), params={k: v for k, v in e.items() if k != "kind"}) for e in elements
        )
        plan = plan.replace(elements=plan.elements + specs)
    plan = apply_elements(plan)
    blocked = check_blocked_exits(plan, blocked)
    overrides = dict(sim or {})
    config = SimConfig.preset(preset, **overrides)
    if "track_exposure" not in overrides:  # reports show sight exposure unless the user turned it off
        config = config.replace(track_exposure=True)
    if "trajectory_every" not in overrides:
        config = config.replace(trajectory_every=BATCH_TRAJECTORY_EVERY)
    return Variant(
        name=name,
        plan=plan,
        blocked_exits=blocked,
        preset=preset,
        sim=config,
        overrides=overrides,
        shooter=shooter,
        shooter_id=shooter_id,
        cell=float(cell),
    )


def batch_from_file(
    path: str | Path,
    *,
    shooter: str = "ppo",
    runs: int | None = None,
    seed: int | None = None,
    block: int = BLOCK,
    paired: bool = True,
    force: bool = False,
    fits: Callable[[FloorPlan, float], object] | None = None,
) -> Batch:
    """Read a batch file and resolve every variant against its plan and the simulator.

    Every plan goes through the design check (:func:`asi_design.world.check.design_check`),
    as ``validate`` runs it: a base plan it rejects is refused with ``validate``'s own line, a
    variant whose added elements make it fail with that line located at the variant; each
    variant keeps what the check found (``issues``). ``force`` lets through what the simulator
    can still run, as ``--force`` does. ``fits(plan, cell)`` is called on each plan before its
    design check rasterises it (the command line's memory estimate, which raises
    :class:`~asi_design.core.errors.PlanTooLargeError`).

    Raises:
        PlanError: a base plan fails the design check (the line ``validate`` ends with).
        BatchFileError: naming the batch file and the variant's key path for any other problem,
            including those found while applying a variant's elements.
    """
    bf = read_batch_file(path, shooter=shooter)
    plans: dict[Path, tuple[FloorPlan, DesignCheck]] = {}
    shooters: dict[str, str | None] = {}
    variants = []
    for spec in bf.variants:

        def fail(where: str, exc: Exception, at: str = spec.where) -> BatchFileError:
            msg = exc.message if isinstance(exc, PlanError) else str(exc)
            return BatchFileError(msg, path=str(bf.path), where=f"{at}{where}")

        if spec.plan not in plans:
            try:
                with deferred_validation():  # the design check below lists what is wrong, as validate does
                    plan = load_plan(spec.plan)
            except PlanError as exc:
                raise BatchFileError(str(exc), path=str(bf.path), where=f"{spec.where}.plan") from None
            if fits is not None:
                fits(plan, bf.cell)
            plans[spec.plan] = (plan, design_check(plan, cell=bf.cell).raise_for_errors(force=force))
        base, checked = plans[spec.plan]
        if spec.shooter not in shooters:
            try:
                shooters[spec.shooter] = check_shooter(spec.shooter)
            except (UnknownNameError, ModelError) as exc:
                raise fail(".shooter", exc) from None
        _check_sim(spec, fail)
        try:
            v = make_variant(
                base,
                name=spec.name,
                blocked=spec.blocked,
                elements=spec.elements,
                preset=spec.preset,
                sim=spec.sim,
                shooter=spec.shooter,
                shooter_id=shooters[spec.shooter],
                cell=bf.cell,
            )
        except PlanError as exc:
            where = exc.where or ""
            n0 = len(base.elements)
            if where.startswith("elements["):
                i = int(where[len("elements[") : where.index("]")])
                where = f".elements[{i - n0}]{where[where.index(']') + 1 :]}" if i >= n0 else f".plan ({where})"
            elif where == "blocked_exits":
                where = ".blocked"
            else:
                where = f".{where}" if where else ""
            raise fail(where, exc) from None
        except UnknownNameError as exc:  # an unknown exit id to block
            raise fail(".blocked", exc) from None
        if spec.elements:  # what the variant's own elements do to the plan, checked as validate would
            checked = design_check(base.replace(elements=v.plan.elements), cell=bf.cell)
            refusal = checked.error(force=force)
            if refusal is not None:
                raise fail("", refusal)
        variants.append(dataclasses.replace(v, issues=checked.issues))
    return Batch(
        kind="batch",
        name=bf.name,
        variants=tuple(variants),
        runs=int(runs or bf.runs),
        seed=int(bf.seed if seed is None else seed),
        block=block,
        meta={"file": bf.path.name},
        paired=paired,
    )


def _check_sim(spec, fail) -> None:
    """The variant's preset and sim overrides, checked with the key path of the culprit."""
    if spec.preset not in PRESETS:
        raise fail(
            ".preset", AsiDesignError(f"unknown sim preset {spec.preset!r}{suggest(spec.preset, list(PRESETS))}")
        )
    names = [f.name for f in dataclasses.fields(SimConfig)]
    for key in spec.sim:
        if key not in names:
            raise fail(f".sim.{key}", AsiDesignError(f"unknown sim field {key!r}{suggest(key, names)}"))
    try:
        SimConfig.preset(spec.preset, **spec.sim)
    except (SimulationError, TypeError) as exc:
        raise fail(".sim", AsiDesignError(str(exc).removeprefix("sim config: "))) from None
