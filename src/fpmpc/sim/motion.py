"""The true motion of obstacles over time, as the simulator moves them.

The controller always *models* an obstacle as moving at its currently observed velocity
(:mod:`fpmpc.model.obstacles`); this module says where the obstacle *really* is at time ``t`` [s] after
the start of a run (``t >= 0``). Positions are in the world frame [m], velocities [m/s]. There are
three kinds of motion:

* :class:`ConstantMotion` (``type: constant``): straight at a constant velocity,
  ``p(t) = p0 + v t`` and ``p'(t) = v``.
* :class:`WaypointsMotion` (``type: waypoints``): piecewise linear through rows ``[t_i, x_i, y_i]``
  ([s], [m], [m]) with ``t_0 = 0`` and strictly increasing times. Between ``t_i`` and ``t_{i+1}``
  the obstacle moves at the constant velocity ``(p_{i+1} - p_i) / (t_{i+1} - t_i)``; from the last
  time on it stays at the last point. A stop is two consecutive rows at the same place. The
  velocity is right-continuous: at ``t = t_i`` it is that of the segment starting at ``t_i``, and
  it is 0 from the last time on. A single row is a static obstacle.
* :class:`WeaveMotion` (``type: weave``): a sinusoid across the mean velocity ``v`` (``|v| > 0``)
  with amplitude ``A >= 0`` [m] and period ``P > 0`` [s]. With ``n`` the unit vector of ``v``
  turned by +90 degrees and ``w = 2 pi / P`` [rad/s],
  ``p(t) = p0 + v t + n A sin(w t)`` and ``p'(t) = v + n A w cos(w t)``: the obstacle starts at
  ``p0``, its mean path is the constant-velocity one and its speed across it peaks at ``A w``.

The constructors take ``position`` (``p0`` [m]) and ``velocity`` (``v`` [m/s]) as in a scenario's
obstacle mapping; since ``position(t)`` and ``velocity(t)`` are the methods, the stored fields are
called ``p0`` and ``v``. Every motion takes ``t`` as a float or an array of ``M`` times and answers
with shape ``(2,)`` or ``(M, 2)``. :class:`ObstacleMotion` holds the motions of all ``J`` obstacles
of a scenario and answers ``(J, 2)`` or ``(M, J, 2)``; it evaluates all constant and weave obstacles
in one stacked numpy expression and loops only over the waypoint ones.

Reactive obstacles (``type: orca`` or ``social_force``, :mod:`fpmpc.sim.reactive`) have no such
function: :class:`ObstacleMotion` holds them (``is_reactive``, ``at_start``) but its ``positions`` and
``velocities`` refuse them; a run's :class:`fpmpc.sim.world.ReactiveWorld` moves them instead.

``to_dict`` gives each motion's mapping in a scenario file. The obstacle's ``position`` and
``velocity`` are in the obstacle's own mapping, so ``constant`` and ``weave`` list only their extra
parameters, e.g. ``motion: {type: weave, amplitude: 0.5, period: 4.0}``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.errors import ParameterError
from fpmpc.sim.fields import float_array, hash_key, read_only, scalar, time_array, vector
from fpmpc.sim.reactive import ReactiveMotion

F = NDArray[np.float64]

__all__ = [
    "MOTION_TYPES",
    "ConstantMotion",
    "Motion",
    "ObstacleMotion",
    "WaypointsMotion",
    "WeaveMotion",
]


@dataclass(frozen=True, slots=True, eq=False, init=False, repr=False)
class ConstantMotion:
    """Straight motion at a constant velocity: ``p(t) = p0 + v t``, ``p'(t) = v``."""

    kind: ClassVar[str] = "constant"

    p0: F  # [m] shape (2,), the position at t = 0
    v: F  # [m/s] shape (2,)

    def __init__(self, position: ArrayLike, velocity: ArrayLike) -> None:
        object.__setattr__(self, "p0", position)
        object.__setattr__(self, "v", velocity)
        self.__post_init__()

    def __post_init__(self) -> None:
        object.__setattr__(self, "p0", vector("motion.position", self.p0))
        object.__setattr__(self, "v", vector("motion.velocity", self.v))

    def position(self, t: ArrayLike) -> F:
        """Position at time(s) ``t`` [s]: (2,) for a float, (M, 2) for M times [m]."""
        tt = time_array(t)
        return self.p0 + self.v * tt[..., None]

    def velocity(self, t: ArrayLike) -> F:
        """Velocity at time(s) ``t`` [s]: (2,) or (M, 2) [m/s]."""
        tt = time_array(t)
        return np.broadcast_to(self.v, (*tt.shape, 2)).copy()

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.kind}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ConstantMotion):
            return NotImplemented
        return bool(np.array_equal(self.p0, other.p0) and np.array_equal(self.v, other.v))

    def __hash__(self) -> int:
        return hash((self.kind, hash_key(self.p0, self.v)))

    def __repr__(self) -> str:
        return f"ConstantMotion(position={self.p0.tolist()}, velocity={self.v.tolist()})"


