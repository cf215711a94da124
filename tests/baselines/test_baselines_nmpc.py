"""The ``nmpc`` baseline: CasADi/IPOPT nonlinear MPC on the exact kinematics (short scenarios)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from fpmpc.baselines.nmpc import (
    NMPC,
    NMPCSettings,
    _rollout_sx,
    circle_cover,
    ipopt_status,
    make,
    smooth_segment_distance_sq,
)
from fpmpc.errors import ParameterError
from fpmpc.method.controller import Observation
from fpmpc.method.qp import SolveStatus
from fpmpc.methods import make_controller
from fpmpc.model.obstacles import Obstacles
from fpmpc.model.robot import RobotSpec, rollout
from fpmpc.scenarios.scenario import Scenario, scenario_from_dict
from fpmpc.sim.simulate import COLUMNS, TIMING_COLUMNS, Outcome, Trajectory, simulate
from oracles import capsule_circle_distance

TIMING = [COLUMNS.index(c) for c in TIMING_COLUMNS]


def _scenario(goal: list[float], obstacles: list[dict] | None = None, duration: float = 20.0,
              **controller: float) -> Scenario:
    return scenario_from_dict({
        "name": "nmpc-test",
        "start": {"position": [0.0, 0.0]},
        "goal": {"position": goal},
        "obstacles": obstacles or [],
        "duration": duration,
        "controller": controller,
    })


def _run(scenario: Scenario) -> Trajectory:
    return simulate(scenario, controller=make(scenario))


@pytest.fixture(scope="module")
def static_run() -> Trajectory:
    # The obstacle sits exactly on the straight path: a symmetric problem the warm start cannot
    # leave by itself; the detour guesses must break the tie.
    return _run(_scenario([6.0, 0.0], [{"position": [3.0, 0.0], "radius": 0.3}]))


# --------------------------------------------------------------------------- closed loop


def test_free_space_goes_straight_to_the_goal() -> None:
    traj = _run(_scenario([4.0, 0.0], duration=12.0))
    assert traj.outcome is Outcome.REACHED_GOAL
    assert np.max(np.abs(traj.path[:, 1])) < 1e-6
    assert np.max(np.abs(traj.column("omega_r"))) < 1e-6
    assert np.max(np.abs(traj.column("omega_t"))) < 1e-6
    # (4 - tolerance) / v_c at constant speed
    assert traj.event_time == pytest.approx(3.7 / 0.5, abs=0.06)


@pytest.mark.slow
def test_static_obstacle_on_the_path_is_avoided(static_run: Trajectory) -> None:
    assert static_run.outcome is Outcome.REACHED_GOAL
    assert static_run.min_clearance > 0.0
    assert np.max(np.abs(static_run.path[:, 1])) > 0.3  # it went round, not through


@pytest.mark.slow
def test_crossing_mover_is_avoided() -> None:
    # Reaches the straight path at (3, 0) after 6 s, when the robot would be there too.
    scenario = _scenario([6.0, 0.0], [{"position": [3.0, 3.0], "velocity": [0.0, -0.5], "radius": 0.3}])
    traj = _run(scenario)
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.0


@pytest.mark.slow
def test_inputs_respect_the_limits() -> None:
    limits = {"omega_r_max": 0.3, "omega_t_max": 0.6}
    scenario = _scenario([6.0, 0.0], [{"position": [3.0, 0.15], "radius": 0.3}], **limits)
    traj = _run(scenario)
    assert traj.outcome is Outcome.REACHED_GOAL
    assert np.max(np.abs(traj.column("omega_r"))) <= limits["omega_r_max"] + 1e-9
    assert np.max(np.abs(traj.column("omega_t"))) <= limits["omega_t_max"] + 1e-9
    assert np.max(np.abs(traj.column("omega_t"))) > 0.1  # the limits were actually exercised


@pytest.mark.slow
def test_rate_limits_are_respected() -> None:
    scenario = _scenario([6.0, 0.0], [{"position": [3.0, 0.15], "radius": 0.3}],
                         alpha_r_max=1.0, alpha_t_max=2.0)
    traj = _run(scenario)
    assert traj.outcome is Outcome.REACHED_GOAL
    dt = scenario.controller.control_period
    inputs = np.vstack([[0.0, 0.0], traj.rows[:, [COLUMNS.index("omega_r"), COLUMNS.index("omega_t")]]])
    steps = np.max(np.abs(np.diff(inputs, axis=0)), axis=0)
    assert steps[0] <= 1.0 * dt + 1e-7
    assert steps[1] <= 2.0 * dt + 1e-7


@pytest.mark.slow
def test_runs_are_deterministic(static_run: Trajectory) -> None:
    again = _run(static_run.scenario)
    assert again.outcome is static_run.outcome
    keep = [i for i in range(len(COLUMNS)) if i not in TIMING]
    np.testing.assert_array_equal(again.rows[:, keep], static_run.rows[:, keep])


def test_command_reports_ipopt_time_and_body_velocity(static_run: Trajectory) -> None:
    solve = static_run.column("solve_time_ms")
    wall = static_run.column("step_time_ms")
    assert np.all(solve > 0.0)
    assert np.all(solve <= wall + 1e-6)
    theta_t = static_run.column("theta_t")
    np.testing.assert_allclose(static_run.column("u_x"), 0.5 * np.cos(theta_t), atol=1e-12)
    np.testing.assert_allclose(static_run.column("u_y"), 0.5 * np.sin(theta_t), atol=1e-12)


def test_registered_as_a_method() -> None:
    scenario = _scenario([4.0, 0.0])
    assert isinstance(make_controller(scenario, "nmpc"), NMPC)


# --------------------------------------------------------------------------- one period


def test_boxed_in_robot_reports_a_failure() -> None:
    # Eight discs closing in on the robot from every side: no input sequence keeps the margin.
    angles = np.arange(8) * math.pi / 4
    ring = np.stack([1.0 * np.cos(angles), 1.0 * np.sin(angles)], axis=1)
    obstacles = Obstacles.from_arrays(ring, -0.3 * ring, np.full(8, 0.3))
    ctrl = NMPC()
    cmd = ctrl.step(Observation.build([0.0, 0.0, 0.0, 0.0], [6.0, 0.0], obstacles))
    assert not cmd.ok
    assert cmd.status in (SolveStatus.INFEASIBLE, SolveStatus.NOT_CONVERGED)
    assert cmd.failed_stage == "nmpc"
    assert (cmd.omega_r, cmd.omega_t) == (0.0, 0.0)
    assert cmd.solve_time > 0.0


def test_constraints_hold_on_the_plan() -> None:
    """Every predicted pose keeps r + rho + margin between the capsule's axis and each centre."""
    obstacles = Obstacles.from_arrays([[2.5, 0.2], [3.0, 2.0]], [[0.0, 0.0], [0.0, -0.4]], [0.3, 0.25])
    ctrl = NMPC()
    cmd = ctrl.step(Observation.build([0.0, 0.0, 0.0, 0.0], [6.0, 0.0], obstacles))
    assert cmd.ok
    res = ctrl.last_result
    assert res is not None
    p, rb = ctrl.params, ctrl.robot
    times = p.step_time * np.arange(1, p.steps + 1)
    pred = res.predicted[1:]
    for j in range(obstacles.count):
        centre = obstacles.positions[j] + obstacles.velocities[j] * times[:, None]
        axis_gap = capsule_circle_distance(pred[:, :2], pred[:, 2] + 0.5 * math.pi,
                                           rb.capsule_half_length, 0.0, centre, 0.0)
        assert np.all(axis_gap >= rb.capsule_radius + obstacles.radii[j] + p.margin - 1e-5)


