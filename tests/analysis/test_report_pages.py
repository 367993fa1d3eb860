"""The three reports as a reader opens them, in a real headless Chromium (issue 29's acceptance).

evaluate, compare and batch reports of the office with and without wing walls: no console error,
every figure drawn at the size the page shows it (no wider than the content times the pixel
ratio, its smallest text at least 9 pt as shown, nothing off its canvas), the variant's change in
the reserved accent colour on its plan and none of it on the baseline's, the replay of the
typical and worst runs with occupants even at ``--trajectories 0``, and a design switch in the
comparisons. The screenshots in docs/ come from ``examples/report_screenshots.py``, which makes
the same checks with the shipped shooter.
"""

from __future__ import annotations

import csv
import json

import pytest

from asi_design.drawing.palette import ACCENT, COLOURS
from tests import browser as br
from tests.io.test_usd_results import ROOT

WALLS = ROOT / "examples" / "office_wing_walls.yaml"
OFFICE = ROOT / "layouts" / "office.yaml"


@pytest.fixture(scope="module")
def chromium():
    why = br.missing()
    if why:
        if br.required():
            pytest.fail(why)
        pytest.skip(why)
    driver = br.chromium(width=1200, height=1000)
    yield driver
    br.close(driver)


def _scene(driver) -> dict:
    return json.loads(driver.execute_script("return document.getElementById('asi-replay-data').textContent"))


def _accent(rgb) -> int:
    return int(br.accent_pixels(rgb, ACCENT).sum())


