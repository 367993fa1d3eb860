"""The typed input layer (``asi_design.io.schema``), on a file type of its own.

The models here sketch the "search file" the layer is meant to take next (candidate design
changes with parameter ranges and costs, a budget, an objective): a new file type is these few
classes and one ``validate`` call, with every rule and message the plan, batch and sidecar
readers have.
"""

from __future__ import annotations

import ast
from pathlib import Path
from typing import Annotated, Literal

import msgspec
import pytest

from asi_design.core.errors import PlanFormatError
from asi_design.io._yaml_safe import load_yaml_data
from asi_design.io.batch_file import BatchFileError
from asi_design.io.schema import (
    Id,
    Invalid,
    Model,
    Number,
    PlainMap,
    Text,
    about,
    choice,
    finite,
    plain,
    require_version,
    two,
    validate,
)

Range = Annotated[tuple[Number, ...], two("a range [low, high]")]


class CandidateIn(Model, frozen=True, kw_only=True):
    WHAT = "a candidate {id: ..., kind: ..., cost: euros}"
    id: Annotated[Id, about(hint="the candidate's id, e.g. wing-1")]
    kind: Annotated[Text, about(hint="the design element kind, e.g. wing_wall")]
    cost: Annotated[float, finite("a cost in euros >= 0", ge=0)]
    range: Range | None = None
    params: PlainMap | None = None

    def check(self) -> None:
        if self.range is not None and self.range[0] > self.range[1]:
            raise Invalid("range", f"expected low <= high, got [{self.range[0]:g}, {self.range[1]:g}]")
        plain(self.params, "params")


class SearchIn(Model, frozen=True, kw_only=True):
    WHAT = "a search (asi_search: 1, budget: euros, candidates: [...])"
    asi_search: int
    budget: Annotated[float, finite("a budget in euros > 0", gt=0)]
    candidates: Annotated[
        tuple[CandidateIn, ...], about("a non-empty list of candidates", hint="the design changes to try", min_length=1)
    ]
    objective: Annotated[Literal["harm", "evacuation"], choice("objective")] | None = None
    name: Text | None = None


GOOD = {
    "asi_search": 1,
    "budget": 5000,
    "objective": "harm",
    "candidates": [
        {"id": "wing-1", "kind": " wing_wall ", "cost": 800, "range": [0.5, 3]},
        {"id": 7, "kind": "lockable_room", "cost": 120.5, "params": {"delay": 10}},
    ],
}


def _bad(change, **kw) -> PlanFormatError:
    import copy

    data = copy.deepcopy(GOOD)
    change(data)
    with pytest.raises(PlanFormatError) as ei:
        validate(data, SearchIn, **kw)
    return ei.value


def _line(change) -> str:
    e = _bad(change)
    return f"{e.where}: {e.message}"


def test_a_good_file_becomes_typed_frozen_models():
    s = validate(GOOD, SearchIn)
    assert s.budget == 5000.0 and isinstance(s.budget, float)  # a whole number where a decimal is wanted
    a, b = s.candidates
    assert (a.kind, a.range, b.id, b.params) == ("wing_wall", (0.5, 3.0), "7", {"delay": 10})  # stripped; id 7 is "7"
    with pytest.raises(AttributeError):
        a.cost = 1.0  # type: ignore[misc]
    assert s.name is None and validate({**GOOD, "name": None}, SearchIn).name is None  # null is the same as absent


