"""Angles and arcs of directions.

All angles are in radians. An *arc* is the set of directions swept counter-clockwise from ``start``
through ``length`` (``0 < length <= 2*pi``); a list of disjoint arcs is an *arc set*. Arc sets are
kept small (a handful of arcs per predictive step), so the algebra is written for clarity on Python
floats; the per-obstacle geometry that feeds it is vectorised in :mod:`fpmpc.geometry`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

TWO_PI = 2.0 * math.pi

#: Gaps between arcs narrower than this are rounding, not directions [rad].
ARC_EPS = 1e-12


def wrap(angle: ArrayLike) -> NDArray[np.float64] | float:
    """Wrap angles onto ``[-pi, pi)`` [rad]."""
    if isinstance(angle, float | int):
        w = (angle + math.pi) % TWO_PI - math.pi
        return w - TWO_PI if w >= math.pi else w
    a = np.asarray(angle, dtype=float)
    out = (a + math.pi) % TWO_PI - math.pi
    out = np.where(out >= math.pi, out - TWO_PI, out)  # rounding can land exactly on +pi
    return float(out) if out.ndim == 0 else out


def unwrap_near(angle: ArrayLike, reference: ArrayLike) -> NDArray[np.float64] | float:
    """Return ``angle + 2*pi*n`` on the branch nearest ``reference`` [rad] (elementwise)."""
    if isinstance(angle, float | int) and isinstance(reference, float | int):
        return angle + TWO_PI * round((reference - angle) / TWO_PI)
    a = np.asarray(angle, dtype=float)
    r = np.asarray(reference, dtype=float)
    out = a + TWO_PI * np.round((r - a) / TWO_PI)  # exact when already on the branch
    return float(out) if out.ndim == 0 else out


def angular_distance(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64] | float:
    """Smallest unsigned angle between directions ``a`` and ``b``, in ``[0, pi]`` [rad]."""
    if isinstance(a, float | int) and isinstance(b, float | int):
        return abs(wrap(float(a) - float(b)))
    d = np.abs(wrap(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)))
    return float(d) if np.ndim(d) == 0 else d


@dataclass(frozen=True, slots=True)
class Arc:
    """Directions from ``start`` counter-clockwise through ``length`` [rad]."""

    start: float  # [rad] wrapped onto [-pi, pi)
    length: float  # [rad] in (0, 2*pi]

    @staticmethod
    def from_bounds(lo: float, hi: float) -> Arc:
        """Arc from ``lo`` counter-clockwise to ``hi`` (``hi - lo`` is taken as is, clipped to 2*pi)."""
        length = min(hi - lo, TWO_PI)
        if length <= 0.0:
            raise ValueError(f"arc length must be positive, got hi - lo = {hi - lo}")
        return Arc(float(wrap(lo)), float(length))

    @property
    def end(self) -> float:
        """The counter-clockwise end ``start + length`` (not wrapped) [rad]."""
        return self.start + self.length

    @property
    def is_full(self) -> bool:
        return self.length >= TWO_PI

    def contains(self, angle: float) -> bool:
        return self.is_full or (angle - self.start) % TWO_PI <= self.length

    def distance_to(self, angle: float) -> float:
        """Unsigned angle from ``angle`` to the nearest direction of the arc (0 inside) [rad]."""
        if self.contains(angle):
            return 0.0
        return min(angular_distance(angle, self.start), angular_distance(angle, self.end))

    def bounds_near(self, reference: float) -> tuple[float, float]:
        """``(lo, hi)`` with ``hi - lo = length`` on the branch whose midpoint is nearest ``reference``."""
        mid = unwrap_near(self.start + 0.5 * self.length, float(reference))
        return mid - 0.5 * self.length, mid + 0.5 * self.length


FULL_CIRCLE = Arc(-math.pi, TWO_PI)


def complement(arcs: list[Arc]) -> list[Arc]:
    """The directions not covered by ``arcs`` (any arcs, overlapping or not), as sorted arcs."""
    return complement_of_intervals([a.start for a in arcs], [a.end for a in arcs])


def union(arcs: list[Arc]) -> list[Arc]:
    """Disjoint, sorted arcs covering the same directions as ``arcs``."""
    return complement(complement(arcs))


def complement_of_intervals(lo: ArrayLike, hi: ArrayLike) -> list[Arc]:
    """The directions outside every interval ``[lo_i, hi_i]`` (``hi_i >= lo_i``), as sorted arcs.

    One sweep: with the starts wrapped and sorted, a gap opens before interval ``i`` when its start
    lies beyond the coverage so far; the coverage starts at the largest end minus a turn, which
    accounts for the intervals that wrap past ``+pi``. :func:`complement` and :func:`union` of arcs
    are built on it.
    """
    lo_list = np.asarray(lo, dtype=float).ravel().tolist()
    hi_list = np.asarray(hi, dtype=float).ravel().tolist()
    if not lo_list:
        return [FULL_CIRCLE]
    # A handful of intervals per pose is the usual case: plain floats beat array calls there.
    spans = sorted(((a + math.pi) % TWO_PI - math.pi, b - a) for a, b in zip(lo_list, hi_list,
                                                                            strict=True))
    if any(length >= TWO_PI - ARC_EPS for _, length in spans):
        return []
    cover = max(s + length for s, length in spans) - TWO_PI
    out: list[Arc] = []
    for s, length in spans:
        if s - cover > ARC_EPS:
            out.append(Arc(float(wrap(cover)), s - cover))
        cover = max(cover, s + length)
    return out


def nearest_arc(arcs: list[Arc], angle: float) -> Arc | None:
    """The arc of ``arcs`` containing ``angle``, else the one at the smallest angle from it."""
    if not arcs:
        return None
    return min(arcs, key=lambda a: a.distance_to(angle))


def _intersect_pair(a: Arc, b: Arc) -> list[Arc]:
    """Directions in both ``a`` and ``b`` (at most two arcs, when together they wrap the circle)."""
    if a.is_full:
        return [b]
    if b.is_full:
        return [a]
    out: list[Arc] = []
    off_b = (b.start - a.start) % TWO_PI  # where b starts, measured along a
    if off_b <= a.length:
        length = min(b.length, a.length - off_b)
        if length > ARC_EPS:
            out.append(Arc(b.start, length))
    off_a = (a.start - b.start) % TWO_PI
    if 0.0 < off_a <= b.length and off_b != 0.0:
        length = min(a.length, b.length - off_a)
        if length > ARC_EPS:
            out.append(Arc(a.start, length))
    return out


def overlaps(a: Arc, b: Arc) -> bool:
    """Whether two arcs share a direction (one of them holds the other's start)."""
    return a.contains(b.start) or b.contains(a.start)


def intersection(a: list[Arc], b: list[Arc]) -> list[Arc]:
    """Directions covered by both arc sets (each a list of disjoint arcs)."""
    return union([p for x in a for y in b for p in _intersect_pair(x, y)])


def channel(
    arcs: list[list[Arc]],
    targets: ArrayLike,
    first: Callable[[Arc], bool] | None = None,
    after_break: Arc | None = None,
    enough: int | None = None,
) -> list[Arc | None]:
    """A chain of arcs, one per step, each overlapping the previous one, kept near ``targets``.

    ``arcs[k]`` are the admissible arcs of step ``k``. A backward pass gives every arc the length
    of the longest chain that starts from it. Step 0 takes, among the arcs that pass ``first``
    (all of them if none does), the one with the longest chain, ties going to the arc nearest
    ``targets[0]``; each later step takes, among the arcs overlapping the previous choice, the one
    with the longest chain, ties nearest its target. Where the chain cannot continue, the remaining
    steps get ``after_break``. Step 0 is ``None`` only when ``arcs[0]`` is empty. With ``enough``,
    chains that reach at least that many further steps count as equally long.
    """
    t = np.broadcast_to(np.asarray(targets, dtype=float), (len(arcs),))
    n = len(arcs)
    reach: list[list[int]] = [[0] * len(a) for a in arcs]  # further steps a chain can cover
    for k in range(n - 2, -1, -1):
        for i, a in enumerate(arcs[k]):
            reach[k][i] = max((1 + reach[k + 1][j] for j, b in enumerate(arcs[k + 1])
                               if overlaps(a, b)), default=0)

    def best(k: int, pool: list[int]) -> int | None:
        if not pool:
            return None
        cap = n if enough is None else enough
        return min(pool, key=lambda i: (-min(reach[k][i], cap), arcs[k][i].distance_to(float(t[k]))))

    chosen: list[Arc | None] = [None] * n
    if n == 0:
        return chosen
    pool = list(range(len(arcs[0])))
    if first is not None:
        pool = [i for i in pool if first(arcs[0][i])] or pool
    i0 = best(0, pool)
    if i0 is None:
        return chosen
    chosen[0], prev = arcs[0][i0], arcs[0][i0]
    for k in range(1, n):
        ik = best(k, [i for i, a in enumerate(arcs[k]) if overlaps(a, prev)])
        if ik is None:
            chosen[k:] = [after_break] * (n - k)
            break
        chosen[k] = prev = arcs[k][ik]
    return chosen


def chain_bounds(arcs: list[Arc | None], near: ArrayLike) -> NDArray[np.float64]:
    """``(lo, hi)`` per step of a sequence of arcs, all on one branch of the angle.

    The first bounded step is placed on the branch nearest ``near[k]``, each later one on the
    branch nearest its predecessor's midpoint, so consecutive bounds never differ by a turn. A full
    circle gives ``(-inf, inf)``; ``None`` (nothing admissible) gives the empty ``(inf, -inf)``.
    """
    ref = np.broadcast_to(np.asarray(near, dtype=float), (len(arcs),))
    out = np.empty((len(arcs), 2))
    anchor: float | None = None
    for k, arc in enumerate(arcs):
        if arc is None:
            out[k] = (np.inf, -np.inf)
        elif arc.is_full:
            out[k] = (-np.inf, np.inf)
        else:
            lo, hi = arc.bounds_near(float(ref[k]) if anchor is None else anchor)
            out[k] = lo, hi
            anchor = 0.5 * (lo + hi)
    return out
