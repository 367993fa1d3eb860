"""Whether the simulator's compiled kernels are on this machine yet: the first run compiles them.

numba compiles the kernel on first use and caches it (``cache=True``); that first command spends
about a minute compiling where every later one starts in seconds. The command line asks
:func:`compiled_before` so it can say so up front instead of sitting silent.
"""

from __future__ import annotations

from pathlib import Path

import asi_design.sim.kernel as _kernel

__all__ = ["compiled_before"]


def compiled_before() -> bool | None:
    """Whether numba's cache holds the kernel's compiled functions (its index files).

    It asks numba where it would cache the kernel module's functions (``NUMBA_CACHE_DIR``, the
    package's ``__pycache__``, or the user-wide cache, in numba's own order) and looks for the
    kernel's index files there. ``None`` when numba's cache cannot be located: the caller then
    says nothing.
    """
    try:
        from numba.core.caching import CacheImpl  # numba's cache layout: private, so guarded

        for cls in CacheImpl._locator_classes:
            loc = cls.from_function(_kernel.observe_all.py_func, _kernel.__file__)
            if loc is not None:
                return any(Path(loc.get_cache_path()).glob("kernel.*.nbi"))
    except Exception:  # a numba whose cache is laid out otherwise: say nothing rather than fail
        return None
    return None
