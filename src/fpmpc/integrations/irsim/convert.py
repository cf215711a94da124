"""An ir-sim world file to an fpmpc scenario and back, where the two express the same thing.

ir-sim -> fpmpc (needs ir-sim: the world is built by ir-sim itself, so distributions, defaults
and groups are resolved as ir-sim resolves them): the first robot is fpmpc's robot
(:func:`fpmpc.integrations.irsim.world.robot_spec`), its state the start and its last goal the
goal (``goal_threshold`` the tolerance); the other objects are obstacles and walls as
:mod:`fpmpc.integrations.irsim.world` reads them; ``world.step_time`` is the control period. An
object that moves toward goals (``dash``, and the reactive ``rvo`` and ``sfm``, whose models are
not fpmpc's ``orca`` and ``social_force``) becomes a straight path through its goals at its speed
limit: a constant velocity if it has one goal it reaches no earlier than the scenario's end, else
waypoints (``loop`` repeats them up to the end).

fpmpc -> ir-sim (no ir-sim needed): the robot becomes an ``omni_angular`` rectangle, obstacles at
constant velocity omnidirectional ``dash`` obstacles toward where they are at the end (an omni
dash with equal ``vel_max`` components moves straight at that speed), standing ones static
circles, waypoints a ``dash`` through the points at their mean speed, reactive pedestrians
ir-sim's own reactive behaviours toward their goals (``orca`` as ``rvo``, ``social_force`` as
``sfm``, with ir-sim's models and parameters), walls static rectangles (a capsule's bounding box:
ir-sim sees the corners the capsule rounds off). What ir-sim has no key for
(name, description, duration, controller parameters, sensing, the start's ``theta_t``) is kept
under the world's ``custom: {fpmpc: ...}`` block, which ir-sim hands back untouched.

Both directions return notes saying what did not map exactly (docs/irsim.md lists them all).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from fpmpc.errors import ScenarioError
from fpmpc.integrations.irsim.world import (
    OMNI_KINEMATICS,
    covering_circle,
    custom_block,
    final_goal,
    is_wall,
    open_env,
    others,
    read_walls,
    robot_spec,
)
from fpmpc.method.params import ControllerParams
from fpmpc.scenarios.scenario import MAX_WAYPOINTS, Scenario, load_scenario, scenario_from_dict
from fpmpc.sim.motion import ConstantMotion, ObstacleMotion, WaypointsMotion, WeaveMotion
from fpmpc.sim.reactive import ReactiveMotion
from fpmpc.sim.sensing import SensingSpec

#: [s] length of a run converted from an ir-sim world, which has no duration, unless told
DEFAULT_DURATION = 60.0
#: [m] the ir-sim world's drawn area extends this far beyond everything in the scenario
WORLD_MARGIN = 1.0
#: [m] ``goal_threshold`` of a converted obstacle's dash goal (it stops within this of the goal)
OBSTACLE_GOAL_THRESHOLD = 0.01
#: [m/s] ir-sim's default per-axis limit of the RVO behaviour (``vxmax``, ``vymax``)
RVO_DEFAULT_SPEED = 1.5
#: ir-sim's behaviour for each of fpmpc's reactive motions
IRSIM_BEHAVIOURS = {"orca": "rvo", "social_force": "sfm"}
#: keys of an ir-sim world file; a file with one of them (and no ``start``) is read as a world
WORLD_KEYS = ("world", "robot", "obstacle", "irsim")


# --------------------------------------------------------------------------- ir-sim -> fpmpc


def world_to_scenario(world: str | Path, *, seed: int = 0, width: float | None = None,
                      depth: float | None = None, speed: float | None = None,
                      duration: float | None = None) -> tuple[dict[str, Any], list[str]]:
    """The fpmpc scenario mapping (schema v1) of an ir-sim world file, and notes on what is lost."""
    env = open_env(world, seed)
    return env_to_scenario(env, Path(world), width=width, depth=depth, speed=speed, duration=duration)


def env_to_scenario(env: Any, path: Path, *, width: float | None = None, depth: float | None = None,
                    speed: float | None = None, duration: float | None = None,
                    motion_notes: bool = True) -> tuple[dict[str, Any], list[str]]:
    """:func:`world_to_scenario` of an environment already built (at its time 0); without
    ``motion_notes``, the notes on how obstacle motions were approximated are left out (a run in
    ir-sim moves the obstacles by ir-sim's own behaviours)."""
    custom = custom_block(env)
    robot = env.robot
    notes: list[str] = []
    spec = robot_spec(robot, width, depth, speed)
    if robot.shape != "rectangle" and width is None and depth is None:
        notes.append(f"robot: a {robot.shape} in ir-sim; fpmpc drives a {spec.width:g} x {spec.depth:g} m "
                     "rectangle")
    if robot.kinematics not in OMNI_KINEMATICS:
        notes.append(f"robot: {robot.kinematics} kinematics in ir-sim; fpmpc drives it omnidirectionally "
                     "(omni_angular)")
    if len(robot._goal or ()) > 1:
        notes.append("robot.goal: fpmpc drives to the last of the robot's goals only")
    run_time = float(custom.get("duration", DEFAULT_DURATION) if duration is None else duration)
    objects = others(env, robot)
    obstacles = []
    for j, obj in enumerate(o for o in objects if not is_wall(o)):
        item, shape_note, motion_note = _obstacle(obj, run_time)
        obstacles.append(item)
        note = "; ".join(n for n in (shape_note, motion_note if motion_notes else "") if n)
        if note:
            notes.append(f"obstacles[{j}] ({obj.name}): {note}")
    walls = read_walls(objects)
    overrides = dict(custom.get("controller") or {})
    if not math.isclose(env.step_time, ControllerParams().control_period, rel_tol=0.0, abs_tol=1e-12):
        overrides["control_period"] = float(env.step_time)
    x, y, heading = (float(v) for v in robot.state[:3, 0])
    data: dict[str, Any] = {
        "name": str(custom.get("name", path.stem)),
        "description": str(custom.get("description", f"converted from the ir-sim world {path.name}")),
        "robot": {"width": spec.width, "depth": spec.depth, "speed": spec.speed},
        "start": {"position": [x, y], "theta_r": heading, "theta_t": float(custom.get("theta_t", 0.0))},
        "goal": {"position": final_goal(robot).tolist(), "tolerance": float(robot.goal_threshold)},
        "obstacles": obstacles,
        "walls": [{"from": a.tolist(), "to": b.tolist(), "thickness": float(t)}
                  for a, b, t in zip(walls.starts, walls.ends, walls.thickness, strict=True)],
        "duration": run_time,
        "controller": overrides,
    }
    if custom.get("sensing"):
        data["sensing"] = dict(custom["sensing"])
    if not data["walls"]:
        del data["walls"]
    return data, notes


def path_speed(obj: Any) -> float:
    """[m/s] the speed an ir-sim object moves at toward its goal: its translational limit, and for
    the RVO and social-force behaviours their own limit too."""
    vmax = obj.vel_max[:, 0]
    speed = float(min(vmax[0], vmax[1])) if obj.kinematics in OMNI_KINEMATICS else float(vmax[0])
    beh = obj.beh_config or {}
    if beh.get("name") == "rvo":
        speed = min(speed, float(beh.get("vxmax", RVO_DEFAULT_SPEED)),
                    float(beh.get("vymax", RVO_DEFAULT_SPEED)))
    elif beh.get("name") == "sfm" and "vmax" in beh:
        speed = min(speed, float(beh["vmax"]))
    return speed


def _obstacle(obj: Any, duration: float) -> tuple[dict[str, Any], str, str]:
    """The scenario entry of one ir-sim object, and notes on its shape and its motion when they
    are approximate."""
    centre, radius = covering_circle(obj)
    shape = "" if obj.shape == "circle" else f"a {obj.shape}, seen as its covering circle"
    notes: list[str] = []
    beh = obj.beh_config or {}
    goals = [np.asarray(g, dtype=float).reshape(-1)[:2] for g in (obj._goal or ())]
    speed = path_speed(obj) if not obj.static else 0.0
    if obj.static or not beh or not goals or speed <= 0.0:
        return {"position": centre.tolist(), "velocity": [0.0, 0.0], "radius": radius}, shape, ""
    name = beh.get("name")
    if name != "dash":
        notes.append(f"its {name} behaviour reacts to others; written as its straight path to its goals")
    if obj.kinematics not in OMNI_KINEMATICS or not math.isclose(obj.vel_max[0, 0], obj.vel_max[1, 0]):
        notes.append("its path toward a goal is not straight in ir-sim; written as the straight line")
    loop = bool(obj.loop)
    first = float(np.linalg.norm(goals[0] - centre))
    if len(goals) == 1 and not loop and first > 0.0 and first / speed >= duration - 1e-9:
        velocity = (goals[0] - centre) / first * speed
        return ({"position": centre.tolist(), "velocity": velocity.tolist(), "radius": radius}, shape,
                "; ".join(notes))
    legs = goals + ([centre] if loop and len(goals) == 1 else [])
    points, t, here = [[0.0, *centre.tolist()]], 0.0, centre
    while len(points) < MAX_WAYPOINTS:
        for goal in legs:
            step = float(np.linalg.norm(goal - here))
            if step > 0.0:
                t += step / speed
                points.append([t, *goal.tolist()])
                here = goal
        if not loop or t >= duration or t == 0.0:
            break
    return {"radius": radius, "motion": {"type": "waypoints", "points": points}}, shape, "; ".join(notes)


# --------------------------------------------------------------------------- fpmpc -> ir-sim


def scenario_to_world(s: Scenario) -> tuple[dict[str, Any], list[str]]:
    """The ir-sim world mapping of scenario ``s``, and notes on what ir-sim cannot hold exactly."""
    notes: list[str] = []
    speed, omega = s.robot.speed, s.controller.omega_r_max
    robot = {
        "kinematics": {"name": "omni_angular"},
        "shape": {"name": "rectangle", "length": s.robot.depth, "width": s.robot.width},
        "state": [float(s.start[0]), float(s.start[1]), float(s.start[2])],
        "goal": [float(s.goal[0]), float(s.goal[1]), 0.0],
        "goal_threshold": s.goal_tolerance,
        "arrive_mode": "position",
        "vel_max": [speed, speed, omega],
        "vel_min": [-speed, -speed, -omega],
    }
    obstacles = []
    for j, (motion, radius) in enumerate(zip(s.true_motion.motions, s.obstacles.radii, strict=True)):
        if isinstance(motion, ReactiveMotion):
            item, note = _irsim_pedestrian(motion, float(radius), s.reactive.crowd.arrival_tolerance)
        else:
            item, note = _irsim_obstacle(motion, float(radius), s.duration)
        obstacles.append(item)
        if note:
            notes.append(f"obstacles[{j}]: {note}")
    for a, b, t in zip(s.walls.starts, s.walls.ends, s.walls.thickness, strict=True):
        d = b - a
        obstacles.append({
            "shape": {"name": "rectangle", "length": float(np.linalg.norm(d) + t), "width": float(t)},
            "state": [*((a + b) / 2).tolist(), math.atan2(d[1], d[0])],
        })
    if s.walls.count:
        notes.append("walls: written as each capsule's bounding rectangle (ir-sim sees its square corners)")
    custom: dict[str, Any] = {"name": s.name, "description": s.description, "duration": s.duration}
    overrides = {k: v for k, v in s.controller_overrides.items() if k != "control_period"}
    if overrides:
        custom["controller"] = overrides
    if s.sensing != SensingSpec():
        custom["sensing"] = dataclasses.asdict(s.sensing)
    if float(s.start[3]) != 0.0:
        custom["theta_t"] = float(s.start[3])
    low, high = _extent(s)
    world = {
        "height": float(high[1] - low[1]), "width": float(high[0] - low[0]),
        "offset": low.tolist(),
        "step_time": s.controller.control_period, "sample_time": s.controller.control_period,
        "collision_mode": "unobstructed",  # obstacles pass through each other, as in fpmpc
    }
    out: dict[str, Any] = {"world": world, "robot": [robot]}
    if obstacles:
        out["obstacle"] = obstacles
    out["custom"] = {"fpmpc": custom}
    return out, notes


def _irsim_obstacle(motion: Any, radius: float, duration: float) -> tuple[dict[str, Any], str]:
    shape = {"name": "circle", "radius": radius}
    note = ""
    if isinstance(motion, WaypointsMotion):
        pts = motion.points
        length = float(np.sum(np.linalg.norm(np.diff(pts[:, 1:], axis=0), axis=1)))
        if length == 0.0:
            return {"shape": shape, "state": [*pts[0, 1:].tolist(), 0.0]}, ""
        speed = length / motion.duration
        seg = np.linalg.norm(np.diff(pts[:, 1:], axis=0), axis=1) / np.diff(pts[:, 0])
        if not np.allclose(seg[seg > 0], speed) or np.any(seg == 0):
            note = f"waypoints at varying speeds; ir-sim moves through them at their mean {speed:.3g} m/s"
        goals = [[*p.tolist(), 0.0] for p, moved in zip(pts[1:, 1:], np.diff(pts[:, 1:], axis=0).any(axis=1),
                                                          strict=True) if moved]
        return {**_dash(pts[0, 1:], speed, goals), "shape": shape}, note
    if isinstance(motion, WeaveMotion):
        note = "weave has no ir-sim equivalent; written as its mean straight-line motion"
    assert isinstance(motion, ConstantMotion | WeaveMotion)
    v = np.asarray(motion.v, dtype=float)
    speed = float(np.linalg.norm(v))
    if speed == 0.0:
        return {"shape": shape, "state": [*motion.p0.tolist(), 0.0]}, note
    end = motion.p0 + v * duration
    return {**_dash(motion.p0, speed, [[*end.tolist(), 0.0]]), "shape": shape}, note


def _irsim_pedestrian(m: ReactiveMotion, radius: float, tolerance: float) -> tuple[dict[str, Any], str]:
    """A reactive pedestrian as an omnidirectional ir-sim object with ir-sim's reactive behaviour of
    the same family toward the same goals, at its preferred speed."""
    name = IRSIM_BEHAVIOURS[m.kind]
    behaviour: dict[str, Any] = {"name": name}
    if name == "rvo":
        behaviour.update(vxmax=m.speed, vymax=m.speed)
    else:
        behaviour["vmax"] = m.speed
    if m.loop:
        behaviour["loop"] = True
    goals = [[*g.tolist(), 0.0] for g in m.goals]
    notes = [f"{m.kind} written as ir-sim's {name} behaviour: ir-sim's model and parameters, not fpmpc's"]
    if not m.sees_robot:
        notes.append("it does not see the robot in fpmpc; ir-sim's behaviours react to every object")
    if m.dwell > 0.0:
        notes.append(f"its dwell of {m.dwell:g} s at each goal is lost: ir-sim walks on at once")
    item = {
        "kinematics": {"name": "omni"},
        "behavior": behaviour,
        "shape": {"name": "circle", "radius": radius},
        "state": [float(m.p0[0]), float(m.p0[1]), 0.0],
        "goal": goals[0] if len(goals) == 1 else goals,
        "goal_threshold": float(tolerance),
        "vel_max": [m.speed, m.speed],
        "vel_min": [-m.speed, -m.speed],
    }
    return item, "; ".join(notes)


def _dash(start: Any, speed: float, goals: list[list[float]]) -> dict[str, Any]:
    return {
        "kinematics": {"name": "omni"},
        "behavior": {"name": "dash"},
        "state": [float(start[0]), float(start[1]), 0.0],
        "goal": goals[0] if len(goals) == 1 else goals,
        "goal_threshold": OBSTACLE_GOAL_THRESHOLD,
        "vel_max": [speed, speed],
        "vel_min": [-speed, -speed],
    }


def _extent(s: Scenario) -> tuple[np.ndarray, np.ndarray]:
    pts = [s.start[:2], s.goal]
    if s.obstacles.count:
        motions = s.true_motion.motions
        fixed = [m for m in motions if not isinstance(m, ReactiveMotion)]
        pts += list(s.true_motion.at_start()[0])
        if fixed:
            pts += list(ObstacleMotion(fixed).positions(s.duration))
        for m in motions:  # a reactive pedestrian's future is its goals
            if isinstance(m, ReactiveMotion):
                pts += list(m.goals)
    if s.walls.count:
        pts += list(s.walls.starts) + list(s.walls.ends)
    arr = np.array(pts, dtype=float)
    return np.floor(arr.min(axis=0) - WORLD_MARGIN), np.ceil(arr.max(axis=0) + WORLD_MARGIN)


# --------------------------------------------------------------------------- files


def is_world_file(data: dict[str, Any]) -> bool:
    """True for an ir-sim world mapping, False for an fpmpc scenario mapping."""
    return "start" not in data and any(k in data for k in WORLD_KEYS)


def convert_file(source: str | Path, target: str | Path, *, seed: int = 0, width: float | None = None,
                 depth: float | None = None, speed: float | None = None,
                 duration: float | None = None) -> tuple[str, list[str]]:
    """Convert ``source`` (an ir-sim world or an fpmpc scenario, told apart by their keys) into the
    other kind at ``target``; returns what was written (``"scenario"`` or ``"world"``) and notes."""
    src = Path(source)
    try:
        data = yaml.safe_load(src.read_text(encoding="utf-8")) if src.is_file() else None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ScenarioError(f"{src}: cannot read: {' '.join(str(exc).split())}") from None
    if isinstance(data, dict) and is_world_file(data):
        mapping, notes = world_to_scenario(src, seed=seed, width=width, depth=depth, speed=speed,
                                           duration=duration)
        scenario_from_dict(mapping, source=str(src))  # what is written loads as a scenario
        kind = "scenario"
    else:
        if width is not None or depth is not None or speed is not None or duration is not None:
            raise ScenarioError("convert: --width, --depth, --speed and --duration apply to an ir-sim "
                                "world; a scenario holds its own")
        mapping, notes = scenario_to_world(load_scenario(str(src)))
        kind = "world"
    dst = Path(target)
    dst.parent.mkdir(parents=True, exist_ok=True)
    dst.write_text(yaml.safe_dump(mapping, sort_keys=False, default_flow_style=None))
    return kind, notes
