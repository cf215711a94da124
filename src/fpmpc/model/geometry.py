"""Exact planar geometry on circles, segments, capsules and rectangles.

Two forms of the same distances: vectorised functions, which broadcast over leading axes (points
are arrays of shape ``(..., 2)`` [m], angles are world angles [rad]), for setting up scenes and
checking runs; and scalar helpers on plain floats (world frame, [m] and [rad]), inlined into the
compiled loops of the control period (:mod:`fpmpc.compiled`). Nothing here knows about robots or
controllers.

Shapes used by fpmpc:

* a *capsule* is a segment ``[a, b]`` grown by a radius (the robot's case, or an obstacle's swept path);
* a *hull of circles* is the convex hull of equal-radius circles, which is what a capsule or a swept
  circle becomes when grown by another capsule (Minkowski sum of two segments and a disc).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.compiled import helper

F = NDArray[np.float64]

#: Segments shorter than this are treated as points when dividing by their squared length [m^2].
DEGENERATE_SQ = 1e-18
#: Distances below this are treated as zero when taking a bearing or dividing by a distance [m].
TINY = 1e-12
#: [-] squared sine of the angle between two sides below which a parallelogram is flat
FLAT_SIN_SQ = 1e-12
#: A robot centre closer than this to an obstacle's core segment has no bearing to it [m].
ON_CORE = 1e-9

_HALF_PI = 0.5 * math.pi



def closest_point_on_segment(p: ArrayLike, a: ArrayLike, b: ArrayLike) -> F:
    """Point of segment ``[a, b]`` nearest ``p`` (a degenerate segment is its point)."""
    p, a, b = (np.asarray(x, dtype=float) for x in (p, a, b))
    ab = b - a
    den = np.sum(ab * ab, axis=-1)
    t = np.sum((p - a) * ab, axis=-1) / np.maximum(den, DEGENERATE_SQ)
    t = np.clip(np.where(den > DEGENERATE_SQ, t, 0.0), 0.0, 1.0)
    return a + t[..., None] * ab


def point_segment_distance(p: ArrayLike, a: ArrayLike, b: ArrayLike) -> F:
    """Euclidean distance from ``p`` to segment ``[a, b]`` [m]."""
    p = np.asarray(p, dtype=float)
    return np.linalg.norm(p - closest_point_on_segment(p, a, b), axis=-1)


def _cross(u: F, v: F) -> F:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def segments_intersect(p0: ArrayLike, p1: ArrayLike, q0: ArrayLike, q1: ArrayLike) -> NDArray[np.bool_]:
    """Whether segments ``[p0, p1]`` and ``[q0, q1]`` cross properly (touching counts via distance)."""
    p0, p1, q0, q1 = (np.asarray(x, dtype=float) for x in (p0, p1, q0, q1))
    d1 = _cross(p1 - p0, q0 - p0)
    d2 = _cross(p1 - p0, q1 - p0)
    d3 = _cross(q1 - q0, p0 - q0)
    d4 = _cross(q1 - q0, p1 - q0)
    return (d1 * d2 < 0.0) & (d3 * d4 < 0.0)


def segment_segment_distance(p0: ArrayLike, p1: ArrayLike, q0: ArrayLike, q1: ArrayLike) -> F:
    """Distance between segments ``[p0, p1]`` and ``[q0, q1]`` [m]: the least end-to-segment
    distance, or 0 where they cross."""
    d = np.minimum(
        np.minimum(point_segment_distance(p0, q0, q1), point_segment_distance(p1, q0, q1)),
        np.minimum(point_segment_distance(q0, p0, p1), point_segment_distance(q1, p0, p1)),
    )
    return np.where(segments_intersect(p0, p1, q0, q1), 0.0, d)


def rectangle_circle_distance(
    center: ArrayLike,
    attitude: ArrayLike,
    half_depth: float,
    half_width: float,
    circle_center: ArrayLike,
    circle_radius: ArrayLike,
) -> F:
    """Exact signed distance between a rectangle and a circle [m] (negative: they overlap).

    The rectangle has its centre at ``center``, its body x axis (half-extent ``half_depth``) at world
    angle ``attitude`` and its body y axis with half-extent ``half_width``. Inside the rectangle the
    distance is minus the depth of the circle centre below the nearest side, minus the radius.
    """
    c = np.asarray(center, dtype=float)
    th = np.asarray(attitude, dtype=float)
    rel = np.asarray(circle_center, dtype=float) - c
    cos, sin = np.cos(th), np.sin(th)
    bx = np.abs(cos * rel[..., 0] + sin * rel[..., 1])
    by = np.abs(-sin * rel[..., 0] + cos * rel[..., 1])
    qx, qy = bx - half_depth, by - half_width
    outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
    inside = np.minimum(np.maximum(qx, qy), 0.0)
    return outside + inside - np.asarray(circle_radius, dtype=float)


def rectangle_segment_distance(
    center: ArrayLike,
    attitude: ArrayLike,
    half_depth: float,
    half_width: float,
    seg_start: ArrayLike,
    seg_end: ArrayLike,
) -> F:
    """Distance between a rectangle and a segment [m], 0 when they touch or overlap.

    The rectangle is as in :func:`rectangle_circle_distance`. Two disjoint convex sets are nearest
    on their boundaries, so the distance is the least of the segment's distances to the four sides;
    it is 0 when the segment crosses a side or lies inside (its first endpoint inside).
    """
    c = np.asarray(center, dtype=float)
    th = np.asarray(attitude, dtype=float)
    cos, sin = np.cos(th), np.sin(th)

    def to_body(p: F) -> F:
        rel = np.asarray(p, dtype=float) - c
        return np.stack([cos * rel[..., 0] + sin * rel[..., 1], -sin * rel[..., 0] + cos * rel[..., 1]],
                        axis=-1)

    a, b = to_body(seg_start), to_body(seg_end)
    corners = np.array([[half_depth, half_width], [-half_depth, half_width],
                        [-half_depth, -half_width], [half_depth, -half_width]])
    sides = [segment_segment_distance(a, b, corners[i], corners[(i + 1) % 4]) for i in range(4)]
    d = np.minimum(np.minimum(sides[0], sides[1]), np.minimum(sides[2], sides[3]))
    inside = (np.abs(a[..., 0]) <= half_depth) & (np.abs(a[..., 1]) <= half_width)
    return np.where(inside, 0.0, d)


def capsule_rectangles(starts: F, ends: F, radii: F, origin: F) -> list[list[tuple[float, float]]]:
    """Each capsule (segment ``starts[w]``-``ends[w]`` grown by ``radii[w]``) as the rectangle
    that covers it, counterclockwise, relative to ``origin`` [m]: e.g. RVO2's obstacle polygons."""
    polygons = []
    for a, b, r in zip(starts - origin, ends - origin, radii, strict=True):
        length = float(np.hypot(*(b - a)))
        d = (b - a) / length if length > 0.0 else np.array([1.0, 0.0])
        n = np.array([-d[1], d[0]])
        lo, hi = a - r * d, b + r * d
        polygons.append([(float(q[0]), float(q[1])) for q in (lo - r * n, hi - r * n, hi + r * n,
                                                                lo + r * n)])
    return polygons


