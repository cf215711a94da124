"""The controller's named parameters, each declared once with its group, unit, bounds and meaning.

Table I of the paper gives the horizon and the weights; everything else (PMF shapes, influence
distances, margins, input limits) is a choice of fpmpc, documented in ``docs/method.md``. A scenario's
``controller:`` mapping overrides any of these by name.

Every field of :class:`ControllerParams` is declared by :func:`param` (or :func:`_weight` for the
eight horizon weights), whose :class:`Spec` drives the checks of ``__post_init__``, the wording of
their errors and the table of ``docs/parameters.md`` (:func:`parameter_table`, ``fpmpc params``).
A malformed declaration (unknown group or unit, unreadable bounds, a default outside its own
bounds, a field without a declaration) fails when this module is imported.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import re
import reprlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from fpmpc.errors import ParameterError

if TYPE_CHECKING:
    from fpmpc.method.qp import HorizonWeights

#: What the controller does when a horizon QP has no solution (see ``ControllerParams.fallback``).
FALLBACKS = ("none", "brake", "relax")
#: Speed and separation monitoring (``ControllerParams.separation``).
SEPARATION_MODES = ("off", "monitor")
#: How obstacles beyond one step's reach prohibit directions (``ControllerParams.far_prohibitions``).
FAR_PROHIBITIONS = ("soft", "hard")
#: Why the upper bounds of the weights, the relaxation penalty, the horizon and the iteration
#: limit are where they are.
_SOLVER_LIMIT = "beyond it the QP solver's setup fails or its integers overflow"
#: [-] integers beyond this magnitude are refused before any arithmetic on them
_LARGEST_INTEGER = 2**63
_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxstring, _SHORT.maxother, _SHORT.maxlong = 2, 40, 40, 40
_SHORT.maxlist = _SHORT.maxtuple = _SHORT.maxdict = _SHORT.maxset = 4


def brief(value: Any, limit: int = 60) -> str:
    """A bounded ``repr`` for error messages: short even for huge, deep or self-referencing input."""
    if type(value) is int and value.bit_length() > 63:
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
    text = _SHORT.repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


class Group(enum.Enum):
    """The groups of parameters, in the order of the documentation."""

    TIMING = "timing"
    HORIZON = "horizon"
    WEIGHTS = "weights"
    LIMITS = "actuator limits"
    REFERENCE = "reference shaping"
    PMF = "PMFs"
    PROHIBITION = "prohibited directions"
    PASSAGE = "passages"
    WALLS = "walls"
    UNCERTAINTY = "uncertainty"
    FALLBACK = "fallback"
    SOLVER = "solver"


#: The units a parameter may have ("-": none; "steps": a count of predictive steps).
UNITS = frozenset({"-", "s", "m", "rad", "m/s", "m/s^2", "rad/s", "rad/s^2", "1/rad", "1/(rad s)",
                   "s/rad^2", "steps"})
#: The ends of an interval: a number, ``inf``, ``pi`` or a fraction of it (``pi/2``, ``2 pi``).
_END = r"-?inf|(?:\d+ )?pi(?:/\d+)?|-?\d+(?:\.\d*)?(?:e[+-]?\d+)?"
_INTERVAL = re.compile(rf"\s*([\[(])\s*({_END})\s*,\s*({_END})\s*([\])])\s*")


def _end_value(text: str) -> float:
    if text.endswith("inf"):
        return -math.inf if text.startswith("-") else math.inf
    if "pi" in text:
        times, _, divisor = text.replace("pi", "").strip().partition("/")
        return float(times or 1) * math.pi / float(divisor or 1)
    return float(text)


@dataclass(frozen=True, slots=True)
class Bounds:
    """An interval written as in mathematics: ``"(0, 600]"``, ``"[0, pi/2]"``, ``"(0, inf]"``.

    A closed ``inf]`` end admits ``inf`` itself (a limit that may be switched off).
    """

    text: str
    low: float
    high: float
    low_closed: bool
    high_closed: bool

    @classmethod
    def parse(cls, text: str) -> Bounds:
        m = _INTERVAL.fullmatch(text)
        if m is None:
            raise ValueError(f"unreadable bounds {text!r}: expected e.g. '(0, 600]' or '[0, pi/2]'")
        low, high = _end_value(m[2]), _end_value(m[3])
        low_closed, high_closed = m[1] == "[", m[4] == "]"
        if not low < high or (low_closed and math.isinf(low)):
            raise ValueError(f"bounds {text!r}: not an interval of numbers")
        return cls(f"{m[1]}{m[2]}, {m[3]}{m[4]}", low, high, low_closed, high_closed)

    @property
    def admits_inf(self) -> bool:
        return self.high_closed and math.isinf(self.high)

    @property
    def low_text(self) -> str:
        return self.text[1:].split(",")[0]

    @property
    def high_text(self) -> str:
        return self.text[:-1].split(", ")[1]

    def contains(self, v: float) -> bool:
        above = v >= self.low if self.low_closed else v > self.low
        below = v <= self.high if self.high_closed else v < self.high
        return above and below


@dataclass(frozen=True, slots=True)
class Spec:
    """What one parameter is: its group, unit, meaning and allowed values."""

    group: Group
    unit: str  # one of UNITS
    doc: str  # its meaning, a sentence or two
    bounds: Bounds | None = None  # numbers only
    choices: tuple[str, ...] | None = None  # names only
    inf: str | None = None  # what ``inf`` means, exactly when the bounds admit it
    low_reason: str | None = None  # why the lower bound is where it is (added to the error)
    high_reason: str | None = None  # why the upper bound is where it is

    def __post_init__(self) -> None:
        if not isinstance(self.group, Group):
            raise TypeError(f"group must be a Group, got {self.group!r}")
        if self.unit not in UNITS:
            raise ValueError(f"unknown unit {self.unit!r}; use one of {sorted(UNITS)}")
        if not self.doc.strip():
            raise ValueError("the meaning (doc) is empty")
        if (self.bounds is None) == (self.choices is None):
            raise ValueError("give either bounds (a number) or choices (a name)")
        if self.choices is not None and (not self.choices or self.unit != "-"
                                         or not all(isinstance(c, str) for c in self.choices)):
            raise ValueError("choices must be non-empty names without a unit")
        if self.bounds is not None and (self.inf is not None) != self.bounds.admits_inf:
            raise ValueError(f"bounds {self.bounds.text}: say what inf means (inf=...) exactly when "
                             "the upper end is a closed inf]")
        if self.bounds is None and (self.low_reason or self.high_reason):
            raise ValueError("reasons belong to bounds")

    @property
    def unit_text(self) -> str:
        """The unit after a number in a message: ``s``, ``[1/(rad s)]``, or nothing for ``-``."""
        if self.unit == "-":
            return ""
        return f" {self.unit}" if self.unit.isalpha() else f" [{self.unit}]"

    @property
    def allowed(self) -> str:
        """The allowed values in the documentation's words."""
        if self.choices is not None:
            return ", ".join(f"`{c}`" for c in self.choices)
        assert self.bounds is not None
        return f"{self.bounds.text}; inf: {self.inf}" if self.inf else self.bounds.text


