"""The search behind the built-in Case 2 (docs/method.md 4.2): sampled layouts, the paper's account.

Run: ``python benchmarks/case2_search.py [--workers 2] [--out out/case2_search.json]`` (about 8
minutes on two cores). Three batches of layouts are drawn, each from its own seed. In every batch,
O1 lies above and O2 below the path, and the two form a gap; O3 crosses the path downwards ahead of
them, and O4 lies below the path. Each layout is run with both methods, with the controller
parameters of the built-in ``case2`` file (``fallback: none``). The script prints how many layouts
pass each criterion of the paper's account in turn, and the layouts that pass them all.

Batches (O1 and O2: a gap centred at ``(x, y)``, centre distance ``s``, offset ``dx`` along x):

* ``a``: 300 layouts, ``x`` in [3.5, 5] m, ``s`` in [1.15, 1.5] m, a common drift of at most
  0.1 m/s in any direction;
* ``b``: 600 layouts, the same with ``x`` in [3.3, 4.5] m;
* ``c``: 600 layouts, ``x`` in [3.3, 4.8] m, ``s`` in [0.9, 1.3] m, a common drift of at most
  0.05 m/s, and the two drifting apart in y at 0.02-0.06 m/s each.

In all: ``y`` and ``dx`` in [-0.3, 0.3] m. O3 starts at x in [7, 9] and y in [2, 4] m and moves down
at 0.15-0.35 m/s. O4 starts 0.5-1.5 m beyond O3 in x, at y in [-2, -1] m, and drifts down at up to
0.15 m/s. All radii are 0.3 m.
"""

from __future__ import annotations

import argparse
import json
import math
from multiprocessing import Pool
from pathlib import Path
from typing import Any

import numpy as np

from fpmpc.scenarios.scenario import load_scenario, scenario_from_dict, scenario_to_dict
from fpmpc.sim.simulate import SimulationSettings, simulate

RADIUS = 0.3  # [m] every obstacle
#: name: (seed, layouts, gap centre x range [m], centre distance range [m], drift [m/s], opening [m/s])
BATCHES: dict[str, tuple[int, int, tuple[float, float], tuple[float, float], float, tuple[float, float]]] = {
    "a": (2, 300, (3.5, 5.0), (1.15, 1.5), 0.1, (0.0, 0.0)),
    "b": (3, 600, (3.3, 4.5), (1.15, 1.5), 0.1, (0.0, 0.0)),
    "c": (4, 600, (3.3, 4.8), (0.9, 1.3), 0.05, (0.02, 0.06)),
}
PAPER_GAP_TIME = 8.0  # [s] the paper's robot is in the gap at about this time (Fig. 9)
Layout = list[tuple[list[float], list[float]]]


def sample(rng: np.random.Generator, batch: str) -> Layout:
    """One layout of ``batch``: ``[(position, velocity)]`` for O1..O4."""
    _, _, xs, ss, drift, opening = BATCHES[batch]
    xg, yc, s, dx = rng.uniform(*xs), rng.uniform(-0.3, 0.3), rng.uniform(*ss), rng.uniform(-0.3, 0.3)
    sp, ang = rng.uniform(0.0, drift), rng.uniform(-math.pi, math.pi)
    dv = rng.uniform(*opening) if opening[1] > 0.0 else 0.0
    v1 = [round(sp * math.cos(ang), 3), round(sp * math.sin(ang) + dv, 3)]
    v2 = [v1[0], round(sp * math.sin(ang) - dv, 3)]
    x3, y3, v3 = rng.uniform(7, 9), rng.uniform(2, 4), rng.uniform(-0.35, -0.15)
    x4, y4, v4 = x3 + rng.uniform(0.5, 1.5), rng.uniform(-2, -1), rng.uniform(-0.15, 0.0)

    def r(a: float) -> float:
        return round(float(a), 2)

    return [([r(xg + dx / 2), r(yc + s / 2)], v1), ([r(xg - dx / 2), r(yc - s / 2)], v2),
            ([r(x3), r(y3)], [0.0, r(v3)]), ([r(x4), r(y4)], [0.0, r(v4)])]


def _at(obstacle: tuple[list[float], list[float]], t: float) -> np.ndarray:
    return np.array(obstacle[0]) + np.array(obstacle[1]) * t


