"""The compiler of the hot-path kernels (the AFC step, the autopilot's loops): numba,
caching its machine code on disk.

Numba compiles a kernel the first time it is called and, with ``cache=True``, stores the
result beside the module (``__pycache__``) or, where that folder is not writable (a package
installed into a read-only ``site-packages``), in the user's cache folder
(``~/.cache/numba``, or ``$NUMBA_CACHE_DIR`` when set): a new process loads it instead of
compiling again. Where no location is writable at all, the kernels are compiled in every
process (a few seconds at the first step) rather than refused. ``NUMBA_DISABLE_JIT=1``
runs the same source in CPython (the pure-Python reference; much slower).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba

F = TypeVar("F", bound=Callable[..., Any])


def jit(fn: F) -> F:
    """``numba.njit(cache=True)``, without the cache where no location is writable."""
    try:
        return cast(F, numba.njit(cache=True)(fn))
    except RuntimeError:  # "cannot cache function ...: no locator available"
        return cast(F, numba.njit(fn))
