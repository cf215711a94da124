"""fpmpc as the controller of a robot in an ir-sim world; ir-sim steps the world.

Each control period (ir-sim's ``world.step_time``, at most 0.1 s):

1. fpmpc reads the robot's pose and every obstacle's position, velocity and radius from ir-sim
   (:mod:`fpmpc.integrations.irsim.world`; the walls once, they do not move);
2. ``Controller.step`` gives ``omega_r``, ``omega_t`` and the speed;
3. ir-sim moves the robot with its ``omni_angular`` kinematics (body-frame forward and lateral
   velocity and a yaw rate), given the body-frame velocity that takes the robot, in one ir-sim
   step, to where the exact solution of fpmpc's model (``fpmpc.model.robot.step``) ends the period,
   and the yaw rate ``omega_r``: its pose after the step is the model's, and ``theta_t`` (which
   ir-sim has no state for) is carried by fpmpc. ir-sim moves every other object by its own
   behaviour (dash, RVO, social force, ...), reacting to the robot as it does to any object.

The world's first robot is replaced, before the first step, by an ``omni_angular`` rectangle of
fpmpc's robot (same name, pose and goal), so that ir-sim collides, draws and senses the rectangle.
A collision is the rectangle within 0 m of an obstacle or wall as fpmpc reads them (exact for
circles and thin walls, conservative for other shapes), or ir-sim's own collision flag for the
robot; both are checked at the end of each ir-sim step (``fpmpc simulate`` checks every 0.01 m of
relative motion). The goal is reached within the world's ``goal_threshold``.

The run is a :class:`fpmpc.sim.simulate.Trajectory` like ``simulate``'s, so its metrics, files and
viewers are the same; its scenario's obstacle motion is what ir-sim did (their recorded positions
as waypoints), so figures and replays show the real run.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fpmpc.errors import ParameterError
from fpmpc.integrations.irsim.convert import env_to_scenario
from fpmpc.integrations.irsim.world import open_env, others, read_obstacles
from fpmpc.method.controller import Diagnostics, Observation
from fpmpc.method.params import FALLBACKS
from fpmpc.methods import make_controller
from fpmpc.model.angles import wrap
from fpmpc.model.obstacles import Obstacles
from fpmpc.model.robot import step as robot_step
from fpmpc.scenarios.scenario import Scenario, scenario_from_dict
from fpmpc.sim.motion import ObstacleMotion, WaypointsMotion
from fpmpc.sim.simulate import COLUMNS, FALLBACK_CODES, Outcome, SimulationSettings, Trajectory, _Rows


@dataclass(frozen=True, slots=True)
class IrsimSettings:
    """Settings of a run in ir-sim (the world holds the rest)."""

    seed: int = 0  # [-] ir-sim's random generator (random distributions, noise, wandering)
    width: float | None = None  # [m] the robot's width; None: the world's rectangle, else 1.0
    depth: float | None = None  # [m] the robot's depth; None: the world's rectangle, else 0.4
    speed: float | None = None  # [m/s] None: an omni robot's vel_max, else 0.5
    duration: float | None = None  # [s] None: the world's custom.fpmpc.duration, else 60
    fallback: str | None = None  # None: the world's (custom.fpmpc.controller), else the paper's none
    record_diagnostics: bool = True  # keep every period's diagnostics (figures, replay)

    def __post_init__(self) -> None:
        if self.fallback is not None and self.fallback not in FALLBACKS:
            raise ParameterError(f"fallback: must be one of {', '.join(FALLBACKS)}, got {self.fallback!r}")
        if type(self.seed) is not int or self.seed < 0:
            raise ParameterError(f"seed: must be an integer >= 0, got {self.seed!r}")


@dataclass(slots=True)
class IrsimRun:
    """A run in ir-sim: the trajectory (as ``simulate``'s) and the conversion's notes."""

    trajectory: Trajectory
    notes: list[str]


def run_world(world: str | Path, method: str = "proposed", settings: IrsimSettings | None = None) -> IrsimRun:
    """Run fpmpc's ``method`` as the controller of the first robot of the ir-sim ``world``."""
    cfg = settings or IrsimSettings()
    path = Path(world)
    env = open_env(path, cfg.seed)
    mapping, notes = env_to_scenario(env, path, width=cfg.width, depth=cfg.depth, speed=cfg.speed,
                                     duration=cfg.duration, motion_notes=False)
    if cfg.fallback is not None:
        mapping["controller"] = {**mapping["controller"], "fallback": cfg.fallback}
    if "sensing" in mapping:
        notes.append("sensing: not applied in ir-sim, where fpmpc reads the true states")
        del mapping["sensing"]
    scenario = scenario_from_dict(mapping, source=str(path))
    controller = make_controller(scenario, method)
    robot = drive_robot(env, scenario)
    traj = _loop(env, robot, scenario, controller, method, cfg)
    return IrsimRun(traj, notes)


def drive_robot(env: Any, scenario: Scenario) -> Any:
    """Replace the world's first robot by fpmpc's rectangle with ``omni_angular`` kinematics."""
    old = env.robot
    speed, omega = scenario.robot.speed, scenario.controller.omega_r_max
    new = env.create_robot(
        kinematics={"name": "omni_angular"},
        shape={"name": "rectangle", "length": scenario.robot.depth, "width": scenario.robot.width},
        state=[float(scenario.start[0]), float(scenario.start[1]), float(scenario.start[2])],
        goal=[float(scenario.goal[0]), float(scenario.goal[1]), 0.0],
        goal_threshold=scenario.goal_tolerance, arrive_mode="position",
        vel_max=[speed, speed, omega], vel_min=[-speed, -speed, -omega],
        acce=[math.inf, math.inf, math.inf], name=old.name)
    env.delete_object(old.id)
    env.add_object(new)
    return new


def _loop(env: Any, robot: Any, scenario: Scenario, ctrl: Any, method: str, cfg: IrsimSettings) -> Trajectory:
    dt = float(env.step_time)
    n_periods = math.ceil(scenario.duration / dt - 1e-9)
    spec, walls, goal = scenario.robot, scenario.walls, scenario.goal
    objects = others(env, robot)
    x = scenario.start.astype(float).copy()
    seen = read_obstacles(objects)
    positions = [seen.positions.copy()]
    rows = _Rows(len(COLUMNS))
    path = [x[:2].copy()]
    diags: list[Diagnostics] = []
    sep_now, clear_now = _clearances(spec, x, seen, walls)
    min_clear, min_sep, length = clear_now, sep_now, 0.0
    outcome, event_time, t = Outcome.TIMEOUT, None, 0.0
    for i in range(n_periods):
        t = i * dt
        obs = Observation(x.copy(), goal, Obstacles(seen.positions, seen.velocities, seen.radii), walls)
        t0 = time.perf_counter()
        cmd = ctrl.step(obs)
        wall_time = time.perf_counter() - t0
        if cmd.diagnostics is not None and cfg.record_diagnostics:
            diags.append(cmd.diagnostics)
        speed = spec.speed if math.isnan(cmd.speed) else min(max(cmd.speed, 0.0), spec.speed)
        rows.append((t, *x, cmd.omega_r, cmd.omega_t, cmd.u_x, cmd.u_y, clear_now, wall_time * 1e3,
                     cmd.solve_time * 1e3, cmd.qp_time * 1e3, speed, FALLBACK_CODES.get(cmd.fallback, 0),
                     cmd.relaxation))
        if not cmd.applicable:
            outcome, event_time = Outcome.INFEASIBLE, t
            break
        end = robot_step(x[None, :], np.array([[cmd.omega_r, cmd.omega_t]]), speed, np.array([dt]))[-1]
        env.step(body_velocity(x, end, cmd.omega_r, dt), action_id=robot.id)
        pose = np.asarray(robot.state[:3, 0], dtype=float)
        nxt = np.array([pose[0], pose[1], end[2] + float(wrap(pose[2] - end[2])), end[3]])
        length += float(np.linalg.norm(nxt[:2] - x[:2]))
        x = nxt
        path.append(x[:2].copy())
        seen = read_obstacles(objects)
        positions.append(seen.positions.copy())
        sep_now, clear_now = _clearances(spec, x, seen, walls)
        min_clear, min_sep = min(min_clear, clear_now), min(min_sep, sep_now)
        if clear_now <= 0.0 or robot.collision:
            outcome = Outcome.COLLISION if speed > 0.0 else Outcome.COLLISION_WHILE_STOPPED
            event_time = t + dt
            break
        if np.linalg.norm(x[:2] - goal) <= scenario.goal_tolerance:
            outcome, event_time = Outcome.REACHED_GOAL, t + dt
            break
        t = t + dt
    end_time = event_time if event_time is not None else t
    recorded = _recorded(scenario, np.arange(len(positions)) * dt, np.array(positions))
    return Trajectory(recorded, method, SimulationSettings(record_diagnostics=cfg.record_diagnostics), dt,
                      rows.array(), outcome, float(end_time), event_time, float(min_clear),
                      np.array(path).reshape(-1, 2), diags, length,
                      int(outcome is Outcome.REACHED_GOAL), min_separation=float(min_sep))


def body_velocity(x: np.ndarray, end: np.ndarray, omega_r: float, dt: float) -> list[float]:
    """ir-sim's ``omni_angular`` action ``[forward, lateral, yaw_rate]`` ([m/s], [m/s], [rad/s])
    that moves pose ``x`` to ``end``'s position in one step of ``dt`` [s] (ir-sim integrates the
    body velocity at the step's starting heading) and turns at ``omega_r``."""
    c, s = math.cos(x[2]), math.sin(x[2])
    dx, dy = (end[:2] - x[:2]) / dt
    return [c * dx + s * dy, -s * dx + c * dy, float(omega_r)]


def _clearances(spec: Any, x: np.ndarray, seen: Obstacles, walls: Any) -> tuple[float, float]:
    """The rectangle's clearance [m] to the nearest obstacle (``Trajectory.min_separation``'s), and
    to the nearest obstacle or wall."""
    sep = math.inf
    if seen.count:
        sep = float(np.min(spec.rectangle_clearance(x, seen.positions, seen.radii)))
    out = sep
    if walls.count:
        out = min(out, float(np.min(spec.wall_clearance(x, walls.starts, walls.ends, walls.radii))))
    return sep, out


def _recorded(scenario: Scenario, times: np.ndarray, positions: np.ndarray) -> Scenario:
    """``scenario`` with the obstacles moving as they did in ir-sim (waypoints every step)."""
    if not scenario.obstacles.count:
        return scenario
    motion = ObstacleMotion([WaypointsMotion(np.column_stack([times, positions[:, j]]))
                             for j in range(positions.shape[1])])
    obstacles = Obstacles.from_arrays(positions[0], motion.velocities(0.0), scenario.obstacles.radii)
    return dataclasses.replace(scenario, motion=motion, obstacles=obstacles)
