"""FPMPC for crowds: the controller that a user puts on a robot among people (method ``crowd``).

The paper's controller drives at the constant speed ``v_c`` and prohibits, at every predictive
step, the whole region that each obstacle will sweep until the end of the horizon. Among people
walking at 1-3 m/s that region covers every direction within a few periods, and the QPs have no
solution: the robot freezes, or brakes and is walked into. This controller looks further ahead
than one horizon and keeps the paper's mechanism (PMFs, prohibited ranges as hard constraints, the
two QPs) for what the look ahead does not settle. Each period:

0. **The guide** (:mod:`fpmpc.method.spacetime`, ``CrowdParams.guide``): while someone moving
   could reach the robot within the guide's horizon, a space-time search finds the way to the goal
   that keeps the robot's capsule clear of the people as predicted (at constant velocity unless
   the controller is given another :class:`~fpmpc.method.prediction.Prediction`). The robot
   follows its start (:meth:`CrowdFPMPC._follow`: heading and speed towards the way's point
   ``lookahead`` layers on) when that motion passes the path check of 4. below; while following,
   the attitude turns to lay the robot's long side along the flow of the people near it (their
   velocities relative to the robot's), so that those who pass it pass its narrow side. Where
   following is not clear, the levels of 2. plan towards the way's heading at the way's speed
   and below; where the way waits, the robot comes to a stand. Without a way (nobody moving near,
   or no clear move at all), what follows heads for the goal itself. The search runs again once
   its way is ``replan_time`` old (0.2 s), or at once when following the kept way is not clear;
   in between, the robot heads from where it is for the way's point ``lookahead`` layers on.

1. **Time-indexed sweeps** (:class:`IntervalModel`): at step ``k`` an obstacle is the capsule it
   sweeps from step ``k`` to step ``k + sweep_span`` only (the paper: to the horizon's end). With
   ``sweep_span >= 2`` the pose the plan reaches at step ``k + 1`` lies on a direction allowed at
   step ``k``, so it is outside where the obstacle is during the next step too; the paper's sweep
   also forbids where the obstacle will be long after the robot has passed.
2. **A speed chosen every period** from a ladder of ``speed_levels`` speeds in ``(0, v_max]``: the
   period is planned at the speed one level above, at and below the current one (fastest first)
   and the first plan that is solved and passes the checks below is applied, so the robot slows
   down, waits for a gap and goes on. Each plan assumes the speed that is commanded. Where no
   level has a plan, the same levels are tried once more with only the people that could reach
   the robot within ``near_time`` constraining the plan.
3. **The attitude is held** (``FPMPC(hold_attitude=True)``) in a period whose rotation QP has no
   solution, and the translation is planned with it, rather than failing: a held attitude sweeps
   nothing, and the translation constraints are built at the held attitude.
4. **Checks of the plan** before it is applied, on the robot's capsule against the people
   predicted at constant velocity: its predicted path stays clear for ``plan_check_time``, and
   braking along it at ``brake_decel`` from now on stays clear until the robot stands.
5. **Braking and dodging** when no plan passes (:meth:`CrowdFPMPC._brake_or_dodge`): among
   braking to a stop and ``dodge_directions`` x ``dodge_speeds`` motions (the direction of
   motion turning at ``omega_t_max``, the speed changing at ``accel`` or ``brake_decel``), the one
   that stays clear longest over ``dodge_time``; braking unless a dodge stays clear longer and
   for at least ``dodge_min_time``.

People far from the robot cannot matter within the horizon: only those that could come within
the stages' reach of it (the largest of ``prohibit_distance``, ``rot_influence`` and
``trans_influence``; at their speed plus the robot's, over the horizon) are passed to the stages,
at most ``max_obstacles`` of them, nearest first.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from numpy.typing import NDArray

from fpmpc.compiled import R1, R2, R3, compiled, f8, i8
from fpmpc.errors import ObservationError, ParameterError
from fpmpc.method.controller import FPMPC, Command, Observation
from fpmpc.method.params import ControllerParams
from fpmpc.method.prediction import Prediction
from fpmpc.method.qp import SolveStatus
from fpmpc.method.spacetime import GuideParams, SpaceTimeGuide, Way
from fpmpc.model.geometry import closest_on_segment, segment_distance
from fpmpc.model.obstacles import Obstacles
from fpmpc.model.robot import RobotSpec, command_velocity

F = NDArray[np.float64]

if TYPE_CHECKING:
    from fpmpc.scenarios.scenario import Scenario


@dataclass(frozen=True, slots=True)
class IntervalModel:
    """Time-indexed sweeps: at step ``k`` the capsule an obstacle sweeps from step ``k`` to step
    ``k + span`` (the horizon's end at the latest).

    ``span = 1`` keeps the robot's motion during interval ``k`` out of where the obstacle is during
    that interval, but not the pose it arrives at out of where the obstacle goes next; from
    ``span = 2`` on, the pose of step ``k + 1`` lies on a direction allowed at step ``k`` and so
    outside the obstacle's region of step ``k + 1`` too. ``span = N`` is the paper's sweep.
    """

    span: int = 2  # [steps]
    name: ClassVar[str] = "interval"

    def segments(self, obstacles: Obstacles, step_times: F) -> tuple[F, F]:
        p, v = obstacles.positions, obstacles.velocities
        n = step_times.shape[0]
        ends = step_times[np.minimum(np.arange(n) + self.span, n - 1)]
        return p + v * step_times[:, None, None], p + v * ends[:, None, None]


@dataclass(frozen=True, slots=True)
class CrowdParams:
    """Parameters of :class:`CrowdFPMPC` beyond the controller's own (``ControllerParams``)."""

    speed_levels: int = 10  # [-] speeds v_max / n, 2 v_max / n, ..., v_max; one level per period
    #                         up or down (0.05 m/s per 0.05 s period at 0.5 m/s: 1 m/s^2)
    near_time: float = 1.0  # [s] second attempt: only people that could reach the robot's
    #                         margin within this time (closing at their speed plus v_max) constrain
    plan_check_time: float = 1.0  # [s] a plan is taken only if its path stays clear this long
    accel: float = 1.0  # [m/s^2] fastest speed-up (the levels: one per period at 0.05 s)
    dodge_time: float = 2.0  # [s] how far ahead a dodge (and braking) is checked
    dodge_min_time: float = 0.6  # [s] a dodge must stay clear at least this long, else stop
    dodge_directions: int = 24  # [-] directions of motion tried by a dodge, over a full turn
    dodge_speeds: int = 2  # [-] speeds tried by a dodge: v_max / n, ..., v_max
    dodge_sample_time: float = 0.1  # [s] time between the clearance checks of a dodge
    max_obstacles: int = 40  # [-] most people passed to the stages (the nearest)
    sweep_span: int = 2  # [steps] each obstacle's region at step k: its sweep to step k + span
    #: the space-time guide that picks the direction and speed (None: the stages head for the goal)
    guide: GuideParams | None = field(default_factory=GuideParams)
    guide_obstacles: int = 80  # [-] most people the guide searches among (the nearest)
    goal_radius: float = 0.2  # [m] the guide counts cells this close to the goal as arrived
    heading_distance: float = 5.0  # [m] the stages head for a point this far along the guide's way
    #: [s] the guide searches again when its way is this old, or at once when following it is
    #: not clear (0: every period)
    replan_time: float = 0.2
    #: [m] while following the way, the robot turns its long side along the flow of the people
    #: within this distance of its covering disc (their velocities relative to the robot's), so
    #: that they pass its narrow side; 0: the attitude is held
    flow_distance: float = 3.0
    flow_turn_rate: float = 0.5  # [rad/s] how fast the attitude turns towards the flow
    flow_deadband: float = 0.3  # [rad] the attitude turns only when the flow's is this far off
    #: the robot follows the way only where braking from the speed it takes would stay clear
    #: until it stands, as the stages' plans must
    follow_stop_check: bool = True
    #: [-] a stop is checked against the people walking this many times faster than estimated
    #: (people speed up, and a velocity from a 2.5 Hz track lags)
    stop_speed_factor: float = 1.0
    #: [-] where people's states are estimated (a covariance), the capsule checks keep this many
    #: standard deviations of their position, and of their velocity times the time ahead, further
    #: (no effect where the velocities are given, without a covariance)
    state_sigmas: float = 1.0

    def __post_init__(self) -> None:
        for name in ("speed_levels", "dodge_directions", "dodge_speeds", "max_obstacles", "sweep_span",
                     "guide_obstacles"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ParameterError(f"crowd.{name}: must be an integer >= 1, got {v!r}")
        for name in ("near_time", "plan_check_time", "accel", "dodge_time", "dodge_min_time",
                     "dodge_sample_time", "goal_radius", "heading_distance", "flow_turn_rate",
                     "flow_deadband"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v > 0):
                raise ParameterError(f"crowd.{name}: must be a finite number > 0, got {v!r}")
        v = self.stop_speed_factor
        if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v >= 1.0):
            raise ParameterError(f"crowd.stop_speed_factor: must be a finite number >= 1, got {v!r}")
        if not isinstance(self.follow_stop_check, bool):
            raise ParameterError(f"crowd.follow_stop_check: must be true or false, "
                                 f"got {self.follow_stop_check!r}")
        for name, unit in (("replan_time", "s"), ("flow_distance", "m"), ("state_sigmas", "-")):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v >= 0):
                raise ParameterError(f"crowd.{name}: must be a finite number >= 0 {unit}, got {v!r}")


