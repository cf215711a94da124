"""Checked values of the obstacle motions' fields (:mod:`fpmpc.sim.motion`, :mod:`fpmpc.sim.reactive`).

Each check copies what it is given into a float array or a float and raises a
:class:`~fpmpc.errors.ParameterError` naming the field (e.g. ``motion.position``) when it is not
what the field needs. Arrays kept by a motion are made read-only.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.errors import ParameterError

F = NDArray[np.float64]

__all__ = ["float_array", "hash_key", "read_only", "scalar", "time_array", "vector"]


def read_only(a: F) -> F:
    """``a``, made read-only in place."""
    a.setflags(write=False)
    return a


def float_array(name: str, value: ArrayLike) -> F:
    """``value`` copied to a float array; a ParameterError naming ``name`` if it is not numeric."""
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name}: must be numbers, got {value!r}") from exc


def vector(name: str, value: ArrayLike) -> F:
    """A finite, read-only 2-vector."""
    a = float_array(name, value)
    if a.shape != (2,):
        raise ParameterError(f"{name}: expected 2 numbers [x, y], got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ParameterError(f"{name}: must be finite numbers, got {a.tolist()}")
    return read_only(a)


def scalar(name: str, value: float) -> float:
    """A finite float (a bool is not accepted as a number)."""
    if isinstance(value, bool):
        raise ParameterError(f"{name}: must be a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name}: must be a number, got {value!r}") from exc
    if not math.isfinite(v):
        raise ParameterError(f"{name}: must be a finite number, got {v!r}")
    return v


def time_array(t: ArrayLike) -> F:
    """Times as a float array of shape () or (M,), checked finite and >= 0 [s]."""
    if isinstance(t, float | int):  # the simulator's common case, without numpy reductions
        if not 0.0 <= t < math.inf:
            raise ParameterError(f"t: times must be finite and >= 0 s, got {t!r}")
        return np.asarray(t, dtype=float)
    tt = np.asarray(t, dtype=float)
    if tt.ndim > 1:
        raise ParameterError(f"t: expected a float or an array of shape (M,), got shape {tt.shape}")
    # min and max are NaN when any time is NaN, and NaN fails both comparisons.
    if tt.size and not (tt.min() >= 0.0 and tt.max() < math.inf):
        raise ParameterError(f"t: times must be finite and >= 0 s, got {tt.tolist()}")
    return tt


def hash_key(*parts: F | float) -> tuple[tuple[float, ...], ...]:
    """A hashable value of arrays and floats (``-0.0`` and ``0.0`` hash alike, as they compare)."""
    return tuple(tuple(np.ravel(p).tolist()) for p in parts)
