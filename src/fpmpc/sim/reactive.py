"""Reactive obstacle motion: pedestrians that walk to goals and react to each other and the robot.

A fixed motion (:mod:`fpmpc.sim.motion`) is a function of time alone; a reactive one is not: where a
pedestrian goes next depends on where the others, the walls and the robot are now. A reactive
obstacle's motion therefore holds only what the pedestrian *wants* (its goals, its preferred speed,
whether it sees the robot); where it is at time ``t`` is known only while a run is simulated, by the
stepped crowd simulation of :mod:`fpmpc.sim.world`, which is advanced every control period with the
robot's true state. Two models move them:

* ``type: orca`` (:class:`ReactiveMotion` with ``kind == "orca"``): an agent of an RVO2 simulation
  (:mod:`fpmpc.sim.orca_crowd`), whose preferred velocity points at its current goal;
* ``type: social_force``: Helbing and Molnar's social force model (:mod:`fpmpc.sim.social_force`).

Goals are visited in order. A pedestrian within :attr:`CrowdParams.arrival_tolerance` of its goal has
arrived there: it stands for ``dwell`` seconds (a worker at a station), then heads for the next goal.
After the last goal it stands where it is (still avoiding the others), or, with ``loop``, starts
again from the first goal (a patrol). Standing pedestrians still make way: an ORCA agent's preferred
velocity is then zero, a social-force pedestrian's desired velocity too.

A scenario's ``reactive`` key gives :class:`ReactiveSettings`: the :class:`CrowdParams` both models
share and each model's own parameters.

Nothing here is random, so a scenario gives the same run, bit for bit, every time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.errors import ParameterError
from fpmpc.sim.fields import float_array, hash_key, read_only, scalar, vector
from fpmpc.sim.orca_crowd import OrcaParams
from fpmpc.sim.social_force import SocialForceParams

F = NDArray[np.float64]

__all__ = ["REACTIVE_KINDS", "CrowdParams", "GoalTracker", "ReactiveMotion", "ReactiveSettings"]

#: The ``type`` of a reactive motion's mapping, by model.
REACTIVE_KINDS = ("orca", "social_force")
MAX_GOALS = 1000  # [-] most goals of one reactive obstacle


@dataclass(frozen=True, slots=True, eq=False, init=False, repr=False)
class ReactiveMotion:
    """What a reactive obstacle wants: goals to visit at a preferred speed.

    ``p0`` [m] and ``v0`` [m/s] are its position and velocity at t = 0, ``goals`` (G, 2) [m] the
    points it walks to in order, ``speed`` [m/s] its preferred walking speed, ``dwell`` [s] how long
    it stands at each goal, ``loop`` whether it starts again from the first goal after the last, and
    ``sees_robot`` whether it reacts to the robot at all (an unseen robot is no body to it).
    """

    kinds: ClassVar[tuple[str, ...]] = REACTIVE_KINDS

    kind: str
    p0: F  # [m] (2,)
    v0: F  # [m/s] (2,)
    goals: F  # [m] (G, 2)
    speed: float  # [m/s]
    sees_robot: bool
    dwell: float  # [s]
    loop: bool

    def __init__(self, kind: str, position: ArrayLike, velocity: ArrayLike, goals: ArrayLike,
                 speed: float, sees_robot: bool = True, dwell: float = 0.0, loop: bool = False) -> None:
        if kind not in REACTIVE_KINDS:
            raise ParameterError(f"motion.type: unknown reactive motion {kind!r}; use one of "
                                 f"{', '.join(REACTIVE_KINDS)}")
        g = float_array("motion.goals", goals)
        if g.ndim != 2 or g.shape[1] != 2 or not 1 <= g.shape[0] <= MAX_GOALS:
            raise ParameterError(f"motion.goals: expected 1 to {MAX_GOALS} points [x, y], "
                                 f"got shape {g.shape}")
        if not np.all(np.isfinite(g)):
            raise ParameterError("motion.goals: must be finite numbers")
        sp = scalar("motion.speed", speed)
        if sp <= 0.0:
            raise ParameterError(f"motion.speed: must be > 0 m/s (got {sp!r})")
        dw = scalar("motion.dwell", dwell)
        if dw < 0.0:
            raise ParameterError(f"motion.dwell: must be >= 0 s (got {dw!r})")
        for name, flag in (("sees_robot", sees_robot), ("loop", loop)):
            if not isinstance(flag, bool):
                raise ParameterError(f"motion.{name}: must be true or false (got {flag!r})")
        object.__setattr__(self, "kind", kind)
        object.__setattr__(self, "p0", vector("motion.position", position))
        object.__setattr__(self, "v0", vector("motion.velocity", velocity))
        object.__setattr__(self, "goals", read_only(g))
        object.__setattr__(self, "speed", sp)
        object.__setattr__(self, "sees_robot", sees_robot)
        object.__setattr__(self, "dwell", dw)
        object.__setattr__(self, "loop", loop)

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.kind, "goals": self.goals.tolist(), "speed": self.speed,
                "sees_robot": self.sees_robot, "dwell": self.dwell, "loop": self.loop}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ReactiveMotion):
            return NotImplemented
        return (self.kind == other.kind and self.to_dict() == other.to_dict()
                and np.array_equal(self.p0, other.p0) and np.array_equal(self.v0, other.v0))

    def __hash__(self) -> int:
        return hash((self.kind, hash_key(self.p0, self.v0, self.goals), self.speed, self.sees_robot,
                     self.dwell, self.loop))

    def __repr__(self) -> str:
        return (f"ReactiveMotion({self.kind!r}, position={self.p0.tolist()}, velocity={self.v0.tolist()}, "
                f"goals={self.goals.tolist()}, speed={self.speed!r}, sees_robot={self.sees_robot!r}, "
                f"dwell={self.dwell!r}, loop={self.loop!r})")


@dataclass(frozen=True, slots=True)
class CrowdParams:
    """Settings shared by both reactive models (scenario key ``reactive``)."""

    #: [m] a pedestrian whose centre is this close to its goal has arrived there
    arrival_tolerance: float = 0.2

    def __post_init__(self) -> None:
        v = self.arrival_tolerance
        if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v > 0.0):
            raise ParameterError(f"reactive.arrival_tolerance: must be > 0 m, got {v!r}")


@dataclass(frozen=True, slots=True)
class ReactiveSettings:
    """The reactive models' parameters of a scenario (key ``reactive``)."""

    crowd: CrowdParams = field(default_factory=CrowdParams)
    orca: OrcaParams = field(default_factory=OrcaParams)
    social_force: SocialForceParams = field(default_factory=SocialForceParams)


