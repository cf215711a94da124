"""The compiled loops of the control period against their vectorised NumPy counterparts.

``tests/oracles.py`` keeps NumPy implementations of the exact distances and tangent views; the
compiled notches must agree with them to rounding. The roll-out must agree with the exact single
step, the separation limit with its closed form, and the arc tables with the list-of-Arc algebra.
Every compiled function has a fixed signature: inputs of any layout (broadcast, strided, read-only)
must be accepted.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fpmpc.method.fallback import separation_speed
from fpmpc.method.passage import slim_attitude
from fpmpc.method.pmf import RotationField, attitude_free_table, translational_notches
from fpmpc.method.rotation import relative_motion_samples
from fpmpc.method.translation import CORE_TIE, notches
from fpmpc.model.angles import FULL_CIRCLE, Arc, ArcTable, channel, complement_of_intervals
from fpmpc.model.geometry import (
    blocked_halfwidth,
    closest_point_on_segment,
    point_segment_distance,
    segment_segment_distance,
)
from fpmpc.model.obstacles import Obstacles
from fpmpc.model.robot import RobotSpec, rollout, step
from oracles import (
    blocked_halfwidth_ufunc,
    hull_of_circles_view,
    minkowski_with_capsule,
    segment_segment_closest,
    unit,
)

HALF_LENGTH, CAPSULE_RADIUS, MARGIN, INFLUENCE, PROHIBIT = 0.3, 0.2, 0.05, 1.5, 0.5


def _numpy_notches(poses, starts, ends, radii, fixed):
    """The notches written with fpmpc.model.geometry's vectorised functions."""
    P = poses[:, None, :2]
    axis = poses[:, None, 2] + 0.5 * math.pi
    e = unit(axis) * HALF_LENGTH
    clearance = segment_segment_distance(P - e, P + e, starts, ends) - CAPSULE_RADIUS - radii
    grown = np.broadcast_to(CAPSULE_RADIUS + radii + MARGIN, clearance.shape)
    lo, hi = hull_of_circles_view(P, minkowski_with_capsule(starts, ends, axis, HALF_LENGTH), grown)
    # within the margin: for a fixed obstacle, across the normal of the closest points of the
    # axis and the core; for a mover, or where the axis reaches the core, from the
    # centre towards the core
    gap, on_axis, on_core = segment_segment_closest(P - e, P + e, starts, ends)
    towards = np.where(((gap < CORE_TIE) | ~fixed)[..., None],
                       closest_point_on_segment(P, starts, ends) - P, on_core - on_axis)
    b = np.arctan2(towards[..., 1], towards[..., 0])
    inside = clearance < MARGIN
    lo, hi = np.where(inside, b - 0.5 * math.pi, lo), np.where(inside, b + 0.5 * math.pi, hi)
    depth = np.clip((INFLUENCE - clearance) / (INFLUENCE - MARGIN), 0.0, 1.0)
    return lo, hi, depth, clearance, clearance < PROHIBIT


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 6), j=st.integers(1, 8))
def test_notches_agree_with_the_vectorised_geometry(seed, k, j):
    rng = np.random.default_rng(seed)
    poses = np.column_stack([rng.uniform(-2, 2, (k, 2)), rng.uniform(-4, 4, k), np.zeros(k)])
    starts = rng.uniform(-3, 3, (k, j, 2))
    ends = starts + rng.uniform(-1.5, 1.5, (k, j, 2)) * rng.integers(0, 2, (k, j, 1))  # some points
    still = rng.random(j) < 0.5  # walls and standing obstacles
    radii = rng.uniform(0.05, 0.6, j)
    got = translational_notches(poses, starts, ends, radii, HALF_LENGTH, CAPSULE_RADIUS, MARGIN,
                                INFLUENCE, PROHIBIT, fixed=still)
    want = _numpy_notches(poses, starts, ends, radii, still)
    np.testing.assert_allclose(got.clearance, want[3], atol=1e-12)
    np.testing.assert_allclose(got.depth, want[2], atol=1e-12)
    assert np.array_equal(got.prohibits, want[4])
    # edges agree where the clearance does not sit on the margin (a rounding-level switch)
    clear = np.abs(want[3] - MARGIN) > 1e-9
    np.testing.assert_allclose(got.lo[clear], want[0][clear], atol=1e-9)
    np.testing.assert_allclose(got.hi[clear], want[1][clear], atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), j=st.integers(1, 8))
