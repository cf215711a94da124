"""Scenario files: a robot, a start, a goal and moving obstacles, as YAML (schema version 1).

A scenario is read with :func:`load_scenario` (a ``.yaml`` path or a built-in name) or built from a
mapping with :func:`scenario_from_dict`. Everything is validated before a :class:`Scenario` exists:
unknown keys, wrong types, non-finite numbers and out-of-range values all raise one
:class:`~fpmpc.errors.ScenarioError` whose message starts with the offending field's path, e.g.
``obstacles[1].radius: must be >= 0 (got -0.2)``. The schema, with units::

    version: 1                 # optional; only 1 is known
    name: crossing-01          # required, non-empty
    description: free text     # optional
    robot: {width: 1.0, depth: 0.4, speed: 0.5}   # [m], [m], [m/s]; optional, RobotSpec() defaults
    start: {position: [0, 0], theta_r: 0.0, theta_t: 0.0}  # [m], [rad], [rad]; angles optional
    goal: {position: [12, 0], tolerance: 0.3}       # [m]; tolerance optional, > 0
    obstacles:                 # optional; state at t = 0
      - {position: [5, 3], velocity: [0, -0.3], radius: 0.3}  # [m], [m/s] (optional), [m] >= 0
        motion: {type: constant}            # optional (fpmpc.sim.motion): constant (the default),
        #  {type: waypoints, points: [[t, x, y], ...]}  [s, m, m]; position optional, no velocity
        #  {type: weave, amplitude: 0.5, period: 4.0}   [m], [s]; a sinusoid across the velocity
        #  {type: orca | social_force, goals: [[x, y], ...], speed: 0.5, sees_robot: true,
        #   dwell: 0.0, loop: false}  [m], [m/s], [s]; reactive pedestrians (fpmpc.sim.reactive)
    walls:                     # optional; static capsules
      - {from: [0, 2], to: [10, 2], thickness: 0.2}  # [m]
    sensing: {position_noise: 0.0, velocity: known, latency: 0.0, seed: 0}  # optional, see
    #                            fpmpc.sim.sensing (also process_noise, initial_velocity_std, ...)
    reactive: {arrival_tolerance: 0.2, orca: {...}, social_force: {...}}  # optional: the reactive
    #                            models' parameters (fpmpc.sim.reactive.ReactiveSettings)
    duration: 60.0             # [s] optional, > 0; the run ends as a timeout after it
    controller: {}             # optional overrides of ControllerParams fields, by name

Sizes are limited (``MAX_ROBOT_SIZE``, ``MAX_COORDINATE``, ``MAX_SPEED``, ``MAX_DURATION``,
``MAX_OBSTACLES``, the same as an observation's, ``MAX_WALLS``, ``MAX_WAYPOINTS``,
``MAX_FILE_BYTES``), and the limits are checked before item-by-item validation, so an absurd file
fails at once. A start whose rectangle touches an
obstacle or a wall, and a goal inside a wall, are errors too.
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass, field
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator
from pydantic_core import PydanticCustomError

from fpmpc.errors import ObservationError, ParameterError, ScenarioError
from fpmpc.method.params import ControllerParams, brief
from fpmpc.model.geometry import point_segment_distance
from fpmpc.model.obstacles import MAX_OBSTACLES, Obstacles, Walls
from fpmpc.model.robot import RobotSpec
from fpmpc.sim.motion import ConstantMotion, ObstacleMotion, WaypointsMotion, WeaveMotion
from fpmpc.sim.orca_crowd import OrcaParams
from fpmpc.sim.reactive import CrowdParams, ReactiveMotion, ReactiveSettings
from fpmpc.sim.sensing import MAX_LATENCY, SensingSpec
from fpmpc.sim.social_force import SocialForceParams

F = NDArray[np.float64]

SCHEMA_VERSION = 1
MAX_ROBOT_SIZE = 100.0  # [m] upper bound on robot width and depth, obstacle radius, wall thickness
MAX_COORDINATE = 1.0e6  # [m] upper bound on |x| and |y| of every position
MAX_SPEED = 100.0  # [m/s] upper bound on each component of a velocity, and on the robot's speed
MAX_DURATION = 86_400.0  # [s] longest run (a day)
MAX_WALLS = 1000  # [-] most walls in one scenario
MAX_WAYPOINTS = 10_000  # [-] most points of one waypoint motion
MAX_FILE_BYTES = 10_000_000  # [B] largest scenario file read
_ROBOT = RobotSpec()
_SENSING = SensingSpec()
_REACTIVE = ReactiveSettings()
_VECTOR_FIELDS = ("position", "velocity", "from", "to")
MOTION_TYPES = ("constant", "waypoints", "weave", "orca", "social_force")
MAX_GOALS = 1000  # [-] most goals of one reactive obstacle


# --------------------------------------------------------------------------- schema (pydantic)


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


Coordinate = Annotated[float, Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
Vec2 = Annotated[list[Coordinate], Field(min_length=2, max_length=2)]
Velocity = Annotated[list[Annotated[float, Field(ge=-MAX_SPEED, le=MAX_SPEED)]],
                     Field(min_length=2, max_length=2)]
Waypoint = Annotated[list[Coordinate], Field(min_length=3, max_length=3)]  # [t, x, y]


class _Robot(_Model):
    width: float = Field(_ROBOT.width, gt=0, le=MAX_ROBOT_SIZE)
    depth: float = Field(_ROBOT.depth, gt=0, le=MAX_ROBOT_SIZE)
    speed: float = Field(_ROBOT.speed, gt=0, le=MAX_SPEED)


class _Start(_Model):
    position: Vec2
    theta_r: float = 0.0
    theta_t: float = 0.0


class _Goal(_Model):
    position: Vec2
    tolerance: float = Field(0.3, gt=0)


class _Constant(_Model):
    type: Literal["constant"]


class _Waypoints(_Model):
    type: Literal["waypoints"]
    points: list[Waypoint] = Field(min_length=1, max_length=MAX_WAYPOINTS)


class _Weave(_Model):
    type: Literal["weave"]
    amplitude: float = Field(ge=0, le=MAX_ROBOT_SIZE)
    period: float = Field(gt=0, le=MAX_DURATION)


class _Reactive(_Model):
    goals: list[Vec2] = Field(min_length=1, max_length=MAX_GOALS)  # [m] visited in order
    speed: float = Field(gt=0, le=MAX_SPEED)  # [m/s] preferred walking speed
    sees_robot: bool = True  # reacts to the robot
    dwell: float = Field(0.0, ge=0, le=MAX_DURATION)  # [s] standing at each goal
    loop: bool = False  # after the last goal, the first again (a patrol)


class _Orca(_Reactive):
    type: Literal["orca"]


class _SocialForce(_Reactive):
    type: Literal["social_force"]


Motion = Annotated[_Constant | _Waypoints | _Weave | _Orca | _SocialForce, Field(discriminator="type")]


class _Obstacle(_Model):
    position: Vec2 | None = None  # required unless the motion is waypoints
    velocity: Velocity | None = None  # default [0, 0]; not with waypoints
    radius: float = Field(ge=0, le=MAX_ROBOT_SIZE)
    motion: Motion | None = None  # default constant

    @field_validator("motion", mode="before")
    @classmethod
    def _known_type(cls, v: Any) -> Any:
        # Checked here rather than by the union, whose message would hold the whole (any) value.
        if isinstance(v, dict) and "type" in v and not (isinstance(v["type"], str)
                                                        and v["type"] in MOTION_TYPES):
            raise PydanticCustomError("motion_type", "unknown motion type", {"tag": brief(v["type"])})
        return v


class _Wall(_Model):
    start: Vec2 = Field(alias="from")
    to: Vec2
    thickness: float = Field(gt=0, le=MAX_ROBOT_SIZE)


class _OrcaParams(_Model):
    neighbor_dist: float = Field(_REACTIVE.orca.neighbor_dist, gt=0, le=MAX_COORDINATE)
    max_neighbors: int = Field(_REACTIVE.orca.max_neighbors, ge=1, le=1000)
    time_horizon: float = Field(_REACTIVE.orca.time_horizon, gt=0, le=MAX_DURATION)
    time_horizon_obst: float = Field(_REACTIVE.orca.time_horizon_obst, gt=0, le=MAX_DURATION)


class _SocialForceParams(_Model):
    tau: float = Field(_REACTIVE.social_force.tau, gt=0, le=MAX_DURATION)
    V0: float = Field(_REACTIVE.social_force.V0, ge=0, le=1e6)
    sigma: float = Field(_REACTIVE.social_force.sigma, gt=0, le=MAX_ROBOT_SIZE)
    step_time: float = Field(_REACTIVE.social_force.step_time, ge=0, le=MAX_DURATION)
    U0: float = Field(_REACTIVE.social_force.U0, ge=0, le=1e6)
    R: float = Field(_REACTIVE.social_force.R, gt=0, le=MAX_ROBOT_SIZE)
    robot_strength: float = Field(_REACTIVE.social_force.robot_strength, ge=0, le=1e6)
    robot_range: float = Field(_REACTIVE.social_force.robot_range, gt=0, le=MAX_ROBOT_SIZE)
    view_angle: float = Field(_REACTIVE.social_force.view_angle, ge=0, le=180)
    behind_weight: float = Field(_REACTIVE.social_force.behind_weight, ge=0, le=1)
    max_speed_factor: float = Field(_REACTIVE.social_force.max_speed_factor, gt=0, le=100)
    time_step: float = Field(_REACTIVE.social_force.time_step, ge=1e-3, le=1.0)


class _ReactiveParams(_Model):
    arrival_tolerance: float = Field(_REACTIVE.crowd.arrival_tolerance, gt=0, le=MAX_ROBOT_SIZE)
    orca: _OrcaParams | None = None
    social_force: _SocialForceParams | None = None


class _Sensing(_Model):
    position_noise: float = Field(_SENSING.position_noise, ge=0, le=MAX_ROBOT_SIZE)
    velocity: Literal["known", "estimated"] = "known"
    latency: float = Field(_SENSING.latency, ge=0, le=MAX_LATENCY)
    seed: int = Field(_SENSING.seed, ge=0, le=2**63 - 1)
    process_noise: float = Field(_SENSING.process_noise, gt=0, le=1e6)
    initial_velocity_std: float = Field(_SENSING.initial_velocity_std, gt=0, le=MAX_SPEED)
    min_measurement_std: float = Field(_SENSING.min_measurement_std, gt=0, le=MAX_ROBOT_SIZE)


class _Scenario(_Model):
    version: int | None = None
    name: str
    description: str = ""
    robot: _Robot | None = None
    start: _Start
    goal: _Goal
    obstacles: list[_Obstacle] | None = None
    walls: list[_Wall] | None = None
    sensing: _Sensing | None = None
    reactive: _ReactiveParams | None = None
    duration: float = Field(60.0, gt=0, le=MAX_DURATION)
    controller: dict[str, Any] | None = None

    @field_validator("version", mode="before")
    @classmethod
    def _known_version(cls, v: Any) -> Any:
        if v is not None and (type(v) is not int or v != SCHEMA_VERSION):
            raise ValueError(f"unsupported schema version {brief(v)}; only {SCHEMA_VERSION} is known")
        return v

    @field_validator("name")
    @classmethod
    def _non_empty(cls, v: str) -> str:
        if not v.strip():
            raise ValueError("must be a non-empty string")
        if not _encodable(v).isprintable():
            raise ValueError(f"must not hold line breaks or control characters (got {brief(v)})")
        return v

    @field_validator("description")
    @classmethod
    def _text(cls, v: str) -> str:
        return _encodable(v)


def _encodable(v: str) -> str:
    try:
        v.encode("utf-8")
    except UnicodeEncodeError:
        raise ValueError(f"not valid text (got {brief(v)})") from None
    return v


# The model that validates each level of the mapping, by the loc's key names (indices dropped).
_LEVELS: dict[tuple[str, ...], type[_Model]] = {
    (): _Scenario,
    ("robot",): _Robot,
    ("start",): _Start,
    ("goal",): _Goal,
    ("obstacles",): _Obstacle,
    ("obstacles", "motion", "constant"): _Constant,
    ("obstacles", "motion", "waypoints"): _Waypoints,
    ("obstacles", "motion", "weave"): _Weave,
    ("obstacles", "motion", "orca"): _Orca,
    ("obstacles", "motion", "social_force"): _SocialForce,
    ("reactive",): _ReactiveParams,
    ("reactive", "orca"): _OrcaParams,
    ("reactive", "social_force"): _SocialForceParams,
    ("walls",): _Wall,
    ("sensing",): _Sensing,
}


def _keys(model: type[_Model]) -> list[str]:
    """The keys a level accepts, as written in files (aliases)."""
    return [f.alias or name for name, f in model.model_fields.items()]


def _strip_tags(loc: tuple[Any, ...]) -> tuple[Any, ...]:
    """Drop the union tag pydantic inserts after ``motion`` (``motion.weave.period`` -> ``motion.period``)."""
    out: list[Any] = []
    for i, part in enumerate(loc):
        if i and loc[i - 1] == "motion" and part in MOTION_TYPES:
            continue
        out.append(part)
    return tuple(out)


# --------------------------------------------------------------------------- error messages


def _path(loc: tuple[Any, ...]) -> str:
    """``('obstacles', 1, 'radius')`` -> ``'obstacles[1].radius'``; ``()`` -> ``'scenario'``."""
    out = ""
    for part in loc:
        part = part if isinstance(part, int) else _name(str(part))
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out or "scenario"


def _name(key: str) -> str:
    """A key as shown in a path: one line, at most 40 characters."""
    key = " ".join(key.split())
    return key if len(key) <= 40 else key[:37] + "..."


def _suggest(key: str, allowed: list[str]) -> str:
    """``did you mean 'x'?`` for the closest allowed key, else the list of allowed keys."""
    close = difflib.get_close_matches(key[:100], allowed, n=1)
    return f"did you mean {close[0]!r}?" if close else "allowed keys: " + ", ".join(allowed)


def _value(value: Any) -> str:
    """A bounded ``repr(value)``; huge integers (whose repr may be refused) by their size."""
    return brief(value)


def _show(value: Any) -> str:
    """A short description of an offending input, for ``(got ...)``."""
    if isinstance(value, list | tuple):
        return f"a list of {len(value)}"
    if type(value) is int and value.bit_length() > 63:
        return _value(value)
    if isinstance(value, dict):
        return f"a mapping of {len(value)} keys"
    text = brief(value)
    text = text if len(text) <= 40 else text[:37] + "..."
    return f"{type(value).__name__} {text}"


def _describe(err: Any) -> str:
    """One readable line for one pydantic error, starting with the field path."""
    raw_loc, kind, value = tuple(err["loc"]), err["type"], err.get("input")
    ctx = err.get("ctx") or {}
    if kind == "extra_forbidden":
        names = tuple(p for p in raw_loc[:-1] if isinstance(p, str))
        allowed = _keys(_LEVELS[names]) if names in _LEVELS else []
        return f"{_path(_strip_tags(raw_loc))}: unknown key; {_suggest(str(raw_loc[-1]), allowed)}"
    loc = _strip_tags(raw_loc)
    if kind == "motion_type":
        return (f"{_path(loc)}.type: unknown motion type {ctx.get('tag')}; use one of "
                f"{', '.join(MOTION_TYPES)}")
    if kind == "union_tag_invalid":
        return (f"{_path(loc)}.type: unknown motion type {ctx.get('tag')!r}; use one of "
                f"{', '.join(MOTION_TYPES)}")
    if kind == "union_tag_not_found":
        return f"{_path(loc)}.type: required key missing (one of {', '.join(MOTION_TYPES)})"
    if kind == "literal_error":
        return f"{_path(loc)}: must be one of {ctx.get('expected', '')} (got {_show(value)})"
    if kind == "invalid_key" or (kind == "string_type" and loc[-2:-1] and loc[-1] == "[key]"):
        key, loc = (loc[-1], loc[:-1]) if kind == "invalid_key" else (loc[-2], loc[:-2])
        return f"{_path(loc)}: key {brief(key)} is not a string"
    where = _path(loc)
    if kind in ("list_type", "too_short", "too_long") and loc and loc[-1] in _VECTOR_FIELDS:
        return f"{where}: expected 2 numbers (got {_show(value)})"
    if kind == "float_type" and type(value) is int:
        return f"{where}: number out of range (got {_value(value)})"
    messages = {
        "missing": "required key missing",
        "greater_than": f"must be > {ctx.get('gt', 0):g} (got {_value(value)})",
        "greater_than_equal": f"must be >= {ctx.get('ge', 0):g} (got {_value(value)})",
        "less_than_equal": f"must be <= {ctx.get('le', 0):g} (got {_value(value)})",
        "finite_number": f"must be a finite number (got {_value(value)})",
        "float_type": f"expected a number (got {_show(value)})",
        "int_type": f"expected an integer (got {_show(value)})",
        "string_type": f"expected a string (got {_show(value)})",
        "list_type": f"expected a list (got {_show(value)})",
        "too_short": f"expected at least {ctx.get('min_length')} items (got {_show(value)})",
        "too_long": f"expected at most {ctx.get('max_length')} items (got {_show(value)})",
        "model_type": f"expected a mapping (got {_show(value)})",
        "dict_type": f"expected a mapping (got {_show(value)})",
        "value_error": str(err["msg"]).removeprefix("Value error, "),
    }
    return _one_line(f"{where}: {messages.get(kind, err['msg'])}")


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _first_error(exc: ValidationError) -> str:
    # An unknown key usually explains a "missing" one next to it (a typo): report it first.
    errors = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")
    more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
    return _describe(errors[0]) + more


# --------------------------------------------------------------------------- the scenario


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario. Compares by value (``source`` excluded); not hashable."""

    name: str
    description: str
    robot: RobotSpec
    start: F  # [X, Y, theta_r, theta_t] ([m], [m], [rad], [rad]), shape (4,)
    goal: F  # [m] goal position, shape (2,)
    goal_tolerance: float  # [m] the goal is reached within this distance
    obstacles: Obstacles  # at t = 0 (positions, velocities, radii)
    duration: float  # [s] the run ends as a timeout after this
    controller: ControllerParams  # defaults with the overrides applied
    controller_overrides: dict[str, Any] = field(default_factory=dict)  # as written in the scenario
    source: str | None = None  # file path or built-in name it came from
    motion: ObstacleMotion | None = None  # how the obstacles really move (None: constant velocity)
    walls: Walls = field(default_factory=Walls.empty)  # static walls
    sensing: SensingSpec = field(default_factory=SensingSpec)  # how the controller perceives obstacles
    reactive: ReactiveSettings = field(default_factory=ReactiveSettings)  # the reactive models' parameters

    def __post_init__(self) -> None:
        if self.motion is None:
            object.__setattr__(self, "motion", ObstacleMotion.constant(self.obstacles.positions,
                                                                       self.obstacles.velocities))

    @property
    def is_reactive(self) -> bool:
        """True when an obstacle reacts (``orca``, ``social_force``): the obstacles' future is then
        simulated with the run (:class:`fpmpc.sim.world.ReactiveWorld`), not known in advance."""
        return self.true_motion.is_reactive

    @property
    def true_motion(self) -> ObstacleMotion:
        """The obstacles' real motion (the controller only ever sees what its sensing gives it)."""
        assert self.motion is not None
        return self.motion

    def obstacles_at(self, t: float | F) -> F:
        """True obstacle centres at time(s) ``t`` [s]: (J, 2), or (M, J, 2) for M times [m]."""
        return self.true_motion.positions(t)

    def velocities_at(self, t: float | F) -> F:
        """True obstacle velocities at time(s) ``t`` [s]: (J, 2), or (M, J, 2) [m/s]."""
        return self.true_motion.velocities(t)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scenario):
            return NotImplemented
        return (
            self.robot == other.robot
            and self.controller == other.controller
            and scenario_to_dict(self) == scenario_to_dict(other)
        )

    __hash__ = None  # type: ignore[assignment]


