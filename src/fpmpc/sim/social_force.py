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

The forces are summed over all pairs in one compiled loop per step, :func:`accelerations`
(:mod:`fpmpc.compiled`); each term is a scalar helper that it inlines. :func:`repulsion`,
:func:`wall_repulsion`, :func:`robot_repulsion` and :func:`sight_weight` give one term alone for
arrays of pedestrians (tests, inspection), from the same helpers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import types
from numpy.typing import ArrayLike, NDArray

from fpmpc.compiled import B1, B2, R1, R2, R3, compiled, f8, helper
from fpmpc.errors import ParameterError

F = NDArray[np.float64]

#: [m] distances below this are treated as this (no direction, no division by zero)
TINY = 1e-9
#: [m] the ellipse's semi-minor axis b is taken at least this (the force stays finite on its core)
MIN_SEMI_AXIS = 0.01
#: numba's type of :meth:`SocialForceParams.arguments`.
ARGUMENTS = types.UniTuple(f8, 10)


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

    def arguments(self) -> tuple[float, ...]:
        """What the compiled loops take (:data:`ARGUMENTS`), a plain tuple: ``tau, V0, sigma,
        step_time, U0, R, robot_strength, robot_range``, the cosine of ``view_angle`` and
        ``behind_weight`` (the speed cap and the integration step are the caller's)."""
        return (self.tau, self.V0, self.sigma, self.step_time, self.U0, self.R, self.robot_strength,
                self.robot_range, math.cos(math.radians(self.view_angle)), self.behind_weight)


# ------------------------------------------------------------------ one term, scalar


@helper
def _unit(x: float, y: float) -> tuple[float, float, float]:
    """``(x, y)`` as a unit vector (zero when its length is at most ``TINY``) and its length."""
    n = math.sqrt(x * x + y * y)
    if n > TINY:
        return x / n, y / n, n
    return 0.0, 0.0, n


@helper
def _weight(ex: float, ey: float, fx: float, fy: float, cos_view: float, behind: float) -> float:
    """``w(e, f)``: 1 when the source of ``f`` (opposite it) lies within the field of view around
    ``e``, else ``behind``."""
    if -(ex * fx + ey * fy) >= math.sqrt(fx * fx + fy * fy) * cos_view:
        return 1.0
    return behind


@helper
def _pair(rx: float, ry: float, ex: float, ey: float, s: float, v0: float,
          sigma: float) -> tuple[float, float]:
    """``f_ab`` at ``r = r_a - r_b`` of a source stepping ``s`` [m] along ``e`` (unit or zero)."""
    qx, qy = rx - s * ex, ry - s * ey
    nr = max(math.sqrt(rx * rx + ry * ry), TINY)
    nq = max(math.sqrt(qx * qx + qy * qy), TINY)
    both = nr + nq
    b = max(0.5 * math.sqrt(max(both * both - s * s, 0.0)), MIN_SEMI_AXIS)
    mag = v0 / sigma * math.exp(-b / sigma) * both / (4.0 * b)
    dx, dy = rx / nr + qx / nq, ry / nr + qy / nq
    if math.sqrt(dx * dx + dy * dy) < 1e-6:
        # On the ellipse's degenerate core (the segment from b along its step) the gradient has no
        # direction: push to the mover's right (a deterministic tie-break, as people keep right).
        dx, dy = ey, -ex
    return mag * dx, mag * dy


@helper
def _wall(px: float, py: float, ax: float, ay: float, bx: float, by: float, radius: float,
          u0: float, rng: float) -> tuple[float, float]:
    """``f_aB`` at ``p`` of the wall capsule ``[a, b]`` of half thickness ``radius``."""
    abx, aby = bx - ax, by - ay
    den = max(abx * abx + aby * aby, TINY)
    relx, rely = px - ax, py - ay
    u = min(max((relx * abx + rely * aby) / den, 0.0), 1.0)
    awayx, awayy = relx - u * abx, rely - u * aby  # from the segment's nearest point to p
    dist = max(math.sqrt(awayx * awayx + awayy * awayy), TINY)
    mag = u0 / rng * math.exp(-max(dist - radius, 0.0) / rng)
    return mag * awayx / dist, mag * awayy / dist


