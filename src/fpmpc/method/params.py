"""The controller's named parameters, each with its unit and meaning.

Table I of the paper gives the horizon and the weights; everything else (PMF shapes, influence
distances, margins, input limits) is a choice of fpmpc, documented in ``docs/method.md``. A scenario's
``controller:`` mapping overrides any of these by name.
"""

from __future__ import annotations

import dataclasses
import math
import reprlib
from dataclasses import dataclass
from typing import Any

from fpmpc.errors import ParameterError

#: What the controller does when a horizon QP has no solution (see ``ControllerParams.fallback``).
FALLBACKS = ("none", "brake", "relax")
#: Speed and separation monitoring (``ControllerParams.separation``).
SEPARATION_MODES = ("off", "monitor")
#: How obstacles beyond one step's reach prohibit directions (``ControllerParams.far_prohibitions``).
FAR_PROHIBITIONS = ("soft", "hard")
#: Fields that are names rather than numbers.
_CHOICES: dict[str, tuple[str, ...]] = {"fallback": FALLBACKS, "separation": SEPARATION_MODES,
                                         "far_prohibitions": FAR_PROHIBITIONS}
#: Upper bounds beyond which the QP solver's setup fails or its integers overflow.
MAX_WEIGHT = 1.0e6  # [-] every S_*, Q_*, R_*, P_* weight
MAX_RELAX_PENALTY = 1.0e9  # [1/rad]
MAX_HORIZON = 600.0  # [s]
MAX_QP_ITER_LIMIT = 1_000_000  # [-]
MIN_CONTROL_PERIOD = 1.0e-3  # [s] a shorter period makes a run of millions of periods
#: Fields for which ``inf`` means "no limit" (or "never").
_MAY_BE_INF = ("alpha_r_max", "alpha_t_max", "attitude_ref_rate", "passage_gain")
_WEIGHTS = ("S_r", "Q_r", "R_r", "P_r", "S_t", "Q_t", "R_t", "P_t")
_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxstring, _SHORT.maxother, _SHORT.maxlong = 2, 40, 40, 40
_SHORT.maxlist = _SHORT.maxtuple = _SHORT.maxdict = _SHORT.maxset = 4


def brief(value: Any, limit: int = 60) -> str:
    """A bounded ``repr`` for error messages: short even for huge, deep or self-referencing input."""
    if type(value) is int and value.bit_length() > 63:
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
    text = _SHORT.repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


