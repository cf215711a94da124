"""Tests of the people's prediction (fpmpc.method.prediction) and of the guide planning against it."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import pytest

from fpmpc import ObservationError, ParameterError
from fpmpc.method.crowd import CrowdFPMPC, CrowdParams
from fpmpc.method.prediction import ConstantVelocity, Prediction
from fpmpc.method.spacetime import GuideParams, SpaceTimeGuide
from fpmpc.model.obstacles import Obstacles, Walls
from fpmpc.model.robot import RobotSpec

ROBOT = RobotSpec()
CAPSULE = (ROBOT.capsule_half_length, ROBOT.capsule_radius)
GOAL = np.array([10.0, 0.0])


def _people(positions: list[list[float]], velocities: list[list[float]]) -> Obstacles:
    return Obstacles(np.array(positions, dtype=float), np.array(velocities, dtype=float),
                     np.full(len(positions), 0.25))


def _guide(prediction: Prediction | None = None, **kw: float) -> SpaceTimeGuide:
    return SpaceTimeGuide(ROBOT.speed, CAPSULE, 0.05, 0.1, GuideParams(**kw), prediction)


class WalksAtTheRobot:
    """Every person walks at 1.3 m/s towards the origin's side (-x), whatever was observed."""

    name: ClassVar[str] = "walks_at_the_robot"

    def positions(self, obstacles: Obstacles, times: np.ndarray) -> np.ndarray:
        v = np.array([-1.3, 0.0])
        return obstacles.positions[None] + v[None, None] * times[:, None, None]


def test_constant_velocity_walks_on_from_where_each_person_is() -> None:
    people = _people([[1.0, 2.0], [0.0, -1.0]], [[0.5, 0.0], [0.0, -1.0]])
    times = np.array([0.0, 0.3, 2.0])
    out = ConstantVelocity().positions(people, times)
    assert out.shape == (3, 2, 2)
    np.testing.assert_array_equal(out[0], people.positions)
    np.testing.assert_allclose(out[2], [[2.0, 2.0], [0.0, -3.0]])


def test_the_default_is_constant_velocity_way_for_way() -> None:
    people = _people([[4.0, 0.3], [2.0, -3.0], [6.0, 2.0]], [[-1.3, 0.0], [0.0, 1.3], [-0.5, -0.8]])
    for kw in ({}, {"speed_spread": 0.3}):
        a = _guide(**kw).way(np.zeros(2), 0.3, GOAL, 0.2, people, Walls.empty())
        b = _guide(ConstantVelocity(), **kw).way(np.zeros(2), 0.3, GOAL, 0.2, people, Walls.empty())
        assert a is not None and b is not None
        np.testing.assert_array_equal(a.points, b.points)


def test_the_guide_plans_against_the_prediction_it_is_given() -> None:
    standing = _people([[4.0, 0.0]], [[0.0, 0.0]])  # observed standing on the way to the goal
    # at constant velocity the person stays where they are: the way goes round them late
    still = _guide().way(np.zeros(2), 0.0, GOAL, 0.2, standing, Walls.empty())
    told = _guide(WalksAtTheRobot()).way(np.zeros(2), 0.0, GOAL, 0.2, standing, Walls.empty())
    assert still is not None and told is not None and told.complete
    assert not np.array_equal(still.points, told.points)
    # told they walk at the robot, the way steps aside and keeps clear of where they are told to be
    assert np.abs(told.points[:, 1]).max() > 0.5
    axis = np.array([0.0, CAPSULE[0]])  # the capsule's axis at attitude 0: along world y
    least = np.inf
    for k in range(len(told.times) - 1):
        for s in np.linspace(0.0, 1.0, 13):
            c = told.points[k] + s * (told.points[k + 1] - told.points[k])
            t = told.times[k] + s * (told.times[k + 1] - told.times[k])
            person = WalksAtTheRobot().positions(standing, np.array([t]))[0, 0]
            u = np.clip((person - (c - axis)) @ (2 * axis) / (4 * axis @ axis), 0.0, 1.0)
            least = min(least, float(np.hypot(*(c - axis + u * 2 * axis - person))))
    assert least > 0.25 + CAPSULE[1] + 0.05 - 1e-9


class Broken:
    name: ClassVar[str] = "broken"

    def positions(self, obstacles: Obstacles, times: np.ndarray) -> np.ndarray:
        return np.full((times.shape[0], obstacles.count, 2), np.nan)


def test_a_prediction_without_positions_is_refused_by_name() -> None:
    with pytest.raises(ParameterError, match="prediction"):
        _guide(object())  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="prediction"):
        CrowdFPMPC(prediction="constant")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match=r"prediction: .*crowd\.guide is None"):
        CrowdFPMPC(crowd=CrowdParams(guide=None), prediction=ConstantVelocity())


def test_a_prediction_that_returns_nonsense_is_named_in_the_error() -> None:
    people = _people([[4.0, 0.0]], [[-1.3, 0.0]])
    with pytest.raises(ObservationError, match=r"prediction\.positions \(Broken\)"):
        _guide(Broken()).way(np.zeros(2), 0.0, GOAL, 0.2, people, Walls.empty())


class Single:
    """Constant velocity in single precision and Fortran order: accepted as float64."""

    name: ClassVar[str] = "single"

    def positions(self, obstacles: Obstacles, times: np.ndarray) -> np.ndarray:
        return np.asfortranarray(ConstantVelocity().positions(obstacles, times).astype(np.float32))


def test_a_prediction_in_another_float_type_or_layout_is_taken() -> None:
    people = _people([[4.0, 0.3], [2.0, -3.0]], [[-1.3, 0.0], [0.0, 1.3]])
    way = _guide(Single()).way(np.zeros(2), 0.0, GOAL, 0.2, people, Walls.empty())
    assert way is not None and way.complete


def test_the_crowd_method_hands_its_prediction_to_the_guide() -> None:
    p = WalksAtTheRobot()
    ctrl = CrowdFPMPC(prediction=p)
    assert ctrl._guide is not None and ctrl._guide.prediction is p
    assert isinstance(CrowdFPMPC()._guide.prediction, ConstantVelocity)  # type: ignore[union-attr]


def test_a_users_prediction_drives_a_closed_loop_as_docs_usage_shows() -> None:
    """docs/usage.md: a prediction written by a user, equal to constant velocity, gives the same run."""
    from fpmpc import scenario_from_dict, simulate
    from fpmpc.scenarios.generator import generate

    class MyPrediction:
        name = "mine"

        def positions(self, obstacles: Obstacles, times: np.ndarray) -> np.ndarray:
            return obstacles.positions[None] + obstacles.velocities[None] * times[:, None, None]

    mapping = generate("crossing", 1, 1)[0]
    scenario = scenario_from_dict(mapping, source=mapping["name"])
    controller = CrowdFPMPC(scenario.robot, scenario.controller, prediction=MyPrediction())
    mine = simulate(scenario, "crowd", controller=controller)
    shipped = simulate(scenario, "crowd")
    assert mine.outcome == shipped.outcome
    np.testing.assert_array_equal(mine.rows[:, :10], shipped.rows[:, :10])  # t, pose, inputs, clearance