def test_notches_skip_only_what_nothing_reads(seed, j):
    """The controller's notches (not ``complete``) give depth and prohibitions bit for bit; the
    exact clearance wherever it is below the notches' reach, and a lower bound beyond it; and leave
    out (nan) exactly the edges of an obstacle without depth at any pose where it prohibits
    nothing."""
    rng = np.random.default_rng(seed)
    k = 6
    poses = np.column_stack([np.linspace(0.0, 1.0, k), np.zeros(k), rng.uniform(-4, 4, k),
                             np.zeros(k)])
    starts = rng.uniform(-6, 6, (k, j, 2))
    ends = starts + rng.uniform(-1.5, 1.5, (1, j, 2))
    radii = rng.uniform(0.05, 0.6, j)
    escape, still = rng.choice([0.0, 0.4], j), rng.random(j) < 0.5
    prohibit = rng.choice([0.5 * INFLUENCE, INFLUENCE, 2.0 * INFLUENCE])
    args = (poses, starts, ends, radii, escape, still, HALF_LENGTH, CAPSULE_RADIUS, MARGIN,
            INFLUENCE, prohibit)
    every, used = notches(*args, True), notches(*args, False)
    depth, clearance, prohibits = every[2], every[3], every[4]
    np.testing.assert_array_equal(used[2], depth)
    np.testing.assert_array_equal(used[4], prohibits)
    reach = max(INFLUENCE, prohibit)
    near = clearance < reach
    np.testing.assert_array_equal(used[3][near], clearance[near])
    assert np.all(used[3][~near] <= clearance[~near] + 1e-12) and np.all(used[3][~near] >= reach)
    needed = np.any(depth > 0.0, axis=0)[None, :] | prohibits
    for a, b in zip(every[:2], used[:2], strict=True):
        np.testing.assert_array_equal(b[needed], a[needed])
        assert np.all(np.isnan(b[~needed])) and not np.any(np.isnan(a))


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 12))
def test_rollout_chains_the_exact_step(seed, n):
    rng = np.random.default_rng(seed)
    x0 = np.array([*rng.uniform(-5, 5, 2), *rng.uniform(-4, 4, 2)])
    wr, wt = rng.uniform(-2, 2, n), rng.uniform(-3, 3, n) * rng.integers(0, 2, n)
    got = rollout(x0, wr, wt, 0.5, 0.25)
    x = x0
    for i in range(n):
        x = step(x, [wr[i], wt[i]], 0.5, 0.25)
        np.testing.assert_allclose(got[i + 1], x, atol=1e-12)


def test_rollout_rejects_mismatched_inputs():
    with pytest.raises(ValueError, match="rollout"):
        rollout(np.zeros(3), np.zeros(4), np.zeros(4), 0.5, 0.1)
    with pytest.raises(ValueError, match="rollout"):
        rollout(np.zeros(4), np.zeros(4), np.zeros(3), 0.5, 0.1)


def _numpy_separation(robot, state, speed, ob, decel, margin, moving):
    """The separation limit's closed form, written with arrays."""
    rel = ob.positions - state[:2]
    n = rel / np.maximum(np.linalg.norm(rel, axis=1), 1e-9)[:, None]
    u = np.linalg.norm(ob.velocities, axis=1)
    closing = np.sum(ob.velocities * n, axis=1) < 0.0
    psi = state[2] + state[3]
    a = np.maximum(n @ [math.cos(psi), math.sin(psi)], 0.0) if speed > 0 else np.zeros(len(n))
    movers = u > moving
    if np.any(robot.rectangle_clearance(state, ob.positions[movers], ob.radii[movers]) <= margin):
        return 0.0  # a mover within the margin
    on = movers & (closing | (a > 0.0))
    if not np.any(on):
        return math.inf
    c = robot.rectangle_clearance(state, ob.positions[on], ob.radii[on]) - margin
    qa, qb = a[on] / (2 * decel), np.where(closing[on], u[on], 0.0) / decel
    roots = [(-b + math.sqrt(b * b + 4 * q * cc)) / (2 * q) if q > 1e-12 else
             (cc / b if b > 1e-12 else math.inf) for q, b, cc in zip(qa, qb, c, strict=True)]
    return min(roots)


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), j=st.integers(1, 8), speed=st.sampled_from([0.0, 0.5]))
def test_separation_limit_matches_its_closed_form(seed, j, speed):
    rng = np.random.default_rng(seed)
    robot = RobotSpec()
    state = np.array([0.0, 0.0, *rng.uniform(-3, 3, 2)])
    ob = Obstacles(rng.uniform(-4, 4, (j, 2)), rng.uniform(-0.8, 0.8, (j, 2)) * rng.integers(0, 2, (j, 1)),
                   rng.uniform(0.1, 0.4, j))
    got = separation_speed(robot, state, speed, ob, 1.0, 0.2, 0.1)
    want = _numpy_separation(robot, state, speed, ob, 1.0, 0.2, 0.1)
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_kernels_accept_broadcast_strided_and_read_only_inputs():
    poses = np.zeros((4, 6))[:, ::2]  # strided
    centre = np.array([[[2.0, 0.5]]])
    starts = np.broadcast_to(centre, (4, 1, 2))  # read-only view
    assert not starts.flags.writeable
    radii = np.array([0.3])
    radii.setflags(write=False)
    a = translational_notches(poses, starts, starts, radii, HALF_LENGTH, CAPSULE_RADIUS, MARGIN,
                              INFLUENCE, PROHIBIT)
    b = translational_notches(np.zeros((4, 3)), np.repeat(centre, 4, axis=0),
                              np.repeat(centre, 4, axis=0), np.array([0.3]), HALF_LENGTH,
                              CAPSULE_RADIUS, MARGIN, INFLUENCE, PROHIBIT)
    for x, y in zip((a.lo, a.hi, a.clearance), (b.lo, b.hi, b.clearance), strict=True):
        assert np.array_equal(x, y)
    inputs = np.zeros((2, 5))
    assert rollout(np.zeros(4), inputs[0], inputs[1], 0.5, 0.1).shape == (6, 4)


