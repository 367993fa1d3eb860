"""The search on the planted problem: it finds the planted place, racing saves runs, the same seed
gives the same front, invalid candidates are failed trials, the outputs are complete."""

from __future__ import annotations

import json

import pytest

from asi_design.search import search
from asi_design.search.run import full_precision
from tests.search.planted import PLANTED, write_planted


def _place(tr) -> str:
    return tr.design.changes[0].values["place"]


@pytest.fixture(scope="module")
def planted(tmp_path_factory):
    """One 30-trial search of the planted problem (seed 0), and its full-precision reference."""
    d = tmp_path_factory.mktemp("planted")
    res = search(write_planted(d), trials=30, out=d / "out", shooter="greedy")
    stored = res.store.count()
    ref = full_precision(res)
    yield res, stored, ref, d / "out"
    res.store.close()


@pytest.mark.slow
def test_the_search_finds_the_planted_place_and_says_it_is_safer(planted):
    res, _stored, _ref, _out = planted
    best = res.top[0]
    assert _place(best) == PLANTED
    assert best.interval.high < 0  # less harm, and known: the CI lies below zero
    assert best.interval.half_width <= res.precision
    assert res.result["recommended"][0]["verdict"] == "safer"
    # every other place does nothing measurable: none of them is recommended
    assert all(_place(t) == PLANTED for t in res.top)


@pytest.mark.slow
def test_racing_needs_40_percent_fewer_runs_than_every_trial_at_full_precision(planted):
    res, stored, ref, _out = planted
    assert stored <= 0.6 * ref.runs, (stored, ref.runs)
    # and finds the same best: the design the reference ranks first, or one it cannot tell from it
    best = res.top[0].design.name
    ours = ref.intervals[res.variants[best][0].name]
    assert (
        ref.best == res.variants[best][0].name or abs(ours.mean - ref.best_interval.mean) < ref.best_interval.half_width
    )


@pytest.mark.slow
def test_the_outputs_hold_every_trial_the_front_and_the_designs(planted):
    _res, stored, _ref, out = planted
    data = json.loads((out / "results.json").read_text())
    assert len(data["trials"]) == 30 and data["seed"] == 0 and data["config"]["package_version"]
    states = {t["state"] for t in data["trials"]}
    assert states <= {"COMPLETE", "PRUNED", "FAIL"} and "PRUNED" in states
    rec = data["recommended"][0]
    assert rec["precision_met"] and rec["files"]["yaml"] == "designs/design-1.yaml"
    assert (out / "designs" / "design-1.yaml").exists() and (out / "designs" / "design-1.usda").exists()
    for name in ("report.html", "report.md", "runs.csv", "search.sqlite", "runs.sqlite", "designs.usda"):
        assert (out / name).stat().st_size > 0, name
    for fig in ("pareto", "history", "design-1"):
        assert (out / "figures" / f"{fig}.png").stat().st_size > 5000, fig
    md = (out / "report.md").read_text()
    assert "Best design: wing wall (place=by-the-entrance" in md and "safer" in md
    # runs.csv: one row per run the search stored (the reference's runs came after it)
    assert len((out / "runs.csv").read_text().splitlines()) - 1 == stored


@pytest.mark.slow
def test_the_variant_set_switches_between_the_baseline_and_the_designs(planted):
    from pxr import Usd

    _res, _stored, _ref, out = planted
    stage = Usd.Stage.Open(str(out / "designs.usda"))
    prim = stage.GetPrimAtPath("/Designs")
    vset = prim.GetVariantSets().GetVariantSet("design")
    assert vset.GetVariantNames()[:2] == ["baseline", "design-1"] or set(vset.GetVariantNames()) >= {
        "baseline",
        "design-1",
    }
    seen = {}
    for name in ("baseline", "design-1"):
        vset.SetVariantSelection(name)
        assert sum(1 for _ in Usd.PrimRange(prim)) > 10, name  # the referenced plan's walls, exits, rooms
        attr = prim.GetAttribute("asi:elements")
        seen[name] = json.loads(attr.Get()) if attr and attr.HasValue() else []
    assert seen["baseline"] == []
    assert seen["design-1"][0]["kind"] == "wing_wall" and seen["design-1"][0]["at"] == [6.0, 7.0]


def test_the_same_seed_gives_the_same_front(tmp_path):
    fronts = []
    for k in range(2):
        d = tmp_path / f"run-{k}"
        res = search(write_planted(d), trials=3, out=d / "out", shooter="greedy")
        res.store.close()
        data = json.loads((d / "out" / "results.json").read_text())
        fronts.append(
            (
                [(r["label"], r["runs"], r["difference"], r["ci95"]) for r in data["recommended"]],
                [(t["label"], t["state"], t["runs"]) for t in data["trials"]],
            )
        )
    assert fronts[0] == fronts[1]
    assert fronts[0][0]  # something was recommended


