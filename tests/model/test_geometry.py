"""Tests of fpmpc.model.geometry against brute-force sampling and independent closed forms."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from fpmpc.model.geometry import (
    closest_point_on_segment,
    parallelogram_sq_distance,
    point_segment_distance,
    rectangle_circle_distance,
)
from fpmpc.model.obstacles import swept_segments
from oracles import (
    bearing,
    capsule_blocked_axis_halfwidth,
    capsule_circle_distance,
    hull_of_circles_view,
    minkowski_with_capsule,
    segment_segment_closest,
    swept_capsule,
    unit,
)

coord = st.floats(-3.0, 3.0, allow_nan=False)
point = st.tuples(coord, coord).map(np.array)
angle = st.floats(-10.0, 10.0, allow_nan=False)


def _sample_segment(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)[:, None]
    return a[None, :] + t * (b - a)[None, :]


# ----------------------------------------------------------------------------- point / segment


@settings(max_examples=150, deadline=None)
@given(point, point, point)
@example(np.array([1.0, 1.0]), np.array([0.0, 0.0]), np.array([0.0, 0.0]))  # degenerate segment
@example(np.array([0.5, 0.0]), np.array([0.0, 0.0]), np.array([1.0, 0.0]))  # on the segment
def test_point_segment_distance_vs_sampling(p, a, b):
    n = 20_001
    pts = _sample_segment(a, b, n)
    brute = float(np.min(np.linalg.norm(pts - p, axis=1)))
    spacing = float(np.linalg.norm(b - a)) / (n - 1)
    d = float(point_segment_distance(p, a, b))
    # the exact distance is a lower bound of every sample (segments shorter than 1e-9 m are
    # documented to be treated as their start point, hence the 1e-9 slack)
    assert d <= brute + 1e-9
    assert brute - d <= 0.5 * spacing + 1e-12
    c = closest_point_on_segment(p, a, b)
    assert float(np.linalg.norm(c - p)) == pytest.approx(d, abs=1e-12)
    assert float(point_segment_distance(c, a, b)) <= 1e-9  # the closest point is on the segment


def test_point_segment_distance_broadcasts():
    p = np.zeros((3, 4, 2))
    a = np.array([1.0, 0.0])
    b = np.array([1.0, 1.0])
    d = point_segment_distance(p, a, b)
    assert d.shape == (3, 4)
    np.testing.assert_allclose(d, 1.0)


def _brute_segment_segment(p0, p1, q0, q1, n=1001):
    P = _sample_segment(p0, p1, n)
    Q = _sample_segment(q0, q1, n)
    d = float(np.min(np.linalg.norm(P[:, None, :] - Q[None, :, :], axis=-1)))
    err = 0.5 * (np.linalg.norm(p1 - p0) + np.linalg.norm(q1 - q0)) / (n - 1)
    return d, float(err)


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(point, point, point, point)
@example(*(np.array(x) for x in ([0.0, 0.0], [0.0, 0.0], [1.0, 1.0], [1.0, 1.0])))  # two points
@example(*(np.array(x) for x in ([0.0, 0.0], [0.0, 0.0], [-1.0, 1.0], [1.0, 1.0])))  # point/segment
@example(*(np.array(x) for x in ([0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [3.0, 0.0])))  # collinear overlap
@example(*(np.array(x) for x in ([0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0])))  # collinear apart
@example(*(np.array(x) for x in ([0.0, 0.0], [2.0, 0.0], [0.0, 1.0], [2.0, 1.0])))  # parallel
def test_segment_segment_closest_vs_sampling(p0, p1, q0, q1):
    d, on_p, on_q = segment_segment_closest(p0, p1, q0, q1)
    d = float(d)
    brute, err = _brute_segment_segment(p0, p1, q0, q1)
    assert d <= brute + 1e-9  # (segments shorter than 1e-9 m are treated as points)
    assert brute - d <= err + 1e-12
    # the reported closest pair lies on the segments; unless they cross it realises the distance
    assert float(point_segment_distance(on_p, p0, p1)) <= 1e-9
    assert float(point_segment_distance(on_q, q0, q1)) <= 1e-9
    if d > 0.0:
        assert float(np.linalg.norm(on_p - on_q)) == pytest.approx(d, abs=1e-9)
    # symmetric
    assert float(segment_segment_closest(q0, q1, p0, p1)[0]) == pytest.approx(d, abs=1e-12)


@settings(max_examples=300, deadline=None)
@given(point, point, point, point)
@example(*(np.array(x) for x in ([0.0, 0.0], [1.0, 1.0], [0.0, 0.0], [0.3, 0.0])))  # a standing point
@example(*(np.array(x) for x in ([2.0, 0.5], [0.0, 0.0], [1.0, 0.0], [0.3, 0.0])))  # along the axis
@example(*(np.array(x) for x in ([0.5, 0.1], [0.0, 0.0], [1.0, 1.0], [0.3, 0.0])))  # inside
def test_parallelogram_distance_is_the_distance_between_the_segments(p, a, b, e):
    """The squared distance from ``p`` to ``[a, b]`` swept along ``[-e, e]`` is that between the
    segments ``[p - e, p + e]`` and ``[a, b]`` (the sweep is their Minkowski difference)."""
    d_sq = parallelogram_sq_distance(p[0], p[1], a[0] - e[0], a[1] - e[1], b[0] - a[0], b[1] - a[1],
                                     2.0 * e[0], 2.0 * e[1])
    d, _, _ = segment_segment_closest(p - e, p + e, a, b)
    assert math.sqrt(d_sq) == pytest.approx(float(d), abs=1e-9)


@settings(max_examples=150, deadline=None)
@given(point, angle, angle, st.floats(0.01, 3.0), st.floats(0.01, 3.0), st.floats(0.01, 3.0),
       st.floats(0.01, 3.0))
def test_crossing_segments_have_distance_zero(x, a1, a2, s1, t1, s2, t2):
    u1, u2 = unit(a1), unit(a2)
    assume(abs(u1[0] * u2[1] - u1[1] * u2[0]) > 1e-3)  # not parallel: they really cross
    d, _, _ = segment_segment_closest(x - s1 * u1, x + t1 * u1, x - s2 * u2, x + t2 * u2)
    assert float(d) == 0.0


def test_segment_segment_closest_broadcasts():
    p0 = np.zeros((5, 2))
    p1 = np.tile([1.0, 0.0], (5, 1))
    q0 = np.stack([np.full(5, 0.5), np.arange(5.0)], axis=1)
    q1 = q0 + np.array([0.0, 0.5])
    d, on_p, on_q = segment_segment_closest(p0, p1, q0, q1)
    assert d.shape == (5,) and on_p.shape == (5, 2) and on_q.shape == (5, 2)
    np.testing.assert_allclose(d, [0.0, 1.0, 2.0, 3.0, 4.0], atol=1e-12)


# ----------------------------------------------------------------------------- rectangle / capsule


def _rectangle_boundary(center, attitude, hd, hw, n=4001):
    c, s = math.cos(attitude), math.sin(attitude)
    rot = np.array([[c, -s], [s, c]])
    t = np.linspace(-1.0, 1.0, n)
    one = np.ones(n)
    body = np.concatenate([
        np.stack([hd * one, hw * t], 1), np.stack([-hd * one, hw * t], 1),
        np.stack([hd * t, hw * one], 1), np.stack([hd * t, -hw * one], 1),
    ])
    spacing = 2.0 * max(hd, hw) / (n - 1)
    return center + body @ rot.T, rot, spacing


@settings(max_examples=100, deadline=None)
@given(point, angle, st.floats(0.05, 2.0), st.floats(0.05, 2.0), point, st.floats(0.0, 1.0))
def test_rectangle_circle_distance_vs_sampling(center, attitude, hd, hw, cc, rho):
    boundary, rot, spacing = _rectangle_boundary(center, attitude, hd, hw)
    body = rot.T @ (cc - center)
    inside = abs(body[0]) <= hd and abs(body[1]) <= hw
    to_boundary = float(np.min(np.linalg.norm(boundary - cc, axis=1)))
    brute = (-to_boundary if inside else to_boundary) - rho
    d = float(rectangle_circle_distance(center, attitude, hd, hw, cc, rho))
    assert d == pytest.approx(brute, abs=0.5 * spacing + 1e-12)
    if inside:
        assert d < 0.0 or (rho == 0.0 and d <= 1e-12)
        # inside, the value is minus the depth below the nearest side, exactly
        assert d == pytest.approx(-min(hd - abs(body[0]), hw - abs(body[1])) - rho, abs=1e-12)
    else:
        assert d >= -rho - 1e-12


def test_rectangle_circle_distance_known_values_and_broadcast():
    # axis-aligned 2 x 1 rectangle rotated by 90 degrees
    c = np.array([1.0, 2.0])
    d = rectangle_circle_distance(c, 0.5 * math.pi, 1.0, 0.5,
                                  np.array([[1.0, 4.0], [3.0, 2.0], [1.0, 2.0], [2.5, 4.0]]),
                                  np.array([0.5, 0.0, 0.1, 0.0]))
    np.testing.assert_allclose(d, [0.5, 1.5, -0.6, math.hypot(1.0, 1.0)], atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(point, angle, st.floats(0.0, 2.0), st.floats(0.0, 1.0), point, st.floats(0.0, 1.0))
def test_capsule_circle_distance_vs_sampling(center, axis, a, r, cc, rho):
    e = unit(axis) * a
    n = 20_001
    pts = _sample_segment(center - e, center + e, n)
    to_axis = float(np.min(np.linalg.norm(pts - cc, axis=1)))
    brute = to_axis - r - rho
    d = float(capsule_circle_distance(center, axis, a, r, cc, rho))
    assert d <= brute + 1e-9
    assert brute - d <= a / (n - 1) + 1e-9
    if to_axis < r - 1e-9:  # circle centre inside the capsule (segments < 1e-9 m are points)
        assert d < 0.0


# ----------------------------------------------------------------------------- hull of circles


def _point_in_triangle(p, a, b, c) -> bool:
    def cr(o, u, v):
        return (u[0] - o[0]) * (v[1] - o[1]) - (u[1] - o[1]) * (v[0] - o[0])

    d1, d2, d3 = cr(a, b, p), cr(b, c, p), cr(c, a, p)
    area = cr(a, b, c)
    if abs(area) < 1e-12:
        return False
    return (d1 >= 0 and d2 >= 0 and d3 >= 0) or (d1 <= 0 and d2 <= 0 and d3 <= 0)


def _dist_point_segment(p, a, b) -> float:
    ab = b - a
    den = float(ab @ ab)
    t = 0.0 if den == 0.0 else min(1.0, max(0.0, float((p - a) @ ab) / den))
    return float(np.linalg.norm(p - (a + t * ab)))


def _dist_point_hull(p, centres) -> float:
    """Distance from p to the convex hull of the points (0 inside), independently of fpmpc."""
    if any(_point_in_triangle(p, *tri) for tri in itertools.combinations(centres, 3)):
        return 0.0
    if len(centres) == 1:
        return float(np.linalg.norm(p - centres[0]))
    return min(_dist_point_segment(p, a, b) for a, b in itertools.combinations(centres, 2))


def _dist_ray_segment(p, u, a, b) -> float:
    """Distance between the ray p + t u (t >= 0, |u| = 1) and segment [a, b]."""
    ab = b - a
    den = u[0] * ab[1] - u[1] * ab[0]
    w = a - p
    if abs(den) > 1e-15:
        t = (w[0] * ab[1] - w[1] * ab[0]) / den
        s = (w[0] * u[1] - w[1] * u[0]) / den
        if t >= 0.0 and 0.0 <= s <= 1.0:
            return 0.0

    def point_ray(q):
        t = max(0.0, float((q - p) @ u))
        return float(np.linalg.norm(q - (p + t * u)))

    return min(point_ray(a), point_ray(b), _dist_point_segment(p, a, b))


def _dist_ray_hull(p, u, centres) -> float:
    """Distance from a ray starting outside the hull of ``centres`` to that hull."""
    if len(centres) == 1:
        q = centres[0]
        t = max(0.0, float((q - p) @ u))
        return float(np.linalg.norm(q - (p + t * u)))
    return min(_dist_ray_segment(p, u, a, b) for a, b in itertools.combinations(centres, 2))


centres_st = st.lists(point, min_size=1, max_size=5)


@settings(max_examples=80, deadline=None)
@given(centres_st, st.floats(0.0, 1.0), st.tuples(st.floats(-8.0, 8.0), st.floats(-8.0, 8.0)))
def test_hull_of_circles_view_matches_ray_casting(centres, radius, p):
    p = np.array(p)
    centres = [np.asarray(c) for c in centres]
    assume(_dist_point_hull(p, centres) > radius + 0.05)
    lo, hi = hull_of_circles_view(p, np.array(centres), radius)
    lo, hi = float(lo), float(hi)
    assert lo <= hi
    assert hi - lo < math.pi
    mean_bearing = float(bearing(p, np.mean(centres, axis=0)))
    assert abs(0.5 * (lo + hi) - mean_bearing) < math.pi  # unwrapped near the centres' mean
    width = hi - lo
    eps = 1e-4
    inside = lo + eps + (width - 2 * eps) * np.linspace(0.0, 1.0, 41) if width > 2 * eps else []
    for phi in inside:
        assert _dist_ray_hull(p, unit(phi), centres) <= radius + 1e-9
    outside = hi + eps + (2.0 * math.pi - width - 2 * eps) * np.linspace(0.0, 1.0, 81)
    for phi in outside:
        assert _dist_ray_hull(p, unit(phi), centres) > radius - 1e-9
    # the edges are tangents: the edge rays touch the grown hull exactly
    assert _dist_ray_hull(p, unit(lo), centres) == pytest.approx(radius, abs=1e-7)
    assert _dist_ray_hull(p, unit(hi), centres) == pytest.approx(radius, abs=1e-7)


def test_hull_of_circles_view_single_circle():
    lo, hi = hull_of_circles_view(np.array([0.0, 0.0]), np.array([[2.0, 0.0]]), 1.0)
    assert float(lo) == pytest.approx(-math.pi / 6)
    assert float(hi) == pytest.approx(math.pi / 6)
    # batched: shape (K, M, 2) centres, (K,) radii
    c = np.array([[[2.0, 0.0], [2.0, 2.0]], [[0.0, 3.0], [0.0, 3.0]]])
    lo, hi = hull_of_circles_view(np.zeros((2, 2)), c, np.array([0.0, 1.5]))
    np.testing.assert_allclose(lo, [0.0, 0.5 * math.pi - math.pi / 6], atol=1e-12)
    np.testing.assert_allclose(hi, [0.25 * math.pi, 0.5 * math.pi + math.pi / 6], atol=1e-12)


# ----------------------------------------------------------------------------- blocked axes


@settings(max_examples=150, deadline=None)
@given(st.floats(0.0, 5.0), st.floats(0.0, 2.0), st.floats(0.01, 3.0))
@example(1.0, 0.0, 0.5)  # a circle
@example(1.0, 2.0, 0.5)  # the point projects inside the axis for every small angle
@example(3.0, 1.0, 1.5)  # reached only by the round end
@example(3.0, 1.0, 2.0)  # d - a == reach: touching only when aligned
@example(0.4, 1.0, 0.5)  # inside: every orientation
def test_capsule_blocked_axis_halfwidth_vs_scan(d, a, reach):
    assume(abs(d - reach) > 1e-9)  # d == reach: touching at every angle, a matter of < vs <=
    half = float(capsule_blocked_axis_halfwidth(d, a, reach))
    assert 0.0 <= half <= 0.5 * math.pi
    phis = np.linspace(-math.pi, math.pi, 4001)
    target = np.array([d, 0.0])
    e = unit(phis) * a
    dist = point_segment_distance(target, -e, e)
    blocked = dist < reach
    # undirected angle between the axis and the bearing to the point (which is 0)
    off = np.abs((phis + 0.5 * math.pi) % math.pi - 0.5 * math.pi)
    keep = np.abs(off - half) > 1e-6
    np.testing.assert_array_equal(blocked[keep], (off < half)[keep])
    if d <= reach:
        assert half == 0.5 * math.pi


def test_capsule_blocked_axis_halfwidth_broadcasts():
    out = capsule_blocked_axis_halfwidth(np.array([[0.5, 5.0], [1.0, 2.0]]), 0.4, np.array([0.6, 0.5]))
    assert out.shape == (2, 2)
    assert out[0, 0] == 0.5 * math.pi  # d <= reach
    assert out[0, 1] == 0.0  # far beyond reach + half-length


# ----------------------------------------------------------------------------- swept capsule


@settings(max_examples=100, deadline=None)
@given(point, point, st.floats(0.0, 3.0), st.floats(0.0, 3.0))
def test_swept_capsule_endpoints(p, v, t0, dt):
    t1 = t0 + dt
    start, end = swept_capsule(p, v, t0, t1)
    np.testing.assert_allclose(start, p + v * t0, atol=1e-12)
    np.testing.assert_allclose(end, p + v * t1, atol=1e-12)
    # every position of the moving point between t0 and t1 lies on the segment
    for t in np.linspace(t0, t1, 11):
        assert float(point_segment_distance(p + v * t, start, end)) <= 1e-9


def test_swept_capsule_broadcasts():
    p = np.arange(6.0).reshape(3, 2)
    v = np.ones((3, 2))
    t0 = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    s, e = swept_capsule(p[None], v[None], t0, np.full_like(t0, 2.0))
    assert s.shape == (2, 3, 2) and e.shape == (2, 3, 2)
    np.testing.assert_allclose(s[1], p + 1.0)
    np.testing.assert_allclose(e[0], p + 2.0)



@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 12), st.integers(1, 41))
def test_the_compiled_swept_segments_are_the_swept_capsules_of_each_step(seed, j, k):
    """SweptModel's compiled segments: step k's capsule runs from step k's position to the last
    step's, exactly as swept_capsule gives it."""
    rng = np.random.default_rng(seed)
    p, v = rng.uniform(-20.0, 20.0, (j, 2)), rng.uniform(-3.0, 3.0, (j, 2))
    times = np.sort(rng.uniform(0.0, 15.0, k))
    start, end = swept_segments(p, v, times)
    s, e = swept_capsule(p[None], v[None], times[:, None], times[-1:, None])
    np.testing.assert_array_equal(start, s)
    np.testing.assert_array_equal(end, np.broadcast_to(e, s.shape))

