"""The plugin manager: finds plugins, validates their hooks, and records what broke.

Every plugin, the first-party elements in ``plugins/`` included, is found the same way: an
entry point in the ``asi_design`` group naming a module whose hooks are marked with
:data:`~asi_design.plugins.hookspecs.hookimpl`. The manager knows no stage of the pipeline: it
loads entry points, lets pluggy validate each implementation against its spec, and hands each
stage the items one hook returns (:func:`contributions`), one plugin at a time, so a failure is
blamed on the plugin that caused it. The stages check the items themselves and own their
registries (:class:`~asi_design.plugins.registry.PluginRegistry`).

Loading is lazy: nothing is imported until a registry is first asked, so commands that need no
plugin never pay for one. What fails is kept as narrow as it can be:

- a plugin that raises at import, or whose hook has a signature pluggy refuses, is broken and
  left out whole, with pluggy's reason in the message;
- a hook that raises, or an item a stage refuses, costs only that hook's or that item's
  contribution; a name another plugin already provides is refused on its own, with a warning
  naming both providers;
- a hook implementation whose name is no hook gets a "did you mean" warning.

What plugins provide is then called by the stages, and each such call is guarded there: a
loader's ``read``/``write`` (:mod:`asi_design.io.registry`), a shooter's factory, ``reset`` and
``act`` (:mod:`asi_design.shooters.registry`, :func:`asi_design.sim.run_episodes`), an element's
``build`` (:mod:`asi_design.elements.apply`) and a metric's function
(:mod:`asi_design.runs.metrics`). What fails there ends the command with one
:class:`~asi_design.core.errors.PluginError` line naming the item as :func:`describe` does.

Each problem is warned about once on stderr and listed by ``asi-design plugins list``. A plugin
is switched off for one command with ``--disable-plugin NAME`` or the environment variable
:data:`DISABLE_ENV` (comma-separated names), as pytest's ``-p no:NAME`` does.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from importlib.metadata import EntryPoint, entry_points
from pathlib import Path
from types import ModuleType
from typing import Any

import pluggy

from asi_design.core.errors import AsiDesignError, one_line
from asi_design.core.registry import suggest
from asi_design.core.version import __version__
from asi_design.plugins import hookspecs

__all__ = [
    "BUILTIN_ENTRY_POINT",
    "DISABLE_ENV",
    "GROUP",
    "PluginInfo",
    "contributions",
    "describe",
    "disable_plugins",
    "failed_providers",
    "generation",
    "get_plugin_manager",
    "plugin_infos",
    "reset_plugins",
    "warn",
    "would_provide",
]

GROUP = "asi_design"
BUILTIN_ENTRY_POINT = "builtin_elements"
DISABLE_ENV = "ASI_DESIGN_DISABLE_PLUGINS"
_BUILTIN_MODULE = "asi_design_plugins"


@dataclass(frozen=True, kw_only=True)
class PluginInfo:
    """What ``plugins list`` shows about one entry point.

    Attributes:
        name: the entry-point name (``builtin_elements``, ``bollards``).
        value: what it points at (``asi_design_bollards``).
        dist, version: the distribution that declares it (``?`` when its metadata is missing).
        status: ``ok``, ``broken`` (left out whole) or ``disabled`` (switched off for this command).
        error: for broken plugins, one line: ``ImportError: No module named 'shapely2'``.
        provides: ``(type, name)`` pairs, type being element / loader / metric / shooter.
        problems: what was refused or failed without breaking the whole plugin, one line each.
    """

    name: str
    value: str
    dist: str
    version: str
    status: str = "ok"
    error: str | None = None
    provides: tuple[tuple[str, str], ...] = ()
    problems: tuple[str, ...] = ()

    @property
    def broken(self) -> bool:
        return self.status == "broken"

    @property
    def label(self) -> str:
        """``'bollards' (asi-design-bollards 0.1.0)``: how messages name the plugin."""
        return f"plugin {self.name!r} ({self.dist} {self.version})"


def describe(info: PluginInfo | None, kind: str, name: str) -> str:
    """How an error names one item: by its plugin, or as built-in (the stage's own, the first-party plugin's).

    ``plugin 'asi_extra' (asi-extra 0.1.0) shooter 'camper'``, ``built-in shooter 'greedy'``,
    ``built-in design element 'wing_wall'``.
    """
    if info is None or info.name == BUILTIN_ENTRY_POINT:
        return f"built-in {kind} {name!r}"
    return f"{info.label} {kind} {name!r}"


@dataclass
class _State:
    pm: pluggy.PluginManager | None = None
    infos: list[PluginInfo] = field(default_factory=list)
    modules: dict[str, Any] = field(default_factory=dict)  # working plugins, by entry-point name
    provides: dict[str, list[tuple[str, str]]] = field(default_factory=dict)
    problems: dict[str, list[str]] = field(default_factory=dict)
    collected: dict[str, list[tuple[str, Any, str]]] = field(default_factory=dict)  # hook -> (name, obj, plugin)
    disabled: set[str] | None = None  # None: read DISABLE_ENV when loading
    warned: set[str] = field(default_factory=set)
    generation: int = 0


_STATE = _State()
_LOCK = threading.RLock()


def get_plugin_manager() -> pluggy.PluginManager:
    """The process-wide plugin manager, loading every plugin on first call."""
    with _LOCK:
        if _STATE.pm is None:
            _load_all()
        assert _STATE.pm is not None
        return _STATE.pm


def generation() -> int:
    """A number that changes whenever plugins are forgotten, so registries know to refill."""
    return _STATE.generation


def plugin_infos() -> tuple[PluginInfo, ...]:
    """Every entry point seen, working, broken or disabled, built-ins first.

    ``provides`` and ``problems`` list what the stages have collected so far; ``asi-design
    plugins list`` asks every registry first, so there they are complete.
    """
    with _LOCK:
        get_plugin_manager()
        return tuple(_snapshot(info) for info in _STATE.infos)


def disable_plugins(names: Iterable[str] | None) -> None:
    """Leave the named plugins (entry-point names) out from now on; ``None``: as :data:`DISABLE_ENV` says.

    Loaded plugins are forgotten only when the choice changes, so a command line that calls this
    with ``None`` on every command costs nothing.
    """
    with _LOCK:
        wanted = None if names is None else {n.strip() for n in names if n and n.strip()}
        if wanted != _STATE.disabled:
            reset_plugins()
            _STATE.disabled = wanted


def reset_plugins() -> None:
    """Forget every plugin so the next use rediscovers entry points (tests, after an install)."""
    with _LOCK:
        _STATE.pm = None
        _STATE.infos.clear()
        _STATE.modules.clear()
        _STATE.provides.clear()
        _STATE.problems.clear()
        _STATE.collected.clear()
        _STATE.warned.clear()
        _STATE.generation += 1


def contributions(
    hook: str,
    *,
    kind: str,
    accept: Callable[[Any], tuple[str, Any]],
    taken: Callable[[str], str | None] = lambda name: None,
) -> list[tuple[str, Any, PluginInfo]]:
    """Ask every working plugin's ``hook`` on its own and return ``(name, object, plugin)`` triples.

    Args:
        hook: the hook to call (one of :data:`~asi_design.plugins.hookspecs.HOOKS`).
        kind: what the items are, in listings and messages (``element``, ``loader``...).
        accept: the stage's check of one item: returns ``(name, object)`` or raises
            :class:`AsiDesignError` saying why it refuses the item.
        taken: who already owns a name outside plugins (``"asi-design itself"``), or ``None``.

    A hook that raises, an item ``accept`` refuses and a name already taken (by the stage or by
    a plugin loaded earlier: built-ins first, then by entry-point name) are each refused alone,
    recorded on their plugin and warned about once. The result is computed once per generation.
    """
    with _LOCK:
        pm = get_plugin_manager()
        if hook not in _STATE.collected:
            _STATE.collected[hook] = _collect(pm, hook, kind, accept, taken)
        infos = {info.name: info for info in _STATE.infos}
        return [(name, obj, _snapshot(infos[plugin])) for name, obj, plugin in _STATE.collected[hook]]


def _collect(
    pm: pluggy.PluginManager,
    hook: str,
    kind: str,
    accept: Callable[[Any], tuple[str, Any]],
    taken: Callable[[str], str | None],
) -> list[tuple[str, Any, str]]:
    out: list[tuple[str, Any, str]] = []
    owners: dict[str, PluginInfo] = {}
    for info in _STATE.infos:
        module = _STATE.modules.get(info.name)
        if module is None:
            continue
        impls = [i for i in getattr(pm.hook, hook).get_hookimpls() if i.plugin is module]
        for impl in impls:
            try:
                items = impl.function()
                if items is None:
                    items = []
                if isinstance(items, (str, bytes)) or not isinstance(items, Iterable):
                    raise AsiDesignError(f"{hook}() returned {type(items).__name__}, not a list")
                items = list(items)
            except (Exception, SystemExit) as exc:  # a plugin calling sys.exit() must not end the command
                _problem(info, f"{hook}() failed and provides nothing: {_one_line(exc)}")
                continue
            for item in items:
                try:
                    name, obj = accept(item)
                    hash(name)
                except AsiDesignError as exc:
                    _problem(info, f"{hook}() item refused: {exc}")
                    continue
                except Exception as exc:  # an item so malformed that the stage's check itself trips
                    _problem(info, f"{hook}() item refused: {_one_line(exc)}")
                    continue
                owner = owners.get(name)
                other = f"{owner.label}" if owner is not None else taken(name)
                if other is not None:
                    _problem(
                        info,
                        f"{kind} {name!r} is already provided by {other}; this plugin's {kind} {name!r} is ignored",
                    )
                    continue
                owners[name] = info
                _STATE.provides.setdefault(info.name, []).append((kind, name))
                out.append((name, obj, info.name))
    return out


def failed_providers(hook: str) -> list[PluginInfo]:
    """Plugins that are broken or disabled, or whose ``hook`` failed: who might have provided a missing name."""
    with _LOCK:
        get_plugin_manager()
        out = []
        for info in _STATE.infos:
            failed = any(p.startswith(f"{hook}() failed") for p in _STATE.problems.get(info.name, ()))
            if info.status != "ok" or failed:
                out.append(_snapshot(info))
        return out


def would_provide(
    info: PluginInfo, hook: str, accept: Callable[[Any], tuple[str, Any]]
) -> list[tuple[str, Any]] | None:
    """What a disabled plugin's ``hook`` would give, as ``(name, object)`` pairs; ``None`` if unknown.

    Asked only after a name was not found, so a hint can say "provided by plugin X, which is
    disabled" instead of naming every disabled plugin. The plugin is imported but not registered;
    any failure (it may be disabled because it is broken) gives ``None``.
    """
    if info.status != "disabled":
        return None
    try:
        ep = next((ep for ep in _entry_points() if ep.name == info.name), None)
        module = _builtin_module() if info.value == _BUILTIN_MODULE else (ep.load() if ep is not None else None)
        function = getattr(module, hook, None)
        if function is None:
            return []
        out = []
        for item in function() or ():
            try:
                out.append(accept(item))
            except Exception:
                continue
        return out
    except (Exception, SystemExit):
        return None


def warn(message: str, *, key: str | None = None) -> None:
    """One warning line on stderr, at most once per ``key`` (default: the message) per generation."""
    key = key or message
    if key not in _STATE.warned:
        _STATE.warned.add(key)
        print(f"asi-design: warning: {message}", file=sys.stderr)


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
        return ("asi-design", __version__) if ep is None else ("?", "?")
    return (dist.metadata["Name"] or "?", dist.version or "?")


def _disabled() -> set[str]:
    if _STATE.disabled is not None:
        return _STATE.disabled
    return {n.strip() for n in os.environ.get(DISABLE_ENV, "").split(",") if n.strip()}


def _load_all() -> None:
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    _STATE.pm = pm
    eps: list[EntryPoint | None] = list(_entry_points())
    if not any(ep is not None and ep.value == _BUILTIN_MODULE for ep in eps):
        eps.insert(0, None)  # distribution metadata missing: import the built-ins directly
    off = _disabled()
    names = [BUILTIN_ENTRY_POINT if ep is None else ep.name for ep in eps]
    for name in sorted(off - set(names)):
        warn(f"--disable-plugin {name}: no plugin of that name is installed{suggest(name, names)}")
    for ep, name in zip(eps, names):
        value = _BUILTIN_MODULE if ep is None else ep.value
        dist, version = _dist_of(ep)
        info = PluginInfo(name=name, value=value, dist=dist, version=version)
        if name in off:
            _STATE.infos.append(PluginInfo(name=name, value=value, dist=dist, version=version, status="disabled"))
            continue
        try:
            module = _builtin_module() if value == _BUILTIN_MODULE else ep.load()
            if pm.is_registered(module) or pm.has_plugin(name):
                raise AsiDesignError(f"plugin {name!r} is already registered under another entry point")
            try:
                pm.register(module, name=name)
            except pluggy.PluginValidationError:
                if pm.has_plugin(name):
                    pm.unregister(name=name)
                raise
        except (Exception, SystemExit) as exc:  # a plugin calling sys.exit() must not end the command
            _record_broken(info, exc)
            continue
        _STATE.infos.append(info)
        _STATE.modules[name] = module
        for caller in pm.get_hookcallers(module) or ():
            if caller.name not in hookspecs.HOOKS:
                _problem(
                    info,
                    f"implements {caller.name!r}, which is no asi-design hook"
                    f"{suggest(caller.name, list(hookspecs.HOOKS), n=1, cutoff=0.8)}; it is never called",
                )


def _validation_reason(exc: pluggy.PluginValidationError) -> str:
    """pluggy's multi-line reason as one line: which hook, which definition, what is wrong."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    head, rest = lines[0], lines[1:]
    definition = next((ln.split(":", 1)[1].strip() for ln in rest if ln.startswith("hookimpl definition")), None)
    reason = "; ".join(ln.replace("can not", "cannot") for ln in rest if not ln.startswith("hookimpl definition"))
    return f"{head}: {reason or 'invalid hook implementation'}" + (f" (definition: {definition})" if definition else "")


