r"""How the controller perceives the obstacles: noisy, delayed position measurements.

Track identity is given: obstacle ``j`` is always row ``j`` of every array. Units are metres, seconds
and metres per second throughout.

Measurement model
-----------------
At control time ``t`` the controller receives, for every obstacle, one position measurement taken at

    t_m = max(0, t - L)                                            [s]

where ``L`` is :attr:`SensingSpec.latency`, the age of a measurement when it reaches the controller
(measurements do not exist before ``t = 0``, so early ones are younger than ``L``). The measurement is
the true position plus white Gaussian noise,

    z_j = p_j(t_m) + e_j,   e_j ~ N(0, sigma^2 I_2)                [m]

with ``sigma`` = :attr:`SensingSpec.position_noise`, independent across obstacles, coordinates and
calls. The noise comes from ``numpy.random.default_rng(seed)``, one draw of shape ``(J, 2)`` per call
of :meth:`Sensor.observe`, so one seed and one sequence of calls give bit-identical perceptions.

Velocities: ``"known"``
-----------------------
The velocity is reported exactly as it was at the measurement time, ``v_j(t_m)``, and the position is
compensated for the age of the measurement by extrapolating at that velocity:

    p_hat_j = z_j + v_j(t_m) (t - t_m)                             [m]

(``t - t_m = L`` once ``t >= L``). For an obstacle with a constant velocity and no noise this is the
true position at ``t`` exactly; otherwise its error is the noise plus the effect of the obstacle's
acceleration during the last ``t - t_m`` seconds.

Velocities: ``"estimated"``
---------------------------
Velocities come from a constant-velocity Kalman filter (:class:`ConstantVelocityKF`) on the noisy
positions. Per track the state is ``s = [x, y, vx, vy]`` ([m, m, m/s, m/s]) and the motion model is a
constant velocity driven by white-noise acceleration of spectral density ``q``
(:attr:`SensingSpec.process_noise`, [m^2/s^3]). Over an interval ``dt`` [s]:

    s(t + dt) = F s(t) + w,   w ~ N(0, Q)

    F = [[I, dt I],           Q = q [[dt^3/3 I, dt^2/2 I],
         [0,    I]]                  [dt^2/2 I,     dt I]]

(``I`` is the 2x2 identity; ``q dt^3`` is in m^2 and ``q dt`` in m^2/s^2.) The measurement is
``z = H s + e`` with ``H = [I 0]`` and ``R = r^2 I``, ``r = max(sigma, r_min)`` [m], where ``r_min`` =
:attr:`SensingSpec.min_measurement_std` keeps the filter well-posed when ``sigma = 0``.

* The first measurement initialises the track: ``s = [z, 0, 0]``, ``P = diag(r^2, r^2, v0^2, v0^2)``
  with ``v0`` = :attr:`SensingSpec.initial_velocity_std` [m/s].
* Every later measurement at time ``t_k`` predicts from the previous measurement time over
  ``dt = t_k - t_{k-1}``: ``s- = F s``, ``P- = F P F^T + Q``; then updates:

      y = z - H s-,   S = H P- H^T + R,   K = P- H^T S^-1
      s = s- + K y,   P = (I - K H) P- (I - K H)^T + K R K^T     (Joseph form)

  and ``P`` is symmetrised, so that it stays symmetric positive definite in floating point.

The perception at ``t`` is the filter's prediction from the last measurement time ``t_m`` to ``t``
(``F(t - t_m) s`` and ``F P F^T + Q(t - t_m)``): the latency is compensated by the same motion model,
and the predicted covariance (shape ``(J, 4, 4)``) is reported with it.

Perfect sensing (no noise, no latency, known velocities) returns the true positions and velocities
at ``t`` exactly.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.errors import ObservationError, ParameterError

F = NDArray[np.float64]

MAX_LATENCY = 1.0  # [s] largest accepted SensingSpec.latency
VELOCITY_MODES = ("known", "estimated")  # accepted values of SensingSpec.velocity


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


@dataclass(frozen=True, slots=True)
class SensingSpec:
    """What the controller's obstacle perception is like; see the module docstring for the model."""

    position_noise: float = 0.0  # [m] std of white Gaussian noise on each measured coordinate
    velocity: str = "known"  # [-] "known": exact velocities; "estimated": Kalman filter on positions
    latency: float = 0.0  # [s] age of every measurement when it reaches the controller (<= MAX_LATENCY)
    seed: int = 0  # [-] seed of the measurement noise (numpy.random.default_rng)
    process_noise: float = 0.5  # [m^2/s^3] spectral density of the white-noise acceleration (filter)
    initial_velocity_std: float = 1.0  # [m/s] prior std of a new track's velocity (filter)
    min_measurement_std: float = 0.001  # [m] floor on the filter's measurement std

    def __post_init__(self) -> None:
        for name in ("position_noise", "latency", "process_noise", "initial_velocity_std",
                     "min_measurement_std"):
            v = getattr(self, name)
            if not _is_number(v) or not math.isfinite(v):
                raise ParameterError(f"sensing.{name}: must be a finite number, got {v!r}")
        for name in ("position_noise", "latency", "process_noise"):
            if getattr(self, name) < 0.0:
                raise ParameterError(f"sensing.{name}: must be >= 0, got {getattr(self, name)!r}")
        for name in ("initial_velocity_std", "min_measurement_std"):
            if getattr(self, name) <= 0.0:
                raise ParameterError(f"sensing.{name}: must be > 0, got {getattr(self, name)!r}")
        if self.latency > MAX_LATENCY:
            raise ParameterError(f"sensing.latency: must be at most {MAX_LATENCY} s, got {self.latency!r}")
        if not isinstance(self.velocity, str) or self.velocity not in VELOCITY_MODES:
            raise ParameterError(
                f"sensing.velocity: must be one of {', '.join(VELOCITY_MODES)}, got {self.velocity!r}"
            )
        if not isinstance(self.seed, int | np.integer) or isinstance(self.seed, bool) or self.seed < 0:
            raise ParameterError(f"sensing.seed: must be an integer >= 0, got {self.seed!r}")

    @property
    def is_perfect(self) -> bool:
        """No noise, no latency and known velocities: the perception is the truth."""
        return self.position_noise == 0.0 and self.latency == 0.0 and self.velocity == "known"

    @property
    def measurement_std(self) -> float:
        """The filter's measurement std ``r = max(position_noise, min_measurement_std)`` [m]."""
        return max(float(self.position_noise), float(self.min_measurement_std))


