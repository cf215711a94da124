"""What fpmpc reads from an ir-sim environment: the robot it drives, the obstacles and the walls.

The robot fpmpc drives is the world's first robot (``env.robot``). Every other object that takes
part in collisions is, to fpmpc:

- a **moving obstacle** (a circle with its velocity) when it can move: robots and obstacles with
  kinematics, whatever their behaviour (dash, RVO, social force, ...). A circle is itself; any other
  shape is its covering circle about its centroid (conservative);
- a **static obstacle** (a circle at rest) when it is a static circle;
- **walls** (static capsules) when it is a static rectangle, polygon or line string: a rectangle no
  thicker than :data:`WALL_MAX_THICKNESS` is one capsule along its long side (the capsule misses
  its four corners by at most 0.21 of its thickness); other rectangles and polygons are a capsule
  along each edge, line strings a capsule along each segment, :data:`EDGE_THICKNESS` thick.

Objects marked ``unobstructed`` (nothing collides with them) are ignored; occupancy-grid maps
(``world.obstacle_map``) have no fpmpc equivalent and are refused.
"""

from __future__ import annotations

import contextlib
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fpmpc.errors import ScenarioError
from fpmpc.integrations.irsim import require_irsim
from fpmpc.model.obstacles import Obstacles, Walls
from fpmpc.model.robot import RobotSpec

F = NDArray[np.float64]

#: [m] a static rectangle whose shorter side is at most this is one wall capsule along its long side
WALL_MAX_THICKNESS = 0.3
#: [m] thickness of the capsule laid along each edge of a static polygon or line string
EDGE_THICKNESS = 0.05
#: ir-sim kinematics whose ``vel_max`` bounds two translational components (the robot's speed)
OMNI_KINEMATICS = ("omni", "omni_angular")


def open_env(world: str | Path, seed: int = 0) -> Any:
    """The ir-sim environment of ``world``, headless (no figure, no window, no input devices).

    ``seed`` seeds ir-sim's own random generator (random distributions, noise, wandering), so that
    one world and one seed give one run. Errors name the file.
    """
    irsim = require_irsim()
    path = Path(world)
    if not path.is_file():
        raise ScenarioError(f"world: no such ir-sim world file: {path}")
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            env = irsim.make(str(path), headless=True, seed=seed, log_level="ERROR")
    except Exception as exc:  # ir-sim raises KeyError, ValueError, ... for a bad file
        raise ScenarioError(f"world: ir-sim cannot load {path}: {type(exc).__name__}: {exc}") from None
    check_env(env, path)
    return env


def check_env(env: Any, path: Path) -> None:
    """Refuse what fpmpc cannot drive or see: no robot, no goal, an occupancy grid."""
    if not env.robot_list:
        raise ScenarioError(f"robot: {path} has no robot for fpmpc to drive")
    block = env.config.get("robot")
    first = block[0] if isinstance(block, list) and block else block
    first = first if isinstance(first, dict) else {}
    generated = (first.get("distribution") or {}).get("name", "manual") != "manual"  # goals drawn too
    if env.robot.goal is None or not ("goal" in first or generated):
        # (ir-sim gives a robot without one a default goal of its own)
        raise ScenarioError(f"robot[0].goal: required key missing in {path} (fpmpc needs a goal)")
    if any(obj.shape == "map" for obj in env.objects):
        raise ScenarioError(f"world.obstacle_map: occupancy grids have no fpmpc equivalent (walls are "
                            f"capsules); remove it from {path}")
    if env.step_time > 0.1 + 1e-12:
        raise ScenarioError(f"world.step_time: fpmpc's control period is at most 0.1 s; {path} has "
                            f"{env.step_time:g} s")


def custom_block(env: Any) -> dict[str, Any]:
    """The ``custom: {fpmpc: ...}`` mapping of the world file (what ir-sim cannot express)."""
    custom = env.config.get("custom") or {}
    block = custom.get("fpmpc") if isinstance(custom, dict) else None
    return dict(block) if isinstance(block, dict) else {}