@pytest.mark.parametrize(
    "change,line",
    [
        (lambda d: d["candidates"][1].update(cots=3), "candidates[1].cots: unknown key 'cots' (did you mean 'cost'?)"),
        (
            lambda d: d.update(colour="red"),
            "colour: unknown key 'colour' (known: asi_search, budget, candidates, name, objective)",
        ),
        (
            lambda d: d["candidates"][0].pop("kind"),
            "candidates[0].kind: missing required key (the design element kind, e.g. wing_wall)",
        ),
        (
            lambda d: d["candidates"][0].update(kind=None),
            "candidates[0].kind: missing required key (the design element kind, e.g. wing_wall)",
        ),
        (lambda d: d.pop("candidates"), "candidates: missing required key (the design changes to try)"),
        (
            lambda d: d["candidates"][0].update(cost="cheap"),
            "candidates[0].cost: expected a cost in euros >= 0, got a string ('cheap')",
        ),
        (lambda d: d["candidates"][0].update(cost=-5), "candidates[0].cost: expected a cost in euros >= 0, got -5"),
        (
            lambda d: d["candidates"][0].update(cost=True),
            "candidates[0].cost: expected a cost in euros >= 0, got a boolean (true)",
        ),
        (
            lambda d: d["candidates"][0].update(cost=float("inf")),
            "candidates[0].cost: expected a cost in euros >= 0, got inf (numbers must be finite)",
        ),
        (
            lambda d: d.update(budget=float("nan")),
            "budget: expected a budget in euros > 0, got nan (numbers must be finite)",
        ),
        (
            lambda d: d.update(budget=10**400),
            "budget: expected a budget in euros > 0, got 100000000000... (401 digits) (numbers must be finite)",
        ),
        (lambda d: d["candidates"][0].update(kind=5), "candidates[0].kind: expected a string, got a number (5)"),
        (
            lambda d: d["candidates"][0].update(kind=False),
            "candidates[0].kind: expected a string, got a boolean (false)",
        ),
        (lambda d: d["candidates"][0].update(kind="  "), "candidates[0].kind: expected a string, got an empty string"),
        (
            lambda d: d["candidates"][0].update(id=1.5),
            "candidates[0].id: expected an id (a string or a whole number), got a number (1.5)",
        ),
        (
            lambda d: d["candidates"][0].update(id=True),
            "candidates[0].id: expected an id (a string or a whole number), got a boolean (true)",
        ),
        (
            lambda d: d.update(objective="harms"),
            "objective: unknown objective 'harms'; expected one of harm, evacuation (did you mean 'harm'?)",
        ),
        (lambda d: d.update(objective=3), "objective: expected one of harm, evacuation, got a number (3)"),
        (
            lambda d: d["candidates"][0].update(range=[1]),
            "candidates[0].range: expected a range [low, high], got a list of 1",
        ),
        (
            lambda d: d["candidates"][0].update(range=[1, "x"]),
            "candidates[0].range[1]: expected a number, got a string ('x')",
        ),
        (lambda d: d["candidates"][0].update(range=[3, 1]), "candidates[0].range: expected low <= high, got [3, 1]"),
        (
            lambda d: d["candidates"][1]["params"].update(delay=float("nan")),
            "candidates[1].params.delay: expected a number, got nan (numbers must be finite)",
        ),
        (
            lambda d: d["candidates"][1]["params"].update({3: 1}),
            "candidates[1].params: expected a string key, got a number (3)",
        ),
        (lambda d: d.update(candidates=[]), "candidates: expected a non-empty list of candidates, got a list of 0"),
        (
            lambda d: d.update(candidates={"id": 1}),
            "candidates: expected a non-empty list of candidates, got a mapping",
        ),
        (
            lambda d: d["candidates"].__setitem__(0, "wing"),
            "candidates[0]: expected a candidate {id: ..., kind: ..., cost: euros}, got a string ('wing')",
        ),
    ],
    ids=[
        "unknown-nested",
        "unknown-no-close-match",
        "missing",
        "null-is-missing",
        "missing-list",
        "wrong-type",
        "below-bound",
        "bool-is-not-a-number",
        "inf",
        "nan",
        "huge-int",
        "text-given-number",
        "text-given-bool",
        "blank-text",
        "id-given-decimal",
        "id-given-bool",
        "choice",
        "choice-given-number",
        "pair-length",
        "pair-item",
        "cross-field-check",
        "plain-nan",
        "plain-int-key",
        "empty-list",
        "list-given-mapping",
        "model-given-string",
    ],
)
def test_every_mistake_is_one_line_at_its_key_path(change, line):
    assert _line(change) == line


def test_the_error_names_the_file_and_the_callers_key_path_and_class():
    e = _bad(lambda d: d.update(budget="x"), path="s.yaml", where="search", error=BatchFileError)
    assert (
        type(e) is BatchFileError
        and str(e) == "s.yaml: search.budget: expected a budget in euros > 0, got a string ('x')"
    )
    with pytest.raises(PlanFormatError) as ei:
        validate([1], SearchIn, path="s.yaml")
    assert (
        str(ei.value) == "s.yaml: expected a search (asi_search: 1, budget: euros, candidates: [...]), got a list of 1"
    )
    with pytest.raises(PlanFormatError, match=r"^expected a string key, got a number \(1\)$"):
        validate({1: 2}, SearchIn)


