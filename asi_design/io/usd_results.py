"""``results.usda``: a run's results as a USD layer over the plan it simulated.

An architect opens the layer in any USD viewer and sees the building with the incident's
results drawn into it; the plan file itself is untouched. Layout (stage units and up axis of
the plan's stage; every number is one of ``results.json``'s or of the stored runs')::

    results.usda                 subLayers = [the input stage, or plan.usda beside it]
                                 metersPerUnit, upAxis: the input's; customLayerData.asi_results
      over <default prim>        asi:results:<rate> (mean %, and _ci95), asi:results:runs, seed, times
        Results                  Xform (class label "results": readers skip it); undoes the default
                                 prim's transform, so what is below is in stage coordinates
          Paths/Run_<i>          BasisCurves, linear: run i's shooter path, thinned to 5 cm
                                 (primvars:asi:time per vertex; asi:run_index, asi:seed, asi:harmed)
          HarmPoints             Points: every harm of every run (primvars:asi:time, asi:run_index)
          HarmHeatMap            Mesh: one quad per 1.5 m cell with harm, coloured by harmed per run
                                 per m2 (primvars:asi:harm_density, uniform; displayColor)
          Exits/<id>, HidingPlaces/<id>   only for an exit or hiding place no prim of the stage is
                                 found for: the attributes the prim would carry
      over <exit prim>           asi:results:evacuees_per_run, evacuees_total, blocked
      over <hiding-place prim>   asi:results:sheltered_per_run, harmed_per_run

A building (a plan with ``levels``) keeps its paths under the default prim's ``Results``, as
whole 3-D curves that climb the stairs, and puts the rest on each storey's prim::

      over <storey prim>         asi:results:occupants_per_run and evacuated_pct, harmed_pct,
                                 sheltered_pct, in_building_pct (by storey of origin, the report's)
        Results                  Xform (class label "results"), undoing the storey's transform
          HarmPoints             the harms on that storey, at its elevation
          HarmHeatMap            the heat map's cells on that storey (one colour scale for all)
      over <default prim>/Results/StairHarmPoints   harms on a stair flight, placed along the stair

Sheet points are put back in the building by :func:`asi_design.plan.sheet.on_building`.

The input stage is sublayered when the plan is a USD file and the simulated plan adds no
design element to it; otherwise (YAML, IFC, a batch variant with elements added) the plan is
written beside the layer as ``plan.usda`` (elements built into walls and obstacles) and that is
sublayered. Exit and hiding-place prims of a foreign stage are found as the reader found them
(by ``asi:id``, else the feature whose footprint holds the exit's point or the place's area).
Sight exposure per cell is not in the layer: the simulator does not keep what it needs (every
occupant's position and the shooter's heading at every step); the stage carries the runs' mean
exposure.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import shapely
import shapely.affinity
from pxr import Gf, Sdf, Tf, Usd, UsdGeom, UsdSemantics, Vt  # this module is imported only to write a results layer
from shapely.geometry import Point

from asi_design.core.errors import PlanFormatError
from asi_design.core.files import atomic_output
from asi_design.io._usd_assemble import footprint
from asi_design.io._usd_read import _Y_UP, StageReader, collect, open_stage, structure
from asi_design.io._usd_write import write_usd
from asi_design.plan.floorplan import FloorPlan
from asi_design.plan.sheet import ON_FLIGHT, on_building

__all__ = ["LIFT", "RESULTS_CLASS_LABEL", "write_results_layer"]

RESULTS_CLASS_LABEL = "results"
LIFT = {"heatmap": 0.06, "paths": 0.10, "harms": 0.15}  # metres above the floor (hiding slabs are 5 cm)
_USD = (".usda", ".usd", ".usdc")
_T = Sdf.ValueTypeNames
_TIME = Usd.TimeCode.EarliestTime()
_RAMP = np.array([(1.0, 1.0, 0.8), (1.0, 0.85, 0.46), (0.99, 0.55, 0.24), (0.89, 0.10, 0.11), (0.5, 0.0, 0.15)])


class _Base:
    """What the layer needs of the stage it goes over: units, axis, default prim, floor, prims.

    Over a building stage also each storey's prim (``storeys``, in ``plan.levels`` order) with
    its transform, and the exit and hiding-place prims found storey by storey.
    """

    def __init__(self, path: Path, plan: FloorPlan):
        self.path = path
        self.reader = StageReader(open_stage(path), path)
        stage = self.reader.stage
        self.mpu, self.up = self.reader.mpu, self.reader.up
        root = self.reader.root
        self.root_path = str(root.GetPath()) if root is not None else None
        self.root_xform = _xform(root)
        self.stage = stage
        self.storeys: list[Usd.Prim] = []
        self.floor = 0.0
        if plan.levels:
            self._find_storeys(plan)
            return
        features, _ = collect(self.reader, geometry=False)  # meshes only where a fallback below needs them
        walls = [f for f in features if f.tag.role in ("exterior_wall", "interior_wall", "wall")]
        floor = self.reader.number(root, "asi:floor_elevation", length=True, inherit=False) if root else None
        if floor is None:
            floor = min((float(m.bounds[0, 2]) for f in walls for m in _meshes(self.reader, f)), default=0.0)
        self.floor = floor
        self.exit_prims, self.hiding_prims = _found(self.reader, features, plan.exits, plan.hiding_places, (0.0, 0.0))

    def _find_storeys(self, plan: FloorPlan) -> None:
        """Each level's storey prim (by ``asi:storey``, else prim name, else stage order) and its prims."""
        prims = structure(self.reader).storeys
        if len(prims) != len(plan.levels):
            raise PlanFormatError(
                f"the stage has {len(prims)} storey prims, the plan {len(plan.levels)} storeys", path=str(self.path)
            )
        named: dict[str, Usd.Prim] = {}
        for p in prims:
            ident = p.GetAttribute("asi:storey").Get(_TIME) if p.HasAttribute("asi:storey") else None
            named.setdefault(str(ident) if isinstance(ident, str) else p.GetName(), p)
        self.storeys = [named.get(lv.id, prims[i]) for i, lv in enumerate(plan.levels)]
        self.exit_prims, self.hiding_prims = {}, {}
        exits = on_building(plan, [e.at for e in plan.exits]).storey
        places = on_building(plan, [h.area.representative_point().coords[0] for h in plan.hiding_places]).storey
        for i, (lv, prim) in enumerate(zip(plan.levels, self.storeys)):
            sub = self.reader.within(prim)
            features, _ = collect(sub, geometry=False)
            e, h = _found(
                sub,
                features,
                [x for x, k in zip(plan.exits, exits) if k == i],
                [x for x, k in zip(plan.hiding_places, places) if k == i],
                lv.offset,
            )
            self.exit_prims.update(e)
            self.hiding_prims.update(h)

    def to_stage(self, xy: np.ndarray, lift: float) -> np.ndarray:
        """Plan metres ``(n, 2)`` at ``floor + lift`` -> stage coordinates ``(n, 3)`` (units, up axis)."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        return self.to_stage_3d(xy, np.full(len(xy), self.floor + lift))

    def to_stage_3d(self, xy: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Building metres, x-y ``(n, 2)`` and height ``(n,)`` -> stage coordinates ``(n, 3)``."""
        p = np.column_stack([np.asarray(xy, float).reshape(-1, 2), np.asarray(z, float)]) / self.mpu
        return p @ _Y_UP[:3, :3] if self.up == "Y" else p  # row vectors: p @ R is R^T p, the inverse turn


