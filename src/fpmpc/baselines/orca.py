"""ORCA (optimal reciprocal collision avoidance, RVO2 through ``pyrvo``) driving the FPMPC robot.

Every control period an RVO2 simulator with time step = the control period holds

* the robot, as an agent at its centre with the radius of its circumscribed disc (half-diagonal of
  the rectangle plus the controller's margin), maximum speed ``v_c``, current velocity ``v_c`` along
  its direction of motion, and preferred velocity ``v_c`` towards the goal;
* each obstacle, as an agent at its current centre with its radius, whose velocity and preferred
  velocity are both its current velocity. Obstacle agents have no neighbours (``neighbor_dist = 0``,
  ``max_neighbors = 0``), so RVO2 leaves their velocity alone; besides, only the robot's new
  velocity is read and every obstacle is put back where it is observed before each solve. Positions
are given relative to the robot's centre, since RVO2 computes in single precision.

ORCA shares the avoidance of each pair equally between the two agents: the half-plane it gives the
robot passes through ``v + u/2``, where ``u`` is the smallest change of the relative velocity that
leaves the velocity obstacle. The obstacles here never react, so plain ORCA would take only half
the necessary change. To give the robot the whole responsibility, the solve is repeated from the
velocity it returned (RVO2 linearises at the agent's stored velocity): the fixed point ``v*`` lies on
its own half-plane, i.e. ``u(v*) = 0``, which is the boundary of the full (non-reciprocal) velocity
obstacle. ``RESPONSIBILITY_ITERATIONS`` caps the repetitions (with one active constraint the
remaining change halves at each one); ``full_responsibility=False`` gives plain ORCA.

Walls are RVO2's static obstacles: each wall capsule as the rectangle that covers it (its segment
lengthened by half its thickness at both ends, and as wide as the wall), in the same robot-centred
frame, so the simulator is built anew in every period that has walls (RVO2 cannot move an
obstacle). RVO2 gives the robot the whole responsibility for them (static obstacles do not take
part in the sharing), within ``TIME_HORIZON_OBST``.

The desired direction of motion ``psi*`` is the direction of the robot's new velocity (kept at the
current direction when that velocity is nearly zero); the desired attitude faces it,
``theta* = psi*`` modulo a half-turn, on the branch nearest the current attitude. The shared
tracking law (:mod:`fpmpc.baselines.common`) turns them into inputs. The robot cannot slow down: it
moves at ``v_c`` along ``psi*`` whatever speed ORCA asked for (see ``docs/baselines.md``).
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray
from pyrvo import RVOSimulator, Vector2

from fpmpc.baselines.common import half_turn_near, solved, tracking_inputs
from fpmpc.method.controller import Command, Observation
from fpmpc.method.params import ControllerParams
from fpmpc.model.geometry import capsule_rectangles
from fpmpc.model.robot import RobotSpec

if TYPE_CHECKING:
    from fpmpc.scenarios.scenario import Scenario

F = NDArray[np.float64]

#: [m] obstacles whose centres are farther than this from the robot's are ignored.
NEIGHBOR_DIST = 10.0
#: [-] at most this many nearest obstacles constrain the robot's velocity.
MAX_NEIGHBORS = 20
#: [s] the robot's velocity must be collision-free for this long against every obstacle agent.
TIME_HORIZON = 3.0
#: [s] the same for RVO2's static polygon obstacles (the walls).
TIME_HORIZON_OBST = 3.0
#: [-] at most this many ORCA solves per period to take the whole avoidance responsibility.
RESPONSIBILITY_ITERATIONS = 50
#: [m/s] the repetitions stop when the robot's new velocity changes by less than this.
RESPONSIBILITY_TOLERANCE = 1e-4
#: [-] a new velocity slower than this fraction of v_c has no usable direction: keep the current one.
MIN_SPEED_FRACTION = 1e-3


def _xy(v: Vector2) -> F:
    return np.array([v.x, v.y], dtype=float)


wall_polygons = capsule_rectangles  # the walls as RVO2 polygons (fpmpc.model.geometry)


class ORCA:
    """ORCA controller for the constant-speed rectangular robot."""

    def __init__(
        self,
        robot: RobotSpec | None = None,
        params: ControllerParams | None = None,
        full_responsibility: bool = True,
    ) -> None:
        self.robot = robot or RobotSpec()
        self.params = params or ControllerParams()
        self.full_responsibility = full_responsibility
        #: [m] radius of the robot's agent: the rectangle's circumscribed disc plus the margin.
        self.radius = math.hypot(self.robot.half_width, self.robot.half_depth) + self.params.margin
        self.iterations = 0  # ORCA solves used in the last step
        self.reset()

    def reset(self) -> None:
        """Drop the RVO2 simulator; the next step builds a new one."""
        self._sim: RVOSimulator | None = None
        self._count = -1
        self._walled = False  # the simulator holds wall polygons

    def _simulator(self, count: int, polygons: list[list[tuple[float, float]]]) -> RVOSimulator:
        """The RVO2 simulator with the robot (agent 0), ``count`` obstacle agents and the wall
        ``polygons`` (kept from period to period only while there are none)."""
        if self._sim is None or self._count != count or polygons or self._walled:
            v = self.robot.speed
            sim = RVOSimulator(self.params.control_period, NEIGHBOR_DIST, MAX_NEIGHBORS, TIME_HORIZON,
                               TIME_HORIZON_OBST, self.radius, v, Vector2(0.0, 0.0))
            sim.add_agent((0.0, 0.0), NEIGHBOR_DIST, MAX_NEIGHBORS, TIME_HORIZON, TIME_HORIZON_OBST,
                          self.radius, v, (0.0, 0.0))
            for _ in range(count):
                sim.add_agent((0.0, 0.0), 0.0, 0, TIME_HORIZON, TIME_HORIZON_OBST, 0.0, 0.0, (0.0, 0.0))
            for polygon in polygons:
                sim.add_obstacle(polygon)
            if polygons:
                sim.process_obstacles()
            self._sim, self._count, self._walled = sim, count, bool(polygons)
        return self._sim

    def velocity(self, obs: Observation) -> F:
        """The robot's new ORCA velocity [m/s] (world frame)."""
        x, ob, v, walls = obs.state, obs.obstacles, self.robot.speed, obs.walls
        sim = self._simulator(ob.count, wall_polygons(walls.starts, walls.ends, walls.radii, x[:2]))
        # RVO2 computes in single precision: work in a frame centred on the robot.
        rel = [(float(p[0]), float(p[1])) for p in ob.positions - x[:2]]
        psi = float(x[2] + x[3])
        to_goal = obs.goal - x[:2]
        dist = float(np.hypot(*to_goal))
        pref = (0.0, 0.0) if dist == 0.0 else (v * to_goal[0] / dist, v * to_goal[1] / dist)
        current = (v * math.cos(psi), v * math.sin(psi))
        for j in range(ob.count):
            vel = (float(ob.velocities[j, 0]), float(ob.velocities[j, 1]))
            sim.set_agent_radius(j + 1, float(ob.radii[j]))
            sim.set_agent_max_speed(j + 1, float(np.hypot(*vel)) * (1.0 + 1e-6))
            sim.set_agent_pref_velocity(j + 1, vel)
        sim.set_agent_pref_velocity(0, pref)
        n_iter = RESPONSIBILITY_ITERATIONS if self.full_responsibility else 1
        new = np.array(current)
        for i in range(n_iter):
            sim.set_agent_position(0, (0.0, 0.0))
            sim.set_agent_velocity(0, (float(new[0]), float(new[1])))
            for j in range(ob.count):
                sim.set_agent_position(j + 1, rel[j])
                sim.set_agent_velocity(j + 1, (float(ob.velocities[j, 0]), float(ob.velocities[j, 1])))
            sim.do_step()
            prev, new = new, _xy(sim.get_agent_velocity(0))
            self.iterations = i + 1
            if float(np.hypot(*(new - prev))) < RESPONSIBILITY_TOLERANCE:  # a fixed point
                break
        return new

    def step(self, obs: Observation) -> Command:
        """Inputs for the next control period."""
        t0 = time.perf_counter()
        p, x = self.params, obs.state
        vel = self.velocity(obs)
        psi = float(x[2] + x[3])
        if float(np.hypot(*vel)) < MIN_SPEED_FRACTION * self.robot.speed:
            psi_star = psi
        else:
            psi_star = math.atan2(float(vel[1]), float(vel[0]))
        theta_star = half_turn_near(psi_star, float(x[2]))
        omega_r, omega_t = tracking_inputs(x, psi_star, theta_star, p.control_period,
                                           p.omega_r_max, p.omega_t_max)
        return solved(x, omega_r, omega_t, self.robot.speed, time.perf_counter() - t0)


def make(scenario: Scenario) -> ORCA:
    """A fresh ORCA controller with the scenario's robot and controller parameters."""
    return ORCA(scenario.robot, scenario.controller)