def _frozen(values: ArrayLike) -> F:
    arr = np.array(values, dtype=float)
    arr.flags.writeable = False
    return arr


def _controller(overrides: dict[str, Any]) -> ControllerParams:
    """``ControllerParams()`` with ``overrides``; every failure names ``controller.<key>``."""
    defaults = ControllerParams()
    names = ControllerParams.field_names()
    clean: dict[str, Any] = {}
    for key, value in overrides.items():
        if key not in names:
            raise ScenarioError(f"controller.{_name(key)}: unknown key; {_suggest(key, names)}")
        if type(value) is int and value.bit_length() > 63:
            raise ScenarioError(f"controller.{key}: number out of range (got {_show(value)})")
        if type(value) is int and isinstance(getattr(defaults, key), float):
            value = float(value)
        clean[key] = value
    try:
        return defaults.replace(**clean)
    except ParameterError as exc:
        raise ScenarioError(str(exc)) from None


def _check_start_clear(robot: RobotSpec, start: F, obstacles: Obstacles) -> None:
    """Raise if the robot's rectangle at the start pose touches an obstacle at t = 0."""
    if obstacles.count == 0:
        return
    with np.errstate(all="ignore"):
        clearance = robot.rectangle_clearance(start, obstacles.positions, obstacles.radii)
    touching = np.flatnonzero(clearance <= 0.0)
    if touching.size:
        j = int(touching[0])
        raise ScenarioError(
            f"obstacles[{j}]: touches the robot at the start (clearance {clearance[j]:.3g} m)"
        )


