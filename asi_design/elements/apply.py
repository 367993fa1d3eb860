"""Applying design elements: the pipeline stage ``FloorPlan -> FloorPlan``.

A design element is a change an architect considers (a wing wall beside a door, a room that
locks, a glass partition). In a plan it is data, an :class:`~asi_design.plan.floorplan.ElementSpec`;
:func:`apply_elements` builds each one with its registered
:class:`~asi_design.elements.types.ElementType` and adds the geometry. It is pure and idempotent
(applying twice changes nothing), so any later stage may call it to be sure.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from typing import Any

from shapely.geometry import MultiPolygon, Polygon

from asi_design.core.diagnostics import Issue, issue
from asi_design.core.errors import AsiDesignError, GeometryError, PlanError, PluginError, UnknownNameError, one_line
from asi_design.elements.registry import ELEMENT_TYPES, get_element_type
from asi_design.elements.types import ElementResult, ElementType
from asi_design.plan.floorplan import Door, FloorPlan, HidingPlace, Obstacle, Wall, jsonable

__all__ = ["apply_element", "apply_elements", "element_issues", "elements_applied"]

_APPLIED = "asi_design.elements: applied "
_OUTSIDE_TOLERANCE = 1e-6  # m2 of element geometry allowed outside the outline (float noise)


def apply_elements(plan: FloorPlan) -> FloorPlan:
    """The plan with every ``plan.elements`` entry built and its geometry added.

    Elements are applied in order, each on the plan the previous ones produced; ``elements``
    stays in the result as data. A plan that already went through this stage is returned as is.

    Raises:
        PlanError: an unknown kind (``elements[2].kind``, with "did you mean") or a bad
            parameter (``elements[2].length: must be >= 0 (got -1)``).
        PluginError: an element's code raised or broke the contract.
    """
    if not plan.elements:
        return plan
    mark = _APPLIED + _elements_digest(plan)
    if mark in plan.provenance:
        return plan
    if any(isinstance(p, str) and p.startswith(_APPLIED) for p in plan.provenance):
        raise AsiDesignError("the plan's elements changed after they were applied; apply them to the source plan")
    current = plan
    for i, spec in enumerate(plan.elements):
        try:
            etype = get_element_type(spec.kind)
        except UnknownNameError as exc:
            raise PlanError(str(exc), path=plan.source, where=f"elements[{i}].kind") from None
        current = apply_element(current, etype, spec.params, index=i)
    return current.replace(provenance=current.provenance + (mark,))


def elements_applied(plan: FloorPlan) -> bool:
    """Whether ``plan`` came out of :func:`apply_elements` (its elements are geometry already)."""
    return bool(plan.elements) and (_APPLIED + _elements_digest(plan)) in plan.provenance


def apply_element(plan: FloorPlan, etype: ElementType, params: Mapping[str, Any], *, index: int = 0) -> FloorPlan:
    """``plan`` with one element of type ``etype`` built from ``params`` added.

    Used by :func:`apply_elements` and by :func:`asi_design.testing.check_element`, which must
    work on a type no plugin registered yet.

    Raises:
        PlanError: a bad parameter, located (``elements[2].length``).
        PluginError: the element's code raised (other than a PlanError or another
            AsiDesignError, which pass on) or broke the contract, one line naming it and its
            plugin: ``elements[0]: plugin 'bollards' (asi-design-bollards 0.1.0) design element
            'bollard_row' failed: ZeroDivisionError: division by zero``.
    """
    where = f"elements[{index}]"
    try:
        resolved = etype.resolve(params, plan)
        result = etype.build(plan, resolved)
    except PlanError as exc:
        sub = f"{where}.{exc.where}" if exc.where else where
        try:
            located = type(exc)(exc.message, path=exc.path or plan.source, where=sub)
        except TypeError:  # a plugin's own PlanError subclass with another signature
            located = PlanError(exc.message, path=exc.path or plan.source, where=sub)
        raise located from exc
    except AsiDesignError:
        raise
    except (Exception, SystemExit) as exc:  # a plugin calling sys.exit() must not end the command
        raise PluginError(f"{where}: {_who(etype)} failed: {one_line(exc)}") from exc
    _check_result(plan, etype, result, where)
    return _merge(plan, result)


def element_issues(plan: FloorPlan) -> list[Issue]:
    """Every element problem of ``plan`` as :class:`~asi_design.core.diagnostics.Issue` errors, not just the first.

    Step 2 of the design check (:func:`asi_design.world.check.design_check`, what ``validate``
    and every simulating command run): unknown kinds (``D101``), bad parameters (``D102``),
    geometry outside the building (``D103``) and elements whose code fails or breaks the
    contract (``D104``) are listed with their key paths; all are fatal, since the simulator
    cannot build the plan either. An element that fails is skipped and the rest are still built
    on the plan so far. A plan whose elements were applied already has none to find.
    """
    if elements_applied(plan):
        return []
    issues = []
    current = plan
    for i, spec in enumerate(plan.elements):
        try:
            etype = get_element_type(spec.kind)
        except UnknownNameError as exc:
            issues.append(issue("D101", f"elements[{i}].kind", str(exc)))
            continue
        try:
            current = apply_element(current, etype, spec.params, index=i)
        except GeometryError as exc:
            issues.append(issue("D103", exc.where or f"elements[{i}]", exc.message))
        except PlanError as exc:
            issues.append(issue("D102", exc.where or f"elements[{i}]", exc.message))
        except PluginError as exc:
            issues.append(issue("D104", f"elements[{i}]", str(exc).removeprefix(f"elements[{i}]: ")))
    return issues


def _check_result(plan: FloorPlan, etype: ElementType, result: Any, where: str) -> None:
    """Raise :class:`PluginError` when ``result`` breaks the contract, GeometryError if outside."""

    def broke(msg: str) -> PluginError:
        return PluginError(f"{where}: {_who(etype)} broke the element contract: {msg}")

    if not isinstance(result, ElementResult):
        raise broke(f"build returned {type(result).__name__}, not ElementResult")
    for k, ob in enumerate(result.obstacles):
        if not isinstance(ob, Obstacle):
            raise broke(f"obstacles[{k}] is {type(ob).__name__}, not Obstacle")
        if not isinstance(ob.area, (Polygon, MultiPolygon)) or not ob.area.is_valid:
            raise broke(f"obstacles[{k}] area is not a valid polygon")
        got = (ob.blocks_shooter, ob.blocks_occupants, ob.blocks_sight)
        if got != etype.flags:
            raise broke(f"obstacles[{k}] has flags {got}, the type declares {etype.flags} (shooter, occupants, sight)")
        if not (math.isfinite(ob.active_after) and ob.active_after >= 0):
            raise broke(f"obstacles[{k}] active_after must be a finite number >= 0")
        outside = ob.area.difference(plan.outline).area
        if outside > _OUTSIDE_TOLERANCE:
            raise GeometryError(
                f"{etype.kind} geometry reaches {outside:.3g} m2 outside the building", path=plan.source, where=where
            )
    if (result.walls or result.doors) and etype.flags != (True, True, True):
        raise broke("only element types blocking shooter, occupants and sight may add walls or doors")
    for name, cls in (("walls", Wall), ("doors", Door), ("hiding_places", HidingPlace)):
        for k, item in enumerate(getattr(result, name)):
            if not isinstance(item, cls):
                raise broke(f"{name}[{k}] is {type(item).__name__}, not {cls.__name__}")


def _who(etype: ElementType) -> str:
    """The element type as errors name it: with its plugin when it is the one registered under its kind."""
    try:
        if etype.kind in ELEMENT_TYPES and ELEMENT_TYPES.get(etype.kind) is etype:
            return ELEMENT_TYPES.describe(etype.kind, kind="design element")
    except Exception:  # naming the culprit must not raise an error of its own
        pass
    return f"design element {etype.kind!r}"


def _merge(plan: FloorPlan, result: ElementResult) -> FloorPlan:
    hiding = list(plan.hiding_places)
    for h in result.hiding_places:
        ids = [x.id for x in hiding]
        if h.id in ids:
            hiding[ids.index(h.id)] = h
        else:
            hiding.append(h)
    return plan.replace(
        obstacles=plan.obstacles + result.obstacles,
        walls=plan.walls + result.walls,
        doors=plan.doors + result.doors,
        hiding_places=tuple(hiding),
        provenance=plan.provenance + result.notes,
    )


def _elements_digest(plan: FloorPlan) -> str:
    blob = json.dumps([[e.kind, jsonable(dict(e.params))] for e in plan.elements], sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]
