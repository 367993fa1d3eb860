"""One gate for every plan: what validate rejects, every simulating command refuses, with the same line.

The plans are the cases new users hit: design-element mistakes that validate used to call OK,
an exit sealed by a design element, and a plain room with no shooter_spawn key. Each refusal
must come before anything is written (no report folder, no stray runs.sqlite); ``--force`` runs
a plan the simulator can run and the report then opens with the errors.
"""

from __future__ import annotations

import json
import re

import pytest

ROOM = """\
asi_layout: 1
name: room
footprint: {{outline: [[0, 0], [30, 0], [30, 20], [0, 20]]}}
exits:
  - {{id: entrance, role: main_entrance, at: {entrance}, width: 2}}
  - {{id: exit-1, at: [30, 10], width: 1}}
{elements}occupants: {{count: 30}}
"""
ENTRANCES = {"south": [15, 0], "east": [30, 4], "north": [15, 20], "west": [0, 10]}


def _room(tmp_path, name="room", *, entrance=(15, 0), elements=()):
    els = "elements:\n" + "".join(f"  - {{{e}}}\n" for e in elements) if elements else ""
    p = tmp_path / f"{name}.yaml"
    p.write_text(ROOM.format(entrance=list(entrance), elements=els), encoding="utf-8")
    return p


def _batch(tmp_path, plan):
    p = tmp_path / "batch.yaml"
    p.write_text(f"asi_batch: 1\nbase: {plan.name}\nruns: 2\nvariants:\n  - name: as designed\n", encoding="utf-8")
    return p


def _every_command(run_cli, tmp_path, plan):
    """(command, result, report folder) for each simulating command on ``plan``."""
    out = {}
    runs = ("--runs", "2", "--shooter", "greedy")
    for cmd, args in (
        ("evaluate", [plan, *runs]),
        ("compare", [plan, plan.with_name("same.yaml"), *runs]),
        ("study", ["exits", plan, "--blocked", "0-1", *runs]),
        ("batch", [_batch(tmp_path, plan), *runs]),
    ):
        folder = tmp_path / f"out-{cmd}"
        out[cmd] = (run_cli(cmd, *args, "--out", folder), folder)
    out["simulate"] = (run_cli("simulate", plan, "--runs", "2"), None)
    return out


@pytest.mark.parametrize(
    "element, line",
    [
        (
            "kind: wing_wal, at: [10, 10]",
            "elements[0].kind: unknown design element kind 'wing_wal' (did you mean 'wing_wall'?)",
        ),
        ("kind: wing_wall, at: [10, 10], length: -1", "elements[0].length: must be >= 0 (got -1)"),
        (
            "kind: wingwall, at: [10, 10]",
            "elements[0].kind: unknown design element kind 'wingwall' (did you mean 'wing_wall'?)",
        ),
    ],
    ids=["unknown-kind", "negative-length", "no-underscore"],
)
def test_element_mistakes_are_caught_by_validate_with_the_simulators_message(run_cli, tmp_path, element, line):
    plan = _room(tmp_path, elements=[element])
    (tmp_path / "same.yaml").write_text(plan.read_text(), encoding="utf-8")
    res = run_cli("validate", plan)
    assert res.code == 2 and "INVALID: 1 error(s)" in res.out
    expected = f"asi-design: error: {plan}: {line}"
    assert res.err_lines == [expected]
    for cmd, (r, folder) in _every_command(run_cli, tmp_path, plan).items():
        assert r.code == 2, (cmd, r.err)
        assert r.err_lines == [expected], cmd
        assert folder is None or not folder.exists(), f"{cmd} wrote {folder}"


