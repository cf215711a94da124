"""Obstacles and how the controller models them over the prediction horizon.

An obstacle is a circle with a constant velocity. At predictive step ``k`` (time ``t_k = k * Ts``
ahead) the controller sees each obstacle as a *capsule*: a segment ``[start_k, end_k]`` grown by the
obstacle's radius. The two strategies of the paper differ only in that segment:

* :class:`CurrentModel` (conventional FPMPC): the obstacle stays where it is now,
  ``start_k = end_k = p``;
* :class:`SweptModel` (the proposed method, section IV and Fig. 4): the region the obstacle will sweep
  from step ``k`` to the end of the horizon, ``start_k = p + v t_k`` and ``end_k = p + v T``.

``start_k`` is also where the obstacle "is" at step ``k`` for the rotational PMFs and attitude bounds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.compiled import R1, R2, compiled
from fpmpc.errors import ObservationError

F = NDArray[np.float64]

#: [-] most obstacles one observation (or scenario) may hold: a clear limit, not minutes of work.
MAX_OBSTACLES = 1000


def _numbers(where: str, value: Any) -> F:
    """``value`` as a float array, or an :class:`ObservationError` naming ``where``."""
    if value is None:
        raise ObservationError(f"{where}: expected numbers (got None)")
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ObservationError(f"{where}: expected numbers (got {type(value).__name__})") from None


def _points(where: str, value: Any) -> F:
    """A copy of ``value`` as rows of points: empty input is (0, 2), one point ``[x, y]`` is (1, 2)."""
    arr = np.array(_numbers(where, value), dtype=float)
    if arr.size == 0:
        return arr.reshape(0, 2)
    return arr.reshape(1, 2) if arr.shape == (2,) else arr


def _check_points(where: str, arr: F, count: int | None = None) -> None:
    if arr.ndim != 2 or arr.shape[1] != 2 or (count is not None and arr.shape[0] != count):
        expected = f"({'n' if count is None else count}, 2)"
        raise ObservationError(f"{where}: expected shape {expected}, got {arr.shape}")


@dataclass(frozen=True, slots=True)
class Obstacles:
    """A set of ``J`` circular obstacles, as arrays (world frame)."""

    positions: F  # [m] shape (J, 2)
    velocities: F  # [m/s] shape (J, 2)
    radii: F  # [m] shape (J,)
    #: [m^2, m^2/s, m^2/s^2] (J, 4, 4) covariance of the estimated [x, y, vx, vy], when estimated
    covariance: F | None = None

    def __post_init__(self) -> None:
        positions = _numbers("obstacles.positions", self.positions)
        _check_points("obstacles.positions", positions)
        j = positions.shape[0]
        for name in ("positions", "velocities", "radii", "covariance"):
            value = getattr(self, name)
            if value is None and name == "covariance":
                continue
            arr = _numbers(f"obstacles.{name}", value)
            shape = {"positions": (j, 2), "velocities": (j, 2), "radii": (j,), "covariance": (j, 4, 4)}[name]
            if arr.shape != shape:
                raise ObservationError(f"obstacles.{name}: expected shape {shape}, got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ObservationError(f"obstacles.{name}: must be finite numbers")
            object.__setattr__(self, name, arr)
        if np.any(self.radii < 0.0):
            raise ObservationError(f"obstacles.radii: must be >= 0, got min {self.radii.min()}")

    @staticmethod
    def from_arrays(positions: ArrayLike, velocities: ArrayLike | None, radii: ArrayLike,
                    covariance: ArrayLike | None = None) -> Obstacles:
        """Validate and copy; ``velocities=None`` means all static.

        ``positions`` and ``velocities`` are (J, 2), or ``[x, y]`` for one obstacle; anything else
        raises :class:`ObservationError` naming ``obstacles.<field>``.
        """
        p = _points("obstacles.positions", positions)
        v = np.zeros((p.shape[0], 2)) if velocities is None else _points("obstacles.velocities", velocities)
        r = np.array(_numbers("obstacles.radii", radii), dtype=float).reshape(-1)
        c = None if covariance is None else np.array(_numbers("obstacles.covariance", covariance))
        return Obstacles(p, v, r, c)

    def subset(self, rows: NDArray[np.int64]) -> Obstacles:
        """The obstacles at ``rows`` (indices), without validating again: rows of a valid set are
        valid (this runs every control period)."""
        out = object.__new__(Obstacles)
        object.__setattr__(out, "positions", self.positions[rows])
        object.__setattr__(out, "velocities", self.velocities[rows])
        object.__setattr__(out, "radii", self.radii[rows])
        object.__setattr__(out, "covariance", None if self.covariance is None else self.covariance[rows])
        return out

    @property
    def count(self) -> int:
        return int(self.radii.shape[0])

    def at(self, t: float | F) -> F:
        """Centres at time ``t`` [s] from now under constant velocity: (J, 2), or (M, J, 2) for M times."""
        return self.positions + self.velocities * np.asarray(t, dtype=float)[..., None, None]


class ObstacleModel(Protocol):
    """Strategy: the capsule each obstacle occupies at each predictive step."""

    name: str

    def segments(self, obstacles: Obstacles, step_times: F) -> tuple[F, F]:
        """``(start, end)`` of shape ``(K, J, 2)`` for step times ``(K,)`` [s]; the last is the horizon."""
        ...


@dataclass(frozen=True, slots=True)
class CurrentModel:
    """Conventional FPMPC: every obstacle is frozen at its current position over the horizon."""

    name: ClassVar[str] = "current"

    def segments(self, obstacles: Obstacles, step_times: F) -> tuple[F, F]:
        p = np.broadcast_to(obstacles.positions, (step_times.shape[0], *obstacles.positions.shape))
        return p, p


@dataclass(frozen=True, slots=True)
class SweptModel:
    """Proposed method: at step k, the capsule swept from the step-k position to the horizon's end."""

    name: ClassVar[str] = "swept"

    def segments(self, obstacles: Obstacles, step_times: F) -> tuple[F, F]:
        return swept_segments(obstacles.positions, obstacles.velocities, step_times)


