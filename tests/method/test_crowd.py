"""Tests of the crowd method (fpmpc.method.crowd): its obstacle model, its path checks, and runs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fpmpc import (
    Observation,
    ObservationError,
    Obstacles,
    Outcome,
    ParameterError,
    scenario_from_dict,
    simulate,
)
from fpmpc.method.controller import Command
from fpmpc.method.crowd import CrowdFPMPC, CrowdParams, IntervalModel, motion_paths, path_clear_time
from fpmpc.method.spacetime import Way
from fpmpc.model.obstacles import SweptModel, Walls
from fpmpc.model.robot import RobotSpec
from fpmpc.scenarios.tracks import read_tracks, scenarios_from_tracks
from fpmpc.sim.simulate import COLUMNS, TIMING_COLUMNS

TIMES = 0.35 * np.arange(11)
MOVERS = Obstacles(np.array([[1.0, 2.0], [-3.0, 0.5]]), np.array([[0.4, -1.3], [0.0, 0.0]]),
                   np.array([0.25, 0.3]))


def test_interval_model_sweeps_from_each_step_to_span_steps_later() -> None:
    start, end = IntervalModel(2).segments(MOVERS, TIMES)
    for k in range(11):
        later = min(k + 2, 10)
        np.testing.assert_allclose(start[k], MOVERS.positions + MOVERS.velocities * TIMES[k])
        np.testing.assert_allclose(end[k], MOVERS.positions + MOVERS.velocities * TIMES[later])


def test_interval_model_over_the_whole_horizon_is_the_papers_sweep() -> None:
    ours, paper = IntervalModel(10).segments(MOVERS, TIMES), SweptModel().segments(MOVERS, TIMES)
    for a, b in zip(ours, paper, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-15)


@pytest.mark.parametrize(("field", "value"), [("speed_levels", 0), ("sweep_span", 1.5),
                                              ("plan_check_time", math.nan), ("accel", -1.0),
                                              ("dodge_time", True), ("replan_time", -0.1),
                                              ("replan_time", math.inf), ("flow_distance", -1.0),
                                              ("flow_turn_rate", 0.0), ("follow_stop_check", 1),
                                              ("stop_speed_factor", 0.9), ("state_sigmas", -1.0)])
def test_bad_crowd_parameters_name_the_field(field: str, value: object) -> None:
    with pytest.raises(ParameterError, match=f"crowd.{field}"):
        CrowdParams(**{field: value})


def _observation(positions: list[list[float]], velocities: list[list[float]]) -> Observation:
    return Observation(np.zeros(4), np.array([10.0, 0.0]),
                       Obstacles(np.array(positions, dtype=float), np.array(velocities, dtype=float),
                                 np.full(len(positions), 0.25)), Walls.empty())


def test_path_clear_time_of_a_straight_drive_at_a_standing_person() -> None:
    # the capsule's axis is along body y (attitude 0: world y); its front reaches x = r first
    robot = RobotSpec()
    obs = _observation([[3.0, 0.0]], [[0.0, 0.0]])
    times = 0.1 * np.arange(1, 101)
    path = np.stack([0.5 * times, np.zeros_like(times)], axis=-1)[None]
    free = path_clear_time(obs, path, np.zeros((1, times.size)), times, robot.capsule_half_length,
                           robot.capsule_radius)
    contact = (3.0 - 0.25 - robot.capsule_radius) / 0.5  # [s]
    assert contact - 0.1 <= free[0] < contact


def test_path_clear_time_keeps_the_margin_from_movers_only() -> None:
    times = 0.1 * np.arange(1, 21)
    still = np.zeros((1, times.size, 2))
    attitude = np.zeros((1, times.size))
    # a person walking past 0.1 m from the capsule: clear without a margin, not with 0.2 m
    walker = _observation([[-5.0, 0.25 + 0.2 + 0.1]], [[5.0, 0.0]])
    assert path_clear_time(walker, still, attitude, times, 0.0, 0.2)[0] == times[-1]
    assert path_clear_time(walker, still, attitude, times, 0.0, 0.2, 0.2, 0.1)[0] < times[-1]
    # the same gap to a person standing there is left as it is
    stander = _observation([[0.0, 0.25 + 0.2 + 0.1]], [[0.0, 0.0]])
    assert path_clear_time(stander, still, attitude, times, 0.0, 0.2, 0.2, 0.1)[0] == times[-1]


def test_motion_paths_turn_at_the_rate_and_change_speed_at_the_limits() -> None:
    times = 0.05 * np.arange(1, 41)
    path, psi, v = motion_paths(np.zeros(2), 0.0, 0.5, np.array([0.0, math.pi / 2]), np.array([0.5, 0.0]),
                                times, math.pi, 1.0, 1.0)
    np.testing.assert_allclose(path[0, :, 0], 0.5 * times)  # straight on at 0.5 m/s
    np.testing.assert_allclose(psi[1], np.minimum(math.pi * times, math.pi / 2))
    np.testing.assert_allclose(v[1], np.maximum(0.5 - times, 0.0))  # braking at 1 m/s^2
    assert np.all(np.diff(path[1, 20:], axis=0) == 0.0)  # stands after 0.5 s


def _deterministic(rows: np.ndarray) -> np.ndarray:
    return rows[:, [k for k, c in enumerate(COLUMNS) if c not in TIMING_COLUMNS]]


def test_crowd_reaches_the_goal_past_a_person_crossing_its_path() -> None:
    # a person crossing the path at 1.3 m/s timed to meet a robot driving on at v_c
    scenario = scenario_from_dict({
        "name": "crossing-person", "start": {"position": [0.0, 0.0]}, "goal": {"position": [8.0, 0.0]},
        "obstacles": [{"position": [3.0, -7.8], "velocity": [0.0, 1.3], "radius": 0.25}],
        "duration": 40.0})
    traj = simulate(scenario, "crowd")
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.0
    again = simulate(scenario, "crowd")
    np.testing.assert_array_equal(_deterministic(traj.rows), _deterministic(again.rows))


def test_crowd_never_moves_into_a_person_in_recorded_scenes() -> None:
    # the excerpt's scenes (20 s of people, who walk on after; 40 s to cross 10 m): whatever the
    # outcome, no contact happens while the robot moves
    tracks = read_tracks(Path(__file__).parents[1] / "data" / "zara01_excerpt.txt")
    outcomes = set()
    for mapping in scenarios_from_tracks(tracks, 6, 1, window=20.0, duration=40.0):
        traj = simulate(scenario_from_dict(mapping), "crowd")
        outcomes.add(traj.outcome)
        assert traj.outcome is not Outcome.COLLISION, mapping["name"]
    assert Outcome.REACHED_GOAL in outcomes


def test_crowd_controller_validates_its_observation() -> None:
    with pytest.raises(ObservationError, match=r"observation: expected an fpmpc\.Observation"):
        CrowdFPMPC().step("not an observation")  # type: ignore[arg-type]


def test_the_guide_leads_only_where_someone_moving_could_reach_the_robot() -> None:
    state, goal = np.zeros(4), np.array([10.0, 0.0])
    standing = Obstacles(np.array([[3.0, 0.2]]), np.zeros((1, 2)), np.array([0.3]))
    ctrl = CrowdFPMPC()
    ctrl.step(Observation(state, goal, standing, Walls.empty()))
    assert ctrl.way is None  # the stages handle a standing scene themselves
    walking = Obstacles(np.array([[3.0, 0.2]]), np.array([[-1.3, 0.0]]), np.array([0.25]))
    ctrl.step(Observation(state, goal, walking, Walls.empty()))
    assert ctrl.way is not None and ctrl.way.complete
    far = Obstacles(np.array([[40.0, 0.0]]), np.array([[-1.3, 0.0]]), np.array([0.25]))
    ctrl.step(Observation(state, goal, far, Walls.empty()))
    assert ctrl.way is None  # 40 m away at 1.3 m/s: out of the guide's 4.2 s reach


def test_crowd_without_the_guide_is_still_available() -> None:
    ctrl = CrowdFPMPC(crowd=CrowdParams(guide=None))
    walking = Obstacles(np.array([[3.0, 0.2]]), np.array([[-1.3, 0.0]]), np.array([0.25]))
    cmd = ctrl.step(Observation(np.zeros(4), np.array([10.0, 0.0]), walking, Walls.empty()))
    assert ctrl.way is None and cmd.applicable


def test_the_way_is_kept_for_replan_time_and_searched_again_after() -> None:
    state, goal = np.zeros(4), np.array([10.0, 0.0])
    walking = Obstacles(np.array([[4.0, 2.0]]), np.array([[0.0, -1.3]]), np.array([0.25]))
    obs = Observation(state, goal, walking, Walls.empty())
    ctrl = CrowdFPMPC(crowd=CrowdParams(replan_time=0.2))  # 4 periods of 0.05 s
    ways = []
    for _ in range(6):
        ctrl.step(obs)
        ways.append(ctrl.way)
    assert all(w is ways[0] for w in ways[:4])
    assert ways[4] is not ways[0] and ways[5] is ways[4]
    every = CrowdFPMPC(crowd=CrowdParams(replan_time=0.0))
    every.step(obs)
    first = every.way
    every.step(obs)
    assert every.way is not first


def test_a_kept_way_is_followed_from_where_the_robot_is() -> None:
    way = Way(np.array([[0.0, 0.0], [0.3, 0.0], [0.6, 0.0], [0.6, 0.3]]), np.array([0.0, 0.6, 1.2, 1.8]),
              False, 0.4)
    # found 0.3 s ago; the robot is at (0.1, 0): two layers on from then is t = 1.5 s, (0.6, 0.15)
    direction, speed = way.heading(2, 0.5, np.array([0.1, 0.0]), 0.3)
    assert direction == pytest.approx(math.atan2(0.15, 0.5))
    assert speed == pytest.approx(0.5)  # 0.52 m in 1.2 s, faster than the full pace: top speed
    # from further on, the pace itself: 0.15 m in 1.2 s
    assert way.heading(2, 0.5, np.array([0.6, 0.0]), 0.3)[1] == pytest.approx(0.125)
    # once the rest of the way stands still, so does the heading
    assert way.heading(2, 0.5, np.array([0.6, 0.3]), 1.8) == (0.0, 0.0)
    # without a position and age, the way's own start: as before
    assert way.heading(2, 0.5) == pytest.approx((0.0, 0.5))


def test_the_flow_attitude_lays_the_long_side_along_the_peoples_relative_motion() -> None:
    ctrl = CrowdFPMPC()
    # people walking along +x, the robot (attitude 0: its long side along world y) at a stand
    along = Observation(np.zeros(4), np.array([10.0, 0.0]),
                        Obstacles(np.array([[-2.0, 0.6], [2.0, -0.8]]), np.array([[1.3, 0.0], [1.1, 0.0]]),
                                  np.full(2, 0.25)), Walls.empty())
    ctrl._speed = 0.0
    theta = ctrl._flow_attitude(along)
    assert abs(abs(theta) - math.pi / 2) < 1e-9  # lateral axis (theta + pi/2) along x
    # crossing the robot's way along y: the long side is already along their flow
    across = Observation(np.zeros(4), np.array([10.0, 0.0]),
                         Obstacles(np.array([[1.5, -2.0]]), np.array([[0.0, 1.3]]), np.array([0.25])),
                         Walls.empty())
    assert ctrl._flow_attitude(across) == pytest.approx(0.0, abs=1e-9)
    # nobody within flow_distance: the attitude stays
    far = Observation(np.array([0.0, 0.0, 0.4, 0.0]), np.array([10.0, 0.0]),
                      Obstacles(np.array([[9.0, 0.0]]), np.array([[-1.3, 0.0]]), np.array([0.25])),
                      Walls.empty())
    assert ctrl._flow_attitude(far) == pytest.approx(0.4)


def test_following_turns_towards_the_flow_only_when_asked_to() -> None:
    # someone overtaking from behind, 2 m back on the robot's line, faster than it
    def first_command(flow_distance: float) -> Command:
        ctrl = CrowdFPMPC(crowd=CrowdParams(flow_distance=flow_distance))
        obs = Observation(np.zeros(4), np.array([10.0, 0.0]),
                          Obstacles(np.array([[-2.5, 0.0]]), np.array([[1.3, 0.0]]), np.array([0.25])),
                          Walls.empty())
        cmd = ctrl.step(obs)
        assert ctrl.way is not None and cmd.fallback is None
        return cmd

    turning, held = first_command(3.0), first_command(0.0)
    assert abs(turning.omega_r) == pytest.approx(0.5)  # flow_turn_rate, towards +-pi/2
    assert held.omega_r == 0.0


@pytest.mark.parametrize("check", [True, False])
def test_following_is_refused_where_a_stop_from_it_would_be_walked_into(check: bool) -> None:
    # a person crossing behind the robot's current place: driving on at 0.5 m/s clears their
    # way within the 1 s checked, braking from 0.5 m/s leaves the robot in it
    person = Obstacles(np.array([[-0.31, -1.25]]), np.array([[0.11, 1.41]]), np.array([0.25]))
    obs = Observation(np.zeros(4), np.array([10.0, 0.0]), person, Walls.empty())
    ctrl = CrowdFPMPC(crowd=CrowdParams(follow_stop_check=check))
    ctrl._speed, ctrl._heading = 0.5, (0.0, 0.5)  # moving along +x, the way straight on
    times = ctrl._check_times
    ahead = motion_paths(np.zeros(2), 0.0, 0.5, np.array([0.0]), np.array([0.5]), times, math.pi, 1.0, 1.0)[0]
    assert path_clear_time(obs, ahead, np.zeros((1, times.size)), times, *ctrl._capsule, *ctrl._keep)[0] \
        == times[-1]
    cmd = ctrl._follow(obs)
    if check:
        assert cmd is None
    else:
        assert cmd is not None and cmd.speed == pytest.approx(0.5)


def test_path_clear_time_keeps_estimated_people_further_by_their_uncertainty() -> None:
    times = 0.1 * np.arange(1, 21)
    still, attitude = np.zeros((1, times.size, 2)), np.zeros((1, times.size))
    # a person walking past 0.2 m from the standing capsule (radius 0.2, a disc: half-length 0)
    position, velocity = [[-2.0, 0.25 + 0.2 + 0.2]], [[2.0, 0.0]]
    known = _observation(position, velocity)
    cov = np.zeros((1, 4, 4))
    cov[0, 0, 0] = cov[0, 1, 1] = 0.05 ** 2  # 0.05 m of position std
    cov[0, 2, 2] = cov[0, 3, 3] = 0.1 ** 2  # 0.1 m/s of velocity std
    estimated = Observation(known.state, known.goal, Obstacles(known.obstacles.positions,
                            known.obstacles.velocities, known.obstacles.radii, cov), Walls.empty())
    assert path_clear_time(known, still, attitude, times, 0.0, 0.2, sigmas=3.0)[0] == times[-1]
    assert path_clear_time(estimated, still, attitude, times, 0.0, 0.2)[0] == times[-1]  # sigmas 0
    # 3 sigmas: 0.15 m, and 0.3 m/s times the 1 s until the person passes: 0.45 m > 0.2 m
    assert path_clear_time(estimated, still, attitude, times, 0.0, 0.2, sigmas=3.0)[0] < times[-1]
    # 1 sigma: 0.05 m + 0.1 m/s * 1 s = 0.15 m < 0.2 m: still clear
    assert path_clear_time(estimated, still, attitude, times, 0.0, 0.2, sigmas=1.0)[0] == times[-1]


@pytest.mark.parametrize(("factor", "follows"), [(1.0, True), (1.5, False)])
def test_a_stop_is_checked_against_people_faster_than_estimated(factor: float, follows: bool) -> None:
    # someone coming up behind at 1.5 m/s: driving on at 0.5 m/s stays clear for the 1 s checked,
    # and a stop from it stands 0.8 s before they arrive; at 1.5 times their speed, 0.5 s: too soon
    person = Obstacles(np.array([[-1.6, 0.0]]), np.array([[1.5, 0.0]]), np.array([0.25]))
    obs = Observation(np.zeros(4), np.array([10.0, 0.0]), person, Walls.empty())
    ctrl = CrowdFPMPC(crowd=CrowdParams(stop_speed_factor=factor, flow_distance=0.0))
    ctrl._speed, ctrl._heading = 0.5, (0.0, 0.5)
    assert ctrl._stop_clear(obs, 0.5) is follows
    cmd = ctrl._follow(obs)
    assert (cmd is not None) is follows


@pytest.mark.parametrize("periods", [0, 1, 3, 9, 10, 40])
def test_a_level_coasting_many_periods_at_once_ends_where_one_at_a_time_does(periods: int) -> None:
    """A level unused for a while catches up in one shift: the same sequences as coasting period
    by period, which are all zero once they have shifted past the horizon."""
    ctrl = CrowdFPMPC()
    level = ctrl._levels[-1]
    level.step(_observation([[3.0, 0.6], [5.0, -0.8]], [[-0.5, 0.0], [0.0, 0.4]]))
    plan = level.plan
    assert np.any(plan[0] != 0.0) or np.any(plan[1] != 0.0)  # something to shift
    one_by_one, at_once = ctrl._levels[0], ctrl._levels[1]
    one_by_one.adopt(plan)
    at_once.adopt(plan)
    for _ in range(periods):
        one_by_one.coast()
    at_once.coast(periods)
    for a, b in zip(one_by_one.plan, at_once.plan, strict=True):
        np.testing.assert_array_equal(a, b)
    assert periods < plan[0].shape[0] or not np.any(at_once.plan[0])


def test_the_crowd_checks_keep_an_estimated_persons_uncertainty_by_default() -> None:
    """``state_sigmas`` is 1 unless set: a person passing 0.05 m outside the capsule's margin
    is clear where their velocity is given, and not where it is estimated with 0.1 m/s of
    standard deviation (0.1 m of it over the second until they pass)."""
    ctrl = CrowdFPMPC()
    radius, margin = ctrl.robot.capsule_radius, ctrl.params.margin
    times = 0.1 * np.arange(1, 21)
    still, attitude = np.zeros((1, times.size, 2)), np.zeros((1, times.size))
    # a person walking along x past the standing capsule (axis along y at attitude 0)
    offset = ctrl.robot.capsule_half_length + radius + 0.25 + margin + 0.05
    known = _observation([[-2.0, offset]], [[2.0, 0.0]])
    cov = np.zeros((1, 4, 4))
    cov[0, 2, 2] = cov[0, 3, 3] = 0.1 ** 2
    estimated = known.replace(obstacles=Obstacles(known.obstacles.positions, known.obstacles.velocities,
                                                  known.obstacles.radii, cov))
    assert ctrl.crowd.state_sigmas == 1.0
    assert ctrl._clear_time(known, still, attitude, times)[0] == times[-1]
    assert ctrl._clear_time(estimated, still, attitude, times)[0] < times[-1]
    unsure = CrowdFPMPC(crowd=CrowdParams(state_sigmas=0.0))
    assert unsure._clear_time(estimated, still, attitude, times)[0] == times[-1]
