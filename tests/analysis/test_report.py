"""Reports: the files, the figures embedded in the HTML, and the numbers against the stored rows."""

from __future__ import annotations

import base64
import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from asi_design.analysis import stats
from asi_design.analysis.comparison import comparison_report
from asi_design.analysis.document import Doc
from asi_design.analysis.report import evaluate_report
from asi_design.runs.execute import run_batch
from asi_design.runs.store import RunStore
from asi_design.runs.variant import Batch, make_variant

PNG = b"\x89PNG\r\n\x1a\n"
WING = {"kind": "wing_wall", "at": [10, 5.6], "length": 1.5, "angle": 0}


def _simulate(out: Path, batch: Batch) -> RunStore:
    out.mkdir(parents=True, exist_ok=True)
    store = RunStore(out / "runs.sqlite")
    store.open_batch(batch.config(), command="test")
    run_batch(batch, store, jobs=1, progress=False)
    return store


@pytest.fixture(scope="module")
def evaluated(tmp_path_factory, request):
    from tests.conftest import build_small_plan

    out = tmp_path_factory.mktemp("evaluate")
    v = make_variant(build_small_plan(), name="small", shooter="greedy")
    batch = Batch(kind="evaluate", name="Small box", variants=(v,), runs=12, seed=5)
    store = _simulate(out, batch)
    summary = evaluate_report(batch, store, out)
    rows = store.runs("small", records=False)
    store.close()
    return out, summary, rows


def _embedded_pngs(html: str) -> list[bytes]:
    return [base64.b64decode(m) for m in re.findall(r"src='data:image/png;base64,([A-Za-z0-9+/=]+)'", html)]


def test_evaluate_report_files_and_embedded_figures(evaluated):
    out, _, _ = evaluated
    for name in ("results.json", "runs.csv", "report.md", "report.html"):
        assert (out / name).stat().st_size > 100, name
    figs = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert figs == [
        "distributions.png",
        "evacuation_curve.png",
        "exit_catchments.png",
        "exit_usage.png",
        "harm_heatmap.png",
        "trajectories.png",
    ]
    html = (out / "report.html").read_text()
    pngs = _embedded_pngs(html)
    assert len(pngs) == 6 and all(p.startswith(PNG) and len(p) > 5000 for p in pngs)
    assert set(pngs) == {(out / "figures" / f).read_bytes() for f in figs}  # the same images, embedded
    # nothing to fetch: self-contained (the replay's script and scene are inline; the policy forbids the rest)
    assert not re.search(r"<script[^>]*\bsrc=|<link\b|url\(", html)
    assert set(re.findall(r"https?://[^\s'\"<>]*", html)) == {"http://www.w3.org/2000/svg"}  # a namespace, not a fetch
    assert "default-src 'none'" in html and html.count("id='asi-replay-data'") == 1
    md = (out / "report.md").read_text()
    for ref in re.findall(r"\]\((figures/[^)]+)\)", md):
        assert (out / ref).exists()


