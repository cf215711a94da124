"""The reactive fuzzy potential method alone (the paper's reference [6], Suzuki & Takahashi).

FPM without the MPC: every control period it looks at the current pose only, with the obstacles
where they are now (no horizon, no prediction of the robot or of the obstacles), and

* the desired world direction of motion ``psi*`` is the maximiser of the integrated translational
  PMF (goal PMF and obstacle notches, :func:`fpmpc.method.pmf.translational_reference`);
* if ``psi*`` is not in the allowed arc nearest the goal (the complement of the prohibited ranges,
  the arc FPMPC would constrain its first step to), it is clamped to the nearer end of that arc;
  if every direction is prohibited the step reports ``INFEASIBLE`` with ``failed_stage="fpm"``;
* the desired attitude ``theta*`` is the minimiser of the integrated rotational PMF
  (:func:`fpmpc.method.rotation.rotational_reference`), on the half-turn branch nearest the current attitude.

Walls are seen as FPMPC sees them at its first pose: in the translational PMF, the part of each
wall within ``wall_view_distance`` as a standing capsule (:func:`fpmpc.method.walls.clip_to_disc`); in the
rotational PMF, each wall at its point nearest the robot, with half its thickness as the radius
(:func:`fpmpc.method.walls.nearest_points`).

The shared tracking law (:mod:`fpmpc.baselines.common`) turns the two angles into inputs. All PMF
parameters, the margin, the input limits and the control period are FPMPC's
(:class:`fpmpc.method.params.ControllerParams`), so the two differ only by the horizon and the QPs.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from fpmpc.baselines.common import failed, solved, tracking_inputs
from fpmpc.method.controller import Command, Observation
from fpmpc.method.params import ControllerParams
from fpmpc.method.pmf import (
    allowed_arcs,
    rotation_field,
    standing,
    translational_notches,
    translational_reference,
)
from fpmpc.method.rotation import rotational_reference
from fpmpc.method.translation import goal_bearings
from fpmpc.method.walls import clip_to_disc, nearest_points
from fpmpc.model.angles import Arc, angular_distance, nearest_arc, unwrap_near
from fpmpc.model.robot import RobotSpec

if TYPE_CHECKING:
    from fpmpc.scenarios.scenario import Scenario

F = NDArray[np.float64]

#: The stage named in ``Command.failed_stage`` when no direction of motion is allowed.
STAGE = "fpm"


@dataclass(frozen=True, slots=True)
class FpmDecision:
    """What FPM decided at one pose (world angles [rad])."""

    goal_bearing: float
    psi_ref: float  # maximiser of the integrated translational PMF
    allowed: Arc | None  # allowed arc nearest the goal; None when every direction is prohibited
    psi_star: float  # psi_ref clamped into ``allowed`` (nan when ``allowed`` is None)
    theta_star: float  # minimiser of the integrated rotational PMF, nearest the current attitude


def clamp_to_arc(angle: float, arc: Arc) -> float:
    """``angle`` if ``arc`` holds it, else the nearer end of ``arc`` (on the branch of ``angle``)."""
    if arc.contains(angle):
        return angle
    start, end = arc.start, arc.end
    nearer = start if angular_distance(angle, start) <= angular_distance(angle, end) else end
    return float(unwrap_near(nearer, angle))


class FPM:
    """Reactive FPM controller for the constant-speed rectangular robot."""

    def __init__(self, robot: RobotSpec | None = None, params: ControllerParams | None = None) -> None:
        self.robot = robot or RobotSpec()
        self.params = params or ControllerParams()

    def reset(self) -> None:
        """Nothing to forget: FPM keeps no state between periods."""

    def decide(self, obs: Observation) -> FpmDecision:
        """The desired direction of motion and attitude at the current pose."""
        p, rb, ob, walls = self.params, self.robot, obs.obstacles, obs.walls
        pose = obs.state[None, :]
        centres = ob.positions[None]  # (1, J, 2): the obstacles where they are now
        starts, ends, radii = centres, centres, ob.radii
        fixed = standing(ob.velocities, p.static_speed)
        near = centres
        if walls.count:  # the walls join the obstacles as standing capsules
            w_s, w_e = clip_to_disc(walls.starts, walls.ends, pose[:, :2], p.wall_view_distance)
            starts, ends = np.concatenate([centres, w_s], axis=1), np.concatenate([centres, w_e], axis=1)
            radii = np.concatenate([ob.radii, walls.radii])
            fixed = np.concatenate([fixed, np.ones(walls.count, dtype=bool)])
            near = np.concatenate([centres, nearest_points(pose, walls.starts, walls.ends)], axis=1)
        goal_bearing = goal_bearings(pose, obs.goal, rb.speed * p.control_period)
        notches = translational_notches(pose, starts, ends, radii, rb.capsule_half_length,
                                        rb.capsule_radius, p.margin, p.trans_influence,
                                        p.prohibit_distance, fixed=fixed)
        psi_ref = float(translational_reference(goal_bearing, notches, p.trans_goal_opposite)[0])
        allowed = nearest_arc(allowed_arcs(notches)[0], float(goal_bearing[0]))
        psi_star = clamp_to_arc(psi_ref, allowed) if allowed is not None else float("nan")
        rf = rotation_field(pose, near, radii, goal_bearing, rb.capsule_radius, p.rot_influence)
        theta_star = float(rotational_reference(rf.bearings, rf.depth, rf.goal_bearing, p.rot_goal_grade,
                                                obs.state[2:3])[0])
        return FpmDecision(float(goal_bearing[0]), psi_ref, allowed, psi_star, theta_star)

    def step(self, obs: Observation) -> Command:
        """Inputs for the next control period (``INFEASIBLE`` when every direction is prohibited)."""
        t0 = time.perf_counter()
        p, x = self.params, obs.state
        d = self.decide(obs)
        if d.allowed is None:
            return failed(x, STAGE, self.robot.speed, time.perf_counter() - t0)
        omega_r, omega_t = tracking_inputs(x, d.psi_star, d.theta_star, p.control_period,
                                           p.omega_r_max, p.omega_t_max)
        return solved(x, omega_r, omega_t, self.robot.speed, time.perf_counter() - t0)


def make(scenario: Scenario) -> FPM:
    """A fresh FPM controller with the scenario's robot and controller parameters."""
    return FPM(scenario.robot, scenario.controller)
