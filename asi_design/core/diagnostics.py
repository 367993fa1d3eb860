"""Findings about a plan: :class:`Issue`, shared by loaders, plan checks, design elements and the world.

An issue is data, not an exception: ``asi-design validate`` lists every one at once, and the
stages that refuse a plan raise the first error among them. Every issue carries a stable
:attr:`Issue.code` from :data:`CODES` (listed in docs/usage.md, "Diagnostic codes"), so scripts,
reports and the gate decide by code, never by the wording of a message:

* the code's :class:`Code` says its level and whether it is *fatal* (no simulation can run
  with it, even under ``--force``);
* loaders keep the issues they find in ``FloorPlan.provenance`` beside their plain notes, and
  :func:`asi_design.plan.checks.check_plan` reports them like its own.

>>> i = issue("F101", "exits[0].widht", "unknown key 'widht' ignored")
>>> i.level, i.code
('warning', 'F101')
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from asi_design.core.registry import suggest

__all__ = ["CODES", "PLUGIN_CODE", "Code", "Issue", "Level", "define_code", "issue"]

Level = Literal["error", "warning"]


@dataclass(frozen=True, kw_only=True)
class Code:
    """One kind of finding.

    Attributes:
        code: the stable identifier (``P201``): a letter for the stage that finds it (``F`` an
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


CODES: dict[str, Code] = {}

# What an :class:`Issue` built without a code (a plugin's checker written before codes) gets.
PLUGIN_CODE = {"error": "X100", "warning": "X200"}


def define_code(code: str, level: Level, summary: str, *, fatal: bool = False) -> Code:
    """Register a diagnostic code (built-ins below; plugins may add their own ``X`` codes).

    Redefining a code with a different meaning is refused: a code is a promise to scripts.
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

    @property
    def fatal(self) -> bool:
        """An error no simulation can run with, even under ``--force`` (by its code)."""
        known = CODES.get(self.code)
        return self.level == "error" and known is not None and known.fatal

    def to_dict(self) -> dict[str, Any]:
        return {"level": self.level, "code": self.code, "where": self.where, "message": self.message,
                "at": None if self.at is None else [round(self.at[0], 3), round(self.at[1], 3)]}

    def __str__(self) -> str:
        return f"{self.level}: {self.where}: {self.message}" if self.where else f"{self.level}: {self.message}"


def issue(code: str, where: str, message: str, *, at: tuple[float, float] | None = None) -> Issue:
    """An :class:`Issue` whose level comes from its registered ``code``."""
    return Issue(level=_lookup(code).level, where=where, message=message, at=at, code=code)


define_code("X100", "error", "an error from a plugin's checker that gave no code")
define_code("X200", "warning", "a warning from a plugin's checker that gave no code")
