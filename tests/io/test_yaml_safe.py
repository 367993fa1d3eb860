"""The plain reader (:func:`_plain_data`, from libyaml's events) against the node route it stands in for.

Every text below is read both ways: where the plain reader takes it, the values must be the
node route's exactly (types included: ``010`` stays text, ``1:30`` too, ``.inf`` is a float);
where it cannot (tags, merge keys, duplicates, complex keys, a second document), it must say so
and leave the text to the node route, whose refusal :func:`load_yaml_data` then reports.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from asi_design.core.errors import PlanFormatError
from asi_design.io import _yaml_safe
from asi_design.io._yaml_safe import load_yaml_data

pytestmark = pytest.mark.skipif(_yaml_safe._CParser is None, reason="PyYAML without libyaml")

ROOT = Path(__file__).resolve().parents[2]

PLAIN = [
    "a: 1\nb: 010\nc: 0x1F\nd: 1_000\ne: 1:30\nf: 1.5\ng: -1.5e+3\nh: .inf\ni: -.Inf\nj: .nan\n",
    "k: yes\nl: Off\nm: ~\nn: null\no: ''\np:\nq: '1'\nr: 1.0e+5\ns: 1_0.5\nt: 1:30.5\nu: -0\nv: +12\n",
    "u: [1, [2, {v: w}], {}, []]\n1: x\n+2: y\nTrue: z\n",
    "- 1\n- - 2\n  - {a: [3.25, '4']}\n",
    "",
    "# only a comment\n",
    "--- 3\n",
    "a: &x 1\nb: 2\n",
    "text: |\n  two\n  lines\nfolded: >\n  one\n  line\n",
]
NOT_PLAIN = [
    "a: !!str 1\n",
    "a: 2001-12-14\n",
    "<<: {a: 1}\n",
    "a: 1\na: 2\n",
    "1: a\n'1': b\n",
    "? [a]\n: 1\n",
    "---\na: 1\n---\nb: 2\n",
    "a: =\n",
    "name: " + "[" * 150 + "]" * 150 + "\n",
]


def _node_route(text: str):
    loader, node = _yaml_safe._compose(text)
    try:
        if node is None:
            return None
        _yaml_safe._inspect(node, aliased=loader.alias_count > 0)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


@pytest.mark.parametrize("text", PLAIN)
def test_plain_reader_gives_the_node_routes_values(text):
    plain = _yaml_safe._plain_data(text)
    assert _same(plain, _node_route(text)), (plain, _node_route(text))


@pytest.mark.parametrize("text", NOT_PLAIN)
def test_plain_reader_leaves_the_rest_to_the_node_route(text):
    with pytest.raises(_yaml_safe._NotPlain):
        _yaml_safe._plain_data(text)


@pytest.mark.parametrize(
    "path",
    sorted(p.relative_to(ROOT).as_posix() for p in [*ROOT.glob("examples/*.yaml"), *ROOT.glob("tests/data/*.yaml")]),
)
def test_shipped_files_read_the_same_both_ways(path):
    text = (ROOT / path).read_text()
    assert _same(_yaml_safe._plain_data(text), _node_route(text))


def test_refusals_keep_their_words_through_the_plain_reader(tmp_path):
    f = tmp_path / "dup.yaml"
    f.write_text("asi_layout: 1\nname: x\nname: y\n")
    with pytest.raises(PlanFormatError, match=r"name: duplicate key 'name' at line 3 \(first at line 2\)"):
        load_yaml_data(f)
    f.write_text("a: [1, 2\n")
    with pytest.raises(PlanFormatError, match="YAML syntax error at line 2"):
        load_yaml_data(f)
    f.write_text("a: !!python/name:os.system\n")
    with pytest.raises(PlanFormatError, match=r"refusing YAML tag !!python/name:os\.system"):
        load_yaml_data(f)