class GoalTracker:
    """Which goal each of ``K`` reactive pedestrians heads for, and whether it stands (dwelling or
    done); :meth:`update` at every step's start, :meth:`preferred` for the desired velocities."""

    __slots__ = ("_done", "_dwell", "_goal", "_goals", "_loop", "_speed", "_targets", "_tol", "_until",
                 "_walking")

    def __init__(self, motions: list[ReactiveMotion], params: CrowdParams) -> None:
        self._goals = [m.goals for m in motions]
        self._speed = np.array([m.speed for m in motions], dtype=float)
        self._dwell = [m.dwell for m in motions]
        self._loop = [m.loop for m in motions]
        self._tol = params.arrival_tolerance
        self._goal = [0] * len(motions)
        self._until = [-math.inf] * len(motions)  # [s] standing at a goal until then
        self._done = [False] * len(motions)
        self._targets = np.array([g[0] for g in self._goals], dtype=float).reshape(-1, 2)
        self._walking = np.ones(len(motions), dtype=bool)

    @property
    def speeds(self) -> F:
        """Preferred speeds (K,) [m/s]."""
        return self._speed

    def targets(self) -> F:
        """The current goal of each pedestrian (K, 2) [m]."""
        return self._targets.copy()

    def update(self, t: float, positions: F) -> None:
        """Arrivals and departures at time ``t`` [s] for the pedestrians at ``positions`` (K, 2) [m]."""
        rel = positions - self._targets
        arrived = np.flatnonzero(self._walking & (rel[:, 0] ** 2 + rel[:, 1] ** 2 <= self._tol ** 2))
        for i in arrived.tolist():
            if self._dwell[i] > 0.0:
                self._until[i] = t + self._dwell[i]
                self._walking[i] = False
            else:
                self._advance(i)
        for i in np.flatnonzero(~self._walking).tolist():
            if not self._done[i] and self._until[i] > -math.inf and t + 1e-9 >= self._until[i]:
                self._until[i] = -math.inf
                self._walking[i] = True
                self._advance(i)

    def _advance(self, i: int) -> None:
        nxt = self._goal[i] + 1
        if nxt < len(self._goals[i]):
            self._goal[i] = nxt
        elif self._loop[i]:
            self._goal[i] = 0
        else:
            self._done[i] = True
            self._walking[i] = False
            return
        self._targets[i] = self._goals[i][self._goal[i]]

    def walking(self) -> NDArray[np.bool_]:
        """Which pedestrians are heading for a goal (not standing) (K,)."""
        return self._walking.copy()

    def preferred(self, positions: F, dt: float) -> F:
        """Preferred velocities (K, 2) [m/s]: the preferred speed towards the goal, slowed so as to
        stop on it within one step of ``dt`` [s]; zero while standing."""
        rel = self._targets - positions
        dist = np.hypot(rel[:, 0], rel[:, 1])
        speed = np.minimum(self._speed, dist / dt) * self._walking
        with np.errstate(invalid="ignore", divide="ignore"):
            unit = np.where(dist[:, None] > 0.0, rel / dist[:, None], 0.0)
        return unit * speed[:, None]
