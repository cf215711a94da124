"""Walls: exact rectangle-segment distance, what the controller sees of them, closed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fpmpc.method.walls import WALL_ATTITUDE_SAMPLES, clip_to_disc
from fpmpc.model.geometry import point_segment_distance, rectangle_segment_distance, segment_segment_distance
from fpmpc.model.robot import RobotSpec
from fpmpc.scenarios.scenario import scenario_from_dict
from fpmpc.sim.simulate import Outcome, simulate
from oracles import blocked_attitude_intervals

coord = st.floats(-3.0, 3.0)


def _rectangle_points(centre, theta, hx, hy, n=60):
    """Dense samples of the rectangle (boundary and interior)."""
    u = np.linspace(-1.0, 1.0, n)
    bx, by = np.meshgrid(u * hx, u * hy)
    c, s = math.cos(theta), math.sin(theta)
    return np.stack([centre[0] + c * bx - s * by, centre[1] + s * bx + c * by], axis=-1).reshape(-1, 2)


@settings(max_examples=60, deadline=None)
@given(coord, coord, st.floats(-math.pi, math.pi), coord, coord, coord, coord)
def test_rectangle_segment_distance_matches_dense_sampling(cx, cy, th, ax, ay, bx, by):
    hx, hy = 0.2, 0.5
    d = float(rectangle_segment_distance([cx, cy], th, hx, hy, [ax, ay], [bx, by]))
    pts = _rectangle_points((cx, cy), th, hx, hy)
    sampled = float(np.min(point_segment_distance(pts, [ax, ay], [bx, by])))
    assert d <= sampled + 1e-9  # never more than the true distance ...
    cell = 2.0 * math.hypot(hx, hy) / 59  # ... and within a sample spacing of it
    assert sampled - d <= cell
    if sampled > cell:
        assert d > 0.0


def test_rectangle_segment_distance_zero_inside_and_crossing():
    assert rectangle_segment_distance([0, 0], 0.0, 0.2, 0.5, [0.0, -0.1], [0.0, 0.1]) == 0.0  # inside
    assert rectangle_segment_distance([0, 0], 0.0, 0.2, 0.5, [-1.0, 0.0], [1.0, 0.0]) == 0.0  # through
    assert rectangle_segment_distance([0, 0], 0.0, 0.2, 0.5, [1.0, -3.0], [1.0, 3.0]) == pytest.approx(0.8)
    assert rectangle_segment_distance([0, 0], 0.5 * math.pi, 0.2, 0.5, [1.0, -3.0], [1.0, 3.0]) \
        == pytest.approx(0.5)


def test_clip_to_disc_keeps_the_part_within_the_radius():
    a, b = np.array([[-10.0, 1.0]]), np.array([[10.0, 1.0]])
    lo, hi = clip_to_disc(a, b, np.array([[0.0, 0.0], [0.0, 5.0]]), 2.0)
    half = math.sqrt(3.0)
    np.testing.assert_allclose(lo[0, 0], [-half, 1.0])
    np.testing.assert_allclose(hi[0, 0], [half, 1.0])
    # the wall does not reach the second disc: its nearest point remains, at more than the radius
    np.testing.assert_allclose(lo[1, 0], [0.0, 1.0])
    np.testing.assert_allclose(hi[1, 0], [0.0, 1.0])


def test_blocked_attitudes_match_a_fine_brute_force():
    robot = RobotSpec()
    a, r = robot.capsule_half_length, robot.capsule_radius
    starts, ends, radii = np.array([[-5.0, 0.55]]), np.array([[5.0, 0.55]]), np.array([0.1])
    pose = np.array([[0.0, 0.0, 0.0, 0.0]])
    ((lows, highs),) = blocked_attitude_intervals(pose, starts, ends, radii, a, r, 0.05)
    assert lows  # a wall 0.55 m away blocks the attitudes that point the capsule's axis at it
    fine = np.linspace(0.0, math.pi, 3601)[:-1]
    e = np.stack([np.cos(fine + 0.5 * math.pi), np.sin(fine + 0.5 * math.pi)], axis=-1) * a
    dist = segment_segment_distance(-e, e, starts[0], ends[0])
    truly = dist <= r + radii[0] + 0.05

    def in_intervals(theta):
        return any(lo <= t <= hi for lo, hi in zip(lows, highs, strict=True)
                   for t in (theta, theta - math.pi, theta + math.pi))

    cell = math.pi / WALL_ATTITUDE_SAMPLES
    for theta, blocked in zip(fine, truly, strict=True):
        if blocked:
            assert in_intervals(theta), theta  # conservative: every truly blocked attitude is blocked
        elif min(abs(theta - x) for x in fine[truly]) > 2.0 * cell:
            assert not in_intervals(theta), theta  # and not more than two cells too much


def _corridor(obstacles=(), half_width=1.4, length=12.0, controller=None):
    return scenario_from_dict({
        "name": "aisle", "start": {"position": [0.0, 0.0]}, "goal": {"position": [length, 0.0]},
        "walls": [{"from": [-1.0, half_width], "to": [length + 1.0, half_width], "thickness": 0.2},
                  {"from": [-1.0, -half_width], "to": [length + 1.0, -half_width], "thickness": 0.2}],
        "obstacles": list(obstacles), "duration": 60.0, "controller": controller or {},
    })


def test_proposed_drives_down_an_empty_aisle():
    traj = simulate(_corridor(), "proposed")
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.0


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "the robot never waits (no fallback period): it backs out of the aisle ahead of the person, "
    "round the walls' end at x = -1 m, and drives along the outside of the wall until the 60 s "
    "timeout, 1.8 m beside a goal it cannot reach from there"))
def test_proposed_passes_a_person_in_the_aisle_without_touching_a_wall():
    # The person's swept capsule closes every forward direction that the walls leave open, so the
    # robot has to wait for it: with the brake fallback it does, and then drives on.
    person = {"position": [8.0, 0.2], "velocity": [-0.4, 0.0], "radius": 0.3}
    traj = simulate(_corridor([person], controller={"fallback": "brake"}), "proposed")
    assert traj.min_clearance > 0.0
    assert np.all(np.abs(traj.column("Y")) < 1.4 - 0.1)  # in the aisle all along
    assert traj.outcome is Outcome.REACHED_GOAL


def test_a_diagonal_wall_is_avoided_like_an_obstacle():
    sc = scenario_from_dict({
        "name": "slanted", "start": {"position": [0.0, 0.0]}, "goal": {"position": [10.0, 0.0]},
        "walls": [{"from": [5.0, -2.0], "to": [5.5, 1.5], "thickness": 0.3}], "duration": 60.0,
    })
    traj = simulate(sc, "proposed")
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.0
