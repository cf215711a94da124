"""fpmpc in ir-sim: the conversion both ways, and runs in small worlds, headless."""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

pytest.importorskip("irsim")

from fpmpc.cli import main
from fpmpc.errors import MissingDependencyError, ScenarioError
from fpmpc.integrations import irsim as integration
from fpmpc.integrations.irsim.convert import scenario_to_world, world_to_scenario
from fpmpc.integrations.irsim.run import IrsimSettings, run_world
from fpmpc.integrations.irsim.world import EDGE_THICKNESS, open_env, others, read_obstacles, read_walls
from fpmpc.model.robot import step as robot_step
from fpmpc.scenarios.scenario import scenario_from_dict, scenario_to_dict
from fpmpc.sim.metrics import metrics
from fpmpc.sim.simulate import COLUMNS, TIMING_COLUMNS, Outcome

WORLDS = Path(__file__).resolve().parents[2] / "data" / "irsim"

SCENARIO: dict[str, Any] = {
    "name": "two-movers",
    "description": "a crosser, a standing post, an oncoming mover and a wall",
    "robot": {"width": 1.0, "depth": 0.4, "speed": 0.5},
    "start": {"position": [0.0, 0.0], "theta_r": 0.3, "theta_t": -0.2},
    "goal": {"position": [8.0, 0.0], "tolerance": 0.25},
    "obstacles": [
        {"position": [4.0, 3.0], "velocity": [0.0, -0.3], "radius": 0.3},
        {"position": [2.5, -2.0], "velocity": [0.0, 0.0], "radius": 0.4},
        {"position": [11.0, 0.5], "velocity": [-0.25, 0.05], "radius": 0.25},
    ],
    "walls": [{"from": [-1.0, -3.0], "to": [9.0, -3.0], "thickness": 0.2}],
    "duration": 40.0,
    "controller": {"control_period": 0.1, "fallback": "brake"},
}