def test_an_exit_sealed_by_an_element_is_an_error_and_refused(run_cli, tmp_path):
    # a glass partition boxed round exit-1: the pocket has floor, but the plan as drawn reached
    # the exit, so it is the element that seals it, not a separate unit
    plan = _room(tmp_path, elements=["kind: glazed_partition, path: [[30, 7], [27, 7], [27, 13], [30, 13]]"])
    (tmp_path / "same.yaml").write_text(plan.read_text(), encoding="utf-8")
    res = run_cli("validate", plan, "--json")
    doc = json.loads(res.out)
    assert res.code == 2 and doc["ok"] is False
    (err,) = [i for i in doc["issues"] if i["level"] == "error"]
    assert err["where"] == "exits[1]" and "'exit-1'" in err["message"] and "design elements" in err["message"]
    # ... and names the pocket the partition makes, a room of the building graph with no door
    assert re.search(
        r"\(an element seals it\): room \d+ \([\d.]+ x [\d.]+ m\), into which it opens, has no door$", err["message"]
    ), err["message"]
    line = run_cli("validate", plan).err_lines
    assert len(line) == 1 and "exits[1]: exit 'exit-1' at (30, 10) cannot be reached" in line[0]
    for cmd, (r, folder) in _every_command(run_cli, tmp_path, plan).items():
        assert r.code == 2 and r.err_lines == line, (cmd, r.err)
        assert folder is None or not folder.exists(), f"{cmd} wrote {folder}"
    # without the partition the same room is fine
    assert run_cli("validate", _room(tmp_path, "plain")).code == 0


def test_force_runs_it_and_the_report_opens_with_the_errors(run_cli, tmp_path):
    plan = _room(tmp_path, elements=["kind: glazed_partition, path: [[30, 7], [27, 7], [27, 13], [30, 13]]"])
    out = tmp_path / "forced"
    res = run_cli("evaluate", plan, "--runs", "3", "--shooter", "greedy", "--out", out, "--force")
    assert res.code == 0, res.err
    assert "--force: simulating despite 1 design-check error" in res.err
    md = (out / "report.md").read_text(encoding="utf-8")
    head = md.split("## Outcomes")[0]
    assert "> **This plan failed the design check with 1 error and was simulated anyway (--force)" in head
    assert "exit 'exit-1' at (30, 10) cannot be reached" in head
    html = (out / "report.html").read_text(encoding="utf-8")
    assert html.index("class='box error'") < html.index("<h2>Outcomes</h2>")
    data = json.loads((out / "results.json").read_text())
    (err,) = data["design_check"]["room"]["errors"]
    assert err["where"] == "exits[1]" and data["variants"][0]["runs"] == 3


def test_force_cannot_run_what_the_simulator_cannot(run_cli, tmp_path):
    plan = _room(tmp_path, elements=["kind: wing_wal, at: [10, 10]"])
    out = tmp_path / "out"
    res = run_cli("evaluate", plan, "--runs", "2", "--out", out, "--force")
    assert res.code == 2 and "--force cannot run it" in res.err and not out.exists()


@pytest.mark.parametrize("wall", list(ENTRANCES))
def test_default_spawn_inside_the_main_entrance_on_every_wall(run_cli, tmp_path, wall):
    """No shooter_spawn key: the 4 x 4 m square just inside the entrance, whichever wall it is on."""
    from asi_design.io.registry import load_plan
    from asi_design.world.build import build_world

    plan_path = _room(tmp_path, wall, entrance=ENTRANCES[wall])
    plan = load_plan(plan_path)
    s = plan.shooter_spawn
    assert s.size == (4.0, 4.0)
    ex, ey = plan.entrance.at
    # the square's near side lies 5 cm inside the wall's inner face (0.3 m), centred on the entrance
    near = {
        "south": s.center[1] - 2 - ey,
        "north": ey - s.center[1] - 2,
        "east": ex - s.center[0] - 2,
        "west": s.center[0] - 2 - ex,
    }[wall]
    assert near == pytest.approx(0.35)
    assert (s.center[0] if wall in ("south", "north") else s.center[1]) == pytest.approx(
        ex if wall in ("south", "north") else ey
    )
    grid, _ = build_world(plan)
    # 4 x 4 m of 0.25 m cells but the row the wall's inner face crosses (that one blocks the shooter)
    assert (grid.spawn & ~grid.blocks_shooter).sum() == 16 * 15
    res = run_cli("simulate", plan_path, "--runs", "3", "--json")
    assert res.code == 0, res.err
    assert json.loads(res.out)["runs"] == 3
