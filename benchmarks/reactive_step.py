"""What a simulation step of reactive pedestrians costs, against the controller's step.

Run: ``python benchmarks/reactive_step.py [--humans 20] [--rounds 5] [--method proposed]``.

For each reactive family with ``--humans`` ORCA humans (circle crossing, visible and invisible
robot) and the same scene with every human a social-force pedestrian, the scene is run once in
closed loop with ``--method``, keeping the robot's state and velocity at every period start. Then,
``rounds`` times, a fresh :class:`fpmpc.sim.world.ReactiveWorld` is advanced through those periods
back to back (``ReactiveWorld.advance``: goals, the ORCA or social-force step, the log). The figure
is the median over the rounds of the median time per advance, in microseconds, beside the median
step time of the controller in the same closed-loop run (``Trajectory`` column ``step_time_ms``).
"""

from __future__ import annotations

import argparse
import math
import time
from typing import Any

import numpy as np

from fpmpc import scenario_from_dict, simulate
from fpmpc.scenarios.generator import generate
from fpmpc.sim.simulate import SimulationSettings
from fpmpc.sim.world import ReactiveWorld


def _as_social_force(mapping: dict[str, Any]) -> dict[str, Any]:
    obstacles = [{**o, "motion": {**o["motion"], "type": "social_force"}} for o in mapping["obstacles"]]
    return {**mapping, "name": mapping["name"] + "-sf", "obstacles": obstacles}


def measure(mapping: dict[str, Any], method: str, rounds: int) -> tuple[float, float, int]:
    """(median advance [us], median controller step [us], periods) of one scene."""
    sc = scenario_from_dict(mapping)
    traj = simulate(sc, method, SimulationSettings(record_diagnostics=False, record_path=False))
    cols = {c: k for k, c in enumerate(("t", "X", "Y", "theta_r", "theta_t"))}
    rows = traj.rows
    speed = rows[:, 13]
    psi = rows[:, cols["theta_r"]] + rows[:, cols["theta_t"]]
    states = rows[:, 1:5]
    velocities = np.stack([speed * np.cos(psi), speed * np.sin(psi)], axis=-1)
    dt = traj.control_period
    medians = []
    for _ in range(rounds):
        world = ReactiveWorld(sc, dt)
        ts = []
        for i in range(rows.shape[0]):
            t0 = time.perf_counter()
            world.advance(i * dt, states[i], velocities[i])
            ts.append(time.perf_counter() - t0)
        medians.append(float(np.median(ts)) * 1e6)
    return float(np.median(medians)), float(np.median(traj.column("step_time_ms"))) * 1e3, rows.shape[0]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--humans", type=int, default=20, choices=(5, 10, 20))
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--method", default="proposed")
    ap.add_argument("--scenes", type=int, default=3)
    args = ap.parse_args(argv)
    print(f"| scene | periods | world.advance median [us] | {args.method} step median [us] | ratio |")
    print("|---|---|---|---|---|")
    for vis in ("visible", "invisible"):
        for mapping in generate(f"circle_crossing_{args.humans}_{vis}", args.scenes, 1):
            for m in (mapping, _as_social_force(mapping)):
                world_us, step_us, n = measure(m, args.method, args.rounds)
                ratio = world_us / step_us if step_us > 0 and math.isfinite(step_us) else math.nan
                print(f"| {m['name']} | {n} | {world_us:.0f} | {step_us:.0f} | {ratio:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
