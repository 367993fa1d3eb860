"""The USD reader's own mesh and cut (asi_design.io._mesh) give trimesh's floats, bit for bit.

A plan must read to the same numbers with or without trimesh on the path: the raster, and so
every figure, depends on the exact section rings. Each case is checked against trimesh itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from asi_design.io._mesh import TriMesh, mesh_plane, unique_rows


def _box(x0, y0, x1, y1, z0=0.0, z1=3.0) -> tuple[np.ndarray, np.ndarray]:
    """A closed box as USD files have it: every face its own corners (duplicated vertices)."""
    t = trimesh.creation.box(bounds=[[x0, y0, z0], [x1, y1, z1]])
    tri = t.vertices[t.faces]
    return tri.reshape(-1, 3), np.arange(len(tri) * 3).reshape(-1, 3)


def _same(ours: TriMesh, theirs: trimesh.Trimesh) -> None:
    assert ours.vertices.tobytes() == np.asarray(theirs.vertices).tobytes()
    assert np.array_equal(ours.faces, theirs.faces)
    assert ours.bounds.tobytes() == theirs.bounds.tobytes()
    assert ours.triangles.tobytes() == np.asarray(theirs.triangles).tobytes()


def _rotation(deg: float, scale=(1.0, 1.0, 1.0), shift=(0.0, 0.0, 0.0)) -> np.ndarray:
    m = trimesh.transformations.rotation_matrix(math.radians(deg), [0, 0, 1])
    m[:3, :3] = m[:3, :3] @ np.diag(scale)
    m[:3, 3] = shift
    return m


@pytest.mark.parametrize(
    "matrix",
    [
        np.eye(4),
        _rotation(37.0, shift=(3.3, -7.1, 0.0)),
        _rotation(0.0, scale=(-1.0, 1.0, 1.0)),  # a mirror: faces reversed
        _rotation(90.0, scale=(0.01, 0.01, 0.01)),
        _rotation(1e-9),
    ],
)
def test_the_mesh_merges_and_transforms_as_trimesh(matrix):
    rng = np.random.default_rng(3)
    v, f = _box(0.0, 0.0, 6.4, 0.15)
    v = np.vstack([v, rng.normal(size=(4, 3))])  # unreferenced vertices are dropped by the merge
    ours, theirs = TriMesh(v, f), trimesh.Trimesh(v, f, process=True)
    _same(ours, theirs)
    ours.apply_transform(matrix)
    theirs.apply_transform(matrix)
    _same(ours, theirs)


def test_non_finite_vertices_drop_with_their_faces_as_in_trimesh():
    v, f = _box(1.0, 1.0, 2.0, 2.0)
    v = v.copy()
    v[5] = [np.inf, 0.0, 0.0]
    _same(TriMesh(v, f), trimesh.Trimesh(v, f, process=True))


@pytest.mark.parametrize("z", [1.2, 0.0, 3.0, 1.0])  # through, at the bottom face, at the top, at a vertex row
def test_the_cut_gives_trimeshs_segments_in_trimeshs_order(z):
    parts = [_box(0.0, 0.0, 10.0, 0.3), _box(9.7, 0.3, 10.0, 8.0), _box(2.0, 2.0, 3.0, 5.0, 1.0, 2.5)]
    v = np.vstack([p[0] for p in parts])
    f = np.vstack([p[1] + sum(len(q[0]) for q in parts[:k]) for k, p in enumerate(parts)])
    # a tilted panel whose corner sits on the plane (the one-vertex case)
    v = np.vstack([v, [[4.0, 4.0, z], [5.0, 4.0, z - 1.0], [4.5, 5.0, z + 1.0]]])
    f = np.vstack([f, [[len(v) - 3, len(v) - 2, len(v) - 1]]])
    ours, theirs = TriMesh(v, f), trimesh.Trimesh(v, f, process=True)
    got = mesh_plane(ours, z)
    want = trimesh.intersections.mesh_plane(theirs, plane_normal=[0, 0, 1], plane_origin=[0, 0, z])
    assert got.shape == want.shape and len(got) > 0
    assert got.tobytes() == np.asarray(want).tobytes()


def test_unique_rows_keeps_trimeshs_order_for_small_and_large_coordinates():
    rng = np.random.default_rng(0)
    for scale in (1.0, 500.0):  # small values pack into one integer in trimesh, large ones do not
        pts = np.round(rng.uniform(-scale, scale, size=(40, 3)), 3)
        pts = np.vstack([pts, pts[::3] + 1e-7])  # near-duplicates merge at 5 decimals
        ours = unique_rows(pts, digits=5)
        theirs = trimesh.grouping.unique_rows(pts, digits=5)
        assert np.array_equal(ours[0], theirs[0]) and np.array_equal(ours[1], theirs[1])


def test_reading_a_usd_plan_does_not_import_trimesh():
    import subprocess
    import sys
    from pathlib import Path

    office = Path(__file__).resolve().parents[2] / "layouts" / "office.usda"
    code = (
        "import sys; from asi_design.io import load_plan; load_plan(sys.argv[1]); "
        "print('trimesh' in sys.modules, 'networkx' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code, str(office)], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]
