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

A plan composed from a building (``plan.levels``) is written as the building, not as the sheet
the simulator lays it out on (storeys side by side, flights as corridors), so a viewer shows the
storeys stacked and the reader gets the same building back::

    /Plan                      Xform; asi:name (the building's)
      Storeys/<id>             Xform, label storey, translated up by its elevation; asi:storey,
                               asi:name, asi:elevation, asi:occupants, asi:*_thickness
        Floor, Walls, ...      the storey's features, laid out as under a one-storey /Plan
                               (their asi:at points at the storey's height)
      Stairs/<id>              label stair; the footprint extruded from the lowest storey it
                               joins to the highest; asi:id, asi:storeys, asi:width, asi:riser,
                               asi:tread (a stair) or asi:slope (a ramp), asi:landing,
                               asi:open (an open stairwell; absent: enclosed)
      Elevators/<id>             label elevator; the footprint extruded from the lowest storey it
                               serves to 3 m above the highest; asi:id, asi:storeys

A storey or stair whose id is not a valid prim name is named ``Storey_<id>`` (``Storey_0``) or
``Stair_<id>``; ``asi:storey`` and ``asi:id`` keep the id itself.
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
from asi_design.io._usd_read import ELEVATOR, STAIR, STOREY, TAXONOMY
from asi_design.plan.building import Building
from asi_design.plan.floorplan import FloorPlan
from asi_design.plan.geometry import opening_rectangle

__all__ = ["DOOR_HEIGHT", "SLAB", "WALL_HEIGHT", "write_usd"]

WALL_HEIGHT = 3.0
DOOR_HEIGHT = 2.1
SLAB = 0.05
SHAFT_HEAD = 3.0  # m an elevator's prism rises above the top storey it serves (to show it as a shaft)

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
    "stair": (0.45, 0.65, 0.85),
    "elevator": (0.55, 0.55, 0.6),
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
        if plan.levels:
            self.building(root, plan.building)
            return
        _set(root, "asi:name", _T.String, plan.name)
        self.plan_attributes(root, plan)
        _set(root, "asi:floor_elevation", _T.Double, 0.0)  # a storey prim has asi:elevation instead
        self.contents("/Plan", plan)

    def plan_attributes(self, prim: Usd.Prim, plan: FloorPlan) -> None:
        """The plan-level attributes a one-storey stage's default prim and a building's storey prims share."""
        _set(prim, "asi:occupants", _T.Int, plan.occupant_count)
        _set(prim, "asi:exterior_thickness", _T.Double, plan.exterior_thickness)
        _set(prim, "asi:interior_thickness", _T.Double, plan.interior_thickness)

    def building(self, root: Usd.Prim, building: Building | None) -> None:
        if building is None:
            raise PlanFormatError(
                f"{self.plan.name!r} has {len(self.plan.levels)} storeys but not the building they were "
                "composed from (plan.building); write the plan compose() returned"
            )
        _set(root, "asi:name", _T.String, building.name)
        self.group("/Plan/Storeys")
        for s in building.storeys:
            path = self.name("/Plan/Storeys", _prim_name(s.id, "Storey"))
            prim = self.group(path, STOREY)
            UsdGeom.Xformable(prim).AddTranslateOp().Set(Gf.Vec3d(0.0, 0.0, float(s.elevation)))
            _set(prim, "asi:storey", _T.String, s.id)
            if s.name:
                _set(prim, "asi:name", _T.String, s.name)
            _set(prim, "asi:elevation", _T.Double, float(s.elevation))
            self.plan_attributes(prim, s.plan)
            self.contents(path, s.plan, float(s.elevation))
        if building.stairs:
            self.group("/Plan/Stairs")
        for st in building.stairs:
            levels = [building.storey(i).elevation for i in st.storeys]
            z0, z1 = min(levels), max(levels)
            path = self.name("/Plan/Stairs", _prim_name(st.id, "Stair"))
            prim = self.prism(path, st.footprint, z0, z1 if z1 > z0 else z0 + SLAB, "stair", STAIR, 0.3)
            _set(prim, "asi:id", _T.String, st.id)
            _set(prim, "asi:storeys", _T.StringArray, list(st.storeys))
            _set(prim, "asi:width", _T.Double, st.width)
            if st.slope is None:
                _set(prim, "asi:riser", _T.Double, st.riser)
                _set(prim, "asi:tread", _T.Double, st.tread)
            else:
                _set(prim, "asi:slope", _T.Double, st.slope)
            _set(prim, "asi:landing", _T.Double, st.landing)
            if st.open:
                _set(prim, "asi:open", _T.Bool, True)
        if building.elevators:
            self.group("/Plan/Elevators")
        for el in building.elevators:
            levels = [building.storey(i).elevation for i in el.storeys]
            path = self.name("/Plan/Elevators", _prim_name(el.id, "Elevator"))
            prim = self.prism(path, el.footprint, min(levels), max(levels) + SHAFT_HEAD, "elevator", ELEVATOR, 0.5)
            _set(prim, "asi:id", _T.String, el.id)
            _set(prim, "asi:storeys", _T.StringArray, list(el.storeys))

    def contents(self, top: str, plan: FloorPlan, z: float = 0.0) -> None:
        """``plan``'s floor and features under the prim at ``top``, in the prim's own coordinates.

        ``z`` is where that prim's floor stands in the stage: ``asi:at`` points are stage-space.
        """
        if plan.elements:
            _set(self.stage.GetPrimAtPath(top), "asi:elements", _T.String, json.dumps(plan.to_dict()["elements"]))

        floor = self.prism(f"{top}/Floor", plan.outline, -0.1, 0.0, "floor")
        if floor is not None:
            UsdSemantics.LabelsAPI.Apply(floor, "class").CreateLabelsAttr(["floor"])

        self.group(f"{top}/Walls")
        self.group(f"{top}/Walls/Exterior", "exterior_wall")
        for i, part in enumerate(_polys(plan.exterior_walls)):
            self.prism(self.name(f"{top}/Walls/Exterior", f"Wall_{i}"), part, 0.0, WALL_HEIGHT, "exterior_wall")
        self.group(f"{top}/Walls/Interior", "interior_wall")
        cuts = shapely.union_all([plan.door_opening(d) for d in plan.doors]) if plan.doors else Polygon()
        for i, w in enumerate(plan.walls):
            piece = w.geometry(plan.interior_thickness).intersection(plan.outline).difference(cuts)
            for j, part in enumerate(_polys(piece)):
                self.prism(
                    self.name(f"{top}/Walls/Interior", f"Wall_{i}" + (f"_{j}" if j else "")),
                    part,
                    0.0,
                    WALL_HEIGHT,
                    "interior_wall",
                )

        if plan.exits:
            self.group(f"{top}/Exits")
        for e in plan.exits:
            box = plan.exit_opening(e).intersection(plan.exterior_wall_solid)
            if box.area < 1e-8:
                box = plan.exit_opening(e)
            prim = self.prism(self.name(f"{top}/Exits", e.id), box, 0.0, DOOR_HEIGHT, e.role, e.role, 0.5)
            _set(prim, "asi:id", _T.String, e.id)
            _set(prim, "asi:width", _T.Double, e.width)
            _set(prim, "asi:at", _T.Double3, Gf.Vec3d(e.at[0], e.at[1], z))
            if e.meta:
                _set(prim, "asi:meta", _T.String, json.dumps(dict(e.meta), sort_keys=True))

        if plan.doors:
            self.group(f"{top}/Doors")
            guide = shapely.union_all([w.guide() for w in plan.walls]) if plan.walls else Point(0, 0)
        for i, d in enumerate(plan.doors):
            depth = _wall_thickness_near(plan, d.at)
            box = opening_rectangle(guide, d.at, d.width, depth)
            prim = self.prism(self.name(f"{top}/Doors", f"Door_{i}"), box, 0.0, DOOR_HEIGHT, "door", "door", 0.5)
            _set(prim, "asi:width", _T.Double, d.width)
            _set(prim, "asi:at", _T.Double3, Gf.Vec3d(d.at[0], d.at[1], z))
            if d.id is not None:
                _set(prim, "asi:id", _T.String, d.id)

        if plan.hiding_places:
            self.group(f"{top}/HidingPlaces")
        for h in plan.hiding_places:
            prim = self.prism(
                self.name(f"{top}/HidingPlaces", h.id), h.area, 0.0, SLAB, "hiding_place", "hiding_place", 0.7
            )
            _set(prim, "asi:id", _T.String, h.id)
            if h.capacity is not None:
                _set(prim, "asi:capacity", _T.Int, h.capacity)
            _set(prim, "asi:protected", _T.Bool, h.protected)

        if plan.obstacles:
            self.group(f"{top}/Obstacles")
        for i, o in enumerate(plan.obstacles):
            prim = self.prism(self.name(f"{top}/Obstacles", f"Obstacle_{i}"), o.area, 0.0, SLAB, "obstacle", "obstacle")
            for flag in ("blocks_shooter", "blocks_occupants", "blocks_sight"):
                _set(prim, f"asi:{flag}", _T.Bool, getattr(o, flag))
            if o.kind != "obstacle":
                _set(prim, "asi:kind", _T.String, o.kind)
            if o.active_after:
                _set(prim, "asi:active_after", _T.Double, o.active_after)

        if plan.shooter_spawn is not None:
            self.prism(
                f"{top}/ShooterSpawn", plan.shooter_spawn.polygon, 0.0, SLAB, "shooter_spawn", "shooter_spawn", 0.5
            )


def _prim_name(ident: str, kind: str) -> str:
    """``ident`` where it is a valid prim name, else ``<kind>_<ident>`` made one (``Storey_0``)."""
    return ident if Tf.IsValidIdentifier(ident) else Tf.MakeValidIdentifier(f"{kind}_{ident}")


def _wall_thickness_near(plan: FloorPlan, at) -> float:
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

    A plan composed from a building is written as the building: one prim per storey, one per
    stair (the module docstring), never as the composed sheet.

    Raises:
        PlanFormatError: the stage cannot be exported, or ``plan`` has levels but no building.
    """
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
