"""Tests of fpmpc.method.pmf: translational notches and references, rotational references, free attitudes.

The translational notches are checked against ray casting: the robot capsule (its attitude held)
is translated along each direction and its exact distance to the obstacle segment is minimised over
the ray. That distance is convex in the ray parameter (distance from a point moving on a line to
the convex set ``S - axis``), so a grid bracket refined by golden-section search finds it exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from fpmpc.method.pmf import (
    Notches,
    RotationField,
    allowed_arcs,
    rotation_field,
    rotational_pmf,
    translational_notches,
    translational_pmf,
    translational_reference,
)
from fpmpc.method.rotation import rotational_reference
from fpmpc.model.angles import FULL_CIRCLE, TWO_PI
from fpmpc.model.geometry import point_segment_distance
from fpmpc.model.obstacles import CurrentModel, Obstacles, SweptModel
from oracles import (
    attitude_free_arcs,
    bearing,
    capsule_blocked_axis_halfwidth,
    capsule_circle_distance,
    prohibited_ranges,
    segment_segment_closest,
    slew_limited_reference,
    unit,
)

HALF_LENGTH = 0.444  # roughly the default robot's capsule
CAPSULE_RADIUS = 0.208
RAY_LENGTH = 40.0  # [m] every obstacle below is well within this of the robot

coord = st.floats(-6.0, 6.0, allow_nan=False)
vec = st.tuples(coord, coord).map(np.array)
small_vec = st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)).map(np.array)
attitude = st.floats(-2.0 * math.pi, 2.0 * math.pi)


@st.composite
def obstacle_sets(draw, max_j=3):
    j = draw(st.integers(1, max_j))
    starts = np.array([draw(vec) for _ in range(j)])
    offsets = np.array([draw(st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0))) for _ in range(j)])
    point = np.array([draw(st.booleans()) for _ in range(j)])
    ends = np.where(point[:, None], starts, starts + offsets)
    radii = np.array([draw(st.floats(0.05, 0.6)) for _ in range(j)])
    return starts, ends, radii


@st.composite
def robot_shapes(draw):
    return draw(st.sampled_from([(HALF_LENGTH, CAPSULE_RADIUS), (0.0, 0.3), (0.6, 0.15)]))


def _notches(pose, starts, ends, radii, a, r, margin, influence=1.5, prohibit=1.5) -> Notches:
    """The notches of standing obstacles (walls, say) at one pose."""
    return translational_notches(np.asarray(pose, dtype=float)[None], starts[None], ends[None], radii,
                                 a, r, margin, influence, prohibit,
                                 fixed=np.ones(len(radii), dtype=bool))


def _ray_min_distance(pose, psi, start, end, a):
    """min over t in [0, RAY_LENGTH] of the distance between the robot's axis segment at
    ``pose[:2] + t * unit(psi)`` (attitude held) and the obstacle segment, for each ``psi``."""
    psi = np.atleast_1d(np.asarray(psi, dtype=float))
    e = unit(pose[2] + 0.5 * math.pi) * a
    u = unit(psi)  # (D, 2)

    def f(t):  # t: (D, ...) -> (D, ...)
        x = pose[:2] + t[..., None] * u.reshape(u.shape[0], *([1] * (t.ndim - 1)), 2)
        return segment_segment_closest(x - e, x + e, start, end)[0]

    grid = np.linspace(0.0, RAY_LENGTH, 1201)
    h = grid[1] - grid[0]
    vals = f(np.broadcast_to(grid, (psi.shape[0], grid.shape[0])))
    best = grid[np.argmin(vals, axis=1)]
    lo = np.maximum(best - h, 0.0)
    hi = np.minimum(best + h, RAY_LENGTH)
    g = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(70):  # golden-section search on the convex function, vectorised over psi
        m1, m2 = hi - g * (hi - lo), lo + g * (hi - lo)
        left = f(m1) <= f(m2)
        hi = np.where(left, m2, hi)
        lo = np.where(left, lo, m1)
    return np.minimum(f(0.5 * (lo + hi)), np.min(vals, axis=1))


def _in_arc(angle, lo, hi, tol=1e-9):
    return (np.asarray(angle) - lo + tol) % TWO_PI <= (hi - lo) + 2.0 * tol


# ----------------------------------------------------------------------------- translational notches


@pytest.mark.slow
@settings(max_examples=30, deadline=None)
@given(vec, attitude, obstacle_sets(), robot_shapes(), st.floats(0.0, 0.1))
def test_notches_are_the_views_of_the_grown_obstacles(p, theta, obst, shape, margin):
    starts, ends, radii = obst
    a, r = shape
    pose = np.array([p[0], p[1], theta])
    n = _notches(pose, starts, ends, radii, a, r, margin)
    lo, hi, clearance = n.lo[0], n.hi[0], n.clearance[0]
    e = unit(theta + 0.5 * math.pi) * a
    true_dist = segment_segment_closest(pose[:2] - e, pose[:2] + e, starts, ends)[0]
    np.testing.assert_allclose(clearance, true_dist - r - radii, atol=1e-12)
    assert np.all(hi >= lo)
    checked = 0
    for j in range(len(radii)):
        if clearance[j] <= margin + 0.02:  # not outside the grown obstacle (by a safe gap)
            continue
        checked += 1
        grown = r + radii[j] + margin
        width = hi[j] - lo[j]
        assert 0.0 < width < math.pi
        # the obstacle itself (its segment) is seen inside the notch
        pts = starts[j] + np.linspace(0.0, 1.0, 50)[:, None] * (ends[j] - starts[j])
        assert np.all(_in_arc(bearing(pose[:2], pts), lo[j], hi[j]))
        # rays strictly inside the notch meet the grown obstacle ...
        eps = 1e-4
        inside = lo[j] + eps + (width - 2 * eps) * np.linspace(0.0, 1.0, 15)
        d_in = _ray_min_distance(pose, inside, starts[j], ends[j], a)
        assert np.all(d_in <= grown + 1e-6), (d_in - grown)
        # ... and rays outside it by more than 1e-4 never do
        outside = hi[j] + eps + (TWO_PI - width - 2 * eps) * np.linspace(0.0, 1.0, 30)
        d_out = _ray_min_distance(pose, outside, starts[j], ends[j], a)
        assert np.all(d_out > grown), (d_out - grown)
    assume(checked > 0)


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(vec, attitude, obstacle_sets(), robot_shapes(), st.floats(0.01, 0.1))
def test_notch_inside_margin_is_the_approaching_half_plane(p, theta, obst, shape, margin):
    starts, ends, radii = obst
    a, r = shape
    # put the robot inside the margin band of obstacle 0 (but not touching it)
    e = unit(theta + 0.5 * math.pi) * a
    target = r + radii[0] + 0.5 * margin  # desired axis-to-segment distance
    mid = 0.5 * (starts[0] + ends[0])
    assume(np.linalg.norm(p - mid) > 1e-3)
    direction = (p - mid) / np.linalg.norm(p - mid)
    ts = np.linspace(0.0, 20.0, 20001)
    cand = mid + ts[:, None] * direction
    dist = segment_segment_closest(cand - e, cand + e, starts[0], ends[0])[0]
    ok = np.flatnonzero(np.abs(dist - target) < 2e-3)
    assume(ok.size > 0)
    pose = np.array([*cand[ok[0]], theta])
    assume(float(point_segment_distance(pose[:2], starts[0], ends[0])) > 1e-3)
    n = _notches(pose, starts[:1], ends[:1], radii[:1], a, r, margin)
    assert n.clearance[0, 0] < margin and n.prohibits[0, 0]
    lo, hi = n.lo[0, 0], n.hi[0, 0]
    assert hi - lo == pytest.approx(math.pi)
    # centred on the normal between the closest points of the capsule's axis and the segment
    dist, on_axis, on_core = segment_segment_closest(pose[:2] - e, pose[:2] + e, starts[0], ends[0])
    assume(float(dist) > 1e-3)
    b = math.atan2(on_core[1] - on_axis[1], on_core[0] - on_axis[0])
    off = abs((0.5 * (lo + hi) - b + math.pi) % TWO_PI - math.pi)
    assert off <= 1e-9
    # directions strictly inside the half-plane bring the capsule closer, the others do not
    def capsule_gap(x):
        return float(segment_segment_closest(x - e, x + e, starts[0], ends[0])[0])
    d_now, t = capsule_gap(pose[:2]), 1e-5
    for psi in np.linspace(lo + 0.02, hi - 0.02, 25):
        assert capsule_gap(pose[:2] + t * unit(psi)) < d_now
    for psi in np.linspace(hi + 0.02, lo + TWO_PI - 0.02, 25):
        assert capsule_gap(pose[:2] + t * unit(psi)) >= d_now - 1e-12


@settings(max_examples=40, deadline=None)
@given(vec, attitude, st.lists(st.tuples(vec, small_vec, st.floats(0.05, 0.6)), min_size=1,
                               max_size=3), st.floats(0.0, 0.1))
def test_swept_notches_shrink_along_the_horizon(p, theta, obs, margin):
    ob = Obstacles.from_arrays([o[0] for o in obs], [o[1] for o in obs], [o[2] for o in obs])
    times = 0.35 * np.arange(11)
    starts, ends = SweptModel().segments(ob, times)
    poses = np.tile([p[0], p[1], theta], (11, 1))  # the robot held fixed
    n = translational_notches(poses, starts, ends, ob.radii, HALF_LENGTH, CAPSULE_RADIUS, margin,
                              1.5, 1.5)
    assume(np.all(n.clearance[0] > margin + 0.1))  # well outside at k = 0, hence at every k
    width = n.hi - n.lo
    assert np.all(width[1:] <= width[:-1] + 1e-12)
    assert np.all(n.clearance[1:] >= n.clearance[:-1] - 1e-12)
    # each later notch lies inside the earlier one (the swept segment only loses points)
    for k in range(10):
        assert np.all(_in_arc(n.lo[k + 1], n.lo[k], n.hi[k], 1e-9))
        assert np.all(_in_arc(n.hi[k + 1], n.lo[k], n.hi[k], 1e-9))
    # the current model sees the same notch at every step
    cs, ce = CurrentModel().segments(ob, times)
    c = translational_notches(poses, cs, ce, ob.radii, HALF_LENGTH, CAPSULE_RADIUS, margin, 1.5, 1.5)
    np.testing.assert_allclose(c.lo, np.broadcast_to(c.lo[0], c.lo.shape), atol=1e-12)
    np.testing.assert_allclose(c.hi, np.broadcast_to(c.hi[0], c.hi.shape), atol=1e-12)
    # at the horizon's end both models see the obstacle at the same place (a point)
    np.testing.assert_allclose(starts[-1], ends[-1])


# ----------------------------------------------------------------------------- translational reference


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(vec, attitude, st.floats(-4.0, 4.0)), min_size=1, max_size=3),
       obstacle_sets(), st.floats(0.0, 0.9), st.floats(0.0, 0.1), st.floats(0.3, 3.0))
# src bug: the goal bearing lies 1e-17 rad outside a depth-1 notch starting at 0, and
# unwrap_near's rounding moves the returned reference onto the notch's edge (PMF 0 instead of 1)
@example(
    [(np.array([0.0, 2.0]), 0.0, -1e-17)],
    (np.array([[0.0, 3.0]]), np.array([[0.0, 3.0]]), np.array([0.5])),
    0.0,
    0.0,
    1.0,
)
def test_translational_reference_maximises_the_pmf(poses_goals, obst, eta, margin, influence):
    starts, ends, radii = obst
    poses = np.array([[pg[0][0], pg[0][1], pg[1]] for pg in poses_goals])
    goal_bearing = np.array([pg[2] for pg in poses_goals])
    k = poses.shape[0]
    n = translational_notches(poses, np.broadcast_to(starts, (k, *starts.shape)),
                              np.broadcast_to(ends, (k, *ends.shape)), radii, HALF_LENGTH,
                              CAPSULE_RADIUS, margin, margin + influence, 1.5)
    ref = translational_reference(goal_bearing, n, eta)
    assert ref.shape == (k,)
    assert np.all(np.abs(ref - goal_bearing) <= math.pi + 1e-9)
    grid = np.broadcast_to(np.linspace(-math.pi, math.pi, 20_000, endpoint=False), (k, 20_000))
    grid_vals = translational_pmf(grid, goal_bearing, n, eta)
    at_ref = translational_pmf(ref[:, None], goal_bearing, n, eta)[:, 0]
    assert np.all(at_ref >= grid_vals.max(axis=1) - 1e-6)
    # ties go to the goal bearing
    at_goal = translational_pmf(goal_bearing[:, None], goal_bearing, n, eta)[:, 0]
    tie = at_goal >= at_ref
    # (unwrap_near rounds through r + pi - pi, so "equal" is up to ~1e-15)
    np.testing.assert_allclose(ref[tie], goal_bearing[tie], rtol=0.0, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(vec, attitude, st.floats(-10.0, 10.0), obstacle_sets(), st.floats(0.0, 0.9))
def test_translational_reference_is_goal_bearing_without_near_obstacles(p, theta, goal_b, obst, eta):
    starts, ends, radii = obst
    # move the obstacles far away
    shift = np.array([100.0, -50.0])
    pose = np.array([p[0], p[1], theta])
    n = _notches(pose, starts + shift, ends + shift, radii, HALF_LENGTH, CAPSULE_RADIUS, 0.05)
    assert np.all(n.depth == 0.0)
    assert not np.any(n.prohibits)
    ref = translational_reference(np.array([goal_b]), n, eta)
    assert ref[0] == pytest.approx(goal_b, rel=0.0, abs=1e-12)
    assert prohibited_ranges(n)[0] == []
    assert allowed_arcs(n)[0] == [FULL_CIRCLE]
    # and with no obstacle at all
    empty = _notches(pose, np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), HALF_LENGTH,
                     CAPSULE_RADIUS, 0.05)
    assert empty.lo.shape == (1, 0)
    assert translational_reference(np.array([goal_b]), empty, eta)[0] == pytest.approx(
        goal_b, rel=0.0, abs=1e-12
    )


@settings(max_examples=60, deadline=None)
@given(vec, attitude, obstacle_sets())
def test_allowed_arcs_are_the_complement_of_the_prohibited_notches(p, theta, obst):
    starts, ends, radii = obst
    pose = np.array([p[0], p[1], theta])
    n = _notches(pose, starts, ends, radii, HALF_LENGTH, CAPSULE_RADIUS, 0.05, 2.0, 2.0)
    allowed = allowed_arcs(n)[0]
    pro = prohibited_ranges(n)[0]
    assert len(pro) == int(n.prohibits[0].sum())
    grid = np.linspace(-math.pi, math.pi, 5000, endpoint=False)
    blocked = np.zeros(grid.shape, dtype=bool)
    near = np.zeros(grid.shape, dtype=bool)
    for lo, hi in pro:
        blocked |= (grid - lo) % TWO_PI <= hi - lo
        for edge in (lo, hi):
            near |= np.abs((grid - edge + math.pi) % TWO_PI - math.pi) < 1e-6
    free = np.zeros(grid.shape, dtype=bool)
    for arc in allowed:
        free |= np.array([arc.contains(g) for g in grid])
    np.testing.assert_array_equal(free[~near], ~blocked[~near])


# ----------------------------------------------------------------------------- rotation


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(vec, attitude), min_size=1, max_size=3), obstacle_sets(), vec,
       st.floats(0.0, 0.95), st.floats(0.1, 1.5), st.floats(0.5, 3.0))
def test_rotational_reference_minimises_the_pmf(poses_pred, obst, goal, grade, halfwidth, influence):
    starts, _, radii = obst
    poses = np.array([[pp[0][0], pp[0][1]] for pp in poses_pred])
    theta_pred = np.array([pp[1] for pp in poses_pred])
    k = poses.shape[0]
    rf = rotation_field(poses, np.broadcast_to(starts, (k, *starts.shape)), radii,
                        bearing(poses, goal), CAPSULE_RADIUS, influence)
    ref = rotational_reference(rf.bearings, rf.depth, rf.goal_bearing, grade, theta_pred)
    assert ref.shape == (k,)
    assert np.all(np.abs(ref - theta_pred) <= 0.5 * math.pi + 1e-9)
    grid = np.broadcast_to(np.linspace(-0.5 * math.pi, 0.5 * math.pi, 20_000, endpoint=False),
                           (k, 20_000))
    grid_vals = rotational_pmf(grid, rf, grade, halfwidth)
    at_ref = rotational_pmf(ref[:, None], rf, grade, halfwidth)[:, 0]
    assert np.all(at_ref <= grid_vals.min(axis=1) + 1e-9)
    # the PMF only depends on the attitude modulo pi
    for shift in (math.pi, -math.pi, 2.0 * math.pi):
        np.testing.assert_allclose(rotational_pmf(ref[:, None] + shift, rf, grade, halfwidth)[:, 0],
                                   at_ref, atol=1e-9)
    np.testing.assert_allclose(rotational_pmf(grid + math.pi, rf, grade, halfwidth), grid_vals,
                               atol=1e-9)


def test_rotational_reference_faces_goal_when_nothing_is_near():
    rf = rotation_field(np.zeros((2, 3)), np.full((2, 1, 2), 50.0), np.array([0.3]),
                        np.full(2, 0.25 * math.pi), CAPSULE_RADIUS, 2.0)
    ref = rotational_reference(rf.bearings, rf.depth, rf.goal_bearing, 0.5, np.array([0.0, 3.0]))
    np.testing.assert_allclose(ref, [0.25 * math.pi, 0.25 * math.pi + math.pi])


@st.composite
def attitude_scenes(draw):
    p = draw(st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0)).map(np.array))
    j = draw(st.integers(1, 4))
    positions, radii = [], []
    for _ in range(j):
        b = draw(st.floats(-math.pi, math.pi))
        d = draw(st.floats(0.05, 2.5))
        positions.append(p + d * np.array([math.cos(b), math.sin(b)]))
        radii.append(draw(st.floats(0.02, 0.5)))
    return p, np.array(positions), np.array(radii)


def _capsule_clearance(p, theta, positions, radii, a, r):
    """Least clearance over obstacles of the capsule at attitude(s) theta, shape (len(theta),)."""
    theta = np.atleast_1d(theta)
    d = capsule_circle_distance(p, (theta + 0.5 * math.pi)[:, None], a, r, positions[None],
                                radii[None])
    return d.min(axis=1)


_INSIDE_SCENE = (  # robot centre 0.05 m from an obstacle of radius 0.5: every attitude touches it
    np.array([1.0, 1.0]),
    np.array([[1.0 + 0.05 * math.cos(2.0), 1.0 + 0.05 * math.sin(2.0)]]),
    np.array([0.5]),
)


@settings(max_examples=100, deadline=None)
@given(attitude_scenes(), robot_shapes(), st.floats(0.0, 0.1))
def test_attitude_free_arcs(scene, shape, margin):
    p, positions, radii = scene
    a, r = shape
    rf = rotation_field(p[None], positions[None], radii, np.array([0.7]), r, 2.0)
    reach = r + radii + margin
    half = capsule_blocked_axis_halfwidth(rf.distance[0], a, reach)
    assume(np.all((half == 0.0) | (half > 1e-4)))  # no sliver-thin blocked arcs
    # an obstacle within reach of the centre blocks everything by itself: tested separately below
    assume(np.all(half < 0.5 * math.pi))
    arcs = attitude_free_arcs(rf, 0, radii, a, r, margin)
    grid = np.linspace(-math.pi, math.pi, 4000, endpoint=False)
    clear = _capsule_clearance(p, grid, positions, radii, a, r)
    if not arcs:
        assert np.all(clear < margin + 1e-9)
        return
    eps = 1e-6
    covered = np.zeros(grid.shape, dtype=bool)
    near_edge = np.zeros(grid.shape, dtype=bool)
    for arc in arcs:
        # attitudes strictly inside a free arc keep the capsule clear of every grown obstacle
        inside = arc.start + eps + (arc.length - 2 * eps) * np.linspace(0.0, 1.0, 400)
        assert np.all(_capsule_clearance(p, inside, positions, radii, a, r) > margin - 1e-9)
        covered |= np.array([arc.contains(g) for g in grid])
        if not arc.is_full:
            # ... and just beyond either end the capsule touches one
            ends = np.array([arc.start - eps, arc.end + eps])
            assert np.all(_capsule_clearance(p, ends, positions, radii, a, r) < margin)
            for edge in (arc.start, arc.end):
                near_edge |= np.abs((grid - edge + math.pi) % TWO_PI - math.pi) < 1e-6
    # every free attitude is in some arc
    np.testing.assert_array_equal(covered[~near_edge], (clear > margin)[~near_edge])


@settings(max_examples=100, deadline=None)
@given(attitude_scenes(), robot_shapes(), st.floats(0.0, 0.1))
@example(_INSIDE_SCENE, (HALF_LENGTH, CAPSULE_RADIUS), 0.0)  # src bug: a sliver arc, not []
def test_attitude_free_arcs_empty_when_an_obstacle_reaches_the_centre(scene, shape, margin):
    p, positions, radii = scene
    a, r = shape
    assume(np.linalg.norm(positions[0] - p) < r + radii[0] + margin - 1e-9)
    rf = rotation_field(p[None], positions[None], radii, np.array([0.7]), r, 2.0)
    grid = np.linspace(-math.pi, math.pi, 2000)
    assert np.all(_capsule_clearance(p, grid, positions, radii, a, r) < margin)  # all blocked
    assert attitude_free_arcs(rf, 0, radii, a, r, margin) == []


def test_attitude_free_arcs_inside_and_far():
    rf = RotationField(np.array([[0.3]]), np.array([[0.1]]), np.array([[1.0]]), np.array([0.0]))
    assert attitude_free_arcs(rf, 0, np.array([0.3]), HALF_LENGTH, CAPSULE_RADIUS, 0.05) == []
    # far away: every attitude is free
    rf = RotationField(np.array([[0.3]]), np.array([[10.0]]), np.array([[0.0]]), np.array([0.0]))
    assert attitude_free_arcs(rf, 0, np.array([0.3]), HALF_LENGTH, CAPSULE_RADIUS, 0.05) == [
        FULL_CIRCLE
    ]


def test_attitude_free_arcs_empty_when_blocked_all_round_despite_rounding():
    # The obstacle is within reach of the capsule's axis at every attitude (distance 0.05 < reach),
    # so capsule_blocked_axis_halfwidth is pi/2 and the two blocked arcs of length pi should cover
    # the whole circle. With this bearing, rounding leaves a gap of one ulp between them, and the
    # function returns a zero-width "free" arc instead of nothing.
    rf = RotationField(np.array([[1.999999999999999]]), np.array([[0.05]]), np.array([[1.0]]),
                       np.array([0.0]))
    assert attitude_free_arcs(rf, 0, np.array([0.5]), HALF_LENGTH, CAPSULE_RADIUS, 0.0) == []


@given(st.lists(st.floats(-10.0, 10.0), min_size=1, max_size=12), st.floats(-10.0, 10.0),
       st.floats(0.01, 5.0), st.floats(0.05, 1.0))
def test_slew_limited_reference_is_the_reference_behind_a_rate_limit(ref, now, rate, ts):
    ref = np.array(ref)
    out = slew_limited_reference(ref, now, rate, ts)
    steps = np.diff(np.r_[now, out])
    assert np.all(np.abs(steps) <= rate * ts * (1 + 1e-12) + 1e-12)
    # each step moves towards its reference, as far as the limit allows, and never past it
    prev = np.r_[now, out[:-1]]
    assert np.all((out - prev) * (ref - prev) >= 0.0)
    assert np.all(np.abs(out - ref) <= np.abs(prev - ref) + 1e-12)
    reached = np.abs(ref - prev) <= rate * ts
    np.testing.assert_allclose(out[reached], ref[reached], rtol=0, atol=1e-12)


def test_slew_limited_reference_unlimited_is_the_reference():
    ref = np.array([0.3, 1.4, -2.0])
    assert slew_limited_reference(ref, 0.0, math.inf, 0.35) is ref