def _xform(prim: Usd.Prim | None) -> Gf.Matrix4d:
    if prim is not None and prim.IsA(UsdGeom.Xformable):
        return UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(_TIME)
    return Gf.Matrix4d(1.0)


def _found(reader: StageReader, features, exits, places, offset) -> tuple[dict, dict]:
    """The prims of ``exits`` and ``places`` (sheet coordinates, ``offset`` off them) among ``features``."""
    dx, dy = float(offset[0]), float(offset[1])
    exit_prims = _match(
        exits,
        [f for f in features if f.tag.role in ("exit", "main_entrance", "opening")],
        reader,
        lambda e: Point(e.at[0] - dx, e.at[1] - dy),
        reach=lambda e: max(1.0, e.width),
    )
    hiding_prims = _match(
        places,
        [f for f in features if f.tag.role in ("hiding_place", "space")],
        reader,
        lambda h: shapely.affinity.translate(h.area, -dx, -dy).representative_point(),
        reach=lambda h: 0.05,
    )
    return exit_prims, hiding_prims


def _meshes(reader: StageReader, f) -> list:
    """The meshes of feature ``f`` (collected without geometry), built on first use."""
    if not f.meshes:
        f.meshes = [m for m in (reader.mesh(p) for p in f.gprims) if m is not None]
    return f.meshes


