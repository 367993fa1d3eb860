"""Design element types: the contract a plugin implements (parameters, flags, ``build``).

A design element is a change an architect considers (a wing wall beside a door, a room that
locks, a glass partition). In a plan it is data, an :class:`~asi_design.plan.floorplan.ElementSpec`
(``{kind: wing_wall, at: [30, 20], length: 2}``); a plugin's :class:`ElementType` turns it into
geometry. Elements only ever add :class:`~asi_design.plan.floorplan.Obstacle` polygons carrying the
three blocking flags (plus, for whole walls, interior walls and doors, and flags on hiding
places), because the rasteriser draws nothing else: that keeps every element, first-party or
not, visible to the simulator in the same three layers.

The stage that applies elements to a plan is :mod:`asi_design.elements.apply`; the registry of
element types, filled from plugins, is :mod:`asi_design.elements.registry`.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NoReturn

from asi_design.core.errors import AsiDesignError, PlanError, UnknownNameError
from asi_design.core.registry import suggest
from asi_design.plan.floorplan import Door, FloorPlan, HidingPlace, Obstacle, Wall

__all__ = [
    "PARAM_TYPES",
    "REQUIRED",
    "ElementResult",
    "ElementType",
    "Param",
    "param",
]

PARAM_TYPES = ("float", "int", "bool", "str", "point", "polyline", "hiding_place")
_PY_TYPES = {float: "float", int: "int", bool: "bool", str: "str"}
_KIND_RE = re.compile(r"^[a-z][a-z0-9_]*$")


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"

    def __reduce__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()
"""Default of a parameter the plan must give."""


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    return repr(v) if isinstance(v, str) else str(v)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


@dataclass(frozen=True, kw_only=True)
class Param:
    """One typed element parameter with its default and its checks.

    Attributes:
        name: the key in the plan (``length`` in ``{kind: wing_wall, length: 2}``).
        type: one of :data:`PARAM_TYPES` (or ``float``/``int``/``bool``/``str``). ``point`` is
            ``[x, y]`` in metres, ``polyline`` two or more points, ``hiding_place`` the id of a
            hiding place of the plan.
        default: used when the plan leaves the key out; :data:`REQUIRED` if it must be given.
        min, max: inclusive bounds for numbers.
        choices: the allowed values, if only a few are.
        doc: one line for ``asi-design plugins show`` and the docs.
        unit: ``m``, ``deg``, ``s``... shown with the value.
    """

    name: str
    type: Any = "float"
    default: Any = REQUIRED
    min: float | None = None
    max: float | None = None
    choices: tuple[Any, ...] | None = None
    doc: str = ""
    unit: str = ""

    def __post_init__(self) -> None:
        t = _PY_TYPES.get(self.type, self.type)
        if t not in PARAM_TYPES:
            raise AsiDesignError(f"parameter {self.name!r}: type must be one of {PARAM_TYPES}, got {self.type!r}")
        object.__setattr__(self, "type", t)
        if not self.name.isidentifier() or self.name == "kind":
            raise AsiDesignError(f"parameter name {self.name!r} must be an identifier other than 'kind'")
        if self.choices is not None:
            object.__setattr__(self, "choices", tuple(self.choices))
        if (self.min is not None or self.max is not None) and t not in ("float", "int"):
            raise AsiDesignError(f"parameter {self.name!r}: min/max only apply to numbers")
        if self.min is not None and self.max is not None and self.min > self.max:
            raise AsiDesignError(f"parameter {self.name!r}: min {self.min} > max {self.max}")
        if not self.required:
            try:
                object.__setattr__(self, "default", self.coerce(self.default))
            except PlanError as exc:
                raise AsiDesignError(f"parameter {self.name!r}: default {self.default!r} {exc.message}") from None

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def range_text(self) -> str:
        """``0 .. 360``, ``>= 0``, ``one of 'a', 'b'`` or ``""``: what values are allowed."""
        if self.choices is not None:
            return "one of " + ", ".join(_fmt(c) for c in self.choices)
        if self.min is not None and self.max is not None:
            return f"{_fmt(self.min)} .. {_fmt(self.max)}"
        if self.min is not None:
            return f">= {_fmt(self.min)}"
        if self.max is not None:
            return f"<= {_fmt(self.max)}"
        return ""

    def coerce(self, value: Any, plan: FloorPlan | None = None) -> Any:
        """``value`` checked and converted to this parameter's type.

        Raises:
            PlanError: with ``where`` set to the parameter name; :func:`apply_element` prefixes
                ``elements[i].``.
        """
        v = self._convert(value, plan)
        if self.choices is not None and v not in self.choices:
            close = difflib.get_close_matches(v, [str(c) for c in self.choices], n=1) if isinstance(v, str) else []
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            self._fail(f"must be {self.range_text()} (got {_fmt(v)}){hint}")
        if self.min is not None and v < self.min:
            self._fail(f"must be >= {_fmt(self.min)} (got {_fmt(v)})")
        if self.max is not None and v > self.max:
            self._fail(f"must be <= {_fmt(self.max)} (got {_fmt(v)})")
        return v

    def _fail(self, message: str) -> NoReturn:
        raise PlanError(message, where=self.name)

    def _convert(self, value: Any, plan: FloorPlan | None) -> Any:
        t = self.type
        if t == "float":
            if not _is_number(value) or not math.isfinite(value):
                self._fail(f"must be a number (got {value!r})")
            return float(value)
        if t == "int":
            if not _is_number(value) or not float(value).is_integer():
                self._fail(f"must be a whole number (got {value!r})")
            return int(value)
        if t == "bool":
            if not isinstance(value, bool):
                self._fail(f"must be true or false (got {value!r})")
            return value
        if t in ("str", "hiding_place"):
            if not isinstance(value, str) or not value:
                self._fail(f"must be a non-empty string (got {value!r})")
            if t == "hiding_place" and plan is not None:
                ids = [h.id for h in plan.hiding_places]
                if value not in ids:
                    self._fail(f"no hiding place {value!r} in the plan{suggest(value, ids)}")
            return value
        if t == "point":
            return self._point(value)
        pts = value if isinstance(value, Sequence) and not isinstance(value, str) else None
        if pts is None or len(pts) < 2:
            self._fail(f"must be a list of two or more [x, y] points (got {value!r})")
        return tuple(self._point(p, index=k) for k, p in enumerate(pts))

    def _point(self, value: Any, *, index: int | None = None) -> tuple[float, float]:
        ok = (
            isinstance(value, Sequence)
            and not isinstance(value, str)
            and len(value) == 2
            and all(_is_number(c) and math.isfinite(c) for c in value)
        )
        if not ok:
            where = self.name if index is None else f"{self.name}[{index}]"
            raise PlanError(f"must be a point [x, y] in metres (got {value!r})", where=where)
        return (float(value[0]), float(value[1]))


def param(
    default: Any = REQUIRED,
    *,
    type: Any = None,
    min: float | None = None,
    max: float | None = None,
    choices: Sequence[Any] | None = None,
    doc: str = "",
    unit: str = "",
) -> Any:
    """A dataclass field that declares an element parameter, for frozen-dataclass parameter sets.

    Example::

        @dataclass(frozen=True, kw_only=True)
        class BollardParams:
            start: tuple[float, float] = param(type="point", doc="first post")
            spacing: float = param(1.2, min=0.3, max=5, unit="m", doc="centre to centre")
    """
    meta = {"asi_param": dict(type=type, min=min, max=max, choices=choices, doc=doc, unit=unit)}
    if default is REQUIRED:
        return dataclasses.field(metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _params_of_dataclass(cls: type) -> tuple[Param, ...]:
    out = []
    for f in dataclasses.fields(cls):
        meta = dict(f.metadata.get("asi_param", {}))
        t = meta.pop("type", None) or _PY_TYPES.get(f.type) or (f.type if f.type in _PY_TYPES.values() else None)  # type: ignore[arg-type]
        if t is None:
            raise AsiDesignError(f"{cls.__name__}.{f.name}: give param(type=...) for annotation {f.type!r}")
        default = REQUIRED if f.default is dataclasses.MISSING else f.default
        out.append(
            Param(name=f.name, type=t, default=default, **{k: v for k, v in meta.items() if v not in (None, "")})
        )
    return tuple(out)


@dataclass(frozen=True, kw_only=True)
class ElementResult:
    """What an element adds to a plan.

    Attributes:
        obstacles: new geometry; every one carries exactly the element type's declared flags.
        walls, doors: extra interior walls and openings (only for types blocking all three).
        hiding_places: hiding places to add, or to replace when the id exists (``protected``).
        notes: provenance lines ("wing_wall at (30, 20): 2 m at 90 deg").
    """

    obstacles: tuple[Obstacle, ...] = ()
    walls: tuple[Wall, ...] = ()
    doors: tuple[Door, ...] = ()
    hiding_places: tuple[HidingPlace, ...] = ()
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in ("obstacles", "walls", "doors", "hiding_places", "notes"):
            object.__setattr__(self, name, tuple(getattr(self, name)))


@dataclass(frozen=True, kw_only=True)
class ElementType:
    """A kind of design element: its parameters, its blocking flags and how to build it.

    Attributes:
        kind: the name plans use (``wing_wall``): lower case, digits and underscores.
        description: one line for listings.
        build: ``build(plan, params) -> ElementResult``; ``params`` is a dict of checked values
            with defaults filled in, or an instance of ``params`` when that is a dataclass. Must
            be deterministic and must not mutate ``plan``. Raise :class:`PlanError` with
            ``where=<param name>`` for a value that does not fit the plan.
        params: :class:`Param` specs, or a frozen dataclass whose fields use :func:`param`.
        blocks_shooter, blocks_occupants, blocks_sight: the flags every obstacle it builds has.
        doc: longer help: what it models and why an architect would use it.
    """

    kind: str
    description: str
    build: Callable[[FloorPlan, Any], ElementResult]
    params: Any = ()
    blocks_shooter: bool = True
    blocks_occupants: bool = True
    blocks_sight: bool = True
    doc: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.kind, str) or not _KIND_RE.match(self.kind):
            raise AsiDesignError(f"element kind {self.kind!r} must match [a-z][a-z0-9_]*")
        cls = self.params if isinstance(self.params, type) and dataclasses.is_dataclass(self.params) else None
        object.__setattr__(self, "_params_class", cls)
        specs = _params_of_dataclass(cls) if cls is not None else tuple(self.params)
        names = [p.name for p in specs]
        if len(set(names)) != len(names):
            raise AsiDesignError(f"element {self.kind!r} declares a parameter twice: {names}")
        object.__setattr__(self, "params", specs)
        for flag in ("blocks_shooter", "blocks_occupants", "blocks_sight"):
            if not isinstance(getattr(self, flag), bool):
                raise AsiDesignError(f"element {self.kind!r}: {flag} must be a bool")

    @property
    def flags(self) -> tuple[bool, bool, bool]:
        """``(blocks_shooter, blocks_occupants, blocks_sight)``."""
        return (self.blocks_shooter, self.blocks_occupants, self.blocks_sight)

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    def param(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise UnknownNameError(
            f"element {self.kind!r} has no parameter {name!r}{suggest(name, list(self.param_names))}"
        )

    def defaults(self) -> dict[str, Any]:
        """Parameters with a default, by name (required ones left out)."""
        return {p.name: p.default for p in self.params if not p.required}

    def resolve(self, params: Mapping[str, Any], plan: FloorPlan | None = None) -> Any:
        """Checked parameters with defaults filled in, as ``build`` receives them.

        Raises:
            PlanError: ``where`` is the offending parameter name.
        """
        for key in params:
            if key not in self.param_names:
                raise PlanError(
                    f"unknown parameter {key!r} for {self.kind!r}{suggest(str(key), list(self.param_names))}",
                    where=str(key),
                )
        out: dict[str, Any] = {}
        for p in self.params:
            if p.name in params:
                out[p.name] = p.coerce(params[p.name], plan)
            elif p.required:
                raise PlanError(f"is required for {self.kind!r} ({p.doc or p.type})", where=p.name)
            else:
                out[p.name] = p.default
        cls = self._params_class  # type: ignore[attr-defined]  # set in __post_init__
        return cls(**out) if cls is not None else out
