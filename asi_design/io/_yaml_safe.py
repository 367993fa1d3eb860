"""Reading YAML that anyone may have written: plain data only, bounded in size and aliases.

Plans, batch files and IFC sidecars all come through :func:`load_yaml_data`: no ``!!python``
or other custom tags, a bounded number of aliases and a bounded expanded size (so a "billion
laughs" file cannot exhaust memory), no duplicate keys, files capped at :data:`MAX_BYTES`.
Every refusal is a :class:`~asi_design.core.errors.PlanFormatError` naming the file and, where
there is one, the key path. What the loaded data must look like is checked afterwards, by the
models of :mod:`asi_design.io.schema`.

Whole numbers are read in plain decimal only (``12``, ``-3``, ``0``). YAML 1.1 also reads
``010`` as 8, ``0x1F`` as 31, ``1_000`` as 1000 and ``1:30`` as 90; here those stay text, so an
id written ``010`` is the id ``"010"`` and a width written ``010`` is refused rather than read as
8 metres.

A file that can hold no alias (no ``*`` in it) and no character PyYAML's reader refuses is
read from libyaml's C parser's events when PyYAML has it (:func:`_plain_data`): plain scalars
resolved by the same rules, lists and mappings built as the events arrive, duplicate keys
refused. Building PyYAML's node graph first, with two position marks per value, costs more
than the parse itself (a plan with 20,000 walls: 8 s in the Python parser, 2.1 s composed in C
and constructed, 0.4 s from the events). Anything out of the plain (an explicit tag, a merge key,
a complex key, a timestamp, a second document, deep nesting, any parser error) is read again by
the node route, so every refusal keeps its message and every value its meaning.

>>> _DECIMAL_INT.match("010") is None, _DECIMAL_INT.match("-12") is not None
(True, True)
"""

from __future__ import annotations

import contextlib
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from asi_design.core.errors import PlanFormatError

__all__ = [
    "MAX_ALIASES",
    "MAX_BYTES",
    "MAX_NODES",
    "describe_kind",
    "load_input_file",
    "load_sidecar_data",
    "load_yaml_data",
]

MAX_BYTES = 20 * 1024 * 1024
MAX_ALIASES = 100  # hand-written plans use a few anchors at most
MAX_NODES = 1_000_000  # expanded size (aliases counted every time they are used)
_SAFE_TAGS = {
    f"tag:yaml.org,2002:{t}" for t in ("str", "int", "float", "bool", "null", "seq", "map", "merge", "timestamp")
}
_INT_TAG = "tag:yaml.org,2002:int"
_DECIMAL_INT = re.compile(r"^[-+]?(?:0|[1-9][0-9]*)$")


def _decimal_resolvers() -> dict:
    """SafeLoader's implicit resolvers with its YAML 1.1 int rule (octal, hex, 1_000, 1:30) made decimal only."""
    return {
        first: [(tag, _DECIMAL_INT if tag == _INT_TAG else rx) for tag, rx in rules]
        for first, rules in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }


# ---------------------------------------------------------------------- safe YAML
class _PlanLoader(yaml.SafeLoader):
    """A SafeLoader that also refuses alias bombs; tags and duplicates are checked after composing."""

    yaml_implicit_resolvers = _decimal_resolvers()

    def __init__(self, stream: str):
        super().__init__(stream)
        self.alias_count = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            self.alias_count += 1
            if self.alias_count > MAX_ALIASES:
                mark = self.peek_event().start_mark
                raise _Refused(
                    f"more than {MAX_ALIASES} YAML aliases (line {mark.line + 1}); refusing a possible alias bomb", None
                )
        return super().compose_node(parent, index)


_CParser = getattr(yaml, "CSafeLoader", None)  # None without libyaml: the Python parser only


