"""IFC geometry for the IFC reader: ifcopenshell shapes -> trimesh -> horizontal sections.

Walls are triangulated *without* their openings subtracted: a cut at 1.2 m passes through most
windows, and a wall with holes at every window would leave the exterior ring open. Doors and
exits are added back later as openings (a point and a width), which is what :class:`FloorPlan`
wants anyway.
"""

from __future__ import annotations

import contextlib
import faulthandler
import os
import signal
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import ifcopenshell
import ifcopenshell.geom
import numpy as np
import shapely
import trimesh
from shapely.geometry import MultiPoint, MultiPolygon, Polygon

from asi_design.core.errors import GeometryError, PlanFormatError

__all__ = ["SNAP", "Shape", "door_box", "footprint", "polygons", "section", "shapes"]

_MIN_AREA = 1e-4  # m2; section slivers below this are triangulation noise
SNAP = 1e-6  # m; the grid :func:`section` may snap cut segments' ends to before joining them into loops
FAR_M = 1e7  # m from the origin: beyond that no building stands, even in map coordinates (UTM is < 1e7)


@dataclass(frozen=True)
class Shape:
    """One element's world-coordinate mesh in metres, with its vertical extent."""

    mesh: trimesh.Trimesh
    zmin: float
    zmax: float

    def crosses(self, z: float) -> bool:
        return self.zmin < z < self.zmax


def shapes(model: ifcopenshell.file, elements: list) -> dict[int, Shape]:
    """Triangulate ``elements`` (world coordinates, metres); element id -> :class:`Shape`.

    Elements without a body (an IfcCurtainWall made only of plates) are simply missing; the
    caller asks for their parts instead. The triangulation runs in a forked child process where
    the platform has ``fork``: ifcopenshell's geometry kernel dies with a segmentation fault on
    some malformed entity data, and that must end in a one-line error, not take the command
    with it. The child hands back plain arrays (``.npz``, read without pickle).
    """
    if not elements:
        return {}
    raw = _triangulate_isolated(model, elements) if hasattr(os, "fork") else _triangulate(model, elements)
    out: dict[int, Shape] = {}
    for key, (verts, faces) in raw.items():
        if len(verts) and len(faces):
            mesh = trimesh.Trimesh(verts, faces, process=True)
            out[key] = Shape(mesh, float(verts[:, 2].min()), float(verts[:, 2].max()))
    return out


def _triangulate(model: ifcopenshell.file, elements: list) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Element id -> (vertices ``(n, 3)`` metres, triangles ``(m, 3)``), straight from ifcopenshell."""
    settings = ifcopenshell.geom.settings()
    settings.set("use-world-coords", True)
    settings.set("disable-opening-subtractions", True)
    threads = max(1, min(4, os.cpu_count() or 1))
    it = ifcopenshell.geom.iterator(settings, model, threads, include=list(elements))
    out: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    if not it.initialize():
        return out
    while True:
        shape = it.get()
        verts = np.asarray(shape.geometry.verts, dtype=float).reshape(-1, 3)
        faces = np.asarray(shape.geometry.faces, dtype=np.int64).reshape(-1, 3)
        if len(verts) and not (np.isfinite(verts).all() and np.abs(verts).max() < FAR_M):
            el = model.by_id(shape.id)
            where = f"{el.is_a()} {el.Name or el.GlobalId!r}"
            far = (
                "not finite numbers (nan or inf)"
                if not np.isfinite(verts).all()
                else f"{np.abs(verts).max():.3g} m from the origin"
            )
            raise GeometryError(
                f"{where} has coordinates {far}; expected a building (a broken placement, or wrong units?)"
            )
        out[int(shape.id)] = (verts, faces)
        if not it.next():
            break
    return out


_CHILD_SECONDS = 600  # the largest storeys triangulate in seconds; a child still busy after this hangs


def _triangulate_isolated(model: ifcopenshell.file, elements: list) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """:func:`_triangulate` in a forked child; its crash or hang becomes a :class:`PlanFormatError`."""
    with tempfile.TemporaryDirectory(prefix="asi-ifc-") as tmp:
        arrays, problem = Path(tmp) / "shapes.npz", Path(tmp) / "problem.txt"
        pid = os.fork()
        if pid == 0:  # the child: triangulate, write, leave without running the parent's exit handlers
            code = 0
            try:
                faulthandler.disable()  # a crash here is reported by the parent, in one line
                quiet = os.open(os.devnull, os.O_WRONLY)
                os.dup2(quiet, 1)
                os.dup2(quiet, 2)
                raw = _triangulate(model, elements)
                named: dict[str, Any] = {f"v{k}": v for k, (v, _) in raw.items()}
                named.update({f"f{k}": f for k, (_, f) in raw.items()})
                np.savez(arrays, **named)
            except GeometryError as exc:
                problem.write_text(exc.message, encoding="utf-8")
                code = 3
            except BaseException as exc:
                problem.write_text(" ".join(str(exc).split()) or type(exc).__name__, encoding="utf-8")
                code = 4
            os._exit(code)
        status = _wait(pid)
        if os.WIFSIGNALED(status):
            raise PlanFormatError(
                f"not a readable IFC file: ifcopenshell's geometry kernel crashed on it "
                f"(signal {os.WTERMSIG(status)}); the model's geometry is malformed"
            )
        code = os.WEXITSTATUS(status)
        if code == 3:
            raise GeometryError(problem.read_text(encoding="utf-8"))
        if code:
            text = problem.read_text(encoding="utf-8") if problem.exists() else f"exit status {code}"
            raise PlanFormatError(f"not a readable IFC file: its geometry could not be computed ({text})")
        with np.load(arrays, allow_pickle=False) as data:
            ids = sorted({int(k[1:]) for k in data.files})
            return {k: (data[f"v{k}"], data[f"f{k}"]) for k in ids}


def _wait(pid: int) -> int:
    """The child's wait status; a child past :data:`_CHILD_SECONDS` (or an interrupt) is killed first."""
    deadline = time.monotonic() + _CHILD_SECONDS
    try:
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                return status
            if time.monotonic() > deadline:
                raise PlanFormatError(f"not a readable IFC file: its geometry took over {_CHILD_SECONDS} s")
            time.sleep(0.002)
    except BaseException:
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        raise