@helper
def _robot(px: float, py: float, x: float, y: float, c: float, s: float, half_depth: float,
           half_width: float, strength: float, rng: float) -> tuple[float, float]:
    """``f_aR`` at ``p`` of the robot's rectangle centred on ``(x, y)``, its body x axis ``(c, s)``."""
    relx, rely = px - x, py - y
    bx, by = c * relx + s * rely, -s * relx + c * rely  # body frame
    ax = bx - min(max(bx, -half_depth), half_depth)  # from the rectangle's nearest point (zero inside)
    ay = by - min(max(by, -half_width), half_width)
    d = math.hypot(ax, ay)
    if d <= TINY:
        ax, ay = bx, by
    norm = max(math.hypot(ax, ay), TINY)
    ux, uy = ax / norm, ay / norm
    mag = strength / rng * math.exp(-d / rng)
    return mag * (c * ux - s * uy), mag * (s * ux + c * uy)


# ------------------------------------------------------------------ the model's step


@compiled(R2, R2, R2, R2, R2, B2, R2, R2, R1, R1, B1, f8, f8, ARGUMENTS)
def accelerations(positions: F, velocities: F, desired: F, others: F, other_velocities: F,
                  exclude: NDArray[np.bool_], wall_starts: F, wall_ends: F, wall_radii: F,
                  robot_state: F, sees_robot: NDArray[np.bool_], half_depth: float,
                  half_width: float, params: tuple[float, ...]) -> F:
    """The model's acceleration (K, 2) [m/s^2] of each pedestrian.

    ``desired`` (K, 2) are the desired velocities, ``others`` (N, 2) and ``other_velocities`` every
    source of repulsion (``exclude[a, n]`` True where source ``n`` is pedestrian ``a`` itself), the
    walls the capsules ``wall_starts``-``wall_ends`` of half thickness ``wall_radii``, and
    ``robot_state`` ([X, Y, theta_r, ...]) the robot's, felt by the pedestrians ``sees_robot``
    (K,); ``params`` are :meth:`SocialForceParams.arguments`.
    """
    tau, v0, sigma, step_time, u0, rng, strength, robot_rng, cos_view, behind = params
    k, n = positions.shape[0], others.shape[0]
    ex, ey, step = np.empty(n), np.empty(n), np.empty(n)  # each source's direction and step [m]
    for j in range(n):
        ex[j], ey[j], speed = _unit(other_velocities[j, 0], other_velocities[j, 1])
        step[j] = speed * step_time
    c, s = math.cos(robot_state[2]), math.sin(robot_state[2])
    acc = np.empty((k, 2))
    for a in range(k):
        px, py = positions[a, 0], positions[a, 1]
        dx, dy, _ = _unit(desired[a, 0], desired[a, 1])
        ox = oy = 0.0
        for j in range(n):
            if exclude[a, j]:
                continue
            fx, fy = _pair(px - others[j, 0], py - others[j, 1], ex[j], ey[j], step[j], v0, sigma)
            w = _weight(dx, dy, fx, fy, cos_view, behind)
            ox += w * fx
            oy += w * fy
        wx = wy = 0.0
        for j in range(wall_starts.shape[0]):
            fx, fy = _wall(px, py, wall_starts[j, 0], wall_starts[j, 1], wall_ends[j, 0],
                           wall_ends[j, 1], wall_radii[j], u0, rng)
            wx += fx
            wy += fy
        ax = (desired[a, 0] - velocities[a, 0]) / tau + ox + wx
        ay = (desired[a, 1] - velocities[a, 1]) / tau + oy + wy
        if sees_robot[a]:
            fx, fy = _robot(px, py, robot_state[0], robot_state[1], c, s, half_depth, half_width,
                            strength, robot_rng)
            w = _weight(dx, dy, fx, fy, cos_view, behind)
            ax += w * fx
            ay += w * fy
        acc[a, 0], acc[a, 1] = ax, ay
    return acc


@compiled(R2, R1)
def cap_speed(velocities: F, limits: F) -> F:
    """``velocities`` (K, 2) scaled down to at most ``limits`` (K,) [m/s]."""
    out = np.empty((velocities.shape[0], 2))
    for a in range(velocities.shape[0]):
        vx, vy = velocities[a, 0], velocities[a, 1]
        speed = math.sqrt(vx * vx + vy * vy)
        scale = limits[a] / max(speed, TINY) if speed > limits[a] else 1.0
        out[a, 0], out[a, 1] = vx * scale, vy * scale
    return out


