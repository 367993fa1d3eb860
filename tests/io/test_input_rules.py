"""One rule set for every input file: the same mistake in a plan, a batch file and an IFC sidecar
reads the same.

The three readers had a validator each and disagreed (an unknown key warned in plans and failed
in batch files; a name took a number in one and not in another). Each case here makes the same
mistake in each file type that can make it and compares the whole message.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from asi_design.core.errors import GeometryError, PlanFormatError
from asi_design.io._ifc_sidecar import read_sidecar
from asi_design.io.batch_file import BatchFileError, read_batch_file
from asi_design.io.yaml_plan import read_yaml
from tests.conftest import SMALL_PLAN_YAML

BATCH = "asi_batch: 1\nbase: plan.yaml\nvariants:\n  - {name: a, blocked: [exit-1]}\n"
CAR = "exits:\n  - {id: side, at: [20, 5], width: 1.0}\nhiding_places:\n  - {usage: office}\n"
EXIT_1 = "{id: exit-1, at: [15, 0], width: 1.0}"


def _plan(tmp_path: Path, old: str, new: str) -> Path:
    assert old in SMALL_PLAN_YAML, old
    p = tmp_path / "plan.yaml"
    p.write_text(SMALL_PLAN_YAML.replace(old, new, 1), encoding="utf-8")
    return p


def _write(tmp_path: Path, name: str, base: str, old: str, new: str) -> Path:
    assert old in base, old
    p = tmp_path / name
    p.write_text(base.replace(old, new, 1), encoding="utf-8")
    return p


def _error(read, path: Path) -> tuple[str | None, str]:
    with pytest.raises(PlanFormatError) as ei:
        read(path)
    assert ei.value.path == str(path)
    return ei.value.where, ei.value.message


def _plan_error(tmp_path, old, new):
    return _error(read_yaml, _plan(tmp_path, old, new))


def _batch_error(tmp_path, old, new):
    with pytest.raises(BatchFileError) as ei:
        read_batch_file(_write(tmp_path, "study.yaml", BATCH, old, new))
    return ei.value.where, ei.value.message


def _car_error(tmp_path, old, new):
    return _error(read_sidecar, _write(tmp_path, "car.yaml", CAR, old, new))


# ---------------------------------------------------------------------- the same message
def test_unknown_key_is_an_error_with_did_you_mean_everywhere(tmp_path):
    plan = _plan_error(tmp_path, EXIT_1, "{id: exit-1, at: [15, 0], widht: 1.0}")
    car = _car_error(tmp_path, "width: 1.0}", "widht: 1.0}")
    assert plan[1] == car[1] == "unknown key 'widht' (did you mean 'width'?)"
    assert (plan[0], car[0]) == ("exits[1].widht", "exits[0].widht")
    plan = _plan_error(tmp_path, "name: Small box", "nmae: Small box")
    batch = _batch_error(tmp_path, "base: plan.yaml", "nmae: x\nbase: plan.yaml")
    assert plan == batch == ("nmae", "unknown key 'nmae' (did you mean 'name'?)")
    car = _car_error(tmp_path, "exits:", "storye: 1\nexits:")
    assert car == ("storye", "unknown key 'storye' (did you mean 'storey'?)")


def test_wrong_type_reads_the_same(tmp_path):
    plan = _plan_error(tmp_path, EXIT_1, "{id: exit-1, at: [15, 0], width: wide}")
    car = _car_error(tmp_path, "width: 1.0}", "width: wide}")
    assert plan[1] == car[1] == "expected a positive width, got a string ('wide')"
    plan = _plan_error(tmp_path, EXIT_1, "{id: exit-1, at: south, width: 1.0}")
    car = _car_error(tmp_path, "at: [20, 5]", "at: south")
    assert plan == ("exits[1].at", "expected a point [x, y], got a string ('south')") and car[1] == plan[1]
    plan = _plan_error(tmp_path, "name: Small box", "name: [Small box]")
    batch = _batch_error(tmp_path, "{name: a,", "{name: [a],")
    car = _car_error(tmp_path, "{usage: office}", "{usage: [office]}")
    assert plan[1] == batch[1] == car[1] == "expected a string, got a list of 1"


@pytest.mark.parametrize(
    "value,found", [("5", "a number (5)"), ("2.5", "a number (2.5)"), ("true", "a boolean (true)")]
)
def test_a_string_field_takes_no_number_or_boolean_anywhere(tmp_path, value, found):
    """Plans took ``name: 5`` (and batch files ``name: 2.5``); no string field takes a number now."""
    plan = _plan_error(tmp_path, "name: Small box", f"name: {value}")
    batch = _batch_error(tmp_path, "{name: a,", f"{{name: {value},")
    car = _car_error(tmp_path, "{usage: office}", f"{{usage: {value}}}")
    assert plan == ("name", f"expected a string, got {found}")
    assert batch == ("variants[0].name", plan[1]) and car == ("hiding_places[0].usage", plan[1])


def test_non_finite_numbers_read_the_same(tmp_path):
    plan = _plan_error(tmp_path, EXIT_1, "{id: exit-1, at: [15, 0], width: .nan}")
    car = _car_error(tmp_path, "width: 1.0}", "width: .nan}")
    assert plan[1] == car[1] == "expected a positive width, got nan (numbers must be finite)"
    plan = _plan_error(tmp_path, "occupants:", "elements: [{kind: wing_wall, length: .inf}]\noccupants:")
    batch = _batch_error(tmp_path, "blocked: [exit-1]}", "elements: [{kind: wing_wall, length: .inf}]}")
    assert plan == ("elements[0].length", "expected a number, got inf (numbers must be finite)")
    assert batch == ("variants[0].elements[0].length", plan[1])
    car = _car_error(tmp_path, "at: [20, 5]", "at: [.inf, 5]")
    assert car == ("exits[0].at[0]", "expected a coordinate, got inf (numbers must be finite)")


def test_missing_key_reads_the_same(tmp_path):
    plan = _plan_error(tmp_path, EXIT_1, "{at: [15, 0], width: 1.0}")
    car = _car_error(tmp_path, "{id: side, ", "{")
    assert plan[1] == car[1] == "missing required key (the id studies use to block it, e.g. exit-1)"
    assert (plan[0], car[0]) == ("exits[1].id", "exits[0].id")
    nulled = _car_error(tmp_path, "{id: side, ", "{id: null, ")  # null is the same as leaving it out
    assert nulled == car


# ---------------------------------------------------------------------- ids: one rule
def test_an_id_may_be_a_whole_number_everywhere_and_keeps_its_digits(tmp_path):
    """``id: 5`` is the id "5" in a plan, a batch file's ``blocked`` and a sidecar (a room ``101``)."""
    plan = read_yaml(_plan(tmp_path, "{id: exit-1,", "{id: 5,"))
    assert plan.exit_ids == ("5",)
    bf = read_batch_file(_write(tmp_path, "study.yaml", BATCH, "blocked: [exit-1]", "blocked: [5, 010]"))
    assert bf.variants[0].blocked == ("5", "010")  # 010 is not octal 8
    car = read_sidecar(_write(tmp_path, "car.yaml", CAR, "{usage: office}", "{space: 101, id: 7}"))
    assert (car.exits[0].id, car.hiding_places[0].space, car.hiding_places[0].id) == ("side", "101", "7")
    car = read_sidecar(_write(tmp_path, "car.yaml", CAR, "exits:", "storey: 0\nentrance: 123456\nexits:"))
    assert (car.storey, car.entrance) == ("0", "123456")