#: The metadata key of a field's :class:`Spec`.
SPEC = "fpmpc.spec"


def param(default: Any, group: Group, unit: str, doc: str, *, bounds: str | None = None,
          choices: tuple[str, ...] | None = None, inf: str | None = None,
          low_reason: str | None = None, high_reason: str | None = None) -> Any:
    """A field of :class:`ControllerParams` with its declaration (``bounds`` as :meth:`Bounds.parse`)."""
    spec = Spec(group, unit, " ".join(doc.split()), None if bounds is None else Bounds.parse(bounds),
                choices, inf, low_reason, high_reason)
    return field(default=default, metadata={SPEC: spec})


#: The four terms of a horizon QP's cost, named as :class:`fpmpc.method.qp.HorizonWeights` names its
#: fields: unit and meaning (``{}``: the angle the problem steers).
WEIGHT_TERMS: dict[str, tuple[str, str]] = {
    "S": ("1/rad", "terminal {} error"),
    "Q": ("1/(rad s)", "stage {} error"),
    "R": ("s/rad^2", "input magnitude"),
    "P": ("s/rad^2", "input change between steps"),
}
#: The two horizon QPs: field suffix, the angle each one steers.
WEIGHT_AXES = {"r": "attitude", "t": "direction"}


def _weight(default: float, term: str, axis: str) -> Any:
    """The weight ``term`` (S, Q, R, P) of the rotation (``r``) or translation (``t``) QP."""
    unit, meaning = WEIGHT_TERMS[term]
    problem = "rotation (7)-(10)" if axis == "r" else "translation (13)-(16)"
    doc = f"{problem} QP: weight of the {meaning.format(WEIGHT_AXES[axis])} (Table I)"
    return param(default, Group.WEIGHTS, unit, doc,
                 bounds="[0, 1e6]", high_reason=_SOLVER_LIMIT)


