"""Hostile input: every public entry point refuses it with the project's own one-line error.

Scenario mappings and files are fuzzed from valid starting points; malformed files, observations
and command-line flags are checked one by one. Nothing may escape as a TypeError, KeyError,
OverflowError, RecursionError, ... and nothing may hang or be written before the input is checked.
"""

from __future__ import annotations

import copy
import math
import re
import string
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from fpmpc.cli import main
from fpmpc.errors import ObservationError, ScenarioError
from fpmpc.method.controller import FPMPC, Observation
from fpmpc.model.obstacles import MAX_OBSTACLES, Obstacles, Walls
from fpmpc.scenarios.generator import generate
from fpmpc.scenarios.scenario import (
    MAX_FILE_BYTES,
    Scenario,
    load_scenario,
    scenario_from_dict,
    scenario_to_dict,
)
from fpmpc.sim.sensing import MAX_LATENCY

TOP_KEYS = ("version", "name", "description", "robot", "start", "goal", "obstacles", "walls", "sensing",
            "duration", "controller")

# --------------------------------------------------------------------------- valid starting points

RICH = {
    "version": 1,
    "name": "rich",
    "description": "every kind of obstacle motion, walls, sensing and controller overrides",
    "robot": {"width": 1.0, "depth": 0.4, "speed": 0.5},
    "start": {"position": [0.0, 0.0], "theta_r": 0.0, "theta_t": 0.0},
    "goal": {"position": [10.0, 0.0], "tolerance": 0.3},
    "obstacles": [
        {"position": [4.0, 2.0], "velocity": [0.0, -0.3], "radius": 0.3},
        {"position": [6.0, -2.0], "velocity": [0.0, 0.3], "radius": 0.25,
         "motion": {"type": "weave", "amplitude": 0.5, "period": 4.0}},
        {"radius": 0.2, "motion": {"type": "waypoints", "points": [[0, 8, 3], [5, 8, 0], [10, 8, -3]]}},
    ],
    "walls": [{"from": [-1.0, 2.5], "to": [11.0, 2.5], "thickness": 0.2}],
    "sensing": {"position_noise": 0.05, "velocity": "estimated", "latency": 0.1, "seed": 3},
    "duration": 40.0,
    "controller": {"horizon": 3.0, "steps": 10, "fallback": "relax"},
}


def _seeds() -> list[dict[str, Any]]:
    out = [scenario_to_dict(load_scenario(name)) for name in ("case1", "case2")]
    out += [generate("corridor", 2, 0)[1], generate("crossing", 2, 4)[0], generate("gap", 2, 1)[0]]
    return [*out, copy.deepcopy(RICH)]


SEEDS = _seeds()


def test_the_starting_points_are_valid() -> None:
    assert any("walls" in s for s in SEEDS)
    for mapping in SEEDS:
        assert isinstance(scenario_from_dict(copy.deepcopy(mapping)), Scenario)


# --------------------------------------------------------------------------- mutations


def _deep(depth: int) -> list[Any]:
    out: list[Any] = []
    node = out
    for _ in range(depth):
        node.append([])
        node = node[0]
    return out


def _cyclic() -> list[Any]:
    out: list[Any] = [1.0]
    out.append(out)
    return out


