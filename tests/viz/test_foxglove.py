"""The MCAP export (fpmpc.viz.foxglove): it reads back with the mcap reader and holds every period."""

from __future__ import annotations

import collections
import json
import math
from pathlib import Path

import numpy as np
import pytest

from fpmpc import load_scenario, simulate
from fpmpc.viz.foxglove import TOPICS, write_mcap

mcap_reader = pytest.importorskip("mcap.reader")
pytest.importorskip("foxglove")


def _read(path: Path) -> tuple[dict[str, list[int]], dict[str, str], list[dict]]:
    times: dict[str, list[int]] = collections.defaultdict(list)
    control = []
    with path.open("rb") as f:
        reader = mcap_reader.make_reader(f)
        for _, channel, message in reader.iter_messages():
            times[channel.topic].append(message.log_time)
            if channel.topic == "/control":
                control.append(json.loads(message.data))
        schemas = {c.topic: reader.get_summary().schemas[c.schema_id].name
                   for c in reader.get_summary().channels.values()}
    return times, schemas, control


def test_every_period_is_in_every_topic_at_its_time(tmp_path: Path) -> None:
    traj = simulate(load_scenario("case1"), "proposed")
    times, schemas, control = _read(write_mcap(traj, tmp_path / "run.mcap"))
    expected = [round(t * 1e9) for t in traj.column("t")]
    assert set(times) == set(TOPICS)
    for topic in TOPICS:
        assert times[topic] == expected, topic
    assert schemas["/robot"] == "foxglove.PoseInFrame"
    assert schemas["/scene"] == "foxglove.SceneUpdate"
    assert schemas["/prediction"] == "foxglove.PosesInFrame"
    np.testing.assert_array_equal([c["speed"] for c in control], traj.column("speed"))
    np.testing.assert_array_equal([c["clearance"] for c in control], traj.column("clearance"))
    assert all(c["theta_r_ref"] is None or math.isfinite(c["theta_r_ref"]) for c in control)


def test_simulate_writes_the_mcap_on_request(tmp_path: Path) -> None:
    from fpmpc.cli import main

    assert main(["simulate", "case1", "--no-figures", "--mcap", "--out", str(tmp_path)]) == 0
    times, _, _ = _read(tmp_path / "run.mcap")
    assert len(times["/robot"]) == sum(1 for _ in (tmp_path / "trajectory.csv").open()) - 1
