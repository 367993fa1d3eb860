"""The USD reader's wall sections: rings chained from the cut segments equal trimesh's section loops."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely
import trimesh

from asi_design.io import _usd_assemble as assemble
from asi_design.io._usd_read import CUT_HEIGHT, StageReader, collect, open_stage

ROOT = Path(__file__).resolve().parents[2]


def _office_wall_meshes():
    path = ROOT / "layouts" / "office.usda"
    features, _ = collect(StageReader(open_stage(path), path))
    return [m for f in features if "wall" in f.tag.role for m in f.meshes]


def _same_rings(a, b) -> bool:
    """Same loops: equal as areas and made of the same vertices (start and direction may differ)."""
    key = lambda p: (round(p.area, 9), tuple(sorted(map(tuple, np.round(p.exterior.coords[:-1], 9)))))
    return sorted(map(key, a)) == sorted(map(key, b))


def test_office_wall_sections_chain_to_trimesh_loops():
    meshes = _office_wall_meshes()
    assert len(meshes) == 80
    z = min(float(m.bounds[0, 2]) for m in meshes) + CUT_HEIGHT
    for m in meshes:
        segments = trimesh.intersections.mesh_plane(m, plane_normal=[0, 0, 1], plane_origin=[0, 0, z])
        rings = assemble._section_rings(segments)
        assert rings is not None and len(rings) >= 1
        assert _same_rings(rings, assemble._path_rings(m, z))


def test_nested_and_crossing_cuts():
    ring = trimesh.creation.extrude_polygon(shapely.box(0, 0, 10, 8).difference(shapely.box(2, 2, 8, 6)), 3.0)
    segments = trimesh.intersections.mesh_plane(ring, plane_normal=[0, 0, 1], plane_origin=[0, 0, 1.0])
    rings = assemble._section_rings(segments)
    assert len(rings) == 2 and _same_rings(rings, assemble._path_rings(ring, 1.0))
    assert assemble.section(ring, 1.0).area == 80 - 24  # even-odd: the hole is not material
    # two boxes sharing a side, one mesh: four segments meet at two points. The rings decline, and
    # the section is the one trimesh's path gives, as before (6 m2, not 8: a known weakness of
    # that path for non-manifold cuts, kept as it was)
    pair = trimesh.util.concatenate(
        [
            trimesh.creation.box(extents=[2, 2, 3]).apply_translation([1, 1, 1.5]),
            trimesh.creation.box(extents=[2, 2, 3]).apply_translation([3, 1, 1.5]),
        ]
    )
    segments = trimesh.intersections.mesh_plane(pair, plane_normal=[0, 0, 1], plane_origin=[0, 0, 1.0])
    assert assemble._section_rings(segments) is None
    planar, _ = pair.section(plane_origin=[0, 0, 1.0], plane_normal=[0, 0, 1]).to_2D(
        to_2D=np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -1.0], [0, 0, 0, 1]], float)
    )
    loops = [shapely.make_valid(p) for p in planar.polygons_closed if p is not None and p.area > 1e-9]
    old = loops[0]
    for p in loops[1:]:
        old = old.symmetric_difference(p, grid_size=1e-6)
    assert shapely.equals(assemble.section(pair, 1.0), old) and abs(old.area - 6.0) < 1e-9
    assert assemble.section(pair, 5.0) is None  # above the mesh