@pytest.mark.slow
def test_walls_are_avoided() -> None:
    """A wall slanting across the straight path: the plan keeps the capsule inside each wall's
    half-plane, and the closed loop goes round the wall's end."""
    sc = scenario_from_dict({
        "name": "nmpc-wall", "start": {"position": [0.0, 0.0]}, "goal": {"position": [10.0, 0.0]},
        "walls": [{"from": [3.0, -4.0], "to": [7.0, 0.5], "thickness": 0.2}], "duration": 40.0,
    })
    traj = _run(sc)
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.0
    ctrl = make(sc)
    obs = Observation.build([5.0, -0.2, 0.0, 0.0], sc.goal, sc.obstacles, sc.walls)
    assert ctrl.step(obs).ok
    res = ctrl.last_result
    assert res is not None and res.wall_slots.tolist() == [0]  # one wall, one slot (make)
    p, rb = ctrl.params, ctrl.robot
    nor, off, _ = ctrl.wall_half_planes(obs, res.wall_slots)
    pred = res.predicted[1:]
    axis = np.stack([-np.sin(pred[:, 2]), np.cos(pred[:, 2])], axis=1) * rb.capsule_half_length
    for end in (pred[:, :2] + axis, pred[:, :2] - axis):
        assert np.all(end @ nor[0] >= off[0] - 1e-6)
    # the half-plane holds the whole wall: its offset is that of the wall's nearest point
    gap = off[0] - rb.capsule_radius - p.margin - 0.1
    assert np.all(np.array([[3.0, -4.0], [7.0, 0.5]]) @ nor[0] <= gap + 1e-9)


def test_a_scenario_without_walls_builds_no_wall_rows() -> None:
    assert make(_scenario([4.0, 0.0])).n_wall_rows == 0
    assert NMPC().n_wall_rows == NMPC().params.steps * NMPCSettings().max_walls * 2


