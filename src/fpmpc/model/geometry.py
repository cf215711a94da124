"""Exact planar geometry on circles, segments, capsules and rectangles (vectorised).

Every function broadcasts over leading axes: points are arrays of shape ``(..., 2)`` [m], angles are
world angles [rad]. Nothing here knows about robots or controllers.

Shapes used by fpmpc:

* a *capsule* is a segment ``[a, b]`` grown by a radius (the robot's case, or an obstacle's swept path);
* a *hull of circles* is the convex hull of equal-radius circles, which is what a capsule or a swept
  circle becomes when grown by another capsule (Minkowski sum of two segments and a disc).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.method.kernels import DEGENERATE_SQ as _DEGENERATE_SQ  # segments shorter are points
from fpmpc.method.kernels import blocked_halfwidth_ufunc

F = NDArray[np.float64]


def unit(angle: ArrayLike) -> F:
    """Unit vectors ``(cos, sin)`` of world angles, shape ``(..., 2)``."""
    a = np.asarray(angle, dtype=float)
    return np.stack([np.cos(a), np.sin(a)], axis=-1)


def bearing(frm: ArrayLike, to: ArrayLike) -> F:
    """World angle of the vector ``to - frm`` [rad]."""
    d = np.asarray(to, dtype=float) - np.asarray(frm, dtype=float)
    return np.arctan2(d[..., 1], d[..., 0])


def closest_point_on_segment(p: ArrayLike, a: ArrayLike, b: ArrayLike) -> F:
    """Point of segment ``[a, b]`` nearest ``p`` (a degenerate segment is its point)."""
    p, a, b = (np.asarray(x, dtype=float) for x in (p, a, b))
    ab = b - a
    den = np.sum(ab * ab, axis=-1)
    t = np.sum((p - a) * ab, axis=-1) / np.maximum(den, _DEGENERATE_SQ)
    t = np.clip(np.where(den > _DEGENERATE_SQ, t, 0.0), 0.0, 1.0)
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
    """Distance between segments ``[p0, p1]`` and ``[q0, q1]`` [m] (see :func:`segment_segment_closest`)."""
    d = np.minimum(
        np.minimum(point_segment_distance(p0, q0, q1), point_segment_distance(p1, q0, q1)),
        np.minimum(point_segment_distance(q0, p0, p1), point_segment_distance(q1, p0, p1)),
    )
    return np.where(segments_intersect(p0, p1, q0, q1), 0.0, d)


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


def capsule_blocked_axis_halfwidth(distance: ArrayLike, half_length: float, reach: ArrayLike) -> F:
    """Half-width of the capsule axis directions that bring a point within ``reach`` of the axis.

    A point at ``distance`` from a capsule's centre is within ``reach`` of its axis segment (half-length
    ``half_length``) exactly when the (undirected) axis is within the returned angle of the bearing
    to the point [rad]: ``0`` when no orientation reaches it, ``pi/2`` when every one does.
    Compiled (:func:`fpmpc.method.kernels.blocked_halfwidth`); broadcasts its arguments.
    """
    out = blocked_halfwidth_ufunc(np.asarray(distance, dtype=float), float(half_length),
                                  np.asarray(reach, dtype=float))
    return out if np.ndim(out) else np.float64(out)
