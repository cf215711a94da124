"""Closed-loop behaviour: the paper's two cases, determinism, and safety on simple scenes."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from fpmpc.scenarios.generator import generate
from fpmpc.scenarios.scenario import load_scenario, scenario_from_dict
from fpmpc.sim.metrics import metrics
from fpmpc.sim.simulate import COLUMNS, TIMING_COLUMNS, Outcome, simulate


@pytest.fixture(scope="module")
def case1():
    sc = load_scenario("case1")
    return {m: simulate(sc, m) for m in ("proposed", "conventional")}


@pytest.fixture(scope="module")
def case2():
    sc = load_scenario("case2")
    return {m: simulate(sc, m) for m in ("proposed", "conventional")}


def test_case1_proposed_reaches_goal_with_clearance(case1):
    m = metrics(case1["proposed"])
    assert m["outcome"] == "reached_goal"
    assert m["min_clearance"] > 0.0


def test_case1_conventional_fails_before_second_obstacle(case1):
    traj = case1["conventional"]
    assert traj.outcome is Outcome.INFEASIBLE  # its optimisation fails, as in the paper
    assert traj.min_clearance > 0.0  # without touching anything
    assert 8.0 <= traj.event_time <= 18.0
    o2_x = traj.scenario.obstacles.positions[1, 0]
    assert traj.column("X")[-1] < o2_x  # it has not passed the second obstacle


def test_case1_proposed_moves_up_sooner(case1):
    """Time at which each run first reaches y = 0.2 m while passing the first obstacle."""

    def first_up(traj):
        y, t = traj.column("Y"), traj.column("t")
        return t[np.argmax(y > 0.2)] if np.any(y > 0.2) else math.inf

    assert first_up(case1["proposed"]) < first_up(case1["conventional"])


def test_case1_proposed_passes_behind_the_second_obstacle(case1):
    """O2 crosses downwards; passing behind it means crossing its track above it."""
    traj = case1["proposed"]
    sc = traj.scenario
    x_track = sc.obstacles.positions[1, 0]
    i = int(np.argmax(traj.column("X") >= x_track))
    assert traj.column("X")[i] >= x_track
    o2_y = sc.obstacles_at(traj.column("t")[i])[1, 1]
    assert traj.column("Y")[i] > o2_y + sc.obstacles.radii[1]


def test_case2_outcomes(case2):
    assert case2["proposed"].outcome is Outcome.REACHED_GOAL
    assert case2["proposed"].min_clearance > 0.0
    conv = case2["conventional"]
    assert conv.outcome is Outcome.INFEASIBLE and conv.min_clearance > 0.0
    o1_o2_x = conv.scenario.obstacles.positions[:2, 0].max()
    assert conv.column("X")[-1] > o1_o2_x  # it failed after passing O1 and O2


def test_case2_conventional_turns_at_least_twice_as_fast(case2):
    """The paper's Fig. 8: the conventional method's attitude input peaks far above the proposed
    method's (about four times there; docs/method.md 4.2 on how rare this is here)."""
    proposed, conventional = (metrics(case2[m])["max_abs_omega_r"] for m in ("proposed", "conventional"))
    assert conventional >= 2.0 * proposed > 0.0


def test_case2_proposed_passes_between_o1_and_o2_narrow_side_first(case2):
    traj = case2["proposed"]
    sc = traj.scenario
    t, x, y = traj.column("t"), traj.column("X"), traj.column("Y")
    i = int(np.argmax(x >= sc.obstacles.positions[:2, 0].mean() + sc.obstacles.velocities[0, 0] * t))
    o1, o2 = sc.obstacles_at(t[i])[:2]
    assert o2[1] < y[i] < o1[1]
    gap = float(np.linalg.norm(o1 - o2)) - sc.obstacles.radii[:2].sum()
    assert gap < sc.robot.width  # only a turn of attitude gets it through
    assert abs(math.cos(traj.column("theta_r")[i])) < 0.3


def test_same_scenario_same_trajectory_bit_for_bit():
    sc = load_scenario("case1")
    a, b = simulate(sc, "proposed"), simulate(sc, "proposed")
    cols = [i for i, c in enumerate(COLUMNS) if c not in TIMING_COLUMNS]
    assert np.array_equal(a.rows[:, cols], b.rows[:, cols])
    assert a.outcome is b.outcome and a.end_time == b.end_time


def _scene(obstacles, goal=(10.0, 0.0), duration=60.0):
    return scenario_from_dict({
        "name": "scene", "start": {"position": [0.0, 0.0]}, "goal": {"position": list(goal)},
        "obstacles": obstacles, "duration": duration,
    })


def test_free_space_goes_straight():
    traj = simulate(_scene([]), "proposed")
    m = metrics(traj)
    assert m["outcome"] == "reached_goal"
    assert m["path_length"] == pytest.approx(10.0 - 0.3, abs=0.05)
    assert m["time_to_goal"] == pytest.approx((10.0 - 0.3) / 0.5, abs=0.06)
    assert m["max_abs_omega_r"] < 1e-6 and m["max_abs_omega_t"] < 1e-6  # no twitch at arrival