class CrowdFPMPC:
    """FPMPC with time-indexed sweeps, a speed chosen each period, standing and dodging."""

    def __init__(self, robot: RobotSpec | None = None, params: ControllerParams | None = None,
                 crowd: CrowdParams | None = None, prediction: Prediction | None = None) -> None:
        """``prediction``: where the guide expects the people to be
        (:mod:`fpmpc.method.prediction`; constant velocity unless given)."""
        self.robot = robot or RobotSpec()
        self.params = (params or ControllerParams()).replace(fallback="none")
        self.crowd = crowd or CrowdParams()
        n = self.crowd.speed_levels
        self._speeds = self.robot.speed * np.arange(1, n + 1) / n  # [m/s] level i: speeds[i]
        self._levels = [FPMPC(dataclasses.replace(self.robot, speed=float(s)), self.params,
                              IntervalModel(self.crowd.sweep_span), hold_attitude=True)
                        for s in self._speeds]
        #: [m] the robot's capsule (half-length, radius), which holds the rectangle: the path checks
        self._capsule = (self.robot.capsule_half_length, self.robot.capsule_radius)
        #: [m, m/s] the margin kept from moving people in the path checks, and what counts as moving
        self._keep = (self.params.margin, self.params.static_speed)
        #: [m] the robot's covering disc (any attitude): which people can matter
        self._disc = math.hypot(self.robot.half_width, self.robot.half_depth)
        #: [m] the farthest an obstacle acts on the stages: prohibits, notches or turns the robot
        p = self.params
        self._stage_reach = max(p.prohibit_distance, p.rot_influence, p.trans_influence)
        g = self.crowd.guide
        if g is None and prediction is not None:
            raise ParameterError("prediction: only the guide plans against a prediction, and crowd.guide "
                                 "is None")
        self._guide = None if g is None else SpaceTimeGuide(
            self.robot.speed, self._capsule, self.params.margin, self.params.static_speed, g, prediction)
        c = self.crowd
        #: [s] the instants at which a plan or the way's start is checked clear
        self._check_times = c.dodge_sample_time * np.arange(
            1, math.ceil(c.plan_check_time / c.dodge_sample_time) + 1)
        self.way: Way | None = None  # the guide's way of the last period
        self._way_age = 0.0  # [s] how long ago the guide found it
        self._heading = (0.0, 0.0)  # [rad, m/s] towards the way, from where the robot is
        self.reset()

    def reset(self) -> None:
        for level in self._levels:
            level.reset()
        self._behind = [0] * len(self._levels)
        self._level = len(self._levels) - 1  # start at v_max, as the paper's robot does
        self._speed = float(self._speeds[-1])  # [m/s] the speed commanded last
        self.way = None
        self._way_age = 0.0

    def step(self, obs: Observation) -> Command:
        if not isinstance(obs, Observation):
            raise ObservationError(f"observation: expected an fpmpc.Observation (got {type(obs).__name__})")
        p, c = self.params, self.crowd
        near = self._relevant(obs, p.horizon, self._stage_reach)
        start = self._level if self._speed > 0.0 else -1
        tried = [i for i in (start + 1, start, start - 1) if 0 <= i < len(self._levels)]
        goal, levels = obs.goal, tried
        if self._guide is not None:
            tried, goal = self._guided(obs, start, levels)
        solve_time = qp_time = 0.0
        if self.way is not None and tried:
            cmd = self._follow(near.replace(goal=goal))
            if cmd is None and self._way_age > 0.0:  # an older way that is no longer clear
                tried, goal = self._guided(obs, start, levels, fresh=True)
                if self.way is not None and tried:
                    cmd = self._follow(near.replace(goal=goal))
            if cmd is not None:
                return cmd
        if not tried:  # the guide waits here: come to a stand
            return self._brake_or_dodge(near, None, solve_time, qp_time, stand=True)
        near = near.replace(goal=goal)
        scene = near
        for attempt in range(2):
            if attempt:  # only the people that could reach the robot soon constrain the plan
                scene = self._relevant(near, c.near_time, p.margin)
            for i in tried:
                self._catch_up(i)
                cmd = self._levels[i].step(scene)
                solve_time, qp_time = solve_time + cmd.solve_time, qp_time + cmd.qp_time
                if cmd.ok and self._plan_clear(near, cmd):
                    self._adopt(i)
                    return dataclasses.replace(cmd, solve_time=solve_time, qp_time=qp_time)
        return self._brake_or_dodge(near, cmd, solve_time, qp_time)

    def _guided(self, obs: Observation, start: int, tried: list[int],
                fresh: bool = False) -> tuple[list[int], F]:
        """The levels to try, fastest first, and the goal the stages head for, from the guide's
        way: the level nearest the way's speed (within one of the current level), or none to
        stand; the goal a point along the way's heading (the real goal once the way reaches it).
        Without a way, the levels and the goal are left as they are. The way of an earlier
        period is kept while younger than ``replan_time``, unless ``fresh``."""
        c, x = self.crowd, obs.state
        assert self._guide is not None
        people = self._relevant(obs, self._guide.times[-1], 0.0, c.guide_obstacles).obstacles
        v = people.velocities
        if not np.any(np.hypot(v[:, 0], v[:, 1]) > self.params.static_speed):
            self.way = None  # nobody moving within reach: the stages head for the goal themselves
            return tried, obs.goal
        age = self._way_age + self.params.control_period
        if fresh or self.way is None or age >= c.replan_time - 1e-9:
            psi = float(x[2] + x[3])
            velocity = self._speed * np.array([math.cos(psi), math.sin(psi)])
            self.way = self._guide.way(x[:2], float(x[2]), obs.goal, c.goal_radius, people, obs.walls,
                                       velocity)
            age = 0.0
        self._way_age, way = age, self.way
        if way is None:
            return tried, obs.goal
        direction, speed = self._heading = way.heading(self._guide.params.lookahead, self.robot.speed,
                                                       x[:2] if age > 0.0 else None, age)
        level = round(speed / float(self._speeds[0])) - 1  # -1: stand
        if level < 0:
            return [], obs.goal
        top = min(max(level, start - 1), start + 1)  # one level per period at most
        tried = [i for i in range(top, max(start - 1, 0) - 1, -1) if 0 <= i < len(self._levels)]
        to_goal = float(np.hypot(*(obs.goal - x[:2])))
        if float(np.hypot(*(way.points[-1] - obs.goal))) <= c.goal_radius or to_goal <= c.goal_radius:
            return tried, obs.goal
        return tried, x[:2] + c.heading_distance * np.array([math.cos(direction), math.sin(direction)])

    def _follow(self, obs: Observation) -> Command | None:
        """Drive along the guide's way (the heading :meth:`_guided` found) where that stays clear
        (the capsule checks, and with ``follow_stop_check`` a stop from the speed it takes), else
        None; the attitude turns towards the flow (:meth:`_flow_attitude`) where that stays clear
        too, else it is held."""
        c, p, x = self.crowd, self.params, obs.state
        direction, v = self._heading
        psi0 = float(x[2] + x[3])
        target = psi0 + (direction - psi0 + math.pi) % (2 * math.pi) - math.pi
        times = self._check_times
        turn = self._flow_attitude(obs) - float(x[2])
        turn = 0.0 if abs(turn) < c.flow_deadband else turn
        rate = min(c.flow_turn_rate, p.omega_r_max)
        attitude = float(x[2]) + np.sign(turn) * np.minimum(abs(turn), rate * times)
        # the stop from the speed it would take, checked with the path in one call where it can be
        # (the people as predicted, the stop within the path's checks): following is most periods,
        # and one call takes 67 us where two take 106 us among 21 people (2-core Xeon)
        stop_check = c.follow_stop_check and obs.obstacles.count > 0
        next_speed = self._next_speed(v)
        stop_end = c.dodge_sample_time * self._stop_samples(next_speed)  # [s] a stop's last check
        joint = stop_check and c.stop_speed_factor == 1.0 and stop_end <= times[-1] + 1e-9
        if joint:
            paths = motion_paths(x[:2], psi0, np.array([self._speed, next_speed]), np.array([target, psi0]),
                                 np.array([v, 0.0]), times, p.omega_t_max, c.accel, p.brake_decel)[0]
            attitudes = np.empty((2, times.shape[0]))
            attitudes[0], attitudes[1] = attitude, x[2]
        else:
            paths = motion_paths(x[:2], psi0, self._speed, np.array([target]), np.array([v]), times,
                                 p.omega_t_max, c.accel, p.brake_decel)[0]
            attitudes = attitude[None]
        free = self._clear_time(obs, paths, attitudes, times)
        if free[0] < times[-1]:
            if turn == 0.0 or self._clear_time(obs, paths[:1], np.full((1, times.shape[0]), x[2]),
                                               times)[0] < times[-1]:
                return None
            turn = 0.0  # turning would touch someone: hold the attitude
        if stop_check:
            stop_clear = free[1] >= stop_end - 1e-9 if joint else self._stop_clear(obs, next_speed)
            if not stop_clear:
                return None  # a stop from the speed it would take runs into someone
        omega_r = min(max(turn / p.control_period, -rate), rate)
        omega_t, ux, uy, speed = self._toward(x, psi0, target, v, omega_r)
        self._coast()
        return Command(omega_r, omega_t, ux, uy, SolveStatus.SOLVED, None, 0.0, 0.0, None, speed, None)

    def _flow_attitude(self, obs: Observation) -> float:
        """The attitude [rad] nearest the current one that lays the robot's long (lateral) side
        along the people's flow (:func:`flow_axis`, of the people within ``flow_distance`` of the
        robot's covering disc); the current attitude when nobody is."""
        x, o = obs.state, obs.obstacles
        theta = float(x[2])
        if self.crowd.flow_distance <= 0.0 or o.count == 0:
            return theta
        psi = float(x[2] + x[3])
        cx, sx = flow_axis(o.positions, o.velocities, o.radii, float(x[0]), float(x[1]),
                           self._speed * math.cos(psi), self._speed * math.sin(psi), self._disc,
                           self.crowd.flow_distance)
        if math.hypot(cx, sx) < 1e-9:
            return theta
        axis = 0.5 * math.atan2(sx, cx) - 0.5 * math.pi  # the attitude whose lateral axis is the flow's
        return theta + (axis - theta + 0.5 * math.pi) % math.pi - 0.5 * math.pi

    def _toward(self, x: F, psi0: float, target: float, v: float,
                omega_r: float = 0.0) -> tuple[float, float, float, float]:
        """One period's ``omega_t`` [rad/s], body velocity ``u_x, u_y`` [m/s] and speed [m/s]
        that turn the direction of motion from ``psi0`` towards ``target`` [rad] at
        ``omega_t_max`` and take the speed towards ``v`` at ``accel`` or ``brake_decel``, while the
        attitude turns at ``omega_r`` [rad/s]; the speed becomes the current one (and sets the
        level the next plans start from)."""
        p, dt = self.params, self.params.control_period
        speed = self._next_speed(v)
        turn = min(max((target - psi0) / dt, -p.omega_t_max), p.omega_t_max)  # psi's rate
        omega_t = min(max(turn - omega_r, -p.omega_t_max), p.omega_t_max)
        ux, uy = command_velocity(float(x[3]), speed)
        self._speed = speed
        self._level = min(max(round(speed / float(self._speeds[0])) - 1, 0), len(self._levels) - 1)
        return omega_t, ux, uy, speed

    def _next_speed(self, v: float) -> float:
        """The speed [m/s] one period from now, taken from the current one towards ``v`` at
        ``accel`` or ``brake_decel``."""
        dt = self.params.control_period
        step = self.crowd.accel * dt if v > self._speed else self.params.brake_decel * dt
        speed = min(max(float(v), self._speed - step), self._speed + step)
        return 0.0 if speed < 1e-6 else speed

    def _plan_clear(self, obs: Observation, cmd: Command) -> bool:
        """Whether the plan's predicted path stays clear of the predicted people for
        ``plan_check_time`` (the robot's capsule, constant-velocity people), and a stop from its
        speed until the robot stands (:meth:`_stop_clear`)."""
        if cmd.diagnostics is None or obs.obstacles.count == 0:
            return True
        pred = cmd.diagnostics.predicted
        times = self._check_times
        knots = self.params.step_time * np.arange(pred.shape[0])
        path = np.stack([np.interp(times, knots, pred[:, 0]), np.interp(times, knots, pred[:, 1])], axis=-1)
        attitude = np.interp(times, knots, pred[:, 2])
        clear = self._clear_time(obs, path[None], attitude[None], times)
        # and braking along it from now on stays clear until the robot stands
        return bool(clear[0] >= times[-1]) and self._stop_clear(obs, float(cmd.speed))

    def _clear_time(self, obs: Observation, paths: F, attitudes: F, times: F,
                    speed_factor: float = 1.0) -> F:
        """:func:`path_clear_time` for this robot's capsule, margin and ``state_sigmas``."""
        return path_clear_time(obs, paths, attitudes, times, *self._capsule, *self._keep, speed_factor,
                               self.crowd.state_sigmas)

    def _stop_samples(self, speed: float) -> int:
        """How many ``dodge_sample_time`` samples a stop from ``speed`` [m/s] is checked at: until
        the robot stands, and one more."""
        return math.ceil(speed / self.params.brake_decel / self.crowd.dodge_sample_time) + 1

    def _stop_clear(self, obs: Observation, speed: float) -> bool:
        """Whether braking from ``speed`` [m/s] along the current direction of motion, from now
        on, keeps the capsule clear of the predicted people until the robot stands (and a
        sample after)."""
        c, x, decel = self.crowd, obs.state, self.params.brake_decel
        if obs.obstacles.count == 0:
            return True
        stop = c.dodge_sample_time * np.arange(1, self._stop_samples(speed) + 1)
        psi = float(x[2] + x[3])
        brake = motion_paths(x[:2], psi, speed, np.array([psi]), np.zeros(1), stop, 0.0, c.accel, decel)[0]
        return bool(self._clear_time(obs, brake, np.full((1, stop.shape[0]), x[2]), stop,
                                     c.stop_speed_factor)[0] >= stop[-1])

    def _coast(self) -> None:
        """A period passes without any level's plan: every level coasts
        (:meth:`FPMPC.coast`), when it is next used (:meth:`_catch_up`)."""
        self._behind = [k + 1 for k in self._behind]

    def _catch_up(self, i: int) -> None:
        """Level ``i`` coasts through the periods it has missed, at once."""
        self._levels[i].coast(self._behind[i])
        self._behind[i] = 0

    def _adopt(self, i: int) -> None:
        """Level ``i``'s plan becomes every level's starting point for the next period (which
        replaces whatever they had missed)."""
        plan = self._levels[i].plan
        for level in self._levels:
            level.adopt(plan)
        self._behind = [0] * len(self._levels)
        self._level, self._speed = i, float(self._speeds[i])

    def _relevant(self, obs: Observation, time: float, distance: float,
                  most: int | None = None) -> Observation:
        """The observation with only the people that could come within ``distance`` of the
        robot's covering disc within ``time`` (:func:`within_reach`), at most ``most`` of them
        (``max_obstacles`` unless given), nearest first."""
        o = obs.obstacles
        if o.count == 0:
            return obs
        most = self.crowd.max_obstacles if most is None else most
        x = obs.state
        keep = within_reach(o.positions, o.velocities, o.radii, float(x[0]), float(x[1]), self._disc,
                            time, self.robot.speed, distance, most)
        if keep.size == o.count:
            return obs
        return obs.replace(obstacles=o.subset(keep))

    def _brake_or_dodge(self, obs: Observation, failed: Command | None, solve_time: float,
                        qp_time: float, stand: bool = False) -> Command:
        """No plan: brake towards a stop where that stays clear (or nothing does), else dodge;
        ``stand``: the guide waits here, so brake unless braking runs into someone."""
        c, p, x = self.crowd, self.params, obs.state
        self._coast()
        psi0 = float(x[2] + x[3])
        times = c.dodge_sample_time * np.arange(1, math.ceil(c.dodge_time / c.dodge_sample_time) + 1)
        dirs = psi0 + np.linspace(-math.pi, math.pi, c.dodge_directions, endpoint=False)
        targets = np.concatenate([[psi0], np.repeat(dirs, c.dodge_speeds)])
        speeds = np.concatenate([[0.0], np.tile(self.robot.speed * np.arange(1, c.dodge_speeds + 1)
                                                / c.dodge_speeds, c.dodge_directions)])
        paths, psis, vs = motion_paths(x[:2], psi0, self._speed, targets, speeds, times,
                                       p.omega_t_max, c.accel, p.brake_decel)
        attitude = np.full(paths.shape[:2], x[2])
        free = self._clear_time(obs, paths, attitude, times)
        braking = free[0]  # candidate 0 brakes along the current direction
        # a dodge must leave a clear way to stop: braking from where it is after the first sample
        stop = times[0] + c.dodge_sample_time * np.arange(1, self._stop_samples(self.robot.speed) + 1)
        brake = motion_paths(paths[:, 0], psis[:, 0], vs[:, 0], psis[:, 0], np.zeros_like(speeds),
                             stop - times[0], 0.0, c.accel, p.brake_decel)[0]
        stoppable = self._clear_time(obs, brake, attitude[:, :stop.shape[0]], stop) >= stop[-1]
        free = np.where(stoppable, free, 0.0)
        free[0] = braking
        goal = math.atan2(obs.goal[1] - x[1], obs.goal[0] - x[0])
        off_goal = np.abs((targets - goal + math.pi) % (2 * math.pi) - math.pi)
        best = int(np.lexsort((off_goal, -speeds, -free))[0])
        if free[0] >= times[-1] or free[best] < c.dodge_min_time or free[best] <= free[0]:
            best = 0  # braking stays clear, or no dodge is clear long enough: stop
        if stand and free[0] >= min(c.dodge_min_time, times[-1]):
            best = 0
        # braking (best 0) keeps the current direction: its target is psi0, so omega_t is 0
        omega_t, ux, uy, speed = self._toward(x, psi0, float(targets[best]), float(speeds[best]))
        if failed is None:  # standing by choice: nothing failed
            return Command(0.0, omega_t, ux, uy, SolveStatus.SOLVED, None, solve_time, qp_time, None,
                           speed, "dodge" if best else "wait")
        return Command(0.0, omega_t, ux, uy, failed.status, failed.failed_stage, solve_time, qp_time,
                       failed.diagnostics, speed, "dodge" if best else "brake")