def test_an_id_is_not_a_decimal_or_a_boolean_anywhere(tmp_path):
    expected = "expected an id (a string or a whole number), got a number (1.5)"
    assert _plan_error(tmp_path, "{id: exit-1,", "{id: 1.5,") == ("exits[1].id", expected)
    assert _batch_error(tmp_path, "blocked: [exit-1]", "blocked: [1.5]") == ("variants[0].blocked[0]", expected)
    assert _car_error(tmp_path, "{id: side,", "{id: 1.5,") == ("exits[0].id", expected)
    assert (
        _plan_error(tmp_path, "{id: exit-1,", "{id: no,")[1]
        == "expected an id (a string or a whole number), got a boolean (false)"
    )


def test_null_is_the_same_as_leaving_a_key_out(tmp_path):
    assert read_yaml(_plan(tmp_path, "name: Small box", "name: null")).name == "plan"
    assert read_batch_file(_write(tmp_path, "study.yaml", BATCH, "base:", "runs: null\nbase:")).runs == 100
    assert read_sidecar(_write(tmp_path, "car.yaml", CAR, "exits:", "storey: null\nexits:")).storey is None


def test_a_ring_with_too_few_corners_is_the_same_geometry_error(tmp_path):
    """The sidecar said "expected at least 3 points" and counted a repeated corner; now as plans do."""
    with pytest.raises(GeometryError) as plan:
        read_yaml(_plan(tmp_path, "[[12, 6], [16, 6], [16, 9], [12, 9]]", "[[12, 6], [16, 6], [12, 6]]"))
    with pytest.raises(GeometryError) as car:
        read_sidecar(
            _write(tmp_path, "car.yaml", CAR, "{usage: office}", "{id: c, area: [[1, 1], [2, 1], [2, 1], [1, 1]]}")
        )
    assert plan.value.message == car.value.message == "needs at least 3 distinct corners, got 2"
    assert (plan.value.where, car.value.where) == ("hiding_places[0].area", "hiding_places[0].area")
