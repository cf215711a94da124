"""ORCA pedestrians: the new velocities of reactive obstacles of ``type: orca``, from RVO2 (``pyrvo``).

Every step, an RVO2 simulator holds

* each ORCA pedestrian as an agent with its radius, its preferred speed as the largest speed, its
  current velocity and its preferred velocity (towards its goal, :class:`fpmpc.sim.reactive.GoalTracker`);
* each other obstacle (fixed-motion ones and social-force pedestrians) as an agent at its true
  position and velocity that does not plan (no neighbours): the pedestrians avoid it;
* for the pedestrians that see the robot, the robot as such an agent: its smallest covering disc
  (radius the rectangle's half-diagonal, centred on the robot), at its true position and velocity;
* the walls as RVO2's static obstacles, each capsule as the rectangle covering it.

The pedestrians' new velocities are read and the world integrates them (RVO2's own position update is
overwritten at the next step). ORCA is reciprocal: each pedestrian takes half the avoidance of
another agent on itself, the robot included, assuming that the robot does its half (as in CrowdNav).
Pedestrians that do not see the robot are solved in a second simulator without the robot's agent.
Positions are passed relative to a fixed origin, the first pedestrian's start, since RVO2 computes
in single precision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fpmpc.errors import ParameterError
from fpmpc.model.geometry import capsule_rectangles
from fpmpc.model.obstacles import Walls

F = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class OrcaParams:
    """RVO2 settings of the ORCA pedestrians (scenario key ``reactive.orca``; CrowdNav's values)."""

    neighbor_dist: float = 10.0  # [m] other agents farther than this are ignored
    max_neighbors: int = 10  # [-] at most this many nearest agents constrain a pedestrian
    time_horizon: float = 5.0  # [s] a velocity must be collision-free this long against agents ...
    time_horizon_obst: float = 5.0  # [s] ... and against the walls

    def __post_init__(self) -> None:
        for name in ("neighbor_dist", "time_horizon", "time_horizon_obst"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v > 0.0):
                raise ParameterError(f"reactive.orca.{name}: must be a number > 0, got {v!r}")
        n = self.max_neighbors
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 1000:
            raise ParameterError(f"reactive.orca.max_neighbors: must be an integer in [1, 1000], got {n!r}")


class OrcaCrowd:
    """New velocities of ``K`` ORCA pedestrians among ``B`` other bodies, the robot and walls."""

    def __init__(self, radii: F, speeds: F, sees_robot: NDArray[np.bool_], body_radii: F,
                 robot_radius: float, walls: Walls, time_step: float, origin: F,
                 params: OrcaParams | None = None) -> None:
        try:
            from pyrvo import RVOSimulator
        except ImportError as exc:  # pragma: no cover - pyrvo is a dependency
            raise ParameterError("motion.type: orca needs the pyrvo package (pip install pyrvo)") from exc
        p = params or OrcaParams()
        self._k, self._b = len(radii), len(body_radii)
        self._origin = np.asarray(origin, dtype=float)
        self._seeing = np.flatnonzero(sees_robot)
        self._blind = np.flatnonzero(~np.asarray(sees_robot, dtype=bool))
        polygons = capsule_rectangles(walls.starts, walls.ends, walls.radii, self._origin)

        def build(with_robot: bool) -> RVOSimulator:
            sim = RVOSimulator(time_step, p.neighbor_dist, p.max_neighbors, p.time_horizon,
                               p.time_horizon_obst, 0.3, 1.0)
            for r, v in zip(radii, speeds, strict=True):
                sim.add_agent((0.0, 0.0), p.neighbor_dist, p.max_neighbors, p.time_horizon,
                              p.time_horizon_obst, float(r), float(v), (0.0, 0.0))
            for r in [*body_radii, *([robot_radius] if with_robot else [])]:
                sim.add_agent((0.0, 0.0), 0.0, 0, p.time_horizon, p.time_horizon_obst, float(r), 0.0,
                              (0.0, 0.0))
            for polygon in polygons:
                sim.add_obstacle(polygon)
            if polygons:
                sim.process_obstacles()
            return sim

        self._sims = []  # (simulator, pedestrian indices it decides, holds the robot)
        if self._seeing.size:
            self._sims.append((build(True), self._seeing, True))
        if self._blind.size:
            self._sims.append((build(False), self._blind, False))

    def velocities(self, positions: F, velocities: F, preferred: F, body_positions: F,
                   body_velocities: F, robot_position: F, robot_velocity: F) -> F:
        """The pedestrians' new velocities (K, 2) [m/s] from the state of everything now."""
        out = np.zeros((self._k, 2))
        k, b = self._k, self._b
        pos = (positions - self._origin).tolist()
        vel, pref = velocities.tolist(), preferred.tolist()
        body_pos, body_vel = (body_positions - self._origin).tolist(), body_velocities.tolist()
        robot_pos, robot_vel = (robot_position - self._origin).tolist(), robot_velocity.tolist()
        for sim, decides, with_robot in self._sims:
            set_position, set_velocity = sim.set_agent_position, sim.set_agent_velocity
            set_pref = sim.set_agent_pref_velocity
            for i in range(k):
                set_position(i, pos[i])
                set_velocity(i, vel[i])
                set_pref(i, pref[i])
            for j in range(b):
                set_position(k + j, body_pos[j])
                set_velocity(k + j, body_vel[j])
            if with_robot:
                set_position(k + b, robot_pos)
                set_velocity(k + b, robot_vel)
            sim.do_step()
            get = sim.get_agent_velocity
            for i in decides.tolist():
                v = get(i)
                out[i, 0], out[i, 1] = v.x, v.y
        return out