def polygons(g) -> list[Polygon]:
    """The non-empty polygons in any shapely geometry."""
    if g is None or g.is_empty:
        return []
    if isinstance(g, Polygon):
        return [g] if g.area > _MIN_AREA else []
    return [p for part in getattr(g, "geoms", ()) for p in polygons(part)]


def section(shape: Shape, z: float, *, snap: float = 0.0) -> Polygon | MultiPolygon | None:
    """The horizontal cut of ``shape`` at height ``z``; its footprint if the mesh is not closed.

    Returns ``None`` when the element does not reach ``z`` (a wall of the storey that belongs to
    the floor above in all but name, as Revit exports sometimes do). ``snap`` (metres, e.g.
    :data:`SNAP`) snaps the cut segments' ends to a grid before they are joined into loops: two
    triangles' cuts through one edge end a few 1e-15 m apart, and a loop left open by that
    encloses nothing (a room's outline round its columns came out as the columns alone). Spaces
    are cut with it; walls without, as they always were (with it, FZK-Haus's interior walls move
    by up to 0.125 m, which would change every sample's fingerprint: a change for its own issue).
    """
    if not shape.crosses(z):
        return None
    try:
        segments = trimesh.intersections.mesh_plane(
            shape.mesh, plane_normal=[0.0, 0.0, 1.0], plane_origin=[0.0, 0.0, z]
        )
    except (AssertionError, ValueError, IndexError):  # a degenerate mesh trimesh cannot cut
        segments = np.zeros((0, 2, 3))
    geom = _even_odd(segments[:, :, :2], snap) if len(segments) else None
    if geom is None or geom.area <= _MIN_AREA:
        geom = footprint(shape)  # open or self-touching meshes: fall back to the plan projection
    parts = polygons(geom)
    if not parts:
        return None
    return parts[0] if len(parts) == 1 else MultiPolygon(parts)


def _even_odd(segments: np.ndarray, snap: float = 0.0) -> Polygon | MultiPolygon | None:
    """Assemble cut segments into regions: a face is solid when an odd number of loops enclose it.

    Done with shapely rather than ``trimesh.path`` (whose nesting needs rtree, not installed);
    ``snap``: see :func:`section`.
    """
    lines = shapely.linestrings(segments)
    noded = shapely.union_all(shapely.set_precision(lines, snap) if snap > 0 else lines)
    faces = [f for f in geo_parts(shapely.polygonize(geo_parts(noded))) if f.area > _MIN_AREA]
    if not faces:
        return None
    shells = [Polygon(f.exterior) for f in faces]
    solid = []
    for f in faces:
        probe = f.representative_point()
        if sum(1 for sh in shells if sh.contains(probe)) % 2 == 1:
            solid.append(f)
    return shapely.union_all(solid) if solid else None


def geo_parts(g) -> list:
    """The parts of a (multi-part or collection) geometry as a flat list."""
    if g is None or g.is_empty:
        return []
    return list(g.geoms) if hasattr(g, "geoms") else [g]


def footprint(shape: Shape) -> Polygon | MultiPolygon | None:
    """The plan projection of a mesh: the union of its non-vertical triangles."""
    tris = shape.mesh.triangles[:, :, :2]
    ax, ay = tris[:, 1, 0] - tris[:, 0, 0], tris[:, 1, 1] - tris[:, 0, 1]
    bx, by = tris[:, 2, 0] - tris[:, 0, 0], tris[:, 2, 1] - tris[:, 0, 1]
    keep = np.abs(ax * by - ay * bx) > 1e-8
    if not keep.any():
        return None
    polys = shapely.polygons(tris[keep])
    return shapely.union_all(polys).buffer(0)


def door_box(shape: Shape, z: float) -> tuple[tuple[float, float], float, float, tuple[float, float]]:
    """Centre, long side, short side and long-side direction of a door's plan rectangle.

    Uses the vertices below the head of the door (``z`` is the cut height), so a transom or a
    canopy far above does not widen it.
    """
    v = shape.mesh.vertices
    xy = v[v[:, 2] <= max(z, shape.zmin + 1e-6) + 1.0][:, :2]
    if len(xy) < 3:
        xy = v[:, :2]
    rect = MultiPoint([tuple(p) for p in xy]).minimum_rotated_rectangle
    if not isinstance(rect, Polygon):  # all points collinear: a door drawn as a single panel line
        rect = rect.buffer(0.05, cap_style="flat")
    c = list(rect.exterior.coords)
    e1 = np.subtract(c[1], c[0])
    e2 = np.subtract(c[2], c[1])
    l1, l2 = float(np.hypot(*e1)), float(np.hypot(*e2))
    long_v, long_l, short_l = (e1, l1, l2) if l1 >= l2 else (e2, l2, l1)
    ux, uy = (float(x) for x in long_v / max(long_l, 1e-9))
    centre = rect.centroid
    return (float(centre.x), float(centre.y)), long_l, short_l, (ux, uy)
