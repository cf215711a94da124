"""Angles and arcs of directions.

All angles are in radians. An *arc* is the set of directions swept counter-clockwise from ``start``
through ``length`` (``0 < length <= 2*pi``); a list of disjoint arcs is an *arc set*. The algebra of
arc sets is compiled in :mod:`fpmpc.model.arcs`; this module gives it its list-of-:class:`Arc` form
and an :class:`ArcTable` of one arc set per predictive step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.model import arcs as _arcs

TWO_PI = _arcs.TWO_PI

#: Gaps between arcs narrower than this are rounding, not directions [rad].
ARC_EPS = _arcs.ARC_EPS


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


@dataclass(frozen=True, slots=True)
class ArcTable:
    """One arc set per predictive step, as arrays (the form :mod:`fpmpc.model.arcs` works on).

    Row ``k`` holds ``count[k]`` disjoint arcs ``(start[k, i], length[k, i])`` sorted by start; the
    rest of the row is padding.
    """

    start: NDArray[np.float64]  # [rad] (K, M)
    length: NDArray[np.float64]  # [rad] (K, M)
    count: NDArray[np.int64]  # (K,)

    @staticmethod
    def from_lists(arcs: list[list[Arc]]) -> ArcTable:
        width = max((len(a) for a in arcs), default=0) or 1
        start, length = np.zeros((len(arcs), width)), np.zeros((len(arcs), width))
        for k, row in enumerate(arcs):
            start[k, : len(row)] = [a.start for a in row]
            length[k, : len(row)] = [a.length for a in row]
        return ArcTable(start, length, np.array([len(a) for a in arcs], dtype=np.int64))

    @staticmethod
    def complement_of(lo: ArrayLike, hi: ArrayLike, on: ArrayLike) -> ArcTable:
        """Per row, the directions outside the intervals ``[lo, hi]`` (``hi >= lo``) where ``on``."""
        lo2, hi2 = np.atleast_2d(np.asarray(lo, dtype=float)), np.atleast_2d(np.asarray(hi, dtype=float))
        on2 = np.atleast_2d(np.asarray(on, dtype=bool))
        return ArcTable(*_arcs.complement_rows(lo2, hi2, on2))

    def full_where_empty(self, first_row: int = 0) -> ArcTable:
        """The table with every empty row from ``first_row`` on replaced by the full circle."""
        empty = np.flatnonzero(self.count[first_row:] == 0) + first_row
        if empty.size == 0:
            return self
        start, length, count = self.start.copy(), self.length.copy(), self.count.copy()
        start[empty, 0], length[empty, 0], count[empty] = -math.pi, TWO_PI, 1
        return ArcTable(start, length, count)

    def arcs(self, k: int) -> list[Arc]:
        return [Arc(s, n) for s, n in zip(self.start[k, : self.count[k]].tolist(),
                                          self.length[k, : self.count[k]].tolist(), strict=True)]

    def lists(self) -> list[list[Arc]]:
        return [self.arcs(k) for k in range(self.count.shape[0])]


def complement(arcs: list[Arc]) -> list[Arc]:
    """The directions not covered by ``arcs`` (any arcs, overlapping or not), as sorted arcs."""
    return complement_of_intervals([a.start for a in arcs], [a.end for a in arcs])


def union(arcs: list[Arc]) -> list[Arc]:
    """Disjoint, sorted arcs covering the same directions as ``arcs``."""
    return complement(complement(arcs))


def complement_of_intervals(lo: ArrayLike, hi: ArrayLike) -> list[Arc]:
    """The directions outside every interval ``[lo_i, hi_i]`` (``hi_i >= lo_i``), as sorted arcs.

    One sweep (:func:`fpmpc.model.arcs.complement_using`): with the starts wrapped and sorted, a gap
    opens before interval ``i`` when its start lies beyond the coverage so far; the coverage starts
    at the largest end minus a turn, which accounts for the intervals that wrap past ``+pi``. An
    interval of a full turn leaves nothing. :func:`complement` and :func:`union` of arcs are built
    on it.
    """
    lo_a = np.asarray(lo, dtype=float).ravel()
    hi_a = np.asarray(hi, dtype=float).ravel()
    if lo_a.shape != hi_a.shape:
        raise ValueError(f"complement_of_intervals: {lo_a.size} lower but {hi_a.size} upper ends")
    return ArcTable.complement_of(lo_a, hi_a, np.ones(lo_a.size, dtype=bool)).arcs(0)


def nearest_arc(arcs: list[Arc], angle: float) -> Arc | None:
    """The arc of ``arcs`` containing ``angle``, else the one at the smallest angle from it."""
    if not arcs:
        return None
    return min(arcs, key=lambda a: a.distance_to(angle))


def overlaps(a: Arc, b: Arc) -> bool:
    """Whether two arcs share more than :data:`fpmpc.model.arcs.ARC_EPS` of directions (arcs
    that only touch end to end do not)."""
    return bool(_arcs.overlaps(a.start, a.length, b.start, b.length))


def intersection(a: list[Arc], b: list[Arc]) -> list[Arc]:
    """Directions covered by both arc sets (each a list of disjoint arcs).

    Pairwise (:func:`fpmpc.model.arcs.intersect_pair_into`: two arcs share at most two arcs, when
    together they wrap the circle), then the union of the pieces.
    """
    sa, la = np.array([x.start for x in a]), np.array([x.length for x in a])
    sb, lb = np.array([x.start for x in b]), np.array([x.length for x in b])
    room = max(1, 2 * len(a) * len(b))
    out_s, out_l = np.empty(room), np.empty(room)
    m = _arcs.intersection_into(sa, la, sb, lb, out_s, out_l)
    return [Arc(s, n) for s, n in zip(out_s[:m].tolist(), out_l[:m].tolist(), strict=True)]


def channel(
    arcs: list[list[Arc]] | ArcTable,
    targets: ArrayLike,
    first_near: tuple[float, float] | None = None,
    after_break: Arc | None = None,
    enough: int | None = None,
) -> list[Arc | None]:
    """A chain of arcs, one per step, each overlapping the previous one, kept near ``targets``.

    ``arcs[k]`` are the admissible arcs of step ``k``. A backward pass gives every arc the length
    of the longest chain that starts from it. Step 0 takes the arc with the longest chain, ties
    going to the arc nearest ``targets[0]``; each later step takes, among the arcs overlapping the
    previous choice, the one with the longest chain, ties nearest its target. With ``first_near =
    (centre, half)`` the first link must come within ``half`` of ``centre``: the directions common
    to the arcs of steps 0 and 1 (the piece nearest ``targets[1]``), which is what bounds step 1,
    or the arc of step 0 alone where nothing in step 1 overlaps it. Steps 0 and 1 are then chosen
    among such links only, unless there is none.
    Where the chain cannot continue, the remaining steps get ``after_break``. Step 0 is ``None``
    only when ``arcs[0]`` is empty. With ``enough``, chains that reach at least that many further
    steps count as equally long. Compiled in :func:`fpmpc.model.arcs.channel`.
    """
    table = arcs if isinstance(arcs, ArcTable) else ArcTable.from_lists(arcs)
    chosen = channel_indices(table, targets, first_near, enough)
    out: list[Arc | None] = []
    for k, i in enumerate(chosen.tolist()):
        if i >= 0:
            out.append(arcs[k][i] if isinstance(arcs, list) else table.arcs(k)[i])
        else:
            out.append(after_break if i == _arcs.AFTER_BREAK else None)
    return out


def channel_indices(table: ArcTable, targets: ArrayLike, first_near: tuple[float, float] | None = None,
                    enough: int | None = None) -> NDArray[np.int64]:
    """Index of the arc :func:`channel` chooses in each row of ``table``;
    :data:`fpmpc.model.arcs.NO_ARC` and :data:`fpmpc.model.arcs.AFTER_BREAK` mark the others."""
    n = table.count.shape[0]
    t = _vector(targets, n)
    centre, half = (0.0, -1.0) if first_near is None else (float(first_near[0]), float(first_near[1]))
    cap = n if enough is None else int(enough)
    return _arcs.channel(table.start, table.length, table.count, t, centre, half, cap)


def chain_bounds(arcs: list[Arc | None], near: ArrayLike,
                 reach: tuple[ArrayLike, ArrayLike] | None = None) -> NDArray[np.float64]:
    """``(lo, hi)`` per step of a sequence of arcs, all on one branch of the angle.

    The first bounded step is placed on the branch nearest ``near[k]``, each later one on the
    branch nearest its predecessor's midpoint, so consecutive bounds never differ by a turn. With
    ``reach = (lo, hi)``, the angles each step can reach at all [rad], the first bounded step
    takes the neighbouring branch instead when only that one meets its reach (a plan can run into
    a prohibited range whose nearer edge is the one out of reach). A full circle gives
    ``(-inf, inf)``; ``None`` (nothing admissible) gives the empty ``(inf, -inf)``. Compiled in
    :func:`fpmpc.model.arcs.chain_bounds`.
    """
    n = len(arcs)
    start = np.array([0.0 if a is None else a.start for a in arcs])
    length = np.array([_arcs.NONE if a is None else a.length for a in arcs])
    lo, hi = (-math.inf, math.inf) if reach is None else reach
    return _arcs.chain_bounds(start, length, _vector(near, n), _vector(lo, n), _vector(hi, n))


def _vector(values: ArrayLike, n: int) -> NDArray[np.float64]:
    """``values`` as a float vector of length ``n`` (a scalar is repeated)."""
    v = np.asarray(values, dtype=float)
    return v if v.shape == (n,) else np.ascontiguousarray(np.broadcast_to(v, (n,)))