@dataclass(frozen=True, slots=True)
class ControllerParams:
    """Parameters of :class:`fpmpc.method.controller.FPMPC` (``docs/parameters.md`` lists them)."""

    control_period: float = param(
        0.05, Group.TIMING, "s", "time between two calls of step; never longer than horizon / steps",
        bounds="[1e-3, 0.1]", low_reason="a shorter period makes a run of millions of periods")
    horizon: float = param(3.5, Group.HORIZON, "s", "predictive length T (Table I)",
                           bounds="(0, 600]", high_reason=_SOLVER_LIMIT)
    steps: int = param(10, Group.HORIZON, "-", "number of predictive steps N; Ts = T / N (Table I)",
                       bounds="[2, 200]")
    S_r: float = _weight(1.0, "S", "r")
    Q_r: float = _weight(100.0, "Q", "r")
    R_r: float = _weight(0.01, "R", "r")
    P_r: float = _weight(1.0, "P", "r")
    S_t: float = _weight(0.01, "S", "t")
    Q_t: float = _weight(100.0, "Q", "t")
    R_t: float = _weight(0.01, "R", "t")
    P_t: float = _weight(10.0, "P", "t")
    omega_r_max: float = param(0.5 * math.pi, Group.LIMITS, "rad/s", "|omega_r| limit",
                               bounds="(0, inf)")
    omega_t_max: float = param(
        math.pi, Group.LIMITS, "rad/s", "|omega_t| limit (holds psi while theta_r turns at its limit)",
        bounds="(0, inf)")
    alpha_r_max: float = param(math.inf, Group.LIMITS, "rad/s^2", "|d omega_r / dt| limit",
                               bounds="(0, inf]", inf="none, as in the paper")
    alpha_t_max: float = param(math.inf, Group.LIMITS, "rad/s^2", "|d omega_t / dt| limit",
                               bounds="(0, inf]", inf="none, as in the paper")
    attitude_ref_rate: float = param(
        0.45, Group.REFERENCE, "rad/s",
        """the attitude reference leaves the current attitude no faster than this (about a quarter
        turn per 3.5 s horizon, so a whole reorientation fits in one horizon); the attitude bounds
        can still demand faster turns""",
        bounds="(0, inf]", inf="no shaping, the paper")
    attitude_motion_samples: int = param(
        3, Group.REFERENCE, "-",
        """the attitude bounds at a pose see each obstacle at 2 n - 1 points of its motion relative
        to the robot, from the step before to the step after (1: at the step only, the paper)""",
        bounds="[1, 16]")
    rot_goal_grade: float = param(
        0.5, Group.PMF, "-", "rotational goal PMF at the goal bearing (1 at right angles)",
        bounds="[0, 1)")
    rot_dip_halfwidth: float = param(
        0.25 * math.pi, Group.PMF, "rad", "rotational obstacle dip half-width (curves only)",
        bounds="(0, inf)")
    trans_goal_opposite: float = param(
        0.3, Group.PMF, "-", "translational goal PMF opposite the goal (eta)", bounds="[0, 1)")
    rot_influence: float = param(
        2.0, Group.PMF, "m", "obstacle surface distance below which the robot turns to face it",
        bounds="(0, inf)")
    trans_influence: float = param(
        1.5, Group.PMF, "m", "capsule clearance below which an obstacle notches the translational PMF",
        bounds="(0, inf)")
    prohibit_distance: float = param(
        1.5, Group.PROHIBITION, "m", "capsule clearance below which an obstacle prohibits directions",
        bounds="(0, inf)")
    margin: float = param(0.05, Group.PROHIBITION, "m", "safety margin added to every grown obstacle",
                          bounds="[0, inf)")
    escape_angle: float = param(
        0.5, Group.PROHIBITION, "rad",
        """inside the margin of a mover faster than v_c, directions leading out less steeply than
        this are prohibited too, unless the translation QP then has no solution (0: off)""",
        bounds="[0, pi/2]", high_reason="wider prohibits every direction")
    far_prohibitions: str = param(
        "soft", Group.PROHIBITION, "-",
        """soft: when the translation QP has no solution, it is solved again with only the
        obstacles within one step's reach of the margin prohibiting (margin + v_c Ts + half-length
        omega_r_max Ts; the others still shape the PMF); hard: every obstacle within
        prohibit_distance, always (the paper)""",
        choices=FAR_PROHIBITIONS)
    passage_gain: float = param(
        0.2, Group.PASSAGE, "rad",
        """turn the narrow profile into the goal direction when that brings the allowed directions
        this much nearer the goal""",
        bounds="(0, inf]", inf="never")
    passage_arc_max: float = param(1.0, Group.PASSAGE, "rad",
                                   "widest opening of directions that counts as a passage",
                                   bounds="(0, inf)")
    passage_lookahead: float = param(
        3.0, Group.PASSAGE, "m",
        """the passage check also counts as prohibiting what stands this much beyond
        prohibit_distance: a horizon's travel (1.75 m) and most of a quarter turn at
        attitude_ref_rate (3.5 s, 1.75 m), so the turn ends before the horizon arrives""",
        bounds="[0, inf)")
    static_speed: float = param(
        0.1, Group.PASSAGE, "m/s",
        "obstacles slower than this count as standing (passages, half-planes)", bounds="[0, inf)")
    channel_enough: int = param(
        1, Group.PASSAGE, "steps",
        """while passing a passage, allowed-direction chains reaching this many steps ahead count as
        equally long, so the one nearest the goal is taken (elsewhere the longest chain is)""",
        bounds="[1, inf)")
    wall_view_distance: float = param(
        1.75, Group.WALLS, "m",
        """only the part of a wall this close to the robot's centre notches and prohibits
        directions (about v_c * horizon)""",
        bounds="(0, inf)")
    uncertainty_sigmas: float = param(
        2.0, Group.UNCERTAINTY, "-",
        """an estimated obstacle's radius grows by this many position standard deviations (largest
        eigenvalue of its covariance)""",
        bounds="[0, inf)")
    fallback: str = param(
        "none", Group.FALLBACK, "-",
        """when a QP has no solution: none: report the failure (Command.applicable is false), the
        run ends infeasible (the paper); brake: decelerate to a stop and turn to the safest
        attitude, resume when feasible (recommended on a robot); relax: soften the bounds with an
        exact penalty""",
        choices=FALLBACKS)
    brake_decel: float = param(1.0, Group.FALLBACK, "m/s^2",
                               "deceleration while braking (and the fastest allowed)", bounds="(0, inf)")
    resume_accel: float = param(0.5, Group.FALLBACK, "m/s^2",
                                "acceleration back to v_c once the QPs are solved again",
                                bounds="(0, inf)")
    separation: str = param(
        "monitor", Group.FALLBACK, "-",
        """monitor (with brake or relax): never drive faster than the speed from which the robot can
        stop before an approaching obstacle reaches it; off: only a failed QP slows the robot""",
        choices=SEPARATION_MODES)
    stop_margin: float = param(0.2, Group.FALLBACK, "m",
                               "separation monitor: clearance kept when stopping for an obstacle",
                               bounds="[0, inf)")
    relax_penalty: float = param(
        1.0e4, Group.FALLBACK, "1/rad",
        """weight of the bound slack in the relaxed QPs (exact penalty: larger than any multiplier
        of the hard problem)""",
        bounds="(0, 1e9]", high_reason=_SOLVER_LIMIT)
    safe_attitude_samples: int = param(72, Group.FALLBACK, "-",
                                       "attitudes tried over a half turn for the safest attitude",
                                       bounds="[4, 3600]")
    qp_tolerance: float = param(1e-9, Group.SOLVER, "rad", "primal feasibility tolerance of the QP solver",
                                bounds="(0, inf)")
    qp_iter_limit: int = param(1000, Group.SOLVER, "-", 'active-set iterations before "not converged"',
                               bounds="[1, 1e6]", high_reason=_SOLVER_LIMIT)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _check(f.name, f.type, f.metadata[SPEC], getattr(self, f.name))
        if self.control_period > self.step_time:
            raise ParameterError(f"controller.control_period: must not exceed horizon / steps "
                                 f"({self.step_time:g} s), got {self.control_period!r}")

    @property
    def step_time(self) -> float:
        """Predictive step width ``Ts = T / N`` [s]."""
        return self.horizon / self.steps

    @property
    def rotation_weights(self) -> HorizonWeights:
        """``S_r, Q_r, R_r, P_r``: the weights of the rotation QP (7)-(10)."""
        return self._weights("r")

    @property
    def translation_weights(self) -> HorizonWeights:
        """``S_t, Q_t, R_t, P_t``: the weights of the translation QP (13)-(16)."""
        return self._weights("t")

    def _weights(self, axis: str) -> HorizonWeights:
        from fpmpc.method.qp import HorizonWeights

        return HorizonWeights(**{term: getattr(self, f"{term}_{axis}") for term in WEIGHT_TERMS})

    @classmethod
    def field_names(cls) -> list[str]:
        return [f.name for f in dataclasses.fields(cls)]

    @classmethod
    def spec(cls, name: str) -> Spec:
        """The declaration of the field ``name``."""
        for f in dataclasses.fields(cls):
            if f.name == name:
                return f.metadata[SPEC]
        raise ParameterError(f"controller.{name}: unknown parameter")

    def replace(self, **overrides: Any) -> ControllerParams:
        """A copy with some fields changed; unknown names raise :class:`ParameterError`."""
        unknown = sorted(set(overrides) - set(self.field_names()))
        if unknown:
            raise ParameterError(f"controller.{unknown[0]}: unknown parameter")
        return dataclasses.replace(self, **overrides)


