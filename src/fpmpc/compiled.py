"""How fpmpc compiles its per-period loops (numba), and the array types of their signatures.

Every compiled function is given its signature, so it is compiled when its module is imported,
never inside a timed control period; the machine code is cached on disk next to the sources, so
only the first import after installation (or after a change of the source) pays for compilation
(about 15 s on the development machine; loading the cache takes a fraction of a second). Input
arrays are typed read-only with any layout, which also accepts writable, strided and broadcast
arrays; outputs that a caller passes in are writable. No fast-math: IEEE arithmetic throughout.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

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


def compiled(*arg_types: types.Type) -> Callable[[_F], _F]:
    """Compile a function for exactly these argument types, at import, cached on disk."""
    return njit(arg_types, cache=True)  # type: ignore[no-any-return]


def helper(func: _F) -> _F:
    """A small function inlined into the compiled functions that call it."""
    return njit(cache=True, inline="always")(func)  # type: ignore[no-any-return]