def _usable(prim: Usd.Prim) -> Usd.Prim:
    while prim.IsInstanceProxy():  # opinions cannot go inside an instance: on the instance itself
        prim = prim.GetParent()
    return prim


def _match(items, features, reader: StageReader, point, *, reach) -> dict[str, Usd.Prim]:
    """Each item's prim: the feature carrying its ``asi:id``, else the nearest whose footprint holds its point."""
    out: dict[str, Usd.Prim] = {}
    by_id: dict[str, Any] = {}
    for f in features:
        ident = f.prim.GetAttribute("asi:id").Get(_TIME) if f.prim.HasAttribute("asi:id") else None
        if isinstance(ident, str):
            by_id.setdefault(ident.strip(), f)
    prints = {}
    for item in items:
        f = by_id.get(item.id)
        if f is None:
            p = point(item)
            best = None
            for g in features:
                if id(g) not in prints:
                    prints[id(g)] = shapely.union_all([footprint(m) for m in _meshes(reader, g)])
                d = prints[id(g)].distance(p)
                if d <= reach(item) and (best is None or d < best[0]):
                    best = (d, g)
            f = best[1] if best else None
        if f is not None:
            out[item.id] = _usable(f.prim)
    return out


def _local_copy(src: Path, stage: Usd.Stage, folder: Path) -> Path:
    """``src`` (open as ``stage``) as ``folder/plan<suffix>``: the file itself when its stage is that
    one layer, else the composed stage flattened into ``plan.usda`` (sublayers and references
    resolved, nothing outside)."""
    used = [lyr for lyr in stage.GetUsedLayers() if not lyr.anonymous]
    if len(used) == 1:
        dst = folder / f"plan{src.suffix.lower()}"
        with atomic_output(dst) as tmp:
            shutil.copyfile(src, tmp)
        return dst
    dst = folder / "plan.usda"
    with atomic_output(dst) as tmp:
        if not stage.Flatten().Export(str(tmp)):
            raise PlanFormatError("cannot write the plan's copy beside the results layer", path=str(dst))
    return dst


def _same_elements(stage: Usd.Stage, plan: FloorPlan) -> bool:
    """Whether ``stage`` lists exactly ``plan``'s design elements (``asi:elements``)."""
    root = stage.GetDefaultPrim()
    text = root.GetAttribute("asi:elements").Get(_TIME) if root and root.HasAttribute("asi:elements") else None
    try:
        listed = json.loads(text) if isinstance(text, str) else []
    except ValueError:
        return False
    mine = plan.to_dict().get("elements", []) if plan.elements else []
    return json.dumps(listed, sort_keys=True) == json.dumps(mine, sort_keys=True)


def _colours(values: np.ndarray, vmax: float) -> np.ndarray:
    """The yellow-orange-red ramp of the report's heat map, 0..vmax."""
    x = np.clip(values / vmax if vmax > 0 else values * 0, 0.0, 1.0) * (len(_RAMP) - 1)
    i = np.minimum(np.floor(x).astype(int), len(_RAMP) - 2)
    f = (x - i)[:, None]
    return _RAMP[i] * (1 - f) + _RAMP[i + 1] * f


def _attr(prim: Usd.Prim, name: str, kind, value) -> None:
    prim.CreateAttribute(name, kind, custom=True).Set(value)


def _ci(ci) -> Gf.Vec2d:
    lo, hi = (float("nan") if v is None else float(v) for v in ci)
    return Gf.Vec2d(lo, hi)


def _exit_attrs(prim: Usd.Prim, e: Mapping[str, Any]) -> None:
    _attr(prim, "asi:results:evacuees_per_run", _T.Double, float(e["evacuees_per_run"]))
    _attr(prim, "asi:results:evacuees_total", _T.Int, int(e["evacuees_total"]))
    _attr(prim, "asi:results:blocked", _T.Bool, bool(e["blocked"]))


def _hiding_attrs(prim: Usd.Prim, h: Mapping[str, Any]) -> None:
    _attr(prim, "asi:results:sheltered_per_run", _T.Double, float(h.get("sheltered", 0.0)))
    _attr(prim, "asi:results:harmed_per_run", _T.Double, float(h.get("harmed", 0.0)))


