"""msgspec's validation errors, said the project's way: the key path, what was wanted, what was found.

msgspec reports the first problem as one string, ``Expected `float`, got `str` - at `$.exits[1].width```.
It names the path but neither the value nor what the field means, so :func:`explain` reads the
value back from the data at that path and the wording from the model's annotations (the
``description`` and ``hint`` of :func:`~asi_design.io.schema.about`, a model's ``WHAT``), and says
``exits[1].width: expected a positive width, got a string ('wide')``.

msgspec's paths are already the project's, less the ``$``:

>>> _where(_steps(".exits[1].at[0]"))
'exits[1].at[0]'
"""

from __future__ import annotations

import functools
import re
import sys
import types
import typing
from typing import Annotated, Any, Literal

import msgspec

from asi_design.core.registry import suggest
from asi_design.io._yaml_safe import describe_kind

__all__ = ["explain", "field_types", "refuse_fixed_tuples"]

_AT = re.compile(r"^(?P<msg>.*?)(?: - at (?:`(?P<key>key)` in )?`\$(?P<path>[^`]*)`)?$", re.S)
_STEP = re.compile(r"\.([^.\[\]]+)|\[(\d+)\]")
_UNKNOWN = re.compile(r"^Object contains unknown field `(?P<key>.*)`$", re.S)
_MISSING = re.compile(r"^Object missing required field `(?P<key>.*)`$", re.S)
_BOUND = re.compile(r"^Expected `(?:float|int)` [<>]=? |^Number out of range")
_NONE = object()


def explain(exc: msgspec.ValidationError, data: Any, model: type) -> tuple[str, str]:
    """``(key path, message)`` for the error msgspec raised converting ``data`` to ``model``."""
    m = _AT.match(str(exc))
    assert m is not None  # every string matches: the path is optional
    msg, steps = m.group("msg"), _steps(m.group("path") or "")
    where = _where(steps)
    cause = exc.__cause__
    if cause is not None and hasattr(cause, "where"):  # a model's own check (schema.Invalid)
        return _join(where, cause.where), str(cause)
    value = _value(data, steps)
    ann = _annotation(model, steps)
    if (u := _UNKNOWN.match(msg)) is not None:
        key, fields = u.group("key"), _fields(ann)
        return _join(where, key), f"unknown key {key!r}{suggest(key, fields, cutoff=0.6)}"
    if (u := _MISSING.match(msg)) is not None:
        key = u.group("key")
        return _join(where, key), _missing(_field(ann, key))
    if m.group("key"):
        bad = next((k for k in value if not isinstance(k, str)), None) if isinstance(value, dict) else None
        return where, f"expected a string key, got {describe_kind(bad)}"
    if value is None and steps and isinstance(steps[-1], str):
        return where, _missing(ann)
    if msg.startswith("Invalid enum value") and isinstance(value, str):
        noun, options = _choice(ann)
        close = suggest(value, options)
        return where, (
            f"unknown {noun} {value!r}; expected one of {', '.join(options)}"
            f"{close if close.startswith(' (did you mean') else ''}"
        )
    return where, f"expected {_what(ann)}, got {_found(value, msg)}"


# ---------------------------------------------------------------------- paths and values
def _steps(path: str) -> list[str | int]:
    return [name if name else int(index) for name, index in _STEP.findall(path)]


def _where(steps: list[str | int]) -> str:
    return "".join(f"[{s}]" if isinstance(s, int) else (f".{s}" if i else s) for i, s in enumerate(steps))


def _join(where: str, sub: str) -> str:
    if not sub:
        return where
    return f"{where}{sub}" if not where or sub.startswith("[") else f"{where}.{sub}"


def _value(data: Any, steps: list[str | int]) -> Any:
    for s in steps:
        try:
            data = data[s]
        except (KeyError, IndexError, TypeError):
            return _NONE
    return data


def _found(v: Any, msg: str) -> str:
    if isinstance(v, str) and not v.strip():
        return "an empty string"
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        text = repr(v) if len(repr(v)) <= 24 else f"{str(v)[:12]}... ({len(str(abs(v)))} digits)"
        if v != v or abs(v) > sys.float_info.max:  # nan, inf, or a whole number no float holds
            return f"{text} (numbers must be finite)"
        if _BOUND.match(msg):
            return text
    return describe_kind(v)


# ---------------------------------------------------------------------- the model's annotations
def _layers(ann: Any) -> tuple[Any, list[msgspec.Meta]]:
    """``ann`` without its ``Annotated`` wrappers, and their metadata, outermost first."""
    metas: list[msgspec.Meta] = []
    while typing.get_origin(ann) is Annotated:
        metas = [m for m in reversed(ann.__metadata__) if isinstance(m, msgspec.Meta)] + metas
        ann = typing.get_args(ann)[0]
    return ann, metas


