"""Where the time of one control period goes, on the scene of ``fpmpc perf``.

Run: ``python benchmarks/step_parts.py [--obstacles 10] [--steps 10] [--rounds 5]``.

``fpmpc perf`` reports the step time beside the QP solvers' own time. This splits the difference.
The perf scene (:func:`fpmpc.experiments.perf.scene`) is run once in closed loop with the proposed method,
keeping the observations the controller saw and the arguments of each period's compiled call
(:func:`fpmpc.method.period.period`). Then, ``rounds`` times:

* **the closed loop** once more, as ``fpmpc perf`` times it: the simulation runs between two
  steps, and the same steps take longer than back to back;
* **the step, replayed**: ``Controller.step`` of a fresh controller on the recorded observations,
  back to back;
* **the compiled call from Python**: ``period.period`` on the recorded arguments, back to back;
* **the compiled call from compiled code**: the same calls made from a compiled loop, which
  leaves out the conversion of arguments and results between Python and machine code;
* **the QP calls** and **the QP solvers' own time**, as the replayed steps report them (both QPs,
  read inside compiled code).

The differences are the Python around the call (the obstacles' models, the results, the
diagnostics, the command), the conversion, and the stages before the QPs. Each figure is the
median over the rounds of a median over the periods (or the difference of two such figures), in
microseconds, with its ratio to the solvers' own time in the same setting; on a shared machine
the rounds differ by tens of percent. Periods in which a QP failed are left out of the replay
(the controller then goes on in Python).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np
from numba import njit

from fpmpc.compiled import monotonic_ns
from fpmpc.experiments.perf import scene, time_method
from fpmpc.method import period as period_module
from fpmpc.method.controller import Command, Controller, Observation
from fpmpc.methods import make_controller
from fpmpc.scenarios.scenario import scenario_from_dict
from fpmpc.sim.simulate import SimulationSettings, simulate


class _Recorder:
    """A controller that keeps the observations it was given."""

    def __init__(self, inner: Controller) -> None:
        self.inner, self.observations = inner, []

    def step(self, obs: Observation) -> Command:
        self.observations.append(obs)
        return self.inner.step(obs)


@njit
def _from_compiled(arguments: Any) -> float:
    """The wall time [ns] of one :func:`fpmpc.method.period.period` call made from compiled code."""
    start = monotonic_ns()
    period_module.period(*arguments)
    return float(monotonic_ns() - start)


def record(obstacles: int, steps: int) -> tuple[list[Observation], list[tuple[Any, ...]], Any]:
    """One closed-loop run: the observations, the arguments of every compiled call, and the
    controller that made them (it owns the QP workspaces the arguments point to)."""
    sc = scenario_from_dict(scene(obstacles, steps))
    recorder = _Recorder(make_controller(sc, "proposed"))
    calls: list[tuple[Any, ...]] = []
    period = period_module.period

    def watched(*arguments: Any) -> Any:
        calls.append(arguments)
        return period(*arguments)

    period_module.period = watched
    try:
        simulate(sc, "proposed", SimulationSettings(record_diagnostics=False), recorder)
    finally:
        period_module.period = period
    return recorder.observations, calls, recorder.inner


def one_round(obstacles: int, steps: int, observations: list[Observation],
              calls: list[tuple[Any, ...]]) -> dict[str, float]:
    """The closed loop once more, as ``fpmpc perf`` times it (:func:`fpmpc.experiments.perf.time_method`),
    then every recorded period timed once in each way, back to back: each part's median [us] over
    the periods in which both QPs were solved, and their number (``solved``)."""
    loop = time_method(scene(obstacles, steps), "proposed", len(observations))
    ctrl = make_controller(scenario_from_dict(scene(obstacles, steps)), "proposed")
    step, own, qp, solved = [], [], [], []
    for obs in observations:
        t0 = time.perf_counter_ns()
        cmd = ctrl.step(obs)
        step.append(1e-3 * (time.perf_counter_ns() - t0))
        own.append(1e6 * cmd.solve_time)
        qp.append(1e6 * cmd.qp_time)
        solved.append(cmd.ok)
    python_call, compiled_call = [], []
    for arguments in calls:
        t0 = time.perf_counter_ns()
        period_module.period(*arguments)
        python_call.append(1e-3 * (time.perf_counter_ns() - t0))
    for arguments in calls:
        compiled_call.append(1e-3 * _from_compiled(arguments))
    keep = np.asarray(solved)
    parts = {"step": step, "python_call": python_call, "compiled_call": compiled_call, "qp": qp,
             "own": own}
    return {"loop_step": 1e3 * loop["step_ms"]["median"],
            "loop_own": 1e3 * loop["solver_ms"]["median"], "solved": float(keep.sum()),
            **{k: float(np.median(np.asarray(v)[keep])) for k, v in parts.items()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--obstacles", type=int, default=10, help="obstacles in the perf scene")
    ap.add_argument("--steps", type=int, default=10, help="predictive steps")
    ap.add_argument("--rounds", type=int, default=5, help="rounds of back-to-back timing")
    args = ap.parse_args()
    observations, calls, owner = record(args.obstacles, args.steps)
    if len(calls) != len(observations):
        raise SystemExit("step_parts: the controller did not make one compiled call per period")
    _from_compiled(calls[0])  # compile the loop before timing
    rounds = [one_round(args.obstacles, args.steps, observations, calls)
              for _ in range(args.rounds)]
    del owner  # the recorded arguments point into its QP workspaces: kept alive until here
    m = {k: float(np.median([r[k] for r in rounds])) for k in rounds[0]}
    loop_own, own = m["loop_own"], m["own"]
    rows = [
        ("step, closed loop (the perf figure)", m["loop_step"], loop_own),
        ("  QP solvers' own time (both), closed loop", loop_own, loop_own),
        ("step, replayed back to back", m["step"], own),
        ("  Python around the compiled call", m["step"] - m["python_call"], own),
        ("  compiled call from Python", m["python_call"], own),
        ("    conversion of arguments and results", m["python_call"] - m["compiled_call"], own),
        ("    compiled call from compiled code", m["compiled_call"], own),
        ("      stages before the QPs", m["compiled_call"] - m["qp"], own),
        ("      QP calls (both)", m["qp"], own),
        ("        QP solvers' own time (both)", own, own),
    ]
    print(f"perf scene, {args.obstacles} obstacles, {args.steps} steps: {rounds[0]['solved']:.0f} "
          f"of {len(observations)} periods solved; {args.rounds} rounds, replayed step medians "
          + ", ".join(f"{r['step']:.1f}" for r in rounds) + " us")
    print("| part | median [us] | x solvers' own time |")
    print("|---|---|---|")
    for name, value, base in rows:
        print(f"| {name} | {value:.1f} | {value / base:.1f} |")


if __name__ == "__main__":
    main()
