"""FPMPC: the fuzzy potential model predictive controller, one class for both obstacle models.

One control period (section III-C and IV):

1. predict the poses ``P_0..P_N`` from the measured state with the previous period's input
   sequences (on the ``Ts`` grid; with a control period shorter than ``Ts`` the shifted sequence
   sampled on the new grid is the same sequence);
2. rotation: rotational PMFs and free attitude arcs at each predicted pose give ``theta_r_ref`` and
   the bounds (12); the rotation QP gives ``omega_r*``;
3. re-predict the poses with ``omega_r*`` and the previous ``omega_t`` ("updating only the
   orientation");
4. translation: translational PMFs at each pose give the references (14)-(15); the prohibited
   ranges give the allowed arc nearest the goal, bounds (18); the translation QP gives ``omega_t*``;
5. apply the first inputs for one control period.

The obstacle model (``current`` or ``swept``) decides where each obstacle is at each predictive step;
nothing else differs between conventional FPMPC and the proposed method.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.angles import FULL_CIRCLE, Arc, chain_bounds, channel, intersection, nearest_arc, unwrap_near
from fpmpc.errors import ObservationError, ParameterError
from fpmpc.obstacles import OBSTACLE_MODELS, ObstacleModel, Obstacles
from fpmpc.params import ControllerParams
from fpmpc.pmf import (
    allowed_arcs,
    attitude_free_arcs_all,
    goal_bearings,
    prohibited_ranges,
    rotation_field,
    rotational_reference,
    translational_notches,
    translational_reference,
)
from fpmpc.qp import HorizonQP, HorizonWeights, SolveResult, SolveStatus
from fpmpc.robot import RobotSpec, body_velocity, rollout

F = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Observation:
    """What the controller sees at the start of a control period (world frame)."""

    state: F  # [m, m, rad, rad] (4,) X, Y, theta_r, theta_t
    goal: F  # [m] (2,)
    obstacles: Obstacles

    @staticmethod
    def build(state: ArrayLike, goal: ArrayLike, obstacles: Obstacles) -> Observation:
        s = np.array(state, dtype=float).reshape(-1)
        g = np.array(goal, dtype=float).reshape(-1)
        if s.shape != (4,):
            raise ObservationError(f"observation.state: expected 4 values, got shape {s.shape}")
        if g.shape != (2,):
            raise ObservationError(f"observation.goal: expected 2 values, got shape {g.shape}")
        if not np.all(np.isfinite(s)):
            raise ObservationError("observation.state: must be finite numbers")
        if not np.all(np.isfinite(g)):
            raise ObservationError("observation.goal: must be finite numbers")
        return Observation(s, g, obstacles)


@dataclass(frozen=True, slots=True)
class Diagnostics:
    """Everything one control period computed, for figures and debugging."""

    predicted: F  # (N+1, 4) poses after both QPs
    theta_r_ref: F  # [rad] (N,) rotational references for steps 1..N
    theta_r_bounds: F  # [rad] (N, 2) attitude bounds (12)
    psi_ref: F  # [rad] (N,) translational references (world direction) for steps 1..N
    psi_bounds: F  # [rad] (N, 2) allowed world directions (18) for steps 1..N
    prohibited: list[list[tuple[float, float]]]  # [rad] prohibited ranges at poses 0..N
    obstacle_segments: tuple[F, F]  # [m] (N+1, J, 2) start and end of each obstacle model
    rotation: SolveResult
    translation: SolveResult | None


@dataclass(frozen=True, slots=True)
class Command:
    """The controller's output for one control period."""

    omega_r: float  # [rad/s]
    omega_t: float  # [rad/s]
    u_x: float  # [m/s] body-frame velocity at the start of the period
    u_y: float  # [m/s]
    status: SolveStatus  # SOLVED when both QPs were solved
    failed_stage: str | None  # "rotation" or "translation" when status is not SOLVED
    solve_time: float  # [s] both QP solvers' own time
    qp_time: float = 0.0  # [s] wall time of both QP solver calls from Python
    diagnostics: Diagnostics | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        return self.status is SolveStatus.SOLVED


class Controller(Protocol):
    """Anything with the one verb of the closed loop."""

    def step(self, obs: Observation) -> Command: ...


