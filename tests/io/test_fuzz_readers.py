"""Fuzzed readers: mutated and truncated YAML, USD (usda text), IFC (STEP text) and DXF plans.

Plan files come from anyone. Each example takes a real input (the shipped office, the test
plans, a plan with design elements, models built with ifcopenshell.api, a foreign USD export,
the writer's own USD), applies one to three
mutations (cut it short, delete or duplicate a span, insert junk or bytes that are not UTF-8,
swap a number for an absurd one, swap a word for another of the file) and runs
``asi-design validate`` on it, which reads the file with its errors kept and then runs the whole
design check. Whatever the input, the command must end in a valid plan (exit 0, "OK") or in one
line on stderr naming the file (exit 2, or 3 when a design element's own code fails), never a
traceback and never a C++ diagnostic, and each example within 10 s.

Hypothesis runs :data:`EXAMPLES` examples per reader, derandomized (the same cases on every run,
no example database), so ``make test`` stays reproducible; ``ASI_DESIGN_FUZZ_EXAMPLES`` raises
the count for a longer hunt. Each reader's test counts the cases it ran itself and fails if
Hypothesis ran fewer than :data:`EXAMPLES` (a strategy that stopped early), whatever order or
pytest-xdist worker the tests run in. (The count wraps the Hypothesis test rather than living
in it, so the test Hypothesis derives its fixed seed from, and with it the cases, stays as it was.)
"""

from __future__ import annotations

import contextlib
import functools
import io
import itertools
import os
import re
import signal
from datetime import timedelta
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from asi_design.cli import main
from asi_design.io.registry import load_plan, save_plan
from asi_design.plan.floorplan import ElementSpec
from asi_design.testing import reference_plan
from tests.conftest import SMALL_PLAN_YAML
from tests.io.ifc_models import box_model, fzk_model, office_model, openhouse_model
from tests.io.test_usd_foreign import foreign_stage
from tests.io.test_usd_plan import box_plan

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = int(os.environ.get("ASI_DESIGN_FUZZ_EXAMPLES", "300"))
CASE_SECONDS = 10
#: cases run per reader, counted by the reader's own test (which resets its entry when it starts)
RAN: dict[str, int] = {}

_NUMBER = re.compile(rb"-?\d+(?:\.\d+)?(?:[eE]-?\d+)?")
_WORD = re.compile(rb"[A-Za-z_][A-Za-z_]{2,}")
_ABSURD = [
    b"0",
    b"-1",
    b"-0.0",
    b"1e9",
    b"1e-9",
    b"nan",
    b"inf",
    b"-inf",
    b"99999999999999999999",
    b"3",
    b"",
    b"abc",
    b"0.001",
    b"2000000",
    b"1e308",
]
_JUNK = st.sampled_from(
    [
        b"[",
        b"]",
        b"{",
        b"}",
        b",",
        b":",
        b"-",
        b"'",
        b'"',
        b"\n",
        b"#",
        b"(",
        b")",
        b";",
        b"*",
        b"$",
        b"&a",
        b"*a",
        b"!!python/object:os.system",
        b"\xff\xfe",
        b"\x00",
        b"\t",
        b"  ",
        b"nan",
        b"1e400",
        b"IFCWALL",
        b"def Mesh",
        b"asi:id",
    ]
)


class _Sources(dict):
    """The inputs per reader; a short repr, so a failing example's report stays readable."""

    def __repr__(self) -> str:
        return f"<{sum(map(len, self.values()))} fuzz sources>"


class Case:
    """One mutated input: the file suffix, its bytes, and the mutations that made it (the repr)."""

    def __init__(self, source: int, suffix: str, data: bytes, ops: list[str]):
        self.source, self.suffix, self.data, self.ops = source, suffix, data, ops

    def __repr__(self) -> str:
        return f"Case(source {self.source}, {self.suffix}, {len(self.data)} bytes, {'; '.join(self.ops)})"


@pytest.fixture(scope="module")
def sources(tmp_path_factory) -> dict[str, list[tuple[str, bytes]]]:
    """The unmutated inputs per reader: (suffix, bytes) each."""
    d = tmp_path_factory.mktemp("fuzz-src")
    elements = (
        ElementSpec(kind="wing_wall", params={"at": [12, 7], "length": 1.5, "angle": 90}),
        ElementSpec(kind="lockable_room", params={"hiding_place": "hide-1", "delay": 10}),
        ElementSpec(kind="glazed_partition", params={"path": [[14, 0], [14, 5]]}),
    )
    with_elements = save_plan(reference_plan().replace(elements=elements), d / "elements.yaml")
    yaml = [
        (".yaml", (ROOT / "layouts" / "office.yaml").read_bytes()),
        (".yaml", SMALL_PLAN_YAML.encode()),
        (".yaml", with_elements.read_bytes()),
    ]
    usd = [
        (".usda", save_plan(box_plan(), d / "box.usda").read_bytes()),
        (".usda", foreign_stage(d / "foreign.usda").read_bytes()),
    ]
    ifc = [
        (".ifc", make(d / f"{make.__name__}.ifc").read_bytes())
        for make in (box_model, fzk_model, openhouse_model, office_model)
    ]
    dxf = [  # drawings as the DXF writer draws them (walls as lines, door blocks, exits by layer)
        (".dxf", save_plan(load_plan(ROOT / "layouts" / "office.yaml"), d / "office.dxf").read_bytes()),
        (".dxf", save_plan(reference_plan(), d / "reference.dxf").read_bytes()),
    ]
    return _Sources(yaml=yaml, usd=usd, ifc=ifc, dxf=dxf)