def test_blocked_halfwidth_ufunc_matches_the_scalar_function():
    d = np.array([0.1, 0.4, 0.7, 1.0, 3.0])
    got = blocked_halfwidth_ufunc(d, 0.3, 0.5)
    want = [blocked_halfwidth(float(x), 0.3, 0.5) for x in d]
    assert got.tolist() == want
    assert got[0] == 0.5 * math.pi and got[-1] == 0.0


def test_arc_table_round_trips_and_complements():
    arcs = [[Arc(-1.0, 0.5), Arc(1.0, 2.0)], [], [FULL_CIRCLE]]
    table = ArcTable.from_lists(arcs)
    assert table.lists() == arcs
    filled = table.full_where_empty(1)
    assert filled.lists() == [arcs[0], [FULL_CIRCLE], [FULL_CIRCLE]]
    assert table.full_where_empty(3) is table
    lo = np.array([[0.0, 2.0], [1.0, 5.0]])
    hi = lo + 0.5
    on = np.array([[True, True], [True, False]])
    rows = ArcTable.complement_of(lo, hi, on).lists()
    assert rows[0] == complement_of_intervals([0.0, 2.0], [0.5, 2.5])
    assert rows[1] == complement_of_intervals([1.0], [1.5])
    # channel over a table picks the same arcs as over the lists
    assert channel(ArcTable.from_lists(rows), 0.0) == channel(rows, 0.0)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 5), j=st.integers(0, 6))
def test_attitude_free_table_is_the_complement_of_the_blocked_attitudes(seed, k, j):
    rng = np.random.default_rng(seed)
    bearings = rng.uniform(-4, 4, (k, j))
    distance = rng.uniform(0.1, 2.5, (k, j))
    radii = rng.uniform(0.1, 0.5, j)
    rf = RotationField(bearings, distance, np.zeros((k, j)), np.zeros(k))
    extra = [([0.1 * i], [0.1 * i + 0.2]) if i % 2 else ([], []) for i in range(k)]
    x_lo, x_hi, x_on = np.zeros((k, 1)), np.zeros((k, 1)), np.zeros((k, 1), dtype=bool)
    for i, (lows, highs) in enumerate(extra):
        x_lo[i, : len(lows)], x_hi[i, : len(highs)], x_on[i, : len(lows)] = lows, highs, True
    free = attitude_free_table(rf, radii, HALF_LENGTH, CAPSULE_RADIUS, MARGIN, (x_lo, x_hi, x_on)).lists()
    reach = CAPSULE_RADIUS + radii + MARGIN
    for i in range(k):
        half = blocked_halfwidth_ufunc(distance[i], HALF_LENGTH, reach) if j else np.zeros(0)
        c = bearings[i] - 0.5 * math.pi
        lows = [*(c - half)[half > 0], *extra[i][0]]
        highs = [*(c + half)[half > 0], *extra[i][1]]
        want = complement_of_intervals(lows + [x + math.pi for x in lows],
                                       highs + [x + math.pi for x in highs])
        assert free[i] == want