def _results_xform(stage: Usd.Stage, path: str, undo: Gf.Matrix4d) -> None:
    """A ``Results`` Xform at ``path``, labelled so readers skip it, undoing ``undo`` (stage coordinates below)."""
    res = UsdGeom.Xform.Define(stage, path)
    UsdSemantics.LabelsAPI.Apply(res.GetPrim(), "class").CreateLabelsAttr([RESULTS_CLASS_LABEL])
    if undo != Gf.Matrix4d(1.0):
        res.AddTransformOp().Set(undo.GetInverse())


def _path_curve(stage: Usd.Stage, path: str, pts: np.ndarray, run: Mapping[str, Any], unit: float) -> None:
    curve = UsdGeom.BasisCurves.Define(stage, path)
    curve.CreateTypeAttr(UsdGeom.Tokens.linear)
    curve.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(pts.astype(np.float32)))
    curve.CreateCurveVertexCountsAttr(Vt.IntArray([len(pts)]))
    curve.CreateWidthsAttr(Vt.FloatArray([0.12 * unit]))
    curve.SetWidthsInterpolation(UsdGeom.Tokens.constant)
    curve.CreateDisplayColorAttr([Gf.Vec3f(0.76, 0.09, 0.36)])
    curve.CreateExtentAttr(UsdGeom.PointBased.ComputeExtent(curve.GetPointsAttr().Get()))
    pv = UsdGeom.PrimvarsAPI(curve).CreatePrimvar("asi:time", _T.FloatArray, UsdGeom.Tokens.vertex)
    pv.Set(Vt.FloatArray([float(t) for t in run["t"]]))
    prim = curve.GetPrim()
    _attr(prim, "asi:results:run_index", _T.Int, int(run["run_index"]))
    _attr(prim, "asi:results:seed", _T.String, str(run["seed"]))
    _attr(prim, "asi:results:harmed", _T.Int, int(run["harmed"]))
    _attr(prim, "asi:results:duration_s", _T.Double, float(run["duration"]))


def _harm_points(stage: Usd.Stage, path: str, pts: np.ndarray, t, runs, unit: float) -> None:
    pts_prim = UsdGeom.Points.Define(stage, path)
    pts_prim.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(pts.astype(np.float32)))
    pts_prim.CreateWidthsAttr(Vt.FloatArray([0.3 * unit]))
    pts_prim.SetWidthsInterpolation(UsdGeom.Tokens.constant)
    pts_prim.CreateDisplayColorAttr([Gf.Vec3f(0.91, 0.30, 0.24)])
    pts_prim.CreateExtentAttr(UsdGeom.PointBased.ComputeExtent(pts_prim.GetPointsAttr().Get()))
    pv = UsdGeom.PrimvarsAPI(pts_prim)
    pv.CreatePrimvar("asi:time", _T.FloatArray, UsdGeom.Tokens.vertex).Set(Vt.FloatArray([float(v) for v in t]))
    pv.CreatePrimvar("asi:run_index", _T.IntArray, UsdGeom.Tokens.vertex).Set(Vt.IntArray([int(v) for v in runs]))


def _heat_map(stage: Usd.Stage, path: str, pts: np.ndarray, values: np.ndarray, vmax: float, hm) -> None:
    """One quad per cell: ``pts`` the cells' four corners each, in stage coordinates."""
    n = len(values)
    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(pts.astype(np.float32)))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([4] * n))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(np.arange(4 * n, dtype=np.int32)))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    mesh.CreateDoubleSidedAttr(True)
    mesh.CreateExtentAttr(UsdGeom.PointBased.ComputeExtent(mesh.GetPointsAttr().Get()))
    colour = mesh.CreateDisplayColorPrimvar(UsdGeom.Tokens.uniform)
    colour.Set(Vt.Vec3fArray.FromNumpy(_colours(values, vmax).astype(np.float32)))
    mesh.CreateDisplayOpacityAttr([0.85])
    UsdGeom.PrimvarsAPI(mesh).CreatePrimvar("asi:harm_density", _T.FloatArray, UsdGeom.Tokens.uniform).Set(
        Vt.FloatArray([float(v) for v in values])
    )
    _attr(mesh.GetPrim(), "asi:results:bin_m", _T.Double, float(hm["bin_m"]))
    _attr(mesh.GetPrim(), "asi:results:unit", _T.String, str(hm["unit"]))


