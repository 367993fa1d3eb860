"""Markdown tables of a dataclass's fields, so that a document listing them is written from the class.

A plugin author builds ``FloorPlan``, ``Obstacle``, ``Metric`` ... by keyword and reads
``EpisodeRecord`` and ``RunContext``; the document that lists their fields would drift the day a
field is added. :func:`dataclass_markdown` renders one class as its constructor's signature, the
first paragraph of its docstring and a table of its fields (name, type as annotated, default,
meaning), and :func:`dataclasses_markdown` several in a row, so a test can compare the document
with what the classes say now (``tests/plugins/test_plugin_docs.py`` does for docs/plugins.md,
and rewrites it when run with ``ASI_WRITE_DOCS=1``).

A field's meaning is its entry under ``Attributes:`` in the class docstring (Google style; an
entry may name several fields, ``grid, nav: ...``), else the comment at the end of its line in
the class body (``protected: bool = False  # ...``), else empty.

>>> from dataclasses import dataclass
>>> @dataclass(frozen=True, kw_only=True)
... class Post:
...     '''A post on the floor.
...
...     Attributes:
...         at: centre, metres.
...         radius: metres; None: the plan's default.
...     '''
...     at: tuple[float, float]
...     radius: float | None = None
>>> print(dataclass_markdown(Post, heading="####"))
#### `Post`
<BLANKLINE>
`Post(*, at, radius=None)`: A post on the floor.
<BLANKLINE>
| field | type | default | meaning |
|---|---|---|---|
| `at` | `tuple[float, float]` | required | centre, metres. |
| `radius` | `float \\| None` | `None` | metres; None: the plan's default. |
"""

from __future__ import annotations

import dataclasses
import inspect
import io
import re
import textwrap
import tokenize
from collections.abc import Iterable
from typing import Any

__all__ = ["attribute_docs", "dataclass_markdown", "dataclasses_markdown", "field_type", "signature_text"]

_ROLE = re.compile(r":[a-z]+:`~?([^`<]*?)(?:\s*<[^>]*>)?`")  # :class:`~a.b.C` -> C
_ENTRY = re.compile(r"^(\w+(?:\s*,\s*\w+)*)\s*:\s*(.*)$")


def _md(text: str) -> str:
    """reStructuredText inline markup as Markdown: ``x`` -> `x`, :class:`~a.B` -> `B`."""
    text = _ROLE.sub(lambda m: f"`{m.group(1).rsplit('.', 1)[-1] if '~' in m.group(0) else m.group(1)}`", text)
    return text.replace("``", "`")


def _cell(text: str) -> str:
    """``text`` safe in a Markdown table cell: one line, pipes escaped."""
    return " ".join(text.split()).replace("|", "\\|")


def field_type(f: dataclasses.Field) -> str:
    """The field's annotation as written (``tuple[Wall, ...]``, ``float | None``)."""
    t = f.type
    return t if isinstance(t, str) else getattr(t, "__name__", repr(t))


def _default(f: dataclasses.Field) -> str:
    if f.default is not dataclasses.MISSING:
        return f"`{f.default!r}`"
    factory = f.default_factory
    if factory is not dataclasses.MISSING:
        made = factory()
        return (
            f"`{made!r}`"
            if isinstance(made, (dict, list, tuple, set))
            else f"`{getattr(factory, '__name__', 'factory')}()`"
        )
    return "required"


def _init_fields(cls: type) -> list[dataclasses.Field]:
    return [f for f in dataclasses.fields(cls) if f.init]


def signature_text(cls: type) -> str:
    """``Name(a, *, b=1)``: the constructor as a call, keyword-only fields after the ``*``."""
    positional: list[str] = []
    keyword: list[str] = []
    for f in _init_fields(cls):
        d = f.default
        text = f.name if d is dataclasses.MISSING and f.default_factory is dataclasses.MISSING else None
        if text is None:
            text = f"{f.name}={d!r}" if d is not dataclasses.MISSING else f"{f.name}={_default(f).strip('`')}"
        (keyword if f.kw_only else positional).append(text)
    parts = positional + (["*"] + keyword if keyword else [])
    return f"{cls.__name__}({', '.join(parts)})"