@compiled(R2, R2, R1, f8, f8, f8, f8, f8, f8, i8)
def within_reach(positions: F, velocities: F, radii: F, x: float, y: float, disc: float, time: float,
                 speed: float, distance: float, most: int) -> NDArray[np.int64]:
    """The indices of the people that could come within ``distance`` [m] of the robot's covering
    disc (radius ``disc``, centre ``x, y``) within ``time`` [s], closing at their speed plus the
    robot's ``speed``: in index order, or the ``most`` nearest (by the gap between disc and
    person, ties in index order) when there are more."""
    n = radii.shape[0]
    gap = np.empty(n)
    keep = np.empty(n, dtype=np.int64)
    k = 0
    for j in range(n):
        gap[j] = math.hypot(positions[j, 0] - x, positions[j, 1] - y) - radii[j] - disc
        if gap[j] <= time * (math.hypot(velocities[j, 0], velocities[j, 1]) + speed) + distance:
            keep[k] = j
            k += 1
    keep = keep[:k]
    if k > most:
        keep = keep[np.argsort(gap[keep], kind="mergesort")[:most]]
    return keep


@compiled(R2, R2, R1, f8, f8, f8, f8, f8, f8)
def flow_axis(positions: F, velocities: F, radii: F, x: float, y: float, vx: float, vy: float,
              disc: float, distance: float) -> tuple[float, float]:
    """The people's flow round a robot at ``x, y`` moving at ``vx, vy`` [m/s]: the sums of
    ``w cos 2 phi`` and ``w sin 2 phi`` over the people within ``distance`` [m] of its covering
    disc (radius ``disc``), ``phi`` the direction of a person's velocity relative to the robot's
    and ``w`` its square over the gap between disc and person (at least 0.25 m). Doubled angles:
    the flow is an axis, so people passing either way along a line count alike."""
    cx = sx = 0.0
    for j in range(radii.shape[0]):
        gap = math.hypot(positions[j, 0] - x, positions[j, 1] - y) - radii[j] - disc
        if gap > distance:
            continue
        rx, ry = velocities[j, 0] - vx, velocities[j, 1] - vy
        w = (rx * rx + ry * ry) / max(gap, 0.25)
        phi = 2.0 * math.atan2(ry, rx)
        cx += w * math.cos(phi)
        sx += w * math.sin(phi)
    return cx, sx


