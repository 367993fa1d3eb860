"""Batch files: many design variants of one study in one YAML file (``asi-design batch FILE``).

A batch file is data only; it is read with the same guarded loader as plans (no tags, no alias
bombs, size cap) and checked against the models below with the rules every input file shares
(:mod:`asi_design.io.schema`: an unknown key is an error with a "did you mean", a string takes
no number, an exit id may be a whole number), so every mistake is one line naming the file and
the key path (``variants[2].sweep``). What the values *mean*
(whether an exit id exists, whether ``sim.occupant_sped`` is a simulator field, whether a
design element kind is installed) is checked later by :mod:`asi_design.runs`, which knows
the plans and the simulator; it raises the same :class:`BatchFileError` with the same paths.

Format 1::

    asi_batch: 1                 # required: format version
    name: Wing walls by the lobby
    base: ../layouts/office.yaml # plan every variant starts from (relative to this file)
    runs: 100                    # per variant
    seed: 0
    preset: default              # sim preset; sim: {field: value} overrides it
    shooter: ppo                 # registered name or a model folder
    variants:
      - name: baseline
      - name: no exit-5
        blocked: [exit-5]
      - name: wing wall
        elements:                # design elements appended to the plan
          - {kind: wing_wall, at: [30, 20], length: 2.0, angle: 90}
        sweep:                   # one variant per value (several keys: every combination)
          elements[0].length: [0.5, 1, 2, 3]

Sweep keys are key paths into the variant (``elements[0].length``, ``sim.occupant_speed``,
``blocked``, ``preset``, ``shooter``, ``plan``); each expanded variant is named
``NAME (key=value)`` after the last part of each key.
"""

# No "from __future__ import annotations": msgspec reads the models' annotations at run time, and as
# objects they cost nothing to resolve (as strings, about 10 ms on the first file read).

import copy
import itertools
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, NoReturn

from asi_design.core.defaults import CELL, CELL_RANGE, MAX_RUNS, RUNS, SEED
from asi_design.core.errors import PlanFormatError
from asi_design.io._plan_model import ElementIn, element_parts
from asi_design.io._yaml_safe import describe_kind, load_input_file
from asi_design.io.schema import (
    Id,
    Invalid,
    Model,
    PlainMap,
    Text,
    about,
    finite,
    plain,
    require_version,
    validate,
    within,
)

__all__ = [
    "BATCH_FORMAT",
    "MAX_VARIANTS",
    "BatchFile",
    "BatchFileError",
    "BatchIn",
    "VariantIn",
    "VariantSpec",
    "read_batch_file",
]

BATCH_FORMAT = 1
MAX_VARIANTS = 10_000  # a sweep that expands past this is a typo, not a study

_SWEEPABLE = ("plan", "blocked", "elements", "preset", "sim", "shooter")
_KEY_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_\-]*)((?:\[\d+\])*)")


class BatchFileError(PlanFormatError):
    """A batch file is malformed or refers to something that does not exist (exit code 2)."""


@dataclass(frozen=True, kw_only=True)
class VariantSpec:
    """One expanded variant as data; ``where`` is its key path for error messages.

    ``plan`` is resolved against the batch file's folder. ``sim`` holds the overrides merged
    from the file's top level and the variant (the variant wins).
    """

    name: str
    where: str
    plan: Path
    blocked: tuple[str, ...] = ()
    elements: tuple[Mapping[str, Any], ...] = ()
    preset: str = "default"
    sim: Mapping[str, Any] = field(default_factory=dict)
    shooter: str = "ppo"


@dataclass(frozen=True, kw_only=True)
class BatchFile:
    """A checked batch file: its variants expanded, sweeps included."""

    path: Path
    name: str
    runs: int
    seed: int
    cell: float
    variants: tuple[VariantSpec, ...]