def _check(name: str, kind: str, spec: Spec, v: Any) -> None:
    """Raise :class:`ParameterError` naming ``controller.<name>`` unless ``v`` is allowed."""
    def fail(problem: str) -> ParameterError:
        return ParameterError(f"controller.{name}: {problem}, got {brief(v)}")

    if spec.choices is not None:
        if not isinstance(v, str) or v not in spec.choices:
            raise fail(f"must be one of {', '.join(spec.choices)}")
        return
    b = spec.bounds
    assert b is not None
    integer = f"must be an integer {_integer_range(b)}" if kind == "int" else ""
    if integer and (isinstance(v, bool) or not isinstance(v, int)):
        raise fail(integer)
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise fail("must be a number or inf" if b.admits_inf else "must be a finite number")
    if isinstance(v, int) and abs(v) > _LARGEST_INTEGER:
        raise fail("number out of range")
    if math.isnan(v) or (math.isinf(v) and not b.admits_inf):
        raise fail("must be a number or inf" if b.admits_inf else "must be a finite number")
    if b.contains(v):
        return
    if integer:
        raise fail(integer)
    low_ok = v >= b.low if b.low_closed else v > b.low
    end, reason = (b.high_text, spec.high_reason) if low_ok else (b.low_text, spec.low_reason)
    relation = ("<=" if b.high_closed else "<") if low_ok else (">=" if b.low_closed else ">")
    raise fail(f"must be {relation} {end}{spec.unit_text}" + (f" ({reason})" if reason else ""))


