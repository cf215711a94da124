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
nothing else differs between conventional FPMPC and the proposed method. Walls (:mod:`fpmpc.method.walls`)
join the obstacles as fixed capsules. An obstacle whose position is estimated (it carries a
covariance) is grown by ``uncertainty_sigmas`` standard deviations. When a QP has no solution,
``ControllerParams.fallback`` decides what happens (:mod:`fpmpc.method.fallback`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.errors import ObservationError, ParameterError
from fpmpc.method import period, translation
from fpmpc.method.fallback import escape_direction, safest_attitude, separation_speed
from fpmpc.method.params import ControllerParams
from fpmpc.method.period import Period, PeriodSettings
from fpmpc.method.pmf import Notches, ProhibitedRanges, RotationField
from fpmpc.method.qp import HorizonQP, HorizonWeights, SolveResult, SolveStatus
from fpmpc.method.rotation import RotationSettings
from fpmpc.method.translation import TranslationSettings, TranslationStage
from fpmpc.method.walls import WALL_ATTITUDE_SAMPLES
from fpmpc.model.angles import ArcTable
from fpmpc.model.arcs import complement_rows
from fpmpc.model.obstacles import MAX_OBSTACLES, OBSTACLE_MODELS, ObstacleModel, Obstacles, Walls
from fpmpc.model.robot import RobotSpec, command_velocity, rollout_unchecked

F = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Observation:
    """What the controller sees at the start of a control period (world frame)."""

    state: F  # [m, m, rad, rad] (4,) X, Y, theta_r, theta_t
    goal: F  # [m] (2,)
    obstacles: Obstacles
    walls: Walls = field(default_factory=Walls.empty)  # static walls (the map)

    def __post_init__(self) -> None:
        object.__setattr__(self, "state", _vector("observation.state", self.state, 4))
        object.__setattr__(self, "goal", _vector("observation.goal", self.goal, 2))
        if not isinstance(self.obstacles, Obstacles):
            raise ObservationError("observation.obstacles: expected an fpmpc.Obstacles "
                                   f"(got {type(self.obstacles).__name__})")
        if not isinstance(self.walls, Walls):
            raise ObservationError("observation.walls: expected an fpmpc.Walls "
                                   f"(got {type(self.walls).__name__})")
        if self.obstacles.count > MAX_OBSTACLES:
            raise ObservationError(f"observation.obstacles: at most {MAX_OBSTACLES} obstacles "
                                   f"(got {self.obstacles.count})")

    def replace(self, goal: F | None = None, obstacles: Obstacles | None = None) -> Observation:
        """This observation with another ``goal`` (a valid (2,) array) or ``obstacles`` (some
        of its own, :meth:`Obstacles.subset`), without validating again: a controller that
        derives observations from a valid one every period need not pay for the checks."""
        out = object.__new__(Observation)
        object.__setattr__(out, "state", self.state)
        object.__setattr__(out, "goal", self.goal if goal is None else goal)
        object.__setattr__(out, "obstacles", self.obstacles if obstacles is None else obstacles)
        object.__setattr__(out, "walls", self.walls)
        return out

    @staticmethod
    def build(state: ArrayLike, goal: ArrayLike, obstacles: Obstacles, walls: Walls | None = None
              ) -> Observation:
        return Observation(state, goal, obstacles, walls if walls is not None else Walls.empty())  # type: ignore[arg-type]


@dataclass(frozen=True, slots=True)
class Diagnostics:
    """Everything one control period computed, for figures and debugging."""

    predicted: F  # (N+1, 4) poses after both QPs
    theta_r_ref: F  # [rad] (N,) rotational references for steps 1..N (ramped: attitude_ref_rate)
    theta_r_bounds: F  # [rad] (N, 2) attitude bounds (12)
    psi_ref: F  # [rad] (N,) translational references (world direction) for steps 1..N
    psi_bounds: F  # [rad] (N, 2) allowed world directions (18) for steps 1..N
    prohibited: Sequence[list[tuple[float, float]]]  # [rad] prohibited ranges at poses 0..N
    obstacle_segments: tuple[F, F]  # [m] (N+1, J, 2) start and end of each obstacle model
    rotation: SolveResult
    translation: SolveResult | None
    observed: Obstacles | None = None  # the obstacles as the controller saw them (estimates, covariance)
    fallback: str | None = None  # "brake", "relax" or "hold" when this period fell back
    #: what the translation stage of the period's last attempt computed (a TranslationStage, or
    #: the Period whose first attempt it was), None if the stage did not run
    translation_stage: TranslationStage | Period | None = field(default=None, repr=False)
    #: the rotational PMFs' data of the rotation stage, packed (:attr:`rotation_field`)
    rotation_data: F | None = field(default=None, repr=False)

    @property
    def notches(self) -> Notches | None:
        """The translational notches at poses ``0..N`` that the period used, of the obstacles (as
        the controller saw them: grown by their uncertainty) and then the walls (clipped to the
        view), with the escape rule's widening where it applied; ``lo`` and ``hi`` are nan where
        no notch has depth at any pose and nothing is prohibited (the notch changes nothing
        there). None when the translation stage did not run."""
        s = self.translation_stage
        return None if s is None else Notches(s.lo, s.hi, s.depth, s.clearance, s.prohibits)

    @property
    def rotation_field(self) -> RotationField | None:
        """The rotational PMFs' data at poses ``1..N`` that the period used (the rotation stage
        evaluates no field at pose 0): the obstacles at their step positions, then the walls at
        their points nearest each pose, and the goal bearing."""
        return None if self.rotation_data is None else RotationField.unpack(self.rotation_data)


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
    qp_time: float = 0.0  # [s] wall time of both QP solver calls (SolveResult.call_time)
    diagnostics: Diagnostics | None = field(default=None, repr=False)
    speed: float = math.nan  # [m/s] commanded speed v <= v_c for the period (nan: the robot's v_c)
    fallback: str | None = None  # "brake", "relax", "hold" or "dodge" when the command comes from a fallback
    relaxation: float = 0.0  # [rad] relax only: how far the plan enters prohibited directions

    @property
    def ok(self) -> bool:
        """Both QPs were solved (no fallback needed)."""
        return self.status is SolveStatus.SOLVED

    @property
    def applicable(self) -> bool:
        """The command can be applied: solved, or produced by a fallback."""
        return self.ok or self.fallback is not None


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
        hold_attitude: bool = False,
    ) -> None:
        self.robot = robot or RobotSpec()
        #: when the rotation QP has no solution, hold the attitude over the horizon and plan the
        #: translation with it (the command's fallback is then "hold") instead of failing; off in
        #: the paper's methods
        self.hold_attitude = hold_attitude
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
        #: [rad] how far the attitude can turn by steps 1..N at omega_r_max (the bounds' branch)
        self._turn_reach = np.arange(1, n + 1) * (ts * p.omega_r_max)
        #: [m] the least clearance from which one step cannot bring the robot within the margin:
        #: its centre travels v_c Ts and the capsule's ends turn by at most omega_r_max Ts
        self._one_step_reach = p.margin + ts * (self.robot.speed
                                                + self.robot.capsule_half_length * p.omega_r_max)
        rb = self.robot
        #: the horizon QPs of the rotation (7)-(12) and the translation (13)-(18)
        self.rotation_qp = self._horizon_qp(p.rotation_weights, p.omega_r_max, p.alpha_r_max)
        self.translation_qp = self._horizon_qp(p.translation_weights, p.omega_t_max, p.alpha_t_max)
        self._soft_qp: tuple[HorizonQP, HorizonQP] | None = None
        if p.fallback == "relax":
            self._soft_qp = (
                self._horizon_qp(p.rotation_weights, p.omega_r_max, p.alpha_r_max, p.relax_penalty),
                self._horizon_qp(p.translation_weights, p.omega_t_max, p.alpha_t_max, p.relax_penalty),
            )
        #: the arguments of the compiled period and stages that stay the same from period to
        #: period (:func:`fpmpc.method.period.period`)
        self.settings = PeriodSettings(
            RotationSettings(self._turn_reach, float(rb.speed), float(ts),
                             float(rb.capsule_half_length), float(rb.capsule_radius),
                             float(p.margin), float(p.rot_influence), float(p.rot_goal_grade),
                             float(p.attitude_ref_rate * ts), int(p.attitude_motion_samples),
                             WALL_ATTITUDE_SAMPLES, float(p.passage_gain),
                             float(p.passage_arc_max), float(p.passage_lookahead),
                             float(p.wall_view_distance), float(p.static_speed),
                             float(p.trans_influence), float(p.prohibit_distance)),
            TranslationSettings(float(p.wall_view_distance), float(rb.speed), float(ts),
                                float(p.static_speed), float(rb.capsule_half_length),
                                float(rb.capsule_radius), float(p.margin),
                                float(p.trans_influence), float(p.trans_goal_opposite),
                                float(ts * p.omega_t_max), int(p.channel_enough)),
            float(p.escape_angle), float(p.prohibit_distance),
            *self.rotation_qp.native_arguments, *self.translation_qp.native_arguments)
        self._arguments = self.settings.arguments()
        self.reset()

    def _horizon_qp(self, weights: HorizonWeights, omega_max: float, accel_max: float,
                    soft_penalty: float | None = None) -> HorizonQP:
        p = self.params
        return HorizonQP(p.steps, p.step_time, weights, omega_max,
                         tolerance=p.qp_tolerance, iter_limit=p.qp_iter_limit, accel_max=accel_max,
                         period=p.control_period, soft_penalty=soft_penalty)

    def reset(self) -> None:
        """Forget the previous input sequences and drive at ``v_c`` again (start of a new run)."""
        n = self.params.steps
        self._omega_r = np.zeros(n)
        self._omega_t = np.zeros(n)
        self._last = (0.0, 0.0)  # [rad/s] the inputs applied last, omega_r and omega_t
        self._speed = self.robot.speed

    @property
    def plan(self) -> tuple[F, F, tuple[float, float]]:
        """What the next period starts from: the kept input sequences ``omega_r``, ``omega_t``
        (N,) [rad/s] and the inputs applied last (copies)."""
        return self._omega_r.copy(), self._omega_t.copy(), self._last

    def adopt(self, plan: tuple[F, F, tuple[float, float]]) -> None:
        """Start the next period from ``plan`` (another controller's :attr:`plan`), driving at
        this controller's robot speed."""
        self._omega_r, self._omega_t, self._last = plan[0].copy(), plan[1].copy(), plan[2]
        self._speed = self.robot.speed

    def coast(self, periods: int = 1) -> None:
        """``periods`` periods passed without this controller's command: its sequences shift by
        one step each (all zero after ``steps`` of them) and the inputs applied last are taken
        as zero (none passed: nothing changes)."""
        if periods <= 0:
            return
        self._shift(periods)
        self._last = (0.0, 0.0)

    def _shift(self, steps: int = 1) -> None:
        """The kept input sequences move on by ``steps`` steps, zeros coming in at the end."""
        self._omega_r = _shifted(self._omega_r, steps)
        self._omega_t = _shifted(self._omega_t, steps)

    def step(self, obs: Observation) -> Command:
        """Compute the inputs for the next control period."""
        if not isinstance(obs, Observation):
            raise ObservationError(f"observation: expected an fpmpc.Observation (got {type(obs).__name__})")
        p, x0 = self.params, obs.state
        movers = _grown(obs.obstacles, p.uncertainty_sigmas)
        segments = self.model.segments(movers, self._times)
        scene = _Scene(obs, movers, segments)

        # 1-4. one compiled call (period.period): the rotation stage at the poses predicted with
        # the previous inputs and its QP, then the translation stage at the poses re-predicted
        # with the new attitude inputs and its QP; where a QP failed, the code below goes on
        walls = obs.walls
        out = period.period(
            x0, self._omega_r, self._omega_t, obs.goal, movers.positions, movers.velocities,
            movers.radii, *segments, walls.starts, walls.ends, walls.radii, *self._last,
            self._arguments)
        theta_ref, theta_bounds = out.theta_ref, out.theta_bounds
        rot = self.rotation_qp.finish(*out.rotation_qp)
        relaxation, fallback = 0.0, None
        if not rot.ok and self._soft_qp is not None:
            rot = self._soft_qp[0].solve(x0[2], theta_ref, theta_bounds[:, 0], theta_bounds[:, 1],
                                         self._last[0])
            relaxation, fallback = rot.relaxation, "relax"
        held = not rot.ok and self.hold_attitude
        if not rot.ok and not held:
            nan = np.full(p.steps, np.nan)
            diag = Diagnostics(out.poses, theta_ref, theta_bounds, nan,
                               np.stack([nan, nan], axis=1), [], segments, rot, None,
                               obs.obstacles, rotation_data=out.rotation_field)
            return self._failure(scene, rot.status, "rotation", rot.solve_time, diag, rot.call_time,
                                 None, None)

        # the compiled call's translation attempt, unless the rotation QP was relaxed
        first = None
        if fallback is None and not held:
            first = (out, self.translation_qp.finish(*out.translation_qp), out.poses)
        omega_r = np.zeros(p.steps) if held else rot.omega
        if held:
            fallback = "hold"
        pred, stage, allowed, trans = self._translation(scene, omega_r, out.passing and not held, first)
        psi_ref, psi_bounds = stage.psi_ref, stage.psi_bounds
        solve_time = rot.solve_time + trans.solve_time
        qp_time = rot.call_time + trans.call_time
        if not trans.ok and self._soft_qp is not None:
            theta_r = pred[1:, 2]
            trans = self._soft_qp[1].solve(x0[3], psi_ref - theta_r, psi_bounds[:, 0] - theta_r,
                                           psi_bounds[:, 1] - theta_r, self._last[1])
            solve_time, qp_time = solve_time + trans.solve_time, qp_time + trans.call_time
            relaxation, fallback = max(relaxation, trans.relaxation), "relax"
            if trans.ok:
                pred = rollout_unchecked(x0, omega_r, trans.omega, self.robot.speed, p.step_time)
        diag = Diagnostics(pred, theta_ref, theta_bounds, psi_ref, psi_bounds,
                           ProhibitedRanges(stage.lo, stage.hi, stage.prohibits), segments, rot,
                           trans, obs.obstacles, fallback, stage, out.rotation_field)
        if not trans.ok:
            return self._failure(scene, trans.status, "translation", solve_time, diag, qp_time,
                                 float(omega_r[0]), allowed)

        # 5. keep the sequences for the next period and apply the first inputs
        self._omega_r, self._omega_t = omega_r, trans.omega
        self._last = (float(omega_r[0]), float(trans.omega[0]))
        speed = min(self.robot.speed, self._speed + p.resume_accel * p.control_period)
        if p.separation == "monitor" and p.fallback != "none":  # speed and separation monitoring
            limit = separation_speed(self.robot, x0, self._speed, scene.movers, p.brake_decel,
                                     p.stop_margin, p.static_speed)
            if limit < speed:
                speed = max(limit, self._speed - p.brake_decel * p.control_period, 0.0)
                fallback = "brake"
                diag = _with_fallback(diag, "brake")
        self._speed = _stop_tiny(speed)
        return self._command(x0, *self._last, SolveStatus.SOLVED, None, solve_time, qp_time,
                             diag, fallback, relaxation)

    def _translation(
        self, scene: _Scene, omega_r: F, passing: bool,
        first: tuple[Period, SolveResult, F] | None = None,
    ) -> tuple[F, TranslationStage | Period, ArcTable | None, SolveResult]:
        """Translational PMFs, prohibited ranges, direction bounds (18) and the QP (13)-(18).

        Everything before the QP is one compiled call (:func:`fpmpc.method.translation.translation_stage`):
        the notches at the re-predicted poses, the references, the allowed arcs and the bounds;
        ``first`` is the first attempt, stage, QP and predicted poses, if
        :func:`fpmpc.method.period.period` made it. Returns the predicted poses, the stage of the
        last attempt, the allowed arcs (only when its QP failed, for the fallback) and its QP. The
        allowed arcs form a channel along the horizon (:func:`fpmpc.model.angles.channel`): at pose 0 an
        arc whose link with pose 1, which bounds ``psi_1``, ``psi_1`` can reach this step (within
        ``Ts omega_t_max`` of ``theta_r,1 + theta_t,0``; ``theta_r,1`` is fixed by now), then the
        arcs that carry the channel furthest, nearest the goal. During interval ``k`` (from pose
        ``k`` to ``k+1``) the direction of motion sweeps from ``psi_k`` to ``psi_{k+1}``; when both
        lie in the allowed arc of pose ``k`` the displacement does too, so the robot cannot enter
        the grown obstacle model of step ``k``. ``psi_k`` is therefore bounded by the arcs of poses
        ``k`` and ``k - 1`` (their intersection). Beyond a pose where the channel cannot continue (a
        dead end later in the horizon) the directions are left free: the next periods re-plan before
        the robot gets there, and only a dead end at the first step makes the QP infeasible. While
        ``passing`` a narrow passage, chains of ``channel_enough`` steps count as long enough
        (docs/method.md 3.6). Within the margin of a mover faster than the robot, the half-plane is
        widened by ``escape_angle`` so that the robot leaves its path; if the QP then has no
        solution, the stage is run again without the widening, if the widening changed a notch at
        all. If there is still no solution and ``far_prohibitions`` is ``"soft"``, it is run once
        more with only the obstacles within one step's reach of the margin prohibiting directions:
        from further away no direction followed for one step can bring the robot within the margin,
        so the argument above still holds interval by interval (docs/method.md 3.6).
        """
        p, rb, obs = self.params, self.robot, scene.obs
        movers, walls = scene.movers, obs.walls
        escape_angle, distance, attempts = p.escape_angle, p.prohibit_distance, 0
        solve_time = call_time = 0.0  # over the attempts
        pred: F | None = None  # the poses predicted by period.period with both QPs' inputs
        stage: TranslationStage | Period
        while True:
            if first is not None:  # made by period.period with these settings
                stage, trans, pred = first
                first = None
            else:
                stage = translation.translation_stage(
                    obs.state, omega_r, self._omega_t, obs.goal, *scene.segments,
                    movers.velocities, movers.radii, walls.starts, walls.ends, walls.radii,
                    self._arguments[1], escape_angle, distance, passing)
                relative, pred = stage.relative, None
                trans = self.translation_qp.solve(obs.state[3], relative[:, 0], relative[:, 1],
                                                  relative[:, 2], self._last[1])
            attempts, solve_time, call_time = (attempts + 1, solve_time + trans.solve_time,
                                               call_time + trans.call_time)
            if trans.ok:
                break
            if stage.widened:  # the escape is a preference: the plain half-planes once more
                escape_angle = 0.0
            elif (p.far_prohibitions == "soft" and distance > self._one_step_reach
                  and np.any(stage.prohibits & (stage.clearance >= self._one_step_reach))):
                distance = self._one_step_reach  # so is staying clear of the far obstacles
            else:
                break
        if attempts > 1:
            trans = dataclasses.replace(trans, solve_time=solve_time, call_time=call_time)
        if not trans.ok:
            pred = stage.poses
        elif pred is None or attempts > 1:
            pred = rollout_unchecked(obs.state, omega_r, trans.omega, rb.speed, p.step_time)
        allowed = None if trans.ok else ArcTable(*complement_rows(stage.lo, stage.hi,
                                                                  stage.prohibits))  # fallback
        return pred, stage, allowed, trans

    def _failure(self, scene: _Scene, status: SolveStatus, stage: str, solve_time: float,
                 diag: Diagnostics, qp_time: float, omega_r: float | None,
                 allowed: ArcTable | None) -> Command:
        """The command of a period whose QPs failed: the fallback's, or none (``fallback: none``);
        ``allowed``: the allowed directions along the horizon, if the translation stage ran."""
        p, rb, x0 = self.params, self.robot, scene.obs.state
        if p.fallback == "none":
            return self._command(x0, 0.0, 0.0, status, stage, solve_time, qp_time, diag)
        # brake (also the last resort of relax): slow down, turn to safety, keep computing
        dt = p.control_period
        self._speed = _stop_tiny(self._speed - p.brake_decel * dt)
        if omega_r is None:
            target = safest_attitude(rb, x0, scene.movers, scene.obs.walls, p.safe_attitude_samples)
            omega_r = float(np.clip((target - x0[2]) / dt, -p.omega_r_max, p.omega_r_max))
        psi_target = escape_direction(x0, scene.movers, scene.obs.walls,
                                      None if allowed is None else allowed.arcs(0))
        turn = (psi_target - (x0[2] + x0[3])) / dt - omega_r
        omega_t = float(np.clip(turn, -p.omega_t_max, p.omega_t_max))
        self._last = (omega_r, omega_t)
        self._shift()
        return self._command(x0, omega_r, omega_t, status, stage, solve_time, qp_time,
                             _with_fallback(diag, "brake"), "brake")

    def _command(self, x0: F, omega_r: float, omega_t: float, status: SolveStatus,
                 failed_stage: str | None, solve_time: float, qp_time: float, diag: Diagnostics,
                 fallback: str | None = None, relaxation: float = 0.0) -> Command:
        """The period's :class:`Command`: the inputs [rad/s], and the body-frame velocity [m/s] at
        the commanded speed along the direction of motion ``theta_t`` of the measured state
        ``x0``."""
        ux, uy = command_velocity(float(x0[3]), self._speed)
        return Command(omega_r, omega_t, ux, uy, status, failed_stage, solve_time, qp_time, diag,
                       self._speed, fallback, relaxation)