def test_evaluate_results_match_the_stored_rows(evaluated):
    out, _summary, rows = evaluated
    res = json.loads((out / "results.json").read_text())
    assert res["seed"] == 5 and res["runs_per_variant"] == 12 and res["kind"] == "evaluate"
    assert res["asi_design"]["version"] and len(res["config_hash"]) == 64
    (v,) = res["variants"]
    assert v["plan"]["fingerprint"] == res["config"]["variants"][0]["plan"]["fingerprint"]
    evac = [100 * r["metrics"]["evacuation_rate"] for r in rows]
    ref = stats.describe(evac)
    got = v["metrics"]["evacuation_rate"]
    assert got["mean"] == pytest.approx(ref.mean) and got["sd"] == pytest.approx(ref.sd)
    # the CI of a rate is the t interval on the logit scale, mapped back: inside 0-100 %
    p, se, t = ref.mean / 100, ref.sd / 100 / math.sqrt(12), sps.t.ppf(0.975, 11)
    logit = math.log(p / (1 - p))
    expect = [100 / (1 + math.exp(-(logit + k * t * se / (p * (1 - p))))) for k in (-1, 1)]
    assert got["ci95"] == pytest.approx(expect)
    # every occupant in exactly one of the four states, in every run
    for r in rows:
        m = r["metrics"]
        assert m["evacuated"] + m["harmed"] + m["sheltered"] + m["in_building"] == m["occupants"] == 10
        assert m["evacuation_rate"] + m["harm_rate"] + m["sheltered_rate"] + m["in_building_rate"] == pytest.approx(1)
    assert sum(
        v["metrics"][k]["mean"] for k in ("evacuation_rate", "harm_rate", "sheltered_rate", "in_building_rate")
    ) == pytest.approx(100)
    assert res["outcomes"]["in_building"].startswith("unharmed and still inside")
    harmed = [r["metrics"]["time_to_first_harm"] for r in rows if r["metrics"]["time_to_first_harm"] is not None]
    assert v["time_to_first_harm"]["runs_with_harm"] == len(harmed)
    total_used = sum(u["total"] for u in v["exits_used"].values())
    assert total_used == sum(r["metrics"]["evacuated"] for r in rows) > 0
    assert sum(v["end_reasons"].values()) == 12
    md = (out / "report.md").read_text()
    assert f"{ref.mean:.2f} ± {ref.sd:.2f}" in md
    # sight exposure (a first-party plugin metric) is tracked by default and summarised like the
    # rates, in its own units
    sight = {k: v["metrics"][k] for k in ("exposure_s", "exposure_per_occupant_s", "visible_area_m2")}
    assert set(v["metrics"]) == set(sight) | {"evacuation_rate", "harm_rate", "sheltered_rate", "in_building_rate"}
    assert v["units"]["exposure_s"] == "occupant-s" and v["units"]["harm_rate"] == "%"
    for key, sm in sight.items():
        vals = [r["metrics"][key] for r in rows]
        ref = stats.describe(vals)
        assert sm["n"] == 12 and all(math.isfinite(x) for x in (sm["mean"], sm["sd"], *sm["ci95"]))
        assert sm["mean"] == pytest.approx(ref.mean) and sm["sd"] == pytest.approx(ref.sd)
        assert sm["min"] <= sm["mean"] <= sm["max"]
        # cannot be negative: the CI is mean x/÷ exp(t SE / mean), above zero however wide
        f = math.exp(sps.t.ppf(0.975, 11) * ref.sd / math.sqrt(12) / ref.mean)
        assert sm["ci95"] == pytest.approx([ref.mean / f, ref.mean * f]) and sm["ci95"][0] > 0
    assert sight["exposure_s"]["mean"] > 0 and sight["visible_area_m2"]["mean"] > 1.0
    assert sight["exposure_per_occupant_s"]["mean"] == pytest.approx(
        stats.describe([r["metrics"]["exposure_s"] / r["metrics"]["occupants"] for r in rows]).mean
    )
    html = (out / "report.html").read_text()
    e = sight["exposure_s"]
    for text in (md, html):
        assert (
            f"| sight exposure (occupant-s) | {e['mean']:.2f} ± {e['sd']:.2f} |" in text
            or f"<td>sight exposure (occupant-s)</td><td>{e['mean']:.2f} ± {e['sd']:.2f}</td>" in text
        )


def test_evaluate_report_says_which_occupant_model_ran_and_draws_evacuated_over_time(evaluated, tmp_path):
    from tests.conftest import build_small_plan

    out, summary, _rows = evaluated
    md = (out / "report.md").read_text()
    res = json.loads((out / "results.json").read_text())
    assert "Occupant model: behavioural (docs/occupants.md)" in md and "Weidmann" in md
    assert res["variants"][0]["occupant_model"] == "behavioural"
    assert "## Evacuated over time" in md and "(figures/evacuation_curve.png)" in md
    # the curve is drawn from the runs' evacuation times: its final mean is the mean evacuation rate
    from asi_design.analysis.summary import load_runs
    from asi_design.drawing.figures import evacuation_curve

    store = RunStore(out / "runs.sqlite")
    batch = Batch(
        kind="evaluate",
        name="Small box",
        variants=(make_variant(build_small_plan(), name="small", shooter="greedy"),),
        runs=12,
        seed=5,
    )
    (vr,) = load_runs(batch, store)
    store.close()
    assert all(len(r.evacuation_times) == r.evacuated for r in vr.records)
    line = evacuation_curve(vr.records).axes[0].lines[0]
    assert line.get_ydata()[-1] == pytest.approx(summary["metrics"]["evacuation_rate"]["mean"])
    assert np.all(np.diff(line.get_ydata()) >= 0) and line.get_ydata()[0] == 0.0
    # the study's occupants say so
    v = make_variant(build_small_plan(), name="small", shooter="greedy", preset="paper")
    paper = Batch(kind="evaluate", name="Small box", variants=(v,), runs=3, seed=5)
    store = _simulate(tmp_path, paper)
    evaluate_report(paper, store, tmp_path)
    store.close()
    assert "Occupant model: study (the reference study's): everyone freezes 3 s" in (tmp_path / "report.md").read_text()


