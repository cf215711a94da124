"""Tests of fpmpc.sim.motion: positions against hand-computed values, velocities against numerical
derivatives of the positions, waypoint stops and breakpoints, the weave's geometry, the stacked
evaluation of ObstacleMotion against the motions one by one, and input validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from fpmpc.errors import ParameterError
from fpmpc.model.obstacles import Obstacles
from fpmpc.sim.motion import (
    MOTION_TYPES,
    ConstantMotion,
    Motion,
    ObstacleMotion,
    WaypointsMotion,
    WeaveMotion,
)

coords = st.floats(-20.0, 20.0, allow_nan=False, allow_infinity=False)
vectors = st.tuples(coords, coords)
speeds = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)
velocities = st.tuples(speeds, speeds)
moving_velocities = velocities.filter(lambda v: math.hypot(*v) > 0.05)
amplitudes = st.floats(0.0, 3.0, allow_nan=False)
periods = st.floats(0.2, 30.0, allow_nan=False)
times = st.floats(0.0, 60.0, allow_nan=False)


@st.composite
def waypoint_rows(draw: st.DrawFn, min_rows: int = 1, max_rows: int = 7) -> list[list[float]]:
    """Rows [t, x, y] with t_0 = 0 and gaps of at least 0.05 s; some rows repeat the place (stops)."""
    n = draw(st.integers(min_rows, max_rows))
    t, rows = 0.0, [[0.0, *draw(vectors)]]
    for _ in range(n - 1):
        t += draw(st.floats(0.05, 10.0, allow_nan=False))
        place = list(rows[-1][1:]) if draw(st.booleans()) and draw(st.booleans()) else list(draw(vectors))
        rows.append([t, *place])
    return rows


constant_motions = st.builds(ConstantMotion, vectors, velocities)
waypoint_motions = st.builds(WaypointsMotion, waypoint_rows())
weave_motions = st.builds(WeaveMotion, vectors, moving_velocities, amplitudes, periods)
any_motion = st.one_of(constant_motions, waypoint_motions, weave_motions)


def central_difference(motion: Motion, t: float, h: float) -> np.ndarray:
    return (motion.position(t + h) - motion.position(t - h)) / (2.0 * h)


# --- ConstantMotion -------------------------------------------------------------------------------


def test_constant_positions_and_velocities_by_hand() -> None:
    m = ConstantMotion([1.0, 2.0], [0.5, -1.0])
    assert_allclose(m.position(0.0), [1.0, 2.0])
    assert_allclose(m.position(2.0), [2.0, 0.0])
    assert_allclose(m.position(np.array([0.0, 1.0, 4.0])), [[1.0, 2.0], [1.5, 1.0], [3.0, -2.0]])
    assert_allclose(m.velocity(3.0), [0.5, -1.0])
    assert m.velocity(np.array([0.0, 1.0, 4.0])).shape == (3, 2)
    assert_allclose(m.velocity(np.array([0.0, 1.0, 4.0])), [[0.5, -1.0]] * 3)
    assert m.to_dict() == {"type": "constant"}


@given(vectors, velocities, st.floats(1e-3, 60.0))
def test_constant_velocity_is_the_derivative(
    p0: tuple[float, float], v: tuple[float, float], t: float
) -> None:
    m = ConstantMotion(p0, v)
    assert_allclose(m.velocity(t), central_difference(m, t, 1e-4), atol=1e-6)


# --- WaypointsMotion ------------------------------------------------------------------------------

# Moves +x at 2 m/s for 2 s, stops 1 s at (4, 0), moves -y at 1 m/s for 2 s, then stays at (4, -2).
STOP_AND_GO = [[0.0, 0.0, 0.0], [2.0, 4.0, 0.0], [3.0, 4.0, 0.0], [5.0, 4.0, -2.0]]


def test_waypoints_positions_by_hand() -> None:
    m = WaypointsMotion(STOP_AND_GO)
    t = np.array([0.0, 1.0, 2.0, 2.5, 3.0, 4.0, 5.0, 10.0])
    expected = [[0, 0], [2, 0], [4, 0], [4, 0], [4, 0], [4, -1], [4, -2], [4, -2]]
    assert_allclose(m.position(t), expected)
    assert_allclose(m.position(1.5), [3.0, 0.0])


def test_waypoints_velocities_by_hand() -> None:
    m = WaypointsMotion(STOP_AND_GO)
    t = np.array([0.0, 1.0, 2.0, 2.5, 3.0, 4.0, 5.0, 10.0])
    expected = [[2, 0], [2, 0], [0, 0], [0, 0], [0, -1], [0, -1], [0, 0], [0, 0]]
    assert_allclose(m.velocity(t), expected)


def test_waypoints_stop_between_two_equal_points() -> None:
    m = WaypointsMotion(STOP_AND_GO)
    inside = np.linspace(2.0, 3.0, 11)[:-1]  # [2, 3): the stop segment
    assert_array_equal(m.velocity(inside), np.zeros((10, 2)))
    assert_allclose(m.position(inside), np.tile([4.0, 0.0], (10, 1)))


def test_waypoints_static_after_the_last_point() -> None:
    m = WaypointsMotion(STOP_AND_GO)
    later = np.array([5.0, 5.0 + 1e-9, 7.0, 1e4])
    assert_allclose(m.position(later), np.tile([4.0, -2.0], (4, 1)))
    assert_array_equal(m.velocity(later), np.zeros((4, 2)))
    assert m.duration == 5.0


def test_waypoints_velocity_is_right_continuous_at_a_breakpoint() -> None:
    m = WaypointsMotion([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [3.0, 1.0, 4.0]])
    assert_allclose(m.velocity(1.0), [0.0, 2.0])  # the segment starting at t = 1
    assert_allclose(m.velocity(1.0 - 1e-9), [1.0, 0.0])  # the one ending there
    assert_allclose(m.velocity(1.0 + 1e-9), [0.0, 2.0])
    assert_allclose(m.velocity(0.0), [1.0, 0.0])
    assert_allclose(m.velocity(3.0), [0.0, 0.0])  # the last point: at rest from then on
    assert_allclose(m.velocity(3.0 - 1e-9), [0.0, 2.0])
    # The position is continuous there.
    assert_allclose(m.position(1.0 - 1e-9), m.position(1.0), atol=1e-8)


def test_waypoints_single_point_is_static() -> None:
    m = WaypointsMotion([[0.0, 3.0, -1.0]])
    t = np.array([0.0, 0.5, 100.0])
    assert_allclose(m.position(t), np.tile([3.0, -1.0], (3, 1)))
    assert_array_equal(m.velocity(t), np.zeros((3, 2)))
    assert m.position(2.0).shape == (2,)
    assert m.velocity(2.0).shape == (2,)


def test_waypoints_to_dict() -> None:
    d = WaypointsMotion(np.array(STOP_AND_GO)).to_dict()
    assert d == {"type": "waypoints", "points": STOP_AND_GO}
    assert all(type(x) is float for row in d["points"] for x in row)
    assert WaypointsMotion(d["points"]) == WaypointsMotion(STOP_AND_GO)


@given(waypoint_rows(min_rows=2), st.floats(0.0, 1.2))
def test_waypoints_velocity_is_the_derivative_away_from_breakpoints(
    rows: list[list[float]], u: float
) -> None:
    m = WaypointsMotion(rows)
    h = 1e-6
    t = u * rows[-1][0] + 1e-3
    assume(min(abs(t - r[0]) for r in rows) > 10 * h)
    assert_allclose(m.velocity(t), central_difference(m, t, h), atol=1e-5)


@given(waypoint_rows())
def test_waypoints_pass_through_their_points(rows: list[list[float]]) -> None:
    m = WaypointsMotion(rows)
    pts = np.array(rows)
    assert_allclose(m.position(pts[:, 0]), pts[:, 1:], atol=1e-12)


# --- WeaveMotion ----------------------------------------------------------------------------------


def test_weave_positions_and_velocities_by_hand() -> None:
    # |v| = 5, n = (-4, 3) / 5, A = 0.5 -> n A = (-0.4, 0.3); w = 2 pi / 2 = pi.
    m = WeaveMotion([1.0, 1.0], [3.0, 4.0], amplitude=0.5, period=2.0)
    assert_allclose(m.position(0.0), [1.0, 1.0])
    assert_allclose(m.position(0.5), [1.0 + 1.5 - 0.4, 1.0 + 2.0 + 0.3])  # sin = 1
    assert_allclose(m.position(1.0), [4.0, 5.0], atol=1e-12)  # sin = 0
    assert_allclose(m.position(1.5), [1.0 + 4.5 + 0.4, 1.0 + 6.0 - 0.3])  # sin = -1
    assert_allclose(m.velocity(0.0), [3.0 - 0.4 * math.pi, 4.0 + 0.3 * math.pi])  # cos = 1
    assert_allclose(m.velocity(0.5), [3.0, 4.0], atol=1e-12)  # cos = 0
    assert_allclose(m.velocity(1.0), [3.0 + 0.4 * math.pi, 4.0 - 0.3 * math.pi])  # cos = -1
    assert m.position(np.array([0.0, 0.5])).shape == (2, 2)
    assert_allclose(m.normal, [-0.8, 0.6])
    assert m.to_dict() == {"type": "weave", "amplitude": 0.5, "period": 2.0}


def test_weave_of_zero_amplitude_is_constant() -> None:
    t = np.linspace(0.0, 10.0, 7)
    w = WeaveMotion([1.0, -2.0], [0.3, 0.1], amplitude=0.0, period=3.0)
    c = ConstantMotion([1.0, -2.0], [0.3, 0.1])
    assert_allclose(w.position(t), c.position(t))
    assert_allclose(w.velocity(t), c.velocity(t))


@given(vectors, moving_velocities, amplitudes, periods, times)
def test_weave_displacement_is_across_v_with_the_amplitude(
    p0: tuple[float, float], v: tuple[float, float], a: float, period: float, t: float
) -> None:
    m = WeaveMotion(p0, v, a, period)
    d = m.position(t) - (np.array(p0) + np.array(v) * t)
    speed = math.hypot(*v)
    s = math.sin(2.0 * math.pi * t / period)
    assert abs(float(d @ np.array(v))) / speed <= 1e-9 * (1.0 + speed * t)  # perpendicular to v
    assert math.isclose(float(np.hypot(*d)), a * abs(s), abs_tol=1e-9 * (1.0 + speed * t))
    # +90 degrees: the displacement is on the left of v while sin > 0.
    cross = v[0] * d[1] - v[1] * d[0]
    assert cross * s >= -1e-9 * (1.0 + speed * t)


@given(vectors, moving_velocities, amplitudes, periods)
def test_weave_peak_displacement_is_the_amplitude(
    p0: tuple[float, float], v: tuple[float, float], a: float, period: float
) -> None:
    m = WeaveMotion(p0, v, a, period)
    t = np.linspace(0.0, period, 4001)
    d = m.position(t) - (np.array(p0) + np.outer(t, v))
    assert_allclose(np.hypot(d[:, 0], d[:, 1]).max(), a, atol=1e-6 * (1.0 + a))


@given(vectors, moving_velocities, amplitudes, periods, st.floats(1e-3, 60.0))
def test_weave_velocity_is_the_derivative(
    p0: tuple[float, float], v: tuple[float, float], a: float, period: float, t: float
) -> None:
    m = WeaveMotion(p0, v, a, period)
    assert_allclose(m.velocity(t), central_difference(m, t, 1e-5), rtol=1e-6, atol=1e-4)


# --- ObstacleMotion -------------------------------------------------------------------------------


def stacked(motions: list[Motion], t: float | np.ndarray, method: str) -> np.ndarray:
    return np.stack([getattr(m, method)(t) for m in motions], axis=-2)


MIX = [
    ConstantMotion([1.0, 2.0], [0.5, -1.0]),
    WaypointsMotion(STOP_AND_GO),
    WeaveMotion([1.0, 1.0], [3.0, 4.0], 0.5, 2.0),
    WaypointsMotion([[0.0, -3.0, 3.0]]),
    ConstantMotion([0.0, 0.0], [0.0, 0.0]),
    WeaveMotion([-2.0, 0.0], [0.0, -0.7], 1.5, 5.0),
]


@pytest.mark.parametrize("t", [0.0, 1.0, 2.0, 2.5, 4.2, 5.0, 11.0])
def test_obstacle_motion_of_a_mix_equals_each_motion_at_a_float(t: float) -> None:
    om = ObstacleMotion(MIX)
    assert om.positions(t).shape == (len(MIX), 2)
    assert om.velocities(t).shape == (len(MIX), 2)
    assert_allclose(om.positions(t), stacked(MIX, t, "position"), rtol=1e-12, atol=1e-12)
    assert_allclose(om.velocities(t), stacked(MIX, t, "velocity"), rtol=1e-12, atol=1e-12)


def test_obstacle_motion_of_a_mix_equals_each_motion_at_many_times() -> None:
    om = ObstacleMotion(MIX)
    t = np.array([0.0, 0.3, 2.0, 3.0, 4.9, 5.0, 20.0])
    assert om.positions(t).shape == (7, len(MIX), 2)
    assert om.velocities(t).shape == (7, len(MIX), 2)
    assert_allclose(om.positions(t), stacked(MIX, t, "position"), rtol=1e-12, atol=1e-12)
    assert_allclose(om.velocities(t), stacked(MIX, t, "velocity"), rtol=1e-12, atol=1e-12)
    # Row m of the array answer is the float answer at t[m].
    for k, tk in enumerate(t):
        assert_allclose(om.positions(t)[k], om.positions(float(tk)), rtol=1e-12, atol=1e-12)
        assert_allclose(om.velocities(t)[k], om.velocities(float(tk)), rtol=1e-12, atol=1e-12)


@given(st.lists(any_motion, min_size=1, max_size=12), st.lists(times, min_size=1, max_size=20))
def test_obstacle_motion_equals_each_motion(motions: list[Motion], ts: list[float]) -> None:
    om = ObstacleMotion(motions)
    t = np.array(ts)
    assert_allclose(om.positions(t), stacked(motions, t, "position"), rtol=1e-12, atol=1e-12)
    assert_allclose(om.velocities(t), stacked(motions, t, "velocity"), rtol=1e-12, atol=1e-12)
    assert_allclose(om.positions(ts[0]), stacked(motions, ts[0], "position"), rtol=1e-12, atol=1e-12)
    assert_allclose(om.velocities(ts[0]), stacked(motions, ts[0], "velocity"), rtol=1e-12, atol=1e-12)


def test_obstacle_motion_properties() -> None:
    om = ObstacleMotion(MIX)
    assert om.count == 6
    assert om.kinds == ("constant", "waypoints", "weave", "waypoints", "constant", "weave")
    assert not om.is_constant
    assert om.motions == tuple(MIX)
    assert ObstacleMotion([MIX[0], MIX[4]]).is_constant
    assert not ObstacleMotion([MIX[0], MIX[3]]).is_constant
    assert ObstacleMotion([]).is_constant
    assert {k: cls.kind for k, cls in MOTION_TYPES.items()} == {
        k: k for k in ("constant", "waypoints", "weave")
    }


def test_obstacle_motion_with_no_obstacles() -> None:
    for om in (ObstacleMotion([]), ObstacleMotion.constant(np.zeros((0, 2)), np.zeros((0, 2)))):
        assert om.count == 0
        assert om.kinds == ()
        assert om.positions(1.0).shape == (0, 2)
        assert om.velocities(1.0).shape == (0, 2)
        assert om.positions(np.linspace(0.0, 1.0, 5)).shape == (5, 0, 2)
        assert om.velocities(np.linspace(0.0, 1.0, 5)).shape == (5, 0, 2)


def test_obstacle_motion_constant_matches_obstacles_at() -> None:
    rng = np.random.default_rng(3)
    p, v = rng.normal(size=(9, 2)), rng.normal(size=(9, 2))
    om = ObstacleMotion.constant(p, v)
    assert om.is_constant and om.count == 9
    obst = Obstacles.from_arrays(p, v, np.full(9, 0.3))
    t = np.array([0.0, 0.05, 1.0, 7.5])
    assert_allclose(om.positions(t), obst.at(t), rtol=1e-12, atol=1e-12)
    assert_allclose(om.positions(2.5), obst.at(2.5), rtol=1e-12, atol=1e-12)
    assert_allclose(om.velocities(t), np.broadcast_to(v, (4, 9, 2)))


def test_obstacle_motion_results_are_fresh_arrays() -> None:
    om = ObstacleMotion(MIX)
    p, v = om.positions(1.0), om.velocities(1.0)
    p[:] = 99.0
    v[:] = 99.0
    assert_allclose(om.positions(1.0), stacked(MIX, 1.0, "position"))
    assert_allclose(om.velocities(1.0), stacked(MIX, 1.0, "velocity"))
    for m in MIX:
        m.velocity(1.0)[:] = 99.0  # writable and not the stored data
    assert_allclose(om.velocities(1.0), stacked(MIX, 1.0, "velocity"))
    assert not np.any(stacked(MIX, 1.0, "velocity") == 99.0)


# --- Stored data ----------------------------------------------------------------------------------


def test_inputs_are_copied_and_read_only() -> None:
    p, v, pts = np.array([1.0, 2.0]), np.array([0.5, 0.0]), np.array(STOP_AND_GO)
    c, w, wp = ConstantMotion(p, v), WeaveMotion(p, v, 1.0, 2.0), WaypointsMotion(pts)
    p[:], v[:], pts[:] = 7.0, 7.0, 7.0
    assert_array_equal(c.p0, [1.0, 2.0])
    assert_array_equal(w.v, [0.5, 0.0])
    assert_array_equal(wp.points, STOP_AND_GO)
    for arr in (c.p0, c.v, w.p0, w.v, wp.points):
        assert arr.dtype == np.float64
        with pytest.raises(ValueError):
            arr[0] = 1.0
    assert ConstantMotion([1, 2], [0, 0]).p0.dtype == np.float64
    assert type(WeaveMotion([0, 0], [1, 0], 1, 2).to_dict()["period"]) is float


def test_equality_and_hash() -> None:
    a = WeaveMotion([1.0, 1.0], [3.0, 4.0], 0.5, 2.0)
    assert a == WeaveMotion([1, 1], [3, 4], 0.5, 2)
    assert hash(a) == hash(WeaveMotion([1, 1], [3, 4], 0.5, 2))
    assert a != WeaveMotion([1.0, 1.0], [3.0, 4.0], 0.5, 2.5)
    assert ConstantMotion([0, 0], [1, 0]) != WeaveMotion([0, 0], [1, 0], 0.0, 1.0)
    assert WaypointsMotion(STOP_AND_GO) == WaypointsMotion(STOP_AND_GO)
    assert len({ConstantMotion([0, 0], [1, 0]), ConstantMotion([0.0, 0.0], [1.0, 0.0])}) == 1
    assert ObstacleMotion(MIX) == ObstacleMotion(list(MIX))


# --- Validation -----------------------------------------------------------------------------------

INVALID = [
    (lambda: ConstantMotion([0.0, 0.0, 0.0], [0.0, 0.0]), "motion.position"),
    (lambda: ConstantMotion([math.nan, 0.0], [0.0, 0.0]), "motion.position"),
    (lambda: ConstantMotion([0.0, 0.0], [math.inf, 0.0]), "motion.velocity"),
    (lambda: ConstantMotion([0.0, 0.0], ["a", "b"]), "motion.velocity"),
    (lambda: ConstantMotion([0.0, 0.0], 1.0), "motion.velocity"),
    (lambda: WaypointsMotion([0.0, 1.0, 2.0]), "motion.points"),
    (lambda: WaypointsMotion([[0.0, 1.0], [1.0, 2.0]]), "motion.points"),
    (lambda: WaypointsMotion(np.zeros((0, 3))), "motion.points"),
    (lambda: WaypointsMotion([[0.0, 1.0, 2.0], [1.0, math.nan, 2.0]]), "motion.points"),
    (lambda: WaypointsMotion([[0.0, 1.0, 2.0], [math.inf, 1.0, 2.0]]), "motion.points"),
    (lambda: WaypointsMotion([[0.5, 1.0, 2.0], [1.0, 1.0, 2.0]]), "motion.points"),
    (lambda: WaypointsMotion([[0.0, 1.0, 2.0], [1.0, 1.0, 2.0], [1.0, 3.0, 2.0]]), "motion.points"),
    (lambda: WaypointsMotion([[0.0, 0, 0], [1.5, 0, 0], [1.0, 0, 0]]), "motion.points"),
    (lambda: WaypointsMotion([["x", 0, 0]]), "motion.points"),
    (lambda: WeaveMotion([0.0, 0.0], [0.0, 0.0], 1.0, 2.0), "motion.velocity"),
    (lambda: WeaveMotion([0.0, 0.0], [1.0], 1.0, 2.0), "motion.velocity"),
    (lambda: WeaveMotion([0.0, math.nan], [1.0, 0.0], 1.0, 2.0), "motion.position"),
    (lambda: WeaveMotion([0.0, 0.0], [1.0, 0.0], -0.1, 2.0), "motion.amplitude"),
    (lambda: WeaveMotion([0.0, 0.0], [1.0, 0.0], math.nan, 2.0), "motion.amplitude"),
    (lambda: WeaveMotion([0.0, 0.0], [1.0, 0.0], True, 2.0), "motion.amplitude"),
    (lambda: WeaveMotion([0.0, 0.0], [1.0, 0.0], 1.0, 0.0), "motion.period"),
    (lambda: WeaveMotion([0.0, 0.0], [1.0, 0.0], 1.0, -1.0), "motion.period"),
    (lambda: WeaveMotion([0.0, 0.0], [1.0, 0.0], 1.0, math.inf), "motion.period"),
    (lambda: WeaveMotion([0.0, 0.0], [1.0, 0.0], 1.0, "slow"), "motion.period"),
    (lambda: ObstacleMotion([MIX[0], "constant"]), "motions[1]"),
    (lambda: ObstacleMotion.constant(np.zeros((3, 3)), np.zeros((3, 3))), "motion.positions"),
    (lambda: ObstacleMotion.constant(np.zeros((3, 2)), np.zeros((2, 2))), "motion.velocities"),
    (lambda: ObstacleMotion.constant(np.zeros((1, 2)), [[math.nan, 0.0]]), "motion.velocity"),
    (lambda: ConstantMotion([0, 0], [1, 0]).position(-1.0), "t"),
    (lambda: WaypointsMotion(STOP_AND_GO).velocity(np.array([0.0, math.nan])), "t"),
    (lambda: WeaveMotion([0, 0], [1, 0], 1.0, 2.0).position(math.inf), "t"),
    (lambda: ObstacleMotion(MIX).positions(np.zeros((2, 3))), "t"),
    (lambda: ObstacleMotion(MIX).velocities(np.array([1.0, -0.5])), "t"),
]


@pytest.mark.parametrize(("build", "name"), INVALID)
def test_invalid_input_raises_naming_the_field(build, name: str) -> None:
    with pytest.raises(ParameterError) as info:
        build()
    assert str(info.value).startswith(f"{name}: ")


def test_error_messages() -> None:
    increasing = r"^motion\.points: times must be strictly increasing \(row 2: 1\.0 after 1\.5\)$"
    with pytest.raises(ParameterError, match=increasing):
        WaypointsMotion([[0.0, 0, 0], [1.5, 0, 0], [1.0, 0, 0]])
    with pytest.raises(ParameterError, match=r"^motion\.period: must be > 0 s \(got -1\.0\)$"):
        WeaveMotion([0.0, 0.0], [1.0, 0.0], 1.0, -1.0)
    with pytest.raises(ParameterError, match=r"^motion\.velocity: a weave needs a non-zero velocity$"):
        WeaveMotion([0.0, 0.0], [0.0, 0.0], 1.0, 2.0)
    with pytest.raises(ParameterError, match=r"^motion\.points: the first time must be 0 s \(got 0\.5\)$"):
        WaypointsMotion([[0.5, 1.0, 2.0]])
