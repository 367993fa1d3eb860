"""The replay in report.html: its JSON scene, and the page itself in a real headless Chromium.

The browser tests load the report ``evaluate`` wrote, check the console stays free of errors
(the page's Content-Security-Policy turns any attempt to fetch something into one), and drive
the controls as a person would: keys on the slider, the play button, the run menu.
"""

from __future__ import annotations

import json
import re
import time

import numpy as np
import pytest

from asi_design.analysis.document import Doc
from asi_design.drawing.replay import occupant_block, replay_scene, representative_runs, run_scene
from asi_design.sim.records import EpisodeRecord
from tests import browser as br


def _record(i: int, harmed: int, *, path=None, dt=0.1) -> EpisodeRecord:
    path = path if path is not None else [(2.0 + 0.1 * k, 5.0) for k in range(50)]
    return EpisodeRecord(
        seed=0,
        run_index=i,
        episode_key=1000 + i,
        layout=0,
        plan="p",
        blocked_exits=(),
        steps=50,
        duration=5.0,
        end_reason="nobody_left",
        truncated=False,
        total_reward=0.0,
        occupants=10,
        evacuated=10 - harmed,
        harmed=harmed,
        sheltered=0,
        in_building=0,
        reached_hiding=0,
        time_to_first_harm=1.0 if harmed else None,
        harm_positions=tuple((3.0 + k, 5.0) for k in range(harmed)),
        harm_times=tuple(1.0 + k for k in range(harmed)),
        evacuation_times=tuple(0.5 * k for k in range(10 - harmed)),
        shooter_trajectory=tuple(path),
        trajectory_dt=dt,
    )


def test_representative_runs_are_typical_worst_first():
    recs = [_record(i, h) for i, h in enumerate([2, 5, 3, 3, 0])]
    assert representative_runs(recs) == [(2, "typical"), (1, "most harmed"), (0, "first")]
    assert representative_runs(recs[:1]) == [(0, "typical")]  # one run is all three


def test_run_scene_thins_the_path_and_keeps_times(small_plan):
    straight = [(2.0 + 0.1 * k, 5.0) for k in range(30)] + [(5.0, 5.0)] * 20  # walk 3 s, stand 2 s
    run = run_scene(_record(7, 2, path=straight), variant="v", label="x")
    assert run["shooter"] == {"t": [0.0, 3.0, 4.9], "x": [2.0, 5.0, 5.0], "y": [5.0, 5.0, 5.0]}  # the corner, the stop
    assert run["harms"] == {"t": [1.0, 2.0], "x": [3.0, 4.0], "y": [5.0, 5.0]}
    assert run["counts"] == {"evacuated": 8, "harmed": 2, "sheltered": 0, "in_building": 0}
    assert run["seed"] == 1007 and run["occupants"] is None
    scene = replay_scene([("a", small_plan, ("exit-1",), [_record(0, 1), _record(1, 4)])])
    assert scene["format"] == "asi-design-replay" and scene["bounds"] == [0, 0, 20, 10]
    exits = {e["id"]: e for e in scene["plans"]["a"]["exits"]}
    assert exits["exit-1"]["blocked"] and not exits["entrance"]["blocked"]
    assert exits["entrance"]["role"] == "main_entrance"


def test_occupant_block_is_one_track_per_occupant():
    x = np.array([[1.0, np.nan], [2.0, 5.0]])
    block = occupant_block([0.0, 0.5], x, x + 1, np.array([[0, 0], [1, 2]]), ["walking", "frozen", "harmed"])
    assert block["states"] == ["walking", "frozen", "harmed"]
    assert block["tracks"] == [
        {"id": 0, "t": [0.0, 0.5], "x": [1.0, 2.0], "y": [2.0, 3.0], "state": [0, 1]},
        {"id": 1, "t": [0.5], "x": [5.0], "y": [6.0], "state": [2]},
    ]


# ------------------------------------------------------------------------------------- in Chromium
@pytest.fixture(scope="module")
def chromium():
    why = br.missing()
    if why is not None:
        if br.required():
            pytest.fail(f"{br.REQUIRE_ENV} is set but {why}")
        pytest.skip(why)
    driver = br.chromium()
    yield driver
    br.close(driver)


def _errors(driver) -> list[str]:
    return [e["message"] for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]