# ----------------------------------------------------------------------------- Minkowski sum


@settings(max_examples=150, deadline=None)
@given(point, point, angle, st.floats(0.0, 1.5), point, st.floats(0.0, 1.0), st.booleans())
def test_minkowski_with_capsule_property(a, b, axis, half_length, x, radius, point_obstacle):
    if point_obstacle:
        b = a
    centres = minkowski_with_capsule(a, b, axis, half_length)
    assert centres.shape == (4, 2)
    e = unit(axis) * half_length
    # the distance from x to the hull of the four centres equals the distance between the robot's
    # axis segment at x and the obstacle segment (Minkowski property) ...
    d_hull = _dist_point_hull(x, list(centres))
    d_seg = float(segment_segment_closest(x - e, x + e, a, b)[0])
    assert d_hull == pytest.approx(d_seg, abs=1e-9)
    # ... so x is within the grown radius of the hull iff the capsules are within it of each other
    if abs(d_seg - radius) > 1e-9:
        assert (d_hull <= radius) == (d_seg <= radius)


def test_minkowski_with_capsule_broadcasts():
    a = np.zeros((3, 2, 2))
    b = np.ones((3, 2, 2))
    c = minkowski_with_capsule(a, b, np.zeros((3, 1)), 0.5)
    assert c.shape == (3, 2, 4, 2)
    np.testing.assert_allclose(c[0, 0], [[-0.5, 0.0], [0.5, 0.0], [1.5, 1.0], [0.5, 1.0]])


def test_segment_segment_distance_equals_the_closest_pair_distance():
    from fpmpc.model.geometry import segment_segment_distance

    rng = np.random.default_rng(7)
    pts = rng.normal(size=(2000, 4, 2))
    pts[:200, 1] = pts[:200, 0]  # degenerate first segments
    pts[200:400, 3] = pts[200:400, 2]  # degenerate second segments
    d = segment_segment_distance(pts[:, 0], pts[:, 1], pts[:, 2], pts[:, 3])
    ref = segment_segment_closest(pts[:, 0], pts[:, 1], pts[:, 2], pts[:, 3])[0]
    np.testing.assert_allclose(d, ref, rtol=0.0, atol=1e-12)
    assert np.any(d == 0.0) and np.all(d >= 0.0)
