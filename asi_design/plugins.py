"""The plugin manager: finds plugins through entry points and fills the registries.

Every plugin, the first-party elements in ``plugins/`` included, is found the same way: an
entry point in the ``asi_design`` group naming a module whose hooks are marked with
:data:`hookimpl` (specs in :mod:`asi_design.hookspecs`). Loading is lazy: nothing is imported
until something asks for a registry (:func:`get_plugin_manager`, :func:`get_element_type`...),
so commands that need no plugin never pay for one.

A plugin that raises, at import or in a hook, or that returns something unusable, is recorded
as broken (entry point, distribution, one-line error), warned about once on stderr and left
out entirely, so one bad install cannot break unrelated commands; ``asi-design plugins list``
shows it.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import sys
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib.metadata import EntryPoint, entry_points
from pathlib import Path
from types import ModuleType
from typing import Any

import pluggy

from asi_design import hookspecs
from asi_design.elements import ElementType
from asi_design.errors import AsiDesignError
from asi_design.hookspecs import hookimpl
from asi_design.registry import Registry

__all__ = [
    "GROUP",
    "BUILTIN_ENTRY_POINT",
    "hookimpl",
    "Metric",
    "PluginInfo",
    "ELEMENT_TYPES",
    "METRICS",
    "SHOOTER_POLICIES",
    "get_plugin_manager",
    "plugin_infos",
    "element_types",
    "get_element_type",
    "metrics",
    "shooter_policies",
    "provider_of",
    "reset_plugins",
]

GROUP = "asi_design"
BUILTIN_ENTRY_POINT = "builtin_elements"
_BUILTIN_MODULE = "asi_design_plugins"
_HOOKS = ("asi_design_element_types", "asi_design_layout_loaders", "asi_design_metrics", "asi_design_shooter_policies")


@dataclass(frozen=True, kw_only=True)
class Metric:
    """A per-episode number a plugin adds to reports.

    Attributes:
        name: column name in run records and reports (``sight_exposure``).
        function: ``function(record) -> float`` over one
            :class:`asi_design.sim.EpisodeRecord` (counts, rates, harm positions and times,
            shooter trajectory); must be deterministic.
        description: one line for listings and report legends.
        unit: ``s``, ``%``, ``m``... or empty.
    """

    name: str
    function: Callable[[Any], float]
    description: str = ""
    unit: str = ""


@dataclass(frozen=True, kw_only=True)
class PluginInfo:
    """What ``plugins list`` shows about one entry point.

    Attributes:
        name: the entry-point name (``builtin_elements``, ``bollards``).
        value: what it points at (``asi_design_bollards``).
        dist, version: the distribution that declares it (``?`` when its metadata is missing).
        status: ``ok`` or ``broken``.
        error: for broken plugins, one line: ``ImportError: No module named 'shapely2'``.
        provides: ``(type, name)`` pairs, type being element / loader / metric / shooter.
    """

    name: str
    value: str
    dist: str
    version: str
    status: str = "ok"
    error: str | None = None
    provides: tuple[tuple[str, str], ...] = ()

    @property
    def broken(self) -> bool:
        return self.status != "ok"


ELEMENT_TYPES: Registry[ElementType] = Registry("design element kind")
METRICS: Registry[Metric] = Registry("metric")
SHOOTER_POLICIES: Registry[Callable[..., Any]] = Registry("shooter policy")
"""Policies from plugins only; each is also registered into ``asi_design.shooters.SHOOTERS``."""


@dataclass
class _State:
    pm: pluggy.PluginManager | None = None
    infos: list[PluginInfo] = field(default_factory=list)
    provider: dict[tuple[str, str], PluginInfo] = field(default_factory=dict)
    loaders: list[str] = field(default_factory=list)  # names this manager put into io.LOADERS
    shooters: list[str] = field(default_factory=list)  # ... and into asi_design.shooters.SHOOTERS
    warned: set[str] = field(default_factory=set)


_STATE = _State()
_LOCK = threading.RLock()


def get_plugin_manager() -> pluggy.PluginManager:
    """The process-wide plugin manager, loading every plugin on first call."""
    with _LOCK:
        if _STATE.pm is None:
            _load_all()
        assert _STATE.pm is not None
        return _STATE.pm


def plugin_infos() -> tuple[PluginInfo, ...]:
    """Every entry point seen, working or broken, built-ins first."""
    get_plugin_manager()
    return tuple(_STATE.infos)


def element_types() -> Registry[ElementType]:
    get_plugin_manager()
    return ELEMENT_TYPES


def get_element_type(kind: str) -> ElementType:
    """The element type for ``kind``; :class:`UnknownNameError` with "did you mean" otherwise."""
    return element_types().get(kind)


def metrics() -> Registry[Metric]:
    get_plugin_manager()
    return METRICS


def shooter_policies() -> Registry[Callable[..., Any]]:
    get_plugin_manager()
    return SHOOTER_POLICIES


def provider_of(kind: str, name: str) -> PluginInfo | None:
    """Which plugin provided the ``kind`` (element / loader / metric / shooter) called ``name``."""
    get_plugin_manager()
    return _STATE.provider.get((kind, name))


def reset_plugins() -> None:
    """Forget every plugin so the next use rediscovers entry points (tests, after an install)."""
    with _LOCK:
        from asi_design import io

        for name in _STATE.loaders:
            io.LOADERS._items.pop(name, None)
        if _STATE.shooters:
            shooters = _shooter_registry()
            for name in _STATE.shooters:
                shooters._items.pop(name, None)
        for reg in (ELEMENT_TYPES, METRICS, SHOOTER_POLICIES):
            reg._items.clear()
        _STATE.pm = None
        _STATE.infos.clear()
        _STATE.provider.clear()
        _STATE.loaders.clear()
        _STATE.shooters.clear()
        _STATE.warned.clear()


# ---------------------------------------------------------------------- loading
def _entry_points() -> list[EntryPoint]:
    """The group's entry points, deduplicated (a source checkout can expose its metadata twice)."""
    seen: dict[tuple[str, str], EntryPoint] = {}
    for ep in entry_points(group=GROUP):
        seen.setdefault((ep.name, ep.value), ep)
    eps = list(seen.values())
    eps.sort(key=lambda ep: (ep.value != _BUILTIN_MODULE, ep.name))
    return eps


