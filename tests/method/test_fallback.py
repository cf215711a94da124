"""Fallbacks when a horizon QP has no solution: none (the paper), brake and relax."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fpmpc.errors import ParameterError, ScenarioError
from fpmpc.method.controller import FPMPC, Command, Observation
from fpmpc.method.params import ControllerParams
from fpmpc.method.qp import SolveStatus
from fpmpc.methods import make_controller
from fpmpc.model.obstacles import Obstacles
from fpmpc.scenarios.generator import generate
from fpmpc.scenarios.scenario import load_scenario, scenario_from_dict
from fpmpc.sim.metrics import metrics
from fpmpc.sim.simulate import COLUMNS, FALLBACK_CODES, Outcome, simulate


def _with(scenario, **params):
    return dataclasses.replace(scenario, controller=scenario.controller.replace(**params))


@pytest.fixture(scope="module")
def crowd():
    """A generated crowd whose proposed run fails at 2.55 s without a fallback."""
    (mapping,) = [m for m in generate("crowd", 14, 1) if m["name"] == "crowd-s1-013"]
    return dataclasses.replace(scenario_from_dict(mapping), duration=30.0)


@pytest.fixture(scope="module")
def runs(crowd):
    return {fb: simulate(_with(crowd, fallback=fb), "proposed") for fb in ("none", "brake", "relax")}


def test_none_stops_the_run_as_infeasible(runs):
    traj = runs["none"]
    assert traj.outcome is Outcome.INFEASIBLE
    assert not np.any(traj.column("fallback"))
    assert metrics(traj)["fallback_steps"] == 0


def test_brake_keeps_computing_and_decelerates_within_its_limit(runs):
    traj = runs["brake"]
    p = traj.scenario.controller
    assert traj.outcome is Outcome.REACHED_GOAL and traj.min_clearance > 0.0
    assert traj.end_time > runs["none"].end_time
    speed, code = traj.column("speed"), traj.column("fallback")
    assert np.all((speed >= 0.0) & (speed <= traj.scenario.robot.speed))
    assert np.any(code == FALLBACK_CODES["brake"])
    dv = np.diff(speed)
    assert np.min(dv) >= -p.brake_decel * p.control_period - 1e-12
    assert np.max(dv) <= p.resume_accel * p.control_period + 1e-12
    braking = code[1:] == FALLBACK_CODES["brake"]
    assert np.all(dv[braking] <= 0.0)  # every fallback period slows down (or stays stopped)


@pytest.mark.slow
def test_brake_comes_to_a_full_stop_where_the_scene_needs_one():
    """A generated corridor whose proposed run fails at 14.85 s without a fallback; with ``brake``
    the robot stops completely, within the deceleration limit, and computes on."""
    (mapping,) = [m for m in generate("corridor", 4, 1) if m["name"] == "corridor-s1-003"]
    scene = dataclasses.replace(scenario_from_dict(mapping), duration=30.0)
    assert simulate(_with(scene, fallback="none"), "proposed").outcome is Outcome.INFEASIBLE
    traj = simulate(_with(scene, fallback="brake"), "proposed")
    speed, p = traj.column("speed"), traj.scenario.controller
    # it computes on to the end of the run, clear of everything (it is still 2 m short of the goal)
    assert traj.outcome is Outcome.TIMEOUT and traj.end_time == pytest.approx(30.0)
    assert traj.min_clearance > 0.0
    assert np.min(speed) == 0.0
    assert np.min(np.diff(speed)) >= -p.brake_decel * p.control_period - 1e-12


def test_brake_resumes_when_the_problem_is_feasible_again(runs):
    speed, code = runs["brake"].column("speed"), runs["brake"].column("fallback")
    resumed = np.flatnonzero((code[1:] == 0) & (code[:-1] > 0)) + 1
    assert resumed.size  # a solved period after a fallback one
    i = int(resumed[0])
    assert speed[i] > speed[i - 1] or speed[i - 1] == runs["brake"].scenario.robot.speed


class _Recording:
    """Passes on the commands of ``inner`` and keeps them."""

    def __init__(self, inner) -> None:
        self.inner, self.commands = inner, []

    def step(self, obs: Observation) -> Command:
        cmd = self.inner.step(obs)
        self.commands.append(cmd)
        return cmd


def test_fallback_metrics_count_the_commands_of_the_fallback(crowd):
    """The metrics against what the controller did (its commands, not the recorded columns): in
    this crowd the fallback acts in two periods of 0.05 s, and only relax enters prohibited
    directions."""
    for fb in ("brake", "relax"):
        sc = _with(crowd, fallback=fb)
        recording = _Recording(make_controller(sc, "proposed"))
        m = metrics(simulate(sc, controller=recording))
        given = [c for c in recording.commands if c.fallback == fb]
        assert m["fallback_steps"] == len(given) == 2
        assert m["fallback_time"] == pytest.approx(0.1)
        deepest = max(c.relaxation for c in given)
        assert m["max_relaxation"] == pytest.approx(deepest)
        assert (deepest > 0.1) if fb == "relax" else (deepest == 0.0)


def test_relax_reports_the_violation_and_keeps_the_speed(runs):
    traj = runs["relax"]
    code, relax = traj.column("fallback"), traj.column("relaxation")
    assert np.any(code == FALLBACK_CODES["relax"])
    assert np.all(relax[code == 0] == 0.0)
    assert np.all(relax >= 0.0)
    # relax drives on; only its last resort (a failed soft QP) brakes
    relaxed = code == FALLBACK_CODES["relax"]
    assert np.all(traj.column("speed")[relaxed] == traj.scenario.robot.speed)


def test_relax_equals_the_hard_solution_when_feasible():
    """The exact penalty changes nothing where the hard problem has a solution (the separation
    monitor, which only runs with a fallback, is switched off to compare like with like)."""
    sc = load_scenario("case1")
    hard = simulate(sc, "proposed")
    soft = simulate(_with(sc, fallback="relax", separation="off"), "proposed")
    assert not np.any(soft.column("fallback"))
    np.testing.assert_array_equal(hard.rows[:, 1:10], soft.rows[:, 1:10])


def _blocked_ahead(fallback: str) -> Command:
    """A circle just ahead: at the first predicted pose every attitude touches it."""
    ctrl = FPMPC(params=ControllerParams(fallback=fallback))
    obstacles = Obstacles.from_arrays([[0.45, 0.0]], None, [0.1])
    return ctrl.step(Observation.build([0.0, 0.0, 0.0, 0.0], [10.0, 0.0], obstacles))


def test_brake_when_rotation_fails_slows_and_turns_away():
    cmd = _blocked_ahead("brake")
    p = ControllerParams()
    assert cmd.failed_stage == "rotation" and cmd.status is not SolveStatus.SOLVED
    assert cmd.fallback == "brake" and cmd.applicable
    assert cmd.speed == pytest.approx(0.5 - p.brake_decel * p.control_period)
    # the narrow side already faces the circle (the safest attitude): no turn of attitude, and the
    # direction of motion turns away from the circle as fast as it may
    assert cmd.omega_r == pytest.approx(0.0)
    assert abs(cmd.omega_t) == pytest.approx(p.omega_t_max)


def test_none_command_is_not_applicable():
    cmd = _blocked_ahead("none")
    assert not cmd.ok and not cmd.applicable and cmd.fallback is None


def test_relax_when_rotation_fails_solves_a_soft_problem():
    cmd = _blocked_ahead("relax")
    assert cmd.fallback in ("relax", "brake") and cmd.applicable


def test_relax_when_rotation_fails_keeps_driving_and_reports_the_violation():
    """The soft rotation QP is solved (not the brake's last resort): full speed, bounds violated."""
    cmd = _blocked_ahead("relax")
    assert cmd.fallback == "relax" and cmd.status is SolveStatus.SOLVED
    assert cmd.speed == 0.5  # v_c of the default robot: relax does not slow down
    assert cmd.relaxation > 0.0


def test_safest_attitude_turns_the_narrow_side_to_a_close_obstacle():
    from fpmpc.method.fallback import safest_attitude
    from fpmpc.model.obstacles import Walls
    from fpmpc.model.robot import RobotSpec

    robot = RobotSpec()
    side = Obstacles.from_arrays([[0.0, 0.62]], None, [0.1])  # 0.02 m from the wide side
    theta = safest_attitude(robot, np.zeros(4), side, Walls.empty(), 72)
    assert abs(theta) == pytest.approx(np.pi / 2)
    assert safest_attitude(robot, np.zeros(4), Obstacles.from_arrays([], None, []), Walls.empty(), 72) == 0.0


class _Parked:
    """Stands still (speed 0, no turning): anything that hits it does so on its own."""

    def __init__(self, speed: float) -> None:
        self.speed = speed

    def step(self, obs: Observation) -> Command:
        return Command(0.0, 0.0, self.speed, 0.0, SolveStatus.SOLVED, None, 0.0, speed=self.speed)


@pytest.mark.parametrize(("speed", "outcome"), [(0.0, Outcome.COLLISION_WHILE_STOPPED),
                                                 (0.5, Outcome.COLLISION)])
def test_collision_while_stopped_is_reported_apart(speed, outcome):
    sc = scenario_from_dict({
        "name": "rammed", "start": {"position": [0.0, 0.0]}, "goal": {"position": [10.0, 0.0]},
        "obstacles": [{"position": [4.0, 0.0], "velocity": [-0.5, 0.0], "radius": 0.3}],
        "duration": 10.0,
    })
    traj = simulate(sc, controller=_Parked(speed))
    assert traj.outcome is outcome
    assert metrics(traj)["collision_while_stopped"] is (outcome is Outcome.COLLISION_WHILE_STOPPED)
    assert "speed" in COLUMNS


def test_fallback_is_chosen_by_name_and_checked():
    assert ControllerParams().fallback == "none"  # the API default: a failure is reported
    assert load_scenario("case1").controller.fallback == "none"  # the paper's, for reproduction
    with pytest.raises(ParameterError, match=r"^controller\.fallback: must be one of none, brake, relax"):
        ControllerParams(fallback="stop")
    base = {"name": "x", "start": {"position": [0, 0]}, "goal": {"position": [5, 0]}}
    with pytest.raises(ScenarioError, match=r"^controller\.fallback"):
        scenario_from_dict({**base, "controller": {"fallback": 3}})
    assert scenario_from_dict({**base, "controller": {"fallback": "relax"}}).controller.fallback == "relax"


def test_by_default_the_robot_drives_on_where_braking_would_stand_in_a_movers_way():
    """``crossing-s1-022`` without a fallback in its file: the default (``none``) drives through
    and arrives; ``brake``'s separation monitor stops the robot for a mover, which then runs into
    the standing robot (obstacles do not react)."""
    (mapping,) = [m for m in generate("crossing", 23, 1) if m["name"] == "crossing-s1-022"]
    assert "fallback" not in mapping["controller"]
    default = simulate(scenario_from_dict(mapping), "proposed")
    assert default.outcome is Outcome.REACHED_GOAL and default.min_clearance > 0.0
    braking = simulate(_with(scenario_from_dict(mapping), fallback="brake"), "proposed")
    assert braking.outcome is Outcome.COLLISION_WHILE_STOPPED


def test_separation_speed_is_the_root_of_the_stopping_condition():
    from fpmpc.method.fallback import separation_speed
    from fpmpc.model.robot import RobotSpec

    robot, decel, margin = RobotSpec(), 1.0, 0.2
    state = np.zeros(4)  # driving along +x
    walker = Obstacles.from_arrays([[3.0, 0.0]], [[-0.6, 0.0]], [0.3])  # head-on, 2.5 m clearance
    v = separation_speed(robot, state, 0.5, walker, decel, margin)
    c = 3.0 - 0.3 - robot.half_depth - margin
    assert v**2 / (2 * decel) + 0.6 * v / decel == pytest.approx(c)
    # standing still, only the walker closes the gap
    assert separation_speed(robot, state, 0.0, walker, decel, margin) == pytest.approx(c * decel / 0.6)
    # moving away, standing, or already too close
    away = Obstacles.from_arrays([[3.0, 0.0]], [[0.6, 0.0]], [0.3])
    assert separation_speed(robot, state, 0.5, away, decel, margin) == pytest.approx(np.sqrt(2 * decel * c))
    assert separation_speed(robot, state, 0.0, away, decel, margin) == np.inf  # standing, not closing
    assert separation_speed(robot, state, 0.5, Obstacles.from_arrays([[3.0, 0.0]], None, [0.3]),
                            decel, margin) == np.inf
    close = Obstacles.from_arrays([[0.6, 0.0]], [[-0.1, 0.0]], [0.3])
    assert separation_speed(robot, state, 0.5, close, decel, margin) == 0.0
    # a mover within the margin stops the robot even when it heads away and the robot drives off;
    # a standing obstacle that close is the MPC's
    behind = Obstacles.from_arrays([[-0.6, 0.0]], [[-0.5, 0.0]], [0.3])
    assert separation_speed(robot, state, 0.5, behind, decel, margin, 0.1) == 0.0
    standing = Obstacles.from_arrays([[-0.6, 0.0]], [[-0.05, 0.0]], [0.3])
    assert separation_speed(robot, state, 0.5, standing, decel, margin, 0.1) == np.inf


def test_brake_stands_still_before_a_walker_in_a_dead_end():
    """A walker comes down a dead-end aisle that is too narrow to pass it: the robot must be
    standing when it arrives (a collision while stopped, not one caused while moving)."""
    walls = [{"from": [-0.8, 0.9], "to": [11.0, 0.9], "thickness": 0.2},
             {"from": [-0.8, -0.9], "to": [11.0, -0.9], "thickness": 0.2},
             {"from": [-0.8, -0.9], "to": [-0.8, 0.9], "thickness": 0.2}]
    sc = scenario_from_dict({
        "name": "dead-end", "start": {"position": [0.0, 0.0]}, "goal": {"position": [10.0, 0.0]},
        "walls": walls, "obstacles": [{"position": [7.0, 0.0], "velocity": [-0.6, 0.0], "radius": 0.25}],
        "duration": 20.0, "controller": {"fallback": "brake"},
    })
    traj = simulate(sc, "proposed")
    assert traj.outcome is Outcome.COLLISION_WHILE_STOPPED
    assert traj.column("speed")[-1] == 0.0 and np.any(traj.column("fallback") == FALLBACK_CODES["brake"])
    assert metrics(traj)["collision_while_stopped"] is True


def test_contacts_are_counted_when_the_run_goes_on():
    from fpmpc.sim.simulate import SimulationSettings

    sc = scenario_from_dict({
        "name": "through", "start": {"position": [0.0, 0.0]}, "goal": {"position": [10.0, 0.0]},
        "obstacles": [{"position": [3.0, 0.0], "radius": 0.3}], "duration": 12.0,
    })
    traj = simulate(sc, controller=_Parked(0.5), settings=SimulationSettings(stop_at_collision=False))
    # the robot drives through the obstacle and on, and is 4 m short of the goal at the end
    assert traj.outcome is Outcome.TIMEOUT and traj.end_time == pytest.approx(12.0)
    assert (traj.contacts_moving, traj.contacts_stopped) == (1, 0)  # one contact, however long
    assert metrics(traj)["contacts_moving"] == 1