@compiled(R2, R1, R1, R1, R1, R1, f8, f8, f8)
def _motion_paths(start: F, psi0: F, speed0: F, targets: F, speeds: F, times: F, turn_rate: float,
                  accel: float, decel: float) -> tuple[F, F, F]:
    """:func:`motion_paths` with one start, direction and speed per motion."""
    n, t = targets.shape[0], times.shape[0]
    path, psi, v = np.empty((n, t, 2)), np.empty((n, t)), np.empty((n, t))
    for m in range(n):
        x, y = start[m, 0], start[m, 1]
        delta = targets[m] - psi0[m]
        rate = accel if speeds[m] >= speed0[m] else decel
        before = 0.0
        for k in range(t):
            turn = min(abs(delta), turn_rate * times[k])
            a = psi0[m] + (turn if delta >= 0.0 else -turn) if delta != 0.0 else psi0[m]
            change = min(max(speeds[m] - speed0[m], -rate * times[k]), rate * times[k])
            speed = speed0[m] + change
            step = speed * (times[k] - before)
            x += step * math.cos(a)
            y += step * math.sin(a)
            path[m, k, 0], path[m, k, 1], psi[m, k], v[m, k] = x, y, a, speed
            before = times[k]
    return path, psi, v


def motion_paths(start: F, psi0: float | F, speed0: float | F, targets: F, speeds: F, times: F,
                 turn_rate: float, accel: float, decel: float) -> tuple[F, F, F]:
    """The robot's centre (M, T, 2) [m], direction of motion (M, T) [rad] and speed (M, T)
    [m/s] at ``times`` (T,) [s] after now, from ``start`` ((2,) or (M, 2)), its direction turning
    from ``psi0`` towards each of ``targets`` (M,) at ``turn_rate`` [rad/s] and its speed going
    from ``speed0`` towards each of ``speeds`` (M,) at ``accel`` or ``decel`` [m/s^2]
    (``psi0``, ``speed0``: one for all or one each; integrated on the grid of ``times``)."""
    n = targets.shape[0]
    return _motion_paths(np.broadcast_to(np.asarray(start, dtype=float), (n, 2)),
                         np.broadcast_to(np.asarray(psi0, dtype=float), (n,)),
                         np.broadcast_to(np.asarray(speed0, dtype=float), (n,)),
                         np.asarray(targets, dtype=float), np.asarray(speeds, dtype=float),
                         np.asarray(times, dtype=float), turn_rate, accel, decel)


