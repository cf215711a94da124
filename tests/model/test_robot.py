"""Tests of fpmpc.model.robot: exact kinematics, rollouts, the covering capsule and RobotSpec validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from fpmpc.errors import ParameterError
from fpmpc.model.geometry import point_segment_distance, rectangle_circle_distance
from fpmpc.model.robot import RobotSpec, body_velocity, rollout, smallest_covering_capsule, step

states = st.tuples(
    st.floats(-10.0, 10.0), st.floats(-10.0, 10.0), st.floats(-10.0, 10.0), st.floats(-10.0, 10.0)
).map(np.array)
rates = st.floats(-3.0, 3.0)


def _integrate(state, inputs, speed, dt):
    wr, wt = inputs

    def rhs(_t, x):
        psi = x[2] + x[3]
        return [speed * math.cos(psi), speed * math.sin(psi), wr, wt]

    sol = solve_ivp(rhs, (0.0, dt), np.asarray(state, dtype=float), method="DOP853",
                    rtol=1e-10, atol=1e-12)
    assert sol.success
    return sol.y[:, -1]


@settings(max_examples=60, deadline=None)
@given(states, rates, rates, st.floats(0.1, 2.0), st.floats(1e-3, 2.0))
@example(np.array([0.0, 0.0, 0.3, -0.2]), 0.0, 0.0, 1.0, 1.0)  # straight line
@example(np.array([1.0, 2.0, 0.3, -0.2]), 1.5, -1.5, 0.5, 1.3)  # omega_r + omega_t == 0 exactly
@example(np.array([1.0, 2.0, 0.3, -0.2]), 1.0, -1.0 + 1e-13, 0.5, 1.3)  # tiny net turn rate
@example(np.array([1.0, 2.0, 0.3, -0.2]), 1e-9, 2e-9, 0.5, 1.3)
@example(np.array([0.0, 0.0, 0.0, 0.0]), 3.0, 3.0, 1.0, 2.0)  # turns by 12 rad
def test_step_matches_ode_solution(state, wr, wt, speed, dt):
    got = step(state, np.array([wr, wt]), speed, dt)
    want = _integrate(state, (wr, wt), speed, dt)
    np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-8)


@settings(max_examples=40, deadline=None)
@given(states, rates, st.floats(0.1, 2.0), st.floats(1e-3, 2.0), st.floats(-1e-10, 1e-10))
def test_step_near_zero_net_turn_rate(state, wr, speed, dt, tiny):
    got = step(state, np.array([wr, -wr + tiny]), speed, dt)
    psi = state[2] + state[3]
    # with no net turning the robot goes straight at psi (the tiny rate moves it by < 1e-9 m)
    np.testing.assert_allclose(got[:2], state[:2] + speed * dt * np.array([math.cos(psi), math.sin(psi)]),
                               atol=1e-9)
    np.testing.assert_allclose(got[2:], [state[2] + wr * dt, state[3] + (-wr + tiny) * dt], atol=1e-12)


def test_step_broadcasts():
    x = np.zeros((3, 4))
    u = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, -1.0]])
    out = step(x, u, 1.0, np.array([1.0, math.pi, math.pi]))
    assert out.shape == (3, 4)
    np.testing.assert_allclose(out[0], [1.0, 0.0, 0.0, 0.0], atol=1e-12)
    # half a circle of radius 1/omega = 1: ends 2 m to the left, facing back
    np.testing.assert_allclose(out[1], [0.0, 2.0, math.pi, 0.0], atol=1e-12)
    np.testing.assert_allclose(out[2], [0.0, -2.0, 0.0, -math.pi], atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(states, st.lists(st.tuples(rates, rates), min_size=1, max_size=15), st.floats(0.1, 2.0),
       st.floats(0.01, 1.0))
def test_rollout_equals_repeated_step(state, inputs, speed, dt):
    u = np.array(inputs)
    traj = rollout(state, u[:, 0], u[:, 1], speed, dt)
    assert traj.shape == (len(inputs) + 1, 4)
    x = state.copy()
    np.testing.assert_array_equal(traj[0], state)
    for k in range(len(inputs)):
        x = step(x, u[k], speed, dt)
        np.testing.assert_allclose(traj[k + 1], x, rtol=0.0, atol=1e-10)


def test_rollout_matches_ode_over_several_intervals():
    x0 = np.array([0.5, -1.0, 0.2, 1.0])
    wr = np.array([0.3, -0.5, 1.2, 0.0])
    wt = np.array([-0.3, 0.1, 0.4, -2.0])
    traj = rollout(x0, wr, wt, 0.7, 0.35)
    x = x0
    for k in range(4):
        x = _integrate(x, (wr[k], wt[k]), 0.7, 0.35)
        np.testing.assert_allclose(traj[k + 1], x, atol=1e-8)


def test_body_velocity():
    v = body_velocity(np.array([0.0, 0.5 * math.pi]), 2.0)
    np.testing.assert_allclose(v, [[2.0, 0.0], [0.0, 2.0]], atol=1e-12)


# ----------------------------------------------------------------------------- covering capsule


def _capsule_area(a: float, r: float) -> float:
    return 4.0 * a * r + math.pi * r * r


def _admissible_a(width: float, depth: float, r: float) -> float:
    """Smallest half-length covering the rectangle with radius r (r >= depth/2)."""
    return max(0.5 * width - math.sqrt(max(r * r - 0.25 * depth * depth, 0.0)), 0.0)


def _assert_covers(width, depth, a, r):
    corners = np.array([[sx * 0.5 * width, sy * 0.5 * depth] for sx in (-1, 1) for sy in (-1, 1)])
    # the capsule's axis runs along the width
    d = point_segment_distance(corners, np.array([-a, 0.0]), np.array([a, 0.0]))
    assert np.all(d <= r + 1e-9)
    # the long sides too (the capsule is convex, but check the edge midpoints anyway)
    mids = np.array([[0.0, 0.5 * depth], [0.0, -0.5 * depth], [0.5 * width, 0.0]])
    assert np.all(point_segment_distance(mids, np.array([-a, 0.0]), np.array([a, 0.0])) <= r + 1e-9)


def test_smallest_covering_capsule_default_robot():
    a, r = smallest_covering_capsule(1.0, 0.4)
    assert a == pytest.approx(0.444, abs=1e-3)
    assert r == pytest.approx(0.208, abs=1e-3)
    _assert_covers(1.0, 0.4, a, r)
    best = _capsule_area(a, r)
    for rr in np.linspace(0.2, math.hypot(0.5, 0.2), 2001):
        assert best <= _capsule_area(_admissible_a(1.0, 0.4, rr), rr) + 1e-12
    # tight: the corners are on the capsule's boundary, so no smaller radius covers them with this a
    assert math.hypot(0.5 - a, 0.2) == pytest.approx(r, abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.05, 5.0), st.floats(0.05, 5.0))
def test_smallest_covering_capsule_contains_and_is_minimal(width, depth):
    a, r = smallest_covering_capsule(width, depth)
    assert a >= 0.0 and r >= 0.5 * depth - 1e-12
    _assert_covers(width, depth, a, r)
    best = _capsule_area(a, r)
    for rr in np.linspace(0.5 * depth, math.hypot(0.5 * width, 0.5 * depth), 501):
        assert best <= _capsule_area(_admissible_a(width, depth, rr), rr) * (1.0 + 1e-9)


# ----------------------------------------------------------------------------- RobotSpec


def test_robot_spec_default_capsule():
    spec = RobotSpec()
    a, r = smallest_covering_capsule(1.0, 0.4)
    assert spec.capsule_half_length == pytest.approx(a)
    assert spec.capsule_radius == pytest.approx(r)
    m = RobotSpec(capsule_margin=0.1)
    assert m.capsule_radius == pytest.approx(r + 0.1)
    assert m.capsule_half_length == pytest.approx(a)
    assert spec.half_width == 0.5 and spec.half_depth == 0.2
    np.testing.assert_allclose(spec.capsule_axis(np.array([0.0, 1.0])), [0.5 * math.pi, 1.0 + 0.5 * math.pi])


@pytest.mark.parametrize("field", ["width", "depth", "speed"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, -math.inf])
def test_robot_spec_rejects_bad_sizes(field, value):
    with pytest.raises(ParameterError, match=rf"robot\.{field}\b"):
        RobotSpec(**{field: value})


@pytest.mark.parametrize("value", [-0.01, math.nan, math.inf])
def test_robot_spec_rejects_bad_margin(value):
    with pytest.raises(ParameterError, match=r"robot\.capsule_margin"):
        RobotSpec(capsule_margin=value)


def test_robot_spec_rejects_capsule_not_containing_rectangle():
    with pytest.raises(ParameterError, match=r"robot\.capsule"):
        RobotSpec(capsule_half_length=0.1, capsule_radius=0.21)
    with pytest.raises(ParameterError, match=r"robot\.capsule"):
        RobotSpec(capsule_half_length=0.5, capsule_radius=0.19)  # thinner than the robot
    ok = RobotSpec(capsule_half_length=0.5, capsule_radius=0.2)  # exactly the rectangle's sides
    assert ok.capsule_radius == 0.2


def test_rectangle_clearance_shapes_and_values():
    spec = RobotSpec()
    centres = np.array([[2.0, 0.0], [0.0, 3.0], [0.0, 0.0], [5.0, 5.0]])
    radii = np.array([0.5, 0.25, 0.1, 0.0])
    one = spec.rectangle_clearance(np.array([0.0, 0.0, 0.0, 0.0]), centres, radii)
    assert one.shape == (4,)
    # attitude 0: body x (depth 0.4) along world x, body y (width 1.0) along world y
    np.testing.assert_allclose(one[:3], [2.0 - 0.2 - 0.5, 3.0 - 0.5 - 0.25, -0.2 - 0.1], atol=1e-12)
    states = np.array([[0.0, 0.0, 0.0, 0.3], [0.0, 0.0, 0.5 * math.pi, 0.0], [1.0, 1.0, 0.7, 0.0]])
    many = spec.rectangle_clearance(states, centres, radii)
    assert many.shape == (3, 4)
    np.testing.assert_allclose(many[0], one, atol=1e-12)  # theta_t does not move the body
    np.testing.assert_allclose(many[1, :2], [2.0 - 0.5 - 0.5, 3.0 - 0.2 - 0.25], atol=1e-12)
    for k in range(3):
        want = rectangle_circle_distance(states[k, :2], states[k, 2], 0.2, 0.5, centres, radii)
        np.testing.assert_allclose(many[k], want, atol=1e-12)
    assert spec.rectangle_clearance(states, np.zeros((0, 2)), np.zeros(0)).shape == (3, 0)
    batch = spec.rectangle_clearance(np.zeros((2, 5, 4)), centres, radii)
    assert batch.shape == (2, 5, 4)