# ------------------------------------------------------------------ scalar, for compiled code


@helper
def _segment_fraction(wx: float, wy: float, dx: float, dy: float, dd: float) -> float:
    """Where along the segment from the origin to ``d`` (``dd = |d|^2``) the point ``w`` is
    nearest, as a fraction in [0, 1] (0 for a segment shorter than ``sqrt(DEGENERATE_SQ)``)."""
    if dd > DEGENERATE_SQ:
        return min(max((wx * dx + wy * dy) / dd, 0.0), 1.0)
    return 0.0


@helper
def closest_on_segment(px: float, py: float, ax: float, ay: float, bx: float,
                        by: float) -> tuple[float, float, float]:
    """Distance from ``p`` to segment ``[a, b]`` and the nearest point of the segment."""
    abx, aby = bx - ax, by - ay
    t = _segment_fraction(px - ax, py - ay, abx, aby, abx * abx + aby * aby)
    cx, cy = ax + t * abx, ay + t * aby
    return math.hypot(px - cx, py - cy), cx, cy


@helper
def closest_pair(p0x: float, p0y: float, p1x: float, p1y: float, q0x: float, q0y: float,
                 q1x: float, q1y: float) -> tuple[float, float, float, float, float]:
    """Distance between segments ``[p0, p1]`` and ``[q0, q1]``, and a closest point ``a`` of the
    first and ``b`` of the second: ``(distance, ax, ay, bx, by)``. Crossing segments give distance
    0 and ``a = b = p0`` (no closest pair is meaningful there); otherwise the least of the four
    endpoint-to-segment distances."""
    ux, uy, vx, vy = p1x - p0x, p1y - p0y, q1x - q0x, q1y - q0y
    d1 = ux * (q0y - p0y) - uy * (q0x - p0x)
    d2 = ux * (q1y - p0y) - uy * (q1x - p0x)
    d3 = vx * (p0y - q0y) - vy * (p0x - q0x)
    d4 = vx * (p1y - q0y) - vy * (p1x - q0x)
    if d1 * d2 < 0.0 and d3 * d4 < 0.0:
        return 0.0, p0x, p0y, p0x, p0y
    e0, c0x, c0y = closest_on_segment(p0x, p0y, q0x, q0y, q1x, q1y)
    e1, c1x, c1y = closest_on_segment(p1x, p1y, q0x, q0y, q1x, q1y)
    f0, g0x, g0y = closest_on_segment(q0x, q0y, p0x, p0y, p1x, p1y)
    f1, g1x, g1y = closest_on_segment(q1x, q1y, p0x, p0y, p1x, p1y)
    if e1 < e0:
        e0, p0x, p0y, c0x, c0y = e1, p1x, p1y, c1x, c1y
    if f1 < f0:
        f0, q0x, q0y, g0x, g0y = f1, q1x, q1y, g1x, g1y
    if f0 < e0:
        return f0, g0x, g0y, q0x, q0y
    return e0, p0x, p0y, c0x, c0y