def evaluate(obstacles: Layout) -> dict[str, Any]:
    """Both methods on the layout: outcome, where they pass O1-O2 and O3, largest |omega_r|."""
    mapping = scenario_to_dict(load_scenario("case2"))
    mapping["obstacles"] = [{"position": p, "velocity": v, "radius": RADIUS} for p, v in obstacles]
    scenario = scenario_from_dict(mapping, source="case2 search")
    out: dict[str, Any] = {"obstacles": obstacles}
    for method in ("proposed", "conventional"):
        traj = simulate(scenario, method, SimulationSettings(record_diagnostics=False, record_path=False))
        t, x, y = traj.column("t"), traj.column("X"), traj.column("Y")
        row: dict[str, Any] = {"outcome": traj.outcome.value, "end_x": float(x[-1]),
                               "max_abs_omega_r": float(np.max(np.abs(traj.column("omega_r")))),
                               "gap_time": None, "between": False, "gap_width": None, "behind_o3": False}
        gap_x = 0.5 * (obstacles[0][0][0] + obstacles[1][0][0])
        at_gap = np.flatnonzero(x >= gap_x)
        if at_gap.size:
            i = int(at_gap[0])
            o1, o2 = _at(obstacles[0], t[i]), _at(obstacles[1], t[i])
            row.update(gap_time=float(t[i]), between=bool(min(o1[1], o2[1]) < y[i] < max(o1[1], o2[1])),
                       gap_width=float(np.linalg.norm(o1 - o2) - 2 * RADIUS))
        at_o3 = np.flatnonzero(x >= obstacles[2][0][0])
        if at_o3.size:
            i = int(at_o3[0])
            row["behind_o3"] = bool(y[i] > _at(obstacles[2], t[i])[1])
        out[method] = row
    return out


def criteria(r: dict[str, Any], width: float) -> list[bool]:
    """The paper's account, in order (each row of docs/method.md 4.2's table)."""
    p, c = r["proposed"], r["conventional"]
    past_pair = max(o[0][0] for o in r["obstacles"][:2]) + 0.5
    route = (p["outcome"] == "reached_goal" and p["between"] and p["behind_o3"]
             and c["outcome"] in ("infeasible", "collision") and c["end_x"] > past_pair)
    return [route, route and p["gap_width"] < width,
            route and p["gap_width"] < width and c["outcome"] == "infeasible",
            route and p["gap_width"] < width and c["outcome"] == "infeasible"
            and c["max_abs_omega_r"] >= 2.0 * p["max_abs_omega_r"]]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="out/case2_search.json")
    args = ap.parse_args()
    layouts = []
    for batch, (seed, count, *_rest) in BATCHES.items():
        rng = np.random.default_rng(seed)
        layouts += [sample(rng, batch) for _ in range(count)]
    with Pool(args.workers) as pool:
        results = pool.map(evaluate, layouts, chunksize=4)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(results, fh)
    width = load_scenario("case2").robot.width
    passed = [criteria(r, width) for r in results]
    labels = ["proposed through the O1-O2 gap and behind O3; conventional fails after O1 and O2",
              "... and the gap is narrower than the robot's width when it passes",
              "... and conventional's optimisation fails (infeasible)",
              "... and conventional's largest |omega_r| >= 2 x the proposed method's"]
    print(f"{len(results)} layouts sampled")
    for i, label in enumerate(labels):
        print(f"{sum(p[i] for p in passed):5d}  {label}")
    narrow = [r for r, p in zip(results, passed, strict=True) if p[1]]
    ratios = sorted(r["conventional"]["max_abs_omega_r"] / r["proposed"]["max_abs_omega_r"] for r in narrow)
    print(f"of the {len(narrow)} narrow ones: {sum(x >= 2.0 for x in ratios)} with ratio >= 2, "
          f"largest {max(ratios, default=float('nan')):.2f}, {sum(x < 1.1 for x in ratios)} below 1.1")
    final = [r for r, p in zip(results, passed, strict=True) if p[3]]
    final.sort(key=lambda r: abs(r["proposed"]["gap_time"] - PAPER_GAP_TIME))
    for r in final:
        print(f"gap at {r['proposed']['gap_time']:.2f} s, ratio "
              f"{r['conventional']['max_abs_omega_r'] / r['proposed']['max_abs_omega_r']:.2f}: "
              f"{r['obstacles']}")


if __name__ == "__main__":
    main()