def test_every_compiled_entry_point_is_compiled_at_import():
    """Functions called from Python have fixed signatures, so none compiles inside a control
    period (and a call with unexpected types fails instead); only inlined helpers compile lazily,
    as part of their callers."""
    from numba import config
    from numba.core.registry import CPUDispatcher

    from fpmpc.method import fallback, passage, period, qp, rotation, translation, walls
    from fpmpc.model import arcs, geometry, obstacles, robot
    if config.DISABLE_JIT:
        pytest.skip("NUMBA_DISABLE_JIT is set: the kernels run as plain Python")

    entry_points = []
    for module in (arcs, geometry, obstacles, robot, translation, rotation, passage, walls,
                   fallback, period, qp):
        for name, f in vars(module).items():
            if isinstance(f, CPUDispatcher) and f.targetoptions.get("inline") != "always":
                entry_points.append(f"{module.__name__}.{name}")
                assert not f._can_compile and len(f.signatures) == 1, name
    assert "fpmpc.method.translation.notches" in entry_points
    assert "fpmpc.method.qp._check_solution" in entry_points
    assert len(entry_points) >= 20


def _numpy_blocked(poses, starts, ends, radii, samples):
    """Blocked attitude cells with fpmpc.model.geometry's vectorised segment distance."""
    cell = math.pi / samples
    theta = cell * np.arange(samples)
    e = unit(theta + 0.5 * math.pi) * HALF_LENGTH
    out = np.zeros((poses.shape[0], samples), dtype=bool)
    for k, P in enumerate(poses[:, :2]):
        dist = segment_segment_distance(P - e[:, None, :], P + e[:, None, :], starts[None], ends[None])
        out[k] = np.any(dist <= (CAPSULE_RADIUS + radii + MARGIN)[None, :], axis=1)
    return theta, out


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 4), w=st.integers(1, 4))
def test_blocked_attitudes_agree_with_the_vectorised_geometry(seed, k, w):
    from fpmpc.method.walls import WALL_ATTITUDE_SAMPLES
    from oracles import blocked_attitude_table

    rng = np.random.default_rng(seed)
    poses = np.column_stack([rng.uniform(-1, 1, (k, 2)), np.zeros((k, 2))])
    starts = rng.uniform(-1.5, 1.5, (w, 2))
    ends = starts + rng.uniform(-2, 2, (w, 2))
    radii = rng.uniform(0.0, 0.2, w)
    lo, hi, on = blocked_attitude_table(poses, starts, ends, radii, HALF_LENGTH, CAPSULE_RADIUS, MARGIN)
    theta, want = _numpy_blocked(poses, starts, ends, radii, WALL_ATTITUDE_SAMPLES)
    cell = math.pi / WALL_ATTITUDE_SAMPLES
    assert np.array_equal(on, want)
    np.testing.assert_allclose(lo[on], np.broadcast_to(theta, on.shape)[on] - 1.5 * cell)
    np.testing.assert_allclose(hi[on], np.broadcast_to(theta, on.shape)[on] + 1.5 * cell)


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 4), w=st.integers(1, 4))
def test_clip_to_disc_keeps_exactly_the_part_within_the_radius(seed, k, w):
    from fpmpc.method.walls import clip_to_disc

    rng = np.random.default_rng(seed)
    starts = rng.uniform(-3, 3, (w, 2))
    ends = starts + rng.uniform(-4, 4, (w, 2))
    centres = rng.uniform(-2, 2, (k, 2))
    radius = 1.5
    lo, hi = clip_to_disc(starts, ends, centres, radius)
    t = np.linspace(0.0, 1.0, 401)
    for i in range(k):
        for j in range(w):
            pts = starts[j] + t[:, None] * (ends[j] - starts[j])
            inside = np.linalg.norm(pts - centres[i], axis=1) <= radius
            if inside.sum() >= 2:  # the sampled part within the disc lies on the clipped segment
                assert np.max(point_segment_distance(pts[inside], lo[i, j], hi[i, j])) < 1e-9
                assert np.linalg.norm(lo[i, j] - centres[i]) <= radius + 1e-9
                assert np.linalg.norm(hi[i, j] - centres[i]) <= radius + 1e-9
            elif not inside.any():  # nothing within: the point of the segment nearest the centre
                near = closest_point_on_segment(centres[i], starts[j], ends[j])
                np.testing.assert_allclose(lo[i, j], near, atol=1e-9)
                np.testing.assert_allclose(hi[i, j], near, atol=1e-9)


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 8), j=st.integers(0, 6))
def test_rotation_field_and_goal_bearings_agree_with_numpy(seed, k, j):
    from fpmpc.method.pmf import rotation_field
    from fpmpc.method.translation import goal_bearings

    rng = np.random.default_rng(seed)
    poses = np.column_stack([np.cumsum(rng.uniform(0, 0.3, k)), rng.uniform(-1, 1, k), np.zeros((k, 2))])
    positions = rng.uniform(-3, 3, (k, j, 2))
    radii = rng.uniform(0.1, 0.5, j)
    rf = rotation_field(poses, positions, radii, np.zeros(k), CAPSULE_RADIUS, 2.0)
    rel = positions - poses[:, None, :2]
    dist = np.linalg.norm(rel, axis=-1)
    np.testing.assert_allclose(rf.distance, dist, atol=1e-12)
    np.testing.assert_allclose(rf.bearings, np.arctan2(rel[..., 1], rel[..., 0]), atol=1e-12)
    np.testing.assert_allclose(rf.depth, np.clip((2.0 - (dist - radii)) / (2.0 - CAPSULE_RADIUS), 0, 1),
                               atol=1e-12)
    # the goal's bearing, held from the first pose within reach of the goal on
    goal, reach = np.array([poses[k // 2, 0] + 0.05, poses[k // 2, 1]]), 0.2
    rel_g = goal - poses[:, :2]
    want = np.arctan2(rel_g[:, 1], rel_g[:, 0])
    near = np.flatnonzero(np.linalg.norm(rel_g, axis=1) <= reach)
    if near.size:
        want[near[0]:] = want[max(near[0] - 1, 0)]
    np.testing.assert_allclose(goal_bearings(poses, goal, reach), want, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 8))
def test_consecutive_bounds_are_the_chain_of_the_overlaps_nearest_the_targets(seed, n):
    from fpmpc.model.angles import chain_bounds, intersection, nearest_arc
    from fpmpc.model.arcs import NONE, consecutive_bounds

    rng = np.random.default_rng(seed)
    arcs = []
    for _ in range(n + 1):  # one arc per step: none, the full circle, or an arc
        kind = rng.integers(0, 6)
        arcs.append(None if kind == 0 else FULL_CIRCLE if kind == 1
                    else Arc.from_bounds(lo := rng.uniform(-4, 4), lo + rng.uniform(0.1, 4.0)))
    targets, near = rng.uniform(-4, 4, n + 1), rng.uniform(-4, 4, n)
    start = np.array([0.0 if a is None else a.start for a in arcs])
    length = np.array([NONE if a is None else a.length for a in arcs])
    reach = (near - rng.uniform(0.0, 4.0, n), near + rng.uniform(0.0, 4.0, n) - 3.0)
    got = consecutive_bounds(start, length, targets, near, *reach)
    pieces = [nearest_arc(intersection([] if a is None else [a], [] if b is None else [b]), targets[k])
              for k, (a, b) in enumerate(zip(arcs[1:], arcs[:-1], strict=True), start=1)]
    np.testing.assert_array_equal(got, chain_bounds(pieces, near, reach))


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 8), st.integers(0, 5), st.integers(1, 4), st.integers(0, 2**31 - 1))
def test_relative_motion_samples_match_the_vectorised_formula(n_k, n_j, samples, seed):
    """Pose k sees each obstacle at 2 n - 1 points of its motion relative to the robot, linear from
    step k-1 through k to k+1, placed about pose k; obstacles that reach no pose are left out."""
    rng = np.random.default_rng(seed)
    poses = np.c_[np.cumsum(rng.uniform(0.0, 0.3, (n_k, 2)), axis=0), rng.uniform(-3, 3, (n_k, 2))]
    positions = rng.uniform(-2.0, 4.0, (1, n_j, 2)) + np.arange(n_k)[:, None, None] * rng.uniform(
        -0.3, 0.3, (1, n_j, 2))
    radii = rng.uniform(0.1, 0.5, n_j)
    reach = 0.7
    points, point_radii = relative_motion_samples(poses, positions, radii, samples, reach)
    rel = positions - poses[:, None, :2]
    m = 2 * samples - 1
    s = (np.linspace(-1.0, 1.0, m) if m > 1 else np.zeros(1))[:, None, None, None]
    here, before, after = rel[1:], rel[:-1], np.concatenate([rel[2:], rel[-1:]])
    offsets = here[None] + np.where(s < 0.0, -s * (before - here)[None], s * (after - here)[None])
    moved = np.linalg.norm(np.diff(rel, axis=0), axis=2).max(axis=0)
    keep = np.linalg.norm(rel, axis=2).min(axis=0) - moved < reach + radii
    want = np.moveaxis(offsets[:, :, keep], 0, 1).reshape(n_k - 1, -1, 2) + poses[1:, None, :2]
    np.testing.assert_array_equal(points, want)
    np.testing.assert_array_equal(point_radii, np.tile(radii[keep], m))
    # what was left out blocks no attitude: every one of its points is out of reach of its pose
    dropped = np.linalg.norm(offsets[:, :, ~keep], axis=3)
    assert np.all(dropped >= reach + radii[~keep])


