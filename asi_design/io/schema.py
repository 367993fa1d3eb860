"""One typed input layer: the models every input file is checked against, and their rules.

Plans, batch files and IFC sidecars used to have a validator each, and they disagreed (an
unknown key warned in one file and failed in another; a name took a number in one and not the
other). Now each file type is a few :class:`Model` classes built from the vocabulary below, and
:func:`validate` checks loaded YAML data against them with the same rules everywhere:

* an unknown key is an error with a "did you mean" (a misspelt ``widht`` ignored would change a
  study without anyone noticing);
* a missing key, a wrong type or a number out of range is one line naming the key path
  (``exits[3].at``) and what was found (``expected a number, got a string ('x')``);
* numbers are finite, booleans are not numbers, whole numbers are accepted where decimals are;
* a string field (:data:`Text`) takes no number or boolean; an identifier (:data:`Id`, an
  exit's id, a room's name) also takes a whole number, read as the digits written (``id: 5`` is
  the id ``"5"``; the loader keeps ``010`` as text, so no digits are lost);
* ``key: null`` is the same as leaving the key out.

The checking is msgspec's (``msgspec.convert`` in strict mode: fast, and a few milliseconds to
import; docs/formats.md, "How input files are checked", has the measurements); this module turns
its errors into the project's messages (:mod:`._schema_errors`). Cross-field rules live in a
model's :meth:`Model.check`, which raises :class:`Invalid` with a key path relative to the model.

A new file type is a few models and one call:

>>> class Budget(Model, frozen=True, kw_only=True):
...     WHAT = "a budget {limit: euros}"
...     limit: Annotated[float, finite("a cost in euros >= 0", ge=0)]
...     currency: Text | None = None
>>> validate({"limit": 1200}, Budget).limit
1200.0
>>> validate({"limit": 5, "curency": "EUR"}, Budget, path="b.yaml")
Traceback (most recent call last):
...
asi_design.core.errors.PlanFormatError: b.yaml: curency: unknown key 'curency' (did you mean 'currency'?)
"""

from __future__ import annotations

import math
import sys
import typing
from typing import Annotated, Any, ClassVar, NoReturn, TypeVar

import msgspec

from asi_design.core.errors import PlanFormatError
from asi_design.io._schema_errors import explain, field_types, refuse_fixed_tuples
from asi_design.io._yaml_safe import describe_kind

__all__ = [
    "Flag",
    "Id",
    "Invalid",
    "Model",
    "Number",
    "Plain",
    "PlainMap",
    "Text",
    "about",
    "choice",
    "finite",
    "join",
    "plain",
    "require_version",
    "two",
    "validate",
    "within",
]

M = TypeVar("M", bound="Model")
_MAX = sys.float_info.max  # bounding every float by it refuses inf and nan (nan fails every comparison)


class Invalid(ValueError):
    """A rule a :meth:`Model.check` found broken; ``where`` is relative to that model (``"exits[0].id"``).

    A ``ValueError``, so msgspec passes it on with the model's own key path in front.
    """

    def __init__(self, where: str, message: str):
        super().__init__(message)
        self.where, self.message = where, message