def test_far_and_surplus_obstacles_get_no_slot() -> None:
    ctrl = NMPC(settings=NMPCSettings(max_obstacles=2))
    positions = [[2.0, 1.0], [30.0, 0.0], [1.5, -1.0], [2.5, 0.0]]
    obstacles = Obstacles.from_arrays(positions, None, [0.2, 0.2, 0.2, 0.2])
    chosen = ctrl.select_obstacles(Observation.build([0.0, 0.0, 0.0, 0.0], [6.0, 0.0], obstacles))
    # the far one is irrelevant; of the three near ones the two nearest surfaces are kept
    assert chosen.tolist() == [0, 2]


def test_circle_model_also_avoids() -> None:
    obstacles = Obstacles.from_arrays([[2.5, 0.2]], None, [0.3])
    ctrl = NMPC(settings=NMPCSettings(capsule_model="circles"))
    cmd = ctrl.step(Observation.build([0.0, 0.0, 0.0, 0.0], [6.0, 0.0], obstacles))
    assert cmd.ok
    assert ctrl.n_collision_rows == ctrl.params.steps * 8 * ctrl.cover.count


# --------------------------------------------------------------------------- pieces


def test_symbolic_rollout_is_the_exact_arc_map() -> None:
    n, ts, v = 6, 0.35, 0.5
    x0, wr, wt = ca.SX.sym("x0", 4), ca.SX.sym("wr", n), ca.SX.sym("wt", n)
    states = _rollout_sx(x0, wr, wt, v, ts)
    fn = ca.Function("roll", [x0, wr, wt], [ca.vertcat(*[ca.horzcat(*s) for s in states])])
    rng = np.random.default_rng(3)
    for scale in (0.0, 1e-7, 1.0, 3.0):
        start = rng.normal(size=4)
        r, t = scale * rng.normal(size=n), scale * rng.normal(size=n)
        got = np.array(fn(start, r, t))
        np.testing.assert_allclose(got, rollout(start, r, t, v, ts), atol=1e-12)


def test_circle_cover_covers_the_capsule() -> None:
    rb = RobotSpec()
    cover = circle_cover(rb.capsule_half_length, rb.capsule_radius, 0.03)
    assert cover.radius - rb.capsule_radius <= 0.03
    rng = np.random.default_rng(0)
    pts = rng.uniform(-1.0, 1.0, size=(20000, 2))
    seg = np.abs(pts[:, 1]) - rb.capsule_half_length
    inside = np.hypot(pts[:, 0], np.maximum(seg, 0.0)) <= rb.capsule_radius
    centres = np.stack([np.zeros(cover.count), cover.offsets], axis=1)
    nearest = np.min(np.linalg.norm(pts[inside, None, :] - centres[None], axis=2), axis=1)
    assert np.all(nearest <= cover.radius + 1e-12)
    assert circle_cover(0.0, 0.3, 0.01).count == 1


@pytest.mark.parametrize("eps", [0.01, 0.02, 0.05])
def test_smooth_segment_distance_is_a_tight_lower_bound(eps: float) -> None:
    a = 0.44
    rng = np.random.default_rng(1)
    s, h = rng.uniform(-3.0, 3.0, 50000), rng.uniform(-2.0, 2.0, 50000)
    exact = h * h + np.maximum(np.abs(s) - a, 0.0) ** 2
    smooth = smooth_segment_distance_sq(s, h, a, eps)
    assert np.all(smooth <= exact + 1e-12)
    far = exact >= 0.3**2  # every constrained distance is at least r + margin
    gap = np.sqrt(exact[far]) - np.sqrt(smooth[far])
    assert np.max(gap) <= eps


def test_ipopt_status_mapping() -> None:
    assert ipopt_status("Solve_Succeeded") is SolveStatus.SOLVED
    assert ipopt_status("Solved_To_Acceptable_Level") is SolveStatus.SOLVED
    assert ipopt_status("Infeasible_Problem_Detected") is SolveStatus.INFEASIBLE
    assert ipopt_status("Maximum_Iterations_Exceeded") is SolveStatus.NOT_CONVERGED
    assert ipopt_status("Maximum_CpuTime_Exceeded") is SolveStatus.NOT_CONVERGED
    assert ipopt_status("Restoration_Failed") is SolveStatus.NOT_CONVERGED


@pytest.mark.parametrize(
    "kwargs",
    [{"Q_goal": -1.0}, {"max_obstacles": 0}, {"max_walls": -1}, {"capsule_model": "box"},
     {"max_cpu_time": 0.0},
     {"detour_angles": ()}, {"smoothing": math.nan}],
)
def test_settings_are_validated(kwargs: dict) -> None:
    with pytest.raises(ParameterError, match="nmpc"):
        NMPCSettings(**kwargs)