if _CParser is not None:

    class _CPlanLoader(_CParser):  # type: ignore[misc, valid-type]
        """libyaml's parser with :class:`_PlanLoader`'s resolvers, for files that hold no alias."""

        yaml_implicit_resolvers = _PlanLoader.yaml_implicit_resolvers
        alias_count = 0


def _compose(text: str):
    """``(loader, root node)`` of ``text``: the C parser where it applies, else :class:`_PlanLoader`.

    The C parser cannot count aliases while it composes, so a text with a ``*`` (maybe an alias)
    takes the Python parser, as does one with a character the Python reader refuses; a C parser
    error is parsed again in Python, whose messages the refusals have always quoted.
    """
    loader: Any
    if _CParser is not None and "*" not in text and not yaml.reader.Reader.NON_PRINTABLE.search(text):
        loader = _CPlanLoader(text)
        try:
            return loader, loader.get_single_node()
        except yaml.YAMLError:
            loader.dispose()
    loader = _PlanLoader(text)
    try:
        return loader, loader.get_single_node()
    except BaseException:
        loader.dispose()
        raise


class _NotPlain(Exception):
    """What :func:`_plain_data` leaves to the node route (which reads or refuses it exactly)."""


_PLAIN_DEPTH = 100  # deeper than any plan; the node route then gives its "nested too deeply"
_NO_KEY = object()
_STR, _NULL, _BOOL, _FLOAT = (f"tag:yaml.org,2002:{t}" for t in ("str", "null", "bool", "float"))


def _rules() -> tuple[dict, tuple]:
    """:class:`_PlanLoader`'s implicit resolvers by first character, each list ending in the wildcard ones."""
    table = _PlanLoader.yaml_implicit_resolvers
    wild = tuple(table.get(None, ()))
    return {first: tuple(rules) + wild for first, rules in table.items() if first is not None}, wild


def _float(value: str) -> float:
    """SafeConstructor's ``construct_yaml_float`` on a value its float rule matched."""
    value = value.replace("_", "").lower()
    sign = -1 if value[0] == "-" else +1
    if value[0] in "+-":
        value = value[1:]
    if value == ".inf":
        return sign * float("inf")
    if value == ".nan":
        return float("nan")
    if ":" in value:
        total, base = 0.0, 1
        for digit in reversed([float(part) for part in value.split(":")]):
            total += digit * base
            base *= 60
        return sign * total
    return sign * float(value)


def _scalar(event, rules: dict, wild: tuple) -> Any:
    """The value of a plain or quoted scalar event with no tag, as SafeLoader would construct it."""
    value = event.value
    if event.tag is not None:
        raise _NotPlain
    if not event.implicit[0]:
        return value  # quoted: a string
    tag = next((t for t, rx in rules.get(value[:1], wild) if rx.match(value)), _STR)
    if tag == _STR:
        return value
    if tag == _INT_TAG:
        return int(value)  # the rule matched decimal digits only
    if tag == _FLOAT:
        return _float(value)
    if tag == _NULL:
        return None
    if tag == _BOOL:
        return yaml.constructor.SafeConstructor.bool_values[value.lower()]
    raise _NotPlain  # merge keys, timestamps, "=": the node route


class _Mapping:
    """A mapping being read: its dict, the raw keys seen (duplicates), the key awaiting its value."""

    __slots__ = ("data", "key", "seen")

    def __init__(self) -> None:
        self.data: dict = {}
        self.seen: set[str] = set()
        self.key: Any = _NO_KEY


