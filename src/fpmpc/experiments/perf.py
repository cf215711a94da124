"""``fpmpc perf``: wall time of ``Controller.step`` on a fixed, reproducible scene.

The scene: the robot starts at the origin heading for a goal 12 m away along +x; ``J`` obstacles of
radius 0.3 m are placed from a fixed seed in the band 1.5-6 m around the straight path, moving
slowly (at most 0.2 m/s), so that the robot passes the near ones within the PMFs' influence
(``benchmarks/perf_scene.py`` counts them: about 1.6 of 10 per period). The
closed loop is run and every step is timed (wall clock, this process, one thread); a run that ends
early (goal, collision, infeasible) is restarted, until ``samples`` steps are timed. Beside the step
time the QP solver's own time is recorded and their ratio reported. The reference method is timed
against the proposed one over whole runs of both, alternating, so that the ratio is of the same
span of the scene under the same load. Medians and percentiles are of one run of this command.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

#: Seed of the scene's obstacle layout.
SCENE_SEED = 2024
#: Obstacle radius [m], largest obstacle speed [m/s], lateral band [m] and goal distance [m].
RADIUS, MAX_SPEED, BAND, GOAL_X = 0.3, 0.2, (1.5, 6.0), 12.0


def scene(obstacles: int, steps: int) -> dict[str, Any]:
    """The perf scene as a schema-v1 mapping, with ``steps`` predictive steps (same horizon)."""
    rng = np.random.default_rng([SCENE_SEED, obstacles])
    obs = []
    while len(obs) < obstacles:
        x = float(rng.uniform(1.0, GOAL_X))
        y = float(rng.choice([-1.0, 1.0]) * rng.uniform(*BAND))
        speed, ang = float(rng.uniform(0.0, MAX_SPEED)), float(rng.uniform(-np.pi, np.pi))
        obs.append({"position": [x, y], "velocity": [speed * np.cos(ang), speed * np.sin(ang)],
                    "radius": RADIUS})
    return {"name": f"perf-{obstacles}-{steps}", "start": {"position": [0.0, 0.0]},
            "goal": {"position": [GOAL_X, 0.0]}, "obstacles": obs, "duration": 30.0,
            "controller": {"steps": steps}}


_COLUMNS = ("step_time_ms", "solve_time_ms", "qp_time_ms")


def time_method(mapping: dict[str, Any], method: str, samples: int) -> dict[str, Any]:
    """Time ``samples`` steps of ``method`` on the scene; step and solver times in ms.

    The closed loop is :func:`fpmpc.sim.simulate.simulate`; a run that ends before ``samples`` steps
    are timed is followed by another one from the start.
    """
    sc, settings = _closed_loop(mapping)
    cols: list[list[np.ndarray]] = [[] for _ in _COLUMNS]
    runs = 0
    while sum(c.size for c in cols[0]) < samples:
        _append_run(cols, sc, method, settings)
        runs += 1
    return _timing(method, [np.concatenate(c)[:samples] for c in cols], runs - 1)


def time_against(mapping: dict[str, Any], method: str, reference: str,
                 rounds: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """Time every step of ``rounds`` whole runs of ``method`` and of ``reference`` on the scene,
    alternating one run of each, so that both meet the same load of a shared machine; the
    timings of both over the same span of the scene, as :func:`time_method` gives them."""
    sc, settings = _closed_loop(mapping)
    methods = (method, reference)
    cols: list[list[list[np.ndarray]]] = [[[] for _ in _COLUMNS] for _ in methods]
    for _ in range(rounds):
        for part, m in zip(cols, methods, strict=True):
            _append_run(part, sc, m, settings)
    ours, ref = ([np.concatenate(c) for c in part] for part in cols)
    return _timing(method, ours, rounds - 1), _timing(reference, ref, rounds - 1)


def _closed_loop(mapping: dict[str, Any]) -> tuple[Any, Any]:
    from fpmpc.scenarios.scenario import scenario_from_dict
    from fpmpc.sim.simulate import SimulationSettings

    return scenario_from_dict(mapping), SimulationSettings(record_diagnostics=False)


def _append_run(cols: list[list[np.ndarray]], sc: Any, method: str, settings: Any) -> None:
    from fpmpc.sim.simulate import simulate

    traj = simulate(sc, method, settings)
    for part, name in zip(cols, _COLUMNS, strict=True):
        part.append(traj.column(name))


def _timing(method: str, columns: list[np.ndarray], restarts: int) -> dict[str, Any]:
    w, s, c = columns

    def stats(v: np.ndarray) -> dict[str, float]:
        return {"median": float(np.median(v)), "p95": float(np.percentile(v, 95)),
                "p99": float(np.percentile(v, 99))}

    return {
        "method": method, "samples": int(w.size), "restarts": restarts,
        "step_ms": stats(w), "solver_ms": stats(s), "qp_call_ms": stats(c),
        "step_over_solver": float(np.median(w) / np.median(s)) if np.median(s) > 0 else None,
        "step_over_qp_call": float(np.median(w) / np.median(c)) if np.median(c) > 0 else None,
    }


def run_perf(
    obstacles: Sequence[int], steps: Sequence[int], out: Path, samples: int = 400,
    reference: str | None = "nmpc", reference_rounds: int = 5,
) -> dict[str, Any]:
    """Time the proposed controller over the grid; and, at 10 obstacles and 10 steps, it against
    ``reference`` (:func:`time_against`, ``reference_rounds`` whole runs of each)."""
    if reference:  # a reference that cannot be loaded is refused before anything is timed
        from fpmpc.methods import factory

        factory(reference)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for n_obs in obstacles:
        for n_steps in steps:
            r = time_method(scene(n_obs, n_steps), "proposed", samples)
            rows.append({"obstacles": n_obs, "steps": n_steps, **r})
            print(f"proposed  obstacles={n_obs:3d} steps={n_steps:3d}  step median "
                  f"{r['step_ms']['median']:.3f} ms  p95 {r['step_ms']['p95']:.3f}  p99 "
                  f"{r['step_ms']['p99']:.3f}  solver own {r['solver_ms']['median']:.3f} ms "
                  f"(x{r['step_over_solver']:.0f})  solver calls {r['qp_call_ms']['median']:.3f} ms "
                  f"(x{r['step_over_qp_call']:.1f})", flush=True)
    result: dict[str, Any] = {"proposed": rows}
    if reference:
        ours, ref = time_against(scene(10, 10), "proposed", reference, reference_rounds)
        result["reference"] = {"scene": {"obstacles": 10, "steps": 10}, "rounds": reference_rounds,
                               **ref, "proposed": ours,
                               "proposed_step_ms_median": ours["step_ms"]["median"],
                               "speedup": ref["step_ms"]["median"] / ours["step_ms"]["median"]}
        print(f"{reference}  obstacles=10 steps=10  step median {ref['step_ms']['median']:.2f} ms, "
              f"proposed {ours['step_ms']['median']:.3f} ms over the same {reference_rounds} "
              f"alternating runs each: proposed is {result['reference']['speedup']:.1f}x faster",
              flush=True)
    (out / "perf.json").write_text(json.dumps(result, indent=2) + "\n")
    from fpmpc.viz.campaign import plot_perf

    plot_perf(rows, out / "perf.png")
    return result


#: [m] people within this distance of the robot's centre count as "near" in :func:`run_recorded`
NEAR_DISTANCE = 10.0
#: [-] width of the bins of near people in :func:`run_recorded`
NEAR_BIN = 10


def run_recorded(family: str, count: int, seed: int, methods: Sequence[str], out: Path) -> dict[str, Any]:
    """Step time against the number of people on ``count`` scenes of a recorded family.

    Each scene is run once in closed loop with each method; every period's step time is binned by
    how many people are within :data:`NEAR_DISTANCE` of the robot then (bins of
    :data:`NEAR_BIN`). Per method and bin: periods, median and p99 step time [ms]; per scene:
    the people in its window and its median and p99. Written to ``out/perf_recorded.json``.
    """
    from fpmpc.scenarios.scenario import scenario_from_dict
    from fpmpc.scenarios.tracks import recorded_scenarios
    from fpmpc.sim.simulate import SimulationSettings, simulate

    out.mkdir(parents=True, exist_ok=True)
    settings = SimulationSettings(record_diagnostics=False, record_path=False)
    scenes, bins = [], {}
    for mapping in recorded_scenarios(family, count, seed):
        sc = scenario_from_dict(mapping)
        for method in methods:
            traj = simulate(sc, method, settings)
            step = traj.column("step_time_ms")
            people = sc.obstacles_at(traj.column("t"))  # (T, J, 2)
            near = np.sum(np.linalg.norm(people - traj.rows[:, None, 1:3], axis=-1) <= NEAR_DISTANCE,
                          axis=1)
            scenes.append({"scenario": mapping["name"], "method": method, "people": sc.obstacles.count,
                           "outcome": traj.outcome.value, "periods": int(step.size),
                           "step_ms_median": float(np.median(step)),
                           "step_ms_p99": float(np.percentile(step, 99))})
            for b, t in zip(near // NEAR_BIN, step, strict=True):
                bins.setdefault((method, int(b)), []).append(float(t))
            print(f"{mapping['name']} {method}: {sc.obstacles.count} people, step median "
                  f"{np.median(step):.3f} ms, p99 {np.percentile(step, 99):.3f} ms", flush=True)
    table = [{"method": m, "near_from": b * NEAR_BIN, "near_to": (b + 1) * NEAR_BIN - 1,
              "periods": len(t), "step_ms_median": float(np.median(t)),
              "step_ms_p99": float(np.percentile(t, 99))} for (m, b), t in sorted(bins.items())]
    every = {m: [t for (mm, _), ts in bins.items() if mm == m for t in ts] for m in methods}
    result = {"family": family, "count": count, "seed": seed, "near_distance_m": NEAR_DISTANCE,
              "by_near_people": table, "scenes": scenes,
              "overall": {m: {"periods": len(t), "step_ms_median": float(np.median(t)),
                              "step_ms_p99": float(np.percentile(t, 99))} for m, t in every.items()}}
    (out / "perf_recorded.json").write_text(json.dumps(result, indent=2) + "\n")
    for m, o in result["overall"].items():
        print(f"{family} {m}: {o['periods']} periods, step median {o['step_ms_median']:.3f} ms, "
              f"p99 {o['step_ms_p99']:.3f} ms")
    return result
