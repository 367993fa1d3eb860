"""Bad search files: one line naming the file and the key path, exit code 2, nothing written."""

from __future__ import annotations

import copy

import pytest
import yaml

from asi_design.io.search_file import read_search_file
from asi_design.search import prepare
from tests.search.planted import PLANTED, write_planted

BAD = [
    # (what, change to the planted search file, key path in the message, words in the message)
    (
        "unknown element kind",
        {"changes": [{"name": "w", "element": "wing_wal", "places": {"a": [6, 7]}, "cost": 1}]},
        "changes[0].element",
        "did you mean 'wing_wall'",
    ),
    (
        "parameter outside its range",
        {
            "changes": [
                {
                    "name": "w",
                    "element": "wing_wall",
                    "places": {"a": [6, 7]},
                    "params": {"length": [0.5, 25]},
                    "cost": 1,
                }
            ]
        },
        "changes[0].params.length[1]",
        "must be <= 20",
    ),
    (
        "parameter the kind lacks",
        {
            "changes": [
                {
                    "name": "w",
                    "element": "wing_wall",
                    "places": {"a": [6, 7]},
                    "params": {"lenght": [0.5, 2]},
                    "cost": 1,
                }
            ]
        },
        "changes[0].params.lenght",
        "did you mean 'length'",
    ),
    (
        "a place off the plan",
        {"changes": [{"name": "w", "element": "wing_wall", "places": {"far": [60, 7]}, "cost": 1}]},
        "changes[0].places.far",
        "not on the plan",
    ),
    ("a budget below every cost", {"budget": 500}, "budget", "below every change's cost"),
    (
        "an unknown hiding place",
        {"changes": [{"name": "lock", "lockable_room": ["safe-rom"], "cost": 1}]},
        "changes[0].lockable_room",
        "did you mean 'safe-room'",
    ),
    (
        "a stretch off the outline",
        {"changes": [{"name": "x", "add_exit": {"s": [[10, 3], [20, 3]]}, "width": [1, 2], "cost": 1}]},
        "changes[0].add_exit.s",
        "not on the plan's outline",
    ),
    ("an unknown key", {"racing": {"strat": 10}}, "racing.strat", "did you mean 'start'"),
    ("an unknown objective", {"objectives": ["harm"]}, "objectives[0]", "did you mean 'harm_rate'"),
    (
        "a range upside down",
        {
            "changes": [
                {"name": "w", "element": "wing_wall", "places": {"a": [6, 7]}, "params": {"length": [2, 1]}, "cost": 1}
            ]
        },
        "changes[0].params.length",
        "above its high end",
    ),
]


@pytest.mark.parametrize("what, change, where, words", BAD, ids=[b[0] for b in BAD])
def test_a_bad_search_file_is_one_line_naming_the_key_path(tmp_path, run_cli, what, change, where, words):
    path = write_planted(tmp_path, **change)
    out = tmp_path / "out"
    r = run_cli("search", path, "--trials", 2, "--out", out)
    assert r.code == 2, r.err
    assert len(r.err_lines) == 1, r.err
    line = r.err_lines[0]
    assert str(path) in line and where in line and words in line, line
    assert "Traceback" not in r.err
    assert not out.exists()  # nothing written


def test_the_planted_file_reads_and_checks(tmp_path):
    sf, plan, space, ids = prepare(write_planted(tmp_path), shooter="greedy")
    assert sf.objectives == ("harm_rate",) and sf.racing.start == 10
    assert next(iter(sf.changes[0].choices)) == PLANTED
    assert ids == {"greedy": None}
    assert plan.exits and space.by_name["wing wall"].cost == 1000


def test_a_missing_key_and_a_wrong_type_name_their_paths(tmp_path):
    path = write_planted(tmp_path)
    doc = yaml.safe_load(path.read_text())
    bad = copy.deepcopy(doc)
    del bad["changes"][0]["cost"]
    path.write_text(yaml.safe_dump(bad))
    with pytest.raises(Exception) as exc:
        read_search_file(path)
    assert "changes[0].cost: missing" in str(exc.value)
    bad = copy.deepcopy(doc)
    bad["racing"]["start"] = "ten"
    path.write_text(yaml.safe_dump(bad))
    with pytest.raises(Exception) as exc:
        read_search_file(path)
    assert "racing.start: expected a whole number" in str(exc.value)
