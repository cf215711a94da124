"""Behaviour held bit for bit: every golden run gives the digest committed in tests/golden.

A change meant to preserve behaviour (a refactoring, an optimisation) must pass this unchanged; a
change of behaviour regenerates the digest with ``python tests/golden/runs.py --write`` and says why.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "golden"))
import runs as golden

HELD: dict[str, dict[str, object]] = json.loads(golden.DIGEST_FILE.read_text())
RUNS = list(golden.runs())


def test_the_digest_covers_exactly_the_golden_runs() -> None:
    assert sorted(run_id for run_id, _, _ in RUNS) == sorted(HELD)


@pytest.mark.parametrize(("run_id", "scenario", "method"), RUNS, ids=[r[0] for r in RUNS])
def test_golden_run_is_unchanged(run_id: str, scenario: object, method: str) -> None:
    assert golden.digest(scenario, method) == HELD[run_id]  # type: ignore[arg-type]