@compiled(R2, R2, R1)
def swept_segments(positions: np.ndarray, velocities: np.ndarray,
                   times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The swept obstacle model's segments (:class:`fpmpc.model.obstacles.SweptModel`): for each step
    time ``t_k`` (K,) [s], the segment an obstacle at ``positions`` (J, 2) [m] moving at
    ``velocities`` (J, 2) [m/s] covers from ``t_k`` to the last time; ``(start, end)``, (K, J, 2)."""
    k, j = times.shape[0], positions.shape[0]
    start, end = np.empty((k, j, 2)), np.empty((k, j, 2))
    last = times[k - 1]
    for i in range(k):
        for o in range(j):
            for c in range(2):
                start[i, o, c] = positions[o, c] + velocities[o, c] * times[i]
                end[i, o, c] = positions[o, c] + velocities[o, c] * last
    return start, end


@dataclass(frozen=True, slots=True)
class Walls:
    """Static walls: segments ``[starts_w, ends_w]`` grown by half their thickness (capsules)."""

    starts: F  # [m] shape (W, 2)
    ends: F  # [m] shape (W, 2)
    thickness: F  # [m] shape (W,)

    def __post_init__(self) -> None:
        a = _numbers("walls.starts", self.starts)
        _check_points("walls.starts", a)
        b = _numbers("walls.ends", self.ends)
        _check_points("walls.ends", b, a.shape[0])
        t = _numbers("walls.thickness", self.thickness)
        if t.shape != (a.shape[0],):
            raise ObservationError(f"walls.thickness: expected shape ({a.shape[0]},), got {t.shape}")
        for name, arr in (("starts", a), ("ends", b), ("thickness", t)):
            if not np.all(np.isfinite(arr)):
                raise ObservationError(f"walls.{name}: must be finite numbers")
            object.__setattr__(self, name, arr)
        if np.any(t <= 0.0):
            raise ObservationError(f"walls.thickness: must be > 0, got min {t.min()}")

    @staticmethod
    def empty() -> Walls:
        return Walls(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))

    @staticmethod
    def from_arrays(starts: ArrayLike, ends: ArrayLike, thickness: ArrayLike) -> Walls:
        """Validate and copy, raising :class:`ObservationError` naming ``walls.<field>``."""
        a, b = _points("walls.starts", starts), _points("walls.ends", ends)
        return Walls(a, b, np.array(_numbers("walls.thickness", thickness), dtype=float).reshape(-1))

    @property
    def count(self) -> int:
        return int(self.thickness.shape[0])

    @property
    def radii(self) -> F:
        """Half thicknesses [m]: the radius of each wall's capsule."""
        return 0.5 * self.thickness


OBSTACLE_MODELS: dict[str, ObstacleModel] = {"current": CurrentModel(), "swept": SweptModel()}
