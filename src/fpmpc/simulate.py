"""The closed loop: observe -> ``Controller.step`` -> apply for one control period -> check.

The robot follows the exact solution of (1)-(4) under the commanded inputs; obstacles move as the
scenario says. Collisions are judged on the true rectangle (not the controller's capsule) at
sub-steps chosen so that no two checks are more than ``check_spacing`` of relative motion apart.
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from fpmpc.controller import Controller, Diagnostics, Observation
from fpmpc.errors import ParameterError
from fpmpc.methods import make_controller
from fpmpc.obstacles import Obstacles
from fpmpc.robot import step as robot_step

if TYPE_CHECKING:
    from fpmpc.scenario import Scenario

F = NDArray[np.float64]

#: Columns of the recorded trajectory, one row per control period.
COLUMNS = ("t", "X", "Y", "theta_r", "theta_t", "omega_r", "omega_t", "u_x", "u_y", "clearance",
           "step_time_ms", "solve_time_ms", "qp_time_ms")
#: The columns holding wall-clock measurements: everything else is deterministic.
TIMING_COLUMNS = ("step_time_ms", "solve_time_ms", "qp_time_ms")


class Outcome(enum.Enum):
    REACHED_GOAL = "reached_goal"
    COLLISION = "collision"
    INFEASIBLE = "infeasible"
    TIMEOUT = "timeout"


@dataclass(frozen=True, slots=True)
class SimulationSettings:
    """Settings of the closed loop (not of the controller)."""

    check_spacing: float = 0.01  # [m] largest relative motion between two collision checks
    record_diagnostics: bool = True  # keep every period's diagnostics (figures, debugging)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.check_spacing) and self.check_spacing > 0.0):
            raise ParameterError(f"check_spacing: must be > 0 m, got {self.check_spacing!r}")


@dataclass(slots=True)
class Trajectory:
    """What a run recorded."""

    scenario: Scenario
    method: str
    settings: SimulationSettings
    control_period: float  # [s]
    rows: F  # (steps, len(COLUMNS)), see COLUMNS
    outcome: Outcome
    end_time: float  # [s]
    event_time: float | None  # [s] time of reaching the goal, collision or failure
    min_clearance: float  # [m] over every collision check of the run
    path: F  # (M, 2) robot centre at every collision check, for the path length [m]
    diagnostics: list[Diagnostics] = field(default_factory=list)

    def column(self, name: str) -> F:
        return self.rows[:, COLUMNS.index(name)]


def simulate(
    scenario: Scenario,
    method: str = "proposed",
    settings: SimulationSettings | None = None,
    controller: Controller | None = None,
) -> Trajectory:
    """Run ``scenario`` in closed loop with ``method`` (or a given controller) until an outcome."""
    cfg = settings or SimulationSettings()
    ctrl = controller or make_controller(scenario, method)
    robot = scenario.robot
    obst = scenario.obstacles
    dt = scenario.controller.control_period  # the loop runs at the controller's period
    n_periods = math.ceil(scenario.duration / dt - 1e-9)
    half_diag = math.hypot(robot.half_width, robot.half_depth)
    max_obst_speed = float(np.max(np.linalg.norm(obst.velocities, axis=1), initial=0.0))

    x = scenario.start.astype(float).copy()
    rows: list[list[float]] = []
    path: list[F] = [x[:2].copy()]
    diags: list[Diagnostics] = []
    clear_now = float(_clearance(robot, x[None], obst.positions[None], obst.radii)[0])
    min_clear = clear_now
    outcome, event_time, t = Outcome.TIMEOUT, None, 0.0

    for i in range(n_periods):
        t = i * dt
        centres = obst.at(t)
        obs = Observation(x.copy(), scenario.goal, Obstacles(centres, obst.velocities, obst.radii))
        t0 = time.perf_counter()
        cmd = ctrl.step(obs)
        wall = time.perf_counter() - t0
        if cfg.record_diagnostics and cmd.diagnostics is not None:
            diags.append(cmd.diagnostics)
        rows.append([t, *x, cmd.omega_r, cmd.omega_t, cmd.u_x, cmd.u_y, clear_now,
                     wall * 1e3, cmd.solve_time * 1e3, cmd.qp_time * 1e3])
        if not cmd.ok:
            outcome, event_time = Outcome.INFEASIBLE, t
            break
        # Sub-steps: relative motion per period bounded by the robot's speed, its corners' speed
        # from turning, and the fastest obstacle.
        u = np.array([cmd.omega_r, cmd.omega_t])
        rel = dt * (robot.speed + abs(cmd.omega_r) * half_diag + max_obst_speed)
        n_sub = max(1, math.ceil(rel / cfg.check_spacing))
        taus = dt * np.arange(1, n_sub + 1) / n_sub
        sub = robot_step(x[None, :], u[None, :], robot.speed, taus)
        clear = _clearance(robot, sub, obst.at(t + taus), obst.radii)
        min_clear = min(min_clear, float(np.min(clear)))
        goal_dist = np.linalg.norm(sub[:, :2] - scenario.goal, axis=1)
        hit = np.flatnonzero(clear <= 0.0)
        arrive = np.flatnonzero(goal_dist <= scenario.goal_tolerance)
        if hit.size and (not arrive.size or hit[0] <= arrive[0]):
            path.extend(sub[: hit[0] + 1, :2])
            outcome, event_time, x = Outcome.COLLISION, t + taus[hit[0]], sub[hit[0]]
            break
        if arrive.size:
            path.extend(sub[: arrive[0] + 1, :2])
            outcome, event_time, x = Outcome.REACHED_GOAL, t + taus[arrive[0]], sub[arrive[0]]
            break
        path.extend(sub[:, :2])
        x, clear_now = sub[-1], float(clear[-1])  # the next period starts from the last check
        t = t + dt
    end_time = event_time if event_time is not None else t
    return Trajectory(scenario, method, cfg, dt, np.array(rows).reshape(-1, len(COLUMNS)), outcome,
                      float(end_time), event_time, float(min_clear), np.array(path), diags)


def _clearance(robot, states: F, centres: F, radii: F) -> F:
    """Smallest rectangle clearance per state; ``centres`` (M, J, 2)."""
    if radii.size == 0:
        return np.full(states.shape[0], math.inf)
    return np.min(robot.rectangle_clearance(states, centres, radii), axis=1)
