"""The reachability reference on analytic cases, and the crowd metrics and their summary."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from fpmpc.cli import main
from fpmpc.errors import ParameterError
from fpmpc.experiments.bench import REACH_FILE, RECORD_FIELDS, summarize
from fpmpc.experiments.reachability import (
    SHAPES,
    VERDICTS,
    conservative_radius,
    optimistic_radius,
    reachability,
)
from fpmpc.model.robot import RobotSpec
from fpmpc.scenarios.generator import generate
from fpmpc.scenarios.scenario import scenario_from_dict
from fpmpc.sim.metrics import CLOSE_DISTANCE, close_time, metrics, stopped_time
from fpmpc.sim.simulate import COLUMNS, Outcome, SimulationSettings, Trajectory


def _scene(obstacles=(), walls=(), goal=(5.0, 0.0), duration=30.0):
    return scenario_from_dict({"name": "r", "start": {"position": [0.0, 0.0]},
                               "goal": {"position": list(goal)}, "obstacles": list(obstacles),
                               "walls": list(walls), "duration": duration})


def _wall(a, b, thickness=0.1):
    return {"from": list(a), "to": list(b), "thickness": thickness}


def test_shapes_bracket_the_rectangle():
    robot = RobotSpec()
    assert conservative_radius(robot) == pytest.approx(math.hypot(0.5, 0.2))
    assert optimistic_radius(robot) == pytest.approx(0.2)


def test_empty_scene_is_reachable_at_full_speed():
    for shape in SHAPES:
        r = reachability(_scene(), shape)
        assert r.verdict == "reachable"
        # along a grid axis the octagon's speed is cos(22.5 deg) v_max
        assert r.time == pytest.approx((5.0 - 0.3) / (0.5 * math.cos(math.pi / 8)), abs=0.2)
    diagonal = reachability(_scene(goal=(3.0, 3.0)), "optimistic")
    assert diagonal.time == pytest.approx((math.hypot(3, 3) - 0.3) / (0.5 * math.cos(math.pi / 8)), abs=0.25)
    oblique = reachability(_scene(goal=(4.0, 1.66)), "optimistic")  # 22.5 deg: the octagon's corner
    assert oblique.time >= (math.hypot(4.0, 1.66) - 0.3) / 0.5 - 0.1  # never faster than v_max


def test_person_walking_into_a_boxed_in_robot():
    box = [_wall((-1.2, -1.2), (1.2, -1.2)), _wall((1.2, -1.2), (1.2, 1.2)),
           _wall((1.2, 1.2), (-1.2, 1.2)), _wall((-1.2, 1.2), (-1.2, -1.2))]
    person = {"position": [4.0, 0.0], "velocity": [-1.0, 0.0], "radius": 0.3}
    covering = reachability(_scene([person], box), "conservative")
    assert covering.verdict == "doomed"
    # the disc flees to the far corners of its free core (|x|, |y| <= 0.61 m), which the person's
    # 0.839 m reach covers once the person is at x = -0.03 m, after 4.03 s
    assert 3.8 <= covering.time <= 4.1
    # the inscribed disc dodges aside (|y| > 0.5 m of 0.95 m free), but never leaves the box
    assert reachability(_scene([person], box), "optimistic").verdict == "survivable"
    # without the person, the box alone is survivable for both shapes
    assert {reachability(_scene([], box), s).verdict for s in SHAPES} == {"survivable"}


def test_wall_across_the_path_is_survivable():
    wall = [_wall((2.5, -40.0), (2.5, 40.0), 0.2)]
    for shape in SHAPES:
        assert reachability(_scene([], wall, duration=12.0), shape).verdict == "survivable"


def test_conservative_is_never_better_than_optimistic():
    rank = {v: k for k, v in enumerate(reversed(VERDICTS))}  # doomed 0 < survivable 1 < reachable 2
    scenes = [scenario_from_dict({**m, "duration": 35.0}) for m in generate("crowd", 2, seed=4)]
    door = [_wall((2.5, -40.0), (2.5, -0.45), 0.1), _wall((2.5, 0.45), (2.5, 40.0), 0.1)]  # 0.8 m free
    scenes.append(_scene([], door, duration=15.0))
    seen = set()
    for s in scenes:
        c, o = (reachability(s, shape) for shape in ("conservative", "optimistic"))
        assert rank[c.verdict] <= rank[o.verdict]
        if c.verdict == o.verdict == "reachable":
            assert c.time >= o.time
        seen.add((c.verdict, o.verdict))
    assert ("survivable", "reachable") in seen  # the door: only the inscribed disc fits


def test_parameters_are_checked():
    with pytest.raises(ParameterError, match="shape: unknown shape"):
        reachability(_scene(), "square")
    with pytest.raises(ParameterError, match="cell: must be a number > 0 m"):
        reachability(_scene(), cell=0.0)
    with pytest.raises(ParameterError, match="time_step: must be a number > 0 s"):
        reachability(_scene(), time_step=math.nan)


def test_cli_writes_the_table(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text("name: empty\nstart: {position: [0, 0]}\ngoal: {position: [3, 0]}\nduration: 20\n")
    assert main(["reachability", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "scenario,shape,radius,verdict,time,cells,steps"
    assert [line.split(",")[3] for line in lines[1:]] == ["reachable", "reachable"]
    assert main(["reachability", str(path), "--shapes", "round"]) == 2


# --------------------------------------------------------------------------- crowd metrics


def _trajectory(clearances, speeds, outcome=Outcome.TIMEOUT):
    n = len(clearances)
    rows = np.zeros((n, len(COLUMNS)))
    rows[:, COLUMNS.index("t")] = 0.1 * np.arange(n)
    rows[:, COLUMNS.index("clearance")] = clearances
    rows[:, COLUMNS.index("speed")] = speeds
    return Trajectory(_scene(), "proposed", SimulationSettings(), 0.1, rows, outcome, 0.1 * n, None,
                      float(min(clearances)), np.zeros((0, 2)))


def test_close_and_stopped_time_on_a_hand_made_trajectory():
    traj = _trajectory([1.0, 0.5, 0.19, 0.05, 0.3, 0.1], [0.5, 0.0, 0.0, 0.2, 0.5, 0.0])
    m = metrics(traj)
    assert m["close_time"] == pytest.approx(0.3)  # three periods began within 0.2 m
    assert m["stopped_time"] == pytest.approx(0.3)  # three periods commanded speed 0
    assert close_time(traj.rows, 0.1, distance=0.06) == pytest.approx(0.1)
    assert stopped_time(traj.rows[:0], 0.1) == 0.0
    assert CLOSE_DISTANCE == 0.2
    # the failed period of an infeasible run applied nothing and is not counted
    bad = metrics(_trajectory([1.0, 0.1], [0.5, 0.0], Outcome.INFEASIBLE))
    assert bad["stopped_time"] == 0.0 and bad["close_time"] == 0.0


def test_summary_joins_the_reference(tmp_path):
    outcomes = ["reached_goal", "collision", "collision_while_stopped", "timeout"]
    verdicts = [("reachable", "reachable"), ("survivable", "reachable"), ("doomed", "doomed"),
                ("reachable", "reachable")]
    with (tmp_path / "records.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=RECORD_FIELDS)
        w.writeheader()
        for i, o in enumerate(outcomes):
            w.writerow({**dict.fromkeys(RECORD_FIELDS, ""), "family": "eth", "seed": 1, "index": i,
                        "scenario": f"eth-s1-{i:03d}", "method": "proposed", "outcome": o,
                        "time_to_goal": 20.0, "path_length": 10.0,
                        "max_abs_omega_r": 0.1, "mean_abs_domega_r_dt": 0.0, "mean_abs_domega_t_dt": 0.0,
                        "close_time": 1.0 * i, "stopped_time": 2.0})
    with (tmp_path / REACH_FILE).open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["family", "scenario", "shape", "verdict"])
        for i, (c, o) in enumerate(verdicts):
            w.writerow(["eth", f"eth-s1-{i:03d}", "conservative", c])
            w.writerow(["eth", f"eth-s1-{i:03d}", "optimistic", o])
    (plain,) = summarize(tmp_path / "records.csv")
    assert plain["reachable_conservative"] is None and plain["close_time_mean"] == pytest.approx(1.5)
    (s,) = summarize(tmp_path / "records.csv", tmp_path / REACH_FILE)
    assert s["collision_rate"] == s["collision_while_stopped_rate"] == 0.25  # unchanged meaning
    assert (s["reachable_conservative"], s["reachable_optimistic"]) == (2, 3)
    assert s["reached_of_reachable"] == 0.5 and s["reached_of_reachable_optimistic"] == pytest.approx(1 / 3)
    assert s["avoidable"] == 3
    assert s["avoidable_collision_rate"] == pytest.approx(1 / 3)
    assert s["avoidable_collision_while_stopped_rate"] == 0.0
    assert s["stopped_time_mean"] == 2.0


def test_campaign_reference_file(tmp_path):
    from fpmpc.experiments.bench import LocalExecutor, campaign_reach

    path = campaign_reach(["zara01"], 1, 1, LocalExecutor(1), tmp_path, shapes=["optimistic"])
    assert path == tmp_path / REACH_FILE
    (row,) = csv.DictReader(path.open())
    assert (row["family"], row["scenario"], row["shape"]) == ("zara01", "zara01-s1-000", "optimistic")
    assert row["verdict"] in VERDICTS
