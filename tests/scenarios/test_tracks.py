"""Scenarios from recorded pedestrian tracks: parsing, windows, clear starts, determinism, limits."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from fpmpc.cli import main
from fpmpc.errors import ScenarioError
from fpmpc.scenarios import tracks
from fpmpc.scenarios.scenario import load_scenario, scenario_from_dict

EXCERPT = Path(__file__).parents[1] / "data" / "zara01_excerpt.txt"
WINDOW = 20.0  # [s] the excerpt holds 28 s


@pytest.fixture(scope="module")
def excerpt() -> tracks.Tracks:
    return tracks.read_tracks(EXCERPT)


def test_parse_rows_times_and_people(excerpt):
    assert excerpt.frame_period == tracks.FRAME_PERIOD
    assert len(excerpt.people) == 20
    assert sum(len(r) for r in excerpt.people.values()) == 565
    rows = excerpt.people[1]
    assert rows[0].tolist() == pytest.approx([0.0, 13.4487205051, 3.93788669527])
    assert np.all(np.diff(rows[:, 0]) > 0)
    assert np.diff(rows[:, 0])[0] == pytest.approx(0.4)  # 10 frames
    slow = tracks.parse_tracks("0 1 0 0\n10 1 1 0\n", "f", frame_period=0.8)
    assert slow.people[1][1, 0] == pytest.approx(0.8)


@pytest.mark.parametrize(("text", "message"), [
    ("0 1 2 3\n10 1 2\n", "f.txt, line 2: expected 4 numbers"),
    ("0 1 2 3\n10 1 x 3\n", "f.txt, line 2: not a number"),
    ("# c\n\n0 1 nan 3\n", "f.txt, line 3: numbers must be finite"),
    ("0 1 inf 3\n", "f.txt, line 1: numbers must be finite"),
    ("0 1.5 2 3\n", "f.txt, line 1: frame must be >= 0 and person_id an integer"),
    ("0 1 2 3\n0 1 2 4\n", "f.txt, line 2: person 1 already has a row for frame 0 (line 1)"),
    ("# only a comment\n", "f.txt: no rows"),
])
def test_malformed_rows_name_file_and_line(text, message):
    with pytest.raises(ScenarioError, match=message.replace("(", r"\(").replace(")", r"\)")):
        tracks.parse_tracks(text, "f.txt")


def test_missing_file_and_bad_frame_period(tmp_path):
    with pytest.raises(ScenarioError, match="cannot read"):
        tracks.read_tracks(tmp_path / "none.txt")
    with pytest.raises(ScenarioError, match="frame_period: must be in"):
        tracks.parse_tracks("0 1 0 0\n", "f", frame_period=0.0)


def test_waypoints_extrapolate_before_the_first_and_after_the_last_row():
    rows = np.array([[5.0, 0.0, 0.0], [5.4, 0.4, 0.0], [6.0, 1.0, 0.0], [6.4, 1.0, 0.8]])
    pts = tracks.person_points(rows, t0=4.0, duration=10.0)
    assert pts[0].tolist() == pytest.approx([0.0, -1.0, 0.0])  # 1 s before at 1 m/s along +x
    assert pts[-1].tolist() == pytest.approx([10.0, 1.0, 0.8 + 2.0 * 7.6])  # on at 2 m/s along +y
    s = scenario_from_dict({"name": "p", "start": {"position": [50.0, 50.0]},
                            "goal": {"position": [60.0, 50.0]},
                            "obstacles": [{"radius": 0.25, "motion": {"type": "waypoints",
                                                                      "points": pts.tolist()}}],
                            "duration": 10.0})
    assert s.obstacles_at(0.5)[0].tolist() == pytest.approx([-0.5, 0.0])
    assert s.obstacles_at(1.2)[0].tolist() == pytest.approx([0.2, 0.0])  # recorded: 0.2 s after 5.0
    assert s.obstacles_at(9.0)[0].tolist() == pytest.approx([1.0, 0.8 + 2.0 * 6.6])
    single = tracks.person_points(np.array([[7.0, 2.0, 3.0]]), t0=4.0, duration=10.0)
    assert single.tolist() == [[0.0, 2.0, 3.0], [3.0, 2.0, 3.0], [10.0, 2.0, 3.0]]  # stands


def test_window_people_and_clear_start(excerpt):
    (m,) = tracks.scenarios_from_tracks(excerpt, 1, seed=3, window=WINDOW)
    s = scenario_from_dict(m)
    assert s.duration == WINDOW
    assert math.dist(s.start[:2], s.goal) == pytest.approx(tracks.PATH_LENGTH, abs=1e-3)
    assert s.start[2] == s.start[3] == pytest.approx(math.atan2(*(s.goal - s.start[:2])[::-1]), abs=1e-3)
    t0 = float(m["description"].split("window from ")[1].split(" s")[0])
    seen = [p for p, r in excerpt.people.items() if r[-1, 0] >= t0 - 0.05 and r[0, 0] <= t0 + WINDOW + 0.05]
    assert len(seen) - 1 <= s.obstacles.count <= len(seen)  # t0 is shown rounded to 0.1 s
    assert set(s.obstacles.radii) == {tracks.PERSON_RADIUS}
    h = math.hypot(0.5, 0.2)
    grace = np.arange(0.0, tracks.START_GRACE + 1e-9, 0.05)
    gap = np.linalg.norm(s.obstacles_at(grace) - s.start[:2], axis=-1) - h - tracks.PERSON_RADIUS
    assert gap.min() > tracks.START_CLEARANCE
    assert np.min(np.linalg.norm(s.obstacles_at(0.0) - s.goal, axis=-1)) > 0.25 + 0.3


def test_same_file_and_seed_same_scenarios(excerpt, tmp_path):
    a = tracks.scenarios_from_tracks(excerpt, 3, seed=5, window=WINDOW)
    b = tracks.scenarios_from_tracks(tracks.read_tracks(EXCERPT), 2, seed=5, window=WINDOW)
    assert a[:2] == b
    assert a != tracks.scenarios_from_tracks(excerpt, 3, seed=6, window=WINDOW)
    assert [m["name"] for m in a] == [f"zara01_excerpt-s5-{i:03d}" for i in range(3)]
    for out in ("one", "two"):
        assert main(["scenarios", "from-tracks", str(EXCERPT), "--count", "2", "--seed", "5", "--out",
                     str(tmp_path / out), "--window", str(WINDOW)]) == 0
    files = sorted((tmp_path / "one").glob("*.yaml"))
    assert [f.read_bytes() for f in files] == [(tmp_path / "two" / f.name).read_bytes() for f in files]
    assert yaml.safe_load(files[0].read_text()) == a[0]
    assert load_scenario(str(files[0])).name == a[0]["name"]


def test_obstacle_limit_keeps_the_people_nearest_the_path(excerpt):
    (full,) = tracks.scenarios_from_tracks(excerpt, 1, seed=2, window=WINDOW)
    (few,) = tracks.scenarios_from_tracks(excerpt, 1, seed=2, window=WINDOW, max_obstacles=3)
    assert len(few["obstacles"]) == 3 < len(full["obstacles"])
    assert f"{len(full['obstacles']) - 3} farther people left out (at most 3 obstacles)" in few["description"]
    s = scenario_from_dict(full)
    times = np.arange(0.0, WINDOW + 1e-9, 0.1)
    a, b = s.start[:2], s.goal
    p = s.obstacles_at(times)  # (M, J, 2)
    ab = b - a
    u = np.clip(((p - a) @ ab) / (ab @ ab), 0, 1)
    near = np.min(np.linalg.norm(p - (a + u[..., None] * ab), axis=-1), axis=0)
    kept = {tuple(o["motion"]["points"][0]) for o in few["obstacles"]}
    nearest = {tuple(full["obstacles"][j]["motion"]["points"][0]) for j in np.argsort(near)[:3]}
    assert kept == nearest


def test_bad_arguments_name_themselves(excerpt):
    with pytest.raises(ScenarioError, match="count: must be in"):
        tracks.scenarios_from_tracks(excerpt, 0, seed=1)
    with pytest.raises(ScenarioError, match="window: must be in"):
        tracks.scenarios_from_tracks(excerpt, 1, seed=1, window=100.0)
    with pytest.raises(ScenarioError, match="family: unknown recorded family"):
        tracks.recorded_file("zara02")
    assert main(["scenarios", "from-tracks", str(EXCERPT), "--count", "1", "--out", "/tmp/x",
                 "--frame-period", "-1"]) == 2


def test_recorded_families_read_the_shipped_files():
    for family, (name, _) in tracks.RECORDED_FAMILIES.items():
        assert tracks.recorded_file(family).name == name
    (m,) = tracks.recorded_scenarios("zara01", 1, seed=1)
    assert m["name"] == "zara01-s1-000" and m["duration"] == tracks.WINDOW


def test_bench_accepts_recorded_families():
    from fpmpc.experiments.bench import campaign_tasks, family_names

    assert family_names()[-3:] == list(tracks.RECORDED_FAMILIES)
    (task,) = campaign_tasks(["eth"], 1, 1, ["proposed"])
    assert task.family == "eth" and task.scenario == tracks.recorded_scenarios("eth", 1, 1)[0]
    assert main(["bench", "--families", "eth,zara02", "--count", "1", "--out", "/tmp/none"]) == 2
