"""Declared ranges for frozen configuration records: each bound sits on its field, one validator reads them all.

A configuration with dozens of numbers used to keep its ranges in lists of names inside
``__post_init__``, away from the fields: a new field was easy to leave unchecked, and nobody
could read a field's range where the field is declared. Here a field says what it accepts in its
dataclass metadata, next to its default::

    dt: float = field(default=0.1, metadata=number(gt=0, unit="s", doc="decision step"))

and :func:`check_fields` reads every field's :class:`Spec` and raises the caller's own error
type with one line naming the field, so ``SimConfig`` keeps raising ``SimulationError`` and
``TrainConfig`` ``AsiDesignError``. :func:`range_text` renders a spec for tables of fields, so a
document that lists them can be generated from (or checked against) the same metadata.

A spec checks one value (type, finiteness, bounds open or closed, choices, ``None`` for "off")
and at most one relation to another field of the same record (``at_most``); rules that tie
several fields together in other ways stay in the record's ``__post_init__``.

>>> from dataclasses import dataclass, field
>>> @dataclass(frozen=True, kw_only=True)
... class Walk:
...     speed: float = field(default=1.3, metadata=number(gt=0, unit="m/s", doc="walking speed"))
...     def __post_init__(self):
...         check_fields(self, error=ValueError, prefix="walk")
>>> Walk(speed=0)
Traceback (most recent call last):
...
ValueError: walk: speed must be a positive number, got 0
>>> range_text(spec_of(Walk, "speed"))
'> 0'
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from asi_design.core.registry import suggest

__all__ = [
    "Spec",
    "check_fields",
    "choice",
    "flag",
    "number",
    "range_text",
    "show_value",
    "spec_of",
    "specs",
    "text",
    "whole",
]

_KEY = "spec"  # the metadata key a field's Spec lives under
_KINDS = ("number", "whole", "flag", "choice", "text")


@dataclass(frozen=True, kw_only=True)
class Spec:
    """What one field accepts; build it with :func:`number`, :func:`whole`, :func:`flag`, :func:`choice` or :func:`text`.

    Attributes:
        kind: ``number`` (a finite real), ``whole`` (an integer), ``flag`` (``True``/``False``),
            ``choice`` (one of ``choices``) or ``text`` (a string).
        lo, hi: the bounds of a number or whole number; ``None``: unbounded on that side.
        lo_open, hi_open: the bound itself is excluded (``gt``/``lt`` rather than ``ge``/``le``).
        odd: a whole number must be odd (a ray fan with a centre ray).
        optional: ``None`` is accepted too.
        null: what ``None`` means, for messages and tables (``off``, ``the plan's count``).
        items: ``None`` for one value; ``"pair"`` for ``(lo, hi)`` with ``lo <= hi``, both
            meeting the bounds; ``"list"`` for any number of values meeting them.
        choices: the accepted values of a ``choice``, or a function returning them (for names a
            registry fills later).
        at_most: another field of the record this one may not exceed.
        unit, doc: for tables of fields: the unit and one line on what the field does.
    """

    kind: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    odd: bool = False
    optional: bool = False
    null: str = "off"
    items: str | None = None
    choices: tuple[str, ...] | Callable[[], Iterable[str]] = ()
    at_most: str = ""
    unit: str = ""
    doc: str = ""

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise ValueError(f"spec kind must be one of {', '.join(_KINDS)}, got {self.kind!r}")
        if self.items not in (None, "pair", "list"):
            raise ValueError(f"spec items must be None, 'pair' or 'list', got {self.items!r}")

    def options(self) -> tuple[str, ...]:
        """The accepted values of a ``choice`` (calling ``choices`` when it is a function)."""
        return tuple(self.choices() if callable(self.choices) else self.choices)

    def problem(self, value: Any) -> str | None:
        """Why ``value`` does not fit, as the end of "<field> ..." (``None`` when it fits).

        >>> number(ge=0, le=1)["spec"].problem(1.5)
        'must be a number within [0, 1], got 1.5'
        """
        if value is None and self.optional:
            return None
        if self.kind == "choice":
            options = self.options()
            return None if value in options else f"is unknown: {value!r}{suggest(str(value), options)}"
        if self.items is None:
            ok = self._fits(value)
        else:
            seq = isinstance(value, (list, tuple))
            ok = seq and all(self._fits(v) for v in value)
            if self.items == "pair":
                ok = ok and len(value) == 2 and value[0] <= value[1]
        return None if ok else f"must be {self.wanted()}, got {value!r}"

    def wanted(self) -> str:
        """What the field must be, in words: ``a positive number or null (off)``.

        >>> whole(ge=1, odd=True)["spec"].wanted()
        'an odd whole number >= 1'
        """
        if self.kind == "flag":
            one = "true or false"
        elif self.kind == "text":
            one = "a string"
        elif self.kind == "choice":
            one = "one of " + ", ".join(repr(o) for o in self.options())
        else:
            one = self._numeric_words(plural=self.items is not None)
        if self.items == "pair":
            one = f"a pair [lo, hi] of {one}, lo <= hi"
        elif self.items == "list":
            one = f"a list of {one}"
        return one + (f" or null ({self.null})" if self.optional else "")

    def _fits(self, v: Any) -> bool:
        if self.kind == "flag":
            return isinstance(v, bool)
        if self.kind == "text":
            return isinstance(v, str)
        t = type(v)  # the plain int and float first: a config is checked each time one is made
        if t is bool:
            return False
        if self.kind == "whole":
            if not (t is int or (isinstance(v, numbers.Integral) and not isinstance(v, bool))) or (
                self.odd and v % 2 == 0
            ):
                return False
        elif not (
            (t is float or t is int or (isinstance(v, numbers.Real) and not isinstance(v, bool))) and math.isfinite(v)
        ):
            return False
        if self.lo is not None and (v <= self.lo if self.lo_open else v < self.lo):
            return False
        return not (self.hi is not None and (v >= self.hi if self.hi_open else v > self.hi))

    def _numeric_words(self, *, plural: bool) -> str:
        whole_ = self.kind == "whole"
        if self.lo == 0 and self.lo_open and self.hi is None and not whole_ and not plural:
            return "a positive number"
        noun = ("odd " if self.odd else "") + ("whole number" if whole_ else "number")
        noun = noun + "s" if plural else ("an " if noun[0] in "aeiou" else "a ") + noun
        bounds = _bounds(self)
        if bounds:
            return f"{noun} {bounds}"
        return noun if whole_ else (f"finite {noun}" if plural else f"a finite {noun[2:]}")


def _num(x: float) -> str:
    return f"{x:g}"


def _bounds(spec: Spec) -> str:
    """``>= 0``, ``> 0``, ``<= 1``, ``within [0, 180]``, ``within (0, 1]`` or ``""``."""
    lo, hi = spec.lo, spec.hi
    if lo is not None and hi is not None:
        return f"within {'(' if spec.lo_open else '['}{_num(lo)}, {_num(hi)}{')' if spec.hi_open else ']'}"
    if lo is not None:
        return f"{'>' if spec.lo_open else '>='} {_num(lo)}"
    if hi is not None:
        return f"{'<' if spec.hi_open else '<='} {_num(hi)}"
    return ""


def _meta(spec: Spec) -> Mapping[str, Any]:
    return {_KEY: spec}


def _limits(gt: float | None, ge: float | None, lt: float | None, le: float | None) -> dict[str, Any]:
    if (gt is not None and ge is not None) or (lt is not None and le is not None):
        raise ValueError("give at most one lower bound (gt or ge) and one upper bound (lt or le)")
    return {
        "lo": gt if gt is not None else ge,
        "lo_open": gt is not None,
        "hi": lt if lt is not None else le,
        "hi_open": lt is not None,
    }


def number(
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    optional: bool = False,
    null: str = "off",
    items: str | None = None,
    at_most: str = "",
    unit: str = "",
    doc: str = "",
) -> Mapping[str, Any]:
    """Metadata for a finite real number, with optional bounds (``gt``/``lt`` open, ``ge``/``le`` closed).

    >>> number(gt=0, le=1)["spec"].wanted()
    'a number within (0, 1]'
    """
    return _meta(
        Spec(
            kind="number",
            optional=optional,
            null=null,
            items=items,
            at_most=at_most,
            unit=unit,
            doc=doc,
            **_limits(gt, ge, lt, le),
        )
    )


def whole(
    *,
    gt: int | None = None,
    ge: int | None = None,
    lt: int | None = None,
    le: int | None = None,
    odd: bool = False,
    optional: bool = False,
    null: str = "off",
    items: str | None = None,
    unit: str = "",
    doc: str = "",
) -> Mapping[str, Any]:
    """Metadata for an integer (``bool`` refused, ``7.0`` refused), with optional bounds.

    >>> whole(ge=0, items="pair")["spec"].wanted()
    'a pair [lo, hi] of whole numbers >= 0, lo <= hi'
    """
    return _meta(
        Spec(
            kind="whole",
            odd=odd,
            optional=optional,
            null=null,
            items=items,
            unit=unit,
            doc=doc,
            **_limits(gt, ge, lt, le),
        )
    )


def flag(*, doc: str = "") -> Mapping[str, Any]:
    """Metadata for ``True``/``False`` (``0``, ``1`` and ``"yes"`` refused).

    >>> flag()["spec"].problem("yes")
    "must be true or false, got 'yes'"
    """
    return _meta(Spec(kind="flag", doc=doc))


def choice(options: Iterable[str] | Callable[[], Iterable[str]], *, doc: str = "") -> Mapping[str, Any]:
    """Metadata for one of ``options`` (a function returning them is read at each check).

    >>> choice(("study", "incident"))["spec"].problem("paper")
    "is unknown: 'paper' (known: incident, study)"
    """
    return _meta(Spec(kind="choice", choices=options if callable(options) else tuple(options), doc=doc))


def text(*, optional: bool = False, null: str = "off", doc: str = "") -> Mapping[str, Any]:
    """Metadata for a string (``None`` too when ``optional``).

    >>> text(optional=True)["spec"].wanted()
    'a string or null (off)'
    """
    return _meta(Spec(kind="text", optional=optional, null=null, doc=doc))


_SPECS: dict[type, tuple[tuple[str, Spec], ...]] = {}


def specs(cls: type) -> tuple[tuple[str, Spec], ...]:
    """``(field name, spec)`` of every field of the dataclass ``cls`` that declares one, in field order.

    Read once per class: a config is checked every time one is made or replaced.
    """
    out = _SPECS.get(cls)
    if out is None:
        out = _SPECS[cls] = tuple((f.name, f.metadata[_KEY]) for f in dataclasses.fields(cls) if _KEY in f.metadata)
    return out


def spec_of(cls: type, name: str) -> Spec:
    """The spec of field ``name`` of the dataclass ``cls``; ``KeyError`` when it declares none."""
    for n, s in specs(cls):
        if n == name:
            return s
    raise KeyError(name)


def check_fields(obj: Any, *, error: Callable[[str], Exception], prefix: str, path: str = "") -> None:
    """Check every field of the dataclass instance ``obj`` against its spec; raise ``error`` at the first misfit.

    The message is one line, ``"<prefix>: <path><field> must be ..., got <value>"`` (a choice:
    ``"<prefix>: unknown <path><field> 'x' (did you mean ...)"``), so a caller can strip the
    prefix and locate the rest. ``at_most`` relations are checked after every single value
    fits, and only when both values are set and the other field exists on ``obj``.

    Args:
        obj: a dataclass instance whose fields carry :class:`Spec` metadata.
        error: the exception type (or factory) to raise, called with the message.
        prefix: what the record is called in messages (``"sim config"``).
        path: put before each field name (``"occupants."`` for a group of a larger record).

    >>> from dataclasses import dataclass, field
    >>> @dataclass(frozen=True)
    ... class Clip:
    ...     lo: float = field(default=0.0, metadata=number(ge=0, at_most="hi"))
    ...     hi: float = field(default=1.0, metadata=number(ge=0))
    >>> check_fields(Clip(lo=2.0), error=ValueError, prefix="clip")
    Traceback (most recent call last):
    ...
    ValueError: clip: lo must be <= hi (1.0), got 2.0
    """
    cls = type(obj)
    for name, spec in specs(cls):
        value = getattr(obj, name)
        problem = spec.problem(value)
        if problem is None:
            continue
        if spec.kind == "choice":
            raise error(f"{prefix}: unknown {path}{name} {value!r}{suggest(str(value), spec.options())}")
        raise error(f"{prefix}: {path}{name} {problem}")
    for name, spec in specs(cls):
        if spec.at_most and hasattr(obj, spec.at_most):
            value, limit = getattr(obj, name), getattr(obj, spec.at_most)
            if value is not None and limit is not None and value > limit:
                raise error(f"{prefix}: {path}{name} must be <= {path}{spec.at_most} ({limit!r}), got {value!r}")


def range_text(spec: Spec) -> str:
    """A spec's range for a table of fields: ``> 0``, ``[0, 180]``, ``odd, >= 1``, ``true/false``.

    >>> range_text(number(ge=0, optional=True, at_most="hi")["spec"])
    '>= 0, <= `hi`; null: off'
    """
    if spec.kind == "flag":
        out = "true/false"
    elif spec.kind == "text":
        out = "text"
    elif spec.kind == "choice":
        out = ", ".join(f"`{o}`" for o in spec.options())
    else:
        lo, hi = spec.lo, spec.hi
        if lo is not None and hi is not None:
            out = f"{'(' if spec.lo_open else '['}{_num(lo)}, {_num(hi)}{')' if spec.hi_open else ']'}"
        else:
            out = _bounds(spec) or "finite"
        if spec.kind == "whole":
            out = ("odd whole, " if spec.odd else "whole, ") + out
        if spec.at_most:
            out += f", <= `{spec.at_most}`"
        if spec.items == "pair":
            out = f"[lo, hi], lo <= hi, each {out}"
        elif spec.items == "list":
            out = f"list, each {out}"
    return out + (f"; null: {spec.null}" if spec.optional else "")


def show_value(v: Any) -> str:
    """A value as a table of fields writes it: ``0.1``, ``300``, ``true``, ``null``, ``[30, 120]``.

    >>> show_value(3e-4), show_value(None), show_value((128, 128))
    ('0.0003', 'null', '[128, 128]')
    """
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return _num(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(show_value(x) for x in v) + "]"
    return str(v)
