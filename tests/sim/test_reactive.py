"""Tests of reactive obstacles: the social force model's forces, ORCA pedestrians that see (or do
not see) the robot, goals and dwelling, determinism, mixed scenes and the schema's errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fpmpc import scenario_from_dict, simulate
from fpmpc.errors import ParameterError, ScenarioError
from fpmpc.scenarios.scenario import scenario_to_dict
from fpmpc.sim.reactive import CrowdParams, GoalTracker, ReactiveMotion
from fpmpc.sim.simulate import COLUMNS, TIMING_COLUMNS
from fpmpc.sim.social_force import (
    SocialForceParams,
    cap_speed,
    repulsion,
    robot_repulsion,
    sight_weight,
    wall_repulsion,
)
from fpmpc.sim.world import ReactiveWorld

P = SocialForceParams()


def _numeric_gradient(fn, r: np.ndarray, h: float = 1e-6) -> np.ndarray:
    g = np.zeros(2)
    for k in range(2):
        d = np.zeros(2)
        d[k] = h
        g[k] = (fn(r + d) - fn(r - d)) / (2 * h)
    return g


def test_repulsion_of_a_standing_pedestrian_is_radial_and_exponential() -> None:
    # s = 0: the ellipse is a circle, b = |r|, |f| = V0 / sigma exp(-|r| / sigma), away from b.
    f = repulsion(np.array([[1.0, 0.0]]), np.zeros((1, 2)), np.zeros((1, 2)), P)[0, 0]
    assert f[1] == pytest.approx(0.0, abs=1e-12)
    assert f[0] == pytest.approx(P.V0 / P.sigma * math.exp(-1.0 / P.sigma), rel=1e-12)


def test_repulsion_is_minus_the_gradient_of_the_elliptical_potential() -> None:
    v_b = np.array([0.6, 0.2])
    s = float(np.hypot(*v_b)) * P.step_time
    e = v_b / np.hypot(*v_b)

    def potential(r: np.ndarray) -> float:
        q = r - s * e
        b = 0.5 * math.sqrt((np.hypot(*r) + np.hypot(*q)) ** 2 - s * s)
        return P.V0 * math.exp(-b / P.sigma)

    for r in (np.array([1.0, 0.7]), np.array([-0.8, 0.3]), np.array([2.0, -1.5])):
        f = repulsion(r[None], np.zeros((1, 2)), v_b[None], P)[0, 0]
        np.testing.assert_allclose(f, -_numeric_gradient(potential, r), rtol=1e-5, atol=1e-9)


def test_a_mover_repels_more_in_front_of_it_than_behind_it() -> None:
    v_b = np.array([[1.0, 0.0]])
    front = repulsion(np.array([[1.0, 0.3]]), np.zeros((1, 2)), v_b, P)[0, 0]
    behind = repulsion(np.array([[-1.0, 0.3]]), np.zeros((1, 2)), v_b, P)[0, 0]
    assert np.hypot(*front) > np.hypot(*behind) > 0.0
    # right in its path (the degenerate core): pushed to its right, not left without a force
    core = repulsion(np.array([[1.0, 0.0]]), np.zeros((1, 2)), v_b, P)[0, 0]
    assert core[1] < 0.0 and core[0] == 0.0


def test_wall_force_is_normal_to_the_wall_and_exponential_in_its_surface_distance() -> None:
    starts, ends, radii = np.array([[-5.0, 0.0]]), np.array([[5.0, 0.0]]), np.array([0.1])
    f = wall_repulsion(np.array([[1.0, 0.5]]), starts, ends, radii, P)[0]
    assert f[0] == pytest.approx(0.0, abs=1e-12)
    assert f[1] == pytest.approx(P.U0 / P.R * math.exp(-0.4 / P.R), rel=1e-12)


def test_robot_force_uses_the_true_rectangle() -> None:
    # Robot at the origin, attitude 0: body x (depth, half 0.2 m) along world x, width (half 0.5) along y.
    state = np.array([0.0, 0.0, 0.0, 0.0])
    side = robot_repulsion(np.array([[0.7, 0.0]]), state, 0.2, 0.5, P)[0]  # 0.5 m off the narrow side
    end = robot_repulsion(np.array([[0.0, 1.0]]), state, 0.2, 0.5, P)[0]  # 0.5 m off the long side's end
    expected = P.robot_strength / P.robot_range * math.exp(-0.5 / P.robot_range)
    np.testing.assert_allclose(side, [expected, 0.0], atol=1e-12)
    np.testing.assert_allclose(end, [0.0, expected], atol=1e-12)
    turned = robot_repulsion(np.array([[0.7, 0.0]]), np.array([0.0, 0.0, math.pi / 2, 0.0]), 0.2, 0.5, P)[0]
    assert turned[0] == pytest.approx(P.robot_strength / P.robot_range * math.exp(-0.2 / P.robot_range))


def test_field_of_view_weights_what_is_behind_by_c() -> None:
    e = np.array([[1.0, 0.0]])
    ahead = np.array([[[-1.0, 0.0]]])  # the force pushes back: its source is ahead
    behind = np.array([[[1.0, 0.0]]])
    assert sight_weight(e, ahead, P)[0, 0] == 1.0
    assert sight_weight(e, behind, P)[0, 0] == P.behind_weight


def test_speed_cap() -> None:
    v = cap_speed(np.array([[3.0, 4.0], [0.3, 0.0]]), np.array([1.0, 1.0]))
    np.testing.assert_allclose(v, [[0.6, 0.8], [0.3, 0.0]])


def test_goal_tracker_dwells_then_moves_on_and_loops() -> None:
    m = ReactiveMotion("orca", [0, 0], [0, 0], [[0.1, 0.0], [5.0, 0.0]], 1.0, dwell=1.0, loop=True)
    g = GoalTracker([m], CrowdParams())
    g.update(0.0, np.array([[0.0, 0.0]]))  # within 0.2 m of goal 0: stands 1 s
    assert not g.walking()[0]
    g.update(0.5, np.array([[0.0, 0.0]]))
    assert not g.walking()[0]
    g.update(1.0, np.array([[0.0, 0.0]]))
    assert g.walking()[0] and g.targets()[0].tolist() == [5.0, 0.0]
    np.testing.assert_allclose(g.preferred(np.array([[0.0, 0.0]]), 0.05), [[1.0, 0.0]])
    g.update(9.0, np.array([[5.0, 0.0]]))
    g.update(10.0, np.array([[5.0, 0.0]]))
    assert g.targets()[0].tolist() == [0.1, 0.0]  # the patrol starts again


def _head_on(kind: str, sees: bool, offset: float = 0.1, **extra: object) -> dict:
    return {
        "name": f"head-on-{kind}", "start": {"position": [0.0, 0.0]}, "goal": {"position": [10.0, 0.0]},
        "obstacles": [{"position": [8.0, offset], "radius": 0.3, "motion": {
            "type": kind, "goals": [[-4.0, offset]], "speed": 0.5, "sees_robot": sees}}],
        "duration": 30.0, **extra,
    }


def _stand_still(scenario):
    """A controller that keeps the robot where it is (speed 0)."""
    from fpmpc.method.controller import Command
    from fpmpc.method.qp import SolveStatus

    class Still:
        def step(self, obs):
            return Command(0.0, 0.0, 0.0, 0.0, SolveStatus.SOLVED, None, 0.0, speed=0.0)

    return Still()


# A social-force pedestrian meeting the flat long side of a standing robot square on is pushed
# straight back (the model has no route choice round an obstacle): it is met near the robot's end.
@pytest.mark.parametrize(("kind", "offset"), [("orca", 0.1), ("social_force", 0.6)])
def test_a_visible_robot_is_walked_round_and_an_invisible_one_walked_into(kind: str, offset: float) -> None:
    for sees, expected in ((True, "timeout"), (False, "collision_while_stopped")):
        sc = scenario_from_dict(_head_on(kind, sees, offset))
        traj = simulate(sc, "proposed", controller=_stand_still(sc))
        assert traj.outcome.value == expected, (kind, sees)
        if sees:
            assert traj.min_clearance > 0.0
            assert traj.obstacle_log.positions[-1, 0, 0] < -1.0  # it went round, on to its goal


def test_reactive_runs_are_deterministic_bit_for_bit() -> None:
    data = _head_on("orca", True)
    data["obstacles"].append({"position": [5.0, -2.0], "radius": 0.3, "motion": {
        "type": "social_force", "goals": [[5.0, 2.5], [5.0, -2.5]], "speed": 0.6, "dwell": 1.0,
        "loop": True}})
    data["obstacles"].append({"position": [3.0, 2.0], "velocity": [0.0, -0.2], "radius": 0.3})
    data["walls"] = [{"from": [-1.0, 3.2], "to": [11.0, 3.2], "thickness": 0.2}]
    keep = [k for k, c in enumerate(COLUMNS) if c not in TIMING_COLUMNS]
    runs = [simulate(scenario_from_dict(data), "proposed") for _ in range(2)]
    assert runs[0].rows[:, keep].tobytes() == runs[1].rows[:, keep].tobytes()
    assert runs[0].obstacle_log.positions.tobytes() == runs[1].obstacle_log.positions.tobytes()
    # the fixed mover kept its exact motion in the mixed scene
    log = runs[0].obstacle_log
    np.testing.assert_allclose(log.positions[:, 2, 1], 2.0 - 0.2 * log.times, atol=1e-12)


def test_pedestrians_keep_out_of_walls() -> None:
    data = _head_on("social_force", True)
    data["obstacles"][0]["position"] = [8.0, 1.5]
    data["obstacles"][0]["motion"]["goals"] = [[-4.0, 2.5]]
    data["walls"] = [{"from": [-5.0, 2.0], "to": [12.0, 2.0], "thickness": 0.2}]
    sc = scenario_from_dict(data)
    traj = simulate(sc, "proposed", controller=_stand_still(sc))
    assert np.max(traj.obstacle_log.positions[:, 0, 1]) < 2.0 - 0.1


def test_world_answers_positions_within_a_period_on_the_segment() -> None:
    sc = scenario_from_dict(_head_on("orca", False))
    w = ReactiveWorld(sc, 0.05)
    w.advance(0.0, np.array([0.0, 0.0, 0.0, 0.0]), np.zeros(2))
    p0, p1 = w.positions(0.0), w.positions(0.05)
    np.testing.assert_allclose(w.positions(0.025), 0.5 * (p0 + p1))
    np.testing.assert_allclose(w.velocities(0.0), (p1 - p0) / 0.05)
    assert p1[0, 0] == pytest.approx(8.0 - 0.5 * 0.05, rel=1e-5)
    with pytest.raises(ParameterError, match=r"world\.advance"):
        w.advance(0.2, np.zeros(4), np.zeros(2))


def test_reactive_scene_round_trips_and_has_no_fixed_future() -> None:
    data = _head_on("orca", True, reactive={"arrival_tolerance": 0.3, "orca": {"time_horizon": 3.0}})
    sc = scenario_from_dict(data)
    again = scenario_from_dict(scenario_to_dict(sc))
    assert again == sc and again.reactive.orca.time_horizon == 3.0
    with pytest.raises(ParameterError, match=r"obstacles\[0\]: moves reactively \(orca\)"):
        sc.obstacles_at(1.0)


@pytest.mark.parametrize(("motion", "message"), [
    ({"type": "orca", "speed": 0.5}, "obstacles[0].motion.goals: required key missing"),
    ({"type": "orca", "goals": [[1, 2]], "speed": 0}, "obstacles[0].motion.speed: must be > 0"),
    ({"type": "orca", "goals": [], "speed": 1}, "obstacles[0].motion.goals: expected at least 1"),
    ({"type": "social_force", "goals": [[1, 2]], "speed": 1, "sees_robot": "yes"},
     "obstacles[0].motion.sees_robot"),
    ({"type": "social_force", "goals": [[1, 2]], "speed": 1, "dwell": -1},
     "obstacles[0].motion.dwell: must be >= 0"),
    ({"type": "orca", "goals": [[1, 2]], "speed": 1, "goal": [1, 2]},
     "obstacles[0].motion.goal: unknown key"),
])
def test_schema_errors_name_the_field(motion: dict, message: str) -> None:
    data = _head_on("orca", True)
    data["obstacles"][0]["motion"] = motion
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(data)
    assert str(err.value).startswith(message), str(err.value)


def test_reactive_parameter_errors_name_the_field() -> None:
    with pytest.raises(ScenarioError, match=r"^reactive\.social_force\.tau: must be > 0"):
        scenario_from_dict(_head_on("orca", True, reactive={"social_force": {"tau": 0}}))
    with pytest.raises(ScenarioError, match=r"^reactive\.orca\.max_neighbours: unknown key; did you mean"):
        scenario_from_dict(_head_on("orca", True, reactive={"orca": {"max_neighbours": 3}}))
