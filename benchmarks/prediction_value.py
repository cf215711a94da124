"""What a better prediction of the people is worth to the crowd method, on recorded scenes.

Run: ``python benchmarks/prediction_value.py [--families eth,zara01,students] [--count 26]
[--seed 1] [--predictions constant_velocity,recorded,mean_velocity,turning] [--workers 2]``
(about 9 minutes for the 312 runs of the defaults on 2 cores).

The crowd method's space-time guide plans against a :class:`fpmpc.method.prediction.Prediction`
(constant velocity by default). Here it is run on the recorded families with the guide given, in
turn (the hard checks of a plan, a stop and a dodge stay at constant velocity in every run):

- ``constant_velocity``: the method as shipped;
- ``recorded``: each person's true future, read from the recording: what the guide would do if
  it knew where everyone will walk (an upper bound for any predictor, not a method);
- ``mean_velocity``: constant velocity at each person's velocity averaged over the last
  ``--window`` seconds of the recording (what a tracker with history could give);
- ``turning``: each person turns on at the rate their heading changed over the last
  ``--window`` seconds (at most ``--max-turn`` rad/s, for walkers faster than 0.3 m/s), that rate
  decaying with time constant ``--turn-decay`` seconds, at their current speed.

The past and future come from the scenario (its recorded waypoints), so these predictions are
for measurement only. Each observed person is matched to the recording's by position (sensing
is exact here). Prints one row per prediction: reached, walked into while standing, contacts
while moving, timeouts, of the scenes run.
"""

from __future__ import annotations

import argparse
import json
import math
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import ClassVar

import numpy as np

from fpmpc import scenario_from_dict, simulate
from fpmpc.method.controller import Command, Observation
from fpmpc.method.crowd import CrowdFPMPC
from fpmpc.model.obstacles import Obstacles
from fpmpc.scenarios.scenario import Scenario
from fpmpc.scenarios.tracks import recorded_scenarios
from fpmpc.sim.simulate import SimulationSettings

PREDICTIONS = ("constant_velocity", "recorded", "mean_velocity", "turning")


class FromRecording:
    """The predictions of the module's docstring, read from the scenario at the time ``now`` [s]."""

    name: ClassVar[str] = "from_recording"

    def __init__(self, scenario: Scenario, kind: str, window: float, max_turn: float,
                 turn_decay: float) -> None:
        self.scenario, self.kind = scenario, kind
        self.window, self.max_turn, self.turn_decay = window, max_turn, turn_decay
        self.now = 0.0  # [s] set by the controller wrapper before each step

    def _match(self, obstacles: Obstacles) -> np.ndarray:
        truth = self.scenario.obstacles_at(self.now)
        d = np.hypot(obstacles.positions[:, None, 0] - truth[None, :, 0],
                     obstacles.positions[:, None, 1] - truth[None, :, 1])
        return np.argmin(d, axis=1)

    def positions(self, obstacles: Obstacles, times: np.ndarray) -> np.ndarray:
        idx, t = self._match(obstacles), np.asarray(times, dtype=float)
        if self.kind == "recorded":
            return np.ascontiguousarray(self.scenario.obstacles_at(self.now + t)[:, idx])
        sc, p = self.scenario, obstacles.positions
        past = np.arange(0.0, self.window + 1e-9, 0.2)
        history = np.stack([sc.velocities_at(max(self.now - d, 0.0))[idx] for d in past])  # (K, J, 2)
        if self.kind == "mean_velocity":
            return p[None] + history.mean(axis=0)[None] * t[:, None, None]
        v0, v1 = history[0], history[-1]
        speed0, speed1 = np.hypot(v0[:, 0], v0[:, 1]), np.hypot(v1[:, 0], v1[:, 1])
        span = max(self.now - max(self.now - self.window, 0.0), 1e-9)
        h0, h1 = np.arctan2(v0[:, 1], v0[:, 0]), np.arctan2(v1[:, 1], v1[:, 0])
        turn = (h0 - h1 + math.pi) % (2 * math.pi) - math.pi
        walking = (speed0 > 0.3) & (speed1 > 0.3)
        rate = np.where(walking, np.clip(turn / span, -self.max_turn, self.max_turn), 0.0)
        grid = np.linspace(0.0, float(t.max(initial=0.0)), 65)
        heading = (h0[None] + rate[None] * self.turn_decay * (1.0 - np.exp(-grid[:, None] / self.turn_decay)))
        vel = speed0[None, :, None] * np.stack([np.cos(heading), np.sin(heading)], axis=-1)  # (G, J, 2)
        steps = 0.5 * (vel[1:] + vel[:-1]) * np.diff(grid)[:, None, None]
        walked = np.concatenate([np.zeros((1, p.shape[0], 2)), np.cumsum(steps, axis=0)])
        out = np.empty((t.shape[0], p.shape[0], 2))
        for j in range(p.shape[0]):
            for a in range(2):
                out[:, j, a] = np.interp(t, grid, walked[:, j, a])
        return p[None] + out


