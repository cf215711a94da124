"""How many of the perf scene's obstacles the controller has to deal with in a period.

Run: ``python benchmarks/perf_scene.py [--obstacles 1,2,5,10,20,50] [--steps 10]``.

``fpmpc perf`` times ``Controller.step`` on a fixed scene (:func:`fpmpc.experiments.perf.scene`) whose
obstacles lie 1.5-6 m beside the robot's path, so the cost per obstacle it reports depends on how
many of them come close. For each obstacle count this runs the scene once with the proposed method,
and, at the poses each period planned (``Diagnostics.predicted``) and the obstacles' models of that
period, counts the obstacles whose translational notch has depth at some pose of the horizon
(capsule clearance below ``trans_influence``) and those that prohibit directions at some pose
(below ``prohibit_distance``), with :func:`fpmpc.method.pmf.translational_notches`. Prints the means over
the periods.
"""

from __future__ import annotations

import argparse

import numpy as np

from fpmpc.experiments.perf import scene
from fpmpc.method.pmf import standing, translational_notches
from fpmpc.scenarios.scenario import scenario_from_dict
from fpmpc.sim.simulate import simulate


def near_counts(obstacles: int, steps: int) -> tuple[int, float, float]:
    """``(periods, mean obstacles with depth, mean obstacles prohibiting)`` over one run."""
    sc = scenario_from_dict(scene(obstacles, steps))
    p, rb = sc.controller, sc.robot
    traj = simulate(sc, "proposed")
    with_depth, prohibiting = [], []
    for diag in traj.diagnostics:
        starts, ends = diag.obstacle_segments
        seen = diag.observed if diag.observed is not None else sc.obstacles
        n = translational_notches(diag.predicted, starts, ends, seen.radii, rb.capsule_half_length,
                                  rb.capsule_radius, p.margin, p.trans_influence,
                                  p.prohibit_distance, fixed=standing(seen.velocities, p.static_speed))
        with_depth.append(int(np.any(n.depth > 0.0, axis=0).sum()))
        prohibiting.append(int(np.any(n.prohibits, axis=0).sum()))
    return len(traj.diagnostics), float(np.mean(with_depth)), float(np.mean(prohibiting))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--obstacles", default="1,2,5,10,20,50", help="obstacle counts, comma-separated")
    ap.add_argument("--steps", type=int, default=10, help="predictive steps")
    args = ap.parse_args()
    print("| obstacles | periods | with depth at some pose (mean) | prohibiting at some pose (mean) |")
    print("|---|---|---|---|")
    for count in (int(c) for c in args.obstacles.split(",")):
        periods, depth, prohibit = near_counts(count, args.steps)
        print(f"| {count} | {periods} | {depth:.2f} | {prohibit:.2f} |", flush=True)


if __name__ == "__main__":
    main()
