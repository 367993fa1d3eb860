"""Helpers for plugin authors: check a design element against the contract in one call.

::

    from asi_design.testing import check_element
    from asi_design_bollards import BOLLARD_ROW

    def test_bollard_row_keeps_the_contract():
        check_element(BOLLARD_ROW)

:func:`check_element` builds the element on a small reference plan (:func:`reference_plan`)
with its defaults and with random valid parameters, and fails with a
:class:`ElementCheckError` (an ``AssertionError``, so pytest shows it as a failed test) when
the element breaks a promise: flags that the rasterised grid does not show, out-of-range values
that are accepted, results that change between two identical builds, geometry outside the
building.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Point

from asi_design.core.defaults import CELL
from asi_design.core.errors import PlanError, PluginError
from asi_design.elements.apply import apply_element
from asi_design.elements.types import ElementType, Param
from asi_design.plan.floorplan import MAIN_ENTRANCE, Door, Exit, FloorPlan, HidingPlace, Spawn, Wall
from asi_design.world.raster import GridFrame, cells_touched, rasterize

__all__ = ["ElementCheckError", "check_element", "invalid_values", "reference_plan", "sample_params"]

_LAYERS = ("blocks_shooter", "blocks_occupants", "blocks_sight")


class ElementCheckError(AssertionError):
    """An element breaks the element contract; the message says which promise and with what."""


def reference_plan() -> FloorPlan:
    """A 24 x 14 m office: a 2 m corridor along y = 6 between two rows of rooms, three exits.

    Rooms south (y < 5) and north (y > 7) of the corridor, split at x = 12, each with a door on
    the corridor. ``hide-1`` is the walled north-east room; ``hide-2`` an unwalled area in the
    south-west room. Entrance at the west end of the corridor, exits at the east end and south.
    """
    box = shapely.box
    return FloorPlan(
        name="element check reference",
        outline=box(0, 0, 24, 14),
        walls=(
            Wall(path=((0, 5), (24, 5))),
            Wall(path=((0, 7), (24, 7))),
            Wall(path=((12, 0), (12, 5))),
            Wall(path=((12, 7), (12, 14))),
        ),
        doors=tuple(Door(at=xy, width=1.0) for xy in ((6, 5), (18, 5), (6, 7), (18, 7))),
        exits=(
            Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 6), width=1.8),
            Exit(id="exit-1", at=(24, 6), width=1.8),
            Exit(id="exit-2", at=(6, 0), width=1.0),
        ),
        hiding_places=(
            HidingPlace(id="hide-1", area=box(12.075, 7.075, 23.7, 13.7), capacity=20),
            HidingPlace(id="hide-2", area=box(2, 1, 5, 3), capacity=6),
        ),
        shooter_spawn=Spawn(center=(2.0, 6.0), size=(3.0, 1.6)),
        occupant_count=30,
    )


# ---------------------------------------------------------------------- parameter values
def sample_params(
    etype: ElementType,
    plan: FloorPlan,
    rng: np.random.Generator,
    *,
    randomise: bool = True,
    given: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Valid parameters for ``etype`` on ``plan``: defaults (``randomise=False``) or random values.

    Required parameters always get a value drawn to fit the plan (a point on free floor, an
    existing hiding place id); numbers are drawn within their declared range. Free-form strings
    cannot be invented: they come from ``given`` (or their default).
    """
    out: dict[str, Any] = {}
    for p in etype.params:
        if given and p.name in given and p.type == "str" and p.choices is None:
            out[p.name] = given[p.name]
        elif not randomise and not p.required:
            out[p.name] = p.default
        else:
            out[p.name] = _random_value(p, plan, rng)
    return out


def _random_value(p: Param, plan: FloorPlan, rng: np.random.Generator) -> Any:
    if p.choices is not None:
        return p.choices[int(rng.integers(len(p.choices)))]
    if p.type in ("float", "int"):
        d = 1.0 if p.required else float(p.default)
        lo = p.min if p.min is not None else min(d - abs(d), d - 1.0)
        hi = p.max if p.max is not None else max(d + abs(d), d + 1.0)
        if p.type == "int":
            return int(rng.integers(math.ceil(lo), math.floor(hi) + 1))
        return float(rng.uniform(lo, hi))
    if p.type == "bool":
        return bool(rng.integers(2))
    if p.type == "hiding_place":
        if not plan.hiding_places:
            raise ElementCheckError(f"parameter {p.name!r} needs a plan with hiding places")
        return plan.hiding_places[int(rng.integers(len(plan.hiding_places)))].id
    if p.type == "point":
        return list(_free_point(plan, rng))
    if p.type == "polyline":
        pts = [_free_point(plan, rng)]
        floor = plan.walkable.buffer(-0.3)
        while len(pts) < int(rng.integers(2, 4)):
            for _ in range(200):
                a, r = rng.uniform(0, 2 * math.pi), rng.uniform(1.0, 4.0)
                q = (pts[-1][0] + r * math.cos(a), pts[-1][1] + r * math.sin(a))
                if floor.covers(Point(q)):
                    pts.append(q)
                    break
            else:
                break
        if len(pts) < 2:
            pts.append((pts[0][0] + 0.5, pts[0][1]))
        return [list(q) for q in pts]
    if p.required:
        raise ElementCheckError(f"cannot invent a value for required {p.type} parameter {p.name!r}; pass examples=")
    return p.default


