r"""Social-force pedestrians: Helbing and Molnar's model (Phys. Rev. E 51, 4282, 1995), with the robot
as a repulsive body of its true rectangle.

Pedestrian ``a`` at ``r_a`` with velocity ``v_a`` and desired velocity ``v_a^0`` (its preferred speed
towards its goal, :class:`fpmpc.sim.reactive.GoalTracker`; ``e_a`` its direction) accelerates as

.. math::

    \dot v_a = \frac{v_a^0 - v_a}{\tau}
             + \sum_b w(e_a, f_{ab})\, f_{ab} + \sum_B f_{aB} + w(e_a, f_{aR})\, f_{aR}

* **others** ``b`` (the other pedestrians and every other obstacle): the repulsive potential
  ``V(b) = V_0 exp(-b / sigma)`` of the ellipse around ``b``'s position stretched along its
  step ``s e_b`` (``s = |v_b| dt_s``, ``dt_s`` the step time), whose semi-minor axis is
  ``2 b = sqrt((|r| + |r - s e_b|)^2 - s^2)`` with ``r = r_a - r_b``; ``f_ab = -grad_r V``:

  .. math::

      f_{ab} = \frac{V_0}{\sigma} e^{-b/\sigma} \frac{|r| + |q|}{4 b} (\hat r + \hat q),
      \quad q = r - s e_b

* **walls** ``B``: ``U(d) = U_0 exp(-d / R)`` of the distance ``d`` from ``r_a`` to the wall's surface
  (its segment grown by half its thickness), ``f_aB = (U_0 / R) exp(-d / R) n`` with ``n`` the unit
  vector from the wall's nearest point to ``r_a``;
* **the robot** (only for pedestrians that see it): the same border potential of the distance to the
  robot's true rectangle, with its own strength ``U_R`` and range ``R_R`` (``d = 0`` and ``n`` away
  from the robot's centre inside it);
* **field of view** ``w(e, f) = 1`` when the source lies within ``phi`` of the walking direction
  (``-f . e >= |f| cos phi``), else ``c``: what is behind counts less. Walls are not weighted.

The speed is capped at ``max_speed_factor`` times the preferred speed. The model is integrated by
semi-implicit Euler steps of at most ``time_step``: ``v += h a`` (then capped), ``r += h v``. The
other bodies move at their velocity over a step (the world gives them at its start). There is no
random fluctuation term: runs are deterministic. Distances are between centres, as in the model;
pedestrians' radii only matter for collisions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from fpmpc.errors import ParameterError

F = NDArray[np.float64]

#: [m] distances below this are treated as this (no direction, no division by zero)
TINY = 1e-9
#: [m] the ellipse's semi-minor axis b is taken at least this (the force stays finite on its core)
MIN_SEMI_AXIS = 0.01


@dataclass(frozen=True, slots=True)
class SocialForceParams:
    """Helbing and Molnar's parameters (scenario key ``reactive.social_force``; the paper's values)."""

    tau: float = 0.5  # [s] relaxation time of the velocity to the desired one
    V0: float = 2.1  # [m^2/s^2] strength of another pedestrian's (or obstacle's) repulsion
    sigma: float = 0.3  # [m] its range
    step_time: float = 2.0  # [s] dt_s: the others' ellipses are stretched by |v_b| dt_s
    U0: float = 10.0  # [m^2/s^2] strength of a wall's repulsion
    R: float = 0.2  # [m] its range
    robot_strength: float = 10.0  # [m^2/s^2] U_R: strength of the robot's repulsion
    robot_range: float = 0.4  # [m] R_R: its range
    view_angle: float = 100.0  # [deg] phi: half the field of view
    behind_weight: float = 0.5  # [-] c: weight of what lies outside the field of view
    max_speed_factor: float = 1.3  # [-] the speed is capped at this times the preferred speed
    time_step: float = 0.05  # [s] longest integration step

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ParameterError(f"reactive.social_force.{f.name}: must be a finite number, "
                                     f"got {v!r}")
        for name in ("tau", "sigma", "R", "robot_range", "time_step", "max_speed_factor"):
            if getattr(self, name) <= 0.0:
                raise ParameterError(f"reactive.social_force.{name}: must be > 0, "
                                     f"got {getattr(self, name)!r}")
        for name in ("V0", "step_time", "U0", "robot_strength"):
            if getattr(self, name) < 0.0:
                raise ParameterError(f"reactive.social_force.{name}: must be >= 0, "
                                     f"got {getattr(self, name)!r}")
        if not 0.0 <= self.view_angle <= 180.0:
            raise ParameterError(f"reactive.social_force.view_angle: must be in [0, 180] deg, "
                                 f"got {self.view_angle!r}")
        if not 0.0 <= self.behind_weight <= 1.0:
            raise ParameterError(f"reactive.social_force.behind_weight: must be in [0, 1], "
                                 f"got {self.behind_weight!r}")


def _norm(a: F) -> F:
    return np.sqrt(a[..., 0] ** 2 + a[..., 1] ** 2)


def sight_weight(directions: F, forces: F, params: SocialForceParams) -> F:
    """``w(e, f)`` per pedestrian and source: 1 when the source (opposite ``f``) is within the field
    of view around ``e`` (``directions`` (K, 2), unit or zero), else ``behind_weight``. Shape (K, N)."""
    dot = -np.einsum("kd,knd->kn", directions, forces)
    seen = dot >= _norm(forces) * math.cos(math.radians(params.view_angle))
    return np.where(seen, 1.0, params.behind_weight)


def repulsion(positions: F, sources: F, source_velocities: F, params: SocialForceParams) -> F:
    """``f_ab`` of every source ``b`` (N, 2) on every pedestrian ``a`` (K, 2), shape (K, N, 2) [m/s^2]."""
    r = positions[:, None, :] - sources[None, :, :]
    speed = _norm(source_velocities)
    s = speed * params.step_time  # [m]
    e = np.where(speed[:, None] > TINY, source_velocities / np.maximum(speed, TINY)[:, None], 0.0)
    q = r - (s[:, None] * e)[None, :, :]
    nr, nq = np.maximum(_norm(r), TINY), np.maximum(_norm(q), TINY)
    b = 0.5 * np.sqrt(np.maximum((nr + nq) ** 2 - s[None, :] ** 2, 0.0))
    b = np.maximum(b, MIN_SEMI_AXIS)
    mag = params.V0 / params.sigma * np.exp(-b / params.sigma) * (nr + nq) / (4.0 * b)
    d = r / nr[..., None] + q / nq[..., None]
    # On the ellipse's degenerate core (the segment from b along its step) the gradient has no
    # direction: push to the mover's right (a deterministic tie-break, as people keep right).
    core = _norm(d) < 1e-6
    if core.any():
        right = np.stack([e[:, 1], -e[:, 0]], axis=-1)
        d = np.where(core[..., None], np.broadcast_to(right[None], d.shape), d)
    return mag[..., None] * d


def wall_repulsion(positions: F, starts: F, ends: F, radii: F, params: SocialForceParams) -> F:
    """Sum of ``f_aB`` over the wall capsules on each pedestrian (K, 2) [m/s^2]."""
    if starts.shape[0] == 0:
        return np.zeros_like(positions)
    ab = ends - starts
    den = np.maximum(np.sum(ab * ab, axis=-1), TINY)
    rel = positions[:, None, :] - starts[None, :, :]
    u = np.clip(np.sum(rel * ab[None], axis=-1) / den, 0.0, 1.0)
    away = rel - u[..., None] * ab[None]  # from the nearest point of each segment to the pedestrian
    dist = np.maximum(_norm(away), TINY)
    d = np.maximum(dist - radii[None, :], 0.0)
    mag = params.U0 / params.R * np.exp(-d / params.R)
    return np.sum(mag[..., None] * away / dist[..., None], axis=1)


def robot_repulsion(positions: F, robot_state: F, half_depth: float, half_width: float,
                    params: SocialForceParams) -> F:
    """``f_aR`` of the robot's true rectangle at ``robot_state`` ([X, Y, theta_r, ...]) on each
    pedestrian (K, 2) [m/s^2]."""
    c, s = math.cos(robot_state[2]), math.sin(robot_state[2])
    rel = positions - robot_state[:2]
    bx, by = c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]  # body frame
    nx, ny = np.clip(bx, -half_depth, half_depth), np.clip(by, -half_width, half_width)
    ax, ay = bx - nx, by - ny  # from the rectangle's nearest point (zero inside)
    d = np.hypot(ax, ay)
    inside = d <= TINY
    ax, ay = np.where(inside, bx, ax), np.where(inside, by, ay)
    norm = np.maximum(np.hypot(ax, ay), TINY)
    ux, uy = ax / norm, ay / norm
    mag = params.robot_strength / params.robot_range * np.exp(-d / params.robot_range)
    return np.stack([mag * (c * ux - s * uy), mag * (s * ux + c * uy)], axis=-1)


def accelerations(positions: F, velocities: F, desired: F, others: F, other_velocities: F,
                  exclude: NDArray[np.bool_], walls: tuple[F, F, F], robot_state: F | None,
                  sees_robot: NDArray[np.bool_], robot_half: tuple[float, float],
                  params: SocialForceParams) -> F:
    """The model's acceleration (K, 2) [m/s^2] of each pedestrian.

    ``desired`` (K, 2) are the desired velocities, ``others`` (N, 2) and ``other_velocities`` every
    source of repulsion (``exclude[a, n]`` True where source ``n`` is pedestrian ``a`` itself),
    ``walls`` the capsules (starts, ends, radii) and ``robot_state`` the robot's (None: no robot).
    """
    speed = _norm(desired)
    e = np.where(speed[:, None] > TINY, desired / np.maximum(speed, TINY)[:, None], 0.0)
    acc = (desired - velocities) / params.tau
    if others.shape[0]:
        f = repulsion(positions, others, other_velocities, params)
        w = np.where(exclude, 0.0, sight_weight(e, f, params))
        acc = acc + np.einsum("kn,knd->kd", w, f)
    acc = acc + wall_repulsion(positions, *walls, params)
    if robot_state is not None and sees_robot.any():
        f = robot_repulsion(positions, robot_state, *robot_half, params)
        w = sight_weight(e, f[:, None, :], params)[:, 0]
        acc = acc + (w * sees_robot)[:, None] * f
    return acc


def cap_speed(velocities: F, limits: F) -> F:
    """``velocities`` (K, 2) scaled down to at most ``limits`` (K,) [m/s]."""
    speed = _norm(velocities)
    scale = np.where(speed > limits, limits / np.maximum(speed, TINY), 1.0)
    return velocities * scale[:, None]