def _plain_data(text: str) -> Any:
    """``text``'s data built straight from the C parser's events, or :class:`_NotPlain`."""
    rules, wild = _rules()
    loader = _CPlanLoader(text)
    get = loader.get_event
    try:
        get()  # the stream's start
        event = get()
        if type(event) is yaml.StreamEndEvent:
            return None
        if type(event) is not yaml.DocumentStartEvent:
            raise _NotPlain
        stack: list = []  # lists and _Mappings being read
        root: Any = _NO_KEY
        while root is _NO_KEY:
            event = get()
            kind = type(event)
            if kind is yaml.ScalarEvent:
                value = _scalar(event, rules, wild)
                if not stack:
                    root = value
                    continue
                top = stack[-1]
                if type(top) is list:
                    top.append(value)
                elif top.key is _NO_KEY:
                    if event.value in top.seen:
                        raise _NotPlain  # a duplicate key: the node route names both lines
                    top.seen.add(event.value)
                    top.key = value
                else:
                    top.data[top.key] = value
                    top.key = _NO_KEY
            elif kind is yaml.SequenceStartEvent or kind is yaml.MappingStartEvent:
                if event.tag is not None or len(stack) >= _PLAIN_DEPTH:
                    raise _NotPlain
                frame: Any = [] if kind is yaml.SequenceStartEvent else _Mapping()
                new = frame if type(frame) is list else frame.data
                if stack:
                    top = stack[-1]
                    if type(top) is list:
                        top.append(new)
                    elif top.key is _NO_KEY:
                        raise _NotPlain  # a list or mapping as a key
                    else:
                        top.data[top.key] = new
                        top.key = _NO_KEY
                stack.append(frame)
            elif kind is yaml.SequenceEndEvent or kind is yaml.MappingEndEvent:
                done = stack.pop()
                if not stack:
                    root = done if type(done) is list else done.data
            else:  # an alias, or what the parser should never send
                raise _NotPlain
        if type(get()) is not yaml.DocumentEndEvent or type(get()) is not yaml.StreamEndEvent:
            raise _NotPlain  # a second document: the node route refuses it
        return root
    finally:
        loader.dispose()


class _Refused(Exception):
    def __init__(self, message: str, where: str | None):
        super().__init__(message)
        self.message, self.where = message, where


def _short_tag(tag: str) -> str:
    return "!!" + tag[len("tag:yaml.org,2002:") :] if tag.startswith("tag:yaml.org,2002:") else tag


def _inspect(root: yaml.Node, *, aliased: bool) -> None:
    """Refuse unsafe tags, duplicate keys, recursion and oversized expansions in the node graph.

    Without aliases the size is bounded by :data:`MAX_BYTES`, so only aliased files are measured.
    """
    sizes: dict[int, int] = {}
    active: set[int] = set()

    def walk(node: yaml.Node, where: str) -> int:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in active:
            raise _Refused("recursive YAML structure (an alias refers to its own anchor)", where or None)
        tag = node.tag
        if tag not in _SAFE_TAGS:
            short = _short_tag(tag)
            why = "Python objects are never loaded" if "python/" in tag else "plans are plain YAML data"
            raise _Refused(f"refusing YAML tag {short} at line {node.start_mark.line + 1}: {why}", where or None)
        active.add(key)
        total = 1
        if isinstance(node, yaml.SequenceNode):
            for i, child in enumerate(node.value):
                total += walk(child, f"{where}[{i}]")
        elif isinstance(node, yaml.MappingNode):
            seen: dict[str, int] = {}
            for k, v in node.value:
                name = k.value if isinstance(k, yaml.ScalarNode) else "?"
                inner = f"{where}.{name}" if where else name
                if isinstance(k, yaml.ScalarNode) and k.tag != "tag:yaml.org,2002:merge":
                    line = k.start_mark.line + 1
                    if name in seen:
                        raise _Refused(f"duplicate key {name!r} at line {line} (first at line {seen[name]})", inner)
                    seen[name] = line
                total += walk(k, where) + walk(v, inner)
        active.discard(key)
        sizes[key] = total
        if aliased and total > MAX_NODES:
            raise _Refused(f"YAML expands to more than {MAX_NODES:,} values; refusing a possible alias bomb", None)
        return total

    walk(root, "")


