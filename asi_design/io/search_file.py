"""Search files: a base plan, the changes a design search may make, their costs and a budget.

Read with the same guarded loader as plans and batch files (no tags, no alias bombs, size cap);
every mistake is one line naming the file and the key path (``changes[2].params.length``),
exit code 2. This module checks the file's shape and types; what the values mean on the plan
(whether an element kind is installed, a place lies on the plan, a door id exists, a range fits
the parameter's own) is checked by :mod:`asi_design.search.space`, which knows the plan and the
element registry, with the same :class:`SearchFileError` and key paths.

Format 1 (docs/search.md has the whole reference)::

    asi_search: 1
    name: Office wing walls
    base: ../layouts/office.yaml     # relative to this file
    seed: 0
    shooter: ppo                     # or shooters: [greedy, ppo] with against: worst | mean
    objectives: [harm_rate]          # harm_rate, evacuation_rate, evacuated_90_s, cost
    budget: 6000                     # in the costs' unit
    racing: {start: 20, step: 20, max_runs: 200}
    precision: 3                     # points: the final designs' paired 95 % CI half-width
    top: 3
    constraints: {ibc_occupant_limit: true, min_exit_width: 0.8}
    changes:
      - name: lobby wing wall
        element: wing_wall           # any registered design element kind
        places: {lobby-west: [16, 53], lobby-east: [26, 53]}
        params: {length: [0.5, 2.5], angle: {choices: [90, -90]}}
        cost: 1500
      - name: lock a classroom
        lockable_room: [room-a, room-b]
        cost: 3000
      - name: one more exit
        add_exit: {south: [[15, 0], [45, 0]]}
        width: [0.9, 1.8]
        cost: 20000
      - name: wider door
        door_width: [door-1]
        width: [0.9, 1.6]
        cost: 800
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

from asi_design.core.defaults import CELL, CELL_RANGE, SEED
from asi_design.core.errors import PlanFormatError
from asi_design.core.registry import suggest
from asi_design.io._yaml_safe import describe_kind, load_input_file

__all__ = [
    "CHANGE_KINDS",
    "OBJECTIVES",
    "SEARCH_FORMAT",
    "ChangeSpec",
    "Racing",
    "SearchFile",
    "SearchFileError",
    "is_range",
    "read_search_file",
]

SEARCH_FORMAT = 1
#: What a change does: add a design element, make a hiding place lockable, add an exit on a wall
#: stretch, widen (or narrow) a door.
CHANGE_KINDS = ("element", "lockable_room", "add_exit", "door_width")
#: Objective name -> the direction that is better.
OBJECTIVES = {"harm_rate": "minimize", "evacuation_rate": "maximize", "evacuated_90_s": "minimize", "cost": "minimize"}
MAX_CHANGES = 64

_TOP = {
    "asi_search",
    "name",
    "base",
    "seed",
    "shooter",
    "shooters",
    "against",
    "preset",
    "sim",
    "cell",
    "objectives",
    "budget",
    "racing",
    "precision",
    "top",
    "constraints",
    "changes",
}
_CHANGE = {"name", "element", "lockable_room", "add_exit", "door_width", "places", "within", "params", "width"}
_CHANGE |= {"cost", "excludes", "step"}
_RACING = {"start", "step", "max_runs", "final_max_runs", "alpha", "screen"}
_CONSTRAINTS = {"ibc_occupant_limit", "min_exit_width", "validate"}


def is_range(value: Any) -> bool:
    """Whether a parameter's value is written as a range ``[low, high]`` (two numbers)."""
    return (
        isinstance(value, (list, tuple))
        and len(value) == 2
        and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)
    )


class SearchFileError(PlanFormatError):
    """A search file is malformed or names what the plan or the registries lack (exit code 2)."""


@dataclass(frozen=True, kw_only=True)
class Racing:
    """How many runs a candidate gets: ``start``, then ``step`` more a round up to ``max_runs``
    while it is neither known to within ``screen`` (its paired CI half-width against the baseline,
    default twice the precision) nor shown worse than the best so far; the final designs run on
    in the same steps up to ``final_max_runs`` until their CI is within the precision."""

    start: int = 20
    step: int = 20
    max_runs: int = 200
    final_max_runs: int = 1000
    alpha: float = 0.05
    screen: float | None = None  # the CI half-width that ends a candidate's race (None: twice the precision)