def _arms(ann: Any) -> list[Any]:
    if typing.get_origin(ann) in (typing.Union, types.UnionType):
        return [a for a in typing.get_args(ann) if a is not type(None)]
    return [ann]


def _is_struct(t: Any) -> bool:
    return isinstance(t, type) and issubclass(t, msgspec.Struct)


def _arm(ann: Any, step: str | int) -> Any:
    """The union arm (or the type itself) a step into the value goes through, Annotated stripped."""
    core, _ = _layers(ann)
    for arm in _arms(core):
        inner, _ = _layers(arm)
        if len(_arms(inner)) > 1:
            inner = _arm(inner, step)
        origin = typing.get_origin(inner) or inner
        if isinstance(step, str) and (_is_struct(inner) or origin is dict):
            return inner
        if isinstance(step, int) and origin in (tuple, list):
            return inner
    return None


@functools.cache
def field_types(cls: Any) -> dict[str, Any]:
    """A model's fields and their annotations as msgspec resolves them (``Annotated`` kept), once per model."""
    return {f.name: f.type for f in msgspec.structs.fields(cls)}


_hints = field_types


def _annotation(model: type, steps: list[str | int]) -> Any:
    """The annotation of the value at ``steps`` (the model itself for the root), or None."""
    ann: Any = model
    for s in steps:
        t = _arm(ann, s)
        if t is None:
            return None
        args = typing.get_args(t)
        if isinstance(s, str):
            ann = _hints(t).get(s) if _is_struct(t) else (args[1] if len(args) == 2 else Any)
        else:
            ann = args[0] if args else Any
    return ann


def _fields(ann: Any) -> list[str]:
    t = _arm(ann, "")
    return list(t.__struct_fields__) if _is_struct(t) else []


def _field(ann: Any, key: str) -> Any:
    t = _arm(ann, "")
    return _hints(t).get(key) if _is_struct(t) else None


def _what(ann: Any) -> str:
    if ann is None:
        return "something else"
    core, metas = _layers(ann)
    for m in metas:
        if m.description:
            return m.description
    arms = _arms(core)
    if len(arms) > 1:
        return " or ".join(_what(a) for a in arms)
    if arms[0] is not core:  # X | None
        return _what(arms[0])
    if _is_struct(core):
        return core.WHAT
    origin = typing.get_origin(core) or core
    if typing.get_origin(core) is Literal:
        return f"one of {', '.join(map(str, typing.get_args(core)))}"
    return {
        tuple: "a list",
        list: "a list",
        dict: "a mapping",
        float: "a number",
        int: "a whole number",
        str: "a string",
        bool: "true or false",
    }.get(origin, "something else")


def _missing(ann: Any) -> str:
    _, metas = _layers(ann) if ann is not None else (None, [])
    hint = next((m.extra["hint"] for m in metas if m.extra and m.extra.get("hint")), None)
    return f"missing required key ({hint or _what(ann)})"


def _choice(ann: Any) -> tuple[str, list[str]]:
    core, metas = _layers(ann)
    noun = next((m.extra["noun"] for m in metas if m.extra and "noun" in m.extra), "value")
    for arm in _arms(core):
        inner, more = _layers(arm)
        noun = next((m.extra["noun"] for m in more if m.extra and "noun" in m.extra), noun)
        if typing.get_origin(inner) is Literal:
            return noun, [str(o) for o in typing.get_args(inner)]
    return noun, []


# ---------------------------------------------------------------------- guarding msgspec
_CHECKED: set[type] = set()


def refuse_fixed_tuples(model: type) -> None:
    """Refuse a model that uses ``tuple[A, B]``: :func:`~asi_design.io.schema.two` says why and what instead.

    msgspec (0.19 to 0.23 at least) mis-checks a fixed-length tuple in a union with a bounded
    number: the bound is read as 5e-324 and the length as an address, and the interpreter may
    crash later. Refusing the annotation when a model is first used keeps that out for good.
    """
    if model in _CHECKED:
        return
    _CHECKED.add(model)
    seen: set[int] = set()

    def walk(ann: Any, where: str) -> None:
        if id(ann) in seen:
            return
        seen.add(id(ann))
        core, _ = _layers(ann)
        if _is_struct(core):
            for name, a in _hints(core).items():
                walk(a, f"{core.__name__}.{name}")
            return
        args = typing.get_args(core)
        if (typing.get_origin(core) is tuple) and args and args[-1] is not Ellipsis:
            _CHECKED.discard(model)
            raise TypeError(
                f"{where}: a fixed-length tuple ({core}) in an input model; "
                "write Annotated[tuple[X, ...], two(...)] (msgspec mis-checks fixed-length tuples)"
            )
        for a in args:
            if a is not Ellipsis:
                walk(a, where)

    walk(model, model.__name__)