class Model(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """Base of every input-file model: frozen, unknown keys refused, checked on construction.

    Subclasses say ``class X(Model, frozen=True, kw_only=True)`` (msgspec does not inherit
    ``kw_only``; type checkers want ``frozen`` said again), may set ``WHAT`` (how an error names
    a value that should be this mapping) and may override :meth:`check` for rules that involve
    several fields.
    """

    WHAT: ClassVar[str] = "a mapping"

    def __post_init__(self) -> None:
        _tidy(self)
        self.check()

    def check(self) -> None:
        """Cross-field rules; raise :class:`Invalid` with a key path relative to this model."""


# ---------------------------------------------------------------------- the vocabulary
# Field types are ``Annotated[base, meta]``: plain type aliases (so mypy reads them), with the
# wording and bounds in the msgspec.Meta the functions below build.
def about(what: str | None = None, *, hint: str | None = None, min_length: int | None = None) -> msgspec.Meta:
    """Field-level wording: ``what`` a wrong value should have been, ``hint`` for a missing key.

    ``min_length`` asks a list for at least that many items (``variants`` needs one).

    >>> about("a positive width", hint="clear width").extra
    {'hint': 'clear width'}
    """
    return msgspec.Meta(description=what, extra={"hint": hint} if hint else {}, min_length=min_length)


def finite(
    what: str = "a number", *, gt: float | None = None, ge: float | None = None, le: float | None = None
) -> msgspec.Meta:
    """For ``Annotated[float, finite(...)]``: a finite number (a whole one is accepted) within the bounds."""
    if gt is not None:
        return msgspec.Meta(gt=gt, le=_MAX if le is None else le, description=what)
    return msgspec.Meta(ge=-_MAX if ge is None else ge, le=_MAX if le is None else le, description=what)


def within(what: str = "a whole number", *, ge: int | None = None, le: int | None = None) -> msgspec.Meta:
    """For ``Annotated[int, within(...)]``: a whole number (not a boolean, not ``12.0``) within ``ge``..``le``."""
    return msgspec.Meta(ge=ge, le=le, description=what)


def two(what: str) -> msgspec.Meta:
    """For ``Annotated[tuple[X, ...], two("a point [x, y]")]``: exactly two items.

    A variable-length tuple with a length of 2, never ``tuple[X, X]``: msgspec (0.19 to 0.23)
    mis-checks a fixed-length tuple in a union with a bounded number (wrong limits, then a
    crash), so :func:`validate` refuses models that use one.
    """
    return msgspec.Meta(min_length=2, max_length=2, description=what)


def choice(noun: str) -> msgspec.Meta:
    """For ``Annotated[Literal["a", "b"], choice("exit role")]``: a wrong one is ``unknown exit role 'x'; ...``."""
    return msgspec.Meta(extra={"noun": noun})


_TEXT = {"text": True}
Text = Annotated[str, msgspec.Meta(pattern=r"\S", description="a string", extra=_TEXT)]
"""A non-blank string, stripped; never a number or a boolean."""
Id = Annotated[
    Annotated[str, msgspec.Meta(pattern=r"\S")] | int,
    msgspec.Meta(description="an id (a string or a whole number)", extra=_TEXT),
]
"""An identifier or the name of something in a model: a string, or a whole number read as its digits."""
Flag = Annotated[bool, msgspec.Meta(description="true or false")]
Number = Annotated[float, finite()]
"""Any finite number."""
Plain = Annotated[Any, msgspec.Meta(description="plain data (number, string, list, mapping)")]
"""Any plain data; check it in :meth:`Model.check` with :func:`plain`."""
PlainMap = Annotated[dict[str, Any], msgspec.Meta(description="a mapping")]
"""A mapping of plain data (design-element parameters, simulator settings); check it with :func:`plain`."""


def plain(v: Any, where: str = "") -> Any:
    """``v`` if it is plain data (finite numbers, string keys), else :class:`Invalid` at ``where``.

    >>> plain({"at": [1, 2.5], "style": {"glazed": True}})
    {'at': [1, 2.5], 'style': {'glazed': True}}
    >>> try:
    ...     plain({"length": float("nan")}, "elements[0]")
    ... except Invalid as exc:
    ...     print(f"{exc.where}: {exc.message}")
    elements[0].length: expected a number, got nan (numbers must be finite)
    """
    if v is None or isinstance(v, (bool, str, int)):
        return v
    if isinstance(v, float):
        if not math.isfinite(v):
            raise Invalid(where, f"expected a number, got {v!r} (numbers must be finite)")
        return v
    if isinstance(v, list):
        return [plain(x, f"{where}[{i}]") for i, x in enumerate(v)]
    if isinstance(v, dict):
        for k in v:
            if not isinstance(k, str):
                raise Invalid(where, f"expected a string key, got {describe_kind(k)}")
        return {k: plain(x, join(where, k)) for k, x in v.items()}
    raise Invalid(where, f"expected plain data (number, string, list, mapping), got {describe_kind(v)}")


def join(where: str, sub: str | int) -> str:
    """A key path one step (or one relative path) further: ``join("exits[0]", "at")`` is ``exits[0].at``."""
    if isinstance(sub, int):
        return f"{where}[{sub}]"
    if not sub:
        return where
    return f"{where}{sub}" if not where or sub.startswith("[") else f"{where}.{sub}"


# ---------------------------------------------------------------------- checking
def validate(
    data: Any,
    model: type[M],
    *,
    path: str | None = None,
    where: str = "",
    error: type[PlanFormatError] = PlanFormatError,
) -> M:
    """Check loaded data against ``model``; the first problem is ``error`` naming ``path`` and the key path.

    Args:
        data: what :func:`~asi_design.io._yaml_safe.load_yaml_data` returned (or a part of it).
        model: the :class:`Model` it must be.
        path: the file, for the message.
        where: the key path of ``data`` inside the file, prefixed to every error's own.
        error: the exception class (:class:`~asi_design.io.batch_file.BatchFileError` for batch files).
    """
    refuse_fixed_tuples(model)
    try:
        return msgspec.convert(data, model, strict=True)
    except msgspec.ValidationError as exc:
        at, message = explain(exc, data, model)
    raise error(message, path=path, where=join(where, at) or None)


def require_version(
    data: Any, key: str, current: int, *, path: str | None = None, error: type[PlanFormatError] = PlanFormatError
) -> int:
    """The format version ``data[key]`` is ``current``; checked before anything else in the file.

    First, because a newer format may have keys this version does not know: its reader should
    hear "newer than this asi-design supports", not "unknown key".
    """

    def fail(message: str) -> NoReturn:
        raise error(message, path=path, where=key)

    if not isinstance(data, dict) or key not in data or data[key] is None:
        fail(f"missing required key (the format version; expected {key}: {current})")
    v = data[key]
    if isinstance(v, bool) or not isinstance(v, int):
        fail(f"expected format version {current} (a whole number), got {describe_kind(v)}")
    if v > current:
        fail(f"format version {v} is newer than this asi-design supports ({current})")
    if v < current:
        fail(f"unknown format version {v}; expected {current}")
    return v


# ---------------------------------------------------------------------- tidying
_CLEAN: dict[type, tuple[str, ...]] = {}


def _tidy(obj: Model) -> None:
    """Strip :data:`Text` and :data:`Id` values and write whole-number ids as their digits."""
    cls = type(obj)
    names = _CLEAN.get(cls)
    if names is None:
        names = _CLEAN[cls] = tuple(name for name, ann in field_types(cls).items() if _marked(ann))
    for name in names:
        v = getattr(obj, name)
        if v is not None:
            msgspec.structs.force_setattr(obj, name, _text(v))


def _marked(ann: Any) -> bool:
    if typing.get_origin(ann) is Annotated:
        if any(getattr(m, "extra", None) == _TEXT for m in ann.__metadata__):
            return True
        ann = typing.get_args(ann)[0]
    return any(_marked(a) for a in typing.get_args(ann))


def _text(v: Any) -> Any:
    if isinstance(v, str):
        return v.strip()
    if isinstance(v, int) and not isinstance(v, bool):
        return str(v)
    if isinstance(v, tuple):
        return tuple(_text(x) for x in v)
    return v