class FPMPC:
    """The FPMPC controller; ``model`` is ``"swept"`` (proposed) or ``"current"`` (conventional)."""

    def __init__(
        self,
        robot: RobotSpec | None = None,
        params: ControllerParams | None = None,
        model: str | ObstacleModel = "swept",
    ) -> None:
        self.robot = robot or RobotSpec()
        self.params = params or ControllerParams()
        if isinstance(model, str):
            if model not in OBSTACLE_MODELS:
                raise ParameterError(
                    f"model: unknown obstacle model {model!r}; use one of {sorted(OBSTACLE_MODELS)}"
                )
            model = OBSTACLE_MODELS[model]
        self.model = model
        p = self.params
        n, ts = p.steps, p.step_time
        self._times = ts * np.arange(n + 1)
        self._rot_qp = HorizonQP(n, ts, HorizonWeights(p.S_r, p.Q_r, p.R_r, p.P_r), p.omega_r_max,
                                 tolerance=p.qp_tolerance, iter_limit=p.qp_iter_limit,
                                 accel_max=p.alpha_r_max, period=p.control_period)
        self._trans_qp = HorizonQP(n, ts, HorizonWeights(p.S_t, p.Q_t, p.R_t, p.P_t), p.omega_t_max,
                                   tolerance=p.qp_tolerance, iter_limit=p.qp_iter_limit,
                                   accel_max=p.alpha_t_max, period=p.control_period)
        self.reset()

    def reset(self) -> None:
        """Forget the previous input sequences (start of a new run)."""
        n = self.params.steps
        self._omega_r = np.zeros(n)
        self._omega_t = np.zeros(n)
        self._last = np.zeros(2)

    def step(self, obs: Observation) -> Command:
        """Compute the inputs for the next control period."""
        p, x0 = self.params, obs.state
        segments = self.model.segments(obs.obstacles, self._times)

        # 1-2. rotation at the poses predicted with the previous inputs
        pred, theta_ref, theta_bounds, rot = self._rotation(obs, segments)
        if not rot.ok:
            nan = np.full(p.steps, np.nan)
            diag = Diagnostics(pred, theta_ref, theta_bounds, nan, np.stack([nan, nan], axis=1),
                               [], segments, rot, None)
            return self._failure(x0, rot.status, "rotation", rot.solve_time, diag, rot.call_time)

        # 3-4. translation at the poses re-predicted with the new attitude inputs
        pred, psi_ref, psi_bounds, prohibited, trans = self._translation(obs, segments, rot.omega)
        diag = Diagnostics(pred, theta_ref, theta_bounds, psi_ref, psi_bounds,
                           prohibited,
                           segments, rot, trans)
        solve_time = rot.solve_time + trans.solve_time
        qp_time = rot.call_time + trans.call_time
        if not trans.ok:
            return self._failure(x0, trans.status, "translation", solve_time, diag, qp_time)

        # 5. keep the sequences for the next period and apply the first inputs
        self._omega_r, self._omega_t = rot.omega, trans.omega
        self._last = np.array([rot.omega[0], trans.omega[0]])
        ux, uy = body_velocity(x0[3], self.robot.speed)
        return Command(float(rot.omega[0]), float(trans.omega[0]), float(ux), float(uy),
                       SolveStatus.SOLVED, None, solve_time, qp_time, diag)

    def _rotation(self, obs: Observation, segments: tuple[F, F]) -> tuple[F, F, F, SolveResult]:
        """Rotational PMFs, attitude bounds (12) and the rotation QP (7)-(12)."""
        p, rb, ob = self.params, self.robot, obs.obstacles
        pred = rollout(obs.state, self._omega_r, self._omega_t, rb.speed, p.step_time)
        goal_bearing = goal_bearings(pred, obs.goal, rb.speed * p.step_time)
        rf = rotation_field(pred[1:], segments[0][1:], ob.radii, goal_bearing[1:],
                            rb.capsule_radius, p.rot_influence)
        theta_pred = pred[1:, 2]
        theta_ref = rotational_reference(rf, p.rot_goal_grade, theta_pred)
        # A later pose at which every attitude touches an obstacle leaves that step's attitude
        # unbounded: it was predicted with last period's inputs, and the translation constraints
        # are what keep the robot away from it. At the first step it is imminent contact, and the
        # empty bounds make the rotation QP report infeasible.
        free = [arcs or ([] if i == 0 else [FULL_CIRCLE]) for i, arcs in enumerate(
            attitude_free_arcs_all(rf, ob.radii, rb.capsule_half_length, rb.capsule_radius,
                                   p.margin))]
        bounds = chain_bounds(channel(free, theta_pred, after_break=FULL_CIRCLE), theta_pred)
        rot = self._rot_qp.solve(obs.state[2], theta_ref, bounds[:, 0], bounds[:, 1], self._last[0])
        return pred, theta_ref, bounds, rot

    def _translation(
        self, obs: Observation, segments: tuple[F, F], omega_r: F
    ) -> tuple[F, F, F, list[list[tuple[float, float]]], SolveResult]:
        """Translational PMFs, prohibited ranges, direction bounds (18) and the QP (13)-(18)."""
        p, rb, ob = self.params, self.robot, obs.obstacles
        pred = rollout(obs.state, omega_r, self._omega_t, rb.speed, p.step_time)
        notches = translational_notches(pred, *segments, ob.radii, rb.capsule_half_length,
                                        rb.capsule_radius, p.margin, p.trans_influence,
                                        p.prohibit_distance)
        goal_bearing = goal_bearings(pred, obs.goal, rb.speed * p.step_time)
        psi_pred = pred[:, 2] + pred[:, 3]
        psi_ref = unwrap_near(translational_reference(goal_bearing[1:], notches.select(slice(1, None)),
                                                      p.trans_goal_opposite), psi_pred[1:])
        allowed = allowed_arcs(notches)
        # psi_1 can reach theta_r_1 + theta_t_0 +- Ts omega_t_max (theta_r_1 is fixed by now)
        reach = (pred[1, 2] + obs.state[3], p.step_time * p.omega_t_max)
        psi_bounds = self._direction_bounds(allowed, goal_bearing, psi_pred, reach)
        theta_r = pred[1:, 2]
        trans = self._trans_qp.solve(obs.state[3], psi_ref - theta_r, psi_bounds[:, 0] - theta_r,
                                     psi_bounds[:, 1] - theta_r, self._last[1])
        if trans.ok:
            pred = rollout(obs.state, omega_r, trans.omega, rb.speed, p.step_time)
        return pred, psi_ref, psi_bounds, prohibited_ranges(notches), trans

    def _direction_bounds(self, allowed: list[list[Arc]], goal_bearing: F, psi_pred: F,
                          reach: tuple[float, float]) -> F:
        """Allowed world directions for ``psi_1..psi_N``.

        The allowed arcs form a channel along the horizon (:func:`fpmpc.angles.channel`): at pose 0
        an arc that ``psi_1`` can reach (``reach = (centre, half-width)``), then the arcs that carry
        the channel furthest, nearest the goal. During interval ``k`` (from pose ``k`` to ``k+1``)
        the direction of motion sweeps from ``psi_k`` to ``psi_{k+1}``; when both lie in the allowed
        arc of pose ``k`` the displacement does too, so the robot cannot enter the grown obstacle
        model of step ``k``. ``psi_k`` is therefore bounded by the arcs of poses ``k`` and ``k - 1``
        (their intersection). Beyond a pose where the channel cannot continue (a dead end later in
        the horizon) the directions are left free: the next periods re-plan before the robot gets
        there, and only a dead end at the first step makes the QP infeasible.
        """
        n = self.params.steps
        centre, half = reach
        chain = channel(allowed, goal_bearing,
                        first=lambda arc: arc.distance_to(centre) <= half, after_break=FULL_CIRCLE)
        pieces = [
            nearest_arc(intersection(_as_set(chain[k]), _as_set(chain[k - 1])), float(goal_bearing[k]))
            for k in range(1, n + 1)
        ]
        return chain_bounds(pieces, psi_pred[1:])

    def _failure(self, x0: F, status: SolveStatus, stage: str, solve_time: float,
                 diag: Diagnostics, qp_time: float = 0.0) -> Command:
        ux, uy = body_velocity(x0[3], self.robot.speed)
        return Command(0.0, 0.0, float(ux), float(uy), status, stage, solve_time, qp_time, diag)


def _as_set(arc: Arc | None) -> list[Arc]:
    return [] if arc is None else [arc]
