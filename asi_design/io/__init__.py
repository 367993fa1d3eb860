"""Reading and writing floor plans: the only place that imports pxr, ifcopenshell or yaml.

``load_plan(path)`` picks a loader by file suffix, ``save_plan(plan, path)`` a writer. Built-in
loaders live in sibling modules, each exposing ``LOADER``; they are imported only when a file
of their kind is read, so reading YAML never pays for pxr. Plugins add loaders through the
``asi_design_layout_loaders`` hook (see :mod:`asi_design.plugins`), which calls
:func:`register_loader`.
"""

from __future__ import annotations

import importlib
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from asi_design.errors import PlanError, PlanFormatError
from asi_design.floorplan import FloorPlan
from asi_design.registry import Registry, suggest

__all__ = ["Loader", "LOADERS", "register_loader", "load_plan", "save_plan", "atomic_output", "loader_for"]


@dataclass(frozen=True, kw_only=True)
class Loader:
    """A floor-plan file format.

    Attributes:
        read: ``read(path, **options) -> FloorPlan``; raises :class:`PlanError` naming the file.
        write: ``write(plan, path)`` or ``None`` for read-only formats; called on a temporary
            path that is renamed into place only on success.
    """

    name: str
    suffixes: tuple[str, ...]
    read: Callable[..., FloorPlan]
    write: Callable[[FloorPlan, Path], None] | None = None
    description: str = ""
    options: tuple[str, ...] = field(default=())  # names of read options it accepts


LOADERS: Registry[Loader] = Registry("layout loader")

_BUILTIN_MODULES = {
    ".yaml": "asi_design.io.yaml_plan",
    ".yml": "asi_design.io.yaml_plan",
    ".usda": "asi_design.io.usd_plan",
    ".usd": "asi_design.io.usd_plan",
    ".usdc": "asi_design.io.usd_plan",
    ".ifc": "asi_design.io.ifc_plan",
}


def register_loader(loader: Loader, *, replace: bool = False) -> Loader:
    return LOADERS.register(loader.name, loader, replace=replace)


def loader_for(path: str | os.PathLike) -> Loader:
    """The loader for ``path``'s suffix; a :class:`PlanFormatError` listing known suffixes if none."""
    suffix = Path(path).suffix.lower()
    for _, loader in LOADERS.items():
        if suffix in loader.suffixes:
            return loader
    module = _BUILTIN_MODULES.get(suffix)
    if module is not None:
        loader = importlib.import_module(module).LOADER
        if loader.name not in LOADERS:
            register_loader(loader)
        return LOADERS.get(loader.name)
    from asi_design.plugins import get_plugin_manager

    get_plugin_manager()  # a format no built-in reads: plugin loaders register on first use
    for _, loader in LOADERS.items():
        if suffix in loader.suffixes:
            return loader
    known = sorted(set(_BUILTIN_MODULES) | {s for _, ld in LOADERS.items() for s in ld.suffixes})
    raise PlanFormatError(
        f"unknown plan format {suffix or '(no suffix)'!r}{suggest(suffix, known)}", path=str(path)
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
    try:
        return loader.read(p, **accepted)
    except PlanError as exc:
        raise exc.located(path=str(p)) from exc


def save_plan(plan: FloorPlan, path: str | os.PathLike) -> Path:
    """Write ``plan`` in the format ``path``'s suffix names; nothing is left behind on failure."""
    p = Path(path)
    loader = loader_for(p)
    if loader.write is None:
        raise PlanFormatError(f"{loader.name} files can be read but not written", path=str(p))
    with atomic_output(p) as tmp:
        loader.write(plan, tmp)
    return p


class atomic_output:
    """Context manager yielding a temporary path beside ``path``; renamed onto it only on success.

    The temporary keeps the target's suffix, since some writers (pxr) pick the format by it.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self.tmp: Path | None = None

    def __enter__(self) -> Path:
        parent = self.path.parent
        if not parent.exists():
            raise PlanFormatError("output folder does not exist", path=str(parent))
        fd, name = tempfile.mkstemp(prefix=f".{self.path.stem}.", suffix=self.path.suffix, dir=parent)
        os.close(fd)
        os.unlink(name)
        self.tmp = Path(name)
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> None:
        assert self.tmp is not None
        if exc_type is None and self.tmp.exists():
            os.replace(self.tmp, self.path)
        elif self.tmp.exists():
            self.tmp.unlink()