def test_evaluate_compare_and_batch_reports_fit_the_page_and_show_the_change(chromium, run_cli, tmp_path):
    common = ("--shooter", "greedy", "--runs", 8, "--seed", 1, "--trajectories", 0, "--quiet")
    made = {
        "evaluate": run_cli("evaluate", WALLS, *common, "--out", tmp_path / "evaluate"),
        "compare": run_cli("compare", OFFICE, WALLS, *common, "--out", tmp_path / "compare"),
        "batch": run_cli("batch", ROOT / "examples" / "office_batch.yaml", *common, "--out", tmp_path / "batch"),
    }
    assert {k: r.code for k, r in made.items()} == dict.fromkeys(made, 0), {k: r.err for k, r in made.items()}
    for name in made:
        faults = br.check_report(chromium, tmp_path / name / "report.html")
        assert faults == [], (name, faults)
        page = br.report_figures(chromium)
        assert len(page["figures"]) >= 6 and page["content"] > 900, (name, page["content"])
        assert all(f["natural"] <= page["content"] * page["ratio"] for f in page["figures"])
        scene = _scene(chromium)
        # the replay: the typical and the worst run over all runs, with occupants, at --trajectories 0
        with open(tmp_path / name / "runs.csv", newline="") as f:
            worst = max(int(r["harmed"]) for r in csv.DictReader(f))
        whys = [r["label"] for r in scene["runs"]]
        assert any("typical" in w for w in whys) and any("most harmed" in w for w in whys), whys
        assert all(r["occupants"] and r["occupants"]["tracks"] for r in scene["runs"]), name
        if name == "evaluate":
            assert max(r["counts"]["harmed"] for r in scene["runs"]) == worst
        assert scene["palette"]["accent"] == ACCENT and scene["palette"]["harmed"] == COLOURS["harmed"]

    # evaluate: the wing walls (the design's own elements) in the accent, on the plan and in the replay
    chromium.get((tmp_path / "evaluate" / "report.html").as_uri())
    assert _accent(br.figure_image(chromium, "trajectories")) > 100
    changes = chromium.execute_script(
        "return [...document.querySelectorAll('#replay-plan path.change')].map(p => p.getAttribute('fill'))"
    )
    assert len(changes) == 10 and set(changes) == {ACCENT}  # the file's ten wing walls

    # compare: two panels side by side, the baseline's (left) with none of the accent, the variant's with it
    chromium.get((tmp_path / "compare" / "report.html").as_uri())
    rgb = br.figure_image(chromium, "harm_maps")
    blank = (rgb == 255).all(axis=(0, 2))  # the white gap between the two panels
    cut = next(x for x in range(rgb.shape[1] // 4, rgb.shape[1]) if blank[x])
    assert _accent(rgb[:, :cut]) == 0 and _accent(rgb[:, cut:]) > 100, cut
    # its replay switches design: the menu lists the two, and the same incident is shown in each
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    variant = Select(chromium.find_element(By.ID, "replay-variant"))
    assert [o.text for o in variant.options] == ["office", WALLS.stem.replace("_", " ")] or len(variant.options) == 2
    before = Select(chromium.find_element(By.ID, "replay-run")).first_selected_option.text
    variant.select_by_index(1)
    after = Select(chromium.find_element(By.ID, "replay-run")).first_selected_option.text
    assert before.split(": run ")[1].split(" ")[0] == after.split(": run ")[1].split(" ")[0]  # same run index
    assert chromium.execute_script("return document.querySelectorAll('#replay-plan path.change').length") == 10
    assert br.console_errors(chromium) == []


def test_the_page_checks_catch_a_figure_too_wide_too_small_or_clipped():
    page = {
        "content": 1000.0,
        "ratio": 1.0,
        "figures": [
            {
                "name": "ok",
                "natural": 900,
                "shown": 900,
                "left": 0,
                "right": -100,
                "complete": True,
                "textPx": 12.6,
                "clipped": "",
            },
            {
                "name": "wide",
                "natural": 3600,
                "shown": 1000,
                "left": 0,
                "right": 0,
                "complete": True,
                "textPx": 13.5,
                "clipped": "",
            },
            {
                "name": "clip",
                "natural": 800,
                "shown": 800,
                "left": 0,
                "right": -200,
                "complete": True,
                "textPx": 13.0,
                "clipped": "-0.",
            },
        ],
    }
    faults = br.figure_faults(page)
    assert [f.split(":")[0] for f in faults] == ["wide", "wide", "clip"], faults
    assert "3.8 px as shown" in faults[1]  # 13.5 px text shrunk 3.6 times


def test_the_replay_draws_in_the_palettes_colours(chromium, run_cli, small_yaml, tmp_path):
    out = tmp_path / "rep"
    res = run_cli("evaluate", small_yaml, "--shooter", "greedy", "--runs", 4, "--seed", 2, "--out", out, "--quiet")
    assert res.code == 0, res.err
    chromium.get((out / "report.html").as_uri() + "#replay:run=0,t=30")
    drawn = chromium.execute_script("""
        const r = document.getElementById('asi-replay');
        const fill = q => [...r.querySelectorAll(q)].map(e => e.getAttribute('fill'));
        return {exits: fill('#replay-plan path.exit'), harms: fill('#replay-harms circle'),
                shooter: document.getElementById('replay-shooter-dot').getAttribute('fill'),
                occupants: fill('#replay-occupants circle').filter(x => x),
                scale: r.querySelectorAll('text.scale-bar').length, counts: r.querySelectorAll('tspan.exit-count').length,
                marks: document.getElementById('replay-marks').textContent,
                legendRight: document.getElementById('replay-legend').getBoundingClientRect().left
                             > document.getElementById('replay-svg').getBoundingClientRect().right};""")
    assert set(drawn["exits"]) <= {COLOURS["exit"], COLOURS["entrance"]} and len(drawn["exits"]) == 2
    assert set(drawn["harms"]) <= {COLOURS["harmed"]} and drawn["shooter"] == COLOURS["shooter"]
    states = {COLOURS[s] for s in ("waiting", "walking", "sheltered", "harmed", "evacuated")}
    assert drawn["occupants"] and set(drawn["occupants"]) <= states
    assert drawn["scale"] == 1 and drawn["counts"] == 2 and drawn["legendRight"]
    assert "first harm" in drawn["marks"] or "armed response" in drawn["marks"], drawn["marks"]
    assert br.console_errors(chromium) == []
