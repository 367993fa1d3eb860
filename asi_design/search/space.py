"""The design space of a search: which changes a candidate makes, what they cost, and the plan they give.

A search file's changes (:mod:`asi_design.io.search_file`) are checked here against the base
plan and the registries: an element kind that is not installed, a parameter it does not have or
a range outside the parameter's own, a place off the plan, an unknown door or hiding place, a
wall stretch not on the outline, each one line naming the file and the key path.

The optimiser sees each change as a switch (``<change>.use``) and, when it is on, the change's
choices: a named place (or ``x``/``y`` within a box), parameter values, a width and a position
along a wall stretch. :meth:`DesignSpace.suggest` asks an Optuna trial for them; the result is a
:class:`Design`, plain data with a stable key, so the same design met twice is the same variant
with the same runs.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import shapely
from shapely.geometry import LineString, Point

from asi_design.core.errors import PlanError, UnknownNameError
from asi_design.core.registry import suggest
from asi_design.elements.registry import get_element_type
from asi_design.elements.types import ElementType
from asi_design.io.search_file import ChangeSpec, SearchFile, SearchFileError, is_range
from asi_design.plan.floorplan import ElementSpec, Exit, FloorPlan

__all__ = ["Chosen", "Design", "DesignSpace", "Invalid"]

_PLACE_TYPES = ("point", "polyline", "hiding_place")
_ON_WALL_M = 0.35  # how far a stretch's ends may lie from the outline


class Invalid(Exception):
    """A candidate the search must not simulate (over budget, excluded pair, failing check): a failed trial."""


@dataclass(frozen=True, kw_only=True)
class Chosen:
    """One change as a candidate makes it: its name, kind and the values chosen."""

    change: str
    kind: str
    values: Mapping[str, Any]

    def label(self) -> str:
        """``lobby wing wall (place=lobby-west, length=1.5)``."""
        inner = ", ".join(f"{k}={_fmt(v)}" for k, v in self.values.items())
        return f"{self.change} ({inner})" if inner else self.change


@dataclass(frozen=True, kw_only=True)
class Design:
    """A candidate: the changes it makes (in the search file's order) and their cost."""

    changes: tuple[Chosen, ...]
    cost: float

    @property
    def key(self) -> str:
        """Twelve hex digits naming the design (its changes' canonical JSON): the variant's name."""
        text = json.dumps([[c.change, dict(c.values)] for c in self.changes], sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:12]

    @property
    def name(self) -> str:
        return "baseline" if not self.changes else f"design-{self.key}"

    def label(self) -> str:
        return "; ".join(c.label() for c in self.changes) or "no change (the baseline)"

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "cost": self.cost,
            "changes": [{"change": c.change, "kind": c.kind, **dict(c.values)} for c in self.changes],
        }


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


@dataclass(frozen=True)
class _Change:
    spec: ChangeSpec
    etype: ElementType | None
    place_param: str | None


