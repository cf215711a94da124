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
from typing import ClassVar, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.errors import ObservationError
from fpmpc.geometry import swept_capsule

F = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Obstacles:
    """A set of ``J`` circular obstacles, as arrays (world frame)."""

    positions: F  # [m] shape (J, 2)
    velocities: F  # [m/s] shape (J, 2)
    radii: F  # [m] shape (J,)

    @staticmethod
    def from_arrays(positions: ArrayLike, velocities: ArrayLike | None, radii: ArrayLike) -> Obstacles:
        """Validate and copy; ``velocities=None`` means all static."""
        p = np.array(positions, dtype=float).reshape(-1, 2) if np.size(positions) else np.zeros((0, 2))
        j = p.shape[0]
        v = np.zeros((j, 2)) if velocities is None else np.array(velocities, dtype=float)
        r = np.array(radii, dtype=float).reshape(-1)
        if v.size == 0:
            v = v.reshape(0, 2)
        if v.shape != (j, 2):
            raise ObservationError(f"obstacles.velocities: expected shape ({j}, 2), got {v.shape}")
        if r.shape != (j,):
            raise ObservationError(f"obstacles.radii: expected shape ({j},), got {r.shape}")
        for name, arr in (("positions", p), ("velocities", v), ("radii", r)):
            if not np.all(np.isfinite(arr)):
                raise ObservationError(f"obstacles.{name}: must be finite numbers")
        if np.any(r < 0.0):
            raise ObservationError(f"obstacles.radii: must be >= 0, got min {r.min()}")
        return Obstacles(p, v, r)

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
        t0 = np.broadcast_to(step_times[:, None], (step_times.shape[0], obstacles.count))
        t1 = np.full_like(t0, step_times[-1])
        return swept_capsule(obstacles.positions[None], obstacles.velocities[None], t0, t1)


OBSTACLE_MODELS: dict[str, ObstacleModel] = {"current": CurrentModel(), "swept": SweptModel()}