def _slim_attitude_from_pieces(state, goal_bearing, pmf_attitude, positions, starts, ends,
                               velocities, radii, wall_starts, wall_ends, wall_radii, static_speed,
                               lookahead, wall_view, gain, arc_max):
    """The passage check written with the Python-level pieces (lists of Arc)."""
    from fpmpc.method.pmf import allowed_arcs
    from fpmpc.method.walls import clip_to_disc
    from fpmpc.model.angles import nearest_arc, unwrap_near

    reach = PROHIBIT + lookahead + HALF_LENGTH + CAPSULE_RADIUS
    fixed = np.linalg.norm(velocities, axis=1) <= static_speed
    fixed &= np.linalg.norm(positions - state[:2], axis=1) - radii < reach
    near_wall = bool(np.any(point_segment_distance(state[:2], wall_starts, wall_ends) - wall_radii
                            < reach))
    if not np.any(fixed) and not near_wall:
        return None
    slim = float(unwrap_near(goal_bearing - 0.5 * math.pi, float(state[2])))
    slim = slim + math.pi * round((state[2] - slim) / math.pi)
    poses = np.array([[state[0], state[1], pmf_attitude, state[3]],
                      [state[0], state[1], slim, state[3]]])
    w_s, w_e = clip_to_disc(wall_starts, wall_ends, poses[:, :2], wall_view)
    s = np.concatenate([np.broadcast_to(starts[fixed], (2, int(fixed.sum()), 2)), w_s], axis=1)
    e = np.concatenate([np.broadcast_to(ends[fixed], (2, int(fixed.sum()), 2)), w_e], axis=1)
    notches = translational_notches(poses, s, e, np.concatenate([radii[fixed], wall_radii]),
                                    HALF_LENGTH, CAPSULE_RADIUS, MARGIN, INFLUENCE,
                                    PROHIBIT + lookahead, fixed=np.ones(s.shape[1], dtype=bool))
    pmf_arc, slim_arc = (nearest_arc(arcs, goal_bearing) for arcs in allowed_arcs(notches))
    miss = [math.inf if a is None else a.distance_to(goal_bearing) for a in (pmf_arc, slim_arc)]
    if miss[1] + gain >= miss[0] or slim_arc is None or slim_arc.length > arc_max:
        return None
    return slim