@compiled(R3, R2, R1, f8, f8, R2, R2, R1, R1, R1, R2, R2, R1)
def first_contacts(paths: F, attitudes: F, times: F, half_length: float, radius: float, positions: F,
                   velocities: F, reach: F, keep: F, keep_rate: F, wall_starts: F, wall_ends: F,
                   wall_radii: F) -> NDArray[np.int64]:
    """For each path of :func:`path_clear_time`, the index of its first sample at which the
    capsule comes within ``reach[j] + radius + keep[j] + keep_rate[j] * t`` of person ``j`` (at
    ``positions + velocities * t``) or within ``wall_radii[k] + radius`` of wall ``k``; the
    number of samples if none."""
    n_paths, n_times = paths.shape[0], paths.shape[1]
    out = np.full(n_paths, n_times, dtype=np.int64)
    for m in range(n_paths):
        for k in range(n_times):
            axis = attitudes[m, k] + 0.5 * math.pi
            ex, ey = half_length * math.cos(axis), half_length * math.sin(axis)
            cx, cy = paths[m, k, 0], paths[m, k, 1]
            ax, ay, bx, by = cx - ex, cy - ey, cx + ex, cy + ey
            hit = False
            t = times[k]
            for j in range(positions.shape[0]):
                px, py = positions[j, 0] + velocities[j, 0] * t, positions[j, 1] + velocities[j, 1] * t
                d = closest_on_segment(px, py, ax, ay, bx, by)[0]
                if d - reach[j] - radius - keep[j] - keep_rate[j] * t <= 0.0:
                    hit = True
                    break
            if not hit:
                for w in range(wall_radii.shape[0]):
                    if segment_distance(ax, ay, bx, by, wall_starts[w, 0], wall_starts[w, 1],
                                        wall_ends[w, 0], wall_ends[w, 1]) - wall_radii[w] - radius <= 0.0:
                        hit = True
                        break
            if hit:
                out[m] = k
                break
    return out