HOSTILE: list[Any] = [
    None, True, False, 0, 1, -1, 2**63, -(2**63) - 1, 10**400, -(10**400),
    math.nan, math.inf, -math.inf, 1e308, -1e308, -1e-300, 5e-324,
    "", " ", "nan", "inf", "1.0", "x" * 5000, "line\nbreak", "\ud800", "\u00e9\U0001f600",
    [], [1], [1.0, 2.0, 3.0], [[1.0, 2.0]], [None, None], [[[]]], ["a", "b"], [math.nan, 0.0],
    {}, {"a": 1}, {"type": "weave"}, {"type": "waypoints", "points": []}, {"position": [0, 0]},
    b"bytes", (1.0, 2.0), _deep(100), _cyclic(),
]
NEAR_MISS_KEYS = ["raduis", "positon", "velocty", "thicknes", "tpye", "horizn", "latncy", "nmae", "from_"]
keys = st.one_of(
    st.sampled_from(NEAR_MISS_KEYS),
    st.text(alphabet=string.ascii_letters + string.digits + "_-. :[]\t\n", min_size=1, max_size=12),
    st.sampled_from([3, None, 1.5, True]),
)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path below the root of nested dicts and lists (cycles and very deep nests cut)."""
    if len(prefix) > 8:
        return []
    out = []
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, child in items:
        out.append((*prefix, key))
        if isinstance(child, dict | list) and child is not node:
            out.extend(_paths(child, (*prefix, key)))
    return out


def _at(root: Any, path: tuple[Any, ...]) -> Any:
    for key in path:
        root = root[key]
    return root


def _mutate(data: st.DataObject, mapping: dict[str, Any]) -> None:
    """Apply 1-3 random mutations in place."""
    for _ in range(data.draw(st.integers(1, 3), label="mutations")):
        paths = _paths(mapping)
        if not paths:
            break
        path = data.draw(st.sampled_from(paths), label="path")
        parent, key = _at(mapping, path[:-1]), path[-1]
        node = parent[key]
        action = data.draw(st.sampled_from(["replace", "replace", "delete", "add", "duplicate",
                                            "truncate", "swap"]), label="action")
        if action == "replace":
            parent[key] = copy.deepcopy(data.draw(st.sampled_from(HOSTILE), label="value"))
        elif action == "delete":
            del parent[key]
        elif action == "add":
            target = node if isinstance(node, dict) else parent
            if isinstance(target, dict):
                target[data.draw(keys, label="key")] = copy.deepcopy(data.draw(st.sampled_from(HOSTILE),
                                                                               label="value"))
        elif isinstance(node, list) and node:
            if action == "duplicate":
                node.extend(copy.deepcopy(node) * data.draw(st.integers(1, 3), label="times"))
            elif action == "truncate":
                del node[data.draw(st.integers(0, len(node) - 1), label="keep"):]
            else:  # swap the type of one element
                i = data.draw(st.integers(0, len(node) - 1), label="index")
                node[i] = data.draw(st.sampled_from([str(node[i]), [node[i]], {"value": node[i]},
                                                     None, True]), label="swapped")


def assert_good_message(message: str, prefixes: tuple[str, ...] = ()) -> None:
    """One short line that starts with a field path (or ``scenario``, or one of ``prefixes``)."""
    assert len(message.splitlines()) == 1, message
    assert len(message) < 2000, message[:200]
    head = re.split(r"[.\[:]", message, maxsplit=1)[0]
    unknown_top_level_key = re.match(r"^.{1,40}?: unknown key; ", message)
    assert head in (*TOP_KEYS, "scenario") or unknown_top_level_key or message.startswith(prefixes), message


def outcome(build: Any, prefixes: tuple[str, ...] = ()) -> Scenario | None:
    """``build()`` returns a Scenario or raises a well-formed ScenarioError; anything else fails."""
    try:
        result = build()
    except ScenarioError as exc:
        assert_good_message(str(exc), prefixes)
        return None
    assert isinstance(result, Scenario)
    return result


@settings(max_examples=300, deadline=None)
@given(data=st.data())
def test_fuzzed_mappings_give_a_scenario_or_a_scenario_error(data: st.DataObject) -> None:
    mapping = copy.deepcopy(data.draw(st.sampled_from(SEEDS), label="seed"))
    _mutate(data, mapping)
    before = repr(mapping)
    started = time.perf_counter()
    scenario = outcome(lambda: scenario_from_dict(mapping))
    assert time.perf_counter() - started < 5.0
    assert repr(mapping) == before  # the input is not modified
    if scenario is not None:
        assert scenario_from_dict(scenario_to_dict(scenario)) == scenario


# --------------------------------------------------------------------------- YAML text


def _bomb(levels: int = 9) -> str:
    """A billion-laughs value: ``levels`` anchors, each nine aliases of the one before."""
    parts = ["&l0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    parts += [f"&l{i} [{', '.join([f'*l{i - 1}'] * 9)}]" for i in range(1, levels)]
    return "[" + ", ".join(parts) + "]"


PLACEHOLDER = "zzplaceholderzz"
INLINE_VALUES = [_bomb(), "[" * 1500 + "]" * 1500, "{a: " * 1500 + "1" + "}" * 1500, "&r [*r]",
                 "&m {a: *m}", "9" * 5000, "!!python/object:os.system", "!!binary aGVsbG8=",
                 "2001-12-14", "*undefined", "!!set {a, b}", ".nan", "-.inf", "0x7fffffffffffffffffff"]


def _text_of(data: st.DataObject, mapping: dict[str, Any]) -> bytes:
    """The mapping as YAML, then maybe corrupted as text or bytes."""
    kind = data.draw(st.sampled_from(["plain", "inline", "truncate", "bytes", "tab", "line"]), label="kind")
    if kind == "inline":  # a hostile YAML value at a random place
        paths = _paths(mapping)
        if paths:
            path = data.draw(st.sampled_from(paths), label="path")
            _at(mapping, path[:-1])[path[-1]] = PLACEHOLDER
    try:
        text = yaml.safe_dump(mapping, sort_keys=False, default_flow_style=None, width=4096)
    except yaml.YAMLError:  # values YAML cannot represent (tuples): the text path is not about them
        text = yaml.safe_dump(data.draw(st.sampled_from(SEEDS)), sort_keys=False)
    if kind == "inline":
        text = text.replace(PLACEHOLDER, data.draw(st.sampled_from(INLINE_VALUES), label="value"))
    raw = text.encode("utf-8")
    if kind == "truncate":
        raw = raw[: data.draw(st.integers(0, len(raw)), label="cut")]
    elif kind == "bytes":
        at = data.draw(st.integers(0, len(raw)), label="at")
        noise = data.draw(st.binary(min_size=1, max_size=8), label="noise")
        raw = raw[:at] + noise + raw[at:]
    elif kind == "tab":
        at = data.draw(st.integers(0, max(0, len(raw) - 1)), label="at")
        raw = raw[:at] + b"\t" + raw[at + 1:]
    elif kind == "line":
        lines = raw.splitlines(keepends=True)
        i = data.draw(st.integers(0, len(lines) - 1), label="line")
        action = data.draw(st.sampled_from(["delete", "duplicate", "indent"]), label="line action")
        lines[i] = {"delete": b"", "duplicate": lines[i] * 2, "indent": b"   " + lines[i]}[action]
        raw = b"".join(lines)
    return raw


@pytest.fixture(scope="module")
def fuzz_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz") / "s.yaml"


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(data=st.data())
def test_fuzzed_files_give_a_scenario_or_a_scenario_error(data: st.DataObject, fuzz_file: Path) -> None:
    mapping = copy.deepcopy(data.draw(st.sampled_from(SEEDS), label="seed"))
    if data.draw(st.booleans(), label="mutate"):
        _mutate(data, mapping)
    fuzz_file.write_bytes(_text_of(data, mapping))
    outcome(lambda: load_scenario(fuzz_file), prefixes=(str(fuzz_file),))


# --------------------------------------------------------------------------- malformed files, one by one

BASE = {
    "name": "base",
    "start": {"position": [0.0, 0.0]},
    "goal": {"position": [8.0, 0.0]},
    "obstacles": [{"position": [4.0, 2.0], "velocity": [0.0, -0.2], "radius": 0.3}],
}


def with_(**changes: Any) -> str:
    data = copy.deepcopy(BASE) | changes
    return yaml.safe_dump(data, sort_keys=False)


def obstacle(**fields: Any) -> str:
    return with_(obstacles=[{"position": [4.0, 2.0], "radius": 0.3} | fields])


WALL = {"from": [-1.0, 1.5], "to": [9.0, 1.5], "thickness": 0.2}
WAYPOINTS = {"type": "waypoints", "points": [[0, 4, 2], [1, 5, 2]]}

MALFORMED = [
    ("nan-position", with_().replace("- 4.0", "- .nan", 1),
     "obstacles[0].position[0]: must be a finite number"),
    ("inf-start", with_().replace("- 0.0", "- -.inf", 1),
     "start.position[0]: must be a finite number"),
    ("negative-radius", obstacle(radius=-0.1), "obstacles[0].radius: must be >= 0"),
    ("negative-wall-thickness", with_(walls=[WALL | {"thickness": -0.2}]), "walls[0].thickness: must be > 0"),
    ("goal-inside-wall", with_(walls=[{"from": [8.0, -1.0], "to": [8.0, 1.0], "thickness": 0.2}]),
     "goal.position: inside walls[0]"),
    ("start-touches-wall", with_(walls=[{"from": [-1.0, 0.4], "to": [3.0, 0.4], "thickness": 0.2}]),
     "walls[0]: touches the robot at the start"),
    ("start-touches-obstacle", obstacle(position=[0.4, 0.0]), "obstacles[0]: touches the robot at the start"),
    ("unknown-motion", obstacle(motion={"type": "spin"}),
     "obstacles[0].motion.type: unknown motion type 'spin'; use one of constant, waypoints, weave"),
    ("motion-type-not-a-string", obstacle(motion={"type": [1, 2]}), "obstacles[0].motion.type: unknown"),
    ("motion-without-type", obstacle(motion={"amplitude": 1}), "obstacles[0].motion.type: required key"),
    ("waypoints-not-increasing", with_(obstacles=[{"radius": 0.3, "motion": WAYPOINTS | {
        "points": [[0, 4, 2], [2, 5, 2], [2, 6, 2]]}}]),
     "obstacles[0].motion.points: times must be strictly increasing"),
    ("waypoints-first-time", with_(obstacles=[{"radius": 0.3, "motion": WAYPOINTS | {
        "points": [[1, 4, 2], [2, 5, 2]]}}]), "obstacles[0].motion.points: the first time must be 0"),
    ("waypoints-too-fast", with_(obstacles=[{"radius": 0.3, "motion": WAYPOINTS | {
        "points": [[0, 4, 2], [1e-300, 5, 2]]}}]), "obstacles[0].motion.points: rows 0 to 1 need a speed"),
    ("waypoints-far-away", with_(obstacles=[{"radius": 0.3, "motion": WAYPOINTS | {
        "points": [[0, 4, 2], [1, 1e300, 2]]}}]), "obstacles[0].motion.points[1][1]: must be <= 1e+06"),
    ("waypoints-wrong-row", with_(obstacles=[{"radius": 0.3, "motion": WAYPOINTS | {
        "points": [[0, 4]]}}]), "obstacles[0].motion.points[0]: expected at least 3 items"),
    ("waypoints-and-velocity", with_(obstacles=[{"radius": 0.3, "velocity": [1, 0], "motion": WAYPOINTS}]),
     "obstacles[0].velocity: not allowed with waypoints motion"),
    ("weave-zero-velocity", obstacle(motion={"type": "weave", "amplitude": 0.5, "period": 4.0}),
     "obstacles[0].velocity: a weave needs a non-zero velocity"),
    ("weave-zero-period",
     obstacle(velocity=[0.3, 0], motion={"type": "weave", "amplitude": 0.5, "period": 0}),
     "obstacles[0].motion.period: must be > 0"),
    ("weave-too-fast",
     obstacle(velocity=[0.3, 0], motion={"type": "weave", "amplitude": 100, "period": 1e-300}),
     "obstacles[0].motion.period: too short for the amplitude"),
    ("sensing-velocity-mode", with_(sensing={"velocity": "guessed"}), "sensing.velocity: must be one of"),
    ("latency-too-long", with_(sensing={"latency": MAX_LATENCY + 0.5}),
     f"sensing.latency: must be <= {MAX_LATENCY:g}"),
    ("sensing-seed-negative", with_(sensing={"seed": -1}), "sensing.seed: must be >= 0"),
    ("wrong-version", with_(version=2), "version: unsupported schema version 2"),
    ("version-as-text", with_(version="1"), "version: unsupported schema version '1'"),
    ("controller-typo", with_(controller={"horizn": 3.0}),
     "controller.horizn: unknown key; did you mean 'horizon'?"),
    ("fallback-unknown", with_(controller={"fallback": "stop"}),
     "controller.fallback: must be one of none, brake, relax, got 'stop'"),
    ("far-prohibitions-unknown", with_(controller={"far_prohibitions": True}),
     "controller.far_prohibitions: must be one of soft, hard, got True"),
    ("escape-too-wide", with_(controller={"escape_angle": 2.0}),
     "controller.escape_angle: must be <= pi/2 rad"),
    ("escape-negative", with_(controller={"escape_angle": -0.1}), "controller.escape_angle: must be >= 0"),
    ("control-period-tiny", with_(controller={"control_period": 1e-300}),
     "controller.control_period: must be >= 1e-3 s (a shorter period makes a run of millions"),
    ("qp-iter-limit-huge", with_(controller={"qp_iter_limit": 2**62}), "controller.qp_iter_limit: must be"),
    ("weight-huge", with_(controller={"Q_t": 1e300}), "controller.Q_t: must be <="),
    ("horizon-huge", with_(controller={"horizon": 1e300}), "controller.horizon: must be <="),
    ("controller-bomb", with_(controller={"horizon": PLACEHOLDER}).replace(PLACEHOLDER, _bomb()),
     "controller.horizon: must be a finite number"),
    ("name-with-line-break", with_(name="two\nlines"), "name: must not hold line breaks"),
    ("name-not-text", with_(name=PLACEHOLDER).replace(PLACEHOLDER, '"\\ud800"'), "name: not valid text"),
    ("name-missing", yaml.safe_dump({k: v for k, v in BASE.items() if k != "name"}, sort_keys=False),
     "name: required key"),
    ("robot-width-text", with_(robot={"width": "wide"}), "robot.width: expected a number (got str 'wide')"),
    ("duration-huge-int", with_(duration=10**400), "duration: number out of range"),
    ("top-level-list", "- 1\n- 2\n", "{path}: the top level must be a mapping"),
    ("empty-file", "", "{path}: the top level must be a mapping (got an empty document)"),
    ("deep-nesting", with_(description=PLACEHOLDER).replace(PLACEHOLDER, "[" * 5000 + "]" * 5000),
     "{path}: invalid YAML: nested too deeply"),
    ("huge-integer-literal", with_(duration=PLACEHOLDER).replace(PLACEHOLDER, "9" * 5000),
     "{path}: invalid YAML"),
    ("tab-indent", "name: x\nstart:\n\tposition: [0, 0]\n", "{path}, line 3, column 1: invalid YAML"),
    ("python-tag", with_(description=PLACEHOLDER).replace(PLACEHOLDER, "!!python/name:os.system"),
     "{path}, line"),
    ("nul-byte", with_() + "\x00", "{path}: invalid YAML: unacceptable character"),
]


def _write(tmp_path: Path, text: str | bytes) -> Path:
    path = tmp_path / "bad.yaml"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def assert_cli_refuses(capsys: pytest.CaptureFixture[str], argv: list[str], expected: str = "",
                       out: Path | None = None) -> str:
    """``main(argv)`` exits 2 with one ``fpmpc: error:`` line naming ``expected``, writing nothing."""
    capsys.readouterr()
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("fpmpc: error: "), lines[0]
    assert expected in lines[0], lines[0]
    assert "Traceback" not in captured.err + captured.out
    if out is not None:
        assert not out.exists(), f"{out} was written"
    return lines[0]


@pytest.mark.parametrize(("text", "expected"), [
    pytest.param(*c[1:], id=c[0], marks=pytest.mark.slow if c[0] == "deep-nesting" else ())
    for c in MALFORMED])
def test_malformed_file_names_the_field(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str,
                                        expected: str) -> None:
    path = _write(tmp_path, text)
    expected = expected.format(path=path)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert message.startswith(expected), message
    assert_good_message(message, prefixes=(str(path),))
    out = tmp_path / "out"
    assert_cli_refuses(capsys, ["simulate", str(path), "--no-figures", "--out", str(out)], expected, out)


def test_too_many_obstacles_fail_fast(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    many = [{"position": [100.0 + j, 50.0], "radius": 0.1} for j in range(1001)]
    path = _write(tmp_path, with_(obstacles=many))
    started = time.perf_counter()
    with pytest.raises(ScenarioError, match=r"^obstacles: at most 1000 allowed \(got 1001\)"):
        load_scenario(path)
    assert time.perf_counter() - started < 5.0
    out = tmp_path / "out"
    assert_cli_refuses(capsys, ["simulate", str(path), "--no-figures", "--out", str(out)],
                       "obstacles: at most 1000 allowed", out)


def test_a_file_over_the_size_limit_is_not_read(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, with_() + "#" * MAX_FILE_BYTES + "\n")
    with pytest.raises(ScenarioError, match="larger than the 10 MB"):
        load_scenario(path)
    out = tmp_path / "out"
    assert_cli_refuses(capsys, ["simulate", str(path), "--no-figures", "--out", str(out)], str(path), out)


def test_invalid_utf8_is_a_read_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, with_().encode() + b"description: \xff\xfe\n")
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(path)
    assert_cli_refuses(capsys, ["simulate", str(path), "--out", str(tmp_path / "out")], "cannot read",
                       tmp_path / "out")


# --------------------------------------------------------------------------- observations

O1 = Obstacles.from_arrays([[3.0, 0.0]], None, [0.3])
STATE, GOAL = [0.0, 0.0, 0.0, 0.0], [10.0, 0.0]
Z1, Z2 = np.zeros((1, 2)), np.zeros((2, 2))  # one and two obstacles at the origin

OBSERVATIONS = [
    ("state-3", lambda: Observation.build([0.0, 0.0, 0.0], GOAL, O1), "observation.state"),
    ("state-2x2", lambda: Observation.build([[0.0, 0.0], [0.0, 0.0]], GOAL, O1), "observation.state"),
    ("state-nan", lambda: Observation.build([math.nan, 0.0, 0.0, 0.0], GOAL, O1), "observation.state"),
    ("state-inf", lambda: Observation.build([0.0, 0.0, math.inf, 0.0], GOAL, O1), "observation.state"),
    ("state-text", lambda: Observation.build("abcd", GOAL, O1), "observation.state"),
    ("state-none", lambda: Observation.build(None, GOAL, O1), "observation.state"),
    ("state-huge-int", lambda: Observation.build([10**400, 0, 0, 0], GOAL, O1), "observation.state"),
    ("state-ragged", lambda: Observation.build([[0.0], [0.0, 0.0], 0.0], GOAL, O1), "observation.state"),
    ("goal-3", lambda: Observation.build(STATE, [1.0, 2.0, 3.0], O1), "observation.goal"),
    ("goal-nan", lambda: Observation.build(STATE, [math.nan, 0.0], O1), "observation.goal"),
    ("goal-dict", lambda: Observation.build(STATE, {"x": 1}, O1), "observation.goal"),
    ("obstacles-none", lambda: Observation.build(STATE, GOAL, None), "observation.obstacles"),
    ("obstacles-list", lambda: Observation.build(STATE, GOAL, [[3.0, 0.0]]), "observation.obstacles"),
    ("walls-list", lambda: Observation.build(STATE, GOAL, O1, [[0, 1]]), "observation.walls"),
    ("too-many-obstacles", lambda: Observation.build(STATE, GOAL, Obstacles.from_arrays(
        np.column_stack([np.arange(MAX_OBSTACLES + 1.0), np.full(MAX_OBSTACLES + 1, 50.0)]), None,
        np.full(MAX_OBSTACLES + 1, 0.1))), "observation.obstacles: at most"),
    ("positions-J3", lambda: Obstacles(np.zeros((2, 3)), Z2, np.zeros(2)), "obstacles.positions"),
    ("positions-0d", lambda: Obstacles(np.array(1.0), Z1, np.zeros(1)), "obstacles.positions"),
    ("positions-none", lambda: Obstacles(None, None, None), "obstacles.positions"),
    ("positions-text", lambda: Obstacles("ab", Z1, np.zeros(1)), "obstacles.positions"),
    ("velocities-shape", lambda: Obstacles(Z2, np.zeros((3, 2)), np.zeros(2)), "obstacles.velocities"),
    ("radii-mismatch", lambda: Obstacles(Z2, Z2, np.zeros(3)), "obstacles.radii"),
    ("radii-negative", lambda: Obstacles(Z1, Z1, -np.ones(1)), "obstacles.radii"),
    ("radii-nan", lambda: Obstacles(Z1, Z1, np.array([math.nan])), "obstacles.radii"),
    ("covariance-shape", lambda: Obstacles(Z1, Z1, np.ones(1), np.zeros((1, 2, 2))), "obstacles.covariance"),
    ("covariance-inf", lambda: Obstacles(Z1, Z1, np.ones(1), np.full((1, 4, 4), math.inf)),
     "obstacles.covariance"),
    ("from-arrays-J3", lambda: Obstacles.from_arrays(np.zeros((2, 3)), None, [0.1, 0.1]),
     "obstacles.positions"),
    ("from-arrays-1x3", lambda: Obstacles.from_arrays([[1.0, 2.0, 3.0]], None, [0.1]), "obstacles.positions"),
    ("from-arrays-flat-4", lambda: Obstacles.from_arrays([1.0, 2.0, 3.0, 4.0], None, [0.1, 0.1]),
     "obstacles.positions"),
    ("from-arrays-text", lambda: Obstacles.from_arrays("ab", None, [0.1]), "obstacles.positions"),
    ("from-arrays-ragged", lambda: Obstacles.from_arrays([[0.0, 0.0], [1.0]], None, [0.1, 0.1]),
     "obstacles.positions"),
    ("from-arrays-none", lambda: Obstacles.from_arrays(None, None, None), "obstacles.positions"),
    ("from-arrays-huge-int", lambda: Obstacles.from_arrays([[10**400, 0]], None, [0.1]),
     "obstacles.positions"),
    ("from-arrays-inf-velocity", lambda: Obstacles.from_arrays([[0.0, 0.0]], [[math.inf, 0.0]], [0.1]),
     "obstacles.velocities"),
    ("from-arrays-radii-text", lambda: Obstacles.from_arrays([[0.0, 0.0]], None, "x"), "obstacles.radii"),
    ("from-arrays-radii-none", lambda: Obstacles.from_arrays([[0.0, 0.0]], None, None), "obstacles.radii"),
    ("from-arrays-radii-mismatch", lambda: Obstacles.from_arrays([[0.0, 0.0]], None, [0.1, 0.2]),
     "obstacles.radii"),
    ("from-arrays-covariance", lambda: Obstacles.from_arrays([[0.0, 0.0]], None, [0.1], np.zeros((1, 3, 3))),
     "obstacles.covariance"),
    ("from-arrays-covariance-text", lambda: Obstacles.from_arrays([[0.0, 0.0]], None, [0.1], "x"),
     "obstacles.covariance"),
    ("walls-J3", lambda: Walls.from_arrays(np.zeros((2, 3)), np.zeros((2, 3)), [0.1, 0.1]), "walls.starts"),
    ("walls-text", lambda: Walls.from_arrays("ab", [[0.0, 0.0]], [0.1]), "walls.starts"),
    ("walls-none", lambda: Walls.from_arrays(None, None, None), "walls.starts"),
    ("walls-ragged", lambda: Walls.from_arrays([[0.0, 0.0], [1.0]], [[0.0, 0.0], [1.0, 1.0]], [0.1, 0.1]),
     "walls.starts"),
    ("walls-ends-mismatch", lambda: Walls.from_arrays([[0.0, 0.0]], [[1.0, 1.0], [2.0, 2.0]], [0.1]),
     "walls.ends"),
    ("walls-thickness-mismatch", lambda: Walls.from_arrays([[0.0, 0.0]], [[1.0, 1.0]], [0.1, 0.1]),
     "walls.thickness"),
    ("walls-thickness-negative", lambda: Walls.from_arrays([[0.0, 0.0]], [[1.0, 1.0]], [-0.1]),
     "walls.thickness"),
    ("walls-nan", lambda: Walls.from_arrays([[0.0, math.nan]], [[1.0, 1.0]], [0.1]), "walls.starts"),
    ("walls-direct", lambda: Walls(np.zeros((1, 3)), np.zeros(2), np.array([-1.0])), "walls.starts"),
    ("walls-direct-thickness", lambda: Walls(np.zeros((1, 2)), np.ones((1, 2)), np.array([0.0])),
     "walls.thickness"),
    ("step-not-an-observation", lambda: FPMPC().step({"state": STATE}), "observation: expected"),
    ("step-none", lambda: FPMPC().step(None), "observation: expected"),
]


@pytest.mark.parametrize(("build", "expected"), [c[1:] for c in OBSERVATIONS],
                         ids=[c[0] for c in OBSERVATIONS])
def test_bad_observation_names_the_field(build: Any, expected: str) -> None:
    with pytest.raises(ObservationError) as info:
        build()
    message = str(info.value)
    assert message.startswith(expected), message
    assert "\n" not in message


def test_valid_observation_inputs_still_work() -> None:
    one = Obstacles.from_arrays([3.0, 0.0], [0.1, 0.0], [0.3])  # one obstacle as [x, y]
    assert one.count == 1 and one.positions.shape == (1, 2)
    assert Obstacles.from_arrays([], None, []).count == 0
    assert Walls.from_arrays([], [], []).count == 0
    walls = Walls([[0.0, 2.0]], [[5.0, 2.0]], [0.2])  # lists are converted
    assert walls.starts.shape == (1, 2)
    command = FPMPC().step(Observation.build(np.array(STATE), np.array(GOAL), one, walls))
    assert math.isfinite(command.omega_r)


# --------------------------------------------------------------------------- command-line flags

GOOD_BENCH = ["--count", "1", "--families", "static", "--methods", "fpm", "--workers", "1", "--no-progress"]
GOOD_PERF = ["--obstacles", "0", "--steps", "10", "--samples", "1", "--reference", ""]

GENERATE = ["scenarios", "generate", "--family", "static"]
BAD_FLAGS = [
    # simulate
    (["simulate", "case1", "--method", "x"], "--method"),
    (["simulate", "case1", "--fallback", "stop"], "--fallback"),
    (["simulate", "no-such-scenario"], "unknown scenario"),
    (["simulate", "missing.yaml"], "no such scenario file"),
    (["simulate"], "scenario"),
    # bench
    (["bench", *GOOD_BENCH, "--count", "-1"], "count: must be in [0, 100000], got -1"),
    (["bench", *GOOD_BENCH, "--count", "1000000000"], "count: must be in [0, 100000]"),
    (["bench", *GOOD_BENCH, "--count", "x"], "--count"),
    (["bench", *GOOD_BENCH, "--workers", "0"], "workers: must be in [1, 256], got 0"),
    (["bench", *GOOD_BENCH, "--workers", "100000"], "workers: must be in [1, 256]"),
    (["bench", *GOOD_BENCH, "--noise", "abc"], "--noise"),
    (["bench", *GOOD_BENCH, "--noise", "-1"], "noise"),
    (["bench", *GOOD_BENCH, "--noise", "nan"], "noise"),
    (["bench", *GOOD_BENCH, "--noise", "inf"], "noise"),
    (["bench", *GOOD_BENCH, "--noise", "2"], "noise"),
    (["bench", *GOOD_BENCH, "--noise", ","], "noise: expected at least one"),
    (["bench", *GOOD_BENCH, "--fallbacks", "stop"], "fallbacks"),
    (["bench", *GOOD_BENCH, "--fallbacks", ","], "fallbacks: expected at least one"),
    (["bench", *GOOD_BENCH, "--motions", "spin"], "motions"),
    (["bench", *GOOD_BENCH, "--motions", ","], "motions: expected at least one"),
    (["bench", *GOOD_BENCH, "--methods", "x"], "methods"),
    (["bench", *GOOD_BENCH, "--methods", ","], "methods: expected at least one"),
    (["bench", *GOOD_BENCH, "--families", "nope"], "families: unknown value 'nope'"),
    (["bench", *GOOD_BENCH, "--families", ","], "families: expected at least one"),
    (["bench", *GOOD_BENCH, "--seed", "-1"], "seed: must be in [0, "),
    (["bench", *GOOD_BENCH, "--seed", str(2**64)], "seed: must be in [0, "),
    (["bench", *GOOD_BENCH, "--scenarios", "missing.yaml"], "no such scenario file"),
    (["bench", *GOOD_BENCH, "--count", "0"], "nothing to run"),
    (["bench", *GOOD_BENCH, "--executor", "dask"], "scheduler"),
    (["bench", *GOOD_BENCH, "--executor", "spark"], "--executor"),
    # perf
    (["perf", *GOOD_PERF, "--obstacles", "a,b"], "--obstacles"),
    (["perf", *GOOD_PERF, "--obstacles", "-1"], "obstacles: must be in [0, 1000], got -1"),
    (["perf", *GOOD_PERF, "--obstacles", "1001"], "obstacles: must be in [0, 1000], got 1001"),
    (["perf", *GOOD_PERF, "--obstacles", ","], "obstacles: expected at least one"),
    (["perf", *GOOD_PERF, "--steps", "0"], "steps: must be in [2, 200], got 0"),
    (["perf", *GOOD_PERF, "--steps", "100000"], "steps: must be in [2, 200], got 100000"),
    (["perf", *GOOD_PERF, "--steps", "1.5"], "--steps"),
    (["perf", *GOOD_PERF, "--samples", "0"], "samples: must be in [1, 100000], got 0"),
    (["perf", *GOOD_PERF, "--samples", "-5"], "samples: must be in [1, 100000], got -5"),
    (["perf", *GOOD_PERF, "--samples", "1e9"], "--samples"),
    (["perf", *GOOD_PERF, "--reference", "bogus"], "reference: unknown method 'bogus'"),
    # scenarios generate
    ([*GENERATE, "--count", "0"], "count: must be in [1, 100000] (got 0)"),
    ([*GENERATE, "--count", str(10**9)], "count: must be in [1, 100000]"),
    ([*GENERATE, "--count", "1", "--family", "nope"], "family: unknown family 'nope'"),
    ([*GENERATE, "--count", "1", "--seed", "-1"], "seed: must be in [0, "),
    ([*GENERATE, "--count", "1", "--seed", str(2**70)], "seed: must be in"),
    (["scenarios", "generate", "--count", "1"], "--family"),
    (["scenarios", "bogus"], "invalid choice"),
    # unknown or missing subcommand, bad compare runs
    (["bogus"], "invalid choice: 'bogus'"),
    ([], "required"),
    (["compare", "case1"], "RUN"),
    (["compare", "case1", "case1:proposed"], "run: expected SCENARIO:METHOD, got 'case1'"),
    (["compare", ":proposed", "case1:proposed"], "run: expected SCENARIO:METHOD"),
    (["compare", "case1:", "case1:proposed"], "run: unknown method ''"),
    (["compare", "case1:bogus", "case1:proposed"], "run: unknown method 'bogus'"),
    (["compare", "case1:proposed", "case2:proposed"], "runs: the two runs must be of one scenario"),
    (["compare", "missing.yaml:proposed", "case1:proposed"], "no such scenario file"),
    (["reproduce", "--bogus"], "unrecognized arguments"),
]


def _with_out(argv: list[str], out: Path) -> list[str]:
    if not argv or argv[0] not in ("simulate", "bench", "perf", "compare", "reproduce", "scenarios"):
        return argv
    if argv[:2] == ["scenarios", "bogus"] or argv == ["simulate"]:
        return argv
    return [*argv, "--out", str(out)]


@pytest.mark.parametrize(("argv", "expected"), BAD_FLAGS, ids=[" ".join(a) or "<none>" for a, _ in BAD_FLAGS])
def test_bad_flag_exits_2_before_any_work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                          capsys: pytest.CaptureFixture[str], argv: list[str],
                                          expected: str) -> None:
    monkeypatch.chdir(tmp_path)  # relative names are not found as files; a default out/ would show
    out = tmp_path / "out"
    started = time.perf_counter()
    assert_cli_refuses(capsys, _with_out(argv, out), expected, out)
    assert time.perf_counter() - started < 10.0
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_out_that_is_a_file_is_refused_before_the_run(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "taken"
    blocker.write_text("not a folder")
    started = time.perf_counter()
    for argv in (["simulate", "case1", "--no-figures"], ["compare", "case1:proposed", "case1:fpm"],
                 ["perf", *GOOD_PERF], ["bench", *GOOD_BENCH]):
        assert_cli_refuses(capsys, [*argv, "--out", str(blocker)], "out: ")
    assert time.perf_counter() - started < 10.0
    assert blocker.read_text() == "not a folder"


def test_a_bad_scenario_among_bench_files_fails_before_the_campaign(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "scenarios"
    folder.mkdir()
    (folder / "a.yaml").write_text(with_(name="a"))
    (folder / "b.yaml").write_text(obstacle(radius=-1))
    out = tmp_path / "out"
    assert_cli_refuses(capsys, ["bench", *GOOD_BENCH, "--scenarios", str(folder), "--out", str(out)],
                       "obstacles[0].radius: must be >= 0", out)


def test_an_empty_scenario_folder_is_refused_by_name(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "empty"
    folder.mkdir()
    out = tmp_path / "out"
    assert_cli_refuses(capsys, ["bench", "--scenarios", str(folder), "--no-progress", "--out", str(out)],
                       f"scenarios: no scenario files (*.yaml, *.yml) in folder {folder}", out)


def test_scenario_name_cannot_steer_the_default_output_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    path = _write(tmp_path, with_(name="../../escape/x", duration=0.1, obstacles=[]))
    assert main(["simulate", str(path), "--no-figures"]) == 0
    assert (tmp_path / "out" / "_.._escape_x-proposed" / "metrics.json").exists()
    assert not (tmp_path.parent / "escape").exists()


def test_a_baseline_whose_optional_package_is_missing_is_refused_by_name(monkeypatch):
    """Without the baselines' extra (pyrvo, CasADi), asking for such a method is a clear error that
    names the package and the install command, not an ImportError from deep inside."""
    from fpmpc import methods
    from fpmpc.errors import ParameterError
    from fpmpc.scenarios.scenario import load_scenario

    monkeypatch.setitem(methods.METHODS, "nmpc", "fpmpc_no_such_package.nmpc:make")
    with pytest.raises(ParameterError, match=r"method: 'nmpc' needs fpmpc_no_such_package, which is "
                                             r"not installed; install the baselines with: pip install "):
        methods.make_controller(load_scenario("case1"), "nmpc")