def scenario_from_dict(data: dict[str, Any], source: str | None = None) -> Scenario:
    """Validate a schema-v1 mapping and build the :class:`Scenario`.

    Raises :class:`ScenarioError` naming the first offending field; when ``source`` is given it is
    appended to the message as ``(in <source>)``.
    """
    try:
        return _build(data, source)
    except ScenarioError as exc:
        if source is None:
            raise
        raise ScenarioError(f"{exc} (in {source})") from None


def _check_counts(data: Any) -> None:
    """Refuse absurd sizes before validating item by item (a clear limit, not minutes of work)."""
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario: expected a mapping (got {_show(data)})")
    for key, limit in (("obstacles", MAX_OBSTACLES), ("walls", MAX_WALLS)):
        items = data.get(key)
        if isinstance(items, list) and len(items) > limit:
            raise ScenarioError(f"{key}: at most {limit} allowed (got {len(items)})")


def _build(data: dict[str, Any], source: str | None) -> Scenario:
    _check_counts(data)
    try:
        m = _Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(_first_error(exc)) from None
    try:
        robot = RobotSpec(**(m.robot.model_dump() if m.robot else {}))
    except ParameterError as exc:
        raise ScenarioError(str(exc)) from None
    overrides = dict(m.controller or {})
    controller = _controller(overrides)
    obs = m.obstacles or []
    motion = ObstacleMotion([_motion(j, o) for j, o in enumerate(obs)])
    try:
        obstacles = Obstacles.from_arrays(*motion.at_start(), [o.radius for o in obs])
        walls = Walls.from_arrays([w.start for w in m.walls or []], [w.to for w in m.walls or []],
                                  [w.thickness for w in m.walls or []])
    except ObservationError as exc:  # not expected after the checks above; still a scenario error
        raise ScenarioError(str(exc)) from None
    try:
        sensing = SensingSpec(**(m.sensing.model_dump() if m.sensing else {}))
    except ParameterError as exc:
        raise ScenarioError(str(exc)) from None
    reactive = _reactive_settings(m.reactive)
    start = _frozen([*m.start.position, m.start.theta_r, m.start.theta_t])
    goal = _frozen(m.goal.position)
    _check_start_clear(robot, start, obstacles)
    _check_walls(robot, start, goal, walls)
    return Scenario(
        name=m.name,
        description=m.description,
        robot=robot,
        start=start,
        goal=goal,
        goal_tolerance=m.goal.tolerance,
        obstacles=obstacles,
        duration=m.duration,
        controller=controller,
        controller_overrides=overrides,
        source=source,
        motion=motion,
        walls=walls,
        sensing=sensing,
        reactive=reactive,
    )


