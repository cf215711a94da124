"""Reference implementations that only the tests use: vectorised NumPy forms of what fpmpc
computes in compiled loops, and list forms of its arc tables.

The tests check the compiled loops of :mod:`fpmpc.model` and :mod:`fpmpc.method` against these
(world frame; [m], [rad], [s]).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import vectorize
from numpy.typing import ArrayLike, NDArray

from fpmpc.method.pmf import Notches, ProhibitedRanges, RotationField, attitude_free_table
from fpmpc.method.rotation import slew_limited
from fpmpc.method.walls import WALL_ATTITUDE_SAMPLES, blocked_attitudes
from fpmpc.model.angles import Arc, ArcTable
from fpmpc.model.arcs import complement_rows
from fpmpc.model.geometry import (
    blocked_halfwidth,
    closest_point_on_segment,
    point_segment_distance,
    segments_intersect,
)

F = NDArray[np.float64]

# ---------------------------------------------------------------------------------- geometry



def unit(angle: ArrayLike) -> F:
    """Unit vectors ``(cos, sin)`` of world angles, shape ``(..., 2)``."""
    a = np.asarray(angle, dtype=float)
    return np.stack([np.cos(a), np.sin(a)], axis=-1)


def bearing(frm: ArrayLike, to: ArrayLike) -> F:
    """World angle of the vector ``to - frm`` [rad]."""
    d = np.asarray(to, dtype=float) - np.asarray(frm, dtype=float)
    return np.arctan2(d[..., 1], d[..., 0])


def segment_segment_closest(
    p0: ArrayLike, p1: ArrayLike, q0: ArrayLike, q1: ArrayLike
) -> tuple[F, F, F]:
    """Distance between segments ``[p0, p1]`` and ``[q0, q1]`` and a closest pair ``(on_p, on_q)``.

    In the plane the distance between non-crossing segments is attained at an endpoint of one of
    them, so it is the least of four point-segment distances; crossing segments are at distance 0
    (their closest pair is then the crossing region's nearest endpoint pair, only its distance counts).
    """
    p0, p1, q0, q1 = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (p0, p1, q0, q1)))
    cands_p = np.stack([p0, p1, closest_point_on_segment(q0, p0, p1), closest_point_on_segment(q1, p0, p1)])
    cands_q = np.stack([closest_point_on_segment(p0, q0, q1), closest_point_on_segment(p1, q0, q1), q0, q1])
    dist = np.linalg.norm(cands_p - cands_q, axis=-1)
    best = np.argmin(dist, axis=0)
    take = best[None, ..., None]
    on_p = np.take_along_axis(cands_p, take, axis=0)[0]
    on_q = np.take_along_axis(cands_q, take, axis=0)[0]
    d = np.take_along_axis(dist, best[None], axis=0)[0]
    d = np.where(segments_intersect(p0, p1, q0, q1), 0.0, d)
    return d, on_p, on_q


def capsule_circle_distance(
    center: ArrayLike,
    axis_angle: ArrayLike,
    half_length: float,
    radius: float,
    circle_center: ArrayLike,
    circle_radius: ArrayLike,
) -> F:
    """Signed distance between a capsule and a circle [m] (negative: they overlap).

    The capsule is the segment of half-length ``half_length`` through ``center`` along world angle
    ``axis_angle``, grown by ``radius``.
    """
    c = np.asarray(center, dtype=float)
    e = unit(axis_angle) * half_length
    d = point_segment_distance(circle_center, c - e, c + e)
    return d - radius - np.asarray(circle_radius, dtype=float)


def swept_capsule(
    position: ArrayLike, velocity: ArrayLike, t0: ArrayLike, t1: ArrayLike
) -> tuple[F, F]:
    """Segment ``(start, end)`` swept by a point moving at constant velocity from ``t0`` to ``t1`` [s].

    A circle of radius ``rho`` moving that way covers exactly the capsule of this segment and radius
    ``rho``.
    """
    p = np.asarray(position, dtype=float)
    v = np.asarray(velocity, dtype=float)
    return p + v * np.asarray(t0, dtype=float)[..., None], p + v * np.asarray(t1, dtype=float)[..., None]


def minkowski_with_capsule(
    seg_start: ArrayLike, seg_end: ArrayLike, axis_angle: ArrayLike, half_length: float
) -> F:
    """Centres of the hull of circles that is capsule ``[seg_start, seg_end]`` grown by a capsule.

    Growing a capsule (segment S, radius rho) by the robot's capsule (axis at ``axis_angle``,
    half-length ``half_length``, radius r) gives the convex hull of four circles of radius
    ``rho + r``, centred at the ends of S shifted by ``+-half_length`` along the axis. Returns shape
    ``(..., 4, 2)``; for a point obstacle two of them coincide with the other two.
    """
    a = np.asarray(seg_start, dtype=float)
    b = np.asarray(seg_end, dtype=float)
    e = unit(axis_angle) * half_length
    e = np.broadcast_to(e, np.broadcast_shapes(a.shape, b.shape, e.shape))
    return np.stack([a - e, a + e, b + e, b - e], axis=-2)


def hull_of_circles_view(point: ArrayLike, centres: ArrayLike, radius: ArrayLike) -> tuple[F, F]:
    """Directions under which the convex hull of equal circles is seen from ``point`` outside it.

    ``centres`` has shape ``(..., M, 2)``, ``radius`` broadcasts to ``(...)`` [m]. Returns
    ``(lo, hi)`` [rad] with ``lo <= hi``, ``hi - lo < pi``, ``lo`` unwrapped near the bearing of the
    centres' mean: every ray from ``point`` with a direction in ``[lo, hi]`` meets the hull, no other
    does. The edges are the exact tangents ``bearing_i +- asin(radius / d_i)``. The result is only
    meaningful when ``point`` is outside the hull (test that with a distance first); for a point
    inside a circle the half-angle saturates at ``pi/2``.
    """
    p = np.asarray(point, dtype=float)[..., None, :]
    c = np.asarray(centres, dtype=float)
    R = np.asarray(radius, dtype=float)[..., None]
    rel = c - p
    d = np.linalg.norm(rel, axis=-1)
    beta = np.arctan2(rel[..., 1], rel[..., 0])
    mean = np.mean(c, axis=-2, keepdims=True) - p
    ref = np.arctan2(mean[..., 1], mean[..., 0])
    delta = (beta - ref + np.pi) % (2.0 * np.pi) - np.pi
    half = np.arcsin(np.clip(R / np.maximum(d, 1e-12), 0.0, 1.0))
    ref = ref[..., 0]
    return ref + np.min(delta - half, axis=-1), ref + np.max(delta + half, axis=-1)


_blocked_halfwidth = getattr(blocked_halfwidth, "py_func", blocked_halfwidth)
#: :func:`fpmpc.model.geometry.blocked_halfwidth` as a numpy ufunc (broadcasts its arguments);
#: numba's ``vectorize`` still compiles with ``NUMBA_DISABLE_JIT=1``, and fails there, so NumPy's
#: then stands in.
blocked_halfwidth_ufunc = (np.vectorize(_blocked_halfwidth, otypes=[float]) if numba.config.DISABLE_JIT
                           else vectorize(["float64(float64, float64, float64)"], cache=True)(
                               _blocked_halfwidth))


def capsule_blocked_axis_halfwidth(distance: ArrayLike, half_length: float, reach: ArrayLike) -> F:
    """Half-width of the capsule axis directions that bring a point within ``reach`` of the axis.

    A point at ``distance`` from a capsule's centre is within ``reach`` of its axis segment (half-length
    ``half_length``) exactly when the (undirected) axis is within the returned angle of the bearing
    to the point [rad]: ``0`` when no orientation reaches it, ``pi/2`` when every one does.
    :func:`fpmpc.model.geometry.blocked_halfwidth` as a ufunc; broadcasts its arguments.
    """
    out = blocked_halfwidth_ufunc(np.asarray(distance, dtype=float), float(half_length),
                                  np.asarray(reach, dtype=float))
    return out if np.ndim(out) else np.float64(out)


# --------------------------------------------------------------------------------------- pmf


def prohibited_ranges(notches: Notches) -> ProhibitedRanges:
    """Prohibited ranges ``(lo, hi)`` [rad] at every pose (for diagnostics and figures)."""
    return ProhibitedRanges(notches.lo, notches.hi, notches.prohibits)


def allowed_table(notches: Notches) -> ArcTable:
    """Allowed arcs of directions at every pose: the complement of its prohibited ranges."""
    return ArcTable(*complement_rows(notches.lo, notches.hi, notches.prohibits))


def attitude_free_arcs(
    rf: RotationField,
    k: int,
    radii: F,
    half_length: float,
    capsule_radius: float,
    margin: float,
) -> list[Arc]:
    """Free arcs of attitudes at pose ``k`` (:func:`fpmpc.method.pmf.attitude_free_table`); an
    empty list means that every attitude touches there."""
    return attitude_free_table(rf, radii, half_length, capsule_radius, margin).lists()[k]


def slew_limited_reference(theta_ref: F, theta_now: float, rate: float, step_time: float) -> F:
    """The attitude references ``theta_ref`` (steps 1..N) [rad] reshaped into a ramp that leaves
    the current attitude ``theta_now`` at no more than ``rate`` [rad/s]: step k moves at most
    ``rate * step_time`` from step k-1, and the reference is followed exactly where it moves
    slower. ``rate = inf`` returns the references unchanged (the paper).

    The integrated PMF's minimiser jumps whenever the lowest part switches (goal to obstacle, one
    obstacle to another); with Table I's absolute-error weights the QP answers a jump at the
    input limit. The ramp turns such a jump into a planned turn; the attitude bounds (12) stay
    hard constraints, so whenever an obstacle requires a faster turn the QP still makes it.
    """
    if rate == math.inf:
        return theta_ref
    return slew_limited(np.asarray(theta_ref, dtype=float), float(theta_now), rate * step_time)


# ------------------------------------------------------------------------------------- walls


def blocked_attitude_table(
    poses: F, starts: F, ends: F, radii: F, half_length: float, capsule_radius: float, margin: float
) -> tuple[F, F, NDArray[np.bool_]]:
    """Per pose, the attitude intervals at which the capsule touches a wall, as arrays
    ``(lo, hi, on)`` of shape ``(K, WALL_ATTITUDE_SAMPLES)`` [rad]: cell ``c`` is the interval
    ``lo[k, c] .. hi[k, c]`` where ``on[k, c]``.

    The capsule at attitude ``theta`` is the segment of half-length ``half_length`` along
    ``theta + pi/2`` grown by ``capsule_radius``; it touches wall ``w`` grown by ``margin`` when the
    segment-to-segment distance is at most ``capsule_radius + radii[w] + margin``. Attitudes are
    sampled on :data:`WALL_ATTITUDE_SAMPLES` cells of a half turn (the capsule is symmetric), and
    each blocked cell blocks its neighbours' cells too (a blocked arc narrower than one cell can be
    missed; the margin covers it). Intervals are given over one half turn: the caller repeats them
    a half turn later. Walls too far away to touch any attitude are skipped. Compiled in
    :func:`fpmpc.method.walls.blocked_attitudes`.
    """
    return blocked_attitudes(np.asarray(poses, dtype=float), np.asarray(starts, dtype=float),
                                     np.asarray(ends, dtype=float), np.asarray(radii, dtype=float),
                                     float(half_length), float(capsule_radius), float(margin),
                                     WALL_ATTITUDE_SAMPLES)


def blocked_attitude_intervals(
    poses: F, starts: F, ends: F, radii: F, half_length: float, capsule_radius: float, margin: float
) -> list[tuple[list[float], list[float]]]:
    """:func:`blocked_attitude_table` as lists ``(lows, highs)`` per pose [rad]."""
    lo, hi, on = blocked_attitude_table(poses, starts, ends, radii, half_length, capsule_radius, margin)
    return [(lo_k[on_k].tolist(), hi_k[on_k].tolist()) for lo_k, hi_k, on_k in zip(lo, hi, on, strict=True)]
