"""The 120 fast-mover scenes of docs/results.md: one fast mover aimed at the path, a few others.

Run: ``python benchmarks/fast_movers.py [--out out/fast_movers]``, then
``fpmpc bench --scenarios out/fast_movers --methods proposed,conventional --out out/bench_fast``
(about a minute for the two FPMPC methods on two cores). The files are written by a fixed random
stream (:data:`SEED`), independently of ``fpmpc scenarios generate``, so they are scenes none of
the generator's families produces:

* the robot starts at the origin with a random attitude and direction of motion (uniform in
  ``[-pi, pi)`` each); the goal is at ``x = 12 m``, ``y`` uniform in [-1, 1] m;
* one mover at :data:`FAST_SPEED` from a uniformly random heading, placed so that it reaches a
  point of the path (``x`` in :data:`MEET_X`, ``|y| <= 0.3 m``) when a robot driving straight at
  0.5 m/s would be there, give or take :data:`MEET_JITTER`;
* zero to three more obstacles anywhere in ``x`` in [2, 11] m, ``y`` in [-3, 3] m, each velocity
  component uniform in [-0.4, 0.4] m/s;
* radii uniform in [0.1, 0.5] m (rounded to 1 cm).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from fpmpc.model.robot import RobotSpec

SEED = 77  # [-] the random stream of the 120 files
COUNT = 120  # [-] scenes
FAST_SPEED = (0.3, 1.2)  # [m/s] the aimed mover's speed
MEET_X = (2.0, 10.0)  # [m] where along the path it meets the robot
MEET_JITTER = 2.0  # [s] +- on the time it gets there
ROBOT_SPEED = RobotSpec().speed  # [m/s] the speed the meeting is timed for (the default v_c)


def scenes() -> list[dict[str, Any]]:
    """The schema-v1 mappings, in order."""
    rng = np.random.default_rng(SEED)
    out = []
    for i in range(COUNT):
        speed = rng.uniform(*FAST_SPEED)
        meet_x = rng.uniform(*MEET_X)
        t_meet = meet_x / ROBOT_SPEED + rng.uniform(-MEET_JITTER, MEET_JITTER)
        heading = rng.uniform(-np.pi, np.pi)
        v = speed * np.array([np.cos(heading), np.sin(heading)])
        p = np.array([meet_x, rng.uniform(-0.3, 0.3)]) - v * t_meet
        obstacles = [{"position": p.round(3).tolist(), "velocity": v.round(3).tolist(),
                      "radius": float(round(rng.uniform(0.1, 0.5), 2))}]
        for _ in range(rng.integers(0, 4)):
            obstacles.append({"position": [float(rng.uniform(2, 11)), float(rng.uniform(-3, 3))],
                              "velocity": [float(rng.uniform(-0.4, 0.4)),
                                           float(rng.uniform(-0.4, 0.4))],
                              "radius": float(round(rng.uniform(0.1, 0.5), 2))})
        start = {"position": [0.0, 0.0], "theta_r": float(rng.uniform(-np.pi, np.pi)),
                 "theta_t": float(rng.uniform(-np.pi, np.pi))}
        out.append({"name": f"adv-{i:03d}", "start": start,
                    "goal": {"position": [12.0, float(rng.uniform(-1, 1))]},
                    "obstacles": obstacles, "duration": 60.0})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/fast_movers"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for sc in scenes():
        (args.out / f"{sc['name']}.yaml").write_text(yaml.safe_dump(sc))
    print(f"wrote {COUNT} scenario files to {args.out}")


if __name__ == "__main__":
    main()