def _write(path: Path, data: dict[str, Any]) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _close(a: Any, b: Any, where: str = "") -> None:
    """Equal mappings, numbers to 1e-9."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), (where, a, b)
        for k in a:
            _close(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), (where, a, b)
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{where}[{i}]")
    elif isinstance(a, float | int) and not isinstance(a, bool):
        assert b == pytest.approx(a, abs=1e-9), (where, a, b)
    else:
        assert a == b, (where, a, b)


def test_scenario_to_world_and_back_is_the_same_scenario(tmp_path: Path) -> None:
    original = scenario_from_dict(SCENARIO)
    world, notes = scenario_to_world(original)
    assert world["robot"][0]["kinematics"] == {"name": "omni_angular"}
    assert world["robot"][0]["shape"] == {"name": "rectangle", "length": 0.4, "width": 1.0}
    assert world["world"]["step_time"] == 0.1
    assert notes == ["walls: written as each capsule's bounding rectangle (ir-sim sees its square corners)"]
    back, _ = world_to_scenario(_write(tmp_path / "world.yaml", world))
    _close(scenario_to_dict(original), scenario_to_dict(scenario_from_dict(back)))


def test_example_world_to_scenario_and_back_is_a_fixed_point(tmp_path: Path) -> None:
    first, notes = world_to_scenario(WORLDS / "cbf_world_dynamic.yaml")
    assert first["robot"] == {"width": 1.0, "depth": 0.4, "speed": 0.8}  # an omni robot's vel_max
    assert first["goal"] == {"position": [9.0, 9.0], "tolerance": pytest.approx(0.2)}
    assert len(first["obstacles"]) == 17
    # the first obstacle dashes from (8.2, 2.2) to (2.2, 8.2) at 0.35 m/s, then stands
    assert np.array(first["obstacles"][0]["motion"]["points"]) == pytest.approx(
        np.array([[0.0, 8.2, 2.2], [6.0 * math.sqrt(2.0) / 0.35, 2.2, 8.2]]))
    assert notes == ["robot: a circle in ir-sim; fpmpc drives a 1 x 0.4 m rectangle"]
    world, _ = scenario_to_world(scenario_from_dict(first))
    second, _ = world_to_scenario(_write(tmp_path / "again.yaml", world))
    first["description"] = second["description"]  # the custom block keeps the first one's name
    _close(scenario_to_dict(scenario_from_dict(first)), scenario_to_dict(scenario_from_dict(second)))


def test_lossy_fields_are_named(tmp_path: Path) -> None:
    data = {**SCENARIO, "obstacles": [
        {"position": [4.0, 3.0], "velocity": [0.0, -0.3], "radius": 0.3,
         "motion": {"type": "weave", "amplitude": 0.5, "period": 4.0}},
        {"radius": 0.3, "motion": {"type": "waypoints", "points": [[0, 6, 3], [2, 6, 2], [12, 6, 0]]}}]}
    world, notes = scenario_to_world(scenario_from_dict(data))
    assert any(n.startswith("obstacles[0]: weave has no ir-sim equivalent") for n in notes)
    assert any(n.startswith("obstacles[1]: waypoints at varying speeds") for n in notes)
    assert world["obstacle"][1]["vel_max"] == pytest.approx([0.25, 0.25])  # 3 m in 12 s


def test_reactive_pedestrians_walk_with_ir_sims_reactive_behaviours(tmp_path: Path) -> None:
    data = {**SCENARIO, "walls": [], "duration": 8.0, "obstacles": [
        {"position": [4.0, 3.0], "radius": 0.3,
         "motion": {"type": "orca", "goals": [[4.0, -3.0]], "speed": 0.5, "sees_robot": False}},
        {"position": [8.0, 2.0], "radius": 0.25,
         "motion": {"type": "social_force", "goals": [[8.0, -2.0], [6.0, -2.0]], "speed": 0.4,
                    "dwell": 1.0, "loop": True}}],
        "reactive": {"arrival_tolerance": 0.3}}
    world, notes = scenario_to_world(scenario_from_dict(data))
    orca, sfm = world["obstacle"]
    assert orca["behavior"] == {"name": "rvo", "vxmax": 0.5, "vymax": 0.5}
    assert orca["goal"] == [4.0, -3.0, 0.0] and orca["goal_threshold"] == 0.3
    assert sfm["behavior"] == {"name": "sfm", "vmax": 0.4, "loop": True}
    assert sfm["goal"] == [[8.0, -2.0, 0.0], [6.0, -2.0, 0.0]]
    assert notes[0].startswith("obstacles[0]: orca written as ir-sim's rvo behaviour")
    assert "does not see the robot" in notes[0] and "dwell of 1 s" in notes[1]
    traj = run_world(_write(tmp_path / "reactive.yaml", world)).trajectory
    walked = traj.scenario.obstacles_at(np.array([0.0, 6.0]))
    assert walked[1, 0, 1] < walked[0, 0, 1] - 1.5  # ir-sim walked the ORCA pedestrian to its goal
    assert walked[1, 1, 1] < walked[0, 1, 1] - 1.0


def test_shapes_map_to_walls_and_covering_circles(tmp_path: Path) -> None:
    world = {
        "world": {"height": 10, "width": 10, "step_time": 0.1},
        "robot": [{"kinematics": {"name": "omni"}, "shape": {"name": "circle", "radius": 0.2},
                   "state": [1, 1, 0], "goal": [9, 1, 0]}],
        "obstacle": [
            {"shape": {"name": "rectangle", "length": 2.2, "width": 0.2}, "state": [5, 5, 0.5]},
            {"shape": {"name": "polygon", "vertices": [[6, 7], [7, 7], [7, 8]]}},
            {"kinematics": {"name": "omni"}, "shape": {"name": "rectangle", "length": 0.6, "width": 0.8},
             "state": [3, 8, 0]},
            {"shape": {"name": "circle", "radius": 0.3}, "state": [8, 8, 0], "unobstructed": True},
        ],
    }
    env = open_env(_write(tmp_path / "shapes.yaml", world))
    objects = others(env, env.robot)
    walls = read_walls(objects)
    assert walls.count == 1 + 3
    d = np.array([math.cos(0.5), math.sin(0.5)])
    assert walls.starts[0] == pytest.approx(np.array([5.0, 5.0]) - d)  # inset by half the 0.2 m
    assert walls.ends[0] == pytest.approx(np.array([5.0, 5.0]) + d)
    assert walls.thickness.tolist() == pytest.approx([0.2, EDGE_THICKNESS, EDGE_THICKNESS, EDGE_THICKNESS])
    seen = read_obstacles(objects)  # the moving rectangle; the unobstructed circle is ignored
    assert seen.count == 1
    assert seen.positions[0] == pytest.approx([3.0, 8.0])
    assert seen.radii[0] == pytest.approx(0.5)  # half the 0.6 x 0.8 diagonal


def test_run_in_a_small_world_reaches_the_goal_and_ir_sim_moves_the_crosser(tmp_path: Path) -> None:
    data = {**SCENARIO, "walls": [], "controller": {"control_period": 0.1}}
    world, _ = scenario_to_world(scenario_from_dict(data))
    run = run_world(_write(tmp_path / "small.yaml", world))
    traj = run.trajectory
    record = metrics(traj)
    assert traj.outcome is Outcome.REACHED_GOAL, record
    assert record["min_clearance"] > 0.0
    assert np.linalg.norm(traj.path[-1] - traj.scenario.goal) <= 0.25
    # the crosser moved as ir-sim's dash moved it: straight down at 0.3 m/s
    crosser = traj.scenario.obstacles_at(np.array([0.0, 10.0]))[:, 0]
    assert crosser == pytest.approx(np.array([[4.0, 3.0], [4.0, 0.0]]), abs=1e-9)
    assert set(record) >= {"outcome", "time_to_goal", "min_clearance", "path_length", "step_time_ms"}
    assert record["min_separation"] == pytest.approx(record["min_clearance"])  # no walls here


def test_the_robot_in_ir_sim_follows_fpmpcs_exact_model(tmp_path: Path) -> None:
    data = {**SCENARIO, "obstacles": [], "walls": [], "controller": {"control_period": 0.1}}
    world, _ = scenario_to_world(scenario_from_dict(data))
    traj = run_world(_write(tmp_path / "empty.yaml", world)).trajectory
    rows = traj.rows
    assert rows.shape[0] > 50
    i = [COLUMNS.index(c) for c in ("X", "Y", "theta_r", "theta_t")]
    u = [COLUMNS.index(c) for c in ("omega_r", "omega_t")]
    speed = rows[:, COLUMNS.index("speed")]
    for k in range(rows.shape[0] - 1):
        exact = robot_step(rows[k, i][None], rows[k, u][None], speed[k], np.array([0.1]))[-1]
        assert rows[k + 1, i] == pytest.approx(exact, abs=1e-9)


def test_an_example_world_with_a_social_force_walker_reaches_the_goal() -> None:
    traj = run_world(WORLDS / "sfm_head_on.yaml").trajectory
    assert traj.outcome is Outcome.REACHED_GOAL
    assert traj.min_clearance > 0.1
    walker = traj.scenario.obstacles_at(np.array([0.0, 10.0]))[:, 0]
    assert walker[1, 0] < walker[0, 0] - 3.0  # it walked toward the robot's start


def test_same_world_and_seed_same_run() -> None:
    a = run_world(WORLDS / "collision_avoidance.yaml", settings=IrsimSettings(fallback="brake")).trajectory
    b = run_world(WORLDS / "collision_avoidance.yaml", settings=IrsimSettings(fallback="brake")).trajectory
    keep = [k for k, c in enumerate(COLUMNS) if c not in TIMING_COLUMNS]
    assert a.outcome is b.outcome
    assert np.array_equal(a.rows[:, keep], b.rows[:, keep])
    assert np.array_equal(a.scenario.true_motion.motions[0].points, b.scenario.true_motion.motions[0].points)


@pytest.mark.parametrize(("change", "message"), [
    (lambda w: w["robot"][0].pop("goal"), "robot[0].goal: required key missing"),
    (lambda w: w["world"].update(step_time=0.2), "world.step_time: fpmpc's control period is at most 0.1 s"),
    (lambda w: w.update(robots=w.pop("robot")), "world: ir-sim cannot load"),
])
def test_bad_worlds_name_the_field(tmp_path: Path, change: Any, message: str) -> None:
    world, _ = scenario_to_world(scenario_from_dict(SCENARIO))
    change(world)
    with pytest.raises(ScenarioError, match=re.escape(message)):
        run_world(_write(tmp_path / "bad.yaml", world))


def test_missing_ir_sim_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "irsim", None)
    with pytest.raises(MissingDependencyError, match=r"pip install 'fpmpc\[irsim\]'"):
        integration.require_irsim()


def test_command_line_runs_and_converts(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    assert main(["irsim", str(WORLDS / "sfm_head_on.yaml"), "--out", str(out), "--no-figures"]) == 0
    record = json.loads((out / "metrics.json").read_text())
    assert record["outcome"] == "reached_goal" and record["scenario"] == "sfm_head_on"
    assert "reached_goal" in capsys.readouterr().out
    scen = tmp_path / "scen.yaml"
    assert main(["irsim", "convert", str(WORLDS / "sfm_head_on.yaml"), str(scen)]) == 0
    assert yaml.safe_load(scen.read_text())["start"]["position"] == [-6.0, 0.0]
    back = tmp_path / "world.yaml"
    assert main(["irsim", "convert", str(scen), str(back)]) == 0
    assert yaml.safe_load(back.read_text())["robot"][0]["kinematics"] == {"name": "omni_angular"}
    assert main(["irsim", "convert", str(scen), str(back), "--speed", "0.3"]) == 2
    assert "apply to an ir-sim world" in capsys.readouterr().err
