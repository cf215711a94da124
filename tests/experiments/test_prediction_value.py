"""The predictions of benchmarks/prediction_value.py read the recording as they say."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from fpmpc import scenario_from_dict
from fpmpc.method.controller import Observation
from fpmpc.method.crowd import CrowdFPMPC, CrowdParams
from fpmpc.method.prediction import ConstantVelocity
from fpmpc.model.obstacles import Obstacles
from fpmpc.scenarios.tracks import recorded_scenarios

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "prediction_value.py"


@pytest.fixture(scope="module")
def bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("prediction_value", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def scene():  # type: ignore[no-untyped-def]
    mapping = recorded_scenarios("zara01", 1, 1)[0]
    return scenario_from_dict(mapping, source=mapping["name"])


def _observed(scene, now: float, keep: np.ndarray) -> Obstacles:  # type: ignore[no-untyped-def]
    """The people ``keep`` (scenario indices, in a shuffled order) as sensed exactly at ``now``."""
    return Obstacles(scene.obstacles_at(now)[keep], scene.velocities_at(now)[keep],
                     scene.obstacles.radii[keep])


def test_the_recorded_prediction_is_each_persons_true_future(bench, scene):  # type: ignore[no-untyped-def]
    keep = np.array([5, 0, 3, 1])
    pred = bench.FromRecording(scene, "recorded", 0.8, 1.0, 1.5)
    pred.now = 4.0
    times = np.array([0.0, 0.6, 2.5])
    out = pred.positions(_observed(scene, 4.0, keep), times)
    np.testing.assert_allclose(out, scene.obstacles_at(4.0 + times)[:, keep], atol=1e-12)


def test_without_history_or_turning_the_predictions_are_constant_velocity(bench, scene):  # type: ignore[no-untyped-def]
    keep = np.arange(min(scene.obstacles.count, 6))
    people = _observed(scene, 3.0, keep)
    times = np.array([0.0, 0.3, 1.2, 4.2])
    cv = ConstantVelocity().positions(people, times)
    mean = bench.FromRecording(scene, "mean_velocity", 0.0, 1.0, 1.5)
    turning = bench.FromRecording(scene, "turning", 0.8, 0.0, 1.5)
    mean.now = turning.now = 3.0
    np.testing.assert_allclose(mean.positions(people, times), cv, atol=1e-12)
    np.testing.assert_allclose(turning.positions(people, times), cv, atol=1e-9)


def test_the_clocked_controller_tells_the_prediction_each_periods_time(bench, scene):  # type: ignore[no-untyped-def]
    pred = bench.FromRecording(scene, "recorded", 0.8, 1.0, 1.5)
    every = CrowdParams(replan_time=0.0)  # the guide searches every period
    ctrl = bench.Clocked(CrowdFPMPC(scene.robot, scene.controller, every, prediction=pred), pred, 0.05)
    seen = []
    original = pred.positions

    def spy(obstacles: Obstacles, times: np.ndarray) -> np.ndarray:
        seen.append(pred.now)
        return original(obstacles, times)

    pred.positions = spy  # type: ignore[method-assign]
    everyone = np.arange(scene.obstacles.count)
    for k in range(3):
        ctrl.step(Observation(scene.start, scene.goal[:2], _observed(scene, 0.05 * k, everyone), scene.walls))
    assert sorted(set(seen)) == [0.0, 0.05, 0.1]