def _state(driver) -> dict:
    return driver.execute_script("""
        const r = document.getElementById('asi-replay');
        const dot = document.getElementById('replay-shooter-dot');
        const shown = [...r.querySelectorAll('#replay-harms circle')].filter(c => c.style.display !== 'none');
        const occ = [...r.querySelectorAll('#replay-occupants circle')];
        return {cx: +dot.getAttribute('cx'), cy: +dot.getAttribute('cy'), harms: shown.length,
                trail: document.querySelector('#replay-trail polyline').getAttribute('points').split(' ').length,
                time: +document.getElementById('replay-slider').value, clock: document.getElementById('replay-time').textContent,
                status: document.getElementById('replay-status').textContent,
                occupants: occ.map(c => ({shown: c.style.display !== 'none', state: c.getAttribute('data-state'),
                                          fill: c.getAttribute('fill'), cx: +c.getAttribute('cx'),
                                          cy: +c.getAttribute('cy'), id: +c.getAttribute('data-id')})),
                legend: document.getElementById('replay-legend').textContent};""")


def _drag(driver, slider, t: float) -> None:
    """The slider moved to ``t`` as a drag leaves it: the value set, then the input event the page listens to."""
    driver.execute_script(
        "arguments[0].value = arguments[1]; arguments[0].dispatchEvent(new Event('input'));", slider, t
    )


def _scene(driver) -> dict:
    return json.loads(driver.execute_script("return document.getElementById('asi-replay-data').textContent"))


def test_report_replay_plays_in_chromium(chromium, run_cli, small_yaml, tmp_path):
    out = tmp_path / "rep"
    res = run_cli("evaluate", small_yaml, "--shooter", "greedy", "--runs", 6, "--seed", 2, "--out", out, "--quiet")
    assert res.code == 0, res.err
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import Select

    chromium.get((out / "report.html").as_uri())
    assert chromium.find_element(By.ID, "asi-replay").get_attribute("data-ready") == "1"
    scene = _scene(chromium)
    run = scene["runs"][0]
    assert len(scene["runs"]) >= 2 and len(run["harms"]["t"]) == run["counts"]["harmed"] > 0
    slider = chromium.find_element(By.ID, "replay-slider")
    chromium.execute_script("arguments[0].scrollIntoView()", slider)
    start = _state(chromium)
    assert start["time"] == 0 and start["harms"] == sum(t <= 0 for t in run["harms"]["t"])
    assert (start["cx"], -start["cy"]) == pytest.approx((run["shooter"]["x"][0], run["shooter"]["y"][0]))

    slider.send_keys(Keys.END)  # the keyboard, as a person moves a range input
    end = _state(chromium)
    assert end["time"] == pytest.approx(run["duration"], abs=0.05)
    assert end["harms"] == run["counts"]["harmed"] and end["trail"] > start["trail"]
    assert (end["cx"], -end["cy"]) == pytest.approx((run["shooter"]["x"][-1], run["shooter"]["y"][-1]))
    assert f"harmed so far: {run['counts']['harmed']} of {run['counts']['harmed']}" in end["status"]

    first_harm = min(run["harms"]["t"])
    before = max(0.0, round(first_harm - 2.0, 1))
    _drag(chromium, slider, before)  # two seconds before the first harm, then key by key
    for _ in range(3):  # one second a key
        slider.send_keys(Keys.ARROW_RIGHT)
    at = _state(chromium)
    assert at["time"] == pytest.approx(min(before + 3.0, run["duration"]), abs=0.051)
    assert at["harms"] >= 1
    assert at["harms"] == sum(t <= at["time"] + 1e-9 for t in run["harms"]["t"])
    slider.send_keys(Keys.ARROW_LEFT)
    assert _state(chromium)["time"] == pytest.approx(at["time"] - 1.0, abs=0.051)
    slider.send_keys(Keys.HOME)
    slider.send_keys(Keys.SHIFT, Keys.ARROW_RIGHT)  # Shift: ten seconds
    assert _state(chromium)["time"] == pytest.approx(min(10.0, run["duration"]), abs=0.051)

    slider.send_keys(Keys.HOME)
    play = chromium.find_element(By.ID, "replay-play")
    play.click()
    time.sleep(0.8)
    play.click()
    paused = _state(chromium)
    assert play.text == "Play" and paused["time"] > 0.5  # 5x speed: about 4 s of incident in 0.8 s
    time.sleep(0.3)
    assert _state(chromium)["time"] == paused["time"]  # paused stays put

    Select(chromium.find_element(By.ID, "replay-run")).select_by_index(1)
    other = scene["runs"][1]
    slider.send_keys(Keys.END)
    switched = _state(chromium)
    assert switched["harms"] == other["counts"]["harmed"]
    assert switched["time"] == pytest.approx(other["duration"], abs=0.05)
    assert "not recorded" not in switched["legend"]  # the report recorded the shown runs' occupants
    assert _errors(chromium) == []