def _integer_range(b: Bounds) -> str:
    """``in [2, 200]`` or ``>= 1``: the integers the bounds hold, with integral ends."""
    low = math.floor(b.low) + 1 if not b.low_closed or b.low != math.floor(b.low) else int(b.low)
    if math.isinf(b.high):
        return f">= {low}"
    high = math.ceil(b.high) - 1 if not b.high_closed or b.high != math.ceil(b.high) else int(b.high)
    return f"in [{low}, {high}]"


def validate_declarations(cls: type) -> None:
    """Raise :class:`TypeError` for a field of the dataclass ``cls`` without a declaration or whose
    declaration does not fit it; done for :class:`ControllerParams` when this module is imported."""
    for f in dataclasses.fields(cls):
        spec = f.metadata.get(SPEC)
        where = f"{cls.__name__}.{f.name}"
        if not isinstance(spec, Spec):
            raise TypeError(f"{where}: declare it with param(...)")
        if f.type not in ("float", "int", "str") or (f.type == "str") != (spec.choices is not None):
            raise TypeError(f"{where}: a {f.type} field needs {'choices' if f.type == 'str' else 'bounds'}")
        b = spec.bounds
        if f.type == "int" and b is not None and (b.admits_inf or (math.isfinite(b.high)
                                                                  and b.high > _LARGEST_INTEGER)):
            raise TypeError(f"{where}: integer bounds must stay below 2**63")
        if type(f.default).__name__ != f.type:
            raise TypeError(f"{where}: the default {f.default!r} is not a {f.type}")
        try:
            _check(f.name, f.type, spec, f.default)
        except ParameterError as exc:
            raise TypeError(f"{where}: the default is not allowed: {exc}") from None
    cls()  # the defaults together (control_period <= horizon / steps)