def test_exclusions_and_the_budget_shape_the_space_and_failing_designs_are_failed_trials(tmp_path):
    changes = [
        {
            "name": "wall A",
            "element": "wing_wall",
            "places": {"a": [6.0, 7.0]},
            "params": {"angle": -90},
            "cost": 600,
            "excludes": ["wall B"],
        },
        {
            "name": "wall B",
            "element": "wing_wall",
            "places": {"b": [30.0, 11.6]},
            "params": {"angle": -90},
            "cost": 600,
        },
        {"name": "lock", "lockable_room": ["safe-room"], "cost": 900},
        # a wall across the corridor just before the exit: the design check says the exit is cut off
        {
            "name": "seal",
            "element": "wing_wall",
            "places": {"before-the-exit": [47.0, 7.0]},
            "params": {"angle": -90, "length": 2.2, "thickness": 0.3},
            "cost": 100,
        },
    ]
    res = search(
        write_planted(tmp_path, changes=changes, budget=1600), trials=12, out=tmp_path / "out", shooter="greedy"
    )
    res.store.close()
    assert len(res.trials) == 12  # failed trials count; nothing crashed
    made = [t for t in res.trials if t.design is not None]
    for t in made:
        names = {c.change for c in t.design.changes}
        assert not {"wall A", "wall B"} <= names  # never both
        assert t.design.cost <= 1600
    fails = [t for t in res.trials if t.state == "FAIL"]
    assert fails and all(t.reason.startswith("the design check:") for t in fails), [t.reason for t in fails]
    assert any("exit-1" in t.reason for t in fails), [t.reason for t in fails]
    sealed = [t for t in made if "seal" in {c.change for c in t.design.changes}]
    assert not sealed  # a design that fails its check is never simulated


def test_two_objectives_give_a_front_of_harm_against_cost(tmp_path):
    changes = [
        {
            "name": "cheap wall",
            "element": "wing_wall",
            "places": {"a": [6.0, 7.0]},
            "params": {"angle": -90, "length": 0.6},
            "cost": 100,
        },
        {
            "name": "long wall",
            "element": "wing_wall",
            "places": {"a": [6.0, 7.0]},
            "params": {"angle": -90, "length": 1.6},
            "cost": 900,
            "excludes": ["cheap wall"],
        },
    ]
    res = search(
        write_planted(tmp_path, changes=changes, objectives=["harm_rate", "cost"]),
        trials=6,
        out=tmp_path / "out",
        shooter="greedy",
    )
    res.store.close()
    data = json.loads((tmp_path / "out" / "results.json").read_text())
    assert data["config"]["sampler"] == "nsga2"
    rec = data["recommended"]
    assert rec and all(len(t["values"]) == 2 for t in data["trials"] if t["state"] == "COMPLETE")
    costs = [r["cost"] for r in rec]
    diffs = [r["difference"] for r in rec]
    # a front: a dearer design is recommended only if it cuts harm more
    for i in range(len(rec)):
        for j in range(len(rec)):
            if costs[j] > costs[i]:
                assert diffs[j] < diffs[i]


@pytest.mark.slow
def test_on_a_dask_cluster_the_search_gives_the_same_trials(tmp_path):
    distributed = pytest.importorskip("distributed")

    def trials(folder, **kw):
        res = search(write_planted(folder), trials=2, out=folder / "out", shooter="greedy", **kw)
        res.store.close()
        data = json.loads((folder / "out" / "results.json").read_text())
        return [(t["label"], t["state"], t["runs"], t["difference"]) for t in data["trials"]]

    local = trials(tmp_path / "local")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
    ) as cluster:
        remote = trials(tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert remote == local


def test_jobs_asks_several_trials_at_once_and_races_them_together(tmp_path):
    res = search(write_planted(tmp_path), trials=4, out=tmp_path / "out", shooter="greedy", jobs=2)
    res.store.close()
    data = json.loads((tmp_path / "out" / "results.json").read_text())
    assert len(data["trials"]) == 4
    import optuna

    study = optuna.load_study(study_name="search", storage=f"sqlite:///{tmp_path / 'out' / 'search.sqlite'}")
    t = sorted(study.trials, key=lambda x: x.number)
    for a, b in zip(t[0::2], t[1::2]):  # each pair was asked together: the second began before the first ended
        assert b.datetime_start <= a.datetime_complete, (a.number, b.number)
    # and the next pair only after both had ended
    assert t[2].datetime_start >= max(t[0].datetime_complete, t[1].datetime_complete)


@pytest.mark.slow
def test_the_report_opens_in_chromium_with_every_figure_and_no_console_error(planted):
    from tests import browser as br

    why = br.missing()
    if why is not None:
        if br.required():
            pytest.fail(f"{br.REQUIRE_ENV} is set but {why}")
        pytest.skip(why)
    _res, _stored, _ref, out = planted
    driver = br.chromium()
    try:
        driver.get((out / "report.html").as_uri())
        errors = [e["message"] for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
        shown = driver.execute_script(
            "return [...document.images].map(i => [i.naturalWidth, i.getBoundingClientRect().width]);"
        )
        heading = driver.execute_script("return document.querySelector('h2').textContent")
        text = driver.execute_script("return document.body.innerText")
        faults = br.figure_faults(br.report_figures(driver))  # the page rules of issue 29: fit, text, canvas
    finally:
        br.close(driver)
    assert errors == [] and faults == [], faults
    assert len(shown) == 3 and all(w > 300 and box > 300 for w, box in shown), shown  # design-1, pareto, history
    assert heading == "Recommendation"
    assert "Best design: wing wall (place=by-the-entrance" in text and "safer" in text


def test_the_command_with_shooters_and_json(tmp_path, run_cli):
    path = write_planted(tmp_path)
    out = tmp_path / "out"
    r = run_cli("search", path, "--trials", 2, "--shooters", "greedy,random", "--out", out, "--json", "--seed", 3)
    assert r.code == 0, r.err
    data = json.loads(r.out)
    assert data["ok"] and data["seed"] == 3 and data["config"]["shooters"] == ["greedy", "random"]
    assert len(data["trials"]) == 2 and data["report"].endswith("report.html")
    # every design ran against both shooters, on the same run indices as the baseline
    import sqlite3

    with sqlite3.connect(out / "runs.sqlite") as con:
        names = {n for (n,) in con.execute("SELECT DISTINCT variant FROM run")}
    assert {"baseline @ greedy", "baseline @ random"} <= names
    assert any(n.endswith("@ random") and n.startswith("design-") for n in names)