def robot_spec(obj: Any, width: float | None = None, depth: float | None = None,
               speed: float | None = None) -> RobotSpec:
    """fpmpc's robot for the ir-sim robot ``obj``: given sizes win, then a rectangle's own
    (``length`` along its heading is fpmpc's depth), then RobotSpec's 1.0 x 0.4 m; the speed is
    the smaller translational ``vel_max`` of an omnidirectional robot, else RobotSpec's."""
    default = RobotSpec()
    if obj.shape == "rectangle":
        width = obj.width if width is None else width
        depth = obj.length if depth is None else depth
    if speed is None and obj.kinematics in OMNI_KINEMATICS:
        speed = float(min(obj.vel_max[0, 0], obj.vel_max[1, 0]))
    return RobotSpec(width=float(default.width if width is None else width),
                     depth=float(default.depth if depth is None else depth),
                     speed=float(default.speed if speed is None else speed))


def final_goal(obj: Any) -> F:
    """The last of the robot's goals [m] (fpmpc drives to one goal)."""
    goals = list(obj._goal) if obj._goal else [obj.goal[:, 0]]
    return np.asarray(goals[-1], dtype=float).reshape(-1)[:2]


def others(env: Any, robot: Any) -> list[Any]:
    """Every object but ``robot`` that takes part in collisions, in ir-sim's order."""
    return [o for o in env.objects if o is not robot and not o.unobstructed and o.shape != "map"]


def is_wall(obj: Any) -> bool:
    return bool(obj.static) and obj.shape != "circle"


def covering_circle(obj: Any) -> tuple[F, float]:
    """Centre [m] and radius [m] of ``obj``: itself if a circle, else its covering circle."""
    if obj.shape == "circle":
        return np.asarray(obj.state[:2, 0], dtype=float), float(obj.radius)
    vertices = np.asarray(obj.vertices, dtype=float).T  # (N, 2)
    centre = np.asarray(obj.centroid, dtype=float).reshape(-1)[:2]
    return centre, float(np.max(np.linalg.norm(vertices - centre, axis=1)))


@dataclass(frozen=True, slots=True)
class WallPiece:
    """One wall capsule, as read: ends [m] and thickness [m]."""

    start: F
    end: F
    thickness: float


def wall_pieces(obj: Any) -> list[WallPiece]:
    """The wall capsules of a static non-circle ``obj`` (module docstring)."""
    if obj.shape == "rectangle" and min(obj.length, obj.width) <= WALL_MAX_THICKNESS:
        x, y, heading = (float(v) for v in obj.state[:3, 0])
        long_side, thickness = max(obj.length, obj.width), min(obj.length, obj.width)
        axis = heading if obj.length >= obj.width else heading + 0.5 * math.pi
        half = 0.5 * max(long_side - thickness, 0.0)
        d = np.array([math.cos(axis), math.sin(axis)]) * half
        centre = np.array([x, y])
        return [WallPiece(centre - d, centre + d, float(thickness))]
    v = np.asarray(obj.vertices, dtype=float).T  # (N, 2)
    closed = obj.shape != "linestring"
    ends = np.roll(v, -1, axis=0) if closed else v[1:]
    starts = v if closed else v[:-1]
    return [WallPiece(a, b, EDGE_THICKNESS) for a, b in zip(starts, ends, strict=True)
            if not np.allclose(a, b)]


def read_walls(objects: list[Any]) -> Walls:
    """fpmpc's walls for the static non-circle objects among ``objects``."""
    pieces = [p for o in objects if is_wall(o) for p in wall_pieces(o)]
    if not pieces:
        return Walls.empty()
    return Walls.from_arrays([p.start for p in pieces], [p.end for p in pieces],
                             [p.thickness for p in pieces])


def read_obstacles(objects: list[Any]) -> Obstacles:
    """fpmpc's circular obstacles, now, for the non-wall objects among ``objects``: positions [m],
    world-frame velocities [m/s], radii [m]."""
    circles = [o for o in objects if not is_wall(o)]
    if not circles:
        return Obstacles.from_arrays(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))
    shapes = [covering_circle(o) for o in circles]
    velocities = [np.zeros(2) if o.static else np.asarray(o.velocity_xy, dtype=float).reshape(-1)[:2]
                  for o in circles]
    return Obstacles.from_arrays([c for c, _ in shapes], velocities, [r for _, r in shapes])
