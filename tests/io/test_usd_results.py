"""``results.usda``: opened with pxr, every prim and value checked against results.json and the run store.

The layer goes over the plan it simulated: a YAML plan is converted to ``plan.usda`` beside
it, a USD plan (here a Y-up centimetre stage from another tool, its default prim moved) is
sublayered as it is, and the results land where that stage's own geometry is.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSemantics

from asi_design.io.registry import load_plan
from asi_design.runs.store import RunStore
from asi_design.sim.records import EpisodeRecord
from tests.io.test_usd_plan import _build

ROOT = Path(__file__).resolve().parents[2]
_RATES = ("evacuation_rate", "harm_rate", "sheltered_rate", "in_building_rate")


def _records(out: Path, variant: str) -> list[EpisodeRecord]:
    with RunStore(out / "runs.sqlite", create=False) as store:
        return [EpisodeRecord.from_dict(r["record"]) for r in store.runs(variant)]


def _to_plan(stage: Usd.Stage, prim: Usd.Prim, points) -> np.ndarray:
    """A prim's points in plan metres, z-up (world transform, then units and axis as the reader does)."""
    m = np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(Usd.TimeCode.Default()), float)
    p = np.column_stack([np.asarray(points, float), np.ones(len(points))]) @ m  # USD: row vectors
    p = p[:, :3] * UsdGeom.GetStageMetersPerUnit(stage)
    if UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y:
        p = np.column_stack([p[:, 0], -p[:, 2], p[:, 1]])
    return p


