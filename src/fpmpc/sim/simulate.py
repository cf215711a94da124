"""The closed loop: observe -> ``Controller.step`` -> apply for one control period -> check.

The robot follows the exact solution of (1)-(4) under the commanded inputs and speed (constant over
a period); obstacles move as the scenario's motions say (reactive pedestrians are stepped with the
robot's true state at each period start, :mod:`fpmpc.sim.world`, and the run keeps their positions
in ``Trajectory.obstacle_log``), and the controller sees them through the
scenario's sensing (:mod:`fpmpc.sim.sensing`): exactly, or noisy, late and estimated. Walls are known
exactly. Collisions are judged on the true rectangle (not the controller's capsule) against the true
obstacles and walls, at sub-steps chosen so that no two checks are more than ``check_spacing`` of
relative motion apart. A collision during a period in which the robot stood still (commanded speed
0) is reported apart, as ``collision_while_stopped``.

Memory grows by one row of :data:`COLUMNS` per period (128 bytes, in blocks); diagnostics (tens of
kilobytes per period) and the fine path are optional, and ``diagnostics_sink`` streams the
diagnostics instead.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from fpmpc.errors import ParameterError
from fpmpc.method.controller import Controller, Diagnostics, Observation
from fpmpc.methods import make_controller
from fpmpc.model.obstacles import Obstacles
from fpmpc.model.robot import step as robot_step
from fpmpc.sim.motion import ObstacleMotion
from fpmpc.sim.sensing import Sensor
from fpmpc.sim.world import ObstacleLog, ReactiveWorld

if TYPE_CHECKING:
    from fpmpc.scenarios.scenario import Scenario

F = NDArray[np.float64]

#: Columns of the recorded trajectory, one row per control period.
COLUMNS = ("t", "X", "Y", "theta_r", "theta_t", "omega_r", "omega_t", "u_x", "u_y", "clearance",
           "step_time_ms", "solve_time_ms", "qp_time_ms", "speed", "fallback", "relaxation")
#: Codes of the ``fallback`` column: which fallback produced the period's command.
FALLBACK_CODES = {None: 0, "brake": 1, "relax": 2, "hold": 3, "dodge": 4, "wait": 5}
#: The columns holding wall-clock measurements: everything else is deterministic.
TIMING_COLUMNS = ("step_time_ms", "solve_time_ms", "qp_time_ms")


class Outcome(enum.Enum):
    REACHED_GOAL = "reached_goal"
    COLLISION = "collision"
    COLLISION_WHILE_STOPPED = "collision_while_stopped"
    INFEASIBLE = "infeasible"
    TIMEOUT = "timeout"


@dataclass(frozen=True, slots=True)
class SimulationSettings:
    """Settings of the closed loop (not of the controller)."""

    check_spacing: float = 0.01  # [m] largest relative motion between two collision checks
    record_diagnostics: bool = True  # keep every period's diagnostics (figures, debugging)
    record_path: bool = True  # keep the robot centre at every collision check (figures)
    #: on reaching the goal, turn round (the start position becomes the goal, and back): the run
    #: then ends only at the scenario's duration or on a failure (long runs)
    patrol: bool = False
    #: False: a collision does not end the run; contacts are counted instead (long runs)
    stop_at_collision: bool = True
    #: called with (period index, diagnostics) for every period, e.g. to stream them to disk
    diagnostics_sink: Callable[[int, Diagnostics], None] | None = None

    def __post_init__(self) -> None:
        if isinstance(self.check_spacing, bool) or not isinstance(self.check_spacing, int | float) or not (
                math.isfinite(self.check_spacing) and self.check_spacing > 0.0):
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
    path: F  # (M, 2) robot centre at every collision check (empty unless record_path) [m]
    diagnostics: list[Diagnostics] = field(default_factory=list)
    path_length: float = 0.0  # [m] length of the centre's path over the collision checks
    goals_reached: int = 0  # arrivals at a goal (more than one only when patrolling)
    contacts_moving: int = 0  # stop_at_collision=False: contacts begun while the robot moved ...
    contacts_stopped: int = 0  # ... and while it stood still
    #: reactive scenes: where the obstacles really were, every period (None: fixed motions, which
    #: ``scenario.obstacles_at`` answers)
    obstacle_log: ObstacleLog | None = None
    #: [m] least clearance of the true rectangle to an obstacle (walls left out) over every check
    min_separation: float = math.inf

    def obstacles_at(self, t: float | F) -> F:
        """True obstacle centres at time(s) ``t`` [s] in this run: (J, 2) or (M, J, 2) [m]."""
        if self.obstacle_log is not None:
            return self.obstacle_log.positions_at(t)
        return self.scenario.obstacles_at(t)

    def velocities_at(self, t: float | F) -> F:
        """True obstacle velocities at time(s) ``t`` [s] in this run: (J, 2) or (M, J, 2) [m/s]."""
        if self.obstacle_log is not None:
            return self.obstacle_log.velocities_at(t)
        return self.scenario.velocities_at(t)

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
    dt = scenario.controller.control_period  # the loop runs at the controller's period
    radii, walls = scenario.obstacles.radii, scenario.walls
    # Fixed motions are functions of time; reactive pedestrians are stepped with the robot.
    world = ReactiveWorld(scenario, dt) if scenario.is_reactive else None
    motion: ObstacleMotion | ReactiveWorld = world if world is not None else scenario.true_motion
    sensor = Sensor(scenario.sensing, motion.positions, motion.velocities, motion.count)
    n_periods = math.ceil(scenario.duration / dt - 1e-9)
    half_diag = math.hypot(robot.half_width, robot.half_depth)

    x = scenario.start.astype(float).copy()
    rows = _Rows(len(COLUMNS))
    path: list[F] = [x[:2].copy()]
    length = 0.0
    diags: list[Diagnostics] = []
    sep0, wall0 = _clearances(robot, x[None], motion.positions(0.0)[None], radii, walls)
    clear_now = float(np.minimum(sep0, wall0)[0])
    min_clear, min_sep = clear_now, float(sep0[0])
    outcome, event_time, t = Outcome.TIMEOUT, None, 0.0
    goals = (scenario.goal, scenario.start[:2].copy())
    goal, arrivals = goals[0], 0
    contacts = {True: 0, False: 0}  # contacts while moving / while stopped (stop_at_collision=False)

    for i in range(n_periods):
        t = i * dt
        seen = sensor.observe(t)
        obs = Observation(x.copy(), goal,
                          Obstacles(seen.positions, seen.velocities, radii, seen.covariance), walls)
        t0 = time.perf_counter()
        cmd = ctrl.step(obs)
        wall = time.perf_counter() - t0
        if cmd.diagnostics is not None:
            if cfg.record_diagnostics:
                diags.append(cmd.diagnostics)
            if cfg.diagnostics_sink is not None:
                cfg.diagnostics_sink(i, cmd.diagnostics)
        speed = robot.speed if math.isnan(cmd.speed) else min(max(cmd.speed, 0.0), robot.speed)
        rows.append((t, *x, cmd.omega_r, cmd.omega_t, cmd.u_x, cmd.u_y, clear_now,
                     wall * 1e3, cmd.solve_time * 1e3, cmd.qp_time * 1e3, speed,
                     FALLBACK_CODES.get(cmd.fallback, 0), cmd.relaxation))
        if not cmd.applicable:
            outcome, event_time = Outcome.INFEASIBLE, t
            break
        # Sub-steps: relative motion per period bounded by the robot's speed, its corners' speed
        # from turning, and the fastest obstacle over the period.
        u = np.array([cmd.omega_r, cmd.omega_t])
        if world is not None:  # the pedestrians react to the robot as it is now
            psi = float(x[2] + x[3])
            world.advance(t, x, np.array([speed * math.cos(psi), speed * math.sin(psi)]))
        fastest = float(np.max(np.linalg.norm(motion.velocities(np.array([t, t + dt])), axis=-1),
                               initial=0.0))
        rel = dt * (speed + abs(cmd.omega_r) * half_diag + fastest)
        n_sub = max(1, math.ceil(rel / cfg.check_spacing))
        taus = dt * np.arange(1, n_sub + 1) / n_sub
        sub = robot_step(x[None, :], u[None, :], speed, taus)
        sep, wall_clear = _clearances(robot, sub, motion.positions(t + taus), radii, walls)
        clear = np.minimum(sep, wall_clear)
        min_clear = min(min_clear, float(np.min(clear)))
        min_sep = min(min_sep, float(np.min(sep)))
        goal_dist = np.linalg.norm(sub[:, :2] - goal, axis=1)
        hit = np.flatnonzero(clear <= 0.0)
        arrive = np.flatnonzero(goal_dist <= scenario.goal_tolerance)
        last = n_sub
        if hit.size and not cfg.stop_at_collision:  # count each new contact and drive on
            starts = hit[(hit == 0) & (clear_now > 0.0) | (hit > 0) & (clear[np.maximum(hit - 1, 0)] > 0.0)]
            contacts[speed > 0.0] += int(starts.size)
            hit = hit[:0]
        if hit.size and (not arrive.size or hit[0] <= arrive[0]):
            last = hit[0] + 1
            outcome = Outcome.COLLISION if speed > 0.0 else Outcome.COLLISION_WHILE_STOPPED
            event_time = t + taus[hit[0]]
        elif arrive.size:
            arrivals += 1
            if cfg.patrol:
                goal = goals[arrivals % 2]
            else:
                last, outcome, event_time = arrive[0] + 1, Outcome.REACHED_GOAL, t + taus[arrive[0]]
        pts = np.vstack([x[None, :2], sub[:last, :2]])
        length += float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
        if cfg.record_path:
            path.extend(sub[:last, :2])
        x = sub[last - 1]
        if event_time is not None:
            break
        clear_now = float(clear[-1])  # the next period starts from the last check
        t = t + dt
    end_time = event_time if event_time is not None else t
    return Trajectory(scenario, method, cfg, dt, rows.array(), outcome,
                      float(end_time), event_time, float(min_clear), np.array(path).reshape(-1, 2), diags,
                      length, arrivals, contacts[True], contacts[False],
                      _copy_log(world.log()) if world is not None else None, float(min_sep))


def _copy_log(log: ObstacleLog) -> ObstacleLog:
    return ObstacleLog(log.times.copy(), log.positions.copy(), log.velocities.copy())


class _Rows:
    """The trajectory table, grown in blocks of rows (no per-row Python objects kept)."""

    BLOCK = 4096

    def __init__(self, width: int) -> None:
        self._blocks: list[F] = []
        self._width, self._used = width, self.BLOCK

    def append(self, row: tuple[float, ...]) -> None:
        if self._used == self.BLOCK:
            self._blocks.append(np.empty((self.BLOCK, self._width)))
            self._used = 0
        self._blocks[-1][self._used] = row
        self._used += 1

    def array(self) -> F:
        if not self._blocks:
            return np.zeros((0, self._width))
        return np.concatenate([*self._blocks[:-1], self._blocks[-1][: self._used]])


def _clearances(robot, states: F, centres: F, radii: F, walls) -> tuple[F, F]:
    """Smallest rectangle clearance per state to the obstacles ``centres`` (M, J, 2), and to the walls
    (``inf`` where there are none)."""
    obstacles = np.full(states.shape[0], math.inf)
    if radii.size:
        obstacles = np.min(robot.rectangle_clearance(states, centres, radii), axis=1)
    to_walls = np.full(states.shape[0], math.inf)
    if walls.count:
        to_walls = np.min(robot.wall_clearance(states, walls.starts, walls.ends, walls.radii), axis=1)
    return obstacles, to_walls