def _check_time(t: float, what: str) -> float:
    if not _is_number(t) and not isinstance(t, np.floating | np.integer):
        raise ParameterError(f"{what}: time must be a finite number, got {t!r}")
    t = float(t)
    if not math.isfinite(t):
        raise ParameterError(f"{what}: time must be a finite number, got {t!r}")
    return t


def _transition(dt: float) -> tuple[F, F]:
    """``F(dt)`` and ``Q(dt) / q`` of the constant-velocity model, state ``[x, y, vx, vy]``."""
    eye = np.eye(2)
    trans = np.eye(4)
    trans[:2, 2:] = dt * eye
    q_unit = np.block([[dt**3 / 3.0 * eye, dt**2 / 2.0 * eye], [dt**2 / 2.0 * eye, dt * eye]])
    return trans, q_unit


def _symmetrise(p: F) -> F:
    return 0.5 * (p + np.swapaxes(p, -1, -2))


class ConstantVelocityKF:
    """A constant-velocity Kalman filter for ``count`` independent tracks, vectorised over tracks.

    The state of track ``j`` is ``mean[j] = [x, y, vx, vy]`` ([m, m, m/s, m/s]) with covariance
    ``covariance[j]`` (4x4). All tracks are measured at the same times; see the module docstring for the
    equations.
    """

    def __init__(self, count: int, spec: SensingSpec) -> None:
        if not isinstance(count, int | np.integer) or isinstance(count, bool) or count < 0:
            raise ParameterError(f"kf.count: must be an integer >= 0, got {count!r}")
        self._count = int(count)
        self._spec = spec
        self._r2 = spec.measurement_std**2  # [m^2]
        self._x: F = np.zeros((self._count, 4))
        self._p: F = np.zeros((self._count, 4, 4))
        self._t: float | None = None

    @property
    def count(self) -> int:
        return self._count

    @property
    def spec(self) -> SensingSpec:
        return self._spec

    @property
    def time(self) -> float | None:
        """Time of the last measurement [s], ``None`` before the first."""
        return self._t

    @property
    def mean(self) -> F:
        """State estimates at :attr:`time`, shape ``(J, 4)`` (a copy)."""
        return self._x.copy()

    @property
    def covariance(self) -> F:
        """State covariances at :attr:`time`, shape ``(J, 4, 4)`` (a copy)."""
        return self._p.copy()

    def _propagate(self, dt: float) -> tuple[F, F]:
        trans, q_unit = _transition(dt)
        x = self._x @ trans.T
        p = trans @ self._p @ trans.T + self._spec.process_noise * q_unit
        return x, _symmetrise(p)

    def update(self, t: float, z: ArrayLike) -> None:
        """Fuse the positions ``z`` (shape ``(J, 2)``, [m]) measured at time ``t`` [s]."""
        t = _check_time(t, "kf.update")
        z = np.asarray(z, dtype=float)
        if z.shape != (self._count, 2):
            raise ObservationError(
                f"kf.update: expected positions of shape ({self._count}, 2), got {z.shape}"
            )
        if not np.all(np.isfinite(z)):
            raise ObservationError("kf.update: positions must be finite numbers")
        r2 = self._r2
        if self._t is None:
            self._x = np.concatenate([z, np.zeros((self._count, 2))], axis=1)
            v02 = float(self._spec.initial_velocity_std) ** 2
            self._p = np.broadcast_to(np.diag([r2, r2, v02, v02]), (self._count, 4, 4)).copy()
            self._t = t
            return
        if t < self._t:
            raise ParameterError(f"kf.update: time went backwards, from {self._t!r} s to {t!r} s")
        x, p = self._propagate(t - self._t)
        # H = [I 0]: H P- H^T is the position block, P- H^T the first two columns.
        s = p[:, :2, :2] + r2 * np.eye(2)  # (J, 2, 2)
        gain = np.swapaxes(np.linalg.solve(s, p[:, :2, :]), -1, -2)  # K = P- H^T S^-1, (J, 4, 2)
        innovation = z - x[:, :2]  # (J, 2)
        x = x + np.einsum("jab,jb->ja", gain, innovation)
        a = np.broadcast_to(np.eye(4), (self._count, 4, 4)).copy()
        a[:, :, :2] -= gain  # I - K H
        p = a @ p @ np.swapaxes(a, -1, -2) + r2 * gain @ np.swapaxes(gain, -1, -2)
        self._x, self._p, self._t = x, _symmetrise(p), t

    def predict(self, t: float) -> tuple[F, F]:
        """The state at time ``t`` [s] (not before the last measurement), without changing the filter.

        Returns ``(mean, covariance)`` of shapes ``(J, 4)`` and ``(J, 4, 4)``.
        """
        t = _check_time(t, "kf.predict")
        if self._t is None:
            raise ParameterError("kf.predict: no measurement yet; call update first")
        if t < self._t:
            raise ParameterError(f"kf.predict: time {t!r} s is before the last measurement at {self._t!r} s")
        return self._propagate(t - self._t)