# ------------------------------------------------------------------ one term, for arrays


@compiled(R2, R3, ARGUMENTS)
def _sight_weights(directions: F, forces: F, params: tuple[float, ...]) -> F:
    cos_view, behind = params[8], params[9]
    out = np.empty(forces.shape[:2])
    for a in range(forces.shape[0]):
        for j in range(forces.shape[1]):
            out[a, j] = _weight(directions[a, 0], directions[a, 1], forces[a, j, 0], forces[a, j, 1],
                                cos_view, behind)
    return out


@compiled(R2, R2, R2, ARGUMENTS)
def _repulsions(positions: F, sources: F, source_velocities: F, params: tuple[float, ...]) -> F:
    v0, sigma, step_time = params[1], params[2], params[3]
    out = np.empty((positions.shape[0], sources.shape[0], 2))
    for j in range(sources.shape[0]):
        ex, ey, speed = _unit(source_velocities[j, 0], source_velocities[j, 1])
        for a in range(positions.shape[0]):
            out[a, j, 0], out[a, j, 1] = _pair(positions[a, 0] - sources[j, 0],
                                               positions[a, 1] - sources[j, 1], ex, ey,
                                               speed * step_time, v0, sigma)
    return out


@compiled(R2, R2, R2, R1, ARGUMENTS)
def _wall_repulsions(positions: F, starts: F, ends: F, radii: F, params: tuple[float, ...]) -> F:
    u0, rng = params[4], params[5]
    out = np.zeros((positions.shape[0], 2))
    for a in range(positions.shape[0]):
        for j in range(starts.shape[0]):
            fx, fy = _wall(positions[a, 0], positions[a, 1], starts[j, 0], starts[j, 1], ends[j, 0],
                           ends[j, 1], radii[j], u0, rng)
            out[a, 0] += fx
            out[a, 1] += fy
    return out


@compiled(R2, R1, f8, f8, ARGUMENTS)
def _robot_repulsions(positions: F, robot_state: F, half_depth: float, half_width: float,
                      params: tuple[float, ...]) -> F:
    strength, rng = params[6], params[7]
    c, s = math.cos(robot_state[2]), math.sin(robot_state[2])
    out = np.empty((positions.shape[0], 2))
    for a in range(positions.shape[0]):
        out[a, 0], out[a, 1] = _robot(positions[a, 0], positions[a, 1], robot_state[0],
                                      robot_state[1], c, s, half_depth, half_width, strength, rng)
    return out


def _points(a: ArrayLike) -> F:
    return np.asarray(a, dtype=np.float64).reshape(-1, 2)


def sight_weight(directions: F, forces: F, params: SocialForceParams) -> F:
    """``w(e, f)`` per pedestrian and source: 1 when the source (opposite ``f``) is within the field
    of view around ``e`` (``directions`` (K, 2), unit or zero), else ``behind_weight``. Shape (K, N)."""
    return _sight_weights(_points(directions), np.asarray(forces, dtype=np.float64),
                          params.arguments())


def repulsion(positions: F, sources: F, source_velocities: F, params: SocialForceParams) -> F:
    """``f_ab`` of every source ``b`` (N, 2) on every pedestrian ``a`` (K, 2), shape (K, N, 2) [m/s^2]."""
    return _repulsions(_points(positions), _points(sources), _points(source_velocities),
                       params.arguments())


def wall_repulsion(positions: F, starts: F, ends: F, radii: F, params: SocialForceParams) -> F:
    """Sum of ``f_aB`` over the wall capsules on each pedestrian (K, 2) [m/s^2]."""
    return _wall_repulsions(_points(positions), _points(starts), _points(ends),
                            np.asarray(radii, dtype=np.float64).reshape(-1), params.arguments())


def robot_repulsion(positions: F, robot_state: F, half_depth: float, half_width: float,
                    params: SocialForceParams) -> F:
    """``f_aR`` of the robot's true rectangle at ``robot_state`` ([X, Y, theta_r, ...]) on each
    pedestrian (K, 2) [m/s^2]."""
    return _robot_repulsions(_points(positions), np.asarray(robot_state, dtype=np.float64),
                             float(half_depth), float(half_width), params.arguments())