def load_input_file(path: Path, error: type[PlanFormatError], what: str) -> Any:
    """:func:`load_yaml_data` for a file that is not a plan (a batch or search file): a missing
    file, a folder and every YAML problem raised as ``error`` naming the file; ``what`` is
    its kind in the message (``a batch file``)."""
    if not path.exists():
        raise error("file not found", path=str(path))
    if path.is_dir():
        raise error(f"is a directory, not {what}", path=str(path))
    try:
        return load_yaml_data(path)
    except PlanFormatError as exc:
        raise error(exc.message, path=str(path), where=exc.where) from None


def load_sidecar_data(path: Path) -> Any:
    """A sidecar's data (an IFC or DXF sidecar), ``{}`` for an empty file: :func:`load_input_file`'s
    guards, a missing one called a missing sidecar."""
    if not path.exists():
        raise PlanFormatError("sidecar file not found", path=str(path))
    data = load_input_file(path, PlanFormatError, "a sidecar file")
    return {} if data is None else data


def load_yaml_data(path: Path) -> Any:
    """Parse a YAML file with the guards plans get (size cap, alias bombs, no custom tags).

    Batch files and IFC sidecars are user input too, so they go through this as well.
    """
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise PlanFormatError(f"cannot read file: {exc.strerror or exc}", path=str(path)) from None
    if size > MAX_BYTES:
        raise PlanFormatError(
            f"file is {size / 2**20:.1f} MB; plans larger than {MAX_BYTES // 2**20} MB are refused", path=str(path)
        )
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise PlanFormatError(f"cannot read file: {exc.strerror or exc}", path=str(path)) from None
    text = _decode(raw, path)
    if _CParser is not None and "*" not in text and not yaml.reader.Reader.NON_PRINTABLE.search(text):
        # what the plain reader leaves, the node route reads again (and refuses in its own words)
        with contextlib.suppress(_NotPlain, yaml.YAMLError, ValueError, TypeError, KeyError, OverflowError):
            return _plain_data(text)
    loader = None
    try:
        loader, node = _compose(text)
        if node is None:
            return None
        _inspect(node, aliased=loader.alias_count > 0)
        return loader.construct_document(node)
    except _Refused as exc:
        raise PlanFormatError(exc.message, path=str(path), where=exc.where) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = exc.problem or exc.context or "invalid YAML"
        raise PlanFormatError(f"YAML syntax error{at}: {problem}", path=str(path)) from None
    except yaml.YAMLError as exc:  # reader errors: control characters and the like
        raise PlanFormatError(f"not a YAML text file: {str(exc).splitlines()[0]}", path=str(path)) from None
    except RecursionError:
        raise PlanFormatError("YAML is nested too deeply", path=str(path)) from None
    except (ValueError, TypeError, OverflowError) as exc:  # a value PyYAML resolves but cannot build (2021-02-30)
        raise PlanFormatError(f"invalid YAML value: {exc}", path=str(path)) from None
    finally:
        if loader is not None:
            loader.dispose()


def _decode(raw: bytes, path: Path) -> str:
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        encoding = "utf-16"
    else:
        if b"\x00" in raw:
            raise PlanFormatError("binary file, not a YAML text file", path=str(path))
        encoding = "utf-8-sig"
    try:
        return raw.decode(encoding)
    except UnicodeDecodeError as exc:
        raise PlanFormatError(
            f"not UTF-8 text (undecodable byte at offset {exc.start}); expected a YAML text file", path=str(path)
        ) from None


def describe_kind(v: Any) -> str:
    """How an error message names what it found instead (``a list of 3``, ``a string ('x')``)."""
    if v is None:
        return "nothing (null)"
    if isinstance(v, bool):
        return f"a boolean ({str(v).lower()})"
    if isinstance(v, (int, float)):
        return f"a number ({v!r})"
    if isinstance(v, str):
        return f"a string ({v[:40]!r})"
    if isinstance(v, list):
        return f"a list of {len(v)}"
    if isinstance(v, Mapping):
        return "a mapping"
    return f"a {type(v).__name__}"