validate_declarations(ControllerParams)


def parameter_table() -> str:
    """``docs/parameters.md``: every parameter by group with its default, unit, bounds and meaning."""
    lines = [
        "# Controller parameters",
        "",
        "Every field of `fpmpc.ControllerParams` (`src/fpmpc/method/params.py`), generated from its",
        "declaration by `fpmpc params > docs/parameters.md`; a test checks that this file is up to date.",
        "A scenario file's `controller:` mapping (`controller: {fallback: brake}`), `fpmpc bench --set",
        "NAME=VALUE` and `ControllerParams(NAME=VALUE)` set them by name; a value outside its bounds is",
        "an error naming the field. Bounds are intervals: `(0, 600]` excludes 0 and includes 600; `inf]`",
        "means that `inf` itself is accepted, with the meaning given. Integer parameters take integers",
        "only. Beyond the bounds, `control_period` must not exceed `horizon / steps`.",
        "",
        "| group | name | default | unit | bounds | meaning |",
        "|---|---|---|---|---|---|",
    ]
    fields = sorted(dataclasses.fields(ControllerParams),
                    key=lambda f: list(Group).index(f.metadata[SPEC].group))
    for f in fields:
        spec: Spec = f.metadata[SPEC]
        doc = spec.doc
        for side, reason in (("lower", spec.low_reason), ("upper", spec.high_reason)):
            if reason:
                doc += f"; {side} bound: {reason}"
        lines.append(f"| {spec.group.value} | `{f.name}` | {_default_text(f.default)} | {spec.unit} | "
                     f"{spec.allowed} | {doc.replace('|', chr(92) + '|')} |")
    return "\n".join(lines) + "\n"


def _default_text(value: Any) -> str:
    """A default as the table shows it: ``pi/2`` rather than 1.5707963267948966."""
    if isinstance(value, str):
        return f"`{value}`"
    if isinstance(value, float) and math.isfinite(value) and value > 0:
        for divisor in (1, 2, 3, 4, 6, 8, 12):
            times = value * divisor / math.pi
            k = round(times)
            if times == k and k < 12:
                return ("pi" if k == 1 else f"{k} pi") + ("" if divisor == 1 else f"/{divisor}")
    return f"{value:g}"