@dataclass(frozen=True, kw_only=True)
class ChangeSpec:
    """One candidate change as written; ``where`` is its key path (``changes[1]``).

    ``choices`` are the named places (element, add-exit stretches) or the ids (lockable rooms,
    doors); ``params`` maps an element parameter to a fixed value, a ``(lo, hi)`` range or a
    ``{"choices": [...]}`` list; ``width`` is a range for exits and doors.
    """

    name: str
    where: str
    kind: str
    element: str | None = None
    choices: Mapping[str, Any] = field(default_factory=dict)
    within: tuple[tuple[float, float], tuple[float, float]] | None = None
    params: Mapping[str, Any] = field(default_factory=dict)
    width: tuple[float, float] | None = None
    cost: float = 0.0
    excludes: tuple[str, ...] = ()
    step: float = 0.05


@dataclass(frozen=True, kw_only=True)
class SearchFile:
    """A checked search file (its shape; :mod:`asi_design.search.space` checks it on the plan)."""

    path: Path
    name: str
    base: Path
    seed: int
    shooter: str
    shooters: tuple[str, ...]
    against: str
    preset: str
    sim: Mapping[str, Any]
    cell: float
    objectives: tuple[str, ...]
    budget: float | None
    racing: Racing
    precision: float
    top: int
    constraints: Mapping[str, Any]
    changes: tuple[ChangeSpec, ...]

    @property
    def directions(self) -> list[str]:
        return [OBJECTIVES[o] for o in self.objectives]


def read_search_file(path: str | Path, *, shooter: str = "ppo") -> SearchFile:
    """Read and check a search file's shape; ``shooter`` is the default when it names none.

    Raises:
        SearchFileError: unreadable YAML, a wrong type, a missing or unknown key (naming the key path).
    """
    p = Path(path)
    data = load_input_file(p, SearchFileError, "a search file")
    return _Reader(p).read(data, default_shooter=shooter)


