"""``fpmpc perf``: the timing record (not a timing assertion: the machine is shared)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fpmpc.experiments.perf import run_perf, scene
from fpmpc.scenarios.scenario import scenario_from_dict


def test_scene_is_reproducible_and_valid():
    a, b = scene(10, 10), scene(10, 10)
    assert a == b
    sc = scenario_from_dict(a)
    assert sc.obstacles.count == 10 and sc.controller.steps == 10


@pytest.mark.slow
def test_perf_writes_every_configuration_and_the_reference(tmp_path):
    result = run_perf([0, 2], [10, 20], tmp_path, samples=15, reference="fpm",
                      reference_rounds=2)
    saved = json.loads((tmp_path / "perf.json").read_text())
    assert saved == json.loads(json.dumps(result))
    configs = {(r["obstacles"], r["steps"]) for r in saved["proposed"]}
    assert configs == {(0, 10), (0, 20), (2, 10), (2, 20)}
    for r in saved["proposed"]:
        assert r["samples"] == 15
        assert 0 < r["step_ms"]["median"] <= r["step_ms"]["p95"] <= r["step_ms"]["p99"]
        assert 0 < r["qp_call_ms"]["median"] < r["step_ms"]["median"]
    ref = saved["reference"]
    assert ref["method"] == "fpm" and ref["proposed"]["method"] == "proposed"
    assert ref["rounds"] == 2 and ref["restarts"] == 1 and ref["proposed"]["restarts"] == 1
    # every step of two whole runs of each: the scene's runs last hundreds of periods
    assert ref["samples"] > 100 and ref["proposed"]["samples"] > 100
    assert ref["proposed_step_ms_median"] == ref["proposed"]["step_ms"]["median"]
    assert ref["speedup"] == ref["step_ms"]["median"] / ref["proposed_step_ms_median"]
    assert (tmp_path / "perf.png").stat().st_size > 0


def test_recorded_step_times_bin_every_period_by_the_people_near(tmp_path: Path) -> None:
    from fpmpc.experiments.perf import NEAR_BIN, run_recorded

    result = run_recorded("zara01", 1, 1, ["proposed"], tmp_path)
    scene = result["scenes"][0]
    assert scene["people"] > 0 and scene["periods"] > 0
    assert sum(row["periods"] for row in result["by_near_people"]) == scene["periods"]
    for row in result["by_near_people"]:
        assert row["near_to"] - row["near_from"] == NEAR_BIN - 1
        assert 0.0 < row["step_ms_median"] <= row["step_ms_p99"]
    assert json.loads((tmp_path / "perf_recorded.json").read_text()) == result
