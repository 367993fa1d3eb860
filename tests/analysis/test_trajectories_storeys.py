"""A building's trajectories for PedPy: one file per storey, in the building's coordinates, z its elevation."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pedpy = pytest.importorskip("pedpy")
shapely = pytest.importorskip("shapely")

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "three_storey_office.yaml"


@pytest.fixture(scope="module")
def export(tmp_path_factory):
    from asi_design.cli import main

    out = tmp_path_factory.mktemp("evt") / "r"
    argv = ["evaluate", str(EXAMPLE), "--runs", "3", "--trajectories", "2", "--shooter", "none", "--out", str(out)]
    assert main([*argv, "--quiet"]) == 0
    return out / "trajectories"


def test_each_storey_has_its_file_its_walkable_area_and_its_elevation(export):
    index = json.loads((export / "trajectories.json").read_text())
    assert sorted(index["storey_walkable_areas"]) == ["0", "1", "2"]
    run = index["runs"][0]
    assert [run["storeys"][k]["z_m"] for k in ("0", "1", "2")] == [0.0, 3.5, 7.0]
    for k, z in (("0", 0.0), ("1", 3.5), ("2", 7.0)):
        traj = pedpy.load_trajectory_from_txt(trajectory_file=export / run["storeys"][k]["file"])
        area = pedpy.WalkableArea((export / index["storey_walkable_areas"][k]).read_text())
        df = traj.data
        assert len(df) == run["storeys"][k]["rows"] > 0
        # every row in the storey's own floor (building coordinates: 0..30 x 0..20), at its height
        pts = shapely.points(df["x"].to_numpy(), df["y"].to_numpy())
        assert shapely.covered_by(pts, area.polygon.buffer(0.3)).mean() > 0.99
        assert (df["x"].between(0, 30)).all() and (df["y"].between(0, 20)).all()
        text = (export / run["storeys"][k]["file"]).read_text().splitlines()
        assert {line.split()[-1] for line in text if not line.startswith("#")} == {f"{z:.3f}"}
        # the first frame holds exactly the storey's own 100 occupants
        assert df[df["frame"] == 0]["id"].nunique() == 100
    for k, first in (("0", 0), ("1", 100), ("2", 200)):  # slots start storey by storey, the lowest first
        df = pedpy.load_trajectory_from_txt(trajectory_file=export / run["storeys"][k]["file"]).data
        assert sorted(set(df[df["frame"] == 0]["id"])) == list(range(first, first + 100))
    ground = pedpy.load_trajectory_from_txt(trajectory_file=export / run["storeys"]["0"]["file"]).data
    assert ground["id"].max() >= 200  # storey 2's people come down through the ground floor