def test_slim_attitude_is_the_passage_check_of_its_pieces():
    """The compiled passage check gives exactly the attitude (or none) of the pieces it is made of,
    on random gaps between standing obstacles, with movers and walls about; both answers occur."""
    found = 0
    for seed in range(300):
        rng = np.random.default_rng(seed)
        n = int(rng.integers(0, 7))
        state = np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi), rng.uniform(-1.0, 1.0)])
        goal = float(rng.uniform(-0.6, 0.6))
        # a gap of 0.5-1.1 m across the goal bearing, 0.5-3 m ahead, and others anywhere
        ahead, gap = rng.uniform(0.5, 3.0), rng.uniform(0.5, 1.1)
        normal = np.array([-math.sin(goal), math.cos(goal)])
        centre = ahead * np.array([math.cos(goal), math.sin(goal)])
        radii = rng.uniform(0.1, 0.5, n + 2)
        positions = np.vstack([centre + (0.5 * gap + radii[0]) * normal,
                               centre - (0.5 * gap + radii[1]) * normal,
                               rng.uniform(-4.0, 4.0, (n, 2))])
        velocities = np.where(rng.random((n + 2, 1)) < 0.7, 0.0, rng.uniform(-0.5, 0.5, (n + 2, 2)))
        ends = positions + velocities * rng.uniform(0.0, 0.35)
        n_w = int(rng.integers(0, 3))
        w_start = rng.uniform(-5.0, 5.0, (n_w, 2))
        walls = (w_start, w_start + rng.uniform(-3.0, 3.0, (n_w, 2)), rng.uniform(0.05, 0.2, n_w))
        args = (state, goal, float(rng.uniform(-math.pi, math.pi)), positions, positions, ends,
                velocities, radii, *walls, 0.05, float(rng.choice([0.0, 3.0])), 6.0,
                float(rng.choice([0.0, 0.2])), 0.9)
        got = slim_attitude(*args[:11], args[11], args[12], args[13], HALF_LENGTH,
                                    CAPSULE_RADIUS, MARGIN, INFLUENCE, PROHIBIT, args[14], args[15])
        want = _slim_attitude_from_pieces(*args)
        if want is None:
            assert math.isnan(got), seed
        else:
            assert got == want, seed
            found += 1
    assert 20 <= found <= 280


