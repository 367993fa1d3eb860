"""The registry of floor-plan formats, and ``load_plan``/``save_plan`` that pick one by suffix.

Built-in loaders live in sibling modules, each exposing ``LOADER``; they are imported only when
a file of their kind is read, so reading YAML never pays for pxr. Plugins add formats through
the ``asi_design_layout_loaders`` hook; their suffixes may not take a built-in one's.

A plugin loader's ``read`` and ``write`` are guarded: a :class:`PlanError` it raises is the
contract (it is located on the file and passes on); any other exception, or a ``read`` that
returns something other than a :class:`FloorPlan`, becomes one
:class:`~asi_design.core.errors.PluginError` line naming the plugin, its distribution and
version, the loader and the file, with the original chained (``--debug`` shows it).
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from asi_design.core.errors import AsiDesignError, PlanError, PlanFormatError, PluginError
from asi_design.core.extras import missing_extra
from asi_design.core.files import atomic_output
from asi_design.core.registry import suggest
from asi_design.plan.floorplan import FloorPlan
from asi_design.plugins.registry import PluginRegistry

__all__ = ["BUILTIN_SUFFIXES", "LOADERS", "Loader", "load_plan", "loader_for", "register_loader", "save_plan"]


@dataclass(frozen=True, kw_only=True)
class Loader:
    """A floor-plan file format.

    Attributes:
        read: ``read(path, **options) -> FloorPlan``; raises :class:`PlanError` for a file it
            cannot read (any other exception is reported as the plugin's fault, exit code 3).
        write: ``write(plan, path)`` or ``None`` for read-only formats; called on a temporary
            path that is renamed into place only on success.
    """

    name: str
    suffixes: tuple[str, ...]
    read: Callable[..., FloorPlan]
    write: Callable[[FloorPlan, Path], None] | None = None
    description: str = ""
    options: tuple[str, ...] = field(default=())  # names of read options it accepts


BUILTIN_SUFFIXES = {
    ".yaml": "asi_design.io.yaml_plan",
    ".yml": "asi_design.io.yaml_plan",
    ".usda": "asi_design.io.usd_plan",
    ".usd": "asi_design.io.usd_plan",
    ".usdc": "asi_design.io.usd_plan",
    ".ifc": "asi_design.io.ifc_plan",
    ".dxf": "asi_design.io.dxf_plan",
}
"""Suffixes read by the loaders that ship, and the module each one's ``LOADER`` is in."""


def _accept(item: Any) -> tuple[str, Loader]:
    if not isinstance(item, Loader):
        raise AsiDesignError(f"{type(item).__name__} is not an asi_design.io.Loader")
    taken = sorted(set(item.suffixes) & set(BUILTIN_SUFFIXES))
    if taken:
        raise AsiDesignError(f"loader {item.name!r} claims built-in suffix {taken[0]!r}")
    return item.name, item


LOADERS: PluginRegistry[Loader] = PluginRegistry(
    "layout loader", hook="asi_design_layout_loaders", kind="loader", accept=_accept
)


def register_loader(loader: Loader, *, replace: bool = False) -> Loader:
    return LOADERS.register(loader.name, loader, replace=replace)


def loader_for(path: str | os.PathLike) -> Loader:
    """The loader for ``path``'s suffix; a :class:`PlanFormatError` listing known suffixes if none."""
    suffix = Path(path).suffix.lower()
    module = BUILTIN_SUFFIXES.get(suffix)
    if module is not None:
        try:
            return importlib.import_module(module).LOADER
        except ModuleNotFoundError as exc:  # an optional extra (ifcopenshell for .ifc) is not installed
            err = missing_extra(exc, f"reading {suffix} plans")
            if err is None:
                raise
            raise err from None
    for loader in LOADERS.values():  # a format no built-in reads: plugin loaders are asked here
        if suffix in loader.suffixes:
            return loader
    known = sorted(set(BUILTIN_SUFFIXES) | {s for _, ld in LOADERS.items() for s in ld.suffixes})
    hint = LOADERS.not_in_use(lambda _name, ld: suffix in getattr(ld, "suffixes", ()))
    if suffix == ".dwg" and not hint:  # AutoCAD's own format is closed: every CAD tool saves DXF
        hint = "save the drawing as DXF (.dxf) from the CAD tool and read that"
    raise PlanFormatError(
        f"unknown plan format {suffix or '(no suffix)'!r}{suggest(suffix, known)}" + (f"; {hint}" if hint else ""),
        path=str(path),
    )


def load_plan(path: str | os.PathLike, **options) -> FloorPlan:
    """Read a floor plan from any registered format."""
    p = Path(path)
    loader = loader_for(p)
    if not p.exists():
        raise PlanFormatError("file not found", path=str(p))
    if p.is_dir():
        raise PlanFormatError("is a directory, not a plan file", path=str(p))
    # Options a format does not take (``--storey`` on a YAML plan) are ignored, not fatal.
    accepted = {k: v for k, v in options.items() if k in loader.options}
    plugin = _is_plugin(p)
    try:
        plan = loader.read(p, **accepted)
    except PlanError as exc:
        raise _located(exc, p) from exc
    except AsiDesignError:
        raise
    except (Exception, SystemExit) as exc:  # a plugin calling sys.exit() must not end the command
        if not plugin:
            raise
        raise PluginError.failed(_who(loader), "read()", exc, on=str(p)) from exc
    if plugin and not isinstance(plan, FloorPlan):
        raise PluginError(f"{_who(loader)}: read() returned {type(plan).__name__} for {p}, not a FloorPlan")
    return plan


def save_plan(plan: FloorPlan, path: str | os.PathLike) -> Path:
    """Write ``plan`` in the format ``path``'s suffix names; nothing is left behind on failure."""
    p = Path(path)
    loader = loader_for(p)
    if loader.write is None:
        raise PlanFormatError(f"{loader.name} files can be read but not written", path=str(p))
    with atomic_output(p) as tmp:
        try:
            loader.write(plan, tmp)
        except AsiDesignError:
            raise
        except (Exception, SystemExit) as exc:
            if not _is_plugin(p):
                raise
            raise PluginError.failed(_who(loader), "write()", exc, on=str(p)) from exc
    return p


def _is_plugin(path: Path) -> bool:
    """Whether ``path``'s format is read by a plugin's loader (or one registered in code), not a built-in one."""
    return path.suffix.lower() not in BUILTIN_SUFFIXES


def _who(loader: Loader) -> str:
    return LOADERS.describe(loader.name)


def _located(exc: PlanError, path: Path) -> PlanError:
    try:
        return exc.located(path=str(path))
    except (TypeError, AttributeError):  # a plugin's own PlanError subclass with another signature
        message = getattr(exc, "message", None) or str(exc)
        return PlanError(message, path=getattr(exc, "path", None) or str(path), where=getattr(exc, "where", None))
