"""What the speed and separation monitor prevents: weaving movers with and without it.

Run: ``python benchmarks/separation_off.py [--count 25] [--seed 1] [--workers 2]``.

The first ``count`` scenarios of each family with movers (``crossing``, ``head_on``, ``overtaking``,
``crowd``, ``corridor``), every mover weaving (``fpmpc.experiments.bench``, ``motion="weave"``),
exact positions,
the proposed method with the ``brake`` fallback, run once with ``separation: monitor`` and once
with ``separation: off``. Prints the outcomes per family and setting; ``collision`` is a collision
caused while the robot moved, ``collision_while_stopped`` one that a mover caused by running into
the standing robot.
"""

from __future__ import annotations

import argparse
import collections
from concurrent.futures import ProcessPoolExecutor

from fpmpc.experiments.bench import Setting
from fpmpc.scenarios.generator import generate
from fpmpc.scenarios.scenario import scenario_from_dict
from fpmpc.sim.simulate import SimulationSettings, simulate

FAMILIES = ("crossing", "head_on", "overtaking", "crowd", "corridor")


def run(task: tuple[str, int, int, int, str]) -> tuple[str, str, str]:
    family, count, seed, index, separation = task
    mapping = Setting("brake", 0.0, "weave").apply(generate(family, count=count, seed=seed)[index], index)
    mapping["controller"] = {**(mapping.get("controller") or {}), "separation": separation}
    traj = simulate(scenario_from_dict(mapping), "proposed",
                    SimulationSettings(record_diagnostics=False, record_path=False))
    return family, separation, traj.outcome.value


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=25, help="scenarios per family")
    ap.add_argument("--seed", type=int, default=1, help="generator seed")
    ap.add_argument("--workers", type=int, default=2, help="worker processes")
    args = ap.parse_args()
    if args.count < 1 or args.workers < 1:
        ap.error("--count and --workers must be at least 1")
    tasks = [(f, args.count, args.seed, i, s) for s in ("monitor", "off") for f in FAMILIES
             for i in range(args.count)]
    with ProcessPoolExecutor(args.workers) as ex:
        results = list(ex.map(run, tasks))
    for separation in ("monitor", "off"):
        mine = [(f, o) for f, s, o in results if s == separation]
        print(f"separation: {separation}: {len(mine)} runs, {dict(collections.Counter(o for _, o in mine))}")
        for family in FAMILIES:
            print(f"  {family}: {dict(collections.Counter(o for f, o in mine if f == family))}")


if __name__ == "__main__":
    main()