@pytest.mark.parametrize("obstacles", [
    [{"position": [6.0, 0.1], "velocity": [-0.3, 0.0], "radius": 0.3}],  # head-on
    [{"position": [5.0, 3.0], "velocity": [0.0, -0.3], "radius": 0.3}],  # crossing
    [{"position": [4.0, 0.0], "velocity": [0.2, 0.0], "radius": 0.3}],  # overtaking
    [{"position": [3.0, 0.4], "radius": 0.3}, {"position": [5.0, -0.5], "radius": 0.3},
     {"position": [7.0, 0.6], "radius": 0.4}],  # static clutter
])
def test_proposed_reaches_the_goal_clear_of_simple_obstacles(obstacles):
    traj = simulate(_scene(obstacles), "proposed")
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.0
    assert traj.end_time < 25.0  # 19.4 s straight; a detour, not a stall


def test_collision_is_detected_on_the_true_rectangle():
    """A controller that ignores obstacles hits one placed on the straight path."""
    from fpmpc.method.controller import Command
    from fpmpc.method.qp import SolveStatus

    class Straight:
        def step(self, obs):
            return Command(0.0, 0.0, 0.5, 0.0, SolveStatus.SOLVED, None, 0.0)

    sc = _scene([{"position": [3.0, 0.0], "radius": 0.3}])
    traj = simulate(sc, controller=Straight())
    assert traj.outcome is Outcome.COLLISION
    # front face at X + 0.2 touches the circle at 3.0 - 0.3: X = 2.5, t = 5 s, within a 1 cm check
    assert traj.event_time == pytest.approx(5.0, abs=0.01 / 0.5 + 1e-9)
    assert traj.min_clearance <= 0.0


def test_angular_acceleration_limit_is_respected():
    """With alpha_r_max set, consecutive attitude inputs differ by at most alpha_r_max * period."""
    sc = load_scenario("case1")
    limited = sc.controller.replace(alpha_r_max=2.0)

    traj = simulate(dataclasses.replace(sc, controller=limited), "proposed")
    w = traj.column("omega_r")
    assert traj.outcome is Outcome.REACHED_GOAL
    assert np.max(np.abs(np.diff(w))) <= 2.0 * limited.control_period + 1e-7
    unlimited = simulate(sc, "proposed").column("omega_r")
    assert np.max(np.abs(np.diff(unlimited))) > 2.0 * limited.control_period  # the limit binds


def test_a_reorientation_in_free_space_turns_at_the_attitude_reference_rate():
    """Started 1.2 rad off the goal axis with nothing around, the robot turns at the reference
    rate (no bound asks for more); the paper's unshaped reference (inf) turns at the input limit."""

    sc = dataclasses.replace(_scene([]), start=np.array([0.0, 0.0, 1.2, -1.2]))
    p = sc.controller
    shaped = simulate(sc, "proposed")
    raw = simulate(dataclasses.replace(sc, controller=p.replace(attitude_ref_rate=math.inf)), "proposed")
    for traj in (shaped, raw):
        assert traj.outcome is Outcome.REACHED_GOAL
        assert abs(math.remainder(traj.column("theta_r")[-1], math.pi)) < 0.01  # faces the goal axis
    w_shaped, w_raw = (np.max(np.abs(t.column("omega_r"))) for t in (shaped, raw))
    assert w_shaped <= p.attitude_ref_rate + 1e-6
    assert w_shaped > 0.9 * p.attitude_ref_rate  # it does turn at about that rate
    assert w_raw == pytest.approx(p.omega_r_max)


def test_attitude_bounds_hold_between_the_steps_against_a_head_on_mover():
    """A generated head-on pass in which the attitude rides its bound: seen only at the steps,
    the obstacle left the bound to be broken between them (the rectangle came within a few
    millimetres); seen along its relative motion, the margin holds. Without ``escape_angle``,
    which takes the robot off this mover's path earlier, so that the pass rides the bound."""

    from fpmpc.scenarios.generator import generate

    (mapping,) = [m for m in generate("head_on", 29, 1) if m["name"] == "head_on-s1-028"]
    sc = scenario_from_dict({**mapping, "controller": {"fallback": "none", "escape_angle": 0.0}})
    p = sc.controller
    sampled = simulate(sc, "proposed")
    at_steps = simulate(dataclasses.replace(sc, controller=p.replace(attitude_motion_samples=1)),
                        "proposed")
    for traj in (sampled, at_steps):
        assert traj.outcome is Outcome.REACHED_GOAL
    assert at_steps.min_clearance < 0.2 * p.margin
    assert sampled.min_clearance >= p.margin - 0.01  # the margin, within the 1 cm collision checks