def _cells(hm) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The heat map's cells with harm: their corners ``(4n, 2)``, centres ``(n, 2)`` and values ``(n,)``."""
    dens = np.asarray(hm["density"], float)
    rows, cols = np.nonzero(dens > 0)
    b, (x0, y0) = float(hm["bin_m"]), hm["origin"]
    corners = np.array([(0, 0), (1, 0), (1, 1), (0, 1)], float)
    xy = (
        np.concatenate(
            [np.column_stack([x0 + (c + corners[:, 0]) * b, y0 + (r + corners[:, 1]) * b]) for r, c in zip(rows, cols)]
        )
        if len(rows)
        else np.zeros((0, 2))
    )
    centres = np.column_stack([x0 + (cols + 0.5) * b, y0 + (rows + 0.5) * b])
    return xy, centres, dens[rows, cols]


def _write(stage: Usd.Stage, base: _Base, plan: FloorPlan, data: Mapping[str, Any]) -> None:
    root_path = base.root_path or "/Plan"
    top = stage.OverridePrim(root_path)
    if base.root_path is None:
        stage.SetDefaultPrim(top)
    else:
        stage.GetRootLayer().defaultPrim = Sdf.Path(root_path).name
    _attr(top, "asi:results:runs", _T.Int, int(data["runs"]))
    _attr(top, "asi:results:seed", _T.String, str(data["seed"]))
    _attr(top, "asi:results:variant", _T.String, str(data["variant"]))
    for key, s in {**data["rates"], **data["metrics"]}.items():
        if s["mean"] is not None:
            _attr(top, f"asi:results:{key}", _T.Double, float(s["mean"]))
            _attr(top, f"asi:results:{key}_ci95", _T.Double2, _ci(s["ci95"]))
    for key, value in data["times"].items():
        if value is not None:
            _attr(top, f"asi:results:{key}", _T.Double, float(value))
    _results_xform(stage, f"{root_path}/Results", base.root_xform)
    if plan.levels:
        _write_storeys(stage, base, plan, data, root_path)
    else:
        _write_floor(stage, base, data, root_path)
    for group, found, write in (
        ("Exits", base.exit_prims, _exit_attrs),
        ("HidingPlaces", base.hiding_prims, _hiding_attrs),
    ):
        for ident, values in data["exits" if group == "Exits" else "hiding_places"].items():
            prim = found.get(ident)
            if prim is None:  # no prim of the stage is this one: a prim of its own under Results
                prim = UsdGeom.Scope.Define(
                    stage, f"{root_path}/Results/{group}/{Tf.MakeValidIdentifier(ident)}"
                ).GetPrim()
                _attr(prim, "asi:id", _T.String, ident)
            else:
                prim = stage.OverridePrim(prim.GetPath())
            write(prim, values)


def _write_floor(stage: Usd.Stage, base: _Base, data: Mapping[str, Any], root_path: str) -> None:
    """Paths, harms and heat map of a one-storey plan, under the default prim's ``Results``."""
    unit = 1.0 / base.mpu
    UsdGeom.Scope.Define(stage, f"{root_path}/Results/Paths")
    for run in data["shooter_paths"]:
        if len(run["xy"]) >= 2:
            pts = base.to_stage(np.asarray(run["xy"]), LIFT["paths"])
            _path_curve(stage, f"{root_path}/Results/Paths/Run_{run['run_index']:04d}", pts, run, unit)
    harms = data["harms"]
    if harms["xy"]:
        pts = base.to_stage(np.asarray(harms["xy"]), LIFT["harms"])
        _harm_points(stage, f"{root_path}/Results/HarmPoints", pts, harms["t"], harms["run"], unit)
    xy, _, values = _cells(data["heatmap"])
    if len(values):
        pts = base.to_stage(xy, LIFT["heatmap"])
        _heat_map(stage, f"{root_path}/Results/HarmHeatMap", pts, values, float(values.max()), data["heatmap"])