@dataclass(frozen=True, slots=True, eq=False)
class WaypointsMotion:
    """Piecewise-linear motion through rows ``[t, x, y]`` ([s], [m], [m]); static after the last.

    ``points`` has shape (P, 3) with ``P >= 1``, the first time 0 and strictly increasing times.
    The velocity is right-continuous and 0 from the last time on.
    """

    kind: ClassVar[str] = "waypoints"

    points: F  # shape (P, 3): rows [t, x, y]
    _segment_velocities: F = field(init=False, repr=False)  # [m/s] (P, 2); row i from t_i, last 0

    def __post_init__(self) -> None:
        p = float_array("motion.points", self.points)
        if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 1:
            raise ParameterError(
                f"motion.points: expected rows [t, x, y], shape (P, 3) with P >= 1, got shape {p.shape}"
            )
        bad = np.flatnonzero(~np.all(np.isfinite(p), axis=1))
        if bad.size:
            raise ParameterError(
                f"motion.points: must be finite numbers (row {int(bad[0])}: {p[bad[0]].tolist()})"
            )
        ts = p[:, 0]
        if ts[0] != 0.0:
            raise ParameterError(f"motion.points: the first time must be 0 s (got {float(ts[0])!r})")
        dt = np.diff(ts)
        bad = np.flatnonzero(dt <= 0.0)
        if bad.size:
            i = int(bad[0]) + 1
            raise ParameterError(
                "motion.points: times must be strictly increasing "
                f"(row {i}: {float(ts[i])!r} after {float(ts[i - 1])!r})"
            )
        seg = np.zeros((p.shape[0], 2))
        seg[:-1] = np.diff(p[:, 1:], axis=0) / dt[:, None]
        object.__setattr__(self, "points", read_only(p))
        object.__setattr__(self, "_segment_velocities", read_only(seg))

    @property
    def times(self) -> F:
        """The waypoint times (P,) [s]."""
        return self.points[:, 0]

    @property
    def duration(self) -> float:
        """Time of the last waypoint [s]; the obstacle is static from then on."""
        return float(self.points[-1, 0])

    def position(self, t: ArrayLike) -> F:
        """Position at time(s) ``t`` [s]: (2,) for a float, (M, 2) for M times [m]."""
        tt = time_array(t)
        p = self.points
        return np.stack([np.interp(tt, p[:, 0], p[:, 1]), np.interp(tt, p[:, 0], p[:, 2])], axis=-1)

    def velocity(self, t: ArrayLike) -> F:
        """Velocity at time(s) ``t`` [s] (right-continuous): (2,) or (M, 2) [m/s]."""
        tt = time_array(t)
        i = np.searchsorted(self.points[:, 0], tt, side="right") - 1
        return np.take(self._segment_velocities, i, axis=0)

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.kind, "points": self.points.tolist()}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, WaypointsMotion):
            return NotImplemented
        return bool(np.array_equal(self.points, other.points))

    def __hash__(self) -> int:
        return hash((self.kind, hash_key(self.points)))