def _free_point(plan: FloorPlan, rng: np.random.Generator) -> tuple[float, float]:
    """A random point on walkable floor at least 0.5 m from anything blocking."""
    floor = plan.walkable.buffer(-0.5)
    if floor.is_empty:
        floor = plan.walkable
    minx, miny, maxx, maxy = floor.bounds
    for _ in range(10_000):
        q = (float(rng.uniform(minx, maxx)), float(rng.uniform(miny, maxy)))
        if floor.covers(Point(q)):
            return (round(q[0], 3), round(q[1], 3))
    raise ElementCheckError("the plan has no free floor to place an element on")


def invalid_values(p: Param) -> list[Any]:
    """Values ``p`` must reject: outside its range, not a choice, or of the wrong type."""
    bad: list[Any] = []
    if p.min is not None:
        bad.append(p.min - max(1.0, abs(p.min)))
    if p.max is not None:
        bad.append(p.max + max(1.0, abs(p.max)))
    if p.choices is not None:
        bad.append("__not_a_choice__")
    bad += {
        "float": ["abc", float("nan")],
        "int": ["abc", 1.5],
        "bool": ["yes"],
        "str": [42, ""],
        "point": [[1.0], "here", [1.0, "x"]],
        "polyline": [[[0.0, 0.0]], "line"],
        "hiding_place": ["__no_such_hiding_place__", 7],
    }[p.type]
    return bad


# ---------------------------------------------------------------------- the check
def check_element(
    element_type: ElementType,
    plan: FloorPlan | None = None,
    *,
    examples: Sequence[Mapping[str, Any]] = (),
    samples: int = 8,
    seed: int = 0,
    cell: float = CELL,
) -> None:
    """Check that ``element_type`` keeps the element contract; raise :class:`ElementCheckError` if not.

    Args:
        element_type: the type under test (it need not be registered by any plugin).
        plan: where to build it; :func:`reference_plan` by default.
        examples: extra parameter sets that must build (say, one exercising each ``style``).
        samples: how many random valid parameter sets to try.
        seed: seed of the random parameters (same seed, same parameters).
        cell: grid cell size for the raster check.
    """
    if not isinstance(element_type, ElementType):
        raise ElementCheckError(f"{element_type!r} is not an asi_design.elements.ElementType")
    et = element_type
    base = plan if plan is not None else reference_plan()
    base = base.replace(elements=())
    _check_declaration(et)
    rng = np.random.default_rng(seed)
    given = dict(examples[0]) if examples else None
    _check_rejections(et, base, sample_params(et, base, rng, randomise=False, given=given))

    sets = [("defaults", sample_params(et, base, rng, randomise=False, given=given))]
    sets += [(f"example {k}", dict(e)) for k, e in enumerate(examples)]
    must_build = len(sets)
    sets += [(f"random set {k} (seed {seed})", sample_params(et, base, rng, given=given)) for k in range(samples)]
    built = 0
    for k, (label, params) in enumerate(sets):
        try:
            out = apply_element(base, et, params)
        except PluginError as exc:
            raise ElementCheckError(f"{et.kind}: {label} {params}: {exc}") from exc
        except PlanError as exc:
            if k < must_build:
                raise ElementCheckError(f"{et.kind}: {label} {params} do not build: {exc}") from exc
            continue  # a random combination the element rightly refuses (depth > width, ...)
        built += 1
        _check_built(et, base, out, params, label, cell)
    if samples and built == must_build:
        raise ElementCheckError(f"{et.kind}: none of {samples} random valid parameter sets built")


def _check_declaration(et: ElementType) -> None:
    if not et.description.strip():
        raise ElementCheckError(f"{et.kind}: the element has no description")
    undocumented = [p.name for p in et.params if not p.doc.strip()]
    if undocumented:  # optional, but 'asi-design plugins show' is all a plan author sees of a parameter
        warnings.warn(
            f"{et.kind}: parameter{'s' if len(undocumented) > 1 else ''} "
            f"{', '.join(map(repr, undocumented))} {'have' if len(undocumented) > 1 else 'has'} no doc",
            UserWarning,
            stacklevel=3,
        )
    if not any(et.flags):
        raise ElementCheckError(f"{et.kind}: blocks nothing (all three flags false); the rasteriser would ignore it")


