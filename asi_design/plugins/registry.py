"""``PluginRegistry``: a stage's registry by name, filled from its own items and from one hook.

Each stage that plugins extend (elements, loaders, metrics, shooters) owns one of these. Items
the stage registers itself (built-ins, or what a user registers in code) come first; on the
first lookup, and again after :func:`~asi_design.plugins.manager.reset_plugins`, the registry
asks its hook through :func:`~asi_design.plugins.manager.contributions`, with the stage's own
check of each item. A miss says "did you mean" and, when a plugin that might have provided the
name is broken, says that too: a plan asking for an element of a broken plugin learns why.
"""

from __future__ import annotations

import difflib
import threading
from collections.abc import Callable, Iterator
from typing import Any, Generic, TypeVar

from asi_design.core.errors import UnknownNameError
from asi_design.core.registry import Registry
from asi_design.plugins import manager

__all__ = ["OWN", "PluginRegistry"]

T = TypeVar("T")

OWN = "asi-design itself"
"""Who provides the items a stage registers in code, in messages."""


class PluginRegistry(Generic[T]):
    """A :class:`~asi_design.core.registry.Registry` that also holds what plugins provide.

    Args:
        what: the noun used in messages (``design element kind``).
        hook: the hook whose items fill it (``asi_design_element_types``).
        kind: the short type name in ``plugins list`` (``element``).
        accept: ``accept(item) -> (name, object)``, raising
            :class:`~asi_design.core.errors.AsiDesignError` for an item the stage refuses.
    """

    def __init__(self, what: str, *, hook: str, kind: str, accept: Callable[[Any], tuple[str, T]]):
        self.what = what
        self.hook = hook
        self.kind = kind
        self._accept = accept
        self._own: Registry[T] = Registry(what)
        self._all: Registry[T] = Registry(what)
        self._providers: dict[str, manager.PluginInfo] = {}
        self._generation: int | None = None
        self._lock = threading.RLock()

    # ------------------------------------------------------------------ own items
    def register(self, name: str, item: T, *, replace: bool = False) -> T:
        """Register an item of the stage's own (it wins over any plugin of the same name)."""
        with self._lock:
            self._own.register(name, item, replace=replace)
            self._generation = None  # refill, so a plugin item of that name is refused
            return item

    def unregister(self, name: str) -> None:
        """Forget an item registered with :meth:`register` (tests)."""
        with self._lock:
            self._own.unregister(name)
            self._generation = None

    # ------------------------------------------------------------------ lookups
    def _sync(self) -> Registry[T]:
        with self._lock:
            gen = manager.generation()
            if self._generation != gen:
                merged: Registry[T] = Registry(self.what)
                for name, item in self._own.items():
                    merged.register(name, item)
                providers = {}
                for name, obj, info in manager.contributions(
                    self.hook, kind=self.kind, accept=self._accept, taken=lambda n: OWN if n in self._own else None
                ):
                    merged.register(name, obj)
                    providers[name] = info
                self._all, self._providers, self._generation = merged, providers, gen
            return self._all

    def get(self, name: str) -> T:
        """The item called ``name``; :class:`UnknownNameError` with "did you mean" otherwise."""
        registry = self._sync()
        try:
            return registry.get(name)
        except UnknownNameError as exc:
            close = bool(difflib.get_close_matches(str(name), list(registry), n=1, cutoff=0.5))
            hint = self.not_in_use(lambda n, _item: n == name, typo=close)
            if not hint:
                raise
            raise UnknownNameError(f"{exc}; {hint}") from None

    def not_in_use(self, matches: Callable[[str, T], bool], *, typo: bool = False) -> str:
        """Which installed plugins that are not in use might provide what a lookup missed.

        A disabled plugin is named only when its hook, asked now, gives an item ``matches``
        accepts (``provided by plugin 'bollards' ..., which is disabled for this command``). A
        broken plugin, or one whose hook failed, cannot say what it would give: it is named only
        when the miss is not a likely typo (``typo``: a close known name exists). ``""`` if none.

        Args:
            matches: ``matches(name, item)``: whether the item is what was looked up.
            typo: whether the looked-up name is close to a known one.
        """
        sure, maybe = [], []
        for info in manager.failed_providers(self.hook):
            if info.status == "disabled":
                given = manager.would_provide(info, self.hook, self._accept)
                if given is None:
                    if not typo:
                        maybe.append(_why(info, self.hook))
                elif any(matches(n, item) for n, item in given):
                    sure.append(info.label)
            elif not typo:
                maybe.append(_why(info, self.hook))
        if sure:
            return f"it is provided by {' and '.join(sure)}, which is disabled for this command"
        if maybe:
            return (
                f"it may come from a plugin that is installed but not in use: {'; '.join(maybe)}"
                " (see 'asi-design plugins list')"
            )
        return ""

    def provider(self, name: str) -> manager.PluginInfo | None:
        """The plugin that provides ``name`` (``None`` for the stage's own items)."""
        self._sync()
        return self._providers.get(name)

    def describe(self, name: str, *, kind: str | None = None) -> str:
        """How errors name the item ``name``: ``plugin 'asi_extra' (asi-extra 0.1.0) shooter 'camper'``.

        The stage's own items and the first-party plugin's are ``built-in shooter 'greedy'``;
        ``kind`` replaces the registry's short type name (``design element`` for ``element``).
        """
        try:
            info = self.provider(name)
        except Exception:  # naming the culprit of an error must never raise one of its own
            info = None
        return manager.describe(info, kind or self.kind, name)

    def __contains__(self, name: object) -> bool:
        return name in self._sync()

    def __iter__(self) -> Iterator[str]:
        return iter(self._sync())

    def __len__(self) -> int:
        return len(self._sync())

    def items(self) -> list[tuple[str, T]]:
        """``(name, item)`` pairs by name."""
        return self._sync().items()

    def values(self) -> list[T]:
        """The items by name (as a dict's ``values``)."""
        return [item for _, item in self.items()]

    def in_order(self) -> list[tuple[str, T]]:
        """The stage's own items first, then the plugins', in the order plugins load."""
        return self._sync().in_order()


def _why(info: manager.PluginInfo, hook: str) -> str:
    if info.status == "disabled":
        return f"{info.label} is disabled for this command"
    if info.broken:
        return f"{info.label} failed to load: {info.error}"
    problem = next(p for p in info.problems if p.startswith(f"{hook}() failed"))
    return f"{info.label}: {problem}"