@dataclass(frozen=True, slots=True, eq=False, init=False, repr=False)
class WeaveMotion:
    """A sinusoid across the mean velocity: ``p(t) = p0 + v t + n A sin(2 pi t / P)``.

    ``n`` is the unit vector of ``v`` turned by +90 degrees; ``v`` must be non-zero, the amplitude
    ``A >= 0`` [m] and the period ``P > 0`` [s].
    """

    kind: ClassVar[str] = "weave"

    p0: F  # [m] shape (2,), the position at t = 0
    v: F  # [m/s] shape (2,), the mean velocity
    amplitude: float  # [m]
    period: float  # [s]
    _swing: F = field(repr=False)  # [m] n * A
    _swing_rate: F = field(repr=False)  # [m/s] n * A * w
    _omega: float = field(repr=False)  # [rad/s] w = 2 pi / P

    def __init__(self, position: ArrayLike, velocity: ArrayLike, amplitude: float, period: float) -> None:
        object.__setattr__(self, "p0", position)
        object.__setattr__(self, "v", velocity)
        object.__setattr__(self, "amplitude", amplitude)
        object.__setattr__(self, "period", period)
        self.__post_init__()

    def __post_init__(self) -> None:
        p0 = vector("motion.position", self.p0)
        v = vector("motion.velocity", self.v)
        speed = math.hypot(float(v[0]), float(v[1]))
        if speed == 0.0:
            raise ParameterError("motion.velocity: a weave needs a non-zero velocity")
        a = scalar("motion.amplitude", self.amplitude)
        if a < 0.0:
            raise ParameterError(f"motion.amplitude: must be >= 0 m (got {a!r})")
        period = scalar("motion.period", self.period)
        if period <= 0.0:
            raise ParameterError(f"motion.period: must be > 0 s (got {period!r})")
        omega = 2.0 * math.pi / period
        normal = np.array([-v[1], v[0]]) / speed
        object.__setattr__(self, "p0", p0)
        object.__setattr__(self, "v", v)
        object.__setattr__(self, "amplitude", a)
        object.__setattr__(self, "period", period)
        object.__setattr__(self, "_swing", read_only(normal * a))
        object.__setattr__(self, "_swing_rate", read_only(normal * (a * omega)))
        object.__setattr__(self, "_omega", omega)

    @property
    def normal(self) -> F:
        """The unit vector ``n`` of ``v`` turned by +90 degrees (2,)."""
        return np.array([-self.v[1], self.v[0]]) / math.hypot(float(self.v[0]), float(self.v[1]))

    def position(self, t: ArrayLike) -> F:
        """Position at time(s) ``t`` [s]: (2,) for a float, (M, 2) for M times [m]."""
        tc = time_array(t)[..., None]
        return self.p0 + self.v * tc + self._swing * np.sin(self._omega * tc)

    def velocity(self, t: ArrayLike) -> F:
        """Velocity at time(s) ``t`` [s]: (2,) or (M, 2) [m/s]."""
        tc = time_array(t)[..., None]
        return self.v + self._swing_rate * np.cos(self._omega * tc)

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.kind, "amplitude": self.amplitude, "period": self.period}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, WeaveMotion):
            return NotImplemented
        return bool(
            np.array_equal(self.p0, other.p0)
            and np.array_equal(self.v, other.v)
            and self.amplitude == other.amplitude
            and self.period == other.period
        )

    def __hash__(self) -> int:
        return hash((self.kind, hash_key(self.p0, self.v, self.amplitude, self.period)))

    def __repr__(self) -> str:
        return (
            f"WeaveMotion(position={self.p0.tolist()}, velocity={self.v.tolist()}, "
            f"amplitude={self.amplitude!r}, period={self.period!r})"
        )


Motion: TypeAlias = ConstantMotion | WaypointsMotion | WeaveMotion

MOTION_TYPES: dict[str, type[Motion]] = {
    ConstantMotion.kind: ConstantMotion,
    WaypointsMotion.kind: WaypointsMotion,
    WeaveMotion.kind: WeaveMotion,
}
"""Motion class by the ``type`` of its scenario mapping."""


