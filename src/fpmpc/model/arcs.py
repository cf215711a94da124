"""Compiled algebra of arc sets, one row of arcs per predictive step (numba).

An arc is a pair ``(start, length)`` [rad] as in :class:`fpmpc.model.angles.Arc`: the directions from
``start`` counter-clockwise through ``length``, ``0 < length <= 2 pi``. A table of arc sets is three
arrays: ``start`` and ``length`` of shape ``(K, M)`` and ``count`` of shape ``(K,)``; row ``k``
holds ``count[k]`` disjoint arcs sorted by start, and the rest of the row is padding. A single arc
per step is ``(start, length)`` of shape ``(K,)`` with two markers in ``length``: :data:`NONE`
(nothing admissible) and a full turn (everything admissible).

:mod:`fpmpc.model.angles` gives these functions their list-of-:class:`~fpmpc.model.angles.Arc` form and
documents the rules; the controller calls them directly on arrays.
"""

from __future__ import annotations

import math

import numpy as np

from fpmpc.compiled import B2, I1, R1, R2, W1, compiled, f8, helper, i8

#: Gaps between arcs narrower than this are rounding, not directions [rad].
ARC_EPS = 1e-12
#: ``length`` marker of "no arc" in a one-arc-per-step array.
NONE = -1.0
#: ``channel`` index of a step past a dead end (it gets the caller's ``after_break``).
AFTER_BREAK = -2
#: ``channel`` index of a step without a chosen arc.
NO_ARC = -1

TWO_PI = 2.0 * math.pi


@helper
def wrap(angle: float) -> float:
    """``angle`` onto ``[-pi, pi)`` [rad]."""
    w = (angle + math.pi) % TWO_PI - math.pi
    return w - TWO_PI if w >= math.pi else w


@helper
def contains(start: float, length: float, angle: float) -> bool:
    return length >= TWO_PI or (angle - start) % TWO_PI <= length


@helper
def distance_to(start: float, length: float, angle: float) -> float:
    """Unsigned angle from ``angle`` to the nearest direction of the arc (0 inside) [rad]."""
    if contains(start, length, angle):
        return 0.0
    return min(abs(wrap(angle - start)), abs(wrap(angle - (start + length))))


@helper
def _common_pieces(s1: float, l1: float, s2: float, l2: float) -> tuple[float, float]:
    """Lengths of the (at most two) pieces common to two arcs shorter than a full turn: the one
    starting at ``s2`` and the one starting at ``s1`` (they are two when together the arcs wrap
    the circle); 0 for a piece that does not exist."""
    off2 = (s2 - s1) % TWO_PI  # where the second starts, measured along the first
    at_s2 = min(l2, l1 - off2) if off2 <= l1 else 0.0
    off1 = (s1 - s2) % TWO_PI
    at_s1 = min(l1, l2 - off1) if 0.0 < off1 <= l2 and off2 != 0.0 else 0.0
    return at_s2, at_s1


@helper
def overlaps(s1: float, l1: float, s2: float, l2: float) -> bool:
    """Whether two arcs share more than ``ARC_EPS`` of directions, the pieces that
    :func:`intersect_pair_into` keeps: arcs that only touch end to end share none, so a chain
    cannot continue through them (their common bound would be empty)."""
    if l1 >= TWO_PI or l2 >= TWO_PI:
        return True
    at_s2, at_s1 = _common_pieces(s1, l1, s2, l2)
    return at_s2 > ARC_EPS or at_s1 > ARC_EPS