def _reactive_settings(r: _ReactiveParams | None) -> ReactiveSettings:
    if r is None:
        return ReactiveSettings()
    try:
        return ReactiveSettings(CrowdParams(r.arrival_tolerance),
                                OrcaParams(**r.orca.model_dump()) if r.orca else OrcaParams(),
                                SocialForceParams(**r.social_force.model_dump()) if r.social_force
                                else SocialForceParams())
    except ParameterError as exc:
        raise ScenarioError(str(exc)) from None


def _motion(j: int, o: _Obstacle) -> ConstantMotion | WaypointsMotion | WeaveMotion | ReactiveMotion:
    """The true motion of obstacle ``j``; errors name ``obstacles[j].<field>``."""
    where = f"obstacles[{j}]"
    kind = o.motion.type if o.motion is not None else "constant"
    try:
        if isinstance(o.motion, _Waypoints):
            first = o.motion.points[0]
            if o.velocity is not None:
                raise ScenarioError(f"{where}.velocity: not allowed with waypoints motion "
                                    "(the points give the velocity)")
            if o.position is not None and not np.allclose(o.position, first[1:], rtol=0, atol=1e-9):
                raise ScenarioError(f"{where}.position: must equal the first waypoint {first[1:]} "
                                    "(or be left out)")
            points = np.array(o.motion.points, dtype=float)
            _check_waypoint_speeds(where, points)
            return WaypointsMotion(points)
        if o.position is None:
            raise ScenarioError(f"{where}.position: required key missing")
        velocity = o.velocity if o.velocity is not None else [0.0, 0.0]
        if isinstance(o.motion, _Orca | _SocialForce):
            return ReactiveMotion(o.motion.type, o.position, velocity, o.motion.goals, o.motion.speed,
                                  o.motion.sees_robot, o.motion.dwell, o.motion.loop)
        if isinstance(o.motion, _Weave):
            swing = 2.0 * np.pi * o.motion.amplitude / o.motion.period  # [m/s] peak lateral speed
            if swing > MAX_SPEED:
                raise ScenarioError(f"{where}.motion.period: too short for the amplitude (a lateral speed "
                                    f"of {swing:.3g} m/s; at most {MAX_SPEED:g} m/s)")
            return WeaveMotion(o.position, velocity, o.motion.amplitude, o.motion.period)
        return ConstantMotion(o.position, velocity)
    except ParameterError as exc:
        text = str(exc)
        if text.startswith("motion.velocity:"):  # a weave's velocity is the obstacle's own key
            raise ScenarioError(f"{where}.{text.removeprefix('motion.')}") from None
        raise ScenarioError(f"{where}.{text}" if text.startswith("motion.") else
                            f"{where}.motion ({kind}): {text}") from None


