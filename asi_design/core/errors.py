"""The one error root and its narrow subclasses.

Every failure a user can cause (a malformed file, impossible geometry, an unknown plugin kind)
is raised as a subclass of :class:`AsiDesignError`, so the CLI can turn it into one line and an
exit code without ever showing a traceback (``--debug`` shows one).
"""

from __future__ import annotations

__all__ = [
    "EXIT_CODES",
    "AsiDesignError",
    "ConfigError",
    "GeometryError",
    "ModelError",
    "PlanError",
    "PlanFormatError",
    "PlanTooLargeError",
    "PluginError",
    "SimulationError",
    "StoreError",
    "UnknownNameError",
    "one_line",
]


class AsiDesignError(Exception):
    """Root of every error asi-design raises on purpose.

    Attributes:
        exit_code: what the CLI exits with when this error reaches it.
    """

    exit_code = 1


class PlanError(AsiDesignError):
    """A floor plan is unusable: names the file and where in it the problem sits.

    Args:
        message: what is wrong and what was expected.
        path: the file the plan came from, if any.
        where: a key path (``exits[3].at``) or a prim path (``/Office/Walls``).
    """

    exit_code = 2

    def __init__(self, message: str, *, path: str | None = None, where: str | None = None):
        self.message = message
        self.path = None if path is None else str(path)
        self.where = where
        super().__init__(self._render())

    def _render(self) -> str:
        head = ": ".join(p for p in (self.path, self.where) if p)
        return f"{head}: {self.message}" if head else self.message

    def located(self, *, path: str | None = None, where: str | None = None) -> PlanError:
        """Return a copy that also names the file (and key path) the caller knows about."""
        return type(self)(
            self.message,
            path=self.path or (None if path is None else str(path)),
            where=self.where or where,
        )


class PlanFormatError(PlanError):
    """The file cannot be read as a plan at all: syntax, encoding, types, version."""


class GeometryError(PlanError):
    """The plan reads but its geometry is impossible (self-intersecting outline, exit off wall)."""


class PlanTooLargeError(PlanError):
    """The plan reads, but its world at the chosen cell size would not fit the memory budget.

    Raised before anything is rasterised (:func:`asi_design.world.cost.check_cost`), so a plan
    too large for the machine is refused with the estimate and the way out instead of being
    killed by the operating system with no message.
    """


class UnknownNameError(AsiDesignError, KeyError):
    """A registry lookup failed; the message carries the "did you mean" suggestions."""

    exit_code = 2

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class PluginError(AsiDesignError):
    """A plugin failed to load or broke its contract.

    Raised for code a plugin runs (a loader's ``read``, a shooter's factory and ``act``, an
    element's ``build``, a metric's function) that raises or returns what the contract forbids,
    as one line naming who: ``plugin 'asi_extra' (asi-extra 0.1.0) shooter 'camper': act()
    returned shape (1,), expected (10,)``; a built-in is named ``built-in shooter 'greedy'``.
    The plugin's own exception is chained (``--debug`` shows its traceback).
    """

    exit_code = 3

    @classmethod
    def failed(cls, who: str, call: str, exc: BaseException, *, on: str = "") -> PluginError:
        """``who: call failed[ on ...]: ValueError: first line of the message``; raise it ``from exc``."""
        return cls(f"{who}: {call} failed{' on ' + on if on else ''}: {one_line(exc)}")


class ModelError(AsiDesignError):
    """A shooter model file is missing, corrupt, or refuses to load safely."""

    exit_code = 4


class SimulationError(AsiDesignError):
    """The simulator was asked for something it cannot do (for example no walkable cells)."""

    exit_code = 5


class StoreError(AsiDesignError):
    """The run store (SQLite) is unusable or belongs to a different configuration."""

    exit_code = 6


class ConfigError(AsiDesignError):
    """An option or configuration value is outside what the tool accepts (a cell size of 5 m)."""

    exit_code = 2


EXIT_CODES: dict[int, str] = {
    0: "success (validate: no error; warnings allowed)",
    1: "any other asi-design error",
    2: "a bad plan, option, name or batch file (validate: the plan has errors); a missing optional extra; usage errors",
    PluginError.exit_code: "a plugin failed to load or broke its contract",
    ModelError.exit_code: "a shooter model is missing, corrupt or unsafe",
    SimulationError.exit_code: "the simulator cannot run what it was asked",
    StoreError.exit_code: "the run store (runs.sqlite) is unusable or holds another configuration (see --restart)",
    130: "interrupted (Ctrl-C); rerun the same command to resume",
}
"""Every exit status the command line uses, with its meaning: ``asi-design --help`` and
``docs/usage.md`` list exactly these."""


def one_line(exc: BaseException) -> str:
    """``ValueError: the first line of its message`` (the type alone when the message is empty)."""
    text = str(exc)
    return f"{type(exc).__name__}: {text.strip().splitlines()[0]}" if text.strip() else type(exc).__name__