# ---------------------------------------------------------------------- the file's models
class VariantIn(Model, frozen=True, kw_only=True):
    """One variant as written (a sweep expands it into several)."""

    WHAT = "a variant {name: ..., blocked: [...], elements: [...], sim: {...}, sweep: {...}}"
    name: Text | None = None
    plan: Text | None = None
    blocked: Annotated[tuple[Id, ...] | Id | None, about("a list of exit ids")] = None
    elements: Annotated[
        tuple[ElementIn, ...] | None, about("a list of design elements [{kind: ..., <parameters>}, ...]")
    ] = None
    preset: Text | None = None
    sim: PlainMap | None = None
    shooter: Text | None = None
    sweep: Annotated[dict[str, Any] | None, about("a mapping of key paths to lists of values")] = None

    def check(self) -> None:
        for i, e in enumerate(self.elements or ()):
            element_parts(e, f"elements[{i}]")
        plain(self.sim, "sim")
        if self.sweep is None:
            return
        if not self.sweep:
            raise Invalid("sweep", "expected at least one key path with a list of values")
        for key, values in self.sweep.items():
            parts = _parse_key(key)
            if parts is None or parts[0][0] not in _SWEEPABLE:
                raise Invalid(
                    f"sweep.{key}",
                    "expected a key path into the variant such as elements[0].length or "
                    f"sim.occupant_speed (first part one of: {', '.join(_SWEEPABLE)})",
                )
            if not isinstance(values, list) or not values:
                raise Invalid(f"sweep.{key}", f"expected a non-empty list of values, got {describe_kind(values)}")
            plain(values, f"sweep.{key}")


class BatchIn(Model, frozen=True, kw_only=True):
    """A whole batch file; ``asi_batch`` has been checked first."""

    WHAT = "a batch (asi_batch: 1, base: PLAN, variants: [...])"
    asi_batch: int
    variants: Annotated[
        tuple[VariantIn | None, ...],
        about("a non-empty list of variants", hint="a list of variants, e.g. [{name: baseline}]", min_length=1),
    ]
    name: Text | None = None
    base: Text | None = None
    runs: Annotated[int, within(f"a whole number in 1..{MAX_RUNS}", ge=1, le=MAX_RUNS)] | None = None
    seed: Annotated[int, within(f"a whole number in 0..{2**63 - 1}", ge=0, le=2**63 - 1)] | None = None
    preset: Text | None = None
    sim: PlainMap | None = None
    shooter: Text | None = None
    cell: (
        Annotated[
            float,
            finite("a cell size in metres within {:g}..{:g}".format(*CELL_RANGE), ge=CELL_RANGE[0], le=CELL_RANGE[1]),
        ]
        | None
    ) = None

    def check(self) -> None:
        plain(self.sim, "sim")


# ---------------------------------------------------------------------- reading
def read_batch_file(path: str | Path, *, shooter: str = "ppo") -> BatchFile:
    """Read and check a batch file; ``shooter`` is the default when the file names none.

    Raises:
        BatchFileError: unreadable YAML, a wrong type, a missing or unknown key (naming the key path).
    """
    p = Path(path)
    data = load_input_file(p, BatchFileError, "a batch file")
    return _Reader(p).batch(data, default_shooter=shooter)


class _Reader:
    def __init__(self, path: Path):
        self.path = path
        self.folder = path.parent

    def fail(self, where: str, message: str) -> NoReturn:
        raise BatchFileError(message, path=str(self.path), where=where or None)

    def batch(self, data: Any, *, default_shooter: str) -> BatchFile:
        if data is None:
            self.fail("", "empty file; expected a batch (asi_batch: 1, base: PLAN, variants: [...])")
        if not isinstance(data, dict):
            self.fail("", f"expected a mapping, got {describe_kind(data)}")
        require_version(data, "asi_batch", BATCH_FORMAT, path=str(self.path), error=BatchFileError)
        top = validate(data, BatchIn, path=str(self.path), error=BatchFileError)
        self.top, self.default_shooter = top, default_shooter
        variants: list[VariantSpec] = []
        seen: dict[str, str] = {}
        for i, v in enumerate(top.variants):
            raw = data["variants"][i] or {}
            for spec in self.variant(raw, v or VariantIn(), f"variants[{i}]", index=i):
                if spec.name in seen:
                    self.fail(
                        f"{spec.where}.name", f"duplicate variant name {spec.name!r} (first at {seen[spec.name]})"
                    )
                seen[spec.name] = spec.where
                variants.append(spec)
                if len(variants) > MAX_VARIANTS:
                    self.fail(spec.where, f"more than {MAX_VARIANTS} variants after expanding sweeps")
        return BatchFile(
            path=self.path,
            name=top.name or self.path.stem,
            runs=RUNS if top.runs is None else top.runs,
            seed=SEED if top.seed is None else top.seed,
            cell=CELL if top.cell is None else top.cell,
            variants=tuple(variants),
        )

    def variant(self, raw: dict[str, Any], v: VariantIn, where: str, *, index: int) -> list[VariantSpec]:
        name = v.name or f"variant-{index + 1}"
        if v.sweep is None:
            return [self.finish(name, where, v)]
        body = {k: x for k, x in raw.items() if k not in ("name", "sweep")}
        out = []
        for vname, assignments in _sweep_points(name, v.sweep):
            data = copy.deepcopy(body)
            for key, _, value in assignments:
                _assign(data, key, value, lambda msg, k=key: self.fail(f"{where}.sweep.{k}", msg))
            try:
                swept = validate(data, VariantIn, path=str(self.path), where=where, error=BatchFileError)
            except BatchFileError as exc:
                raise _at_sweep(exc, where, assignments) from None
            out.append(self.finish(vname, where, swept))
        return out

    def finish(self, name: str, where: str, v: VariantIn) -> VariantSpec:
        top = self.top
        plan = v.plan if v.plan is not None else top.base
        if plan is None:
            self.fail(f"{where}.plan", "no plan: give the file a base: PLAN or the variant a plan: PLAN")
        plan_path = Path(plan)
        if not plan_path.is_absolute():
            plan_path = self.folder / plan_path
        blocked = v.blocked or ()
        if not isinstance(blocked, tuple):  # one id, or several separated by commas
            blocked = tuple(b.strip() for b in str(blocked).split(",") if b.strip())
        return VariantSpec(
            name=name,
            where=where,
            plan=plan_path,
            blocked=tuple(str(b) for b in blocked),
            elements=tuple(
                {"kind": kind, **params}
                for kind, params in (element_parts(e, f"elements[{i}]") for i, e in enumerate(v.elements or ()))
            ),
            preset=v.preset or top.preset or "default",
            sim={**(top.sim or {}), **(v.sim or {})},
            shooter=v.shooter or top.shooter or self.default_shooter,
        )