def test_chain_bounds_take_the_branch_the_angle_can_reach():
    """The arc -2.7 .. 2.57 rad (the directions outside a prohibited range about pi), placed near
    3.11: the nearer branch needs at least 3.57, the other at most 2.57; only the second is within
    reach of an angle that can get to 3.46 at most."""
    from fpmpc.model import arcs
    start, length = np.array([-2.709]), np.array([2.567 + 2.709])
    near = np.array([3.113])
    free = arcs.chain_bounds(start, length, near, np.array([-np.inf]), np.array([np.inf]))
    np.testing.assert_allclose(free, [[3.574, 8.85]], atol=2e-3)  # nearest the prediction
    got = arcs.chain_bounds(start, length, near, np.array([-3.14]), np.array([3.46]))
    np.testing.assert_allclose(got, [[-2.709, 2.567]], atol=1e-12)  # the reachable branch
    # out of reach either way: the nearest branch (the QP then reports infeasible)
    none = arcs.chain_bounds(start, length, near, np.array([2.6]), np.array([3.5]))
    np.testing.assert_array_equal(none, free)
    # later steps stay on the first one's branch
    two = arcs.chain_bounds(np.r_[start, start], np.r_[length, length], np.r_[near, near],
                                   np.array([-3.14, -np.inf]), np.array([3.46, np.inf]))
    np.testing.assert_allclose(two, [[-2.709, 2.567]] * 2, atol=1e-12)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_a_pose_on_a_movers_path_has_the_same_side_prohibited_all_along(side):
    """A robot on the line of a mover that comes from behind: the predicted poses lie on its swept
    core up to rounding noise, and the plan leaves the line at the end (upwards, and in the mirror
    image downwards, where the side differs from the default). Every pose on the core must
    prohibit the same half-plane, the one across the line from where the plan goes, so the
    horizon keeps a direction; rounding alone decided it before."""
    k = 11
    x = np.linspace(0.5, 2.2, k)
    y = np.r_[1e-17, -2e-9, 3e-10, -1e-8, 5e-9, -4e-9, 1e-9, -7e-9, 2e-9, 0.034 * side, 0.145 * side]
    poses = np.column_stack([x, y, np.zeros(k), np.zeros(k)])
    t = np.linspace(0.0, 3.5, k)
    starts = np.column_stack([-1.7 + 1.2 * t, np.zeros(k)])[:, None, :]
    ends = np.broadcast_to(np.array([[[-1.7 + 1.2 * 3.5, 0.0]]]), starts.shape)
    n = translational_notches(poses, starts, ends, np.array([0.3]), HALF_LENGTH, CAPSULE_RADIUS,
                              MARGIN, INFLUENCE, PROHIBIT)
    on_core = np.abs(y) < CORE_TIE
    centre = 0.5 * (n.lo[on_core, 0] + n.hi[on_core, 0])
    np.testing.assert_allclose(np.cos(centre), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.sin(centre), -side, atol=1e-12)  # the half below (side 1)
    assert np.all(n.prohibits[:, 0])


def test_escape_widens_the_half_plane_within_the_margin_only():
    """Within the margin the notch is the half-plane towards the core, widened by ``escape`` on
    each side; outside the margin the tangent notch is unchanged."""
    poses = np.array([[0.0, 0.0, 0.0, 0.0], [0.0, -3.0, 0.0, 0.0]])
    starts = np.array([[[-2.0, 0.55]], [[-2.0, 0.55]]])  # a mover's core just above the robot
    ends = np.array([[[2.0, 0.55]], [[2.0, 0.55]]])
    radii = np.array([0.3])
    plain = translational_notches(poses, starts, ends, radii, HALF_LENGTH, CAPSULE_RADIUS, MARGIN,
                                  INFLUENCE, 5.0)
    wide = translational_notches(poses, starts, ends, radii, HALF_LENGTH, CAPSULE_RADIUS, MARGIN,
                                 INFLUENCE, 5.0, escape=np.array([0.4]))
    assert plain.clearance[0, 0] < MARGIN < plain.clearance[1, 0]
    np.testing.assert_allclose([plain.lo[0, 0], plain.hi[0, 0]], [0.0, math.pi], atol=1e-12)
    np.testing.assert_allclose([wide.lo[0, 0], wide.hi[0, 0]], [-0.4, math.pi + 0.4], atol=1e-12)
    np.testing.assert_array_equal([wide.lo[1, 0], wide.hi[1, 0]], [plain.lo[1, 0], plain.hi[1, 0]])