def _write_storeys(stage: Usd.Stage, base: _Base, plan: FloorPlan, data: Mapping[str, Any], root_path: str) -> None:
    """A building: each storey's harms, heat map and outcomes on its prim; paths in 3-D through the stairs.

    The shooter's paths go under the default prim's ``Results`` as whole 3-D curves (a run may
    climb); harms and heat-map cells under ``<storey prim>/Results``; harms on a stair flight
    under ``Results/StairHarmPoints``, placed along the stair (:func:`asi_design.plan.sheet.on_building`).
    """
    unit = 1.0 / base.mpu
    UsdGeom.Scope.Define(stage, f"{root_path}/Results/Paths")
    for run in data["shooter_paths"]:
        if len(run["xy"]) >= 2:
            at = on_building(plan, run["xy"])
            pts = base.to_stage_3d(at.xy, at.z + LIFT["paths"])
            _path_curve(stage, f"{root_path}/Results/Paths/Run_{run['run_index']:04d}", pts, run, unit)
    harms = data["harms"]
    h_at = on_building(plan, harms["xy"]) if harms["xy"] else None
    t, runs = np.asarray(harms["t"], float), np.asarray(harms["run"], int)
    corners, centres, values = _cells(data["heatmap"])
    c_at = on_building(plan, centres).storey
    vmax = float(values.max()) if len(values) else 0.0
    by_storey = data.get("storeys", {})
    for i, (lv, prim) in enumerate(zip(plan.levels, base.storeys)):
        here = stage.OverridePrim(prim.GetPath())
        for key, value in by_storey.get(lv.id, {}).items():  # occupants per run; each outcome in % of them
            name = "occupants_per_run" if key == "occupants" else f"{key}_pct"
            _attr(here, f"asi:results:{name}", _T.Double, float(value))
        res = f"{prim.GetPath()}/Results"
        _results_xform(stage, res, _xform(prim))
        if h_at is not None and (sel := h_at.storey == i).any():
            pts = base.to_stage_3d(h_at.xy[sel], h_at.z[sel] + LIFT["harms"])
            _harm_points(stage, f"{res}/HarmPoints", pts, t[sel], runs[sel], unit)
        if (cell := c_at == i).any():
            xy = corners.reshape(-1, 4, 2)[cell].reshape(-1, 2) - np.asarray(lv.offset, float)
            pts = base.to_stage_3d(xy, np.full(len(xy), lv.elevation + LIFT["heatmap"]))
            _heat_map(stage, f"{res}/HarmHeatMap", pts, values[cell], vmax, data["heatmap"])
    if h_at is not None and (sel := h_at.storey == ON_FLIGHT).any():
        pts = base.to_stage_3d(h_at.xy[sel], h_at.z[sel] + LIFT["harms"])
        _harm_points(stage, f"{root_path}/Results/StairHarmPoints", pts, t[sel], runs[sel], unit)


def write_results_layer(path: str | Path, plan: FloorPlan, data: Mapping[str, Any]) -> Path:
    """Write ``data`` (:func:`asi_design.analysis.layer.layer_data`) as ``path``, a layer over ``plan``.

    Returns ``path``. The layer appears only when complete (and ``plan.usda`` beside it, when
    the plan is written out, before it).

    Raises:
        PlanFormatError: the plan's stage cannot be read or the layer cannot be written.
    """
    path = Path(path)
    src = Path(plan.source) if plan.source else None
    stage_in = open_stage(src) if src is not None and src.suffix.lower() in _USD and src.exists() else None
    if src is not None and stage_in is not None and _same_elements(stage_in, plan):
        # A copy of the input stage beside the layer, so that the report folder can be moved,
        # zipped or mailed and still open (a path out of the folder would not travel with it).
        base_path = _local_copy(src, stage_in, path.parent)
        sub = base_path.name
    else:
        base_path = path.parent / "plan.usda"
        with atomic_output(base_path) as tmp:  # elements are geometry already: written as walls and obstacles
            write_usd(plan.replace(elements=()), tmp)
        sub = base_path.name
    base = _Base(base_path, plan)
    with atomic_output(path) as tmp:
        stage = Usd.Stage.CreateNew(str(tmp))
        layer = stage.GetRootLayer()
        layer.subLayerPaths.append(Path(sub).as_posix())
        UsdGeom.SetStageMetersPerUnit(stage, base.mpu)
        UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y if base.up == "Y" else UsdGeom.Tokens.z)
        layer.customLayerData = {
            "asi_results": {
                "format": int(data["format"]),
                "variant": str(data["variant"]),
                "results_json": str(data["results_json"]),
                "plan": Path(sub).as_posix(),
                "sight_exposure_per_cell": "not recorded by the simulator",
            }
        }
        _write(stage, base, plan, data)
        if not layer.Save():
            raise PlanFormatError("cannot write the results layer", path=str(path))
    return path