def _sweep_points(name: str, sweep: Mapping[str, list]) -> list[tuple[str, list[tuple[str, int, Any]]]]:
    """Every combination of the sweep's values: ``(variant name, [(key, index of value, value), ...])``."""
    keys = list(sweep)
    labels = _labels(keys)
    points = []
    for combo in itertools.product(*(list(enumerate(sweep[k])) for k in keys)):
        tag = ", ".join(f"{lab}={_fmt(v)}" for lab, (_, v) in zip(labels, combo))
        points.append((f"{name} ({tag})", [(k, j, v) for k, (j, v) in zip(keys, combo)]))
    return points


def _at_sweep(exc: BatchFileError, where: str, assignments: list[tuple[str, int, Any]]) -> BatchFileError:
    """An error in a swept value, moved to the value in the sweep (``sweep.preset[1]``) that caused it."""
    rel = (exc.where or "")[len(where) + 1 :] if (exc.where or "").startswith(f"{where}.") else ""
    for key, j, _ in assignments:
        if rel == key or rel.startswith((f"{key}.", f"{key}[")):
            return BatchFileError(exc.message, path=exc.path, where=f"{where}.sweep.{key}[{j}]{rel[len(key) :]}")
    return exc


def _parse_key(key: str) -> list[tuple[str, list[int]]] | None:
    """``elements[0].length`` -> ``[("elements", [0]), ("length", [])]``; None if malformed."""
    out = []
    for part in key.split("."):
        m = _KEY_PART.fullmatch(part)
        if m is None:
            return None
        out.append((m.group(1), [int(x) for x in re.findall(r"\[(\d+)\]", m.group(2))]))
    return out


def _assign(data: dict, key: str, value: Any, fail) -> None:
    parts = _parse_key(key)
    assert parts is not None  # VariantIn.check
    target: Any = data
    steps: list[str | int] = []
    for name, idx in parts:
        steps.append(name)
        steps.extend(idx)
    for j, step in enumerate(steps):
        last = j == len(steps) - 1
        if isinstance(step, str):
            if not isinstance(target, dict):
                fail(f"cannot set {step!r}: the value before it is not a mapping")
            if last:
                target[step] = value
                return
            if step not in target or target[step] is None:
                if isinstance(steps[j + 1], int):
                    fail(f"the variant has no {step!r} list to index")
                target[step] = {}
            target = target[step]
        else:
            if not isinstance(target, list) or step >= len(target):
                n = len(target) if isinstance(target, list) else 0
                fail(f"index [{step}] is out of range (the variant lists {n})")
            if last:
                target[step] = value
                return
            target = target[step]


def _labels(keys: list[str]) -> list[str]:
    """Short labels for sweep keys: the last part, or the whole key where two would collide."""
    short = [k.split(".")[-1] for k in keys]
    return [s if short.count(s) == 1 else k for s, k in zip(short, keys)]


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, list):
        return "+".join(_fmt(x) for x in v) or "none"
    return str(v)