def test_the_kernel_cache_is_dropped_when_a_compiled_module_changes(tmp_path):
    """numba checks a cached function against its own file only; a change in any module that
    uses :mod:`fpmpc.compiled` must drop the whole cache, a change elsewhere must not."""
    from fpmpc.compiled import CACHE_STAMP, drop_stale_cache

    (tmp_path / "kernels_a.py").write_text("from fpmpc.compiled import compiled\n")
    (tmp_path / "plain.py").write_text("x = 1\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()

    def cached_files() -> list[str]:
        names = ("kernels_a.f-3.py311.nbi", "kernels_a.f-3.py311.1.nbc")
        for name in names:
            (cache / name).write_bytes(b"machine code")
        return list(names)

    cached_files()
    assert drop_stale_cache(tmp_path)  # no stamp yet: made from unknown sources
    assert not list(cache.glob("*.nb?")) and (cache / CACHE_STAMP).is_file()
    names = cached_files()
    assert not drop_stale_cache(tmp_path)  # the same sources: kept
    (tmp_path / "plain.py").write_text("x = 2\n")
    assert not drop_stale_cache(tmp_path)  # a module without kernels changed: kept
    assert sorted(p.name for p in cache.glob("*.nb?")) == sorted(names)
    (tmp_path / "kernels_a.py").write_text("from fpmpc.compiled import compiled\n# edited\n")
    assert drop_stale_cache(tmp_path)
    assert not list(cache.glob("*.nb?"))


def test_importing_fpmpc_stamps_its_cache_with_the_current_sources():
    """The check runs at import on fpmpc's own folder (where that folder can be written)."""
    import os
    from pathlib import Path

    import fpmpc.compiled
    from fpmpc.compiled import CACHE_STAMP, sources_digest

    package = Path(fpmpc.compiled.__file__).parent
    if not os.access(package, os.W_OK):
        pytest.skip("a read-only installation: numba caches elsewhere and nothing is stamped")
    assert (package / "__pycache__" / CACHE_STAMP).read_text() == sources_digest(package)


def test_within_the_margin_a_capsule_may_slide_past_an_obstacle_beside_its_end():
    """The half-plane within the margin of a standing obstacle is that of the directions in which
    the capsule gets closer: across the normal of the closest points of its axis and the core.
    An obstacle just above the front end of a capsule lying along x prohibits the upper half only,
    so the robot can slide on forward and slightly down. Read from the robot's centre, the
    obstacle lies up and ahead, and that half-plane also closes the directions just below straight
    ahead (a gap between two such obstacles, seen from inside it, had no direction left)."""
    radius = 0.3
    above = np.array([HALF_LENGTH, CAPSULE_RADIUS + radius + 0.5 * MARGIN])
    pose = np.array([[0.0, 0.0, -0.5 * math.pi, 0.0]])  # axis (theta_r + pi/2) along +x
    n = translational_notches(pose, above[None, None], above[None, None], np.array([radius]),
                              HALF_LENGTH, CAPSULE_RADIUS, MARGIN, INFLUENCE, PROHIBIT,
                              fixed=np.ones(1, dtype=bool))
    assert n.clearance[0, 0] < MARGIN
    np.testing.assert_allclose([n.lo[0, 0], n.hi[0, 0]], [0.0, math.pi], atol=1e-12)
    # a mover there keeps the half-plane read from the centre, which closes straight ahead
    mover = translational_notches(pose, above[None, None], above[None, None], np.array([radius]),
                                  HALF_LENGTH, CAPSULE_RADIUS, MARGIN, INFLUENCE, PROHIBIT)
    centre = math.atan2(above[1], above[0])
    np.testing.assert_allclose([mover.lo[0, 0], mover.hi[0, 0]],
                               [centre - 0.5 * math.pi, centre + 0.5 * math.pi], atol=1e-12)
    # the gap: a second obstacle as far below the rear end leaves the directions along the axis
    below = np.array([-HALF_LENGTH, -(CAPSULE_RADIUS + radius + 0.5 * MARGIN)])
    both = np.stack([above, below])[None]
    n = translational_notches(pose, both, both, np.full(2, radius), HALF_LENGTH, CAPSULE_RADIUS,
                              MARGIN, INFLUENCE, PROHIBIT, fixed=np.ones(2, dtype=bool))
    np.testing.assert_allclose([n.lo[0, 1], n.hi[0, 1]], [-math.pi, 0.0], atol=1e-12)
