"""The closed loop with non-constant motion, noisy sensing, streaming and patrols."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fpmpc.method.controller import Command
from fpmpc.method.qp import SolveStatus
from fpmpc.scenarios.scenario import scenario_from_dict
from fpmpc.sim.metrics import metrics
from fpmpc.sim.simulate import COLUMNS, TIMING_COLUMNS, Outcome, SimulationSettings, simulate

KEEP = [i for i, c in enumerate(COLUMNS) if c not in TIMING_COLUMNS]


def _scene(obstacles, sensing=None, duration=40.0, **extra):
    mapping = {"name": "scene", "start": {"position": [0.0, 0.0]}, "goal": {"position": [10.0, 0.0]},
               "obstacles": obstacles, "duration": duration, **extra}
    if sensing is not None:
        mapping["sensing"] = sensing
    return scenario_from_dict(mapping)


CROSSER = {"position": [5.0, 4.0], "velocity": [0.0, -0.4], "radius": 0.3}
NOISY = {"position_noise": 0.05, "velocity": "estimated", "latency": 0.1, "seed": 3}


class _Straight:
    def step(self, obs):
        return Command(0.0, 0.0, 0.5, 0.0, SolveStatus.SOLVED, None, 0.0)


def test_noisy_runs_are_deterministic_for_a_seed():
    a = simulate(_scene([CROSSER], NOISY), "proposed")
    b = simulate(_scene([CROSSER], NOISY), "proposed")
    np.testing.assert_array_equal(a.rows[:, KEEP], b.rows[:, KEEP])
    c = simulate(_scene([CROSSER], {**NOISY, "seed": 4}), "proposed")
    assert c.rows.shape != a.rows.shape or not np.array_equal(c.rows[:, KEEP], a.rows[:, KEEP])


def test_estimated_obstacles_reach_the_diagnostics_with_their_covariance():
    traj = simulate(dataclasses.replace(_scene([CROSSER], NOISY), duration=3.0), "proposed")
    seen = traj.diagnostics[-1].observed
    assert seen.covariance is not None and seen.covariance.shape == (1, 4, 4)
    np.testing.assert_allclose(seen.covariance, np.swapaxes(seen.covariance, 1, 2))
    truth = traj.scenario.velocities_at(traj.rows[-1, 0])
    assert np.linalg.norm(seen.velocities - truth) < 0.3  # the filter has found the velocity
    known = simulate(dataclasses.replace(_scene([CROSSER]), duration=1.0), "proposed")
    assert known.diagnostics[-1].observed.covariance is None


def test_uncertain_obstacles_are_grown_by_their_position_std():
    from fpmpc.method.controller import FPMPC, Observation
    from fpmpc.model.obstacles import Obstacles

    cov = np.zeros((1, 4, 4))
    cov[0, :2, :2] = np.diag([0.01, 0.04])  # std 0.1 and 0.2 m: grows by 2 * 0.2
    ctrl = FPMPC()
    obs = Observation.build([0, 0, 0, 0], [10, 0], Obstacles.from_arrays([[3.0, 0.0]], None, [0.3], cov))
    diag = ctrl.step(obs).diagnostics
    assert diag.observed.radii[0] == 0.3  # what was seen, unchanged ...
    bigger = Obstacles.from_arrays([[3.0, 0.0]], None, [0.7])
    plain = FPMPC().step(Observation.build([0, 0, 0, 0], [10, 0], bigger))
    # ... and planned around as a 0.7 m circle
    np.testing.assert_allclose(diag.psi_bounds, plain.diagnostics.psi_bounds)


def test_waypoint_obstacles_move_as_written_in_the_collision_checks():
    """A walker stops on the path at t = 2 s and waits there: the straight robot hits it."""
    walker = {"radius": 0.3, "motion": {"type": "waypoints",
                                        "points": [[0.0, 4.0, 3.0], [2.0, 4.0, 0.0], [100.0, 4.0, 0.0]]}}
    traj = simulate(_scene([walker]), controller=_Straight())
    assert traj.outcome is Outcome.COLLISION
    assert traj.event_time == pytest.approx((4.0 - 0.3 - 0.2) / 0.5, abs=0.03)


def test_weaving_obstacles_are_where_the_sinusoid_says():
    weaver = {"position": [6.0, 0.0], "velocity": [-0.2, 0.0], "radius": 0.2,
              "motion": {"type": "weave", "amplitude": 1.0, "period": 8.0}}
    sc = _scene([weaver])
    p = sc.obstacles_at(2.0)[0]
    np.testing.assert_allclose(p, [6.0 - 0.4, -1.0])  # the normal of -x is -y; sin(pi/2) = 1
    traj = simulate(sc, "proposed")
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.0


def test_streaming_sink_sees_every_period_without_recording():
    seen: list[int] = []
    cfg = SimulationSettings(record_diagnostics=False, record_path=False,
                             diagnostics_sink=lambda i, d: seen.append(i))
    traj = simulate(_scene([CROSSER]), "proposed", cfg)
    assert traj.diagnostics == [] and traj.path.shape == (1, 2)
    assert seen == list(range(traj.rows.shape[0]))
    full = simulate(_scene([CROSSER]), "proposed")
    assert traj.path_length == pytest.approx(metrics(full)["path_length"])  # accumulated anyway
    np.testing.assert_array_equal(traj.rows[:, KEEP], full.rows[:, KEEP])


def test_patrol_turns_round_at_each_goal():
    sc = dataclasses.replace(_scene([]), duration=60.0)
    traj = simulate(sc, "proposed", SimulationSettings(patrol=True, record_diagnostics=False))
    assert traj.outcome is Outcome.TIMEOUT and traj.end_time == pytest.approx(60.0, abs=0.06)
    assert metrics(traj)["goals_reached"] >= 2
    x = traj.column("X")
    assert x.max() > 9.5 and x[-1] < x.max()  # it went out and came back


def test_the_readme_scenario_example_loads():
    from pathlib import Path

    import yaml

    text = (Path(__file__).parents[2] / "README.md").read_text()
    block = text.split("### Scenario files (schema version 1)")[1].split("```yaml")[1].split("```")[0]
    sc = scenario_from_dict(yaml.safe_load(block))
    assert sc.walls.count == 1 and sc.true_motion.kinds == ("constant", "weave", "waypoints")
    assert sc.sensing.velocity == "estimated" and sc.controller.fallback == "brake"
