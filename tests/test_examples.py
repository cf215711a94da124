"""The examples run as docs/usage.md says."""

from __future__ import annotations

import runpy
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_own_robot_example_reaches_the_goal_without_contact() -> None:
    example = runpy.run_path(str(EXAMPLES / "own_robot.py"))
    assert example["main"](verbose=False) is True

