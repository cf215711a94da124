"""Where the people will be: the prediction that the crowd method's space-time guide plans against.

The guide (:mod:`fpmpc.method.spacetime`) asks one question of a prediction: given the people
observed now, where is each of them at a few instants from now? :class:`Prediction` is that
question as an interface, so that a user can hand the guide a better predictor (a learned one, a
tracker's with history, one that knows the map) without touching the search.
:class:`ConstantVelocity` is the default and the only one the controller itself needs: each
person walks on in a straight line at the velocity observed.

The hard checks of the crowd method (a plan's path, a stop, a dodge:
:func:`fpmpc.method.crowd.path_clear_time`) keep predicting at constant velocity whatever the
guide is given: they are the part that must hold, and they look only a second or two ahead.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from fpmpc.model.obstacles import Obstacles

F = NDArray[np.float64]


@runtime_checkable
class Prediction(Protocol):
    """A prediction of the people's positions."""

    name: ClassVar[str]

    def positions(self, obstacles: Obstacles, times: F) -> F:
        """Each person's centre [m] at each of ``times`` [s] from now: shape (T, J, 2) for ``T``
        times and the ``J`` people of ``obstacles`` (in their order); at time 0, where they are."""
        ...


@dataclass(frozen=True, slots=True)
class ConstantVelocity:
    """Each person walks on at the velocity observed: ``p + v t``."""

    name: ClassVar[str] = "constant_velocity"

    def positions(self, obstacles: Obstacles, times: F) -> F:
        t = np.asarray(times, dtype=float)
        return obstacles.positions[None] + obstacles.velocities[None] * t[:, None, None]