def _segment_distance(q: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Distance of each point of ``q`` to the polyline ``path``."""
    a, b = path[:-1], path[1:]
    d = b - a
    ll = np.maximum((d * d).sum(1), 1e-12)
    t = np.clip(((q[:, None, :] - a[None]) * d[None]).sum(2) / ll[None], 0, 1)
    return np.linalg.norm(a[None] + t[..., None] * d[None] - q[:, None, :], axis=2).min(1)


def _check_layer(out: Path, layer: Path, variant: dict, records: list[EpisodeRecord], plan_prims: dict) -> Usd.Stage:
    """Every prim and value of ``layer`` against ``variant`` (its results.json entry) and ``records``."""
    stage = Usd.Stage.Open(str(layer))
    root = stage.GetDefaultPrim()
    for key in _RATES + ("exposure_s",):
        m = variant["metrics"][key]
        assert root.GetAttribute(f"asi:results:{key}").Get() == pytest.approx(m["mean"], rel=1e-12), key
        assert tuple(root.GetAttribute(f"asi:results:{key}_ci95").Get()) == pytest.approx(m["ci95"], rel=1e-12), key
    assert root.GetAttribute("asi:results:runs").Get() == variant["runs"] == len(records)
    assert root.GetAttribute("asi:results:seed").Get() == str(variant["seed"])
    assert root.GetAttribute("asi:results:duration_s").Get() == pytest.approx(variant["duration_s"]["mean"])
    data = stage.GetRootLayer().customLayerData["asi_results"]
    assert (layer.parent / data["results_json"]).resolve() == (out / "results.json").resolve()

    for eid, prim_path in plan_prims["exits"].items():
        prim = stage.GetPrimAtPath(prim_path)
        used = variant["exits_used"].get(eid, {"mean_per_run": 0.0, "total": 0})
        assert prim.GetAttribute("asi:results:evacuees_per_run").Get() == pytest.approx(used["mean_per_run"]), eid
        assert prim.GetAttribute("asi:results:evacuees_total").Get() == used["total"], eid
        assert prim.GetAttribute("asi:results:blocked").Get() == (eid in variant["blocked_exits"]), eid
    for hid, prim_path in plan_prims["hiding"].items():
        prim = stage.GetPrimAtPath(prim_path)
        h = variant["hiding_places"][hid]
        assert prim.GetAttribute("asi:results:sheltered_per_run").Get() == pytest.approx(h["sheltered"])
        assert prim.GetAttribute("asi:results:harmed_per_run").Get() == pytest.approx(h["harmed"])

    results = root.GetChild("Results")
    assert UsdSemantics.LabelsAPI(results, "class").GetLabelsAttr().Get() == ["results"]
    curves = {c.GetAttribute("asi:results:run_index").Get(): c for c in results.GetChild("Paths").GetChildren()}
    assert sorted(curves) == [r.run_index for r in records]
    for r in records:
        c = UsdGeom.BasisCurves(curves[r.run_index])
        pts = _to_plan(stage, c.GetPrim(), c.GetPointsAttr().Get())
        stored = np.asarray(r.shooter_trajectory, float)
        assert c.GetCurveVertexCountsAttr().Get() == [len(pts)] and 2 <= len(pts) <= len(stored)
        assert np.allclose(pts[[0, -1], :2], stored[[0, -1]], atol=1e-3)  # starts at the spawn, ends where it stopped
        assert _segment_distance(stored, pts[:, :2]).max() <= 0.05 + 1e-3  # thinned by at most 5 cm
        t = np.asarray(UsdGeom.PrimvarsAPI(c).GetPrimvar("asi:time").Get(), float)
        assert len(t) == len(pts) and t[0] == 0 and np.all(np.diff(t) > 0)
        assert t[-1] == pytest.approx((len(stored) - 1) * r.trajectory_dt, abs=1e-4)
        assert c.GetPrim().GetAttribute("asi:results:harmed").Get() == r.harmed
        assert c.GetPrim().GetAttribute("asi:results:seed").Get() == str(r.episode_key)

    harms = [(p[0], p[1], t) for r in records for p, t in zip(r.harm_positions, r.harm_times)]
    assert len(harms) == round(variant["outcomes_per_run"]["harmed"] * len(records)) > 0
    pts_prim = UsdGeom.Points(results.GetChild("HarmPoints"))
    pts = _to_plan(stage, pts_prim.GetPrim(), pts_prim.GetPointsAttr().Get())
    times = UsdGeom.PrimvarsAPI(pts_prim).GetPrimvar("asi:time").Get()
    got = np.column_stack([pts[:, :2], times])
    want = np.asarray(harms, float)
    got, want = got[np.lexsort(got.T[::-1])], want[np.lexsort(want.T[::-1])]  # by x, then y, then t
    assert got.shape == want.shape and np.allclose(got, want, atol=1e-3)  # float32 points

    mesh = UsdGeom.Mesh(results.GetChild("HarmHeatMap"))
    dens = np.asarray(UsdGeom.PrimvarsAPI(mesh).GetPrimvar("asi:harm_density").Get(), float)
    b = mesh.GetPrim().GetAttribute("asi:results:bin_m").Get()
    assert b == 1.5 and len(dens) == len(mesh.GetFaceVertexCountsAttr().Get())
    # harmed per run per m2 over the cells adds up to the harmed per run of results.json
    assert dens.sum() * b * b == pytest.approx(variant["outcomes_per_run"]["harmed"], rel=1e-6)
    quads = _to_plan(stage, mesh.GetPrim(), mesh.GetPointsAttr().Get()).reshape(-1, 4, 3)
    areas = np.ptp(quads[:, :, 0], axis=1) * np.ptp(quads[:, :, 1], axis=1)
    assert areas == pytest.approx(np.full(len(dens), b * b), rel=1e-4)
    for x, y, _ in harms:  # every harm lies in a coloured cell
        inside = (
            (quads[:, :, 0].min(1) <= x + 1e-6)
            & (x < quads[:, :, 0].max(1) + 1e-6)
            & (quads[:, :, 1].min(1) <= y + 1e-6)
            & (y < quads[:, :, 1].max(1) + 1e-6)
        )
        assert inside.any()
    return stage


def test_evaluate_yaml_writes_a_layer_over_the_converted_plan(run_cli, small_yaml, tmp_path):
    out = tmp_path / "rep"
    res = run_cli("evaluate", small_yaml, "--shooter", "greedy", "--runs", 6, "--seed", 3, "--out", out, "--quiet")
    assert res.code == 0, res.err
    data = json.loads((out / "results.json").read_text())
    (variant,) = data["variants"]
    assert variant["layer"] == "results.usda"
    stage = _check_layer(
        out,
        out / variant["layer"],
        variant,
        _records(out, variant["name"]),
        {
            "exits": {"entrance": "/Plan/Exits/entrance", "exit-1": "/Plan/Exits/exit_1"},
            "hiding": {"hide-1": "/Plan/HidingPlaces/hide_1"},
        },
    )
    assert list(stage.GetRootLayer().subLayerPaths) == ["plan.usda"]
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0 and UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z
    # the layer reads back as the plan it went over: readers skip the results
    plan = load_plan(small_yaml)
    assert load_plan(out / "results.usda").fingerprint() == plan.fingerprint()
    assert not any("untagged" in str(p) for p in load_plan(out / "results.usda").provenance)


def _class_tag(prim, role):
    word = {
        "exterior_wall": "wall",
        "interior_wall": "wall",
        "exit": "door",
        "main_entrance": "door",
        "door": "door",
        "hiding_place": "shelter",
        "shooter_spawn": "spawn",
    }[role]
    UsdSemantics.LabelsAPI.Apply(prim, "class").CreateLabelsAttr([word])


def test_foreign_y_up_centimetre_stage_is_sublayered_and_results_land_on_its_prims(run_cli, tmp_path):
    src = _build(tmp_path / "foreign.usda", _class_tag, cm=True, y_up=True, offset=(100.0, 50.0))
    stage = Usd.Stage.Open(str(src))  # move the default prim too: the results must undo it
    UsdGeom.Xformable(stage.GetDefaultPrim()).AddTranslateOp().Set(Gf.Vec3d(250.0, 0.0, -400.0))
    stage.GetRootLayer().Save()
    plan = load_plan(src)
    ids = {e.id: e for e in plan.exits}
    out = tmp_path / "rep"
    res = run_cli(
        "evaluate",
        src,
        "--shooter",
        "greedy",
        "--runs",
        5,
        "--out",
        out,
        "--blocked",
        next(i for i, e in ids.items() if not e.is_entrance),
        "--quiet",
    )
    assert res.code == 0, res.err
    (variant,) = json.loads((out / "results.json").read_text())["variants"]
    exits = {e.id: "/World/Building/" + ("EntranceWest" if e.is_entrance else "ExitSouth") for e in plan.exits}
    layer = _check_layer(
        out,
        out / "results.usda",
        variant,
        _records(out, variant["name"]),
        {"exits": exits, "hiding": {plan.hiding_places[0].id: "/World/Building/HideNE"}},
    )
    assert list(layer.GetRootLayer().subLayerPaths) == ["plan.usda"]  # a copy of the input, inside the folder
    assert (out / "plan.usda").read_bytes() == src.read_bytes()  # one layer: the file itself
    assert UsdGeom.GetStageMetersPerUnit(layer) == 0.01 and UsdGeom.GetStageUpAxis(layer) == UsdGeom.Tokens.y
    assert load_plan(out / "results.usda").fingerprint() == plan.fingerprint()


def test_compare_writes_one_layer_per_variant(run_cli, small_yaml, tmp_path):
    other = tmp_path / "walled.yaml"
    other.write_text(
        small_yaml.read_text().replace("name: Small box", "name: Small box walled")
        + "elements:\n  - {kind: wing_wall, at: [12, 5], length: 1.5, angle: 90}\n"
    )
    out = tmp_path / "cmp"
    res = run_cli("compare", small_yaml, other, "--shooter", "greedy", "--runs", 4, "--out", out, "--quiet")
    assert res.code == 0, res.err
    data = json.loads((out / "results.json").read_text())
    assert [v["layer"] for v in data["variants"]] == ["variants/small/results.usda", "variants/walled/results.usda"]
    for v in data["variants"]:
        _check_layer(
            out,
            out / v["layer"],
            v,
            _records(out, v["name"]),
            {"exits": {"entrance": "/Plan/Exits/entrance"}, "hiding": {"hide-1": "/Plan/HidingPlaces/hide_1"}},
        )
    # the report's replay: both variants, the same incidents (paired: the same run indices)
    page = (out / "report.html").read_text()
    scene = json.loads(page.split("id='asi-replay-data'>")[1].split("</script>")[0])
    by = {n: [r["run_index"] for r in scene["runs"] if r["variant"] == n] for n in ("small", "walled")}
    assert by["small"] == by["walled"] and len(by["small"]) == 2 and set(scene["plans"]) == {"small", "walled"}
    # the variant with a design element: its plan.usda has the wing wall built in, read back as the variant simulated
    walled = load_plan(out / "variants/walled/plan.usda")
    assert not walled.elements and [o.kind for o in walled.obstacles] == ["wing_wall"]
    assert not load_plan(out / "variants/small/plan.usda").obstacles


def test_a_building_gets_its_results_on_each_storeys_prim_and_its_paths_in_3d(run_cli, tmp_path):
    """Three storeys, the oracle (which climbs): harms and heat map under each storey's prim at its
    height, harms on a flight along the stair, each storey's outcomes on its prim, paths climbing."""
    from asi_design.plan.sheet import ON_FLIGHT, on_building

    example = Path(__file__).resolve().parents[2] / "examples" / "three_storey_office.yaml"
    out = tmp_path / "rep"
    res = run_cli("evaluate", example, "--shooter", "oracle", "--runs", 6, "--out", out, "--quiet")
    assert res.code == 0, res.err
    (variant,) = json.loads((out / "results.json").read_text())["variants"]
    assert variant["layer"] == "results.usda"
    records = _records(out, variant["name"])
    plan = load_plan(example)
    stage = Usd.Stage.Open(str(out / "results.usda"))
    assert load_plan(out / "results.usda").fingerprint() == plan.fingerprint()  # readers skip every Results

    harms = np.asarray([(p[0], p[1], t) for r in records for p, t in zip(r.harm_positions, r.harm_times)], float)
    at = on_building(plan, harms[:, :2])
    placed = 0
    for i, lv in enumerate(plan.levels):
        prim = stage.GetPrimAtPath(f"/Plan/Storeys/Storey_{lv.id}")
        for key, value in variant["by_storey"][lv.id].items():
            name = "occupants_per_run" if key == "occupants" else f"{key}_pct"
            assert prim.GetAttribute(f"asi:results:{name}").Get() == pytest.approx(value), (lv.id, key)
        results = prim.GetChild("Results")
        assert UsdSemantics.LabelsAPI(results, "class").GetLabelsAttr().Get() == ["results"]
        mine = harms[at.storey == i]
        pts_prim = results.GetChild("HarmPoints")
        assert pts_prim.IsValid() == (len(mine) > 0), lv.id
        if len(mine):
            p = UsdGeom.Points(pts_prim)
            got = _to_plan(stage, pts_prim, p.GetPointsAttr().Get())
            assert np.allclose(got[:, 2], lv.elevation + 0.15, atol=1e-5)  # in the stage, at the storey's height
            got = np.column_stack([got[:, :2] + lv.offset, UsdGeom.PrimvarsAPI(p).GetPrimvar("asi:time").Get()])
            got, want = got[np.lexsort(got.T[::-1])], mine[np.lexsort(mine.T[::-1])]
            assert got.shape == want.shape and np.allclose(got, want, atol=1e-3)
            placed += len(mine)
            mesh = UsdGeom.Mesh(results.GetChild("HarmHeatMap"))
            quads = _to_plan(stage, mesh.GetPrim(), mesh.GetPointsAttr().Get()).reshape(-1, 4, 3)
            assert np.allclose(quads[:, :, 2], lv.elevation + 0.06, atol=1e-5)
            x0, y0, x1, y1 = lv.bounds
            centre = quads[:, :, :2].mean(1) + lv.offset
            assert (
                (centre[:, 0] > x0 - 2) & (centre[:, 0] < x1 + 2) & (centre[:, 1] > y0 - 2) & (centre[:, 1] < y1 + 2)
            ).all()
    assert placed > 0 and (at.storey[at.storey >= 0] > 0).any()  # harm above the ground floor
    on_stairs = harms[at.storey == ON_FLIGHT]
    stair = stage.GetPrimAtPath("/Plan/Results/StairHarmPoints")
    assert stair.IsValid() == (len(on_stairs) > 0) and placed + len(on_stairs) == len(harms)
    if len(on_stairs):
        z = _to_plan(stage, stair, UsdGeom.Points(stair).GetPointsAttr().Get())[:, 2]
        assert (z > 0.15 - 1e-6).all() and (z < max(lv.elevation for lv in plan.levels) + 0.15 + 1e-6).all()

    climbed = 0
    for c in stage.GetPrimAtPath("/Plan/Results/Paths").GetChildren():
        curve = UsdGeom.BasisCurves(c)
        pts = _to_plan(stage, c, curve.GetPointsAttr().Get())
        r = next(r for r in records if r.run_index == c.GetAttribute("asi:results:run_index").Get())
        want = on_building(plan, np.asarray(r.shooter_trajectory, float)[[0, -1]])
        assert np.allclose(pts[[0, -1], :2], want.xy, atol=1e-3) and np.allclose(pts[[0, -1], 2], want.z + 0.1)
        climbed += bool(np.ptp(pts[:, 2]) > 1.0)
    assert climbed > 0  # some run's path goes up a stair


def _prims(path: Path) -> list[str]:
    stage = Usd.Stage.Open(str(path))  # held while its prims are walked
    return [str(p.GetPath()) for p in stage.Traverse()]


@pytest.mark.parametrize("plan_file", ["office.usda", "office.yaml"])
def test_a_moved_report_folder_still_opens_with_every_prim(run_cli, tmp_path, plan_file):
    """The folder moved (and the input gone from beside it): results.usda opens with the same prims."""
    src = tmp_path / "in" / plan_file
    src.parent.mkdir()
    src.write_bytes((ROOT / "layouts" / plan_file).read_bytes())
    out = tmp_path / "rep"
    res = run_cli("evaluate", src, "--shooter", "greedy", "--runs", 2, "--out", out, "--quiet")
    assert res.code == 0, res.err
    before = _prims(out / "results.usda")
    assert len(before) > 100  # the office's walls, exits, rooms and the results
    moved = tmp_path / "mailed" / "report"
    moved.parent.mkdir()
    out.rename(moved)
    src.unlink()  # nothing outside the folder is left to find
    assert _prims(moved / "results.usda") == before


def test_a_stage_with_sublayers_is_flattened_into_the_folder(run_cli, tmp_path):
    """An input stage made of layers: its copy is the composed stage, flattened into plan.usda."""
    src = tmp_path / "in" / "office.usda"
    src.parent.mkdir()
    (src.parent / "base.usda").write_bytes((ROOT / "layouts" / "office.usda").read_bytes())
    base = Usd.Stage.Open(str(src.parent / "base.usda"))
    top = Usd.Stage.CreateNew(str(src))
    top.GetRootLayer().subLayerPaths.append("base.usda")
    UsdGeom.SetStageMetersPerUnit(top, UsdGeom.GetStageMetersPerUnit(base))
    UsdGeom.SetStageUpAxis(top, UsdGeom.GetStageUpAxis(base))
    top.SetDefaultPrim(top.GetPrimAtPath(base.GetDefaultPrim().GetPath()))
    top.GetRootLayer().Save()
    out = tmp_path / "rep"
    res = run_cli("evaluate", src, "--shooter", "greedy", "--runs", 2, "--out", out, "--quiet")
    assert res.code == 0, res.err
    flat = Sdf.Layer.FindOrOpen(str(out / "plan.usda"))
    assert list(flat.subLayerPaths) == []  # nothing left to resolve outside the folder
    before = _prims(out / "results.usda")
    out.rename(tmp_path / "moved")
    for f in src.parent.iterdir():
        f.unlink()
    assert _prims(tmp_path / "moved" / "results.usda") == before