def test_require_version_comes_first_and_says_newer():
    for data, message in [
        ({}, "missing required key (the format version; expected asi_search: 1)"),
        ({"asi_search": "1"}, "expected format version 1 (a whole number), got a string ('1')"),
        ({"asi_search": True}, "expected format version 1 (a whole number), got a boolean (true)"),
        ({"asi_search": 2, "new_key": 1}, "format version 2 is newer than this asi-design supports (1)"),
        ({"asi_search": 0}, "unknown format version 0; expected 1"),
    ]:
        with pytest.raises(PlanFormatError) as ei:
            require_version(data, "asi_search", 1, path="s.yaml")
        assert (ei.value.where, ei.value.message) == ("asi_search", message)
    assert require_version({"asi_search": 1}, "asi_search", 1) == 1


def test_a_fixed_length_tuple_is_refused_when_the_model_is_first_used():
    """msgspec mis-checks ``tuple[A, B]`` in a union with a bounded number; models use ``two()``."""

    class Bad(Model, frozen=True, kw_only=True):
        size: Annotated[float, finite(gt=0)] | tuple[float, float] | None = None

    with pytest.raises(TypeError, match=r"Bad.size: a fixed-length tuple .* two\(\.\.\.\)"):
        validate({"size": 1}, Bad)
    with pytest.raises(TypeError):  # still refused on a second try
        validate({"size": 1}, Bad)


def test_plain_data_is_finite_with_string_keys():
    assert plain({"a": [1, 2.5, None, True, "x", {"b": []}]}) == {"a": [1, 2.5, None, True, "x", {"b": []}]}
    import datetime

    for v, where, message in [
        ({"a": [1, float("-inf")]}, "e.a[1]", "expected a number, got -inf (numbers must be finite)"),
        ({"a": {2: 1}}, "e.a", "expected a string key, got a number (2)"),
        ({"d": datetime.date(2021, 2, 3)}, "e.d", "expected plain data (number, string, list, mapping), got a date"),
    ]:
        with pytest.raises(Invalid) as ei:
            plain(v, "e")
        assert (ei.value.where, ei.value.message) == (where, message)


def test_whole_numbers_are_read_in_decimal_only(tmp_path):
    """``010`` would be 8 in YAML 1.1: it stays the text "010" (an id keeps its digits; a width is refused)."""
    p = tmp_path / "s.yaml"
    p.write_text("asi_search: 1\nbudget: 010\ncandidates: [{id: 010, kind: k, cost: 1_000}]\n")
    data = load_yaml_data(p)
    assert data["budget"] == "010" and data["candidates"][0]["id"] == "010" and data["candidates"][0]["cost"] == "1_000"
    with pytest.raises(PlanFormatError, match=r"^budget: expected a budget in euros > 0, got a string \('010'\)$"):
        validate(data, SearchIn)
    p.write_text("a: [12, -3, 0, +4, 0x1F, 1:30, 2.5]\n")
    assert load_yaml_data(p) == {"a": [12, -3, 0, 4, "0x1F", "1:30", 2.5]}


def test_only_io_imports_the_validation_and_yaml_libraries():
    """Heavy or parsing dependencies stay at the edge: asi_design/io (tests/test_architecture.py has the rest)."""
    root = Path(__file__).resolve().parents[2] / "asi_design"
    wrong = []
    for path in sorted(root.rglob("*.py")):
        if path.parent.name == "io" and path.parent.parent == root:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else ([node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            )
            wrong += [
                f"{path.relative_to(root)}: {n}" for n in names if n.split(".")[0] in ("yaml", "msgspec", "pydantic")
            ]
    assert wrong == []


def test_msgspec_reports_paths_the_way_the_layer_parses_them():
    """The translation reads msgspec's message format; a msgspec that changed it fails here first."""

    class P(msgspec.Struct, forbid_unknown_fields=True):
        a: tuple[float, ...]

    for data, text in [
        ({"a": [1, "x"]}, "Expected `float`, got `str` - at `$.a[1]`"),
        ({"a": [], "b": 1}, "Object contains unknown field `b`"),
        ({}, "Object missing required field `a`"),
    ]:
        with pytest.raises(msgspec.ValidationError) as ei:
            msgspec.convert(data, P, strict=True)
        assert str(ei.value) == text
