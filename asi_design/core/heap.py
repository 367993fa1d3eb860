"""The cyclic garbage collector kept off the objects a long step inherits (``quiet_heap``).

A report is written after the runs: by then the process holds the imported libraries'
objects (numba, matplotlib, pxr: hundreds of thousands of containers) and the runs' records,
and the report allocates tens of thousands of small lists and artists. Every few hundred
allocations Python's collector runs, and every so often it walks the whole heap, which is
almost all old objects that cannot be garbage. ``gc.freeze`` moves what exists on entry out of
the collector's sight until exit (``gc.unfreeze``); reference counting frees it as before, and
nothing allocated inside the block is treated differently.

>>> with quiet_heap():
...     rows = [[float(i), float(i)] for i in range(1000)]
>>> len(rows)
1000
"""

from __future__ import annotations

import contextlib
import functools
import gc
from collections.abc import Callable, Iterator
from typing import TypeVar

__all__ = ["quiet_heap", "quietly"]

F = TypeVar("F", bound=Callable)


@contextlib.contextmanager
def quiet_heap() -> Iterator[None]:
    """Objects alive on entry are left out of the cyclic collector's passes until exit."""
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


def quietly(f: F) -> F:
    """``f`` run inside :func:`quiet_heap` (the report writers: ``evaluate_report`` and its kin)."""

    @functools.wraps(f)
    def run(*args, **kwargs):
        with quiet_heap():
            return f(*args, **kwargs)

    return run  # type: ignore[return-value]
