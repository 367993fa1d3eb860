"""A building from DXF: storeys by layer prefix or a file each, stairs drawn on a stair layer (``docs/formats.md``).

A sidecar listing ``storeys`` makes a drawing a building. Each storey is one storey's reading
(:func:`asi_design.io.dxf_plan.read_storey`) of the layers whose names start with its
``prefix`` (``L1-A-WALL`` is storey ``L1``'s wall), of its own ``file`` (a path relative to the
sidecar, read in its own units), or of the layers with that prefix in that file. Every storey is
drawn in the building's x-y coordinates, as in YAML format 2.

Stairs: each closed polyline on a stair layer (``A-FLOR-STRS``, ``A-STRS``, ``STAIRS``, or a layer
the sidecar maps to ``stair``) is a stair's footprint on its storey; a TEXT inside it is the
stair's id. The sidecar's ``stairs`` give the links (``storeys: [a, b]``) and sizes. A footprint
with no TEXT is the stair's when it is the storey's only unnamed one and one stair joining that
storey is still without one, or when it lies where one stair's footprint lies on another storey.
The footprint used is the one on the lowest storey; the others must lie on it.

The main entrance is the building's, not each storey's: the entrance layer or block kind, the
sidecar's ``entrance`` (or ``--entrance``), else the widest exit of the lowest storey with exits
(``F152``). The storeys and stairs are then composed as a format-2 file's are
(:func:`asi_design.plan.building.compose`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

from shapely.geometry import Point, Polygon

from asi_design.core.diagnostics import issue
from asi_design.core.errors import GeometryError, PlanError, PlanFormatError
from asi_design.core.registry import suggest
from asi_design.io import _dxf_entities as ent
from asi_design.io._dxf_sidecar import DxfSidecar, DxfStairIn
from asi_design.plan.building import RISER, TREAD, Building, Stair, Storey, compose
from asi_design.plan.checks import composable_issues, require_valid
from asi_design.plan.floorplan import EXIT, MAIN_ENTRANCE, Exit, FloorPlan
from asi_design.plan.spawn import with_default_spawn

__all__ = ["read_building"]

_STAIR_LAYERS = "a stair layer (A-FLOR-STRS, A-STRS, STAIRS, or one the sidecar maps to stair)"


@dataclasses.dataclass(frozen=True)
class _Print:
    """A stair footprint as drawn: on which storey, in which file, its entity and the id inside it."""

    storey: int
    path: Path
    shape: ent.Shape
    label: str | None

    @property
    def poly(self) -> Polygon:
        return Polygon(self.shape.ring)

    @property
    def where(self) -> str:
        return f"layer {self.shape.layer}, LWPOLYLINE #{self.shape.handle}"


def read_building(p: Path, car: DxfSidecar, read_storey: Callable[..., Any], *, entrance: str | None) -> FloorPlan:
    """The composed plan of the building ``car`` describes, ``p`` the drawing given (one of its storeys')."""
    side = Path(car.path or p)
    docs: dict[Path, Any] = {}
    files: list[Path] = []
    for k, s in enumerate(car.storeys):
        f = p if s.file is None else side.parent / s.file
        if s.file is not None and not f.is_file():
            raise PlanFormatError(
                f"storey {s.id!r}: file {s.file!r} not found (paths are relative to the sidecar)",
                path=str(side),
                where=f"storeys[{k}].file",
            )
        if f.resolve() not in docs:
            docs[f.resolve()] = ent.open_document(f)
        files.append(f)
        if s.prefix is not None:
            _require_prefix(docs[f.resolve()], f, s.prefix, str(s.id), side, k)
    if p.resolve() not in {f.resolve() for f in files}:
        raise PlanFormatError(
            f"no storey is read from {p.name} (storeys without file: are); pass one of the storeys' drawings",
            path=str(side),
            where="storeys",
        )
    doc0 = docs[p.resolve()]
    name = car.name or {str(k).upper(): str(v) for k, v in doc0.header.custom_vars}.get("ASI_NAME") or p.stem
    chosen = entrance or car.entrance
    storeys, prints = [], []
    for k, s in enumerate(car.storeys):
        f = files[k]
        plan, d = read_storey(
            f,
            docs[f.resolve()],
            dataclasses.replace(car, name=None),
            entrance=chosen,
            prefix=s.prefix,
            units=s.units,
            storey=str(s.id),
            occupants=s.occupants,
        )
        plan = dataclasses.replace(plan, name=f"{name}: {s.name or s.id}")
        storeys.append(Storey(id=str(s.id), plan=plan, elevation=float(s.elevation), name=s.name))
        labels = d.texts.get("stair", [])
        for shape in d.shapes.get("stair", []):
            poly = Polygon(shape.ring)
            label = next((t.text.split()[0] for t in labels if t.text and poly.contains(Point(t.at))), None)
            prints.append(_Print(storey=k, path=f, shape=shape, label=label))
    storeys = _entrance(storeys, chosen, side)
    if all(s.plan.shooter_spawn is None for s in storeys):
        storeys = [
            dataclasses.replace(s, plan=with_default_spawn(s.plan)) if s.plan.entrance is not None else s
            for s in storeys
        ]
    stairs = _stairs(car, prints, side)
    building = Building(name=name, storeys=tuple(storeys), stairs=stairs, source=str(p))
    errors = composable_issues(building)
    if errors:
        raise GeometryError(errors[0].message, path=str(p), where=errors[0].where or None)
    try:
        plan = compose(building)
    except PlanError as exc:
        raise exc.located(path=str(side)) from exc
    return require_valid(plan, str(p))


def _require_prefix(doc, f: Path, prefix: str, sid: str, side: Path, k: int) -> None:
    used = sorted({str(e.dxf.get("layer", "0")) for e in doc.modelspace()})
    if not any(x.upper().startswith(prefix.upper()) for x in used):
        raise PlanFormatError(
            f"storey {sid!r}: prefix {prefix!r} matches no layer with entities in {f.name} "
            f"(its layers: {', '.join(used) or 'none'})",
            path=str(side),
            where=f"storeys[{k}].prefix",
        )


def _entrance(storeys: list[Storey], chosen: str | None, side: Path) -> list[Storey]:
    """The storeys with the building's one main entrance (the storeys marked none: see the module)."""
    ids = [e.id for s in storeys for e in s.plan.exits]
    if chosen is not None and chosen not in ids:
        raise PlanFormatError(
            f"no exit {chosen!r} on any storey{suggest(chosen, ids)}", path=str(side), where="entrance"
        )
    if any(s.plan.entrance is not None for s in storeys):
        return storeys
    with_exits = sorted((s for s in storeys if s.plan.exits), key=lambda s: (s.elevation, s.id))
    if not with_exits:
        return storeys  # the plan checks say so (P120)
    low = with_exits[0]
    widest = max(low.plan.exits, key=lambda e: e.width)
    exits = tuple(
        Exit(id=e.id, at=e.at, width=e.width, role=MAIN_ENTRANCE if e is widest else EXIT, meta=e.meta)
        for e in low.plan.exits
    )
    note = issue("F152", "exits", f"no main entrance marked; the widest exit {widest.id!r} (storey {low.id!r}) is used")
    plan = dataclasses.replace(low.plan, exits=exits, provenance=(*low.plan.provenance, note))
    return [dataclasses.replace(s, plan=plan) if s is low else s for s in storeys]


def _stairs(car: DxfSidecar, prints: list[_Print], side: Path) -> tuple[Stair, ...]:
    """Each sidecar stair with its footprint (see the module for how footprints are matched)."""
    by_id = {str(st.id): st for st in car.stairs}
    sids = [str(s.id) for s in car.storeys]
    found: dict[str, list[_Print]] = {k: [] for k in by_id}
    for fp in prints:
        if fp.label is None:
            continue
        st = by_id.get(fp.label)
        if st is None:
            raise PlanFormatError(
                f"stair footprint named {fp.label!r} has no entry in the sidecar's stairs:{suggest(fp.label, list(by_id))}",
                path=str(fp.path),
                where=fp.where,
            )
        if sids[fp.storey] not in {str(x) for x in st.storeys}:
            raise PlanFormatError(
                f"stair {fp.label!r} is drawn on storey {sids[fp.storey]!r}, which its storeys: "
                f"{[str(x) for x in st.storeys]} do not list",
                path=str(fp.path),
                where=fp.where,
            )
        found[fp.label].append(fp)
    for k, sid in enumerate(sids):
        unnamed = [fp for fp in prints if fp.storey == k and fp.label is None]
        open_ = [i for i, st in by_id.items() if sid in {str(x) for x in st.storeys}]
        open_ = [i for i in open_ if not any(fp.storey == k for fp in found[i])]
        for fp in unnamed:
            near = [i for i in open_ if any(g.poly.intersection(fp.poly).area > 0.5 * fp.poly.area for g in found[i])]
            pick = near[0] if len(near) == 1 else open_[0] if len(unnamed) == 1 and len(open_) == 1 else None
            if pick is None:
                could = f"; it could be {', '.join(open_)}" if open_ else ""
                raise PlanFormatError(
                    f"stair footprint on storey {sid!r} with no entry in the sidecar's stairs: "
                    f"put a TEXT with the stair's id inside it{could}",
                    path=str(fp.path),
                    where=fp.where,
                )
            found[pick].append(fp)
            open_.remove(pick)
    return tuple(_stair(j, st, found[str(st.id)], car, side) for j, st in enumerate(car.stairs))


def _stair(j: int, st: DxfStairIn, prints: list[_Print], car: DxfSidecar, side: Path) -> Stair:
    if not prints:
        raise PlanFormatError(
            f"stair {st.id!r} has no footprint: draw a closed polyline on {_STAIR_LAYERS} "
            f"of one of its storeys {[str(x) for x in st.storeys]}, a TEXT {str(st.id)!r} inside it",
            path=str(side),
            where=f"stairs[{j}]",
        )
    elevation = {str(s.id): s.elevation for s in car.storeys}
    prints = sorted(prints, key=lambda fp: elevation[str(car.storeys[fp.storey].id)])
    base = prints[0].poly
    if not base.is_valid or base.area <= 1e-9:
        raise GeometryError(
            f"stair {st.id!r}: the footprint crosses itself or encloses no area",
            path=str(prints[0].path),
            where=prints[0].where,
        )
    for fp in prints[1:]:
        if fp.poly.intersection(base).area < 0.5 * max(base.area, fp.poly.area):
            raise GeometryError(
                f"stair {st.id!r}: its footprint here is not where it is on storey "
                f"{str(car.storeys[prints[0].storey].id)!r}; a stair stands at the same x-y on every storey",
                path=str(fp.path),
                where=fp.where,
            )
    return Stair(
        id=str(st.id),
        storeys=tuple(str(x) for x in st.storeys),
        footprint=Polygon(base.exterior),
        width=st.width,
        riser=RISER if st.riser is None else st.riser,
        tread=TREAD if st.tread is None else st.tread,
        slope=st.slope,
        landing=st.landing or 0.0,
        open=bool(st.open),
    )