@st.composite
def mutated(draw, inputs: list[tuple[str, bytes]]) -> Case:
    source = draw(st.integers(0, len(inputs) - 1))
    suffix, data = inputs[source]
    ops = []
    for _ in range(draw(st.integers(1, 3))):
        n = len(data)
        op = draw(st.sampled_from(["cut", "delete", "insert", "number", "number", "word", "duplicate"]))
        i = draw(st.integers(0, n))
        j = min(n, i + draw(st.integers(0, 64)))
        if op == "cut":
            data = data[:i]
        elif op == "delete":
            data = data[:i] + data[j:]
        elif op == "insert":
            data = data[:i] + draw(_JUNK) + data[i:]
        elif op == "duplicate":
            data = data[:j] + data[i:j] + data[j:]
        else:
            tokens = list((_NUMBER if op == "number" else _WORD).finditer(data))
            if not tokens:
                continue
            m = tokens[draw(st.integers(0, len(tokens) - 1))]
            new = (
                draw(st.sampled_from(_ABSURD))
                if op == "number"
                else tokens[draw(st.integers(0, len(tokens) - 1))].group()
            )
            data = data[: m.start()] + new + data[m.end() :]
            ops.append(f"{op} {m.group()!r} at {m.start()} -> {new!r}")
            continue
        ops.append(f"{op} {i}..{j}")
    return Case(source, suffix, data, ops)


class _Timeout(Exception):
    pass


@contextlib.contextmanager
def _limit(seconds: int):
    def fire(*_):
        raise _Timeout(f"one case ran over {seconds} s")

    old = signal.signal(signal.SIGALRM, fire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


_count = itertools.count()


def _validate(tmp_path: Path, capfd, case: Case, reader: str) -> None:
    suffix, data = case.suffix, case.data
    path = tmp_path / f"case-{next(_count)}{suffix}"  # a new name each time: no reader may serve a cached file
    path.write_bytes(data)
    capfd.readouterr()
    out, err = io.StringIO(), io.StringIO()
    with _limit(CASE_SECONDS), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["validate", str(path)])
    _fd_out, fd_err = capfd.readouterr()  # what C++ code or a logger wrote straight to the descriptors
    RAN[reader] += 1
    lines = [ln for ln in (err.getvalue() + fd_err).splitlines() if ln.strip()]
    if code == 0:
        assert out.getvalue().rstrip().endswith("OK") and not lines, (code, lines)
        return
    assert code in (2, 3), (code, lines)
    assert len(lines) == 1, lines
    assert lines[0].startswith("asi-design: error: ") and str(path) in lines[0], lines
    assert "Traceback" not in lines[0]


_SETTINGS = settings(
    max_examples=EXAMPLES,
    deadline=timedelta(seconds=CASE_SECONDS),
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow, HealthCheck.data_too_large],
)


def _fuzz(reader: str):
    @_SETTINGS
    @given(data=st.data())
    def test(sources, tmp_path, capfd, data):
        _validate(tmp_path, capfd, data.draw(mutated(sources[reader]), label="case"), reader)

    @functools.wraps(test)
    def counted(*args, **kwargs):
        RAN[reader] = 0
        test(*args, **kwargs)
        assert RAN[reader] >= EXAMPLES, f"{RAN[reader]} {reader} cases ran, {EXAMPLES} asked for"

    counted.__name__ = f"test_fuzzed_{reader}_ends_in_a_plan_or_one_line"
    counted.__doc__ = (
        f"Mutated and truncated {reader.upper()} inputs: a valid plan or a one-line error, never a "
        f"traceback; and all {EXAMPLES} cases ran."
    )
    return counted


test_fuzzed_yaml_ends_in_a_plan_or_one_line = _fuzz("yaml")
test_fuzzed_usd_ends_in_a_plan_or_one_line = _fuzz("usd")
test_fuzzed_ifc_ends_in_a_plan_or_one_line = _fuzz("ifc")
test_fuzzed_dxf_ends_in_a_plan_or_one_line = _fuzz("dxf")
