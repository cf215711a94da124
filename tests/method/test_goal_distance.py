"""Tests of the distance to the goal round the walls (fpmpc.method.goal_distance)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fpmpc import ParameterError
from fpmpc.method.goal_distance import STEPS, GoalDistance, GoalDistanceParams, grid_distances
from fpmpc.method.spacetime import GuideParams, SpaceTimeGuide
from fpmpc.model.obstacles import Obstacles, Walls
from fpmpc.model.robot import RobotSpec

GOAL = np.array([10.0, 0.0])
FAR_WALL = Walls.from_arrays([[40.0, 40.0]], [[41.0, 40.0]], [0.1])  # nowhere near


def test_without_walls_it_is_the_straight_line_exactly() -> None:
    pts = np.array([[0.0, 0.0], [3.0, -4.0], [10.0, 0.0]])
    d = GoalDistance(0.2, 3.0)(pts, GOAL, Walls.empty(), np.zeros(2))
    np.testing.assert_array_equal(d, np.hypot(*(pts - GOAL).T))


def test_in_the_open_it_is_within_three_percent_of_the_straight_line_in_every_direction() -> None:
    angles = np.linspace(0.0, 2 * math.pi, 73)
    pts = 8.0 * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    d = GoalDistance(0.2, 9.0)(pts, np.zeros(2), FAR_WALL, np.zeros(2))
    assert np.all(d >= 8.0 - 0.1) and np.all(d <= 8.0 * 1.03 + 0.1)


def test_a_wall_between_robot_and_goal_is_gone_round() -> None:
    # a wall across the straight line, from y = -3 to y = 3 at x = 5: round its nearer end
    wall = Walls.from_arrays([[5.0, -3.0]], [[5.0, 3.0]], [0.1])
    d = float(GoalDistance(0.25, 3.0)(np.zeros((1, 2)), GOAL, wall, np.zeros(2))[0])
    round_it = 2 * math.hypot(5.0, 3.0 + 0.05 + 0.25)
    assert round_it - 0.2 <= d <= 1.03 * round_it + 0.2


def test_the_far_side_of_a_wall_is_further_than_the_aisle_that_leads_on() -> None:
    # an aisle along x between walls at y = +-1.5, open at both ends; the goal straight ahead.
    # Just outside the aisle's wall is nearer the goal in a straight line than the aisle's
    # start, but further the way round.
    walls = Walls.from_arrays([[0.0, 1.5], [0.0, -1.5]], [[20.0, 1.5], [20.0, -1.5]], [0.1, 0.1])
    goal = np.array([18.0, 0.0])
    inside, outside = np.array([[2.0, 0.0]]), np.array([[4.0, 2.0]])
    g = GoalDistance(0.25, 3.0)
    assert g(outside, goal, walls, np.zeros(2)) > g(inside, goal, walls, np.zeros(2)) + 1.0
    assert math.dist(outside[0], goal) < math.dist(inside[0], goal)


def test_a_goal_walled_in_still_has_a_finite_distance() -> None:
    box = Walls.from_arrays([[8, -1], [12, -1], [12, 1], [8, 1]], [[12, -1], [12, 1], [8, 1], [8, -1]],
                            [0.1] * 4)
    d = GoalDistance(0.25, 3.0)(np.zeros((1, 2)), GOAL, box, np.zeros(2))
    assert np.isfinite(d).all() and d[0] > 10.0


def test_the_grid_is_rebuilt_when_the_robot_leaves_it() -> None:
    g = GoalDistance(0.2, 2.0)
    g(np.zeros((1, 2)), GOAL, FAR_WALL, np.zeros(2))
    far = np.array([-30.0, -30.0])
    d = g(far[None], GOAL, FAR_WALL, far)
    assert abs(float(d[0]) - math.dist(far, GOAL)) <= 0.03 * math.dist(far, GOAL) + 0.1


def test_grid_distances_cost_walls_by_their_factor() -> None:
    blocked = np.zeros((1, 11), dtype=bool)
    blocked[0, 5] = True
    d = grid_distances(blocked, STEPS, 0, 0, 1.0, 10.0)
    # 4 free steps, then into and out of the blocked cell (each half free, half wall), then 4
    assert d[0, 10] == pytest.approx(4.0 + 2 * 5.5 + 4.0)


@pytest.mark.parametrize(("field", "value"), [("cell", 0.0), ("pad", -1.0), ("wall_factor", 0.5),
                                              ("cell", math.nan)])
def test_bad_parameters_name_the_field(field: str, value: float) -> None:
    with pytest.raises(ParameterError, match=rf"goal_distance\.{field}"):
        GoalDistanceParams(**{field: value})


def test_the_guide_heads_round_a_wall_rather_than_against_it() -> None:
    # a wall across the way to the goal, ending 3 m to the robot's left: in a straight line the
    # cells nearest the goal are those against the wall; the way round leads to the wall's end
    robot = RobotSpec()
    guide = SpaceTimeGuide(robot.speed, (robot.capsule_half_length, robot.capsule_radius), 0.05, 0.1,
                           GuideParams())
    wall = Walls.from_arrays([[1.5, -10.0]], [[1.5, 3.0]], [0.1])
    nobody = Obstacles(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))
    way = guide.way(np.zeros(2), 0.0, GOAL, 0.2, nobody, wall)
    assert way is not None and way.complete
    assert way.points[-1, 1] > 1.5  # towards the wall's end at y = 3
    assert np.all(way.points[:, 0] < 1.5 - 0.05 - robot.capsule_radius)  # and never through it