class Clocked:
    """The crowd controller, telling its prediction the time of each period before it steps."""

    def __init__(self, inner: CrowdFPMPC, prediction: FromRecording, period: float) -> None:
        self.inner, self.prediction, self.period, self.k = inner, prediction, period, 0

    def reset(self) -> None:
        self.inner.reset()
        self.k = 0

    def step(self, obs: Observation) -> Command:
        self.prediction.now = self.k * self.period
        self.k += 1
        return self.inner.step(obs)


def run_one(job: tuple[str, int, int, str, dict[str, float]]) -> tuple[str, str, str]:
    family, index, seed, kind, knobs = job
    mapping = recorded_scenarios(family, index + 1, seed)[index]
    sc = scenario_from_dict(mapping, source=mapping["name"])
    settings = SimulationSettings(record_diagnostics=False, record_path=False)
    if kind == "constant_velocity":
        traj = simulate(sc, "crowd", settings)
    else:
        pred = FromRecording(sc, kind, **knobs)
        crowd = CrowdFPMPC(sc.robot, sc.controller, prediction=pred)
        ctrl = Clocked(crowd, pred, sc.controller.control_period)
        traj = simulate(sc, "crowd", settings, controller=ctrl)
    return kind, mapping["name"], traj.outcome.value


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--families", default="eth,zara01,students")
    ap.add_argument("--count", type=int, default=26)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--predictions", default=",".join(PREDICTIONS))
    ap.add_argument("--window", type=float, default=0.8, help="[s] history behind mean_velocity, turning")
    ap.add_argument("--max-turn", type=float, default=1.0, help="[rad/s] fastest turn of turning")
    ap.add_argument("--turn-decay", type=float, default=1.5, help="[s] time constant of the turn's decay")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None, help="write every scene's outcome here (JSON)")
    a = ap.parse_args(argv)
    kinds = a.predictions.split(",")
    for k in kinds:
        if k not in PREDICTIONS:
            ap.error(f"--predictions: unknown {k!r} (choose from {', '.join(PREDICTIONS)})")
    knobs = {"window": a.window, "max_turn": a.max_turn, "turn_decay": a.turn_decay}
    jobs = [(f, i, a.seed, k, knobs) for k in kinds for f in a.families.split(",") for i in range(a.count)]
    with ProcessPoolExecutor(a.workers) as pool:
        results = list(pool.map(run_one, jobs))
    print("| guide's prediction | scenes | reached | walked into while standing | contact while moving "
          "| timeout |")
    print("|---|---|---|---|---|---|")
    for k in kinds:
        c = Counter(o for kind, _, o in results if kind == k)
        print(f"| {k} | {sum(c.values())} | {c['reached_goal']} | {c['collision_while_stopped']} | "
              f"{c['collision']} | {c['timeout']} |")
    if a.out is not None:
        a.out.write_text(json.dumps([list(r) for r in results], indent=0))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