class ObstacleMotion:
    """The true motion of all ``J`` obstacles of a scenario, evaluated together.

    Constant and weave obstacles are stacked into ``(J, 2)`` arrays, a constant one being a weave of
    amplitude 0, and evaluated in one numpy expression; the rows of waypoint obstacles are then
    filled in one obstacle at a time. Results are new arrays in the order of ``motions``.
    """

    __slots__ = (
        "_has_weave",
        "_is_constant",
        "_kinds",
        "_motions",
        "_omega",
        "_p0",
        "_reactive",
        "_swing",
        "_swing_rate",
        "_v",
        "_waypoints",
    )

    def __init__(self, motions: Sequence[Motion]) -> None:
        ms = tuple(motions)
        j = len(ms)
        p0, v = np.zeros((j, 2)), np.zeros((j, 2))
        swing, swing_rate, omega = np.zeros((j, 2)), np.zeros((j, 2)), np.zeros((j, 1))
        waypoints: list[tuple[int, F, F, F, F]] = []
        reactive: list[int] = []
        for i, m in enumerate(ms):
            if isinstance(m, ConstantMotion):
                p0[i], v[i] = m.p0, m.v
            elif isinstance(m, WeaveMotion):
                p0[i], v[i] = m.p0, m.v
                swing[i], swing_rate[i], omega[i, 0] = m._swing, m._swing_rate, m._omega
            elif isinstance(m, WaypointsMotion):
                pts = m.points
                waypoints.append((i, pts[:, 0], pts[:, 1], pts[:, 2], m._segment_velocities))
            elif isinstance(m, ReactiveMotion):
                p0[i], v[i] = m.p0, m.v0  # its start; where it goes is simulated (fpmpc.sim.world)
                reactive.append(i)
            else:
                raise ParameterError(
                    f"motions[{i}]: expected ConstantMotion, WaypointsMotion, WeaveMotion or "
                    f"ReactiveMotion, got {type(m).__name__}"
                )
        self._motions = ms
        self._kinds = tuple(m.kind for m in ms)
        self._p0, self._v = read_only(p0), read_only(v)
        self._swing, self._swing_rate = read_only(swing), read_only(swing_rate)
        self._omega = read_only(omega)
        self._has_weave = any(isinstance(m, WeaveMotion) for m in ms)
        self._is_constant = all(isinstance(m, ConstantMotion) for m in ms)
        self._waypoints = tuple(waypoints)
        self._reactive = tuple(reactive)

    @classmethod
    def constant(cls, positions: ArrayLike, velocities: ArrayLike) -> ObstacleMotion:
        """All obstacles at constant velocity, from positions (J, 2) [m] and velocities (J, 2) [m/s]."""
        p = float_array("motion.positions", positions)
        v = float_array("motion.velocities", velocities)
        if p.size == 0 and p.shape in ((0,), (0, 2)):
            p = p.reshape(0, 2)
        if v.size == 0 and v.shape in ((0,), (0, 2)):
            v = v.reshape(0, 2)
        if p.ndim != 2 or p.shape[1] != 2:
            raise ParameterError(f"motion.positions: expected shape (J, 2), got {p.shape}")
        if v.shape != p.shape:
            raise ParameterError(f"motion.velocities: expected shape {p.shape}, got {v.shape}")
        return cls([ConstantMotion(pi, vi) for pi, vi in zip(p, v, strict=True)])

    @property
    def motions(self) -> tuple[Motion, ...]:
        return self._motions

    @property
    def count(self) -> int:
        """Number of obstacles ``J``."""
        return len(self._motions)

    @property
    def kinds(self) -> tuple[str, ...]:
        """The ``kind`` of each obstacle's motion, in order."""
        return self._kinds

    @property
    def is_constant(self) -> bool:
        """True when every obstacle moves at constant velocity (also when there are none)."""
        return self._is_constant

    @property
    def is_reactive(self) -> bool:
        """True when an obstacle moves reactively (``orca``, ``social_force``): then its future is
        not a function of time but of the run (:class:`fpmpc.sim.world.ReactiveWorld`)."""
        return bool(self._reactive)

    def at_start(self) -> tuple[F, F]:
        """Positions (J, 2) [m] and velocities (J, 2) [m/s] at t = 0, reactive obstacles included."""
        if not self._reactive:
            return self.positions(0.0), self.velocities(0.0)
        fixed = ObstacleMotion([m for i, m in enumerate(self._motions) if i not in self._reactive])
        p, v = self._p0.copy(), self._v.copy()
        keep = [i for i in range(self.count) if i not in self._reactive]
        if keep:
            p[keep], v[keep] = fixed.positions(0.0), fixed.velocities(0.0)
        return p, v

    def _fixed_only(self) -> None:
        if self._reactive:
            j = self._reactive[0]
            raise ParameterError(
                f"obstacles[{j}]: moves reactively ({self._kinds[j]}), so its positions are known only "
                "in a run (fpmpc.sim.world.ReactiveWorld; a run's obstacle_log records them)")

    def positions(self, t: ArrayLike) -> F:
        """Centres at time(s) ``t`` [s]: (J, 2) for a float, (M, J, 2) for M times [m]."""
        self._fixed_only()
        tt = time_array(t)
        tc = tt[..., None, None]
        out = self._p0 + self._v * tc
        if self._has_weave:
            out += self._swing * np.sin(self._omega * tc)
        for j, ts, xs, ys, _ in self._waypoints:
            out[..., j, 0] = np.interp(tt, ts, xs)
            out[..., j, 1] = np.interp(tt, ts, ys)
        return out

    def velocities(self, t: ArrayLike) -> F:
        """Velocities at time(s) ``t`` [s] (right-continuous at waypoints): (J, 2) or (M, J, 2) [m/s]."""
        self._fixed_only()
        tt = time_array(t)
        if self._has_weave:
            out = self._v + self._swing_rate * np.cos(self._omega * tt[..., None, None])
        else:
            out = np.broadcast_to(self._v, (*tt.shape, *self._v.shape)).copy()
        for j, ts, _, _, seg in self._waypoints:
            out[..., j, :] = seg[np.searchsorted(ts, tt, side="right") - 1]
        return out

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ObstacleMotion):
            return NotImplemented
        return self._motions == other._motions

    def __hash__(self) -> int:
        return hash(self._motions)

    def __repr__(self) -> str:
        return f"ObstacleMotion({list(self._motions)!r})"
