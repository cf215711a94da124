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
    obstacles:                 # optional; state at t = 0, constant velocity
      - {position: [5, 3], velocity: [0, -0.3], radius: 0.3}  # [m], [m/s] (optional), [m] >= 0
    duration: 60.0             # [s] optional, > 0; the run ends as a timeout after it
    controller: {}             # optional overrides of ControllerParams fields, by name

Robot sizes are further limited to at most ``MAX_ROBOT_SIZE`` metres.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from fpmpc.errors import ParameterError, ScenarioError
from fpmpc.obstacles import Obstacles
from fpmpc.params import ControllerParams
from fpmpc.robot import RobotSpec

F = NDArray[np.float64]

SCHEMA_VERSION = 1
MAX_ROBOT_SIZE = 100.0  # [m] upper bound on robot width and depth
_ROBOT = RobotSpec()
_VECTOR_FIELDS = ("position", "velocity")


# --------------------------------------------------------------------------- schema (pydantic)


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


Vec2 = Annotated[list[float], Field(min_length=2, max_length=2)]


class _Robot(_Model):
    width: float = Field(_ROBOT.width, gt=0, le=MAX_ROBOT_SIZE)
    depth: float = Field(_ROBOT.depth, gt=0, le=MAX_ROBOT_SIZE)
    speed: float = Field(_ROBOT.speed, gt=0)


class _Start(_Model):
    position: Vec2
    theta_r: float = 0.0
    theta_t: float = 0.0


class _Goal(_Model):
    position: Vec2
    tolerance: float = Field(0.3, gt=0)


class _Obstacle(_Model):
    position: Vec2
    velocity: Vec2 = Field(default_factory=lambda: [0.0, 0.0])
    radius: float = Field(ge=0)


class _Scenario(_Model):
    version: int | None = None
    name: str
    description: str = ""
    robot: _Robot | None = None
    start: _Start
    goal: _Goal
    obstacles: list[_Obstacle] | None = None
    duration: float = Field(60.0, gt=0)
    controller: dict[str, Any] | None = None

    @field_validator("version", mode="before")
    @classmethod
    def _known_version(cls, v: Any) -> Any:
        if v is not None and (type(v) is not int or v != SCHEMA_VERSION):
            raise ValueError(f"unsupported schema version {v!r}; only {SCHEMA_VERSION} is known")
        return v

    @field_validator("name")
    @classmethod
    def _non_empty(cls, v: str) -> str:
        if not v.strip():
            raise ValueError("must be a non-empty string")
        return v


# The model that validates each level of the mapping, by the loc's key names (indices dropped).
_LEVELS: dict[tuple[str, ...], type[_Model]] = {
    (): _Scenario,
    ("robot",): _Robot,
    ("start",): _Start,
    ("goal",): _Goal,
    ("obstacles",): _Obstacle,
}


# --------------------------------------------------------------------------- error messages


def _path(loc: tuple[Any, ...]) -> str:
    """``('obstacles', 1, 'radius')`` -> ``'obstacles[1].radius'``; ``()`` -> ``'scenario'``."""
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "scenario"


def _suggest(key: str, allowed: list[str]) -> str:
    """``did you mean 'x'?`` for the closest allowed key, else the list of allowed keys."""
    close = difflib.get_close_matches(key, allowed, n=1)
    return f"did you mean {close[0]!r}?" if close else "allowed keys: " + ", ".join(allowed)


def _value(value: Any) -> str:
    """``repr(value)``, except for huge integers (whose repr may even be refused)."""
    if type(value) is int and value.bit_length() > 63:
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
    return repr(value)


def _show(value: Any) -> str:
    """A short description of an offending input, for ``(got ...)``."""
    if isinstance(value, list | tuple):
        return f"a list of {len(value)}"
    if type(value) is int and value.bit_length() > 63:
        return _value(value)
    text = repr(value)
    text = text if len(text) <= 40 else text[:37] + "..."
    return f"{type(value).__name__} {text}"


def _describe(err: Any) -> str:
    """One readable line for one pydantic error, starting with the field path."""
    loc, kind, value = tuple(err["loc"]), err["type"], err.get("input")
    ctx = err.get("ctx") or {}
    if kind == "extra_forbidden":
        names = tuple(p for p in loc[:-1] if isinstance(p, str))
        allowed = list(_LEVELS[names].model_fields) if names in _LEVELS else []
        return f"{_path(loc)}: unknown key; {_suggest(str(loc[-1]), allowed)}"
    if kind == "invalid_key" or (kind == "string_type" and loc[-2:-1] and loc[-1] == "[key]"):
        key, loc = (loc[-1], loc[:-1]) if kind == "invalid_key" else (loc[-2], loc[:-2])
        return f"{_path(loc)}: key {key!r} is not a string"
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
        "model_type": f"expected a mapping (got {_show(value)})",
        "dict_type": f"expected a mapping (got {_show(value)})",
        "value_error": str(err["msg"]).removeprefix("Value error, "),
    }
    return f"{where}: {messages.get(kind, err['msg'])}"


def _first_error(exc: ValidationError) -> str:
    errors = exc.errors()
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
    obstacles: Obstacles  # at t = 0
    duration: float  # [s] the run ends as a timeout after this
    controller: ControllerParams  # defaults with the overrides applied
    controller_overrides: dict[str, Any] = field(default_factory=dict)  # as written in the scenario
    source: str | None = None  # file path or built-in name it came from

    def obstacles_at(self, t: float) -> F:
        """Obstacle centres at time ``t`` [s] under constant velocity, shape (J, 2) [m]."""
        return self.obstacles.at(float(t))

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
            raise ScenarioError(f"controller.{key}: unknown key; {_suggest(key, names)}")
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


def _build(data: dict[str, Any], source: str | None) -> Scenario:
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
    obstacles = Obstacles.from_arrays(
        [o.position for o in obs], [o.velocity for o in obs], [o.radius for o in obs]
    )
    start = _frozen([*m.start.position, m.start.theta_r, m.start.theta_t])
    _check_start_clear(robot, start, obstacles)
    return Scenario(
        name=m.name,
        description=m.description,
        robot=robot,
        start=start,
        goal=_frozen(m.goal.position),
        goal_tolerance=m.goal.tolerance,
        obstacles=obstacles,
        duration=m.duration,
        controller=controller,
        controller_overrides=overrides,
        source=source,
    )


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
            {"position": p.tolist(), "velocity": v.tolist(), "radius": float(r)}
            for p, v, r in zip(o.positions, o.velocities, o.radii, strict=True)
        ],
        "duration": s.duration,
        "controller": dict(s.controller_overrides),
    }


# --------------------------------------------------------------------------- files and built-ins


def _parse_yaml(text: str, filename: str) -> dict[str, Any]:
    """``yaml.safe_load`` whose failures, and a non-mapping top level, are ScenarioErrors."""
    try:
        data = yaml.safe_load(text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{filename}, line {mark.line + 1}, column {mark.column + 1}" if mark else filename
        raise ScenarioError(f"{where}: invalid YAML: {exc.problem or exc.context}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{filename}: invalid YAML: {exc}") from None
    if not isinstance(data, dict):
        got = "an empty document" if data is None else type(data).__name__
        raise ScenarioError(f"{filename}: the top level must be a mapping (got {got})")
    return data


def _read(file: Path | Traversable) -> dict[str, Any]:
    try:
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