def test_occupant_frames_are_drawn_by_state(chromium, small_plan, tmp_path):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    t = np.arange(0, 10.01, 0.5)
    x = np.column_stack([np.linspace(2, 8, len(t)), np.full(len(t), 14.0)])
    y = np.column_stack([np.full(len(t), 5.0), np.full(len(t), 7.0)])
    states = ["walking", "frozen", "harmed", "evacuated"]
    st = np.column_stack([np.where(t < 8, 0, 3), np.where(t < 5, 1, 2)])
    scene = replay_scene([("v", small_plan, (), [_record(0, 1)])])
    scene["runs"][0]["occupants"] = occupant_block(t, x, y, st, states)
    scene["runs"][0]["duration"] = 10.0
    doc = Doc(title="occupants")
    doc.replay(scene, "replay")
    doc.write(tmp_path)
    chromium.get((tmp_path / "report.html").as_uri() + "#replay:run=0,t=6")  # a link to a moment
    assert _state(chromium)["time"] == 6 and _state(chromium)["occupants"][1]["state"] == "harmed"
    chromium.get((tmp_path / "report.html").as_uri())
    slider = chromium.find_element(By.ID, "replay-slider")
    s0 = _state(chromium)
    assert [o["state"] for o in s0["occupants"]] == ["walking", "frozen"] and all(o["shown"] for o in s0["occupants"])
    assert s0["occupants"][0]["cx"] == pytest.approx(2.0)
    _drag(chromium, slider, 4.0)
    slider.send_keys(Keys.ARROW_RIGHT, Keys.ARROW_RIGHT)  # 6 s: one second a key
    s6 = _state(chromium)
    assert s6["occupants"][0]["cx"] == pytest.approx(2 + 6 * 0.6, abs=1e-6)  # 6 m in 10 s, interpolated
    assert s6["occupants"][1]["state"] == "harmed" and s6["occupants"][1]["fill"] != s0["occupants"][1]["fill"]
    slider.send_keys(Keys.END)
    s10 = _state(chromium)
    assert not s10["occupants"][0]["shown"] and s10["occupants"][0]["state"] == "evacuated"
    assert all(f"occupant: {s}" in s10["legend"] for s in states if s != "evacuated")
    assert "evacuated: gone, counted at its exit" in s10["legend"]
    assert "not recorded" not in s10["legend"]
    assert _errors(chromium) == []


