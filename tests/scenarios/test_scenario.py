"""Tests of fpmpc.scenarios.scenario: loading, validation messages, built-ins, round trip, robustness."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from fpmpc.errors import ScenarioError
from fpmpc.method.params import ControllerParams
from fpmpc.model.robot import RobotSpec
from fpmpc.scenarios import scenario as scenario_module
from fpmpc.scenarios.scenario import (
    Scenario,
    builtin_scenarios,
    load_scenario,
    scenario_from_dict,
    scenario_to_dict,
)

VALID_YAML = """\
version: 1
name: crossing-01
description: one obstacle crossing the path
robot:
  width: 0.8
  depth: 0.5
  speed: 0.6
start:
  position: [1.0, -2.0]
  theta_r: 0.5
  theta_t: -0.25
goal:
  position: [12.0, 0.0]
  tolerance: 0.4
obstacles:
  - position: [5.0, 3.0]
    velocity: [0.0, -0.3]
    radius: 0.3
  - position: [8, -1]
    radius: 0
duration: 45
controller:
  horizon: 4
  steps: 20
"""


def valid_mapping() -> dict[str, Any]:
    """A fresh, valid schema-v1 mapping exercising every key."""
    return yaml.safe_load(VALID_YAML)


def minimal_mapping() -> dict[str, Any]:
    return {"name": "m", "start": {"position": [0, 0]}, "goal": {"position": [3, 4]}}


def error_of(data: Any) -> str:
    """The message of the ScenarioError that ``scenario_from_dict(data)`` must raise."""
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    return str(info.value)


def write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# --------------------------------------------------------------------------- valid input


def test_valid_file_loads_with_the_right_values(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_YAML)
    s = load_scenario(path)
    assert s.name == "crossing-01"
    assert s.description == "one obstacle crossing the path"
    assert (s.robot.width, s.robot.depth, s.robot.speed) == (0.8, 0.5, 0.6)
    np.testing.assert_array_equal(s.start, [1.0, -2.0, 0.5, -0.25])
    np.testing.assert_array_equal(s.goal, [12.0, 0.0])
    assert s.goal_tolerance == 0.4
    assert s.obstacles.count == 2
    np.testing.assert_array_equal(s.obstacles.positions, [[5.0, 3.0], [8.0, -1.0]])
    np.testing.assert_array_equal(s.obstacles.velocities, [[0.0, -0.3], [0.0, 0.0]])
    np.testing.assert_array_equal(s.obstacles.radii, [0.3, 0.0])
    assert s.duration == 45.0
    assert s.controller == ControllerParams().replace(horizon=4.0, steps=20)
    assert isinstance(s.controller.horizon, float) and s.controller.steps == 20
    assert s.controller_overrides == {"horizon": 4, "steps": 20}
    assert s.source == str(path)


def test_defaults_are_applied() -> None:
    s = scenario_from_dict(minimal_mapping())
    assert s.description == ""
    assert s.robot == RobotSpec()
    np.testing.assert_array_equal(s.start, [0.0, 0.0, 0.0, 0.0])
    assert s.goal_tolerance == 0.3
    assert s.obstacles.count == 0 and s.obstacles.positions.shape == (0, 2)
    assert s.duration == 60.0
    assert s.controller == ControllerParams() and s.controller_overrides == {}
    assert s.source is None


def test_empty_optional_sections_mean_defaults() -> None:
    data = minimal_mapping() | {"robot": None, "obstacles": None, "controller": None}
    assert scenario_from_dict(data) == scenario_from_dict(minimal_mapping())
    assert scenario_from_dict(minimal_mapping() | {"obstacles": []}).obstacles.count == 0


def test_obstacles_at_moves_with_constant_velocity() -> None:
    s = scenario_from_dict(valid_mapping())
    np.testing.assert_allclose(s.obstacles_at(0.0), [[5.0, 3.0], [8.0, -1.0]])
    np.testing.assert_allclose(s.obstacles_at(10.0), [[5.0, 0.0], [8.0, -1.0]])


def test_scenario_arrays_are_read_only() -> None:
    s = scenario_from_dict(valid_mapping())
    with pytest.raises(ValueError):
        s.start[0] = 99.0
    with pytest.raises(ValueError):
        s.goal[0] = 99.0


# --------------------------------------------------------------------------- bad input


def mutated(path: tuple[Any, ...], value: Any = ..., delete: bool = False) -> dict[str, Any]:
    """``valid_mapping()`` with the node at ``path`` set to ``value`` (or deleted)."""
    data = valid_mapping()
    node = data
    for key in path[:-1]:
        node = node[key]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


@pytest.mark.parametrize(
    ("path", "value", "expected"),
    [
        # unknown keys, with the closest known key suggested
        (("nmae",), "x", "nmae: unknown key; did you mean 'name'?"),
        (("robot", "widht"), 1.0, "robot.widht: unknown key; did you mean 'width'?"),
        (("start", "thetar"), 1.0, "start.thetar: unknown key; did you mean 'theta_r'?"),
        (("obstacles", 1, "raduis"), 1, "obstacles[1].raduis: unknown key; did you mean 'radius'?"),
        (("controller", "horizn"), 3.0, "controller.horizn: unknown key; did you mean 'horizon'?"),
        (("robot", "zzzz"), 1.0, "robot.zzzz: unknown key; allowed keys: width, depth, speed"),
        # wrong types
        (("robot", "width"), "1.0", "robot.width: expected a number (got str '1.0')"),
        (("duration",), True, "duration: expected a number (got bool True)"),
        (("start", "theta_r"), [1.0], "start.theta_r: expected a number"),
        (("start", "position"), [0, 0, 1], "start.position: expected 2 numbers (got a list of 3)"),
        (("goal", "position"), [1.0], "goal.position: expected 2 numbers (got a list of 1)"),
        (("goal", "position"), "here", "goal.position: expected 2 numbers"),
        (("obstacles", 0, "velocity", 1), False, "obstacles[0].velocity[1]: expected a number"),
        (("name",), 7, "name: expected a string (got int 7)"),
        (("name",), "  ", "name: must be a non-empty string"),
        (("obstacles",), {"position": [1, 1]}, "obstacles: expected a list"),
        (("obstacles", 0), 3, "obstacles[0]: expected a mapping"),
        (("robot",), [1, 2], "robot: expected a mapping"),
        (("version",), 2, "version: unsupported schema version 2"),
        (("version",), True, "version: unsupported schema version True"),
        # ranges
        (("obstacles", 1, "radius"), -0.2, "obstacles[1].radius: must be >= 0 (got -0.2)"),
        (("robot", "width"), -1.0, "robot.width: must be > 0 (got -1.0)"),
        (("robot", "depth"), 0, "robot.depth: must be > 0 (got 0)"),
        (("robot", "speed"), 0.0, "robot.speed: must be > 0"),
        (("robot", "width"), 1e6, "robot.width: must be <= 100"),
        (("duration",), 0, "duration: must be > 0 (got 0)"),
        (("goal", "tolerance"), 0.0, "goal.tolerance: must be > 0"),
        (("controller", "horizon"), -1.0, "controller.horizon: must be > 0"),
        (("controller", "steps"), 10.5, "controller.steps: must be an integer"),
        (("controller", "margin"), "big", "controller.margin: must be a finite number"),
        (("controller", "horizon"), 10**400, "controller.horizon: number out of range"),
    ],
)
def test_bad_value_names_the_field(path: tuple[Any, ...], value: Any, expected: str) -> None:
    assert error_of(mutated(path, value)).startswith(expected)


@pytest.mark.parametrize(
    ("path", "expected"),
    [
        (("name",), "name: required key missing"),
        (("start",), "start: required key missing"),
        (("goal",), "goal: required key missing"),
        (("start", "position"), "start.position: required key missing"),
        (("obstacles", 0, "radius"), "obstacles[0].radius: required key missing"),
    ],
)
def test_missing_required_key_names_it(path: tuple[Any, ...], expected: str) -> None:
    assert error_of(mutated(path, delete=True)).startswith(expected)


@pytest.mark.parametrize(
    ("line", "replacement", "expected"),
    [
        ("duration: 45", "duration: .nan", "duration: must be a finite number (got nan)"),
        ("duration: 45", "duration: .inf", "duration: must be a finite number (got inf)"),
        ("theta_t: -0.25", "theta_t: -.inf", "start.theta_t: must be a finite number (got -inf)"),
    ],
)
def test_non_finite_yaml_numbers_are_rejected(
    tmp_path: Path, line: str, replacement: str, expected: str
) -> None:
    path = write(tmp_path, VALID_YAML.replace(line, replacement))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).startswith(expected)


def test_nan_in_a_position_is_rejected() -> None:
    message = error_of(mutated(("obstacles", 0, "position"), [math.nan, 0.0]))
    assert message.startswith("obstacles[0].position[0]: must be a finite number")


def test_several_errors_report_the_first_and_count_the_rest() -> None:
    data = mutated(("robot", "width"), -1.0)
    data["duration"] = -1.0
    assert error_of(data) == "robot.width: must be > 0 (got -1.0) (and 1 more)"


def test_top_level_not_a_mapping() -> None:
    assert error_of([1, 2]).startswith("scenario: expected a mapping")


def test_non_string_key() -> None:
    assert error_of(minimal_mapping() | {3: "x"}) == "scenario: key 3 is not a string"
    assert error_of(minimal_mapping() | {"controller": {3: 1.0}}) == "controller: key 3 is not a string"
    # pydantic's own marker for key errors, used as a real key (found by hypothesis)
    assert error_of(minimal_mapping() | {"[key]": None}).startswith("[key]: unknown key; allowed")


def test_start_touching_an_obstacle_is_rejected() -> None:
    data = minimal_mapping()
    # robot depth 0.4 (half 0.2 along x): an obstacle of radius 0.3 at x = 0.38 overlaps by 0.12 m
    data["obstacles"] = [
        {"position": [5, 5], "radius": 0.1},
        {"position": [0.38, 0], "radius": 0.3},
    ]
    assert error_of(data) == "obstacles[1]: touches the robot at the start (clearance -0.12 m)"
    data["obstacles"][1]["position"] = [0.51, 0]  # 0.01 m clear
    assert scenario_from_dict(data).obstacles.count == 2


def test_start_touch_uses_the_true_rectangle_at_the_start_attitude() -> None:
    data = minimal_mapping()
    data["obstacles"] = [{"position": [0.6, 0.0], "radius": 0.3}]
    assert scenario_from_dict(data).obstacles.count == 1  # front face at x = 0.2: clear
    data["start"]["theta_r"] = math.pi / 2  # now the 1 m width lies along x
    assert error_of(data).startswith("obstacles[0]: touches the robot at the start")


# --------------------------------------------------------------------------- files


def test_yaml_syntax_error_names_file_and_line(tmp_path: Path) -> None:
    path = write(tmp_path, "name: x\nstart:\n  position: [0, 0\ngoal: {}\n", name="broken.yaml")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert message.startswith(str(path)) and "line 4" in message and "invalid YAML" in message


def test_file_with_a_list_at_top_level(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="top level must be a mapping"):
        load_scenario(write(tmp_path, "- 1\n- 2\n"))


def test_empty_file(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="empty document"):
        load_scenario(write(tmp_path, ""))


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario(tmp_path / "absent.yaml")


def test_validation_error_from_a_file_names_field_then_file(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_YAML.replace("radius: 0\n", "radius: -0.2\n"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(path))
    assert str(info.value) == f"obstacles[1].radius: must be >= 0 (got -0.2) (in {path})"


# --------------------------------------------------------------------------- built-ins


@pytest.fixture
def builtin_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A fake built-in folder with two scenarios, replacing the package's."""
    folder = tmp_path / "builtins"
    folder.mkdir()
    (folder / "zeta.yaml").write_text(VALID_YAML.replace("crossing-01", "zeta"), encoding="utf-8")
    minimal = yaml.safe_dump(minimal_mapping() | {"description": "the smallest"})
    (folder / "alpha.yaml").write_text(minimal, encoding="utf-8")
    (folder / "notes.txt").write_text("not a scenario", encoding="utf-8")
    monkeypatch.setattr(scenario_module, "_builtin_dir", lambda: folder)
    monkeypatch.chdir(tmp_path)  # so that a bare name is not found as a file
    return folder