@dataclass(frozen=True, slots=True)
class _Scene:
    """What one period works on: the observation, the (grown) movers and their model segments."""

    obs: Observation
    movers: Obstacles
    segments: tuple[F, F]


def _grown(obstacles: Obstacles, sigmas: float) -> Obstacles:
    """Obstacles with an estimated position grown by ``sigmas`` standard deviations [m]."""
    if obstacles.covariance is None or sigmas == 0.0 or obstacles.count == 0:
        return obstacles
    std = np.sqrt(np.max(np.linalg.eigvalsh(obstacles.covariance[:, :2, :2]), axis=1).clip(min=0.0))
    return Obstacles(obstacles.positions, obstacles.velocities, obstacles.radii + sigmas * std,
                     obstacles.covariance)


def _stop_tiny(speed: float) -> float:
    """``speed`` [m/s], with what rounding leaves of a full stop (below 1 um/s) made exactly 0."""
    return 0.0 if speed < 1e-6 else float(speed)


def _with_fallback(diag: Diagnostics, fallback: str) -> Diagnostics:
    return dataclasses.replace(diag, fallback=fallback)


def _shifted(sequence: F, steps: int = 1) -> F:
    """``sequence`` moved on by ``steps`` steps, its last ``steps`` entries 0."""
    out = np.zeros_like(sequence)
    kept = max(sequence.shape[0] - steps, 0)
    out[:kept] = sequence[sequence.shape[0] - kept:]
    return out


def _vector(name: str, value: ArrayLike, size: int) -> F:
    try:
        v = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ObservationError(f"{name}: expected {size} numbers (got {type(value).__name__})") from None
    if v.shape != (size,):
        raise ObservationError(f"{name}: expected {size} values, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ObservationError(f"{name}: must be finite numbers")
    return v