@dataclass(frozen=True, slots=True)
class ControllerParams:
    """Parameters of :class:`fpmpc.method.controller.FPMPC`."""

    # --- timing ---
    control_period: float = 0.05  # [s] time between two calls of step (at most 0.1)
    # --- horizon (Table I) ---
    horizon: float = 3.5  # [s] predictive length T
    steps: int = 10  # [-] number of predictive steps N; Ts = T / N
    # --- rotation weights (7)-(10), Table I ---
    S_r: float = 1.0  # [1/rad] terminal attitude error
    Q_r: float = 100.0  # [1/(rad s)] stage attitude error
    R_r: float = 0.01  # [s/rad^2] input magnitude
    P_r: float = 1.0  # [s/rad^2] input change between steps
    # --- translation weights (13)-(16), Table I ---
    S_t: float = 0.01  # [1/rad] terminal direction error
    Q_t: float = 100.0  # [1/(rad s)] stage direction error
    R_t: float = 0.01  # [s/rad^2] input magnitude
    P_t: float = 10.0  # [s/rad^2] input change between steps
    # --- actuator limits ---
    omega_r_max: float = 0.5 * math.pi  # [rad/s] |omega_r| limit
    omega_t_max: float = math.pi  # [rad/s] |omega_t| limit (holds psi while theta_r turns at its limit)
    alpha_r_max: float = math.inf  # [rad/s^2] |d omega_r / dt| limit (inf: none, as in the paper)
    alpha_t_max: float = math.inf  # [rad/s^2] |d omega_t / dt| limit (inf: none, as in the paper)
    # --- attitude reference shaping (beyond the paper) ---
    attitude_ref_rate: float = 0.45  # [rad/s] the attitude reference leaves the current attitude
    #                                  no faster than this (about a quarter turn per 3.5 s horizon,
    #                                  so a whole reorientation fits in one horizon); the attitude
    #                                  bounds can still demand faster turns (inf: the paper)
    attitude_motion_samples: int = 3  # [-] the attitude bounds at a pose see each obstacle at
    #                                  2 n - 1 points of its motion relative to the robot, from the
    #                                  step before to the step after (1: at the step only, the paper)
    # --- PMF shapes ---
    rot_goal_grade: float = 0.5  # [-] rotational goal PMF at the goal bearing (1 at right angles)
    rot_dip_halfwidth: float = 0.25 * math.pi  # [rad] rotational obstacle dip half-width (curves only)
    trans_goal_opposite: float = 0.3  # [-] translational goal PMF opposite the goal (eta)
    # --- distances ---
    rot_influence: float = 2.0  # [m] obstacle surface distance below which the robot turns to face it
    trans_influence: float = 1.5  # [m] capsule clearance below which an obstacle notches the PMF
    prohibit_distance: float = 1.5  # [m] capsule clearance below which an obstacle prohibits directions
    margin: float = 0.05  # [m] safety margin added to every grown obstacle
    escape_angle: float = 0.5  # [rad] inside the margin of a mover faster than v_c, directions
    #                            leading out less steeply than this are prohibited too, unless the
    #                            translation QP then has no solution (0: off; at most pi/2)
    far_prohibitions: str = "soft"  # "soft": when the translation QP has no solution, it is solved
    #                                 again with only the obstacles within one step's reach of the
    #                                 margin prohibiting (margin + v_c Ts + half-length omega_r_max
    #                                 Ts; the others still shape the PMF); "hard": every obstacle
    #                                 within prohibit_distance, always (the paper)
    # --- narrow passages (beyond the paper) ---
    passage_gain: float = 0.2  # [rad] turn the narrow profile into the goal direction when that
    #                            brings the allowed directions this much nearer the goal (inf: never)
    passage_arc_max: float = 1.0  # [rad] widest opening of directions that counts as a passage
    passage_lookahead: float = 3.0  # [m] the passage check also counts as prohibiting what
    #                                 stands this much beyond prohibit_distance: a horizon's travel
    #                                 (1.75 m) and most of a quarter turn at attitude_ref_rate
    #                                 (3.5 s, 1.75 m), so the turn ends before the horizon arrives
    static_speed: float = 0.1  # [m/s] obstacles slower than this count as standing (passages, half-planes)
    channel_enough: int = 1  # [steps] while passing a passage, allowed-direction chains reaching this
    #                          many steps ahead count as equally long, so the one nearest the goal is
    #                          taken (elsewhere the longest chain is)
    # --- walls and uncertain obstacles ---
    wall_view_distance: float = 1.75  # [m] only the part of a wall this close to the robot's centre
    #                                   notches and prohibits directions (about v_c * horizon)
    uncertainty_sigmas: float = 2.0  # [-] an estimated obstacle's radius grows by this many position
    #                                  standard deviations (largest eigenvalue of its covariance)
    # --- when a QP has no solution ---
    fallback: str = "none"  # "none": report the failure (Command.applicable is false), the run
    #                         ends infeasible (the paper); "brake": decelerate to a stop and turn to
    #                         the safest attitude, resume when feasible (recommended on a robot);
    #                         "relax": soften the bounds with an exact penalty
    brake_decel: float = 1.0  # [m/s^2] deceleration while braking (and the fastest allowed)
    resume_accel: float = 0.5  # [m/s^2] acceleration back to v_c once the QPs are solved again
    separation: str = "monitor"  # "monitor" (with brake or relax): never drive faster than the
    #                              speed from which the robot can stop before an approaching
    #                              obstacle reaches it; "off": only a failed QP slows the robot
    stop_margin: float = 0.2  # [m] separation monitor: clearance kept when stopping for an obstacle
    relax_penalty: float = 1.0e4  # [1/rad] weight of the bound slack in the relaxed QPs (exact
    #                               penalty: larger than any multiplier of the hard problem)
    safe_attitude_samples: int = 72  # [-] attitudes tried over a half turn for the safest attitude
    # --- solver ---
    qp_tolerance: float = 1e-9  # [rad] primal feasibility tolerance of the QP solver
    qp_iter_limit: int = 1000  # [-] active-set iterations before "not converged"

    def __post_init__(self) -> None:
        for name, choices in _CHOICES.items():
            v = getattr(self, name)
            if not isinstance(v, str) or v not in choices:
                raise ParameterError(f"controller.{name}: must be one of {', '.join(choices)}, "
                                     f"got {brief(v)}")
        for f in dataclasses.fields(self):
            if f.name in _CHOICES:
                continue
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise ParameterError(f"controller.{f.name}: must be a finite number, got {brief(v)}")
            if isinstance(v, int) and abs(v) > 2**63:
                raise ParameterError(f"controller.{f.name}: number out of range, got {brief(v)}")
            if math.isnan(v) or (math.isinf(v) and f.name not in _MAY_BE_INF):
                raise ParameterError(f"controller.{f.name}: must be a finite number, got {brief(v)}")
        positive = ("passage_gain", "passage_arc_max", "horizon", "omega_r_max", "omega_t_max",
                    "alpha_r_max", "alpha_t_max", "attitude_ref_rate",
                    "control_period", "rot_influence", "trans_influence", "prohibit_distance",
                    "qp_tolerance", "rot_dip_halfwidth", "wall_view_distance", "brake_decel",
                    "resume_accel", "relax_penalty")
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise ParameterError(f"controller.{name}: must be > 0, got {getattr(self, name)!r}")
        nonneg = ("stop_margin", "static_speed", "passage_lookahead", "escape_angle", "S_r", "Q_r",
                  "R_r", "P_r", "S_t", "Q_t", "R_t", "P_t", "margin", "uncertainty_sigmas")
        for name in nonneg:
            if getattr(self, name) < 0.0:
                raise ParameterError(f"controller.{name}: must be >= 0, got {getattr(self, name)!r}")
        for name in _WEIGHTS:
            if getattr(self, name) > MAX_WEIGHT:
                raise ParameterError(f"controller.{name}: must be <= {MAX_WEIGHT:g}, "
                                     f"got {getattr(self, name)!r}")
        if self.relax_penalty > MAX_RELAX_PENALTY:
            raise ParameterError(f"controller.relax_penalty: must be <= {MAX_RELAX_PENALTY:g}, "
                                 f"got {self.relax_penalty!r}")
        if self.escape_angle > 0.5 * math.pi:
            raise ParameterError("controller.escape_angle: must be <= pi/2 rad (wider prohibits "
                                 f"every direction), got {self.escape_angle!r}")
        if self.horizon > MAX_HORIZON:
            raise ParameterError(f"controller.horizon: must be <= {MAX_HORIZON:g} s, got {self.horizon!r}")
        if not isinstance(self.steps, int) or not 2 <= self.steps <= 200:
            raise ParameterError(f"controller.steps: must be an integer in [2, 200], got {self.steps!r}")
        if not isinstance(self.attitude_motion_samples, int) or not 1 <= self.attitude_motion_samples <= 16:
            raise ParameterError("controller.attitude_motion_samples: must be an integer in [1, 16], "
                                 f"got {self.attitude_motion_samples!r}")
        if not isinstance(self.channel_enough, int) or self.channel_enough < 1:
            raise ParameterError("controller.channel_enough: must be an integer >= 1, "
                                 f"got {self.channel_enough!r}")
        if not isinstance(self.safe_attitude_samples, int) or not 4 <= self.safe_attitude_samples <= 3600:
            raise ParameterError("controller.safe_attitude_samples: must be an integer in [4, 3600], "
                                 f"got {self.safe_attitude_samples!r}")
        if not isinstance(self.qp_iter_limit, int) or not 1 <= self.qp_iter_limit <= MAX_QP_ITER_LIMIT:
            raise ParameterError(f"controller.qp_iter_limit: must be an integer in [1, {MAX_QP_ITER_LIMIT}], "
                                 f"got {self.qp_iter_limit!r}")
        if self.control_period < MIN_CONTROL_PERIOD:
            raise ParameterError(f"controller.control_period: must be at least {MIN_CONTROL_PERIOD:g} s, "
                                 f"got {self.control_period!r}")
        if self.control_period > 0.1:
            raise ParameterError(
                f"controller.control_period: must be at most 0.1 s, got {self.control_period!r}"
            )
        if self.control_period > self.step_time:
            raise ParameterError("controller.control_period: must not exceed horizon / steps")
        for name in ("rot_goal_grade", "trans_goal_opposite"):
            if not 0.0 <= getattr(self, name) < 1.0:
                raise ParameterError(f"controller.{name}: must be in [0, 1), got {getattr(self, name)!r}")

    @property
    def step_time(self) -> float:
        """Predictive step width ``Ts = T / N`` [s]."""
        return self.horizon / self.steps

    @classmethod
    def field_names(cls) -> list[str]:
        return [f.name for f in dataclasses.fields(cls)]

    def replace(self, **overrides: Any) -> ControllerParams:
        """A copy with some fields changed; unknown names raise :class:`ParameterError`."""
        unknown = sorted(set(overrides) - set(self.field_names()))
        if unknown:
            raise ParameterError(f"controller.{unknown[0]}: unknown parameter")
        return dataclasses.replace(self, **overrides)