def test_builtin_scenarios_lists_names_and_descriptions(builtin_dir: Path) -> None:
    listing = builtin_scenarios()
    assert listing == {"alpha": "the smallest", "zeta": "one obstacle crossing the path"}
    assert list(listing) == ["alpha", "zeta"]


def test_load_builtin_by_name(builtin_dir: Path) -> None:
    s = load_scenario("zeta")
    assert s.name == "zeta" and s.source == "zeta" and s.obstacles.count == 2


def test_unknown_builtin_suggests_the_closest(builtin_dir: Path) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario("alpah")
    message = str(info.value)
    assert message.startswith("unknown scenario 'alpah'")
    assert "did you mean 'alpha'?" in message and "alpha, zeta" in message


def test_unknown_name_with_the_real_package(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ScenarioError, match="neither an existing file nor a built-in scenario"):
        load_scenario("no-such-scenario-anywhere")


def test_real_builtins_are_valid() -> None:
    for name in builtin_scenarios():  # may be empty while the package ships none
        assert load_scenario(name).source == name


# --------------------------------------------------------------------------- round trip


def test_round_trip_through_a_mapping() -> None:
    s = scenario_from_dict(valid_mapping())
    d = scenario_to_dict(s)
    assert d["version"] == 1 and d["controller"] == {"horizon": 4, "steps": 20}
    assert scenario_from_dict(d) == s
    assert scenario_to_dict(scenario_from_dict(d)) == d