class DesignSpace:
    """The checked changes of a search file on its base plan.

    Raises (from the constructor):
        SearchFileError: what the file names that the plan or the registries lack.
    """

    def __init__(self, sf: SearchFile, plan: FloorPlan):
        self.file, self.plan = sf, plan
        self._changes = [self._check(c) for c in sf.changes]
        self.by_name = {c.spec.name: c.spec for c in self._changes}

    # ------------------------------------------------------------------ checks
    def _fail(self, where: str, message: str):
        raise SearchFileError(message, path=str(self.file.path), where=where)

    def _check(self, c: ChangeSpec) -> _Change:
        if c.kind == "element":
            return self._check_element(c)
        if c.kind == "lockable_room":
            ids = [h.id for h in self.plan.hiding_places]
            for k in c.choices:
                if k not in ids:
                    self._fail(f"{c.where}.lockable_room", f"no hiding place {k!r} in the plan{suggest(k, ids)}")
            get_element_type("lockable_room")
        elif c.kind == "door_width":
            ids = _door_ids(self.plan)
            for k in c.choices:
                if k not in ids:
                    self._fail(f"{c.where}.door_width", f"no door {k!r} in the plan{suggest(k, ids)}")
        else:
            ring = self.plan.outline.exterior
            for k, (a, b) in c.choices.items():
                for end, p in (("start", a), ("end", b)):
                    if ring.distance(Point(p)) > _ON_WALL_M:
                        self._fail(
                            f"{c.where}.add_exit.{k}",
                            f"the stretch's {end} {list(p)} is not on the plan's outline "
                            f"({ring.distance(Point(p)):.2f} m from it; within {_ON_WALL_M} m)",
                        )
        return _Change(c, None, None)

    def _check_element(self, c: ChangeSpec) -> _Change:
        try:
            etype = get_element_type(str(c.element))
        except UnknownNameError as exc:
            self._fail(f"{c.where}.element", str(exc))
        names = etype.param_names
        place = next((p.name for p in etype.params if p.type in _PLACE_TYPES), None)
        for k, v in c.params.items():
            at = f"{c.where}.params.{k}"
            if k not in names:
                self._fail(at, f"{etype.kind} has no parameter {k!r}{suggest(k, names)}")
            if k == place:
                self._fail(at, f"{k} is where the {etype.kind} goes: give it as places or within")
            p = etype.param(k)
            values = v["choices"] if isinstance(v, dict) else list(v) if is_range(v) else [v]
            for j, x in enumerate(values):
                try:
                    p.coerce(x, self.plan)
                except PlanError as exc:
                    where = f"{at}.choices[{j}]" if isinstance(v, dict) else f"{at}[{j}]" if is_range(v) else at
                    self._fail(where, f"outside its range: {exc.message}")
            if is_range(v) and p.type not in ("float", "int"):
                self._fail(at, f"a range needs a number parameter; {k} is a {p.type}")
        if place is not None and place not in c.params:
            if not c.choices and c.within is None:
                self._fail(
                    f"{c.where}.places", f"missing: where the {etype.kind} may go ({place}: named places or within)"
                )
            ptype = etype.param(place).type
            if c.within is not None and ptype != "point":
                self._fail(f"{c.where}.within", f"within needs a point parameter; {place} is a {ptype}")
            box = shapely.box(*c.within[0], *c.within[1]) if c.within else None
            if box is not None and not box.intersects(self.plan.outline):
                self._fail(f"{c.where}.within", "the box does not overlap the plan")
            for k, v in c.choices.items():
                at = f"{c.where}.places.{k}"
                try:
                    value = etype.param(place).coerce(v, self.plan)
                except PlanError as exc:
                    self._fail(at, exc.message)
                pts = [value] if ptype == "point" else list(value) if ptype == "polyline" else []
                for pt in pts:
                    if not self.plan.outline.buffer(0.05).contains(Point(pt)):
                        self._fail(at, f"{list(pt)} is not on the plan (outside its outline)")
        for k in etype.param_names:
            if etype.param(k).required and k != place and k not in c.params:
                self._fail(f"{c.where}.params.{k}", f"missing: {etype.kind} needs {k}")
        return _Change(c, etype, place)

    # ------------------------------------------------------------------ the optimiser's view
    def suggest(self, trial) -> Design:
        """The design an Optuna ``trial`` asks for (every change's switch, then its values).

        Raises:
            Invalid: the design breaks an exclusion or the budget (only a trial enqueued by hand
                can: the space offers no such design).
        """
        chosen: list[Chosen] = []
        cost, budget = 0.0, self.file.budget
        for i, ch in enumerate(self._changes):
            c = ch.spec
            # Exclusions and the budget shape the space: a change that an earlier one excludes, or
            # that the budget left cannot pay for, is not offered (its switch is not asked), so the
            # optimiser spends no trial on a design that may not be built.
            used = {x.change for x in chosen}
            if any(x in used for x in c.excludes) or any(c.name in self.by_name[u].excludes for u in used):
                continue
            if budget is not None and cost + c.cost > budget + 1e-9:
                continue
            # one candidate change is always made (else half the trials would be the baseline)
            if len(self._changes) > 1 and not trial.suggest_categorical(f"c{i}.use", [False, True]):
                continue
            cost += c.cost
            values: dict[str, Any] = {}
            if c.kind == "element":
                if ch.place_param is not None and ch.place_param not in c.params:
                    if c.within is not None:
                        (x0, y0), (x1, y1) = c.within
                        values["x"] = _float(trial, f"c{i}.x", x0, x1, c.step)
                        values["y"] = _float(trial, f"c{i}.y", y0, y1, c.step)
                    else:
                        values["place"] = trial.suggest_categorical(f"c{i}.place", list(c.choices))
                for k, v in c.params.items():
                    if isinstance(v, dict):
                        values[k] = trial.suggest_categorical(f"c{i}.{k}", list(v["choices"]))
                    elif is_range(v):
                        if ch.etype.param(k).type == "int":
                            values[k] = trial.suggest_int(f"c{i}.{k}", int(v[0]), int(v[1]))
                        else:
                            values[k] = _float(trial, f"c{i}.{k}", v[0], v[1], c.step)
            elif c.kind in ("lockable_room", "door_width"):
                values["id"] = trial.suggest_categorical(f"c{i}.id", list(c.choices))
                if c.kind == "door_width":
                    values["width"] = _float(trial, f"c{i}.width", *c.width, c.step)
            else:
                values["stretch"] = trial.suggest_categorical(f"c{i}.stretch", list(c.choices))
                values["along"] = _float(trial, f"c{i}.along", 0.1, 0.9, 0.05)
                values["width"] = _float(trial, f"c{i}.width", *c.width, c.step)
            chosen.append(Chosen(change=c.name, kind=c.kind, values=values))
        design = Design(changes=tuple(chosen), cost=sum(self.by_name[c.change].cost for c in chosen))
        self.check(design)
        return design

    def check(self, design: Design) -> None:
        """Raises :class:`Invalid` where ``design`` breaks an exclusion or the budget."""
        used = {c.change for c in design.changes}
        for c in design.changes:
            for x in self.by_name[c.change].excludes:
                if x in used:
                    raise Invalid(f"{c.change!r} excludes {x!r}")
        budget = self.file.budget
        if budget is not None and design.cost > budget + 1e-9:
            raise Invalid(f"costs {design.cost:g}, over the budget of {budget:g}")

    # ------------------------------------------------------------------ plans
    def plan_of(self, design: Design) -> FloorPlan:
        """The base plan with ``design``'s changes made (elements as specs; the variant applies them)."""
        plan = self.plan
        by = {ch.spec.name: ch for ch in self._changes}
        for c in design.changes:
            ch = by[c.change]
            v = dict(c.values)
            if c.kind == "element":
                params = {k: x for k, x in ch.spec.params.items() if not isinstance(x, dict) and not is_range(x)}
                params.update({k: x for k, x in v.items() if k not in ("place", "x", "y")})
                if "place" in v:
                    params[ch.place_param] = ch.spec.choices[v["place"]]
                elif "x" in v:
                    params[ch.place_param] = [v["x"], v["y"]]
                plan = plan.replace(elements=plan.elements + (ElementSpec(kind=ch.etype.kind, params=params),))
            elif c.kind == "lockable_room":
                spec = ElementSpec(kind="lockable_room", params={"hiding_place": v["id"]})
                plan = plan.replace(elements=plan.elements + (spec,))
            elif c.kind == "door_width":
                ids = _door_ids(plan)
                doors = tuple(
                    dataclasses.replace(d, width=float(v["width"])) if k == v["id"] else d
                    for k, d in zip(ids, plan.doors)
                )
                plan = plan.replace(doors=doors)
            else:
                a, b = ch.spec.choices[v["stretch"]]
                line = LineString([a, b])
                at = line.interpolate(float(v["along"]), normalized=True)
                ring = plan.outline.exterior
                on = ring.interpolate(ring.project(at))
                ident = f"new-exit-{len([e for e in plan.exits if e.id.startswith('new-exit')]) + 1}"
                plan = plan.replace(
                    exits=plan.exits + (Exit(id=ident, at=(round(on.x, 3), round(on.y, 3)), width=float(v["width"])),)
                )
        return plan

    def geometry_of(self, design: Design):
        """Where ``design``'s changes are on the plan, as shapely geometry per change (for the figures)."""
        from asi_design.elements.apply import apply_elements

        base = apply_elements(self.plan)
        out = []
        for c in design.changes:
            one = self.plan_of(Design(changes=(c,), cost=0.0))
            if c.kind in ("element", "lockable_room"):
                new = apply_elements(one).obstacles[len(base.obstacles) :]
                geom = shapely.union_all([o.area for o in new]) if new else None
            elif c.kind == "door_width":
                door = next(d for k, d in zip(_door_ids(one), one.doors) if k == c.values["id"])
                geom = Point(door.at).buffer(float(c.values["width"]) / 2)
            else:
                e = one.exits[-1]
                geom = Point(e.at).buffer(e.width / 2)
            out.append((c, geom))
        return out


def _door_ids(plan: FloorPlan) -> list[str]:
    """Each door's id, or ``door-K`` (K from 1, in the plan's order) for a door without one, as the world names it."""
    return [d.id or f"door-{k + 1}" for k, d in enumerate(plan.doors)]


def _float(trial, name: str, lo: float, hi: float, step: float) -> float:
    if hi <= lo:
        return float(lo)
    if step and step > 0 and (hi - lo) / step >= 1:
        n = math.floor((hi - lo) / step + 1e-9)
        return round(trial.suggest_float(name, lo, lo + n * step, step=step), 6)
    return trial.suggest_float(name, lo, hi)