def _check_waypoint_speeds(where: str, points: F) -> None:
    """Raise if a waypoint segment implies a velocity component above ``MAX_SPEED``."""
    dt = np.diff(points[:, 0])
    rising = dt > 0.0  # times that do not increase are reported by WaypointsMotion
    with np.errstate(all="ignore"):
        speed = np.abs(np.diff(points[:, 1:], axis=0)).max(axis=1, initial=0.0) / np.where(rising, dt, 1.0)
    fast = np.flatnonzero(rising & (speed > MAX_SPEED))
    if fast.size:
        i = int(fast[0]) + 1
        raise ScenarioError(f"{where}.motion.points: rows {i - 1} to {i} need a speed of {speed[i - 1]:.3g} "
                            f"m/s; at most {MAX_SPEED:g} m/s per axis")


def _check_walls(robot: RobotSpec, start: F, goal: F, walls: Walls) -> None:
    """Raise if the robot at the start touches a wall, or the goal lies inside one."""
    if walls.count == 0:
        return
    gap = robot.wall_clearance(start, walls.starts, walls.ends, walls.radii)
    touching = np.flatnonzero(gap <= 0.0)
    if touching.size:
        w = int(touching[0])
        raise ScenarioError(f"walls[{w}]: touches the robot at the start (clearance {gap[w]:.3g} m)")
    inside = np.flatnonzero(point_segment_distance(goal, walls.starts, walls.ends) <= walls.radii)
    if inside.size:
        raise ScenarioError(f"goal.position: inside walls[{int(inside[0])}]")