@helper
def complement_using(lo: np.ndarray, hi: np.ndarray, on: np.ndarray, s: np.ndarray,
                     ln: np.ndarray, out_start: np.ndarray, out_length: np.ndarray) -> int:
    """Write the directions outside every interval ``[lo_i, hi_i]`` with ``on[i]`` as sorted arcs
    into ``out_*`` (room for ``max(1, len(lo))``) and return their number; the sorted intervals
    are kept in the caller's ``s`` and ``ln`` (room for ``len(lo)`` each), so that a loop over
    many rows allocates nothing.

    One sweep: with the starts wrapped and sorted, a gap opens before interval ``i`` when its start
    lies beyond the coverage so far; the coverage starts at the largest end minus a turn, which
    accounts for the intervals that wrap past ``+pi``. An interval of a full turn leaves nothing.
    """
    n = 0
    for i in range(lo.shape[0]):
        if not on[i]:
            continue
        a, b = (lo[i] + math.pi) % TWO_PI - math.pi, hi[i] - lo[i]
        j = n  # insertion sort by (start, length): a handful of intervals
        while j > 0 and (s[j - 1] > a or (s[j - 1] == a and ln[j - 1] > b)):
            s[j], ln[j] = s[j - 1], ln[j - 1]
            j -= 1
        s[j], ln[j] = a, b
        n += 1
    if n == 0:
        out_start[0], out_length[0] = -math.pi, TWO_PI
        return 1
    cover = -math.inf
    for i in range(n):
        if ln[i] >= TWO_PI - ARC_EPS:
            return 0
        cover = max(cover, s[i] + ln[i])
    cover -= TWO_PI
    m = 0
    for i in range(n):
        if s[i] - cover > ARC_EPS:
            out_start[m], out_length[m] = wrap(cover), s[i] - cover
            m += 1
        cover = max(cover, s[i] + ln[i])
    return m


