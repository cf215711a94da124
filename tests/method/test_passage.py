"""Narrow passages: the robot turns its narrow profile into the way through a gap."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fpmpc.scenarios.scenario import scenario_from_dict
from fpmpc.sim.simulate import Outcome, simulate


def _wall_with_gap(gap: float):
    """A straight wall of circles across the path at x = 5 m with one free gap of ``gap`` metres."""
    r, pitch = 0.3, 0.65
    half = gap / 2 + r
    ys = [half + k * pitch for k in range(8)]
    obstacles = [{"position": [5.0, s * y], "radius": r} for y in ys for s in (1.0, -1.0)]
    return scenario_from_dict({
        "name": f"gap-{gap}", "start": {"position": [0.0, 0.0]}, "goal": {"position": [10.0, 0.0]},
        "obstacles": obstacles, "duration": 40.0,
    })


def test_proposed_turns_to_pass_a_gap_narrower_than_its_width():
    traj = simulate(_wall_with_gap(0.85), "proposed")
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.0
    # it went through the gap (not round the wall) with its body y axis along the way
    x, y, theta = traj.column("X"), traj.column("Y"), traj.column("theta_r")
    i = int(np.argmin(np.abs(x - 5.0)))
    assert abs(y[i]) < 0.425
    assert abs(math.cos(theta[i])) < 0.2


def test_without_the_passage_rule_the_robot_does_not_get_through():
    sc = _wall_with_gap(0.85)
    plain = dataclasses.replace(sc, controller=sc.controller.replace(passage_gain=math.inf))
    traj = simulate(plain, "proposed")
    # it stays in front of the wall (at x = 5 m, 5.3 m to either side) until the run times out
    assert traj.outcome is Outcome.TIMEOUT and traj.end_time == pytest.approx(40.0)
    assert traj.min_clearance > 0.0
    assert np.max(traj.column("X")) < 5.0 - 0.3


def _two_post_gap(lookahead: float):
    """Two standing posts 1.4 m apart (centres) at x = 4.5 m, straight ahead: a 0.8 m gap."""
    return scenario_from_dict({
        "name": "posts", "start": {"position": [0.0, 0.0]}, "goal": {"position": [12.0, 0.0]},
        "obstacles": [{"position": [4.5, 0.7], "radius": 0.3}, {"position": [4.5, -0.7], "radius": 0.3}],
        "duration": 40.0, "controller": {"passage_lookahead": lookahead},
    })


def test_looking_ahead_turns_before_the_horizon_has_committed_to_a_detour():
    """Checked only where the posts already prohibit directions, the gap is found after the
    translation has chosen the way round; with the look-ahead the robot turns in time and goes
    straight through."""
    late, early = (simulate(_two_post_gap(a), "proposed") for a in (0.0, 1.75))
    for traj in (late, early):
        assert traj.outcome is Outcome.REACHED_GOAL and traj.min_clearance > 0.0
    at_posts = [int(np.argmin(np.abs(t.column("X") - 4.5))) for t in (late, early)]
    y_late, y_early = (t.column("Y")[i] for t, i in zip((late, early), at_posts, strict=True))
    assert abs(y_late) > 0.7  # round a post
    assert abs(y_early) < 0.1  # between them
    assert abs(math.cos(early.column("theta_r")[at_posts[1]])) < 0.2  # narrow side first


def test_the_look_ahead_leaves_time_for_the_quarter_turn_at_the_ramp_rate():
    """A 0.6 m gap leaves 0.084 m beside the capsule (0.416 m) and its two margins. The quarter turn
    at ``attitude_ref_rate`` takes 1.75 m of travel: looking one horizon (1.75 m) ahead, the robot
    is still turning when its horizon reaches the wall and it never gets in; with the default it
    has turned by then and drives straight through."""
    sc = _wall_with_gap(0.6)
    short = simulate(dataclasses.replace(sc, controller=sc.controller.replace(passage_lookahead=1.75)),
                     "proposed")
    assert short.outcome is Outcome.TIMEOUT and short.min_clearance > 0.0
    assert np.max(short.column("X")) < 5.0 - 0.3  # never in the gap
    traj = simulate(sc, "proposed")
    assert traj.outcome is Outcome.REACHED_GOAL and traj.min_clearance > 0.0
    x, y, theta = traj.column("X"), traj.column("Y"), traj.column("theta_r")
    i = int(np.argmin(np.abs(x - 5.0)))
    assert abs(y[i]) < 0.1 and abs(math.cos(theta[i])) < 0.1
