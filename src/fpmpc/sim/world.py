"""The obstacles of a run with reactive pedestrians: a crowd simulation stepped with the robot.

A scenario whose obstacles all follow fixed motions needs no state: :class:`fpmpc.sim.motion.ObstacleMotion`
answers where they are at any time. Once one obstacle is reactive (:mod:`fpmpc.sim.reactive`) the
future depends on the run, so each run owns a :class:`ReactiveWorld`: at the start of every control
period ``[t, t + dt]`` the simulator calls :meth:`ReactiveWorld.advance` with the robot's true state
and velocity at ``t``, and the world moves every reactive pedestrian to ``t + dt``:

1. arrivals and departures at goals (:class:`fpmpc.sim.reactive.GoalTracker`) and the preferred
   velocities;
2. the ORCA pedestrians' new velocities, from the state of everything at ``t``
   (:mod:`fpmpc.sim.orca_crowd`); they walk at them over the period;
3. the social-force pedestrians, integrated over the period in steps of at most
   ``social_force.time_step`` (:mod:`fpmpc.sim.social_force`), the others moving at their velocity.

Fixed-motion obstacles keep their exact motion. Between two period starts a reactive pedestrian is
on the straight line between its positions there, at the constant velocity of that segment, so
positions and velocities are consistent for the collision checks and the sensing (which may look a
latency back). :meth:`ReactiveWorld.log` is the record the viewers draw: every obstacle's position
and velocity at every period start (2 x J x 16 bytes per period).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.errors import ParameterError
from fpmpc.sim.fields import time_array
from fpmpc.sim.motion import ObstacleMotion
from fpmpc.sim.orca_crowd import OrcaCrowd
from fpmpc.sim.reactive import GoalTracker, ReactiveMotion, ReactiveSettings
from fpmpc.sim.social_force import accelerations, cap_speed

if TYPE_CHECKING:
    from fpmpc.scenarios.scenario import Scenario

F = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class ObstacleLog:
    """Where the obstacles really were in a run: at each period start ``times`` (N,) [s], the
    ``positions`` (N, J, 2) [m] and the ``velocities`` (N, J, 2) [m/s] of the segment that follows."""

    times: F
    positions: F
    velocities: F

    def positions_at(self, t: ArrayLike) -> F:
        """Centres at time(s) ``t`` [s] (on the segments; before 0 as at 0): (J, 2) or (M, J, 2)."""
        tt = np.maximum(np.asarray(t, dtype=float), 0.0)
        k = np.clip(np.searchsorted(self.times, tt, side="right") - 1, 0, len(self.times) - 1)
        return self.positions[k] + self.velocities[k] * (tt - self.times[k])[..., None, None]

    def velocities_at(self, t: ArrayLike) -> F:
        """Velocities at time(s) ``t`` [s]: (J, 2) or (M, J, 2)."""
        tt = np.maximum(np.asarray(t, dtype=float), 0.0)
        k = np.clip(np.searchsorted(self.times, tt, side="right") - 1, 0, len(self.times) - 1)
        return self.velocities[k]


class ReactiveWorld:
    """The true obstacles of one run of ``scenario`` (which has reactive obstacles), stepped by
    :meth:`advance` every control period ``dt`` [s]."""

    def __init__(self, scenario: Scenario, dt: float) -> None:
        motion = scenario.true_motion
        settings: ReactiveSettings = scenario.reactive
        ms = motion.motions
        self._dt = float(dt)
        self._j = len(ms)
        self._orca = np.array([j for j, m in enumerate(ms)
                               if isinstance(m, ReactiveMotion) and m.kind == "orca"], dtype=int)
        self._sf = np.array([j for j, m in enumerate(ms)
                             if isinstance(m, ReactiveMotion) and m.kind == "social_force"], dtype=int)
        self._reactive = np.concatenate([self._orca, self._sf])
        self._fixed = np.array([j for j, m in enumerate(ms) if not isinstance(m, ReactiveMotion)], dtype=int)
        self._fixed_motion = ObstacleMotion([ms[j] for j in self._fixed])
        reactive = [ms[j] for j in self._reactive]
        self._tracker = GoalTracker(reactive, settings.crowd)  # type: ignore[arg-type]
        self._sees = np.array([m.sees_robot for m in reactive], dtype=bool)  # type: ignore[union-attr]
        self._radii = np.asarray(scenario.obstacles.radii, dtype=float)
        self._robot = scenario.robot
        self._sfp = settings.social_force
        self._sf_arguments = self._sfp.arguments()
        walls = scenario.walls
        self._walls = (np.asarray(walls.starts, float).reshape(-1, 2),
                       np.asarray(walls.ends, float).reshape(-1, 2),
                       np.asarray(walls.radii, float).reshape(-1))
        start_p, start_v = motion.at_start()
        n_orca = self._orca.size
        self._orca_crowd = None
        if n_orca:
            others = np.setdiff1d(np.arange(self._j), self._orca)
            self._orca_others = others
            self._orca_crowd = OrcaCrowd(
                self._radii[self._orca], self._tracker.speeds[:n_orca], self._sees[:n_orca],
                self._radii[others], math.hypot(self._robot.half_width, self._robot.half_depth), walls,
                self._dt, start_p[self._orca[0]], settings.orca)
        self._sf_velocity = start_v[self._sf].copy()  # the social-force model's own velocity state
        self._sf_limit = self._tracker.speeds[n_orca:] * self._sfp.max_speed_factor
        self._exclude = self._sf[:, None] == np.arange(self._j)[None, :]
        cap = max(16, math.ceil(scenario.duration / self._dt) + 2)
        self._times = np.zeros(cap)
        self._pos = np.zeros((cap, self._j, 2))
        self._vel = np.zeros((cap, self._j, 2))
        self._pos[0], self._vel[0] = start_p, start_v
        self._n = 1

    @property
    def count(self) -> int:
        """Number of obstacles ``J`` (fixed and reactive)."""
        return self._j

    @property
    def time(self) -> float:
        """The latest period start the world has reached [s]."""
        return float(self._times[self._n - 1])

    def _grow(self) -> None:
        cap = 2 * self._times.shape[0]
        for name in ("_times", "_pos", "_vel"):
            old = getattr(self, name)
            new = np.zeros((cap, *old.shape[1:]))
            new[: self._n] = old[: self._n]
            setattr(self, name, new)

    def _fixed_at(self, t: float | F) -> tuple[F, F]:
        return self._fixed_motion.positions(t), self._fixed_motion.velocities(t)

    def advance(self, t: float, robot_state: F, robot_velocity: F) -> None:
        """Move every obstacle from ``t`` (the latest period start) to ``t + dt``, the robot at its
        true ``robot_state`` [X, Y, theta_r, theta_t] and ``robot_velocity`` (2,) [m/s] at ``t``."""
        if abs(t - self.time) > 1e-9:
            raise ParameterError(f"world.advance: expected t = {self.time!r} s (the latest period start), "
                                 f"got {t!r}")
        dt, k = self._dt, self._n - 1
        pos, vel = self._pos[k].copy(), self._vel[k].copy()
        if self._fixed.size:
            pos[self._fixed], vel[self._fixed] = self._fixed_at(t)
        walking = pos[self._reactive]
        self._tracker.update(t, walking)
        preferred = self._tracker.preferred(walking, dt)
        n_orca = self._orca.size
        new_vel = vel.copy()
        if self._orca_crowd is not None:
            others = self._orca_others
            new_vel[self._orca] = self._orca_crowd.velocities(
                pos[self._orca], vel[self._orca], preferred[:n_orca], pos[others], vel[others],
                np.asarray(robot_state[:2], float), np.asarray(robot_velocity, float))
        end = pos + new_vel * dt
        if self._fixed.size:
            end[self._fixed] = self._fixed_motion.positions(t + dt)
        if self._sf.size:
            end[self._sf] = self._social_force(t, pos, new_vel, preferred[n_orca:], robot_state,
                                               robot_velocity)
        seg = (end - pos) / dt
        if self._fixed.size:
            seg[self._fixed] = vel[self._fixed]  # fixed motions report their own velocity
        self._vel[k] = seg
        if self._n == self._times.shape[0]:
            self._grow()
        self._times[self._n] = t + dt
        self._pos[self._n] = end
        self._vel[self._n] = seg  # until the next advance: carry on at the last velocity
        if self._fixed.size:
            self._vel[self._n][self._fixed] = self._fixed_motion.velocities(t + dt)
        self._n += 1

    def _social_force(self, t: float, pos: F, vel: F, desired: F, robot_state: F,
                      robot_velocity: F) -> F:
        """The social-force pedestrians' positions at ``t + dt``, integrated in sub-steps."""
        p = self._sfp
        n = max(1, math.ceil(self._dt / p.time_step - 1e-9))
        h = self._dt / n
        sources, source_v = pos.copy(), vel.copy()
        x = pos[self._sf].copy()
        v = self._sf_velocity
        robot = np.array(robot_state, dtype=float)
        robot_v = np.asarray(robot_velocity, float)
        sees = self._sees[self._orca.size:]
        for i in range(n):
            sources[self._sf], source_v[self._sf] = x, v
            a = accelerations(x, v, desired, sources, source_v, self._exclude, *self._walls, robot, sees,
                              self._robot.half_depth, self._robot.half_width, self._sf_arguments)
            v = cap_speed(v + h * a, self._sf_limit)
            x = x + h * v
            sources = sources + h * source_v  # the others walk on at their velocities
            robot[:2] = np.asarray(robot_state[:2], float) + (i + 1) * h * robot_v
        self._sf_velocity = v
        return x

    def positions(self, t: ArrayLike) -> F:
        """Centres at time(s) ``t`` [s] up to the latest period start (and beyond, at the latest
        velocities): (J, 2) for a float, (M, J, 2) for M times [m]."""
        tt = time_array(t)
        out = self.log().positions_at(tt)
        if self._fixed.size:
            out[..., self._fixed, :] = self._fixed_motion.positions(tt)
        return out

    def velocities(self, t: ArrayLike) -> F:
        """Velocities at time(s) ``t`` [s] (right-continuous at period starts): (J, 2) or (M, J, 2)."""
        tt = time_array(t)
        out = self.log().velocities_at(tt)
        if self._fixed.size:
            out[..., self._fixed, :] = self._fixed_motion.velocities(tt)
        return out

    def log(self) -> ObstacleLog:
        """The record so far (views of the world's arrays; copy to keep)."""
        return ObstacleLog(self._times[: self._n], self._pos[: self._n], self._vel[: self._n])