@compiled(R2, R2, B2)
def complement_rows(lo: np.ndarray, hi: np.ndarray, on: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per row ``k``, the complement of the intervals ``lo[k, i] .. hi[k, i]`` with ``on[k, i]``:
    the table ``(start, length, count)``."""
    n_k, width = lo.shape[0], max(lo.shape[1], 1)
    start, length = np.zeros((n_k, width)), np.zeros((n_k, width))
    count = np.empty(n_k, dtype=np.int64)
    s, ln = np.empty(width), np.empty(width)
    for k in range(n_k):
        count[k] = complement_using(lo[k], hi[k], on[k], s, ln, start[k], length[k])
    return start, length, count


@helper
def _best(start: np.ndarray, length: np.ndarray, count: int, reach: np.ndarray, cap: int,
          target: float, use_prev: bool, prev_s: float, prev_l: float) -> int:
    """Among the arcs of a row (those overlapping ``prev`` if ``use_prev``), the one with the
    longest chain (capped at ``cap``), ties nearest ``target``, then the first; ``NO_ARC`` if
    there is none."""
    best, key_reach, key_dist = NO_ARC, 0, 0.0
    for i in range(count):
        if use_prev and not overlaps(start[i], length[i], prev_s, prev_l):
            continue
        r, d = min(reach[i], cap), distance_to(start[i], length[i], target)
        if best == NO_ARC or r > key_reach or (r == key_reach and d < key_dist):
            best, key_reach, key_dist = i, r, d
    return best


@compiled(f8, f8, f8, f8, W1, W1, i8)
def intersect_pair_into(s1: float, l1: float, s2: float, l2: float, out_start: np.ndarray,
                        out_length: np.ndarray, at: int) -> int:
    """Append the directions in both arcs (at most two arcs, when together they wrap the circle)
    to ``out_*`` from index ``at``; return the new end index."""
    if l1 >= TWO_PI:
        out_start[at], out_length[at] = s2, l2
        return at + 1
    if l2 >= TWO_PI:
        out_start[at], out_length[at] = s1, l1
        return at + 1
    at_s2, at_s1 = _common_pieces(s1, l1, s2, l2)
    if at_s2 > ARC_EPS:
        out_start[at], out_length[at] = s2, at_s2
        at += 1
    if at_s1 > ARC_EPS:
        out_start[at], out_length[at] = s1, at_s1
        at += 1
    return at


@helper
def union_using(start: np.ndarray, length: np.ndarray, n: int, on: np.ndarray, work: np.ndarray,
                out_start: np.ndarray, out_length: np.ndarray) -> int:
    """:func:`union_into` in the caller's scratch: ``on`` at least ``n`` ``True``, ``work`` of
    shape (5, at least ``max(n, 1)``)."""
    for i in range(n):
        work[0, i] = start[i] + length[i]
    m = complement_using(start[:n], work[0, :n], on[:n], work[3], work[4], work[1], work[2])
    for i in range(m):
        work[0, i] = work[1, i] + work[2, i]
    return complement_using(work[1, :m], work[0, :m], on[:m], work[3], work[4], out_start,
                            out_length)


@compiled(R1, R1, i8, W1, W1)
def union_into(start: np.ndarray, length: np.ndarray, n: int, out_start: np.ndarray,
               out_length: np.ndarray) -> int:
    """Disjoint sorted arcs covering the first ``n`` arcs (the complement of their complement)."""
    return union_using(start, length, n, np.ones(max(n, 1), dtype=np.bool_),
                       np.empty((5, max(n, 1))), out_start, out_length)


@compiled(R1, R1, R1, R1, W1, W1)
def intersection_into(s1: np.ndarray, l1: np.ndarray, s2: np.ndarray, l2: np.ndarray,
                      out_start: np.ndarray, out_length: np.ndarray) -> int:
    """Directions covered by both arc sets, as disjoint sorted arcs in ``out_*`` (room for
    ``max(1, 2 len(s1) len(s2))``); returns their number."""
    room = max(1, 2 * s1.shape[0] * s2.shape[0])
    piece_s, piece_l = np.empty(room), np.empty(room)
    n = 0
    for i in range(s1.shape[0]):
        for j in range(s2.shape[0]):
            n = intersect_pair_into(s1[i], l1[i], s2[j], l2[j], piece_s, piece_l, n)
    return union_into(piece_s, piece_l, n, out_start, out_length)


@helper
def _intersect_arcs(s1: float, l1: float, s2: float, l2: float, out_start: np.ndarray,
                    out_length: np.ndarray, work: np.ndarray, on: np.ndarray) -> int:
    """:func:`intersection_into` of two single arcs, the same numbers, in the caller's scratch:
    ``work`` of shape (7, 2), ``on`` two ``True``; ``out_*`` room for 2 each."""
    n = intersect_pair_into(s1, l1, s2, l2, work[0], work[1], 0)
    return union_using(work[0], work[1], n, on, work[2:], out_start, out_length)


@compiled(R1, R1, i8, f8)
def nearest_index(start: np.ndarray, length: np.ndarray, n: int, angle: float) -> int:
    """The first of the ``n`` arcs at the smallest angle from ``angle`` (0 inside); -1 if none."""
    best, dist = -1, math.inf
    for i in range(n):
        d = distance_to(start[i], length[i], angle)
        if d < dist:
            best, dist = i, d
    return best


@helper
def _link_within(s0: float, l0: float, s1: float, l1: float, target: float, centre: float,
                 half: float, work: np.ndarray, on: np.ndarray) -> bool:
    """Whether the directions common to an arc of row 0 and one of row 1, the piece nearest
    ``target`` (as :func:`consecutive_bounds` bounds step 1), come within ``half`` of
    ``centre``; ``work`` (9, 2) and ``on`` are scratch (:func:`_intersect_arcs`)."""
    m = _intersect_arcs(s1, l1, s0, l0, work[7], work[8], work, on)
    i = nearest_index(work[7], work[8], m, target)
    return i >= 0 and distance_to(work[7, i], work[8, i], centre) <= half


@helper
def _first_links(start: np.ndarray, length: np.ndarray, count: np.ndarray, targets: np.ndarray,
                 reach: np.ndarray, centre: float, half: float) -> tuple[np.ndarray, np.ndarray]:
    """``(within, chain)``: whether arc ``i`` of row 0 and arc ``j`` of row 1 make a link within
    ``half`` of ``centre`` (``within[i, j]``), and row 0 of ``reach`` counted only through such
    links, -1 for an arc without one (``chain[i]``).

    The bound of step 1 is the intersection of the arcs of rows 0 and 1, so an arc of row 0 that
    comes within reach can still lead only to bounds out of reach. An arc that overlaps nothing
    in row 1 (a dead end after row 0) leaves step 1 bounded by itself alone.
    """
    within = np.zeros((count[0], count[1]), dtype=np.bool_)
    chain = np.full(count[0], -1, dtype=np.int64)
    work, on = np.empty((9, 2)), np.ones(2, dtype=np.bool_)
    for i in range(count[0]):
        s0, l0, linked = start[0, i], length[0, i], False
        for j in range(count[1]):
            if overlaps(s0, l0, start[1, j], length[1, j]):
                linked = True
                within[i, j] = _link_within(s0, l0, start[1, j], length[1, j], targets[1], centre,
                                            half, work, on)
                if within[i, j]:
                    chain[i] = max(chain[i], 1 + reach[1, j])
        if not linked and distance_to(s0, l0, centre) <= half:
            chain[i] = 0
    return within, chain


@compiled(R2, R2, I1, R1, f8, f8, i8)
def channel(start: np.ndarray, length: np.ndarray, count: np.ndarray, targets: np.ndarray,
            near_centre: float, near_half: float, cap: int) -> np.ndarray:
    """Index of the chosen arc of each row (see :func:`fpmpc.model.angles.channel`): ``NO_ARC`` for
    every row when row 0 is empty, ``AFTER_BREAK`` past a dead end. Step 0 prefers the arcs whose
    first link is within ``near_half`` of ``near_centre`` (:func:`_first_links`; a negative
    ``near_half``: no preference), and step 1 then keeps to such a link; chains longer than
    ``cap`` further steps count as equally long."""
    n = count.shape[0]
    chosen = np.full(n, NO_ARC, dtype=np.int64)
    if n == 0:
        return chosen
    reach = np.zeros(start.shape, dtype=np.int64)  # further steps a chain from each arc covers
    for k in range(n - 2, -1, -1):
        for i in range(count[k]):
            r = 0
            for j in range(count[k + 1]):
                if overlaps(start[k, i], length[k, i], start[k + 1, j], length[k + 1, j]):
                    r = max(r, 1 + reach[k + 1, j])
            reach[k, i] = r
    i0 = NO_ARC
    first = reach[min(1, n - 1)]  # the chain lengths step 1 chooses by
    if near_half >= 0.0 and n >= 2:
        within, chain = _first_links(start, length, count, targets, reach, near_centre, near_half)
        i0 = _best(start[0], length[0], count[0], chain, cap, targets[0], False, 0.0, 0.0)
        if i0 != NO_ARC and chain[i0] >= 0:  # step 1 then keeps to the links within reach
            first = np.where(within[i0], reach[1, : count[1]], -1)
        else:
            i0 = NO_ARC  # no arc of row 0 has a link within reach
    if i0 == NO_ARC:
        i0 = _best(start[0], length[0], count[0], reach[0], cap, targets[0], False, 0.0, 0.0)
    if i0 == NO_ARC:
        return chosen
    chosen[0] = i0
    ps, pl = start[0, i0], length[0, i0]
    for k in range(1, n):
        row = first if k == 1 else reach[k]
        ik = _best(start[k], length[k], count[k], row, cap, targets[k], True, ps, pl)
        if ik == NO_ARC or row[ik] < 0:
            chosen[k:] = AFTER_BREAK
            break
        chosen[k] = ik
        ps, pl = start[k, ik], length[k, ik]
    return chosen


@helper
def unwrap(angle: float, reference: float) -> float:
    """``angle + 2 pi n`` on the branch nearest ``reference`` [rad]
    (:func:`fpmpc.model.angles.unwrap_near`)."""
    return angle + TWO_PI * np.round((reference - angle) / TWO_PI)


@helper
def _meets(mid: float, half: float, lo: float, hi: float) -> bool:
    """Whether the interval ``mid +- half`` meets ``[lo, hi]``."""
    return mid + half >= lo and mid - half <= hi


@helper
def _reachable_branch(mid: float, half: float, near: float, lo: float, hi: float) -> float:
    """``mid`` if the arc ``mid +- half`` meets ``[lo, hi]``, else the neighbouring branch
    (``mid +- 2 pi``) that does, the one nearer ``near`` if both; ``mid`` if neither."""
    if _meets(mid, half, lo, hi):
        return mid
    best, gap = mid, math.inf
    for m in (mid - TWO_PI, mid + TWO_PI):
        if _meets(m, half, lo, hi) and abs(m - near) < gap:
            best, gap = m, abs(m - near)
    return best


@compiled(R1, R1, R1, R1, R1)
def chain_bounds(start: np.ndarray, length: np.ndarray, near: np.ndarray, reach_lo: np.ndarray,
                 reach_hi: np.ndarray) -> np.ndarray:
    """``(lo, hi)`` per step of one arc per step, on one branch of the angle (see
    :func:`fpmpc.model.angles.chain_bounds`); the first bounded step avoids a branch that misses the
    interval ``reach_lo[k] .. reach_hi[k]`` when a neighbouring one meets it."""
    out = np.empty((start.shape[0], 2))
    anchored, anchor = False, 0.0
    for k in range(start.shape[0]):
        if length[k] < 0.0:
            out[k, 0], out[k, 1] = math.inf, -math.inf
        elif length[k] >= TWO_PI:
            out[k, 0], out[k, 1] = -math.inf, math.inf
        else:
            half = 0.5 * length[k]
            if anchored:
                mid = unwrap(start[k] + half, anchor)
            else:
                mid = _reachable_branch(unwrap(start[k] + half, near[k]), half, near[k],
                                        reach_lo[k], reach_hi[k])
            out[k, 0], out[k, 1] = mid - half, mid + half
            anchored, anchor = True, 0.5 * (out[k, 0] + out[k, 1])
    return out


@compiled(R2, R2, I1)
def chosen_arcs(start: np.ndarray, length: np.ndarray, chosen: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """The arc of each row picked by :func:`channel`, as ``(start, length)`` per step: a full
    turn past a dead end (the directions are left free there), :data:`NONE` without a choice."""
    n = chosen.shape[0]
    s, ln = np.zeros(n), np.full(n, NONE)
    for k in range(n):
        if chosen[k] >= 0:
            s[k], ln[k] = start[k, chosen[k]], length[k, chosen[k]]
        elif chosen[k] == AFTER_BREAK:
            s[k], ln[k] = -math.pi, TWO_PI
    return s, ln


@compiled(R1, R1, R1, R1, R1, R1)
def consecutive_bounds(s: np.ndarray, ln: np.ndarray, targets: np.ndarray, near: np.ndarray,
                       reach_lo: np.ndarray, reach_hi: np.ndarray) -> np.ndarray:
    """Bounds for steps ``1..K-1`` from the intersection of each step's arc with the previous
    one's, the piece nearest ``targets[k]`` (``targets`` and ``s`` have K entries, ``near``,
    ``reach_lo`` and ``reach_hi`` K-1), placed by :func:`chain_bounds`."""
    n = s.shape[0] - 1
    ps, pl = np.zeros(n), np.full(n, NONE)
    out_s, out_l = np.empty(2), np.empty(2)
    work, on = np.empty((7, 2)), np.ones(2, dtype=np.bool_)
    for k in range(1, n + 1):
        if ln[k] < 0.0 or ln[k - 1] < 0.0:
            continue
        m = _intersect_arcs(s[k], ln[k], s[k - 1], ln[k - 1], out_s, out_l, work, on)
        i = nearest_index(out_s, out_l, m, targets[k])
        if i >= 0:
            ps[k - 1], pl[k - 1] = out_s[i], out_l[i]
    return chain_bounds(ps, pl, near, reach_lo, reach_hi)
