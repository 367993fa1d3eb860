"""Registries by name with "did you mean" errors, in the style of Gymnasium's ``register``/``make``."""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Iterator
from typing import Generic, TypeVar

from asi_design.core.errors import AsiDesignError, UnknownNameError

__all__ = ["Registry", "suggest"]

T = TypeVar("T")


def suggest(name: str, choices: Iterable[str], *, n: int = 3, cutoff: float = 0.5) -> str:
    """Return ``" (did you mean 'x'?)"`` for the closest choices, or a list of what exists."""
    choices = list(choices)
    close = difflib.get_close_matches(name, choices, n=n, cutoff=cutoff)
    if close:
        return " (did you mean " + " or ".join(repr(c) for c in close) + "?)"
    return f" (known: {', '.join(sorted(choices)) or 'none'})"


class Registry(Generic[T]):
    """A name -> object mapping whose misses explain themselves.

    Args:
        what: the noun used in error messages ("design element", "layout loader").
    """

    def __init__(self, what: str):
        self.what = what
        self._items: dict[str, T] = {}

    def register(self, name: str, item: T, *, replace: bool = False) -> T:
        if not name or not isinstance(name, str):
            raise AsiDesignError(f"{self.what} name must be a non-empty string, got {name!r}")
        if name in self._items and not replace and self._items[name] is not item:
            raise AsiDesignError(f"{self.what} {name!r} is already registered")
        self._items[name] = item
        return item

    def unregister(self, name: str) -> None:
        """Forget ``name`` if it is registered (tests, plugin unloading)."""
        self._items.pop(name, None)

    def get(self, name: str) -> T:
        try:
            return self._items[name]
        except KeyError:
            raise UnknownNameError(f"unknown {self.what} {name!r}{suggest(str(name), list(self._items))}") from None

    def __contains__(self, name: object) -> bool:
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(sorted(self._items))

    def __len__(self) -> int:
        return len(self._items)

    def items(self) -> list[tuple[str, T]]:
        """``(name, item)`` pairs by name."""
        return sorted(self._items.items())

    def in_order(self) -> list[tuple[str, T]]:
        """``(name, item)`` pairs in the order they were registered."""
        return list(self._items.items())
