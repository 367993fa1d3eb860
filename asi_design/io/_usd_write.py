"""Writing a :class:`FloorPlan` as a labelled USD stage that any viewer opens and we read back.

Layout (metres, z-up, default prim ``/Plan``)::

    /Plan                      Xform; asi:name, asi:occupants, asi:*_thickness, asi:floor_elevation
      Floor                    slab under the outline (class label "floor": not part of the plan)
      Walls/Exterior           label exterior_wall, once; Wall_<i> meshes, exits already cut
      Walls/Interior           label interior_wall, once; Wall_<i> meshes, one per plan wall, doors cut
      Exits/<id>               label exit | main_entrance; box filling the opening; asi:id, asi:width, asi:at
      Doors/Door_<i>           label door; box in the opening; asi:width, asi:at (asi:id)
      HidingPlaces/<id>        label hiding_place; 5 cm slab; asi:id, asi:capacity, asi:protected
      Obstacles/Obstacle_<i>   label obstacle; 5 cm slab; asi:blocks_*, asi:kind, asi:active_after
      ShooterSpawn             label shooter_spawn; 5 cm slab

Walls are written per plan wall rather than as one merged polygon, so crossing walls read back
as separate centre-line walls; their union is exactly ``plan.interior_walls``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from pxr import Gf, Sdf, Tf, Usd, UsdGeom, UsdSemantics, Vt
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from asi_design.core.errors import PlanFormatError
from asi_design.io._usd_read import TAXONOMY
from asi_design.plan.floorplan import FloorPlan
from asi_design.plan.geometry import opening_rectangle

__all__ = ["DOOR_HEIGHT", "SLAB", "WALL_HEIGHT", "write_usd"]

WALL_HEIGHT = 3.0
DOOR_HEIGHT = 2.1
SLAB = 0.05

_COLOURS = {
    "floor": (0.82, 0.80, 0.76),
    "exterior_wall": (0.55, 0.55, 0.58),
    "interior_wall": (0.85, 0.85, 0.88),
    "exit": (0.20, 0.70, 0.30),
    "main_entrance": (0.20, 0.45, 0.85),
    "door": (0.60, 0.42, 0.25),
    "hiding_place": (0.95, 0.80, 0.20),
    "obstacle": (0.75, 0.30, 0.25),
    "shooter_spawn": (0.85, 0.20, 0.70),
}
_T = Sdf.ValueTypeNames


def _polys(g: BaseGeometry) -> list[Polygon]:
    if isinstance(g, Polygon):
        return [] if g.is_empty or g.area < 1e-8 else [g]
    return [p for part in getattr(g, "geoms", []) for p in _polys(part)]


class _Writer:
    def __init__(self, plan: FloorPlan, stage: Usd.Stage):
        self.plan, self.stage = plan, stage
        self.names: set[str] = set()

    def name(self, parent: str, wanted: str) -> str:
        base = Tf.MakeValidIdentifier(wanted)
        path, i = f"{parent}/{base}", 2
        while path in self.names:
            path, i = f"{parent}/{base}_{i}", i + 1
        self.names.add(path)
        return path

    def group(self, path: str, label: str | None = None) -> Usd.Prim:
        prim = UsdGeom.Xform.Define(self.stage, path).GetPrim()
        if label:
            UsdSemantics.LabelsAPI.Apply(prim, TAXONOMY).CreateLabelsAttr([label])
        return prim

    def prism(
        self,
        path: str,
        geom: BaseGeometry,
        z0: float,
        z1: float,
        colour: str,
        label: str | None = None,
        opacity: float | None = None,
    ) -> Usd.Prim | None:
        parts = _polys(geom)
        if not parts:
            return None
        import trimesh  # its import costs 0.25-0.45 s: only writing needs it (reading cuts meshes itself)

        tm: Any = trimesh.util.concatenate([trimesh.creation.extrude_polygon(p, z1 - z0) for p in parts])  # a Trimesh
        tm.apply_translation([0.0, 0.0, z0])
        mesh = UsdGeom.Mesh.Define(self.stage, path)
        points = Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(tm.vertices, dtype=np.float32))
        mesh.CreatePointsAttr(points)
        mesh.CreateFaceVertexCountsAttr(Vt.IntArray([3] * len(tm.faces)))
        mesh.CreateFaceVertexIndicesAttr(
            Vt.IntArray.FromNumpy(np.ascontiguousarray(tm.faces.reshape(-1), dtype=np.int32))
        )
        mesh.CreateExtentAttr(UsdGeom.PointBased.ComputeExtent(points))
        mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)  # walls, not Catmull-Clark blobs
        mesh.CreateDisplayColorAttr([Gf.Vec3f(*_COLOURS[colour])])
        if opacity is not None:
            mesh.CreateDisplayOpacityAttr([opacity])
        prim = mesh.GetPrim()
        if label:
            UsdSemantics.LabelsAPI.Apply(prim, TAXONOMY).CreateLabelsAttr([label])
        return prim

    def write(self) -> None:
        plan, stage = self.plan, self.stage
        root = self.group("/Plan")
        stage.SetDefaultPrim(root)
        _set(root, "asi:name", _T.String, plan.name)
        _set(root, "asi:occupants", _T.Int, plan.occupant_count)
        _set(root, "asi:exterior_thickness", _T.Double, plan.exterior_thickness)
        _set(root, "asi:interior_thickness", _T.Double, plan.interior_thickness)
        _set(root, "asi:floor_elevation", _T.Double, 0.0)
        if plan.elements:
            _set(root, "asi:elements", _T.String, json.dumps(plan.to_dict()["elements"]))

        floor = self.prism("/Plan/Floor", plan.outline, -0.1, 0.0, "floor")
        if floor is not None:
            UsdSemantics.LabelsAPI.Apply(floor, "class").CreateLabelsAttr(["floor"])

        self.group("/Plan/Walls")
        self.group("/Plan/Walls/Exterior", "exterior_wall")
        for i, part in enumerate(_polys(plan.exterior_walls)):
            self.prism(self.name("/Plan/Walls/Exterior", f"Wall_{i}"), part, 0.0, WALL_HEIGHT, "exterior_wall")
        self.group("/Plan/Walls/Interior", "interior_wall")
        cuts = shapely.union_all([plan.door_opening(d) for d in plan.doors]) if plan.doors else Polygon()
        for i, w in enumerate(plan.walls):
            piece = w.geometry(plan.interior_thickness).intersection(plan.outline).difference(cuts)
            for j, part in enumerate(_polys(piece)):
                self.prism(
                    self.name("/Plan/Walls/Interior", f"Wall_{i}" + (f"_{j}" if j else "")),
                    part,
                    0.0,
                    WALL_HEIGHT,
                    "interior_wall",
                )

        if plan.exits:
            self.group("/Plan/Exits")
        for e in plan.exits:
            box = plan.exit_opening(e).intersection(plan.exterior_wall_solid)
            if box.area < 1e-8:
                box = plan.exit_opening(e)
            prim = self.prism(self.name("/Plan/Exits", e.id), box, 0.0, DOOR_HEIGHT, e.role, e.role, 0.5)
            _set(prim, "asi:id", _T.String, e.id)
            _set(prim, "asi:width", _T.Double, e.width)
            _set(prim, "asi:at", _T.Double3, Gf.Vec3d(e.at[0], e.at[1], 0.0))
            if e.meta:
                _set(prim, "asi:meta", _T.String, json.dumps(dict(e.meta), sort_keys=True))

        if plan.doors:
            self.group("/Plan/Doors")
            guide = shapely.union_all([w.guide() for w in plan.walls]) if plan.walls else Point(0, 0)
        for i, d in enumerate(plan.doors):
            depth = self._wall_thickness_near(d.at)
            box = opening_rectangle(guide, d.at, d.width, depth)
            prim = self.prism(self.name("/Plan/Doors", f"Door_{i}"), box, 0.0, DOOR_HEIGHT, "door", "door", 0.5)
            _set(prim, "asi:width", _T.Double, d.width)
            _set(prim, "asi:at", _T.Double3, Gf.Vec3d(d.at[0], d.at[1], 0.0))
            if d.id is not None:
                _set(prim, "asi:id", _T.String, d.id)

        if plan.hiding_places:
            self.group("/Plan/HidingPlaces")
        for h in plan.hiding_places:
            prim = self.prism(
                self.name("/Plan/HidingPlaces", h.id), h.area, 0.0, SLAB, "hiding_place", "hiding_place", 0.7
            )
            _set(prim, "asi:id", _T.String, h.id)
            if h.capacity is not None:
                _set(prim, "asi:capacity", _T.Int, h.capacity)
            _set(prim, "asi:protected", _T.Bool, h.protected)

        if plan.obstacles:
            self.group("/Plan/Obstacles")
        for i, o in enumerate(plan.obstacles):
            prim = self.prism(self.name("/Plan/Obstacles", f"Obstacle_{i}"), o.area, 0.0, SLAB, "obstacle", "obstacle")
            for flag in ("blocks_shooter", "blocks_occupants", "blocks_sight"):
                _set(prim, f"asi:{flag}", _T.Bool, getattr(o, flag))
            if o.kind != "obstacle":
                _set(prim, "asi:kind", _T.String, o.kind)
            if o.active_after:
                _set(prim, "asi:active_after", _T.Double, o.active_after)

        if plan.shooter_spawn is not None:
            self.prism(
                "/Plan/ShooterSpawn", plan.shooter_spawn.polygon, 0.0, SLAB, "shooter_spawn", "shooter_spawn", 0.5
            )

    def _wall_thickness_near(self, at) -> float:
        plan = self.plan
        if not plan.walls:
            return plan.interior_thickness
        p = Point(at)
        w = min(plan.walls, key=lambda w: w.geometry(plan.interior_thickness).distance(p))
        return w.thickness if w.thickness is not None else plan.interior_thickness


def _set(prim: Usd.Prim | None, name: str, kind, value) -> None:
    if prim is not None:
        prim.CreateAttribute(name, kind).Set(value)


def write_usd(plan: FloorPlan, path: str | Path) -> None:
    """Write ``plan`` to ``path``; the suffix picks text (``.usda``) or crate (``.usdc``, ``.usd``).

    The stage is built in memory and exported, so a path whose layer is already open in this
    process (read a moment ago) is overwritten instead of refused.

    Raises:
        PlanFormatError: ``plan`` was composed from a building: the stage would hold the composed
            sheet (storeys side by side, stair flights as corridors), which no reader would take
            for the building, so it is refused (the caller names the file).
    """
    if plan.levels:
        raise PlanFormatError(
            f"{plan.name!r} has {len(plan.levels)} storeys; multi-storey plans are written as YAML only so far"
        )
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    _Writer(plan, stage).write()
    try:
        ok = stage.GetRootLayer().Export(str(path))
    except Tf.ErrorException as exc:
        raise PlanFormatError(f"cannot write USD: {' '.join(str(exc).split())[:200]}", path=str(path)) from None
    if not ok:
        raise PlanFormatError("cannot write USD", path=str(path))