@helper
def segment_distance(p0x: float, p0y: float, p1x: float, p1y: float, q0x: float, q0y: float,
                     q1x: float, q1y: float) -> float:
    """Distance between segments ``[p0, p1]`` and ``[q0, q1]`` (:func:`closest_pair`)."""
    return closest_pair(p0x, p0y, p1x, p1y, q0x, q0y, q1x, q1y)[0]


@helper
def _sq_to_segment(wx: float, wy: float, dx: float, dy: float, dd: float) -> float:
    """Squared distance from ``w`` to the segment from the origin to ``d`` (``dd = |d|^2``)."""
    t = _segment_fraction(wx, wy, dx, dy, dd)
    qx, qy = wx - t * dx, wy - t * dy
    return qx * qx + qy * qy


@helper
def parallelogram_sq_distance(px: float, py: float, cx: float, cy: float, ux: float, uy: float,
                              vx: float, vy: float) -> float:
    """Squared distance from ``p`` to the parallelogram ``c + t u + s v`` (``t, s`` in [0, 1]),
    0 inside; a degenerate one (``u`` or ``v`` zero, or parallel) is the segment it spans. The
    distance between segments ``[p - e, p + e]`` and ``[a, a + u]`` is the distance from ``p``
    to the parallelogram with ``c = a - e`` and ``v = 2 e``: their Minkowski difference."""
    wx, wy = px - cx, py - cy
    uu, vv = ux * ux + uy * uy, vx * vx + vy * vy
    cross = ux * vy - uy * vx
    if cross * cross <= FLAT_SIN_SQ * uu * vv:  # flat: any side may hold the nearest point
        return min(_sq_to_segment(wx, wy, ux, uy, uu), _sq_to_segment(wx - vx, wy - vy, ux, uy, uu),
                   _sq_to_segment(wx, wy, vx, vy, vv), _sq_to_segment(wx - ux, wy - uy, vx, vy, vv))
    t = (wx * vy - wy * vx) / cross  # p = c + t u + s v
    s = (ux * wy - uy * wx) / cross
    if 0.0 <= t <= 1.0 and 0.0 <= s <= 1.0:
        return 0.0
    # outside, the nearest point is on a side that has p beyond its line: one or two of them
    best = math.inf
    if s < 0.0:
        best = _sq_to_segment(wx, wy, ux, uy, uu)
    elif s > 1.0:
        best = _sq_to_segment(wx - vx, wy - vy, ux, uy, uu)
    if t < 0.0:
        best = min(best, _sq_to_segment(wx, wy, vx, vy, vv))
    elif t > 1.0:
        best = min(best, _sq_to_segment(wx - ux, wy - uy, vx, vy, vv))
    return best


@helper
def rectangle_circle(rx: float, ry: float, cos: float, sin: float, half_depth: float,
                     half_width: float, radius: float) -> float:
    """Signed distance [m] from a rectangle to a circle at ``(rx, ry)`` from its centre (negative
    inside: minus the depth below the nearest side, minus the radius)."""
    qx = abs(cos * rx + sin * ry) - half_depth
    qy = abs(-sin * rx + cos * ry) - half_width
    return math.hypot(max(qx, 0.0), max(qy, 0.0)) + min(max(qx, qy), 0.0) - radius


@helper
def blocked_halfwidth(distance: float, half_length: float, reach: float) -> float:
    """Half-width [rad] of the capsule axis directions that bring a point at ``distance`` from
    the capsule's centre within ``reach`` of its axis segment (half-length ``half_length``): ``pi/2``
    within ``reach`` of the centre; beside the segment the tangent ``asin(reach / d)``; beyond its
    ends the angle at which the end's circle of radius ``reach`` meets the point (law of cosines);
    0 when no orientation reaches it."""
    d, a, r = distance, half_length, reach
    if d <= r:
        return _HALF_PI
    if d * d <= a * a + r * r:
        return math.asin(min(max(r / max(d, TINY), 0.0), 1.0))
    cap_cos = (d * d + a * a - r * r) / max(2.0 * a * d, TINY)
    if cap_cos >= 1.0:
        return 0.0
    return math.acos(min(max(cap_cos, -1.0), 1.0))