def scenario_to_dict(s: Scenario) -> dict[str, Any]:
    """The schema-v1 mapping of ``s`` (plain Python values, ready for ``yaml.safe_dump``)."""
    o = s.obstacles
    return {
        "version": SCHEMA_VERSION,
        "name": s.name,
        "description": s.description,
        "robot": {"width": s.robot.width, "depth": s.robot.depth, "speed": s.robot.speed},
        "start": {
            "position": s.start[:2].tolist(),
            "theta_r": float(s.start[2]),
            "theta_t": float(s.start[3]),
        },
        "goal": {"position": s.goal.tolist(), "tolerance": s.goal_tolerance},
        "obstacles": [
            _obstacle_dict(p, v, float(r), m)
            for p, v, r, m in zip(o.positions, o.velocities, o.radii, s.true_motion.motions, strict=True)
        ],
        **({"walls": [{"from": a.tolist(), "to": b.tolist(), "thickness": float(t)}
                      for a, b, t in zip(s.walls.starts, s.walls.ends, s.walls.thickness, strict=True)]}
           if s.walls.count else {}),
        **({"sensing": dataclasses.asdict(s.sensing)} if s.sensing != SensingSpec() else {}),
        **({"reactive": _reactive_dict(s.reactive)} if s.reactive != ReactiveSettings() else {}),
        "duration": s.duration,
        "controller": dict(s.controller_overrides),
    }


