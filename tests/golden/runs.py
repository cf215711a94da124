"""The golden runs: deterministic closed-loop runs whose digest is committed (``digest.json``).

A change that claims to preserve behaviour must leave every digest identical: the paper's two cases
with both methods, two scenarios of every generated family with both methods, and runs with the
``brake`` and ``relax`` fallbacks and with noisy, estimated sensing. Each digest is the SHA-256 of
the deterministic columns of the recorded trajectory (every column but the wall-clock ones), as
IEEE doubles, together with the outcome and the number of periods.

Regenerate (only when a change of behaviour is intended, and say why in the commit)::

    python tests/golden/runs.py --write
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from fpmpc import Scenario, SimulationSettings, load_scenario, scenario_from_dict, simulate
from fpmpc.scenarios.generator import FAMILIES, generate
from fpmpc.sim.simulate import COLUMNS, TIMING_COLUMNS

DIGEST_FILE = Path(__file__).with_name("digest.json")
#: The generated scenarios of every family: seed and indices.
FAMILY_SEED, FAMILY_INDICES = 7, (0, 1)
#: The fallback runs: (family, index, fallback), on the family scenarios above.
FALLBACK_RUNS = (("crowd", 0, "brake"), ("crowd", 1, "relax"), ("corridor", 0, "brake"),
                 ("corridor", 1, "relax"), ("crossing", 0, "brake"), ("head_on", 1, "relax"))
#: Runs with noisy, late, estimated obstacle measurements: (family, index).
SENSING_RUNS = (("crossing", 1), ("crowd", 0))
SENSING = {"position_noise": 0.05, "velocity": "estimated", "latency": 0.1, "seed": 3}
METHODS = ("proposed", "conventional")


def _family(family: str, index: int, **changes: object) -> Scenario:
    data = generate(family, max(FAMILY_INDICES) + 1, FAMILY_SEED)[index]
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    return scenario_from_dict(data)


def runs() -> Iterator[tuple[str, Scenario, str]]:
    """Every golden run: (run id, scenario, method)."""
    for name in ("case1", "case2"):
        for method in METHODS:
            yield f"{name}:{method}", load_scenario(name), method
    for family in FAMILIES:
        for index in FAMILY_INDICES:
            scenario = _family(family, index)
            for method in METHODS:
                yield f"{family}-{index}:{method}", scenario, method
    for family, index, fallback in FALLBACK_RUNS:
        scenario = _family(family, index, controller={"fallback": fallback})
        yield f"{family}-{index}:proposed:fallback={fallback}", scenario, "proposed"
    for family, index in SENSING_RUNS:
        scenario = _family(family, index, sensing=SENSING, controller={"fallback": "brake"})
        yield f"{family}-{index}:proposed:sensing", scenario, "proposed"


def digest(scenario: Scenario, method: str) -> dict[str, object]:
    """The digest of one run: outcome, periods and the SHA-256 of its deterministic columns."""
    traj = simulate(scenario, method, SimulationSettings(record_diagnostics=False, record_path=False))
    rows = np.asarray(traj.rows, dtype=np.float64)
    keep = [k for k, c in enumerate(COLUMNS) if c not in TIMING_COLUMNS]
    data = np.ascontiguousarray(rows[:, keep])
    return {"outcome": traj.outcome.value, "periods": int(data.shape[0]),
            "sha256": hashlib.sha256(data.tobytes()).hexdigest()}


def all_digests() -> dict[str, dict[str, object]]:
    return {run_id: digest(scenario, method) for run_id, scenario, method in runs()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help=f"write {DIGEST_FILE.name}")
    args = parser.parse_args(argv)
    now = all_digests()
    if args.write:
        DIGEST_FILE.write_text(json.dumps(now, indent=1, sort_keys=True) + "\n")
        print(f"wrote {len(now)} digests to {DIGEST_FILE}")
        return 0
    held = json.loads(DIGEST_FILE.read_text())
    changed = sorted(k for k in set(now) | set(held) if now.get(k) != held.get(k))
    for k in changed:
        print(f"{k}: held {held.get(k)}, now {now.get(k)}")
    print(f"{len(now) - len(changed)} of {len(now)} runs identical")
    return 1 if changed else 0


if __name__ == "__main__":
    sys.exit(main())