def test_round_trip_through_a_yaml_file(tmp_path: Path) -> None:
    s = scenario_from_dict(valid_mapping())
    path = write(tmp_path, yaml.safe_dump(scenario_to_dict(s)))
    back = load_scenario(path)
    assert back == s and back.source == str(path)


def test_equality_sees_differences() -> None:
    a = scenario_from_dict(valid_mapping())
    b = scenario_from_dict(mutated(("obstacles", 0, "radius"), 0.31))
    assert a != b
    assert a != "not a scenario"


# --------------------------------------------------------------------------- robustness


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path to a node below the root of a nested dict/list."""
    out = []
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, child in items:
        out.append((*prefix, key))
        if isinstance(child, dict | list):
            out.extend(_paths(child, (*prefix, key)))
    return out


scalars = st.one_of(
    st.none(),
    st.text(max_size=8),
    st.booleans(),
    st.integers(),
    st.floats(allow_nan=True, allow_infinity=True),
)
random_values = st.one_of(
    scalars,
    st.lists(scalars, max_size=4),
    st.dictionaries(st.text(max_size=6), scalars, max_size=3),
)


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(data=st.data())
def test_random_mutations_raise_only_scenario_error(data: st.DataObject) -> None:
    mapping = valid_mapping()
    for _ in range(data.draw(st.integers(1, 3), label="mutations")):
        paths = _paths(mapping)
        if not paths:
            break
        path = data.draw(st.sampled_from(paths), label="path")
        parent = mapping
        for key in path[:-1]:
            parent = parent[key]
        action = data.draw(st.sampled_from(["replace", "delete", "add"]), label="action")
        if action == "replace":
            parent[path[-1]] = data.draw(random_values, label="value")
        elif action == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[data.draw(st.text(max_size=8), label="key")] = data.draw(random_values)
    before = copy.deepcopy(mapping)
    try:
        s = scenario_from_dict(mapping)
    except ScenarioError as exc:
        message = str(exc)
        assert message and ": " in message
    else:
        assert isinstance(s, Scenario)
        assert scenario_from_dict(scenario_to_dict(s)) == s
    assert repr(mapping) == repr(before)  # the input is not modified
