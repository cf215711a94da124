"""Hand-made edge cases through every method: what each does where the geometry is awkward.

Run: ``python benchmarks/edge_cases.py [--methods proposed,conventional,fpm,orca,nmpc]
[--out out/edge_cases]`` (about a minute). Each case is written as a schema-v1 scenario file to
``OUT/<name>.yaml`` (so ``fpmpc simulate OUT/<name>.yaml`` repeats it), run with each method under
the scenario's defaults (``fallback: none``), and reported as one Markdown table of outcome, end
time and least clearance, also written to ``OUT/edge_cases.md``. The cases and what they probe are
listed in :data:`CASES`; docs/operating.md section 8 discusses the results.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import yaml

from fpmpc.scenarios.scenario import load_scenario
from fpmpc.sim.metrics import metrics
from fpmpc.sim.simulate import simulate

Obstacle = dict[str, Any]


def _o(x: float, y: float, vx: float = 0.0, vy: float = 0.0, r: float = 0.3) -> Obstacle:
    return {"position": [x, y], "velocity": [vx, vy], "radius": r}


#: name: (what it probes, obstacles, extra scenario keys). The robot starts at the origin facing
#: +x (theta_r = theta_t = 0) with the goal at (10, 0) unless the extra keys say otherwise.
CASES: dict[str, tuple[str, list[Obstacle], dict[str, Any]]] = {
    "behind-fast": ("a mover from straight behind at 1.2 m/s, on the robot's line",
                    [_o(-3.0, 0.0, 1.2)], {}),
    "behind-fast-offset": ("the same, 0.2 m beside the robot's line", [_o(-3.0, 0.2, 1.2)], {}),
    "behind-slow": ("a mover from straight behind at 0.6 m/s, just faster than the robot",
                    [_o(-1.5, 0.0, 0.6, r=0.4)], {}),
    "rammer": ("a head-on mover at 1.5 m/s on the robot's line", [_o(10.0, 0.0, -1.5)], {}),
    "rammer-offset": ("the same, 0.2 m beside the robot's line", [_o(10.0, 0.2, -1.5)], {}),
    "side-rammer": ("a mover crossing from the side at 2 m/s", [_o(3.0, -6.0, 0.0, 2.0)], {}),
    "goal-behind": ("the goal behind the robot, an obstacle beside the way back",
                    [_o(-2.0, 0.5)], {"goal": {"position": [-8.0, 0.0]}}),
    "wrapped-start": ("start angles far outside [-pi, pi) (theta_r 7, theta_t -9 rad)",
                      [_o(4.0, 0.2)], {"start": {"position": [0.0, 0.0], "theta_r": 7.0,
                                                  "theta_t": -9.0}}),
    "capsule-overlap-start": ("an obstacle 5 cm from one of the rectangle's 0.4 m ends: the "
                              "covering capsule already overlaps it", [_o(0.0, 0.85)], {}),
    "margin-front-start": ("an obstacle 3 cm ahead of the rectangle, within the margin",
                           [_o(0.53, 0.0)], {}),
    "goal-crossed-later": ("a mover that crosses the goal after the robot has arrived",
                           [_o(10.0, 3.0, 0.0, -0.3)], {}),
    "huge-obstacle": ("one obstacle of radius 3 m on the straight line", [_o(5.0, 0.0, r=3.0)],
                      {}),
    "tiny-obstacles": ("twelve obstacles of radius 1 cm on a zigzag across the line",
                       [_o(2.0 + 0.5 * i, 0.3 * (-1) ** i, r=0.01) for i in range(12)], {}),
    "standing-row": ("a 6 m row of eleven touching standing obstacles across the way",
                     [_o(5.0, -3.0 + 0.6 * i) for i in range(11)], {}),
    "many-200": ("200 slow movers on a grid, goal at 25 m",
                 [_o(3.0 + (i % 20) * 0.9, -9.0 + (i // 20) * 2.0, 0.1 * ((i % 3) - 1),
                     0.1 * ((i % 5) - 2), 0.2) for i in range(200)],
                 {"goal": {"position": [25.0, 0.0]}}),
    "zero-distance-goal": ("a goal 0.1 m away, inside its tolerance", [],
                           {"goal": {"position": [0.1, 0.0]}}),
    "slow-robot": ("v_c = 0.05 m/s: the run times out", [_o(4.0, 0.3)],
                   {"robot": {"width": 1.0, "depth": 0.4, "speed": 0.05}, "duration": 20.0}),
    "square-robot": ("a 0.6 x 0.6 m robot (the capsule is a disc)", [_o(4.0, 0.3)],
                     {"robot": {"width": 0.6, "depth": 0.6, "speed": 0.5}}),
    "deep-robot": ("a robot deeper than wide (0.4 x 1.0 m)", [_o(4.0, 1.0)],
                   {"robot": {"width": 0.4, "depth": 1.0, "speed": 0.5}}),
}


def scenario(name: str) -> dict[str, Any]:
    """The schema-v1 mapping of one case."""
    description, obstacles, extra = CASES[name]
    mapping: dict[str, Any] = {"name": name, "description": description,
                               "start": {"position": [0.0, 0.0]},
                               "goal": {"position": [10.0, 0.0]}, "obstacles": obstacles,
                               "duration": 60.0}
    mapping.update(extra)
    return mapping


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--methods", default="proposed,conventional,fpm,orca,nmpc")
    ap.add_argument("--out", type=Path, default=Path("out/edge_cases"))
    args = ap.parse_args()
    methods = args.methods.split(",")
    args.out.mkdir(parents=True, exist_ok=True)
    lines = ["| case | what it probes | " + " | ".join(methods) + " |",
             "|---|---|" + "---|" * len(methods)]
    for name in CASES:
        path = args.out / f"{name}.yaml"
        path.write_text(yaml.safe_dump(scenario(name), sort_keys=False))
        sc = load_scenario(str(path))
        cells = []
        for method in methods:
            m = metrics(simulate(sc, method))
            clearance = "n/a" if m["min_clearance"] is None else f"{m['min_clearance']:.3f} m"
            cells.append(f"{m['outcome']} {m['end_time']:.2f} s, {clearance}")
        lines.append(f"| {name} | {CASES[name][0]} | " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    (args.out / "edge_cases.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