def _dist_of(ep: EntryPoint | None) -> tuple[str, str]:
    dist = getattr(ep, "dist", None) if ep is not None else None
    if dist is None:
        return ("asi-design", _own_version()) if ep is None else ("?", "?")
    return (dist.metadata["Name"] or "?", dist.version or "?")


def _own_version() -> str:
    from asi_design import __version__

    return __version__


def _load_all() -> None:
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    _STATE.pm = pm
    eps: list[EntryPoint | None] = list(_entry_points())
    if not any(ep is not None and ep.value == _BUILTIN_MODULE for ep in eps):
        eps.insert(0, None)  # distribution metadata missing: import the built-ins directly
    for ep in eps:
        name, value = (BUILTIN_ENTRY_POINT, _BUILTIN_MODULE) if ep is None else (ep.name, ep.value)
        dist, version = _dist_of(ep)
        info = PluginInfo(name=name, value=value, dist=dist, version=version)
        try:
            module = _builtin_module() if value == _BUILTIN_MODULE else ep.load()
            if pm.is_registered(module) or pm.has_plugin(name):
                raise AsiDesignError(f"plugin {name!r} is already registered under another entry point")
            pm.register(module, name=name)
            try:
                provided = _collect(pm, name, module)
            except BaseException:
                pm.unregister(module)
                raise
        except (Exception, SystemExit) as exc:  # a plugin calling sys.exit() must not end the command
            _record_broken(info, exc)
            continue
        _install(info, provided)


def _builtin_module() -> ModuleType:
    """``asi_design_plugins``, from the install or, in a source checkout, from ``plugins/``."""
    try:
        return importlib.import_module(_BUILTIN_MODULE)
    except ModuleNotFoundError as exc:
        if exc.name != _BUILTIN_MODULE:
            raise
    init = Path(__file__).resolve().parent.parent / "plugins" / "__init__.py"
    if not init.exists():
        raise ModuleNotFoundError(f"No module named {_BUILTIN_MODULE!r} and no plugins/ beside the package")
    spec = importlib.util.spec_from_file_location(_BUILTIN_MODULE, init, submodule_search_locations=[str(init.parent)])
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[_BUILTIN_MODULE] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(_BUILTIN_MODULE, None)
        raise
    return module


