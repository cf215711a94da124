"""Tests of the reactive families (fpmpc.scenarios.crowdnav) and of the CrowdNav metrics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fpmpc import scenario_from_dict, simulate
from fpmpc.experiments.bench import RECORD_FIELDS, Task, family_names, run_task
from fpmpc.scenarios import crowdnav
from fpmpc.scenarios.generator import FAMILIES, REACTIVE_FAMILIES, generate, half_diagonal
from fpmpc.sim.metrics import close_share, metrics, separations


def test_family_names_cover_layouts_humans_and_visibility() -> None:
    names = list(REACTIVE_FAMILIES)
    assert len(names) == 14 and names[-2:] == ["factory_aisle", "factory_aisle_invisible"]
    assert {"circle_crossing_5_visible", "square_crossing_20_invisible"} <= set(names)
    assert not set(names) & set(FAMILIES)  # the default campaign is unchanged
    assert set(names) <= set(family_names())


@pytest.mark.parametrize("family", ["circle_crossing_10_visible", "square_crossing_5_invisible"])
def test_crossing_layouts(family: str) -> None:
    n = int(family.split("_")[2])
    sees = family.endswith("_visible")
    mappings = generate(family, 5, 3)
    assert mappings == generate(family, 5, 3)  # deterministic
    assert generate(family, 2, 3) == mappings[:2]  # scenario i does not depend on the count
    for m in mappings:
        obs = m["obstacles"]
        assert len(obs) == n
        for o in obs:
            mo = o["motion"]
            assert mo["type"] == "orca" and mo["sees_robot"] is sees and mo["speed"] == 0.5
            assert o["radius"] == crowdnav.HUMAN_RADIUS and o["velocity"] == [0.0, 0.0]
            p, g = np.array(o["position"]), np.array(mo["goals"][0])
            if family.startswith("circle"):
                np.testing.assert_allclose(p + g, [12.0, 0.0], atol=1e-3)  # goal opposite the start
                assert abs(math.hypot(p[0] - 6.0, p[1]) - 6.0) <= math.sqrt(2) * 0.5 + 1e-3
            else:
                assert p[1] * g[1] <= 0.0  # crosses the path
            assert math.hypot(*p) > half_diagonal() + 0.3 + 0.3
        starts = np.array([o["position"] for o in obs])
        d = np.linalg.norm(starts[:, None] - starts[None], axis=-1) + np.eye(n) * 99
        assert d.min() >= 2 * 0.3 + crowdnav.DISCOMFORT - 1e-3


def test_factory_aisle_has_walls_stations_and_maybe_a_forklift() -> None:
    mappings = generate("factory_aisle", 20, 0)
    assert all(len(m["walls"]) == 2 for m in mappings)
    workers = [o for m in mappings for o in m["obstacles"] if "motion" in o]
    assert all(o["motion"]["type"] == "social_force" for o in workers)
    stopping = [o for o in workers if len(o["motion"]["goals"]) == 2]
    assert stopping and all(3.0 <= o["motion"]["dwell"] <= 10.0 for o in stopping)
    assert any(any("motion" not in o for o in m["obstacles"]) for m in mappings)  # forklifts
    assert any(o["velocity"][0] < 0 for o in workers) and any(o["velocity"][0] > 0 for o in workers)


def _at(points: np.ndarray, t: float) -> np.ndarray:
    return np.array([np.interp(t, points[:, 0], points[:, k]) for k in (1, 2)])


def test_invisible_factory_aisle_has_cross_aisles_and_every_kind_of_worker() -> None:
    mappings = generate("factory_aisle_invisible", 30, 1)
    assert mappings == generate("factory_aisle_invisible", 30, 1)
    assert generate("factory_aisle_invisible", 3, 1) == mappings[:3]
    kinds = {"oncoming": 0, "overtaking": 0, "crossing": 0}
    stations = 0
    for m in mappings:
        sc = scenario_from_dict(m, source=m["name"])
        mains = [w for w in m["walls"] if w["from"][1] == w["to"][1]]  # the aisle's, along x
        y = sorted({abs(w["from"][1]) for w in mains})
        assert len(y) == 1 and 2.4 <= 2 * y[0] - 0.2 <= 3.4 + 1e-9  # free width between the walls
        assert len(mains) in (4, 6)  # each side cut by one or two cross aisles
        for o in m["obstacles"]:
            pts = np.array(o["motion"]["points"])
            assert o["motion"]["type"] == "waypoints" and "velocity" not in o
            legs = np.diff(pts, axis=0)
            speeds = np.hypot(legs[:, 1], legs[:, 2]) / np.maximum(legs[:, 0], 1e-12)
            walking = speeds[speeds > 0]
            assert walking.size and np.allclose(walking, walking[0], rtol=1e-3)
            assert 0.8 - 1e-3 <= walking[0] <= 1.4 + 1e-3
            if pts[0, 1] == pts[-1, 1]:
                kinds["crossing"] += 1
                assert pts[0, 2] * pts[-1, 2] <= 0.0  # across the aisle
            else:
                kinds["overtaking" if pts[-1, 1] > pts[0, 1] else "oncoming"] += 1
                stations += len(pts) > 2
            # clear of the robot's start over the grace period, as the generator's rule says
            for t in np.arange(0.0, 2.0 + 1e-9, 0.1):
                assert np.hypot(*_at(pts, t)) > half_diagonal() + o["radius"] + 0.3 - 1e-3
        assert sc.walls.count == len(m["walls"])
    assert min(kinds.values()) > 0 and stations > 0
    assert kinds["overtaking"] > 10  # the workers who catch the robot up from behind


@pytest.mark.parametrize("length", [5.0, 8.0, 40.0])
def test_invisible_factory_aisle_fits_any_length(length: float) -> None:
    for m in generate("factory_aisle_invisible", 10, 2, length=length):
        openings = m["description"].split("cross aisles at x = ")[1].split(" m,")[0].split(", ")
        xs = [float(x) for x in openings]
        assert all(0.2 * length - 1e-3 <= x <= 0.85 * length + 1e-3 for x in xs)
        assert len(xs) == 1 or length >= 8.0 + 1e-9
        for o in m["obstacles"]:  # everyone starts within the aisle's length
            assert -8.0 - 1e-9 <= o["motion"]["points"][0][1] <= length + 8.0


def test_crowdnav_metrics_of_a_run() -> None:
    sc = scenario_from_dict(generate("circle_crossing_5_invisible", 1, 0)[0])
    traj = simulate(sc, "proposed")
    m = metrics(traj)
    applied = traj.rows[traj.rows[:, 0] <= traj.end_time]
    sep = separations(traj, applied)
    assert m["min_separation"] <= float(sep.min()) + 1e-12  # sub-steps are finer than period starts
    assert m["close_share"] == pytest.approx(np.mean(sep < 0.2))
    assert close_share(traj, applied, distance=math.inf) == 1.0
    # no walls: the least separation is the least clearance
    assert m["min_separation"] == m["min_clearance"]


def test_bench_runs_a_reactive_family() -> None:
    mapping = generate("square_crossing_5_visible", 1, 0)[0]
    record = run_task(Task("square_crossing_5_visible", 0, 0, "fpm", mapping))
    assert set(record) == set(RECORD_FIELDS)
    assert record["close_share"] is not None and record["min_separation"] is not None
