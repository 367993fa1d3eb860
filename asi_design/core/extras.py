"""Optional extras: what only some users install, and the one line that says which to add.

The base install (``pip install asi-design``) evaluates YAML and OpenUSD plans, trains and
exports shooters and writes every report. IFC models, DXF drawings, Dask clusters, design
search and JuPedSim's cross-check each need a library most users never load, so they are
extras (``pip install 'asi-design[ifc]'``, ``[all]`` for every one). The code imports them only
where they are used; when one is missing the user gets :class:`MissingExtraError` (exit code 2)
naming the extra, never a ``ModuleNotFoundError`` traceback.

>>> extra_for("ifcopenshell.geom")
'ifc'
>>> print(MissingExtraError.for_extra("ifc", "reading IFC models"))
reading IFC models needs the optional extra [ifc]: pip install 'asi-design[ifc]'
"""

from __future__ import annotations

import importlib
from types import ModuleType

from asi_design.core.errors import ConfigError

__all__ = ["EXTRAS", "MissingExtraError", "extra_for", "import_extra", "missing_extra"]

EXTRAS: dict[str, tuple[str, ...]] = {
    "ifc": ("ifcopenshell",),
    "dxf": ("ezdxf",),
    "cluster": ("dask", "distributed"),
    "search": ("optuna",),
    "jupedsim": ("jupedsim",),
}
"""Each extra and the top-level modules it provides (pyproject.toml's optional dependencies)."""


class MissingExtraError(ConfigError):
    """A feature needs an optional extra that is not installed (exit code 2: fix the set-up)."""

    exit_code = 2

    @classmethod
    def for_extra(cls, extra: str, purpose: str) -> MissingExtraError:
        return cls(f"{purpose} needs the optional extra [{extra}]: pip install 'asi-design[{extra}]'")


def extra_for(module: str | None) -> str | None:
    """The extra that provides ``module`` (a dotted name), or ``None`` for a base dependency."""
    if not module:
        return None
    top = module.split(".", 1)[0]
    return next((extra for extra, mods in EXTRAS.items() if top in mods), None)


def missing_extra(exc: ModuleNotFoundError, purpose: str) -> MissingExtraError | None:
    """The one-line error for ``exc`` when the missing module belongs to an extra; ``None`` otherwise."""
    extra = extra_for(exc.name)
    return None if extra is None else MissingExtraError.for_extra(extra, purpose)


def import_extra(module: str, purpose: str) -> ModuleType:
    """Import ``module`` from an extra, or raise :class:`MissingExtraError` saying which to install.

    Args:
        module: the dotted module name (``distributed``).
        purpose: what the user asked for, as the start of the sentence (``--scheduler``).
    """
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        err = missing_extra(exc, purpose)
        if err is None:
            raise
        raise err from None