def _collect(pm: pluggy.PluginManager, name: str, module: Any) -> list[tuple[str, str, Any]]:
    """Call each of one plugin's hooks and check what they return: ``(type, name, object)``."""
    from asi_design.io import Loader

    for caller in pm.get_hookcallers(module) or ():
        if caller.name not in _HOOKS:
            raise AsiDesignError(f"implements unknown hook {caller.name!r}")
    out: list[tuple[str, str, Any]] = []
    for hook in _HOOKS:
        for impl in getattr(pm.hook, hook).get_hookimpls():
            if impl.plugin_name != name:
                continue
            items = impl.function()
            if items is None:
                continue
            if isinstance(items, (str, bytes)) or not hasattr(items, "__iter__"):
                raise AsiDesignError(f"{hook}() returned {type(items).__name__}, not a list")
            for item in items:
                out.append(_checked(hook, item, Loader))
    names = [(t, n) for t, n, _ in out]
    dupes = sorted({x for x in names if names.count(x) > 1})
    if dupes:
        raise AsiDesignError(f"provides {dupes[0][0]} {dupes[0][1]!r} twice")
    return out


def _checked(hook: str, item: Any, loader_cls: type) -> tuple[str, str, Any]:
    if hook == "asi_design_element_types":
        if not isinstance(item, ElementType):
            raise AsiDesignError(f"{hook}() returned {type(item).__name__}, not asi_design.elements.ElementType")
        return ("element", item.kind, item)
    if hook == "asi_design_layout_loaders":
        if not isinstance(item, loader_cls):
            raise AsiDesignError(f"{hook}() returned {type(item).__name__}, not asi_design.io.Loader")
        taken = sorted(set(item.suffixes) & _builtin_suffixes())
        if taken:
            raise AsiDesignError(f"loader {item.name!r} claims built-in suffix {taken[0]!r}")
        return ("loader", item.name, item)
    if hook == "asi_design_metrics":
        if isinstance(item, tuple) and len(item) in (2, 3, 4):
            item = Metric(name=item[0], function=item[1], **dict(zip(("description", "unit"), item[2:])))
        if not isinstance(item, Metric) or not callable(item.function) or not item.name:
            raise AsiDesignError(f"{hook}() returned {item!r}, not a Metric")
        return ("metric", item.name, item)
    if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], str) and callable(item[1])):
        raise AsiDesignError(f"{hook}() returned {item!r}, not a (name, factory) pair")
    return ("shooter", item[0], item[1])


def _shooter_registry() -> Registry | None:
    """``asi_design.shooters.SHOOTERS``, imported only when a plugin brings a policy (it loads numba)."""
    try:
        from asi_design.shooters import SHOOTERS
    except ImportError:  # pragma: no cover - shooters ship with the package
        return None
    return SHOOTERS


def _builtin_suffixes() -> set[str]:
    from asi_design import io

    return set(getattr(io, "_BUILTIN_MODULES", {}))


def _install(info: PluginInfo, provided: list[tuple[str, str, Any]]) -> None:
    """Register everything one plugin provides, or nothing if any name is taken."""
    from asi_design import io

    registries = {"element": ELEMENT_TYPES, "loader": io.LOADERS, "metric": METRICS, "shooter": SHOOTER_POLICIES}
    shooters = _shooter_registry() if any(k == "shooter" for k, _, _ in provided) else None
    for kind, name, _ in provided:
        if name in registries[kind] or (kind == "shooter" and shooters is not None and name in shooters):
            owner = _STATE.provider.get((kind, name))
            by = f"{owner.name} ({owner.dist})" if owner else "asi-design itself"
            assert _STATE.pm is not None
            _STATE.pm.unregister(name=info.name)
            _record_broken(info, AsiDesignError(f"{kind} {name!r} is already provided by {by}"))
            return
    info = dataclasses.replace(info, provides=tuple((k, n) for k, n, _ in provided))
    for kind, name, obj in provided:
        if kind == "loader":
            io.register_loader(obj)
            _STATE.loaders.append(name)
        elif kind == "shooter":
            SHOOTER_POLICIES.register(name, obj)
            if shooters is not None:  # so asi_design.shooters.get_shooter(name) finds it too
                shooters.register(name, obj)
                _STATE.shooters.append(name)
        else:
            registries[kind].register(name, obj)
        _STATE.provider[(kind, name)] = info
    _STATE.infos.append(info)


def _record_broken(info: PluginInfo, exc: BaseException) -> None:
    msg = f"{type(exc).__name__}: {exc}".splitlines()[0] if str(exc) else type(exc).__name__
    broken = dataclasses.replace(info, status="broken", error=msg, provides=())
    _STATE.infos.append(broken)
    if info.name not in _STATE.warned:
        _STATE.warned.add(info.name)
        print(f"asi-design: warning: plugin {info.name!r} ({info.dist}) is broken and was skipped: {msg}"
              " (see 'asi-design plugins list')", file=sys.stderr)
