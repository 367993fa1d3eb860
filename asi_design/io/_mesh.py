"""A triangle mesh and its horizontal cut, computed as trimesh computes them, without trimesh.

Reading a plan from USD cuts every wall mesh at a height. trimesh did that, but importing it
costs 0.25-0.45 s (it brings scipy.spatial and networkx with it), more than the reading itself
on the reference office. :class:`TriMesh` holds what the reader uses of a ``trimesh.Trimesh``
(``vertices``, ``faces``, ``bounds``, ``triangles``, ``apply_transform``) and
:func:`mesh_plane` is ``trimesh.intersections.mesh_plane`` for such meshes: the same vertex
merge (8 decimals, first occurrence first), the same transform arithmetic, the same segment
cases, in the same order, so a plan reads to the same floats either way
(``tests/io/test_mesh.py`` compares them with trimesh's on every kind of mesh the tests make).
trimesh stays for what it alone does here: USD's implicit shapes (cubes, spheres, ...),
sections that are not simple loops, IFC and writing.
"""

from __future__ import annotations

import numpy as np

__all__ = ["TriMesh", "mesh_plane", "to_trimesh", "unique_rows"]

_MERGE_DIGITS = 8  # trimesh's tol.merge = 1e-8
_MERGE = 1e-8
_ZERO = float(np.finfo(np.float64).resolution * 100)  # trimesh's tol.zero
_I4 = np.eye(4)
_I3 = np.eye(3)


class TriMesh:
    """Vertices ``(n, 3)`` float64 and faces ``(m, 3)`` int64, processed as ``trimesh.Trimesh(..., process=True)``.

    Processing drops non-finite vertices (and the faces that use them), then merges vertices
    equal to 8 decimals, keeping each group's first vertex, in order of first use.
    """

    def __init__(self, vertices, faces, *, process: bool = True):
        self.vertices = np.asarray(vertices, dtype=np.float64, order="C").reshape(-1, 3)
        self.faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        if process and len(self.vertices) and len(self.faces):
            self._remove_infinite()
            self._merge_vertices()

    def _remove_infinite(self) -> None:
        keep = np.asarray(np.isfinite(self.vertices).all(axis=1))
        if keep.all():
            return
        self.faces = self.faces[keep[self.faces].all(axis=1)]
        inverse = np.zeros(len(self.vertices), dtype=np.int64)
        inverse[keep] = np.arange(keep.sum())
        self.faces = inverse[self.faces.reshape(-1)].reshape((-1, 3))
        self.vertices = self.vertices[keep]

    def _merge_vertices(self) -> None:
        if not len(self.vertices) or not len(self.faces):
            return
        referenced = self._referenced()
        stacked = (self.vertices * (10**_MERGE_DIGITS)).round().astype(np.int64)
        u, i = _unique_ordered_rows(stacked[referenced])
        inverse = np.zeros(len(self.vertices), dtype=np.int64)
        inverse[referenced] = i
        mask = np.nonzero(referenced)[0][u]
        self.faces = inverse[self.faces.reshape(-1)].reshape((-1, 3))
        self.vertices = self.vertices[mask]

    def _referenced(self) -> np.ndarray:
        referenced = np.zeros(len(self.vertices), dtype=bool)
        referenced[self.faces] = True
        return referenced

    @property
    def bounds(self) -> np.ndarray | None:
        """``(2, 3)`` min and max of the vertices the faces use, or None."""
        used = self.vertices[self._referenced()]
        if len(used) == 0:
            return None
        return np.array([used.min(axis=0), used.max(axis=0)])

    @property
    def triangles(self) -> np.ndarray:
        """``(m, 3, 3)`` the faces' corner points."""
        return self.vertices[self.faces]

    def apply_transform(self, matrix) -> TriMesh:
        """Transform in place by a homogeneous ``(4, 4)`` matrix (faces reversed where it mirrors)."""
        matrix = np.asarray(matrix, order="C", dtype=np.float64)
        if matrix.shape != (4, 4):
            raise ValueError("Transformation matrix must be (4, 4)!")
        if _allclose(matrix, _I4, 1e-8):
            return self
        new = _transform_points(self.vertices, matrix)
        rotates = not _allclose(matrix[:3, :3], _I3, 1e-6)
        if rotates and bool(np.linalg.det(matrix[:3, :3]) < 0.0):
            self.faces = np.ascontiguousarray(np.fliplr(self.faces))
        self.vertices = new
        return self


def to_trimesh(mesh):
    """A ``trimesh.Trimesh`` of the same vertices and faces (``mesh`` itself if it is one)."""
    import trimesh

    if isinstance(mesh, trimesh.Trimesh):
        return mesh
    return trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)


def _allclose(a: np.ndarray, b: np.ndarray, atol: float) -> bool:
    return bool(float(np.ptp(a - b)) < atol)  # trimesh.util.allclose: the spread of the difference


