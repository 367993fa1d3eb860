"""``--trajectories``: the PedPy export read back by PedPy itself, and runs without it storing nothing extra."""

from __future__ import annotations

import json
import sqlite3

import numpy as np
import pytest
import shapely

from asi_design.runs.store import RunStore
from asi_design.sim import SimConfig

pedpy = pytest.importorskip("pedpy", reason="pedpy is a test extra: pip install -e '.[test]'")

ARGS = ("--shooter", "greedy", "--runs", 4, "--seed", 3, "--quiet")


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """The same evaluation with and without --trajectories 2 (module-wide: one simulation each)."""
    from asi_design.cli import main
    from tests.conftest import SMALL_PLAN_YAML

    root = tmp_path_factory.mktemp("traj")
    plan = root / "small.yaml"
    plan.write_text(_crowded(SMALL_PLAN_YAML), encoding="utf-8")
    assert main(["evaluate", str(plan), *map(str, ARGS), "--trajectories", "2", "--out", str(root / "with")]) == 0
    assert main(["evaluate", str(plan), *map(str, ARGS), "--out", str(root / "without")]) == 0
    return root


def _crowded(text: str) -> str:
    """The small box with 40 occupants instead of 10: enough walking for speeds and densities."""
    assert "occupants: {count: 10}" in text
    return text.replace("occupants: {count: 10}", "occupants: {count: 40}")


def _records(folder):
    with RunStore(folder / "runs.sqlite", create=False) as store:
        return {r["run_index"]: r["record"] for r in store.runs("small")}, store.trajectories("small")


def test_pedpy_reads_the_export_and_its_speeds_and_densities_hold(reports):
    out = reports / "with" / "trajectories"
    index = json.loads((out / "trajectories.json").read_text())
    assert index["frame_rate"] == 2.0 and [r["run_index"] for r in index["runs"]] == [0, 1]
    assert sorted(p.name for p in out.iterdir()) == [
        "run_0000.txt",
        "run_0001.txt",
        "trajectories.json",
        "walkable_area.wkt",
    ]
    records, trajs = _records(reports / "with")
    area = pedpy.WalkableArea((out / "walkable_area.wkt").read_text())
    assert area.polygon.area == pytest.approx(index["walkable_area_m2"], rel=1e-6)
    for run in index["runs"]:
        k = run["run_index"]
        data = pedpy.load_trajectory_from_txt(trajectory_file=out / run["file"])
        rec, t = records[k], trajs[k]
        assert data.frame_rate == 2.0
        assert data.data.id.nunique() == rec["occupants"] == run["ids"]  # everyone starts inside
        assert len(data.data) == run["rows"] == int((t.state == 0).sum())
        assert data.data.frame.max() <= t.frames - 1
        # every position on the walkable floor (cell centres: within half a 0.25 m cell of it)
        assert shapely.within(data.data.point, area.polygon.buffer(0.125)).all()
        speed = pedpy.compute_individual_speed(
            traj_data=data, frame_step=1, speed_calculation=pedpy.SpeedCalculation.BORDER_EXCLUDE
        )
        moving = speed.speed[speed.speed > 0.1]
        assert len(moving) > 20 and 0.5 <= moving.median() <= 2.0 and moving.max() <= 2.0
        # the classic density of the floor, frame 0: all the run's occupants over the box's area
        x0, y0, x1, y1 = area.polygon.bounds
        box = pedpy.MeasurementArea([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
        density = pedpy.compute_classic_density(traj_data=data, measurement_area=box)
        assert density.density.iloc[0] == pytest.approx(rec["occupants"] / box.area)
        inside = (t.state == 0).sum(axis=1)  # and at every frame someone is inside, the count PedPy sees
        seen = density.density.to_numpy() * box.area
        assert np.allclose(seen, inside[density.index.to_numpy()])
        assert seen[-1] < seen[0]  # people left
        # PedPy's density profile on a 1 m grid over the walkable area: per frame it adds up to those inside
        profiles = pedpy.compute_density_profile(
            data=data.data, walkable_area=area, grid_size=1.0, density_method=pedpy.DensityMethod.CLASSIC
        )
        frames = np.unique(data.data.frame.to_numpy())
        assert len(profiles) == len(frames)
        assert np.allclose([p.sum() * 1.0**2 for p in profiles], inside[frames])
        assert 0 < max(p.max() for p in profiles) <= SimConfig().jam_density  # people per m2: never past a jam


def test_without_trajectories_nothing_extra_is_stored(reports):
    with_, without = reports / "with", reports / "without"
    assert not (without / "trajectories").exists()
    db = sqlite3.connect(without / "runs.sqlite")
    assert db.execute("SELECT COUNT(*) FROM trajectory").fetchone() == (0,)
    db.close()
    assert (with_ / "runs.csv").read_bytes() == (without / "runs.csv").read_bytes()  # the same numbers
    a, b = (json.loads((d / "results.json").read_text()) for d in (with_, without))
    assert a.pop("trajectories") == {"small": "trajectories/trajectories.json"} and "trajectories" not in b
    a.pop("command"), b.pop("command")
    assert a == b
    # the replay's typical and worst runs carry occupants all the same (simulated again for the report)
    assert "whatever `--trajectories` says" in (without / "report.md").read_text()


def test_a_stored_batch_adds_trajectories_when_asked_again(reports, run_cli):
    from tests.conftest import SMALL_PLAN_YAML

    plan = reports / "again.yaml"
    plan.write_text(_crowded(SMALL_PLAN_YAML), encoding="utf-8")
    out = reports / "again"
    assert run_cli("evaluate", plan, *ARGS, "--out", out).code == 0
    res = run_cli("evaluate", plan, *ARGS[:-1], "--trajectories", 2, "--out", out, "--json")
    assert res.code == 0, res.err
    assert json.loads(res.out)["new_runs"] == 0  # the runs were there; only their occupants were simulated again
    with RunStore(out / "runs.sqlite", create=False) as store:
        again = store.trajectories("again")
    _, first = _records(reports / "with")
    assert sorted(again) == [0, 1]
    assert all(np.array_equal(again[k].x, first[k].x) and np.array_equal(again[k].state, first[k].state) for k in again)
    assert (out / "trajectories" / "run_0001.txt").exists()


def test_compare_exports_each_design_and_bad_counts_are_refused(tmp_path, run_cli):
    from tests.conftest import SMALL_PLAN_YAML

    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text(SMALL_PLAN_YAML, encoding="utf-8")
    b.write_text(SMALL_PLAN_YAML.replace("name: Small box", "name: Small box b"), encoding="utf-8")
    out = tmp_path / "cmp"
    res = run_cli("compare", a, b, "--shooter", "greedy", "--runs", 3, "--trajectories", 1, "--out", out, "--quiet")
    assert res.code == 0, res.err
    where = json.loads((out / "results.json").read_text())["trajectories"]
    assert where == {"a": "variants/a/trajectories/trajectories.json", "b": "variants/b/trajectories/trajectories.json"}
    for rel in where.values():
        index = json.loads((out / rel).read_text())
        assert [r["run_index"] for r in index["runs"]] == [0]
        assert pedpy.load_trajectory_from_txt(trajectory_file=(out / rel).parent / "run_0000.txt").frame_rate == 2.0
    for bad in ("-1", "1001", "x"):
        res = run_cli("evaluate", a, "--trajectories", bad, "--out", tmp_path / "bad")
        assert res.code == 2 and "--trajectories" in res.err and "Traceback" not in res.err
    assert not (tmp_path / "bad").exists()