def test_a_goal_behind_an_obstacle_behind_the_robot_is_reached():
    """The robot drives away from the goal at the start and turns its direction of motion round
    at the input limit. Last period's plan then runs straight into the obstacle's prohibited
    range, whose nearer edge lies beyond what the direction can reach; the bounds must take the
    reachable side (the QP was infeasible at 0.05 s when they took the nearer one)."""
    traj = simulate(_scene([{"position": [-2.0, 0.5], "radius": 0.3}], goal=(-8.0, 0.0)),
                    "proposed")
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.0


def test_a_reachable_way_ahead_is_kept_when_the_longer_way_back_is_out_of_reach():
    """``static-s1-004`` at 4.0 s: the chain of allowed arcs behind the robot is one pose longer
    than the one ahead, and its first arc comes within reach of the direction of motion, but the
    bound it gives step 1 lies 0.007 rad beyond it; taking it made the QP infeasible (both
    methods). The channel now checks the link it bounds step 1 with, and the run arrives."""
    (mapping,) = [m for m in generate("static", 5, 1) if m["name"] == "static-s1-004"]
    for method in ("proposed", "conventional"):
        traj = simulate(scenario_from_dict(mapping), method)
        assert traj.outcome is Outcome.REACHED_GOAL, method
        assert traj.min_clearance > 0.0


def test_far_obstacles_give_way_when_the_horizon_has_no_direction_left():
    """``static-s1-023`` at 13.6 s: everything but a way back that the direction of motion cannot
    turn to in one step is prohibited, mostly by obstacles 0.5-1.5 m away. With the paper's hard
    prohibitions the run ends infeasible; with ``far_prohibitions: soft`` (the default) only the
    obstacles within one step's reach of the margin prohibit in such a period, and the robot
    arrives, no nearer than the margin to anything."""
    (mapping,) = [m for m in generate("static", 24, 1) if m["name"] == "static-s1-023"]
    sc = scenario_from_dict(mapping)
    hard = simulate(dataclasses.replace(sc, controller=sc.controller.replace(
        far_prohibitions="hard")), "proposed")
    assert hard.outcome is Outcome.INFEASIBLE and hard.min_clearance > 0.0
    soft = simulate(sc, "proposed")
    assert soft.outcome is Outcome.REACHED_GOAL
    assert soft.min_clearance >= sc.controller.margin - 0.01  # within the 1 cm collision checks


def test_escape_angle_gets_out_of_the_way_of_a_faster_mover_from_behind():
    """A mover at 1.2 m/s on the robot's line from behind. Its swept capsule soon covers the
    robot. Without ``escape_angle`` the half-plane within its margin lets the robot drive on along
    the line until the mover is upon it: the rotation QP then finds no attitude and the run ends
    infeasible, without contact. With it (the default) the robot leaves the line and arrives."""
    mover = [{"position": [-3.0, 0.0], "velocity": [1.2, 0.0], "radius": 0.3}]
    escaping = simulate(_scene(mover), "proposed")
    sc = _scene(mover)
    plain = simulate(dataclasses.replace(sc, controller=sc.controller.replace(escape_angle=0.0)),
                     "proposed")
    assert plain.outcome is Outcome.INFEASIBLE and plain.min_clearance > 0.0
    assert escaping.outcome is Outcome.REACHED_GOAL and escaping.min_clearance > 0.0


@pytest.mark.slow
def test_escape_is_dropped_in_a_period_whose_qp_it_would_leave_without_solution(monkeypatch):
    """In this aisle a walker faster than the robot comes within its margin where the walls leave
    no direction that leads out at ``escape_angle``: with the widening required, the run ended
    infeasible. The widening is a preference: in those periods the translation stage is run again
    without it, and the robot arrives."""
    from fpmpc.method import controller
    from fpmpc.scenarios.generator import generate

    (mapping,) = [m for m in generate("corridor", 19, 2) if m["name"] == "corridor-s2-018"]
    sc = scenario_from_dict(mapping)
    events = []  # ("first", widened, solved) per period, ("again", may widen) per further attempt
    period, stage = controller.period.period, controller.translation.translation_stage

    def first(*args):
        out = period(*args)
        if out.lo.shape[0]:  # the period's first translation attempt
            events.append(("first", out.widened, out.translation_qp[0] == 0))
        return out

    def again(*args):
        events.append(("again", args[-3] > 0.0))  # its escape_angle
        return stage(*args)

    monkeypatch.setattr(controller.period, "period", first)
    monkeypatch.setattr(controller.translation, "translation_stage", again)
    traj = simulate(sc, "proposed")
    assert traj.outcome is Outcome.REACHED_GOAL and traj.min_clearance > 0.0
    # some periods' widened first attempt had no solution, and the stage ran again without it
    assert ("first", True, False) in events
    assert all(e == ("again", False) for e in events if e[0] == "again")
    assert any(a == ("first", True, False) and b == ("again", False)
               for a, b in itertools.pairwise(events))