class _Reader:
    def __init__(self, path: Path):
        self.path = path

    def fail(self, where: str, message: str) -> NoReturn:
        raise SearchFileError(message, path=str(self.path), where=where or None)

    def keys(self, data: Mapping, allowed: set[str], where: str) -> None:
        for k in data:
            if not isinstance(k, str) or k not in allowed:
                self.fail(f"{where}.{k}" if where else str(k), f"unknown key{suggest(str(k), allowed)}")

    def mapping(self, value: Any, where: str, what: str) -> dict:
        if not isinstance(value, dict):
            self.fail(where, f"expected {what}, got {describe_kind(value)}")
        return value

    def whole(self, value: Any, where: str, *, lo: float, hi: float) -> int:
        return int(self.number(value, where, lo=lo, hi=hi, whole=True))

    def number(self, value: Any, where: str, *, lo: float = -math.inf, hi: float = math.inf, whole=False) -> float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        if ok and whole and float(value) != int(value):
            ok = False
        if not ok or not lo <= value <= hi:
            kind = "a whole number" if whole else "a number"
            rng = (
                f" in {lo:g}..{hi:g}"
                if math.isfinite(lo) and math.isfinite(hi)
                else f" >= {lo:g}"
                if math.isfinite(lo)
                else ""
            )
            self.fail(where, f"expected {kind}{rng}, got {value!r}")
        return int(value) if whole else float(value)

    def text(self, value: Any, where: str) -> str:
        if not isinstance(value, str) or not value.strip():
            self.fail(where, f"expected a non-empty string, got {describe_kind(value)}")
        return value.strip()

    def point(self, value: Any, where: str) -> tuple[float, float]:
        if not (isinstance(value, (list, tuple)) and len(value) == 2):
            self.fail(where, f"expected a point [x, y] in metres, got {value!r}")
        return (self.number(value[0], f"{where}[0]"), self.number(value[1], f"{where}[1]"))

    def range(self, value: Any, where: str, *, lo: float = -math.inf) -> tuple[float, float]:
        if not (isinstance(value, (list, tuple)) and len(value) == 2):
            self.fail(where, f"expected a range [low, high], got {value!r}")
        a, b = self.number(value[0], f"{where}[0]", lo=lo), self.number(value[1], f"{where}[1]", lo=lo)
        if a > b:
            self.fail(where, f"the range's low end {a:g} is above its high end {b:g}")
        return (a, b)

    def read(self, data: Any, *, default_shooter: str) -> SearchFile:
        if data is None:
            self.fail("", "empty file; expected a search (asi_search: 1, base: PLAN, changes: [...])")
        data = self.mapping(data, "", "a mapping (asi_search: 1, base: PLAN, changes: [...])")
        if "asi_search" not in data:
            self.fail("asi_search", f"missing: a search file starts with asi_search: {SEARCH_FORMAT}")
        if data["asi_search"] != SEARCH_FORMAT:
            self.fail("asi_search", f"unsupported format {data['asi_search']!r}; this version reads {SEARCH_FORMAT}")
        self.keys(data, _TOP, "")
        if "base" not in data:
            self.fail("base", "missing: the plan the search starts from (a path relative to this file)")
        base = Path(self.text(data["base"], "base"))
        base = base if base.is_absolute() else self.path.parent / base
        shooters = data.get("shooters", [])
        if not isinstance(shooters, list) or not all(isinstance(s, str) and s for s in shooters):
            self.fail("shooters", f"expected a list of shooter names, got {shooters!r}")
        against = data.get("against", "worst")
        if against not in ("worst", "mean"):
            self.fail("against", f"expected worst or mean, got {against!r}")
        objectives = data.get("objectives", ["harm_rate"])
        if isinstance(objectives, str):
            objectives = [objectives]
        if not isinstance(objectives, list) or not objectives:
            self.fail("objectives", f"expected a list of objectives, got {objectives!r}")
        for i, o in enumerate(objectives):
            if o not in OBJECTIVES:
                self.fail(f"objectives[{i}]", f"unknown objective {o!r}{suggest(str(o), OBJECTIVES)}")
        if len(set(objectives)) != len(objectives):
            self.fail("objectives", "an objective is listed twice")
        if objectives == ["cost"]:
            self.fail("objectives", "cost alone is no search: add harm_rate, evacuation_rate or evacuated_90_s")
        racing = self.racing(data.get("racing", {}))
        constraints = self.mapping(data.get("constraints", {}), "constraints", "a mapping of constraints")
        self.keys(constraints, _CONSTRAINTS, "constraints")
        for k in ("ibc_occupant_limit", "validate"):
            if k in constraints and not isinstance(constraints[k], bool):
                self.fail(f"constraints.{k}", f"expected true or false, got {constraints[k]!r}")
        if "min_exit_width" in constraints:
            self.number(constraints["min_exit_width"], "constraints.min_exit_width", lo=0.0, hi=20.0)
        sim = self.mapping(data.get("sim", {}), "sim", "a mapping of simulator fields")
        raw = data.get("changes")
        if not isinstance(raw, list) or not raw:
            self.fail("changes", "expected a non-empty list of candidate changes")
        if len(raw) > MAX_CHANGES:
            self.fail("changes", f"{len(raw)} changes; at most {MAX_CHANGES}")
        changes = [self.change(c, f"changes[{i}]", i) for i, c in enumerate(raw)]
        names = [c.name for c in changes]
        for c in changes:
            if names.count(c.name) > 1:
                self.fail(f"{c.where}.name", f"duplicate change name {c.name!r}")
            for j, x in enumerate(c.excludes):
                if x not in names or x == c.name:
                    self.fail(f"{c.where}.excludes[{j}]", f"no other change is named {x!r}{suggest(x, names)}")
        budget = data.get("budget")
        if budget is not None:
            budget = self.number(budget, "budget", lo=0.0)
            cheapest = min(c.cost for c in changes)
            if budget < cheapest:
                self.fail("budget", f"{budget:g} is below every change's cost (the cheapest is {cheapest:g})")
        cell = self.number(data.get("cell", CELL), "cell", lo=CELL_RANGE[0], hi=CELL_RANGE[1])
        return SearchFile(
            path=self.path,
            name=self.text(data.get("name", self.path.stem), "name"),
            base=base,
            seed=self.whole(data.get("seed", SEED), "seed", lo=0, hi=2**63 - 1),
            shooter=self.text(data.get("shooter", default_shooter), "shooter"),
            shooters=tuple(shooters),
            against=against,
            preset=self.text(data.get("preset", "default"), "preset"),
            sim=dict(sim),
            cell=cell,
            objectives=tuple(objectives),
            budget=budget,
            racing=racing,
            precision=self.number(data.get("precision", 3.0), "precision", lo=0.1, hi=50.0),
            top=self.whole(data.get("top", 3), "top", lo=1, hi=20),
            constraints=dict(constraints),
            changes=tuple(changes),
        )

    def racing(self, value: Any) -> Racing:
        r = self.mapping(value, "racing", "a mapping {start, step, max_runs, final_max_runs, alpha}")
        self.keys(r, _RACING, "racing")
        d = Racing()
        start = self.whole(r.get("start", d.start), "racing.start", lo=2, hi=10_000)
        step = self.whole(r.get("step", d.step), "racing.step", lo=1, hi=10_000)
        most = self.whole(r.get("max_runs", d.max_runs), "racing.max_runs", lo=start, hi=100_000)
        final = self.whole(
            r.get("final_max_runs", max(d.final_max_runs, most)), "racing.final_max_runs", lo=most, hi=100_000
        )
        alpha = self.number(r.get("alpha", d.alpha), "racing.alpha", lo=0.001, hi=0.5)
        screen = self.number(r["screen"], "racing.screen", lo=0.1, hi=100.0) if "screen" in r else None
        return Racing(start=start, step=step, max_runs=most, final_max_runs=final, alpha=alpha, screen=screen)

    def change(self, raw: Any, where: str, index: int) -> ChangeSpec:
        c = self.mapping(raw, where, "a change {name, element | lockable_room | add_exit | door_width, cost}")
        self.keys(c, _CHANGE, where)
        kinds = [k for k in CHANGE_KINDS if k in c]
        if len(kinds) != 1:
            self.fail(where, f"expected exactly one of {', '.join(CHANGE_KINDS)}, got {', '.join(kinds) or 'none'}")
        kind = kinds[0]
        name = self.text(c.get("name", f"change-{index + 1}"), f"{where}.name")
        if "cost" not in c:
            self.fail(f"{where}.cost", "missing: what the change costs (a number in your unit)")
        cost = self.number(c["cost"], f"{where}.cost", lo=0.0)
        excludes = c.get("excludes", [])
        if isinstance(excludes, str):
            excludes = [excludes]
        if not isinstance(excludes, list) or not all(isinstance(x, str) for x in excludes):
            self.fail(f"{where}.excludes", f"expected a list of change names, got {excludes!r}")
        step = self.number(c.get("step", 0.05), f"{where}.step", lo=0.0, hi=10.0)
        out: dict[str, Any] = {
            "name": name,
            "where": where,
            "kind": kind,
            "cost": cost,
            "excludes": tuple(excludes),
            "step": step,
        }
        allowed_extra = {"element": {"places", "within", "params"}, "add_exit": {"width"}, "door_width": {"width"}}
        for k in ("places", "within", "params", "width"):
            if k in c and k not in allowed_extra.get(kind, set()):
                self.fail(f"{where}.{k}", f"a {kind} change takes no {k}")
        if kind == "element":
            out["element"] = self.text(c["element"], f"{where}.element")
            places = c.get("places")
            if places is not None:
                places = self.mapping(places, f"{where}.places", "a mapping of place names to points or paths")
                if not places:
                    self.fail(f"{where}.places", "expected at least one named place")
                out["choices"] = {str(k): v for k, v in places.items()}
            if "within" in c:
                w = c["within"]
                if not (isinstance(w, list) and len(w) == 2):
                    self.fail(f"{where}.within", f"expected a box [[x0, y0], [x1, y1]], got {w!r}")
                a, b = self.point(w[0], f"{where}.within[0]"), self.point(w[1], f"{where}.within[1]")
                if not (a[0] < b[0] and a[1] < b[1]):
                    self.fail(
                        f"{where}.within",
                        "expected the box's low corner first: [[x0, y0], [x1, y1]] with x0 < x1, y0 < y1",
                    )
                out["within"] = (a, b)
            if "places" in c and "within" in c:
                self.fail(f"{where}.within", "give places or within, not both")
            params = self.mapping(
                c.get("params", {}), f"{where}.params", "a mapping of parameter values, ranges or choices"
            )
            for k, v in params.items():
                at = f"{where}.params.{k}"
                if isinstance(v, dict):
                    self.keys(v, {"choices"}, at)
                    if not isinstance(v.get("choices"), list) or not v["choices"]:
                        self.fail(f"{at}.choices", "expected a non-empty list of values")
                elif is_range(v):
                    self.range(v, at)
            out["params"] = dict(params)
        elif kind in ("lockable_room", "door_width"):
            ids = c[kind]
            ids = [ids] if isinstance(ids, str) else ids
            if (
                not isinstance(ids, list)
                or not ids
                or not all(isinstance(x, (str, int)) and not isinstance(x, bool) for x in ids)
            ):
                what = "hiding-place ids" if kind == "lockable_room" else "door ids"
                self.fail(f"{where}.{kind}", f"expected a non-empty list of {what}, got {ids!r}")
            out["choices"] = {str(x): str(x) for x in ids}
        else:
            stretches = self.mapping(
                c["add_exit"], f"{where}.add_exit", "a mapping of stretch names to [[x0, y0], [x1, y1]]"
            )
            if not stretches:
                self.fail(f"{where}.add_exit", "expected at least one named wall stretch")
            for k, v in stretches.items():
                if not (isinstance(v, list) and len(v) == 2):
                    self.fail(f"{where}.add_exit.{k}", f"expected a stretch [[x0, y0], [x1, y1]], got {v!r}")
                self.point(v[0], f"{where}.add_exit.{k}[0]")
                self.point(v[1], f"{where}.add_exit.{k}[1]")
            out["choices"] = {str(k): (tuple(v[0]), tuple(v[1])) for k, v in stretches.items()}
        if kind in ("add_exit", "door_width"):
            if "width" not in c:
                self.fail(f"{where}.width", "missing: the width range [low, high] in metres")
            out["width"] = self.range(c["width"], f"{where}.width", lo=0.0)
        return ChangeSpec(**out)