def _reactive_dict(r: ReactiveSettings) -> dict[str, Any]:
    return {"arrival_tolerance": r.crowd.arrival_tolerance, "orca": dataclasses.asdict(r.orca),
            "social_force": dataclasses.asdict(r.social_force)}


def _obstacle_dict(p: F, v: F, radius: float, motion: Any) -> dict[str, Any]:
    if isinstance(motion, WaypointsMotion):
        return {"radius": radius, "motion": motion.to_dict()}
    if isinstance(motion, ReactiveMotion):
        return {"position": motion.p0.tolist(), "velocity": motion.v0.tolist(), "radius": radius,
                "motion": motion.to_dict()}
    # constant and weave motions keep their own t = 0 position and mean velocity
    out: dict[str, Any] = {"position": motion.p0.tolist(), "velocity": motion.v.tolist(), "radius": radius}
    if not isinstance(motion, ConstantMotion):
        out["motion"] = motion.to_dict()
    return out


# --------------------------------------------------------------------------- files and built-ins


def _parse_yaml(text: str, filename: str) -> dict[str, Any]:
    """``yaml.safe_load`` whose failures, and a non-mapping top level, are ScenarioErrors."""
    try:
        data = yaml.safe_load(text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{filename}, line {mark.line + 1}, column {mark.column + 1}" if mark else filename
        raise ScenarioError(_one_line(f"{where}: invalid YAML: {exc.problem or exc.context}")) from None
    except yaml.YAMLError as exc:
        raise ScenarioError(_one_line(f"{filename}: invalid YAML: {exc}")) from None
    except RecursionError:
        raise ScenarioError(f"{filename}: invalid YAML: nested too deeply") from None
    except ValueError as exc:  # e.g. an integer of more digits than Python converts
        raise ScenarioError(_one_line(f"{filename}: invalid YAML: {exc}")) from None
    if not isinstance(data, dict):
        got = "an empty document" if data is None else type(data).__name__
        raise ScenarioError(f"{filename}: the top level must be a mapping (got {got})")
    return data


def _read(file: Path | Traversable) -> dict[str, Any]:
    try:
        if isinstance(file, Path) and file.stat().st_size > MAX_FILE_BYTES:
            raise ScenarioError(f"{file}: larger than the {MAX_FILE_BYTES // 1_000_000} MB a scenario "
                                f"file may have ({file.stat().st_size} bytes)")
        text = file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{file}: cannot read: {exc}") from None
    return _parse_yaml(text, str(file))


def _builtin_dir() -> Traversable:
    """The package's ``scenarios/`` folder (tests may monkeypatch this)."""
    return resources.files("fpmpc").joinpath("scenarios")


def _builtin_files() -> dict[str, Traversable]:
    folder = _builtin_dir()
    if not folder.is_dir():
        return {}
    files = [f for f in folder.iterdir() if f.name.endswith(".yaml") and f.is_file()]
    return {f.name.removesuffix(".yaml"): f for f in sorted(files, key=lambda f: f.name)}


def builtin_scenarios() -> dict[str, str]:
    """Built-in scenario name -> its description, sorted by name."""
    out = {}
    for name, file in _builtin_files().items():
        description = _read(file).get("description", "")
        out[name] = description if isinstance(description, str) else ""
    return out


def _is_file(path: Path) -> bool:
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def load_scenario(source: str | Path) -> Scenario:
    """Load a scenario from a YAML file path, or by the name of a built-in scenario."""
    path = Path(source)
    if _is_file(path):
        return scenario_from_dict(_read(path), source=str(path))
    name = str(source)
    builtins = _builtin_files()
    if isinstance(source, str) and name in builtins:
        return scenario_from_dict(_read(builtins[name]), source=name)
    listing = ", ".join(builtins) or "none installed"
    if isinstance(source, Path) or path.suffix in (".yaml", ".yml") or len(path.parts) > 1:
        raise ScenarioError(f"{name}: no such scenario file (built-in scenarios: {listing})")
    close = difflib.get_close_matches(name, list(builtins), n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise ScenarioError(
        f"unknown scenario {name!r}: neither an existing file nor a built-in scenario{hint} "
        f"(built-in scenarios: {listing})"
    )