def attribute_docs(cls: type) -> dict[str, str]:
    """Field name -> meaning: the docstring's ``Attributes:`` entries, else end-of-line comments."""
    out: dict[str, str] = {}
    doc = inspect.cleandoc(cls.__doc__ or "")
    lines = doc.splitlines()
    for k, line in enumerate(lines):
        if line.strip() != "Attributes:":
            continue
        base = len(line) - len(line.lstrip())
        entry: list[str] = []
        names: list[str] = []
        entry_indent = 0
        for raw in lines[k + 1 :] + [""]:
            indent = len(raw) - len(raw.lstrip())
            if raw.strip() and indent <= base:
                break
            m = _ENTRY.match(raw.strip())
            starts = raw.strip() and m is not None and (not entry or indent <= entry_indent)
            if starts or not raw.strip():
                for n in names:
                    out.setdefault(n, " ".join(entry))
                names, entry = [], []
                if not raw.strip():
                    continue
                assert m is not None
                entry_indent = indent
                names = [n.strip() for n in m.group(1).split(",")]
                entry = [m.group(2).strip()]
            else:
                entry.append(raw.strip())
        break
    for name, comment in _line_comments(cls).items():
        out.setdefault(name, comment)
    return {k: _md(v) for k, v in out.items() if v}


def _line_comments(cls: type) -> dict[str, str]:
    """``name: type = value  # comment`` in the class body -> {name: comment}."""
    try:
        source = textwrap.dedent(inspect.getsource(cls))
    except (OSError, TypeError):
        return {}
    names = {f.name for f in dataclasses.fields(cls)}
    out: dict[str, str] = {}
    current: str | None = None
    depth = 0
    try:
        for tok in tokenize.generate_tokens(io.StringIO(source).readline):
            if tok.type == tokenize.OP and tok.string in "([{":
                depth += 1
            elif tok.type == tokenize.OP and tok.string in ")]}":
                depth -= 1
            elif tok.type == tokenize.NAME and depth == 0 and tok.start[1] == 4 and tok.string in names:
                current = tok.string
            elif tok.type == tokenize.COMMENT and current is not None:
                out.setdefault(current, tok.string.lstrip("#").strip())
            elif tok.type == tokenize.NEWLINE:
                current = None
    except (tokenize.TokenError, IndentationError):
        return out
    return out


def _summary(cls: type) -> str:
    doc = inspect.cleandoc(cls.__doc__ or "")
    first = doc.split("\n\n", 1)[0]
    return _md(" ".join(first.split()))


def dataclass_markdown(cls: Any, *, heading: str = "####", module: str | None = None) -> str:
    """One class: a heading, its signature and summary, and the table of its constructor's fields.

    Args:
        cls: a dataclass.
        heading: the Markdown heading marks (``####``), or empty for none.
        module: the import path to show before the signature (``asi_design.plan``); none when omitted.
    """
    if not dataclasses.is_dataclass(cls) or not isinstance(cls, type):
        raise TypeError(f"{cls!r} is not a dataclass")
    docs = attribute_docs(cls)
    call = f"{module}.{signature_text(cls)}" if module else signature_text(cls)
    lines = [f"{heading} `{cls.__name__}`", ""] if heading else []
    lines += [
        f"`{call}`: {_summary(cls)}",
        "",
        "| field | type | default | meaning |",
        "|---|---|---|---|",
    ]
    for f in _init_fields(cls):
        meaning = _cell(docs.get(f.name, ""))
        lines.append(
            f"| `{f.name}` | `{_cell(field_type(f))}` | {_cell(_default(f))} | {meaning} |".replace("|  |", "| |")
        )
    return "\n".join(lines)


def dataclasses_markdown(classes: Iterable[Any], *, heading: str = "####") -> str:
    """:func:`dataclass_markdown` for each class (or ``(class, module)`` pair), separated by blank lines."""
    parts = []
    for item in classes:
        cls, module = item if isinstance(item, tuple) else (item, None)
        parts.append(dataclass_markdown(cls, heading=heading, module=module))
    return "\n\n".join(parts)