def _builtin_module() -> ModuleType:
    """``asi_design_plugins``, from the install or, in a source checkout, from ``plugins/``."""
    try:
        return importlib.import_module(_BUILTIN_MODULE)
    except ModuleNotFoundError as exc:
        if exc.name != _BUILTIN_MODULE:
            raise
    init = Path(__file__).resolve().parents[2] / "plugins" / "__init__.py"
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


_one_line = one_line


def _snapshot(info: PluginInfo) -> PluginInfo:
    return PluginInfo(
        name=info.name,
        value=info.value,
        dist=info.dist,
        version=info.version,
        status=info.status,
        error=info.error,
        provides=tuple(_STATE.provides.get(info.name, ())),
        problems=tuple(_STATE.problems.get(info.name, ())),
    )


def _problem(info: PluginInfo, message: str) -> None:
    _STATE.problems.setdefault(info.name, []).append(message)
    warn(f"{info.label}: {message} (see 'asi-design plugins list')", key=f"{info.name}: {message}")


def _record_broken(info: PluginInfo, exc: BaseException) -> None:
    if isinstance(exc, pluggy.PluginValidationError):
        msg = f"{type(exc).__name__}: {_validation_reason(exc)}"
    else:
        msg = _one_line(exc)
    broken = PluginInfo(
        name=info.name, value=info.value, dist=info.dist, version=info.version, status="broken", error=msg
    )
    _STATE.infos.append(broken)
    warn(f"{info.label} is broken and was skipped: {msg} (see 'asi-design plugins list')", key=f"broken {info.name}")
