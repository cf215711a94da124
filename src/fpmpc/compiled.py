"""How fpmpc compiles its per-period loops (numba), and the array types of their signatures.

Every compiled function is given its signature, so it is compiled when its module is imported,
never inside a timed control period; the machine code is cached on disk next to the sources, so
only the first import after installation (or after a change of the source) pays for compilation
(about 35 s on the development machine; loading the cache takes about a second). Input
arrays are typed read-only with any layout, which also accepts writable, strided and broadcast
arrays; outputs that a caller passes in are writable. No fast-math: IEEE arithmetic throughout.

numba checks a cached function against its own source file only, while fpmpc's compiled loops
inline helpers from the other compiled modules: an edit of ``model/arcs.py`` alone would leave
``translation.direction_stage`` running the old helpers from its cache. So the cache next to the
sources is dropped whenever the compiled modules change together (:func:`drop_stale_cache`, at
import). An installation from a package gets fresh source files, which invalidate everything.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numba
import numpy as np
from numba import njit, types

_F = TypeVar("_F", bound=Callable[..., Any])

#: Read-only float64 arrays of 1, 2 and 3 dimensions, any layout (inputs).
R1 = types.Array(types.float64, 1, "A", readonly=True)
R2 = types.Array(types.float64, 2, "A", readonly=True)
R3 = types.Array(types.float64, 3, "A", readonly=True)
#: Read-only int64 and bool arrays (inputs).
I1 = types.Array(types.int64, 1, "A", readonly=True)
B1 = types.Array(types.boolean, 1, "A", readonly=True)
B2 = types.Array(types.boolean, 2, "A", readonly=True)
#: A writable float64 vector (an output the caller passes in).
W1 = types.Array(types.float64, 1, "A")
#: Scalars.
f8, i8, b1 = types.float64, types.int64, types.boolean


#: The file, in the cache folder next to the sources, that records which sources it was made from.
CACHE_STAMP = "fpmpc-compiled-sources.sha256"


def sources_digest(package: Path) -> str:
    """SHA-256 of the modules under ``package`` that import :mod:`fpmpc.compiled`, and of it."""
    sources = sorted(p for p in package.rglob("*.py") if "fpmpc.compiled import" in p.read_text()
                     or p.relative_to(package).as_posix() == "compiled.py")
    digest = hashlib.sha256()
    for path in sources:
        digest.update(path.relative_to(package).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def drop_stale_cache(package: Path) -> bool:
    """Delete numba's cache files in the ``__pycache__`` folders under ``package`` unless they
    were made from the current sources of the modules that import :mod:`fpmpc.compiled`; True if
    any were deleted (the stamp lives in ``package/__pycache__``).

    Nothing happens where the folder cannot be written (numba then caches in the user's cache
    folder, and only a new installation, with new source files, changes the sources there).
    """
    cache, now = package / "__pycache__", sources_digest(package)
    stamp = cache / CACHE_STAMP
    try:
        if stamp.read_text() == now:
            return False
    except OSError:
        pass
    dropped = False
    try:
        for stale in (*package.rglob("__pycache__/*.nbi"), *package.rglob("__pycache__/*.nbc")):
            stale.unlink(missing_ok=True)
            dropped = True
        cache.mkdir(exist_ok=True)
        stamp.write_text(now)
    except OSError:
        pass  # a read-only installation
    return dropped


drop_stale_cache(Path(__file__).parent)


def compiled(*arg_types: types.Type) -> Callable[[_F], _F]:
    """Compile a function for exactly these argument types, at import, cached on disk."""
    return njit(arg_types, cache=True)  # type: ignore[no-any-return]


def helper(func: _F) -> _F:
    """A small function inlined into the compiled functions that call it."""
    return njit(cache=True, inline="always")(func)  # type: ignore[no-any-return]


if numba.config.DISABLE_JIT or not hasattr(time, "CLOCK_MONOTONIC"):
    def monotonic_ns() -> int:
        """A monotonic clock [ns] (plain Python: ``time.monotonic_ns``)."""
        return time.monotonic_ns()
else:  # compiled code reads the C library's clock_gettime (37 ns a call here)
    _clock_gettime = types.ExternalFunction("clock_gettime", types.int32(types.int32, types.intp))
    _MONOTONIC = time.CLOCK_MONOTONIC

    @helper
    def monotonic_ns() -> int:
        """A monotonic clock [ns] readable from compiled code (``clock_gettime``), the one that
        ``time.monotonic_ns`` reads."""
        now = np.empty(2, dtype=np.int64)  # struct timespec: seconds, nanoseconds
        _clock_gettime(_MONOTONIC, now.ctypes.data)
        return now[0] * 1_000_000_000 + now[1]
