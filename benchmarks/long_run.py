"""A long run: a robot patrolling a walled hall with 50 movers, for up to a simulated hour.

Run: ``python benchmarks/long_run.py [--minutes 60] [--short-minutes 6] [--repeat]``.

The hall is 40 m x 30 m inside four walls. The robot drives back and forth between two goals 30 m
apart (``SimulationSettings(patrol=True)``); 50 movers walk back and forth on random straight
segments (``waypoints`` motions, so they stop and turn at each end); positions are seen with 0.02 m
noise and velocities are estimated by the Kalman filter; the fallback is ``brake``. Diagnostics are
streamed to a sink that keeps only counters, and the fine path is not kept, so what grows with the
duration is the trajectory table (one row of ``fpmpc.sim.simulate.COLUMNS`` per period). Movers do not
react to the robot, so over an hour some run into it; the run goes on after a contact
(``stop_at_collision=False``) and counts contacts begun while the robot moved and while it stood.

Each run is made in a fresh process, which reports its peak resident memory (``ru_maxrss``). The
script prints the long and short runs' peaks and their ratio, the outcome, and with ``--repeat``
runs the long one again and checks that its trajectory is identical bit for bit (timing columns
excluded).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import multiprocessing as mp
import resource
import time
from typing import Any

import numpy as np

HALL = (40.0, 30.0)  # [m] inside extent (x, y), centred on the origin
WALL_THICKNESS = 0.3  # [m]
PATROL = ((-15.0, 0.0), (15.0, 0.0))  # [m] start and goal
MOVERS = 50  # [-]
MOVER_SPEED = (0.2, 0.6)  # [m/s]
MOVER_RADIUS = (0.2, 0.35)  # [m]
MOVER_LEG = (4.0, 14.0)  # [m] length of each mover's segment
START_FREE = 3.0  # [m] no mover segment comes this close to the start
NOISE = 0.02  # [m] position noise std


def hall_scenario(minutes: float, seed: int = 7) -> dict[str, Any]:
    """The schema-v1 mapping of the hall, deterministic for ``seed``."""
    rng = np.random.default_rng(seed)
    hx, hy = HALL[0] / 2, HALL[1] / 2
    o = hx + WALL_THICKNESS / 2, hy + WALL_THICKNESS / 2
    corners = [(-o[0], -o[1]), (o[0], -o[1]), (o[0], o[1]), (-o[0], o[1])]
    walls = [{"from": list(corners[i]), "to": list(corners[(i + 1) % 4]), "thickness": WALL_THICKNESS}
             for i in range(4)]
    duration = 60.0 * minutes
    start = np.array(PATROL[0])
    obstacles = []
    while len(obstacles) < MOVERS:
        r = float(rng.uniform(*MOVER_RADIUS))
        a = rng.uniform([-hx + r + 0.2, -hy + r + 0.2], [hx - r - 0.2, hy - r - 0.2])
        heading = rng.uniform(0.0, 2 * np.pi)
        b = a + rng.uniform(*MOVER_LEG) * np.array([np.cos(heading), np.sin(heading)])
        if np.any(np.abs(b) > [hx - r - 0.2, hy - r - 0.2]):
            continue
        ab = b - a
        t = np.clip(np.dot(start - a, ab) / np.dot(ab, ab), 0.0, 1.0)
        if np.linalg.norm(a + t * ab - start) < START_FREE + r:
            continue
        leg = float(np.linalg.norm(ab)) / float(rng.uniform(*MOVER_SPEED))
        n = int(np.ceil(duration / leg)) + 1
        points = [[round(k * leg, 4), *(a if k % 2 == 0 else b).round(4).tolist()] for k in range(n + 1)]
        obstacles.append({"radius": round(r, 4), "motion": {"type": "waypoints", "points": points}})
    return {
        "name": f"hall-{minutes:g}min", "description": "patrol in a walled hall with 50 movers",
        "start": {"position": list(PATROL[0])}, "goal": {"position": list(PATROL[1])},
        "obstacles": obstacles, "walls": walls, "duration": duration,
        "sensing": {"position_noise": NOISE, "velocity": "estimated", "seed": seed},
        "controller": {"fallback": "brake"},
    }


def _run(minutes: float, queue: Any) -> None:
    from fpmpc.scenarios.scenario import scenario_from_dict
    from fpmpc.sim.metrics import metrics
    from fpmpc.sim.simulate import COLUMNS, TIMING_COLUMNS, SimulationSettings, simulate

    counts = {"periods": 0, "fallback": 0}

    def sink(i: int, diag: Any) -> None:  # streamed diagnostics: keep counters only
        counts["periods"] += 1
        counts["fallback"] += diag.fallback is not None

    scenario = scenario_from_dict(hall_scenario(minutes))
    t0 = time.perf_counter()
    cfg = SimulationSettings(record_diagnostics=False, record_path=False, patrol=True,
                             stop_at_collision=False, diagnostics_sink=sink)
    traj = simulate(scenario, "proposed", cfg)
    wall = time.perf_counter() - t0
    keep = [i for i, c in enumerate(COLUMNS) if c not in TIMING_COLUMNS]
    digest = hashlib.sha256(np.ascontiguousarray(traj.rows[:, keep]).tobytes()).hexdigest()
    m = metrics(traj)
    queue.put({
        "minutes": minutes, "outcome": m["outcome"], "end_time_s": m["end_time"],
        "goals_reached": m["goals_reached"], "fallback_steps": m["fallback_steps"],
        "contacts_moving": m["contacts_moving"], "contacts_stopped": m["contacts_stopped"],
        "min_clearance_m": m["min_clearance"], "step_median_ms": m["step_time_ms"]["median"],
        "step_p95_ms": m["step_time_ms"]["p95"], "wall_s": wall, "streamed": counts,
        "rows_mb": traj.rows.nbytes / 1e6,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "trajectory_sha256": digest,
    })


def run_in_fresh_process(minutes: float) -> dict[str, Any]:
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_run, args=(minutes, queue))
    proc.start()
    result = queue.get()
    proc.join()
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--short-minutes", type=float, default=6.0)
    ap.add_argument("--repeat", action="store_true", help="run the long one twice and compare")
    ap.add_argument("--out", default=None, help="write the results as JSON here")
    args = ap.parse_args()
    short = run_in_fresh_process(args.short_minutes)
    long = run_in_fresh_process(args.minutes)
    results: dict[str, Any] = {"short": short, "long": long,
                               "peak_rss_ratio": long["peak_rss_mb"] / short["peak_rss_mb"]}
    if args.repeat:
        again = run_in_fresh_process(args.minutes)
        results["repeat_identical"] = again["trajectory_sha256"] == long["trajectory_sha256"]
    for name in ("short", "long"):
        r = results[name]
        print(f"{r['minutes']:g} min: {r['outcome']} at {r['end_time_s']:.0f} s, {r['goals_reached']} goals, "
              f"contacts {r['contacts_moving']} moving / {r['contacts_stopped']} stopped, "
              f"{r['fallback_steps']} fallback periods, min clearance {r['min_clearance_m']:.3f} m, "
              f"step median {r['step_median_ms']:.2f} ms (p95 {r['step_p95_ms']:.2f}), "
              f"{r['wall_s']:.0f} s wall, peak RSS {r['peak_rss_mb']:.1f} MB (rows {r['rows_mb']:.1f} MB)")
    print(f"peak RSS ratio long/short: {results['peak_rss_ratio']:.3f}")
    if args.repeat:
        print(f"repeat identical bit for bit: {results['repeat_identical']}")
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(results, fh, indent=2)


if __name__ == "__main__":
    main()
