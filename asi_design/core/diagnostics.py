"""Findings about a plan: :class:`Issue`, shared by loaders, plan checks, design elements and the world.

An issue is data, not an exception: ``asi-design validate`` lists every one at once, and the
stages that refuse a plan raise the first error among them. Every issue carries a stable
:attr:`Issue.code` from :data:`CODES` (listed in docs/usage.md, "Diagnostic codes"), so scripts,
reports and the gate decide by code, never by the wording of a message:

* the code's :class:`Code` says its level and whether it is *fatal* (no simulation can run
  with it, even under ``--force``); :attr:`Issue.fatal` reads it;
* the letter says which stage found it: ``F`` an input file, ``P`` the plan's geometry,
  ``D`` a design element, ``W`` the rasterised world, ``X`` a plugin's checker;
* loaders keep the issues they find in ``FloorPlan.provenance`` beside their plain notes
  (strings), and :func:`asi_design.plan.checks.check_plan` reports them like its own;
* every built-in code is defined once, in the table at the end of this module, so the
  registry is complete as soon as anything imports it (the docs' table is checked against it).

A plugin's checker may still build ``Issue(level=..., where=..., message=...)`` without a code:
it gets ``X100`` (error) or ``X200`` (warning). A plugin with codes of its own registers them
with :func:`define_code` (``X`` and three digits) and builds its issues with :func:`issue`.

>>> i = issue("F120", "occupants", "43 (IBC limit; not in the file)")
>>> i.level, i.code, str(i)
('warning', 'F120', 'warning: occupants: 43 (IBC limit; not in the file)')
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Literal

from asi_design.core.registry import suggest

__all__ = ["CODES", "PLUGIN_CODE", "Code", "Issue", "Level", "define_code", "issue"]

Level = Literal["error", "warning"]


@dataclass(frozen=True, kw_only=True)
class Code:
    """One kind of finding.

    Attributes:
        code: the stable identifier (``W302``): a letter for the stage that finds it (``F`` an
            input file, ``P`` the plan's geometry, ``D`` a design element, ``W`` the rasterised
            world, ``X`` a plugin's checker) and three digits.
        level: ``error`` (the plan cannot be simulated as it is) or ``warning`` (it can, but look).
        fatal: an error even ``--force`` cannot run past (the simulator itself could not).
        summary: one line for the docs' table.
    """

    code: str
    level: Level
    summary: str
    fatal: bool = False

    def __post_init__(self) -> None:
        if not _CODE_FORMAT.fullmatch(self.code):
            raise ValueError(f"diagnostic code {self.code!r} is not a stage letter (F, P, D, W, X) and three digits")
        if self.level not in ("error", "warning"):
            raise ValueError(f"diagnostic code {self.code}: level must be 'error' or 'warning', got {self.level!r}")
        if self.fatal and self.level != "error":
            raise ValueError(f"diagnostic code {self.code}: only an error can be fatal")


_CODE_FORMAT = re.compile(r"[FPDWX]\d{3}")

CODES: dict[str, Code] = {}

# What an :class:`Issue` built without a code (a plugin's checker written before codes) gets.
PLUGIN_CODE = {"error": "X100", "warning": "X200"}


def define_code(code: str, level: Level, summary: str, *, fatal: bool = False) -> Code:
    """Register a diagnostic code (built-ins below; plugins may add their own ``X`` codes).

    Redefining a code with a different meaning is refused: a code is a promise to scripts
    (defining the same code again with the same meaning is harmless, so a plugin module may be
    imported twice).
    """
    new = Code(code=code, level=level, summary=summary, fatal=fatal)
    old = CODES.get(code)
    if old is not None and old != new:
        raise ValueError(f"diagnostic code {code} is already defined as {old.summary!r}")
    CODES[code] = new
    return new


def _lookup(code: str) -> Code:
    try:
        return CODES[code]
    except KeyError:
        raise ValueError(f"unknown diagnostic code {code!r}{suggest(code, CODES)}") from None


@dataclass(frozen=True, kw_only=True)
class Issue:
    """One finding. ``where`` is a key path in the plan's YAML form (``exits[1].at``).

    Attributes:
        level: ``error`` (the plan cannot be simulated) or ``warning`` (it can, but look).
        where: the key path, or ``""`` for the plan as a whole.
        message: what is wrong and what was expected.
        at: a world point (metres) to show the issue at, if it has one.
        code: the stable code (:data:`CODES`); a plugin's issue without one gets ``X100`` (error)
            or ``X200`` (warning).
    """

    level: Level
    where: str
    message: str
    at: tuple[float, float] | None = None
    code: str = ""

    def __post_init__(self) -> None:
        if self.level not in ("error", "warning"):
            raise ValueError(f"Issue level must be 'error' or 'warning', got {self.level!r}")
        if not self.code:
            object.__setattr__(self, "code", PLUGIN_CODE[self.level])
        # A code that is not registered, or an issue whose level contradicts its code, would make
        # the gate and scripts disagree with the message; refuse it where it is built.
        known = _lookup(self.code)
        if known.level != self.level:
            raise ValueError(
                f"Issue level {self.level!r} contradicts code {self.code} ({known.level}: {known.summary})"
            )

    @property
    def fatal(self) -> bool:
        """An error no simulation can run with, even under ``--force`` (by its code)."""
        return CODES[self.code].fatal

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``level``, ``code``, ``where``, ``message``, ``at`` (``[x, y]`` or ``None``)."""
        return {
            "level": self.level,
            "code": self.code,
            "where": self.where,
            "message": self.message,
            "at": None if self.at is None else [round(self.at[0], 3), round(self.at[1], 3)],
        }

    def __str__(self) -> str:
        """``warning: where: message``: the form provenance notes had before issues carried codes."""
        return f"{self.level}: {self.where}: {self.message}" if self.where else f"{self.level}: {self.message}"


def issue(code: str, where: str, message: str, *, at: tuple[float, float] | None = None) -> Issue:
    """An :class:`Issue` whose level comes from its registered ``code``."""
    return Issue(level=_lookup(code).level, where=where, message=message, at=at, code=code)


# ---------------------------------------------------------------------- the built-in codes
# One line per kind of finding, grouped by the stage that finds it. The table in docs/usage.md
# ("Diagnostic codes") lists exactly these (tests/test_diagnostic_codes.py keeps the two alike).

# F: input files (loaders' findings, kept in FloorPlan.provenance)
define_code("F001", "error", "the file cannot be read as a plan (its loader refused it)", fatal=True)
define_code("F110", "warning", "USD metersPerUnit or upAxis not set; USD's default is used")
define_code("F111", "warning", "a tagged USD prim has no surface geometry, ignored")
define_code("F112", "warning", "untagged USD gprims, ignored")
define_code("F113", "warning", "a wall or feature does not reach the cut height, ignored")
define_code("F114", "warning", "gaps in the exterior wall that no exit fills were closed")
define_code("F115", "warning", "a piece of exterior wall lies outside the building, ignored")
define_code("F116", "warning", "a hiding place has several parts; the largest is used")
define_code("F117", "warning", "several shooter spawns; the first is used")
define_code("F120", "warning", "no occupant count in the file; the IBC business load is used")
define_code("F121", "warning", "no shooter spawn in a file that usually has one; the default square is used")
define_code("F122", "warning", "no shooter spawn and no square fits inside the entrance; a 0.5 m square is used")
define_code("F130", "warning", "an IFC door on the outline is marked IsExternal FALSE; kept as an interior door")
define_code("F131", "warning", "an IFC door marked external lies inside the outline; kept as an interior door")
define_code(
    "F132",
    "warning",
    "an IFC space's footprint is off the floor area the model records for it by over 10 % and a 0.25 m band",
)
define_code("F150", "warning", "DXF line ends that nearly met were joined (within the healing tolerance)")
define_code("F151", "warning", "gaps in DXF walls with no door block or swing in them were read as doors")
define_code("F152", "warning", "no main entrance marked in the DXF drawing; the widest exit is used")
define_code("F140", "warning", "a native library (the USD parser, ifcopenshell) printed a message about the file")

# P: the plan's own geometry checks (plan/checks.py); every P error is fatal: nothing after it
# means anything without valid geometry
define_code("P101", "error", "the outline is not one polygon", fatal=True)
define_code("P102", "error", "the outline encloses no area", fatal=True)
define_code("P103", "error", "the outline crosses itself, or a courtyard is outside it or overlaps another", fatal=True)
define_code("P104", "error", "the outline spans more than 2 km (wrong units?)", fatal=True)
define_code("P105", "warning", "the outline spans less than 2 m (wrong units?)")
define_code("P110", "error", "a wall thickness is not a positive number", fatal=True)
define_code("P111", "warning", "a wall thickness outside the plausible range")
define_code("P112", "error", "the exterior wall leaves no floor inside the outline", fatal=True)
define_code("P120", "error", "no exit is the main entrance", fatal=True)
define_code("P121", "error", "a second main entrance", fatal=True)
define_code("P122", "error", "an exit does not lie on the exterior wall", fatal=True)
define_code("P123", "error", "a storey of a building has no exit and no stair to a storey with one", fatal=True)
define_code("P130", "error", "an exit or door width is not a positive number", fatal=True)
define_code("P131", "warning", "an exit or door width outside the plausible range")
define_code("P140", "warning", "a door in a plan without interior walls")
define_code("P141", "warning", "a door away from every interior wall: it cuts nothing")
define_code("P150", "error", "a duplicate id", fatal=True)
define_code("P160", "error", "a hiding place is not a simple polygon with area", fatal=True)
define_code("P161", "error", "a hiding place lies (partly) outside the building", fatal=True)
define_code("P162", "warning", "a hiding place has capacity 0")
define_code("P163", "warning", "a hiding place holds more than 4 people per m2")
define_code("P170", "error", "the shooter spawn size is not positive", fatal=True)
define_code("P171", "error", "the shooter spawn centre is outside the floor", fatal=True)
define_code("P172", "warning", "part of the shooter spawn square lies outside the floor")
define_code("P180", "error", "an interior wall is not a valid polygon", fatal=True)
define_code("P181", "warning", "an interior wall lies entirely outside the building")
define_code("P182", "error", "an obstacle is not a valid polygon", fatal=True)
define_code("P183", "warning", "an obstacle lies entirely outside the building")
define_code("P190", "error", "the occupant count is not a whole number >= 0", fatal=True)
define_code("P191", "warning", "no occupants: nothing to simulate")
define_code("P192", "warning", "more occupants than the IBC business occupant load")

# D: design elements (elements/apply.py); the simulator cannot build a plan whose element fails
define_code("D101", "error", "an unknown design element kind", fatal=True)
define_code(
    "D102", "error", "a design element parameter is missing or out of range, or does not fit the plan", fatal=True
)
define_code("D103", "error", "a design element's geometry reaches outside the building", fatal=True)
define_code("D104", "error", "a design element's code failed or broke the element contract", fatal=True)

# W: the rasterised world, elements built (world/check.py)
define_code("W101", "error", "the shooter spawn area has no free cell", fatal=True)
define_code("W102", "error", "no walkable floor to place occupants on", fatal=True)
define_code("W201", "error", "an exit or the main entrance cannot be reached from where the shooter starts")
define_code("W202", "error", "an exit the plan as drawn reaches is cut off once the design elements are built")
define_code("W203", "warning", "an exit serves a part of the building with no way to the shooter (a separate unit)")
define_code("W204", "warning", "a door narrower than a person can pass (0.5 m clear) or than one grid cell")
define_code("W205", "warning", "a door blocked by an obstacle of the plan from the start")
define_code("W211", "error", "a hiding place cannot be reached from where the shooter starts")
define_code(
    "W212", "warning", "a hiding place serves a part of the building with no way to the shooter (a separate unit)"
)
define_code(
    "W301",
    "warning",
    "a sealed region too small to occupy (a shaft, a duct, a wall void), or shut by a "
    "closed door; nobody is placed there",
)
define_code("W302", "error", "a sealed region holds rooms people would occupy, with no door out")
define_code("W311", "warning", "rooms cut off from every exit and hiding place once a door closes")
define_code("W401", "warning", "no hiding places: the sheltered rate will be 0")

# X: plugins' checkers; a plugin defines its own X codes with define_code, or gets these
define_code("X100", "error", "an error from a plugin's checker that gave no code")
define_code("X200", "warning", "a warning from a plugin's checker that gave no code")
