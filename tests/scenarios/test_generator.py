"""Tests of fpmpc.scenarios.generator: validity, determinism, the clear start and goal, each
family's shape."""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from fpmpc.errors import ScenarioError
from fpmpc.model.geometry import point_segment_distance
from fpmpc.scenarios import generator as gen
from fpmpc.scenarios.generator import FAMILIES, generate, write_scenarios
from fpmpc.scenarios.scenario import load_scenario, scenario_from_dict, scenario_to_dict

COUNT = 30  # scenarios per family in the property tests
ROUNDING = 1e-3  # [m], [s], [deg] slack for the 4-decimal rounding of generated numbers
V_C = gen.ROBOT.speed


@pytest.fixture(scope="module")
def scenarios() -> dict[str, list[dict[str, Any]]]:
    """``COUNT`` scenarios of every family for seed 11."""
    return {family: generate(family, COUNT, 11) for family in FAMILIES}


def arrays(mapping: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    obs = mapping["obstacles"]
    p = np.array([o["position"] for o in obs], dtype=float).reshape(-1, 2)
    v = np.array([o["velocity"] for o in obs], dtype=float).reshape(-1, 2)
    r = np.array([o["radius"] for o in obs], dtype=float)
    return p, v, r


def wall_arrays(mapping: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(from, to, thickness)`` of the mapping's walls, shapes (W, 2), (W, 2), (W,)."""
    walls = mapping.get("walls", [])
    a = np.array([w["from"] for w in walls], dtype=float).reshape(-1, 2)
    b = np.array([w["to"] for w in walls], dtype=float).reshape(-1, 2)
    t = np.array([w["thickness"] for w in walls], dtype=float)
    return a, b, t


# --------------------------------------------------------------------------- validity and files


def test_families_are_described() -> None:
    assert set(FAMILIES) == {"crossing", "head_on", "overtaking", "gap", "static", "crowd", "corridor"}
    assert all(isinstance(d, str) and d and "\n" not in d for d in FAMILIES.values())


def test_stream_ids_are_positions_and_never_change() -> None:
    # Appending a family must leave every existing family's scenarios as they were.
    assert gen.FAMILY_STREAMS == {"crossing": 0, "head_on": 1, "overtaking": 2, "gap": 3, "static": 4,
                                  "crowd": 5, "corridor": 6}


def test_only_the_corridor_has_walls(scenarios: dict[str, list[dict[str, Any]]]) -> None:
    for family, mappings in scenarios.items():
        assert all(("walls" in m) == (family == "corridor") for m in mappings), family


@pytest.mark.parametrize("family", list(FAMILIES))
def test_written_files_load_and_round_trip(family: str, tmp_path: Path) -> None:
    mappings = generate(family, 4, 7)
    paths = write_scenarios(family, 4, 7, tmp_path / "deep" / "out")
    assert [p.name for p in paths] == [f"{family}-s7-{i:03d}.yaml" for i in range(4)]
    assert sorted(paths) == sorted((tmp_path / "deep" / "out").iterdir())
    for i, (mapping, path) in enumerate(zip(mappings, paths, strict=True)):
        assert mapping["name"] == f"{family}-s7-{i:03d}"
        for word in (family, "seed 7", f"index {i}"):
            assert word in mapping["description"]
        loaded = load_scenario(path)
        assert loaded == scenario_from_dict(mapping)
        assert scenario_to_dict(loaded) == mapping  # the file holds exactly the mapping's values
        assert yaml.safe_load(path.read_text(encoding="utf-8")) == mapping


@pytest.mark.parametrize("family", list(FAMILIES))
def test_common_frame(family: str, scenarios: dict[str, list[dict[str, Any]]]) -> None:
    for m in scenarios[family]:
        assert m["version"] == 1
        assert m["start"] == {"position": [0.0, 0.0], "theta_r": 0.0, "theta_t": 0.0}
        assert m["goal"] == {"position": [12.0, 0.0], "tolerance": 0.3}
        assert m["duration"] == 60.0
        assert m["robot"] == {"width": 1.0, "depth": 0.4, "speed": 0.5}
        _, _, r = arrays(m)
        assert r.size >= 1
        high = gen.STATIC_RADIUS[1] if family in ("gap", "static") else gen.OBSTACLE_RADIUS[1]
        assert np.all((r >= 0.2) & (r <= high))


def test_length_parameter() -> None:
    for family in FAMILIES:
        for m in generate(family, 3, 2, length=30.0):
            assert m["goal"]["position"] == [30.0, 0.0]
            assert m["duration"] == pytest.approx(max(60.0, 2.5 * 30.0 / V_C))
            scenario_from_dict(m)
        generate(family, 3, 2, length=gen.MIN_LENGTH)


# --------------------------------------------------------------------------- determinism


def test_same_seed_same_bytes(tmp_path: Path) -> None:
    for family in FAMILIES:
        a = write_scenarios(family, 3, 5, tmp_path / "a")
        b = write_scenarios(family, 3, 5, tmp_path / "b")
        assert [p.read_bytes() for p in a] == [p.read_bytes() for p in b]


def test_different_seeds_differ() -> None:
    for family in FAMILIES:
        a = [m["obstacles"] for m in generate(family, 3, 5)]
        b = [m["obstacles"] for m in generate(family, 3, 6)]
        assert all(x != y for x, y in zip(a, b, strict=True))
        assert a[0] != a[1]  # and scenarios of one seed differ from each other


def test_scenario_independent_of_count() -> None:
    for family in FAMILIES:
        five = generate(family, 5, 9)
        assert generate(family, 1, 9) == five[:1]
        assert generate(family, 12, 9)[:5] == five


def test_families_use_different_streams() -> None:
    # The same draws interpreted by two families would correlate them; their streams differ.
    assert len(set(gen.FAMILY_STREAMS.values())) == len(FAMILIES)


# --------------------------------------------------------------------------- clear start and goal


@pytest.mark.parametrize("family", list(FAMILIES))
def test_start_and_goal_clear(family: str, scenarios: dict[str, list[dict[str, Any]]]) -> None:
    half_diag = math.hypot(0.5, 0.2)
    for m in scenarios[family]:
        p, v, r = arrays(m)
        goal = np.array(m["goal"]["position"])
        tol = m["goal"]["tolerance"]
        assert np.all(np.linalg.norm(p, axis=1) > half_diag + r + 0.3)
        assert np.all(np.linalg.norm(p - goal, axis=1) > r + tol + 0.3)
        # ... and stays clear of the start for the first START_GRACE seconds.
        for t in np.linspace(0.0, gen.START_GRACE, 41):
            assert np.all(np.linalg.norm(p + v * t, axis=1) > half_diag + r + 0.3)
        # The robot at the start does not touch anything (scenario_from_dict checks it too).
        s = scenario_from_dict(m)
        assert np.all(s.robot.rectangle_clearance(s.start, s.obstacles.positions, s.obstacles.radii) > 0.3)
        # Walls: the start's covering circle and the goal circle are clear of them by the same
        # margins, and no obstacle starts inside or touching a wall.
        a, b, thickness = wall_arrays(m)
        if thickness.size:
            half = 0.5 * thickness
            assert np.all(point_segment_distance(np.zeros(2), a, b) - half > half_diag + 0.3)
            assert np.all(point_segment_distance(goal, a, b) - half > tol + 0.3)
            gaps = point_segment_distance(p[:, None], a[None], b[None]) - r[:, None] - half[None]
            assert np.all(gaps >= gen.SEPARATION - ROUNDING)


def test_impossible_placement_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(gen, "START_CLEARANCE", 100.0)
    with pytest.raises(ScenarioError, match=r"length: cannot place a static circle clear of the start"):
        generate("static", 1, 0)


# --------------------------------------------------------------------------- family properties


def test_crossing(scenarios: dict[str, list[dict[str, Any]]]) -> None:
    sides = set()
    for m in scenarios["crossing"]:
        p, v, _ = arrays(m)
        assert gen.CROSSING_MOVERS[0] <= len(p) <= gen.CROSSING_MOVERS[1]
        for (x0, y0), (vx, vy) in zip(p, v, strict=True):
            speed = math.hypot(vx, vy)
            assert 0.1 - ROUNDING <= speed <= 0.6 + ROUNDING
            assert vy != 0.0 and y0 * vy < 0.0  # heads towards the x axis
            t_cross = -y0 / vy
            x_cross = x0 + vx * t_cross
            assert 0.0 < x_cross < 12.0
            angle = math.degrees(math.atan2(abs(vy), vx))
            assert 30.0 - ROUNDING <= angle <= 150.0 + ROUNDING
            assert abs(t_cross - x_cross / V_C) <= gen.CROSSING_TIME_OFFSET + 0.01
            sides.add(np.sign(y0))
    assert sides == {-1.0, 1.0}


def test_head_on(scenarios: dict[str, list[dict[str, Any]]]) -> None:
    for m in scenarios["head_on"]:
        p, v, _ = arrays(m)
        assert gen.HEAD_ON_MOVERS[0] <= len(p) <= gen.HEAD_ON_MOVERS[1]
        assert np.all(v[:, 0] < 0.0)
        speed = np.linalg.norm(v, axis=1)
        assert np.all((speed >= 0.1 - ROUNDING) & (speed <= 0.6 + ROUNDING))
        # Where a straight-driving robot meets it, the mover is near the path.
        t_meet = p[:, 0] / (V_C - v[:, 0])
        assert np.all(np.abs(p[:, 1] + v[:, 1] * t_meet) <= gen.HEAD_ON_LATERAL + 0.01)


def test_overtaking(scenarios: dict[str, list[dict[str, Any]]]) -> None:
    for m in scenarios["overtaking"]:
        p, v, _ = arrays(m)
        assert gen.OVERTAKING_MOVERS[0] <= len(p) <= gen.OVERTAKING_MOVERS[1]
        assert np.all((v[:, 0] > 0.0) & (v[:, 0] < V_C))
        speed = np.linalg.norm(v, axis=1)
        assert np.all((speed >= 0.05 - ROUNDING) & (speed <= 0.3 + ROUNDING))
        assert np.all(p[:, 0] > 0.0)  # ahead of the robot
        # A straight-driving robot catches it before the goal, near the path.
        t_catch = p[:, 0] / (V_C - v[:, 0])
        assert np.all(V_C * t_catch < 12.0)
        assert np.all(np.abs(p[:, 1] + v[:, 1] * t_catch) <= gen.OVERTAKING_LATERAL + 0.01)


def test_gap(scenarios: dict[str, list[dict[str, Any]]]) -> None:
    depth, width = 0.4, 1.0
    for m in scenarios["gap"]:
        p, v, r = arrays(m)
        assert np.all(v == 0.0)
        (a, b), (ra, rb) = p[:2], r[:2]
        free = np.linalg.norm(a - b) - ra - rb
        assert 0.55 - ROUNDING <= free <= 0.95 + ROUNDING
        assert depth < free < width
        # The path (y = 0) crosses the segment between the jambs' centres inside the free part.
        assert a[1] * b[1] < 0.0
        s = a[1] / (a[1] - b[1])  # fraction of the way from a to b at y = 0
        hit = a + s * (b - a)
        assert 0.0 < hit[0] < 12.0
        assert np.linalg.norm(hit - a) > ra and np.linalg.norm(hit - b) > rb
        # The rest of the wall is closed to the robot: neighbouring circles along the wall leave
        # less than its depth, and the wall reaches far from the path on both sides.
        axis = (b - a) / np.linalg.norm(b - a)
        order = np.argsort((p - hit) @ axis)
        chinks = [np.linalg.norm(p[i] - p[j]) - r[i] - r[j] for i, j in itertools.pairwise(order)]
        gaps = sorted(chinks)
        assert gaps[-1] == pytest.approx(free)
        assert gaps[-2] < depth
        along = (p - hit) @ axis
        assert along.min() < -gen.GAP_WALL_EXTENT[0] + 1.0 and along.max() > gen.GAP_WALL_EXTENT[0] - 1.0


def test_static(scenarios: dict[str, list[dict[str, Any]]]) -> None:
    for m in scenarios["static"]:
        p, v, r = arrays(m)
        assert 3 <= len(p) <= 10
        assert np.all(v == 0.0)
        assert np.all((r >= 0.2) & (r <= 0.5))
        assert np.all((p[:, 0] > 0.0) & (p[:, 0] < 12.0))


def test_crowd(scenarios: dict[str, list[dict[str, Any]]]) -> None:
    for m in scenarios["crowd"]:
        p, v, _ = arrays(m)
        assert 5 <= len(p) <= 15
        assert np.all(np.linalg.norm(v, axis=1) <= 0.5 + ROUNDING)


def test_corridor(scenarios: dict[str, list[dict[str, Any]]]) -> None:
    thickness = gen.CORRIDOR_WALL_THICKNESS
    x_ends = (-gen.CORRIDOR_OVERHANG, 12.0 + gen.CORRIDOR_OVERHANG)
    directions, crossings = set(), 0
    for m in scenarios["corridor"]:
        a, b, t = wall_arrays(m)
        p, v, r = arrays(m)
        # Two straight walls parallel to the path (+x), one on each side, symmetric about it.
        assert len(t) in (2, 4) and np.all(t == thickness)
        assert np.all(a[:, 1] == b[:, 1]) and np.all(a[:, 0] < b[:, 0])
        y_wall = float(a[0, 1])
        assert y_wall > 0.0 and set(a[:, 1]) == {y_wall, -y_wall}
        free = 2.0 * y_wall - thickness  # between the walls' surfaces
        assert gen.CORRIDOR_WIDTH[0] - ROUNDING <= free <= gen.CORRIDOR_WIDTH[1] + ROUNDING
        for side in (y_wall, -y_wall):
            xs = np.sort(np.concatenate([a[a[:, 1] == side, 0], b[b[:, 1] == side, 0]]))
            assert (xs[0], xs[-1]) == x_ends  # from before the start to after the goal
        # Movers walking along the aisle: along +-x at walking speed, between the walls for good.
        along = v[:, 1] == 0.0
        assert gen.CORRIDOR_MOVERS[0] <= along.sum() <= gen.CORRIDOR_MOVERS[1]
        speed = np.abs(v[along, 0])
        assert np.all((speed >= 0.2 - ROUNDING) & (speed <= 0.8 + ROUNDING))
        assert np.all(np.abs(p[along, 1]) + r[along] + gen.CORRIDOR_WALL_GAP <= 0.5 * free + ROUNDING)
        directions.update(np.sign(v[along, 0]))
        # ... each of them met by a robot driving straight along the path, inside the aisle.
        t_meet = p[along, 0] / (V_C - v[along, 0])
        x_meet = V_C * t_meet
        assert np.all((x_meet > 0.0) & (x_meet < 12.0))
        if len(t) == 2:
            assert along.all()
            continue
        # A cross aisle: one opening in each wall, opposite each other, and the last obstacle
        # crossing through them at walking speed, square to the path.
        crossings += 1
        assert along.sum() == len(p) - 1 and not along[-1]
        gaps = [(b[a[:, 1] == side, 0].min(), a[a[:, 1] == side, 0].max()) for side in (y_wall, -y_wall)]
        assert gaps[0] == gaps[1]
        lo, hi = gaps[0]
        opening = hi - lo - thickness
        assert gen.CORRIDOR_OPENING[0] - ROUNDING <= opening <= gen.CORRIDOR_OPENING[1] + ROUNDING
        (x, y), (vx, vy), radius = p[-1], v[-1], r[-1]
        assert vx == 0.0 and y * vy < 0.0  # heads towards the path
        assert 0.2 - ROUNDING <= abs(vy) <= 0.8 + ROUNDING
        assert lo + 0.5 * thickness + radius < x < hi - 0.5 * thickness - radius  # clears the wall ends
        t_cross = -y / vy
        assert abs(t_cross - x / V_C) <= gen.CORRIDOR_TIME_OFFSET + 0.01
    assert directions == {-1.0, 1.0}  # head-on and same-way movers
    assert 0 < crossings < len(scenarios["corridor"])


def test_corridor_walls_load_as_walls() -> None:
    for m in generate("corridor", 5, 3, length=gen.MIN_LENGTH):
        s = scenario_from_dict(m)
        a, b, t = wall_arrays(m)
        assert s.walls.count == len(t) >= 2
        np.testing.assert_array_equal(s.walls.starts, a)
        np.testing.assert_array_equal(s.walls.ends, b)
        np.testing.assert_allclose(s.walls.radii, 0.5 * t)


def test_impossible_wall_placement_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(gen, "CORRIDOR_WIDTH", (0.5, 0.6))  # walls too close to the start
    with pytest.raises(ScenarioError, match=r"length: cannot place the corridor walls clear of the start"):
        generate("corridor", 1, 0)


@pytest.mark.parametrize("family", ["crossing", "head_on", "overtaking", "static", "crowd", "corridor"])
def test_obstacles_apart_at_start(family: str, scenarios: dict[str, list[dict[str, Any]]]) -> None:
    for m in scenarios[family]:
        p, _, r = arrays(m)
        d = np.linalg.norm(p[:, None] - p[None], axis=2) - r[:, None] - r[None]
        np.fill_diagonal(d, np.inf)
        assert np.all(d >= gen.SEPARATION - ROUNDING)


# --------------------------------------------------------------------------- bad arguments


def test_unknown_family_suggests_closest() -> None:
    with pytest.raises(ScenarioError, match=r"^family: unknown family 'crosing'; did you mean 'crossing'\?"):
        generate("crosing", 1, 0)
    with pytest.raises(ScenarioError, match=r"^family: .*head_on"):
        write_scenarios("zzz", 1, 0, Path("unused"))


@pytest.mark.parametrize("count", [0, -3, 100_001, 2.5, True, "4"])
def test_bad_count(count: Any, tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"^count: "):
        generate("static", count, 0)
    with pytest.raises(ScenarioError, match=r"^count: "):
        write_scenarios("static", count, 0, tmp_path / "x")
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("seed", [-1, 1.5, None])
def test_bad_seed(seed: Any) -> None:
    with pytest.raises(ScenarioError, match=r"^seed: "):
        generate("static", 1, seed)


@pytest.mark.parametrize("length", [0.0, -12.0, 4.9, math.inf, math.nan, 1e6, "12"])
def test_bad_length(length: Any) -> None:
    with pytest.raises(ScenarioError, match=r"^length: "):
        generate("static", 1, 0, length=length)


def test_out_not_a_folder(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"^out: cannot write"):
        write_scenarios("static", 1, 0, blocker)