@dataclass(frozen=True, slots=True)
class Perception:
    """What the controller knows of the obstacles at one control time (read-only arrays)."""

    positions: F  # [m] shape (J, 2), at the control time
    velocities: F  # [m/s] shape (J, 2)
    covariance: F | None  # [m, m/s] shape (J, 4, 4) of [x, y, vx, vy]; None when velocities are known
    measured_at: float  # [s] time the underlying measurement was taken

    @property
    def count(self) -> int:
        return int(self.positions.shape[0])


def _frozen(a: F) -> F:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


class Sensor:
    """Measures ``count`` obstacles whose true motion is given by ``positions_fn`` / ``velocities_fn``.

    ``positions_fn(t)`` and ``velocities_fn(t)`` return the true positions [m] and velocities [m/s] at
    time ``t`` [s], shape ``(count, 2)`` (e.g. ``ObstacleMotion.positions`` / ``.velocities``).
    """

    def __init__(
        self,
        spec: SensingSpec,
        positions_fn: Callable[[float], ArrayLike],
        velocities_fn: Callable[[float], ArrayLike],
        count: int,
    ) -> None:
        if not isinstance(count, int | np.integer) or isinstance(count, bool) or count < 0:
            raise ParameterError(f"sensor.count: must be an integer >= 0, got {count!r}")
        self._spec = spec
        self._positions_fn = positions_fn
        self._velocities_fn = velocities_fn
        self._count = int(count)
        self._rng = np.random.default_rng(spec.seed)
        self._filter = ConstantVelocityKF(self._count, spec) if spec.velocity == "estimated" else None

    @property
    def spec(self) -> SensingSpec:
        return self._spec

    @property
    def count(self) -> int:
        return self._count

    @property
    def filter(self) -> ConstantVelocityKF | None:
        """The Kalman filter (velocity ``"estimated"``), ``None`` otherwise."""
        return self._filter

    def _truth(self, fn: Callable[[float], ArrayLike], t: float, what: str) -> F:
        a = np.asarray(fn(t), dtype=float)
        if a.size == 0 and self._count == 0:
            return np.zeros((0, 2))
        if a.shape != (self._count, 2):
            raise ObservationError(f"sensor.{what}: expected shape ({self._count}, 2), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ObservationError(f"sensor.{what}: must be finite numbers")
        return a

    def observe(self, t: float) -> Perception:
        """The perception at control time ``t`` [s]."""
        t = _check_time(t, "sensor.observe")
        spec = self._spec
        if spec.is_perfect:
            p = self._truth(self._positions_fn, t, "positions")
            v = self._truth(self._velocities_fn, t, "velocities")
            return Perception(_frozen(p), _frozen(v), None, t)
        t_m = max(0.0, t - float(spec.latency))
        noise = spec.position_noise * self._rng.standard_normal((self._count, 2))
        z = self._truth(self._positions_fn, t_m, "positions") + noise
        if self._filter is None:
            v = self._truth(self._velocities_fn, t_m, "velocities")
            return Perception(_frozen(z + v * (t - t_m)), _frozen(v), None, t_m)
        self._filter.update(t_m, z)
        mean, cov = self._filter.predict(t)
        return Perception(_frozen(mean[:, :2]), _frozen(mean[:, 2:]), _frozen(cov), t_m)
