"""The fpm and orca baselines and the tracking law they share (fpmpc.baselines)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fpmpc.baselines import fpm
from fpmpc.baselines.common import half_turn_near, tracking_inputs
from fpmpc.method.controller import Observation
from fpmpc.method.qp import SolveStatus
from fpmpc.model.angles import angular_distance
from fpmpc.model.robot import step as robot_step
from fpmpc.scenarios.scenario import scenario_from_dict
from fpmpc.sim.simulate import COLUMNS, TIMING_COLUMNS, Outcome, simulate

DT = 0.05  # [s] the default control period
WR_MAX, WT_MAX = 0.5 * math.pi, math.pi  # [rad/s] the default input limits
SPEED = 0.5  # [m/s] the default robot speed
TIMING = [COLUMNS.index(c) for c in TIMING_COLUMNS]

angle = st.floats(-10.0, 10.0, allow_nan=False)


def scene(obstacles: list[dict] | None = None, goal: tuple[float, float] = (10.0, 0.0),
          theta_r: float = 0.0, duration: float = 40.0):
    return scenario_from_dict({
        "name": "test", "start": {"position": [0.0, 0.0], "theta_r": theta_r},
        "goal": {"position": list(goal)}, "obstacles": obstacles or [], "duration": duration,
    })


def same_run(a, b) -> bool:
    """Identical outcome and trajectory, apart from the measured compute times."""
    keep = [i for i in range(len(COLUMNS)) if i not in TIMING]
    return (a.outcome is b.outcome and a.end_time == b.end_time
            and np.array_equal(a.rows[:, keep], b.rows[:, keep]) and np.array_equal(a.path, b.path))


def walled(duration: float = 60.0):
    """A wall slanting across the straight path to the goal, its upper end 0.5 m beside the path: a
    controller blind to walls drives into it (all three baselines did, at 11.6 s)."""
    return scenario_from_dict({
        "name": "slanted-wall", "start": {"position": [0.0, 0.0]}, "goal": {"position": [10.0, 0.0]},
        "walls": [{"from": [3.0, -4.0], "to": [7.0, 0.5], "thickness": 0.2}], "duration": duration,
    })


STATIC_ON_PATH = [{"position": [5.0, 0.0], "radius": 0.4}]
SLOW_CROSSER = [{"position": [5.0, 3.0], "velocity": [0.0, -0.3], "radius": 0.3}]


# ------------------------------------------------------------------------------ tracking law


@settings(max_examples=200, deadline=None)
@given(angle, angle, angle, angle, st.floats(0.01, 0.1))
def test_tracking_law_respects_the_limits(theta_r, theta_t, psi_star, theta_star, dt):
    state = np.array([0.0, 0.0, theta_r, theta_t])
    omega_r, omega_t = tracking_inputs(state, psi_star, theta_star, dt, WR_MAX, WT_MAX)
    assert abs(omega_r) <= WR_MAX
    assert abs(omega_t) <= WT_MAX


@settings(max_examples=100, deadline=None)
@given(angle, angle, angle, angle)
def test_tracking_law_reaches_the_targets(theta_r, theta_t, psi_star, theta_star):
    """From anywhere the targets are reached within ``pi / limit`` plus one period, then held."""
    x = np.array([0.0, 0.0, theta_r, theta_t])
    n = math.ceil((math.pi / WR_MAX) / DT) + 2
    for _ in range(n):
        u = np.array(tracking_inputs(x, psi_star, theta_star, DT, WR_MAX, WT_MAX))
        x = robot_step(x, u, SPEED, DT)
    assert angular_distance(float(x[2]), theta_star) < 1e-9
    assert angular_distance(float(x[2] + x[3]), psi_star) < 1e-9


def test_tracking_law_closes_a_small_error_in_one_period():
    x = np.array([0.0, 0.0, 0.3, -0.1])  # psi = 0.2
    omega_r, omega_t = tracking_inputs(x, 0.25, 0.32, DT, WR_MAX, WT_MAX)
    assert omega_r == pytest.approx(0.02 / DT)
    assert omega_r + omega_t == pytest.approx(0.05 / DT)


def test_tracking_law_takes_the_shorter_way_round():
    x = np.array([0.0, 0.0, 3.0, 0.0])
    omega_r, omega_t = tracking_inputs(x, -3.0, -3.0, DT, WR_MAX, WT_MAX)
    assert omega_r > 0.0 and omega_r + omega_t > 0.0  # 3 -> -3 + 2 pi, not back through 0


def test_half_turn_branch_is_nearest_the_reference():
    assert half_turn_near(0.1, 3.0) == pytest.approx(0.1 + math.pi)
    assert half_turn_near(0.1, -1.8) == pytest.approx(0.1 - math.pi)
    assert half_turn_near(0.1, 0.5) == pytest.approx(0.1)


# ------------------------------------------------------------------------------------- fpm


@pytest.mark.parametrize("goal", [(6.0, 0.0), (4.0, 3.0)])
def test_fpm_drives_straight_to_the_goal_in_free_space(goal):
    sc = scene(goal=goal)
    traj = simulate(sc, controller=fpm.make(sc))
    assert traj.outcome is Outcome.REACHED_GOAL
    straight = (math.hypot(*goal) - sc.goal_tolerance) / sc.robot.speed
    assert traj.end_time == pytest.approx(straight, abs=0.2)
    # Once turned towards the goal, every step keeps heading at it.
    psi = traj.column("theta_r") + traj.column("theta_t")
    bearing = np.arctan2(goal[1] - traj.column("Y"), goal[0] - traj.column("X"))
    assert np.all(np.abs(psi[10:] - bearing[10:]) < 1e-9)


def test_fpm_command_carries_the_shared_fields():
    sc = scene(goal=(4.0, 3.0), theta_r=0.2)
    x = np.array([0.0, 0.0, 0.2, 0.3])
    cmd = fpm.make(sc).step(Observation.build(x, sc.goal, sc.obstacles))
    assert cmd.status is SolveStatus.SOLVED and cmd.failed_stage is None and cmd.diagnostics is None
    assert (cmd.u_x, cmd.u_y) == pytest.approx((SPEED * math.cos(0.3), SPEED * math.sin(0.3)))
    assert cmd.solve_time > 0.0


def test_fpm_reports_infeasible_when_boxed_in():
    ring = [{"position": [1.3 * math.cos(a), 1.3 * math.sin(a)], "radius": 0.3}
            for a in np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False)]
    sc = scene(ring)
    ctrl = fpm.make(sc)
    cmd = ctrl.step(Observation.build(sc.start, sc.goal, sc.obstacles))
    assert cmd.status is SolveStatus.INFEASIBLE and cmd.failed_stage == "fpm"
    traj = simulate(sc, controller=ctrl)
    assert traj.outcome is Outcome.INFEASIBLE
    assert traj.min_clearance > 0.0


def test_fpm_direction_stays_in_the_allowed_arc_nearest_the_goal():
    sc = scene(STATIC_ON_PATH)
    ctrl = fpm.make(sc)
    for x0 in (1.0, 2.5, 3.5, 4.0):
        d = ctrl.decide(Observation.build([x0, 0.05, 0.0, 0.0], sc.goal, sc.obstacles))
        assert d.allowed is not None and d.allowed.contains(d.psi_star)
        assert d.allowed.contains(d.psi_ref) == (d.psi_star == d.psi_ref)


def test_fpm_avoids_a_static_obstacle_on_the_path():
    sc = scene(STATIC_ON_PATH)
    traj = simulate(sc, controller=fpm.make(sc))
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.0


def test_fpm_sees_walls():
    sc = walled()
    traj = simulate(sc, controller=fpm.make(sc))
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.0


def test_fpm_is_deterministic():
    sc = scene(SLOW_CROSSER)
    assert same_run(simulate(sc, controller=fpm.make(sc)), simulate(sc, controller=fpm.make(sc)))


# ------------------------------------------------------------------------------------ orca


@pytest.fixture(scope="module")
def orca():
    pytest.importorskip("pyrvo")
    from fpmpc.baselines import orca as module

    return module


def test_orca_reaches_the_goal_in_free_space(orca):
    sc = scene(goal=(6.0, 0.0))
    traj = simulate(sc, controller=orca.make(sc))
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.end_time == pytest.approx((6.0 - sc.goal_tolerance) / sc.robot.speed, abs=0.1)


def test_orca_avoids_a_static_obstacle_on_the_path(orca):
    sc = scene(STATIC_ON_PATH)
    traj = simulate(sc, controller=orca.make(sc))
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.0


def test_orca_avoids_a_slow_crossing_mover(orca):
    sc = scene(SLOW_CROSSER)
    traj = simulate(sc, controller=orca.make(sc))
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.0


def test_orca_is_deterministic(orca):
    sc = scene(SLOW_CROSSER)
    assert same_run(simulate(sc, controller=orca.make(sc)), simulate(sc, controller=orca.make(sc)))


def test_orca_sees_walls(orca):
    sc = walled()
    traj = simulate(sc, controller=orca.make(sc))
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.0


def test_orca_wall_polygon_is_a_counterclockwise_cover_of_the_capsule(orca):
    from fpmpc.model.geometry import point_segment_distance

    a, b, r, origin = np.array([1.0, 2.0]), np.array([4.0, -2.0]), 0.15, np.array([0.5, 0.5])
    (poly,) = orca.wall_polygons(a[None], b[None], np.array([r]), origin)
    v = np.array(poly) + origin
    area = 0.5 * sum(v[i, 0] * v[(i + 1) % 4, 1] - v[(i + 1) % 4, 0] * v[i, 1] for i in range(4))
    assert area == pytest.approx((5.0 + 2 * r) * 2 * r)  # positive: counterclockwise
    # every point of the capsule lies in the rectangle (its four half-planes)
    rng = np.random.default_rng(0)
    pts = rng.uniform(-1.0, 6.0, (4000, 2))
    pts = pts[point_segment_distance(pts, a, b) <= r]
    edges = np.roll(v, -1, axis=0) - v
    for i in range(4):
        rel = pts - v[i]
        assert np.all(edges[i, 0] * rel[:, 1] - edges[i, 1] * rel[:, 0] >= -1e-12)


def test_orca_radius_is_the_circumscribed_disc_plus_margin(orca):
    """Without its margin, the agent's disc holds the true rectangle and touches its corners: every
    point of its circle is outside the rectangle or on it, and the circle shrunk by 1 % cuts it."""
    sc = scene()
    r = orca.make(sc).radius - sc.controller.margin
    angles = np.linspace(-math.pi, math.pi, 3601)
    circle = np.column_stack([np.cos(angles), np.sin(angles)])
    gap, cut = (sc.robot.rectangle_clearance(np.zeros(4), k * r * circle, np.zeros(len(circle)))
                for k in (1.0, 0.99))
    assert np.min(gap) >= 0.0 and np.min(gap) == pytest.approx(0.0, abs=1e-5)
    assert np.min(cut) < -1e-3


def _closest_approach(p, v_rel, horizon):
    """Smallest distance between the robot (origin) and an obstacle at ``p`` within ``horizon``."""
    t = np.clip(np.dot(p, v_rel) / max(np.dot(v_rel, v_rel), 1e-12), 0.0, horizon)
    return float(np.linalg.norm(p - v_rel * t))


def test_orca_takes_the_whole_responsibility_against_a_non_reacting_obstacle(orca):
    """Plain ORCA leaves half the avoidance to the obstacle; the repeated solve takes all of it."""
    obstacle = {"position": [2.0, 0.3], "velocity": [-0.1, 0.0], "radius": 0.3}
    sc = scene([obstacle])
    obs = Observation.build(sc.start, sc.goal, sc.obstacles)
    p, v_obst = np.array(obstacle["position"]), np.array(obstacle["velocity"])
    reach = orca.ORCA(sc.robot, sc.controller).radius + obstacle["radius"]
    full = orca.ORCA(sc.robot, sc.controller).velocity(obs)
    half = orca.ORCA(sc.robot, sc.controller, full_responsibility=False).velocity(obs)
    assert _closest_approach(p, np.array([SPEED, 0.0]) - v_obst, orca.TIME_HORIZON) < reach  # needed
    assert _closest_approach(p, half - v_obst, orca.TIME_HORIZON) < reach - 0.05
    assert _closest_approach(p, full - v_obst, orca.TIME_HORIZON) == pytest.approx(reach, abs=2e-3)
