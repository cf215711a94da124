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
    assert len(names) == 13 and names[-1] == "factory_aisle"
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