def _transform_points(points: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    if len(points) == 0:
        return points.copy()
    if np.abs(matrix - _I4).max() < 1e-8:
        return np.ascontiguousarray(points.copy())
    stack = np.column_stack((points, np.ones(len(points))))
    return np.dot(matrix, stack.T).T[:, :3]


def _unique_ordered_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of each distinct row's first occurrence, in order of occurrence, and each row's group."""
    hashed = _hashable_rows(rows)
    _, index, inverse = np.unique(hashed, return_index=True, return_inverse=True)
    order = index.argsort()
    return index[order], order.argsort()[inverse]


def unique_rows(data: np.ndarray, *, digits: int) -> tuple[np.ndarray, np.ndarray]:
    """``trimesh.grouping.unique_rows(data, digits)``: first occurrences in trimesh's (hash) order, and the inverse."""
    as_int = np.round((np.asarray(data, np.float64) * 10**digits) - 1e-6).astype(np.int64)
    return np.unique(_hashable_rows(as_int), return_index=True, return_inverse=True)[1:]


def _hashable_rows(as_int: np.ndarray) -> np.ndarray:
    """trimesh's ``hashable_rows`` of integer rows: packed into one uint64 when small, else raw bytes."""
    if len(as_int) == 0:
        return np.array([], dtype=np.uint64)
    if as_int.shape[1] <= 4:
        precision = int(np.floor(64 / as_int.shape[1]))
        threshold = (2 ** (precision - 1)) - 1
        if as_int.max() < threshold and as_int.min() > -threshold:
            hashed = np.zeros(len(as_int), dtype=np.uint64)
            packed = (as_int.T + (threshold + 1)).astype(np.uint64)
            for offset, column in enumerate(packed):
                np.bitwise_xor(hashed, column << np.uint64(offset * precision), out=hashed)
            return hashed
    dtype = np.dtype((np.void, as_int.dtype.itemsize * as_int.shape[1]))
    return np.ascontiguousarray(as_int).view(dtype).reshape(-1)


def mesh_plane(mesh, z: float) -> np.ndarray:
    """``trimesh.intersections.mesh_plane`` with the plane ``z`` (normal +z): segments ``(k, 2, 3)``.

    Faces crossing the plane give one segment each, in trimesh's order: those with one corner on
    one side and two on the other, then those with a corner on the plane, then those with an
    edge on it (and the third corner above: a face lying in the plane gives none).
    """
    normal = np.array([0.0, 0.0, 1.0])
    origin = np.array([0.0, 0.0, float(z)])
    vertices, faces = mesh.vertices, mesh.faces
    dots = np.dot(vertices - origin, normal)
    signs = np.zeros(len(vertices), dtype=np.int8)
    signs[dots < -_MERGE] = -1
    signs[dots > _MERGE] = 1
    signs = signs[faces]
    ordered = np.sort(signs, axis=1)
    coded = np.zeros(len(ordered), dtype=np.int8) + 14
    for i in range(3):
        coded += ordered[:, i] << 3 - i
    basic, on_vertex, on_edge = np.isin(coded, (4, 12)), coded == 8, coded == 16
    return np.vstack(
        [
            _basic(signs[basic], faces[basic], vertices, origin, normal),
            _on_vertex(signs[on_vertex], faces[on_vertex], vertices, origin, normal),
            vertices[faces[on_edge][signs[on_edge] == 0].reshape((-1, 2))],
        ]
    )


def _basic(signs, faces, vertices, origin, normal) -> np.ndarray:
    single = np.zeros_like(signs, dtype=bool)
    for value in (-1, 1):  # the corner alone on its side
        test = np.equal(signs, value)
        ok = test.sum(axis=1) == 1
        single[ok] = test[ok]
    edges = np.column_stack(
        (faces[single], faces[np.roll(single, 1, axis=1)], faces[single], faces[np.roll(single, 2, axis=1)])
    ).reshape((-1, 2))
    points, valid = _plane_lines(origin, normal, vertices[edges.T])
    if not valid.all():  # trimesh asserts this; an edge along the plane here means broken input
        raise ValueError("a face crosses the cut plane along an edge that lies in it")
    return points.reshape((-1, 2, 3))


def _on_vertex(signs, faces, vertices, origin, normal) -> np.ndarray:
    on = faces[signs == 0]
    through = faces[signs != 0].reshape((-1, 2))
    points, valid = _plane_lines(origin, normal, vertices[through.T])
    return np.column_stack((vertices[on[valid]], points)).reshape((-1, 2, 3))


def _plane_lines(origin, normal, endpoints) -> tuple[np.ndarray, np.ndarray]:
    """``trimesh.intersections.plane_lines(..., line_segments=False)``: where each line meets the plane."""
    direction = _unitize(endpoints[1] - endpoints[0])
    t = np.dot(normal, (origin - endpoints[0]).T)
    b = np.dot(normal, direction.T)
    valid = np.abs(b) > _ZERO
    d = np.divide(t[valid], b[valid])
    return endpoints[0][valid] + np.reshape(d, (-1, 1)) * direction[valid], valid


def _unitize(vectors: np.ndarray) -> np.ndarray:
    norm = np.sqrt(np.dot(vectors * vectors, [1.0] * vectors.shape[1]))
    valid = norm > _ZERO
    norm[valid] **= -1
    return vectors * norm.reshape((-1, 1))