def test_recorded_occupants_move_with_the_slider(chromium, run_cli, small_yaml, tmp_path):
    """``--trajectories``: every occupant of a recorded run is a dot that sits where the store says, by state."""
    from selenium.webdriver.common.by import By

    from asi_design.runs.store import RunStore

    out = tmp_path / "rep"
    res = run_cli(
        "evaluate",
        small_yaml,
        "--shooter",
        "greedy",
        "--runs",
        4,
        "--seed",
        2,
        "--trajectories",
        4,
        "--out",
        out,
        "--quiet",
    )
    assert res.code == 0, res.err
    with RunStore(out / "runs.sqlite", create=False) as store:
        stored = store.trajectories("small")
    chromium.get((out / "report.html").as_uri())
    scene = _scene(chromium)
    run = scene["runs"][0]
    traj = stored[run["run_index"]]
    assert run["occupants"]["states"] == ["waiting", "walking", "sheltered", "harmed", "evacuated"]
    assert len(run["occupants"]["tracks"]) == run["occupants_total"] == traj.occupants
    slider = chromium.find_element(By.ID, "replay-slider")
    names = {0: None, 1: "sheltered", 2: "evacuated", 3: "harmed", 4: "harmed"}

    def check(frame: int) -> dict:
        _drag(chromium, slider, frame * traj.frame_dt)
        now = _state(chromium)
        assert len(now["occupants"]) == traj.occupants
        for dot in now["occupants"]:
            j, code = dot["id"], int(traj.state[frame, dot["id"]])
            want = names[code] or (
                "walking"
                if (traj.x[: frame + 1, j] != traj.x[0, j]).any() or (traj.y[: frame + 1, j] != traj.y[0, j]).any()
                else "waiting"
            )
            assert dot["state"] == want and dot["shown"] == (want != "evacuated")
            if code == 0:  # where the store has it, within the 5 cm the track is thinned to (and 1 cm rounding)
                assert (dot["cx"], -dot["cy"]) == pytest.approx((traj.x[frame, j], traj.y[frame, j]), abs=0.061)
        return now

    start = check(0)
    assert all(o["state"] == "waiting" for o in start["occupants"])
    mid = check(traj.frames // 2)
    moved = sum(
        abs(a["cx"] - b["cx"]) + abs(a["cy"] - b["cy"]) > 0.3 for a, b in zip(start["occupants"], mid["occupants"])
    )
    assert moved >= traj.occupants // 4  # the dots moved with the slider
    end = check(traj.frames - 1)
    assert sum(o["shown"] for o in end["occupants"]) == int((traj.state[-1] != 2).sum())
    assert "occupant: walking" in end["legend"] and "not recorded" not in end["legend"]
    assert _errors(chromium) == []


def test_the_page_fetches_nothing(chromium, small_plan, tmp_path):
    """The report's policy forbids any fetch: an image from elsewhere is refused and logged as an error."""
    doc = Doc(title="policy")
    doc.replay(replay_scene([("v", small_plan, (), [_record(0, 1)])]), "replay")
    doc.write(tmp_path)
    page = (tmp_path / "report.html").read_text()
    assert re.search(r"Content-Security-Policy' content=\"default-src 'none'", page)
    (tmp_path / "probe.html").write_text(page.replace("</main>", "<img src='probe.png'></main>"))
    (tmp_path / "probe.png").write_bytes(b"")
    chromium.get((tmp_path / "probe.html").as_uri())
    time.sleep(0.2)
    assert any("Content Security Policy" in e for e in _errors(chromium))


def test_a_buildings_replay_switches_storeys_and_counts_people_on_each(chromium, run_cli, tmp_path):
    from pathlib import Path

    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    example = Path(__file__).resolve().parents[2] / "examples" / "three_storey_office.yaml"
    out = tmp_path / "rep"
    argv = ("evaluate", example, "--shooter", "oracle", "--runs", 3, "--trajectories", 3, "--out", out, "--quiet")
    assert run_cli(*argv).code == 0
    chromium.get((out / "report.html").as_uri())
    assert chromium.find_element(By.ID, "asi-replay").get_attribute("data-ready") == "1"
    scene = _scene(chromium)
    assert [s["name"] for s in scene["storeys"]] == ["Ground floor", "First floor", "Second floor"]

    def view() -> list[float]:
        return [
            float(v)
            for v in chromium.execute_script(
                "return document.getElementById('replay-svg').getAttribute('viewBox')"
            ).split()
        ]

    whole = view()
    pick = Select(chromium.find_element(By.ID, "replay-storey"))
    assert [o.text for o in pick.options] == [
        "every storey",
        "Ground floor (+0 m)",
        "First floor (+3.5 m)",
        "Second floor (+7 m)",
    ]
    pick.select_by_index(2)
    x0, y0, x1, y1 = scene["storeys"][1]["bounds"]
    assert view() == pytest.approx([x0 - 3.5, -(y1 + 3.5), x1 - x0 + 7.0, y1 - y0 + 7.0])  # 3.5 m: the exits' labels
    status = _state(chromium)["status"]
    # at 0 s everyone is on their own storey: 100 each, the shooter at the spawn on the ground floor
    assert "shooter on Ground floor" in status and "Ground floor: 100, First floor: 100, Second floor: 100" in status
    pick.select_by_index(0)
    assert view() == pytest.approx(whole)
    assert _errors(chromium) == []