def path_clear_time(obs: Observation, paths: F, attitudes: F, times: F, half_length: float,
                    radius: float, margin: float = 0.0, static_speed: float = 0.0,
                    speed_factor: float = 1.0, sigmas: float = 0.0) -> F:
    """How long [s] the robot's capsule (axis half-length ``half_length``, ``radius`` [m])
    following each of ``paths`` (M, T, 2) at ``attitudes`` (M, T) [rad], sampled
    at ``times`` (T,) [s], stays clear of the predicted people (constant velocity) and the walls:
    the last clear sample time before the first contact (``times[-1]`` if none). People moving
    faster than ``static_speed`` [m/s] are kept ``margin`` [m] further away (their motion is a
    prediction; standing obstacles and walls are where they are), and predicted at
    ``speed_factor`` times their velocity. Where the people's states are estimated (a
    covariance), each is also kept ``sigmas`` standard deviations of its position further away,
    and ``sigmas`` of its velocity times the time ahead (the larger of the two axes')."""
    o, w = obs.obstacles, obs.walls
    moving = np.hypot(o.velocities[:, 0], o.velocities[:, 1]) > static_speed
    velocities = o.velocities if speed_factor == 1.0 else o.velocities * speed_factor
    keep = np.where(moving, margin, 0.0)
    rate = np.zeros(o.count)
    if sigmas > 0.0 and o.covariance is not None:
        var = np.diagonal(o.covariance, axis1=1, axis2=2)  # (J, 4): x, y, vx, vy
        keep = keep + sigmas * np.sqrt(np.maximum(var[:, 0], var[:, 1]))
        rate = sigmas * np.sqrt(np.maximum(var[:, 2], var[:, 3]))
    first = first_contacts(paths, attitudes, times, half_length, radius, o.positions, velocities,
                           o.radii, keep, rate, w.starts, w.ends, w.radii)
    return np.concatenate([[0.0], times])[first]


def make(scenario: Scenario) -> CrowdFPMPC:
    """The ``crowd`` method for ``scenario``: its robot and controller parameters."""
    return CrowdFPMPC(scenario.robot, scenario.controller)