def _check_rejections(et: ElementType, base: FloorPlan, good: dict[str, Any]) -> None:
    def must_fail(params: dict[str, Any], name: str, what: str) -> None:
        try:
            apply_element(base, et, params, index=0)
        except PlanError as exc:
            if not (exc.where or "").startswith(f"elements[0].{name}"):
                raise ElementCheckError(
                    f"{et.kind}: {what} is rejected, but the error names {exc.where!r}, not elements[0].{name}: {exc}"
                ) from exc
            return
        raise ElementCheckError(f"{et.kind}: {what} is accepted")

    for p in et.params:
        for bad in invalid_values(p):
            must_fail({**good, p.name: bad}, p.name, f"{p.name} = {bad!r}")
        if p.required:
            must_fail({k: v for k, v in good.items() if k != p.name}, p.name, f"leaving out required {p.name!r}")
    must_fail({**good, "no_such_parameter": 1}, "no_such_parameter", "an unknown parameter")


def _check_built(
    et: ElementType, base: FloorPlan, out: FloorPlan, params: dict[str, Any], label: str, cell: float
) -> None:
    where = f"{et.kind} with {label} {params}"
    added = out.obstacles[len(base.obstacles) :]
    changed_hiding = [h for h in out.hiding_places if h not in base.hiding_places]
    if label == "defaults" and not (added or out.walls != base.walls or changed_hiding):
        raise ElementCheckError(f"{where}: adds nothing with its defaults")
    again = apply_element(base, et, params)
    if _signature(again) != _signature(out):
        raise ElementCheckError(f"{where}: two builds with the same parameters differ")
    for k, ob in enumerate(added):
        outside = ob.area.difference(base.outline).area
        if outside > 1e-6:
            raise ElementCheckError(f"{where}: obstacle {k} has {outside:.3g} m2 outside the building")
    _check_raster(et, base, out, added, where, cell)


def _signature(plan: FloorPlan) -> tuple:
    return (
        tuple(
            (
                shapely.normalize(o.area).wkb,
                o.blocks_shooter,
                o.blocks_occupants,
                o.blocks_sight,
                o.kind,
                o.active_after,
            )
            for o in plan.obstacles
        ),
        plan.walls,
        plan.doors,
        tuple((h.id, shapely.normalize(h.area).wkb, h.capacity, h.protected) for h in plan.hiding_places),
    )


def _check_raster(
    et: ElementType, base: FloorPlan, out: FloorPlan, added: Sequence[Any], where: str, cell: float
) -> None:
    """Cells the element covers show its flags; cells well away from it do not change."""
    g0, g1 = rasterize(base, cell=cell), rasterize(out, cell=cell)
    if g0.shape != g1.shape:
        raise ElementCheckError(f"{where}: the element changed the grid's extent")
    frame = GridFrame(g1.origin, g1.cell, g1.shape)
    ext = g0.wall_kind == 2
    touched = np.zeros(g1.shape, bool)
    for ob in added:
        cells = cells_touched(ob.area, frame) & ~ext
        touched |= cells
        for layer, flag in zip(_LAYERS, et.flags):
            new, old = getattr(g1, layer)[cells], getattr(g0, layer)[cells]
            if ob.active_after > 0 and layer in ("blocks_shooter", "blocks_sight") and flag and ob.blocks_shooter:
                lock = g1.lock_time[cells] if g1.lock_time is not None else np.full(cells.sum(), np.inf)
                ok = (lock <= ob.active_after) | old
                bad = (~ok).sum()
                what = f"lock at {ob.active_after:g} s"
            elif flag:
                bad = (~new).sum()
                what = f"{layer} set"
            else:
                bad = (new != old).sum()
                what = f"{layer} unchanged"
            if bad:
                raise ElementCheckError(f"{where}: {bad} of {cells.sum()} cells under the geometry are not {what}")
    if not touched.any() and added:
        raise ElementCheckError(f"{where}: its geometry covers no grid cell at {cell:g} m")
    _check_far_cells_unchanged(g0, g1, added, where)
    for h in out.hiding_places:
        if h.protected and h.id in g1.hiding_names and not g1.hiding_protected[g1.hiding_names.index(h.id)]:
            raise ElementCheckError(f"{where}: hiding place {h.id!r} is protected but the grid does not say so")


def _check_far_cells_unchanged(g0: Any, g1: Any, added: Sequence[Any], where: str) -> None:
    if not added:
        far = np.ones(g0.shape, bool)
    else:
        geom = shapely.union_all([ob.area for ob in added])
        rc = np.indices(g0.shape).reshape(2, -1).T
        xy = g0.cell_to_world(rc)
        dist = shapely.distance(geom, shapely.points(xy)).reshape(g0.shape)
        far = dist > 2.0 * g0.cell
    for layer in _LAYERS + ("wall_kind",):
        diff = (getattr(g0, layer) != getattr(g1, layer)) & far
        if diff.any():
            i, j = np.argwhere(diff)[0]
            x, y = g0.cell_to_world(np.array([i, j]))
            raise ElementCheckError(
                f"{where}: {diff.sum()} cells away from its geometry changed {layer}, e.g. near ({x:.2f}, {y:.2f})"
            )
    if g1.lock_time is not None and g0.lock_time is not None and ((g0.lock_time != g1.lock_time) & far).any():
        raise ElementCheckError(f"{where}: lock times changed away from its geometry")