def test_evaluate_report_shows_each_exits_catchment(evaluated):
    # the table's rooms per exit are the building graph's catchments, its use the stored runs'
    from asi_design.drawing.figures import exit_catchments as catchment_figure
    from asi_design.runs.catchment import exit_catchments
    from asi_design.world.build import build_world
    from asi_design.world.building import exit_catchment, label_nodes
    from tests.conftest import build_small_plan

    out, summary, _ = evaluated
    md = (out / "report.md").read_text()
    assert "## Exit catchments" in md and "(figures/exit_catchments.png)" in md
    section = md.split("## Exit catchments")[1].split("\n## ")[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if line.startswith("|") and len(cells) == 4 and cells[0] not in ("exit",) and not cells[0].startswith("-"):
            rows[cells[0]] = cells
    v = make_variant(build_small_plan(), name="small", shooter="greedy")
    grid, nav = build_world(v.plan, cell=v.cell)
    nodes = label_nodes(grid)
    truth = exit_catchment(grid, nav, nodes)
    kind = dict(zip(nodes.names, nodes.kinds))
    assert set(rows) == {"entrance", "exit-1"}
    for e, (_, rooms, floor, use) in rows.items():
        want = {n for n, x in truth.items() if x == e and kind[n] in ("room", "corridor")}
        assert want and set(rooms.split(", ")) == want, (e, rooms, want)
        area = sum(float(nodes.area[nodes.names.index(n)]) for n in want)
        assert floor.startswith(f"{area:.0f} (")
        assert use.startswith(f"{summary['exits_used'][e]['mean_per_run']:.2f} (")
    # the figure colours every node's cells by the exit it drains to, and labels each exit
    c = exit_catchments(v)
    for name, e in truth.items():
        cells = nodes.node_id == nodes.names.index(name)
        assert (c.image[cells] == c.exits.index(e)).all(), name
    assert (c.image[nodes.node_id < 0] == -1).all() and len(set(c.image[c.image >= 0].tolist())) == 2
    ax = catchment_figure(v.plan, c.image, c.extent, c.exits).axes[0]
    assert {t.get_text() for t in ax.texts} >= {"entrance", "exit-1"}
    assert np.array_equal(np.ma.filled(ax.images[0].get_array(), -1), c.image)


def test_evaluate_report_has_the_harm_by_room_table(evaluated):
    # after the catchments: the graph's rooms with their harm; the harm adds up to the stored runs'
    from asi_design.analysis.room_section import ROOM_HEADERS

    out, _, rows = evaluated
    md = (out / "report.md").read_text()
    assert md.index("## Exit catchments") < md.index("## Harm by room")
    section = md.split("## Harm by room")[1].split("\n## ")[0]
    assert "| " + " | ".join(ROOM_HEADERS) + " |" in section and "exact" in section
    cells = [
        [c.strip() for c in line.strip("|").split("|")]
        for line in section.splitlines()
        if line.startswith("| ") and not line.startswith("| room |")
    ]
    n = len(rows)
    harmed = sum(r["metrics"]["harmed"] for r in rows) / n
    occupants = sum(r["metrics"]["occupants"] for r in rows) / n
    assert harmed > 0 and cells and all(c[4].endswith(" %") for c in cells)
    assert sum(float(c[3]) for c in cells) == pytest.approx(harmed, abs=0.005 * len(cells))  # printed to 2 places
    assert sum(float(c[2]) for c in cells) == pytest.approx(occupants, abs=0.005 * len(cells))
    assert sum(float(c[4].removesuffix(" %")) for c in cells) == pytest.approx(100.0, abs=0.05 * len(cells))
    assert cells[0][0] in (out / "report.html").read_text()


def test_exposure_tracking_follows_the_sim_overrides(small_plan):
    assert make_variant(small_plan, name="a").sim.track_exposure is True
    off = make_variant(small_plan, name="b", sim={"track_exposure": False})
    assert off.sim.track_exposure is False and off.overrides == {"track_exposure": False}


def _three(small_plan):
    return (
        make_variant(small_plan, name="open", shooter="greedy"),
        make_variant(small_plan, name="wing", elements=[WING], shooter="greedy"),
        make_variant(small_plan, name="closed", blocked=["exit-1"], shooter="greedy"),
    )


def test_comparison_report_is_paired_and_matches_statsmodels(tmp_path, small_plan):
    from statsmodels.stats.anova import AnovaRM
    from statsmodels.stats.multitest import multipletests

    variants = _three(small_plan)
    batch = Batch(kind="compare", name="three", variants=variants, runs=10, seed=1)
    with _simulate(tmp_path, batch) as store:
        comparison_report(batch, store, tmp_path)
        groups = {v.name: [100 * x for x in store.metric(v.name, "evacuation_rate")] for v in variants}
        keys = {v.name: [r["seed"] for r in store.runs(v.name, records=False)] for v in variants}
    assert keys["open"] == keys["wing"] == keys["closed"]  # run i of every variant: the same key
    res = json.loads((tmp_path / "results.json").read_text())
    c = res["comparison"]["evacuation_rate"]
    long = pd.DataFrame([{"run": i, "variant": n, "y": y} for n, ys in groups.items() for i, y in enumerate(ys)])
    ref = AnovaRM(long, "y", "run", within=["variant"]).fit().anova_table
    assert c["test"]["F"] == pytest.approx(ref["F Value"].iloc[0]) and c["test"]["p"] == pytest.approx(
        ref["Pr > F"].iloc[0]
    )
    assert c["test"]["df"] == [2, 18]
    fr = sps.friedmanchisquare(*groups.values())
    assert c["friedman"]["chi2"] == pytest.approx(fr.statistic) and c["friedman"]["p"] == pytest.approx(fr.pvalue)
    raw = [
        sps.ttest_rel(groups[b], groups[a]).pvalue
        for a, b in (("open", "wing"), ("open", "closed"), ("wing", "closed"))
    ]
    assert [t["p_holm"] for t in c["pairwise"]] == pytest.approx(multipletests(raw, method="holm")[1].tolist())
    base = c["vs_baseline"]
    assert [r["variant"] for r in base] == ["wing", "closed"]
    diff = [b - a for a, b in zip(groups["open"], groups["closed"])]
    assert base[1]["mean_diff"] == pytest.approx(sum(diff) / 10)
    md = (tmp_path / "report.md").read_text()
    assert c["text"] in md and res["headlines"][1] in md and res["headlines"][1].startswith("**closed** against open:")
    table = md.split("## Variants, sorted by evacuation rate")[1].split("##")[0]
    order = [ln.split("|")[1].strip() for ln in table.strip().splitlines()[2:]]
    assert order == sorted(groups, key=lambda n: -sum(groups[n]) / len(groups[n]))
    assert groups["closed"] != groups["open"]  # blocking the only exit changes the outcome
    figs = sorted(p.name for p in (tmp_path / "figures").glob("*.png"))
    assert figs == [
        "differences.png",
        "exit_usage.png",
        "harm_difference.png",
        "harm_maps.png",
        "hiding_places.png",
        "means_ci.png",
        "trajectories.png",
    ]
    assert len(_embedded_pngs((tmp_path / "report.html").read_text())) == len(figs)
    for line in ("**evacuated**: left the building", "**in building**: unharmed and still inside"):
        assert line in md


def test_independent_comparison_keeps_the_anova_and_tukey(tmp_path, small_plan):
    variants = _three(small_plan)
    batch = Batch(kind="compare", name="three", variants=variants, runs=10, seed=1, paired=False)
    with _simulate(tmp_path, batch) as store:
        comparison_report(batch, store, tmp_path)
        groups = {v.name: [100 * x for x in store.metric(v.name, "evacuation_rate")] for v in variants}
        expo = {v.name: store.metric(v.name, "exposure_s") for v in variants}
    res = json.loads((tmp_path / "results.json").read_text())
    ref = stats.one_way_anova(groups)
    c = res["comparison"]["evacuation_rate"]["anova"]
    assert c["F"] == pytest.approx(ref.F) and c["p"] == pytest.approx(ref.p) and c["df"] == [2, 27]
    assert c["text"] == stats.format_anova(ref, study_rounding=False)  # d from the unrounded eta squared
    assert len(c["tukey"]) == 3
    assert res["comparison"]["sensitivity_f"] == pytest.approx(stats.sensitivity_f(3, 30))
    md = (tmp_path / "report.md").read_text()
    # sight exposure gets its ANOVA and Tukey like the rates, on the stored occupant-seconds
    ref = stats.one_way_anova(expo)
    c = res["comparison"]["exposure_s"]["anova"]
    assert c["F"] == pytest.approx(ref.F) and c["p"] == pytest.approx(ref.p) and len(c["tukey"]) == 3
    assert "### Tukey HSD, sight exposure (occupant-s)" in md and c["text"] in md
    welch = res["comparison"]["evacuation_rate"]["vs_baseline"][1]
    ttest = sps.ttest_ind(groups["closed"], groups["open"], equal_var=False)
    assert welch["p"] == pytest.approx(ttest.pvalue)
    ci = ttest.confidence_interval(0.95)
    assert welch["ci95"] == pytest.approx([ci.low, ci.high])


def test_doc_escapes_html_and_keeps_markdown_tables():
    doc = Doc(title="<b>plan</b> & co")
    doc.p("use `--restart` for **this**")
    doc.table(["a|b", "n"], [["x<y", 1]])
    html = doc.html()
    assert "&lt;b&gt;plan&lt;/b&gt; &amp; co" in html and "<b>plan" not in html
    assert "<code>--restart</code>" in html and "<strong>this</strong>" in html
    assert "<td>x&lt;y</td>" in html
    assert "| a\\|b | n |" in doc.markdown()
