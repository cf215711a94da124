"""The rectangular omnidirectional robot of the paper's section II.

State ``[X, Y, theta_r, theta_t]``: centre position in the world frame [m], attitude (world angle of
body x, the robot's front) [rad], and direction of motion relative to the body [rad]. Inputs
``[omega_r, omega_t]`` [rad/s]. The robot moves at constant speed ``v_c`` along world direction
``psi = theta_r + theta_t`` (equations (1)-(4)). Angles in the state are kept continuous (never
wrapped) so that the horizon QPs see no jumps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.compiled import R1, compiled, f8
from fpmpc.errors import ParameterError
from fpmpc.model.geometry import rectangle_circle_distance, rectangle_segment_distance

F = NDArray[np.float64]


def smallest_covering_capsule(width: float, depth: float) -> tuple[float, float]:
    """Smallest-area capsule whose axis runs along body y and that contains the rectangle.

    A capsule of half-length ``a`` and radius ``r`` contains the ``width`` (along the axis) by
    ``depth`` rectangle iff ``r >= depth/2`` and the corners are covered,
    ``(w/2 - a)^2 + (d/2)^2 <= r^2``. With ``r`` as the free variable the area
    ``4 a r + pi r^2`` is one-dimensional and convex on the admissible range; it is minimised
    here by golden-section search to a relative 1e-12. Returns ``(a, r)`` [m].
    """
    hw, hd = 0.5 * width, 0.5 * depth
    r_lo = hd
    r_hi = math.hypot(hw, hd)  # a = 0: the circumscribed circle

    def area(r: float) -> float:
        a = max(hw - math.sqrt(max(r * r - hd * hd, 0.0)), 0.0)
        return 4.0 * a * r + math.pi * r * r

    g = (math.sqrt(5.0) - 1.0) / 2.0
    lo, hi = r_lo, r_hi
    # Each iteration keeps 0.618 of the interval: 200 reach float resolution at any size.
    for _ in range(200):
        if hi - lo <= 1e-12 * max(1.0, hi):
            break
        m1, m2 = hi - g * (hi - lo), lo + g * (hi - lo)
        if area(m1) <= area(m2):
            hi = m2
        else:
            lo = m1
    r = 0.5 * (lo + hi)
    a = max(hw - math.sqrt(max(r * r - hd * hd, 0.0)), 0.0)
    return a, r


@dataclass(frozen=True, slots=True)
class RobotSpec:
    """Shape and speed of the robot; the capsule is derived unless given."""

    width: float = 1.0  # [m] extent along body y
    depth: float = 0.4  # [m] extent along body x (the front)
    speed: float = 0.5  # [m/s] constant translational speed v_c
    capsule_margin: float = 0.0  # [m] added to the smallest covering capsule's radius
    capsule_half_length: float = field(default=math.nan)  # [m] derived when left NaN
    capsule_radius: float = field(default=math.nan)  # [m] derived when left NaN

    def __post_init__(self) -> None:
        for name in ("width", "depth", "speed"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ParameterError(f"robot.{name}: must be a finite number > 0, got {v!r}")
        if not (math.isfinite(self.capsule_margin) and self.capsule_margin >= 0.0):
            raise ParameterError(
                f"robot.capsule_margin: must be finite and >= 0, got {self.capsule_margin!r}"
            )
        if math.isnan(self.capsule_half_length) or math.isnan(self.capsule_radius):
            a, r = smallest_covering_capsule(self.width, self.depth)
            object.__setattr__(self, "capsule_half_length", a)
            object.__setattr__(self, "capsule_radius", r + self.capsule_margin)
        a, r = self.capsule_half_length, self.capsule_radius
        hw, hd = 0.5 * self.width, 0.5 * self.depth
        if not (r >= hd - 1e-12 and (max(hw - a, 0.0)) ** 2 + hd * hd <= r * r + 1e-12):
            raise ParameterError(
                f"robot.capsule: half-length {a} and radius {r} do not contain the "
                f"{self.width} x {self.depth} rectangle"
            )

    @property
    def half_width(self) -> float:
        return 0.5 * self.width

    @property
    def half_depth(self) -> float:
        return 0.5 * self.depth

    def capsule_axis(self, theta_r: ArrayLike) -> F:
        """World angle of the capsule's axis (body y) at attitude ``theta_r`` [rad]."""
        return np.asarray(theta_r, dtype=float) + 0.5 * math.pi

    def rectangle_clearance(self, state: ArrayLike, centres: ArrayLike, radii: ArrayLike) -> F:
        """Exact signed distance from the true rectangle at ``state`` to circles [m]."""
        s = np.asarray(state, dtype=float)
        return rectangle_circle_distance(
            s[..., None, :2], s[..., None, 2], self.half_depth, self.half_width, centres, radii
        )

    def wall_clearance(self, state: ArrayLike, starts: ArrayLike, ends: ArrayLike, radii: ArrayLike) -> F:
        """Distance from the true rectangle at ``state`` to wall capsules (segments grown by
        ``radii``) [m]; at most 0 when they touch or overlap. Shape ``(..., W)``."""
        s = np.asarray(state, dtype=float)
        return rectangle_segment_distance(
            s[..., None, :2], s[..., None, 2], self.half_depth, self.half_width, starts, ends
        ) - np.asarray(radii, dtype=float)


def step(state: ArrayLike, inputs: ArrayLike, speed: float, dt: ArrayLike) -> F:
    """Exact solution of (1)-(4) after ``dt`` [s] under constant inputs (broadcasts).

    ``psi`` turns at the constant rate ``w = omega_r + omega_t``, so the centre moves along a circular
    arc of chord ``v dt sinc(w dt / 2)`` in the direction ``psi0 + w dt / 2``; ``np.sinc`` handles the
    straight-line limit ``w -> 0`` without a special case.
    """
    x = np.asarray(state, dtype=float)
    u = np.asarray(inputs, dtype=float)
    h = np.asarray(dt, dtype=float)
    w = u[..., 0] + u[..., 1]
    psi0 = x[..., 2] + x[..., 3]
    chord = speed * h * np.sinc(w * h / (2.0 * math.pi))
    mid = psi0 + 0.5 * w * h
    return np.stack(
        [
            x[..., 0] + chord * np.cos(mid),
            x[..., 1] + chord * np.sin(mid),
            x[..., 2] + u[..., 0] * h,
            x[..., 3] + u[..., 1] * h,
        ],
        axis=-1,
    )


@compiled(R1, R1, R1, f8, f8)
def rollout_unchecked(state: np.ndarray, omega_r: np.ndarray, omega_t: np.ndarray, speed: float,
                      dt: float) -> np.ndarray:
    """:func:`rollout` on float64 arrays without its checks, for compiled code: states ``(N + 1, 4)``
    under piecewise-constant inputs ``omega_r``, ``omega_t`` (N,) [rad/s] at ``speed`` [m/s] for
    ``dt`` [s] each, each interval integrated exactly:
    the chord of an arc of turn ``w dt`` is ``speed dt sin(w dt / 2) / (w dt / 2)`` along the mean
    direction of motion."""
    n = omega_r.shape[0]
    out = np.empty((n + 1, 4))
    out[0, :] = state[:4]
    for k in range(n):
        w = omega_r[k] + omega_t[k]
        half = 0.5 * w * dt
        chord = speed * dt * (math.sin(half) / half if half != 0.0 else 1.0)
        mid = out[k, 2] + out[k, 3] + half
        out[k + 1, 0] = out[k, 0] + chord * math.cos(mid)
        out[k + 1, 1] = out[k, 1] + chord * math.sin(mid)
        out[k + 1, 2] = out[k, 2] + omega_r[k] * dt
        out[k + 1, 3] = out[k, 3] + omega_t[k] * dt
    return out


def rollout(state: ArrayLike, omega_r: ArrayLike, omega_t: ArrayLike, speed: float, dt: float) -> F:
    """States at ``k = 0..N`` from ``state`` under piecewise-constant inputs of length ``N``.

    Each interval is integrated exactly, as in :meth:`RobotSpec.step`: the angles grow linearly and
    the position moves along the chord of a circular arc. Returns shape ``(N + 1, 4)``. Compiled
    in :func:`rollout_unchecked`.
    """
    x0 = np.ascontiguousarray(state, dtype=float)
    wr = np.ascontiguousarray(omega_r, dtype=float)
    wt = np.ascontiguousarray(omega_t, dtype=float)
    if x0.shape != (4,) or wr.ndim != 1 or wt.shape != wr.shape:
        raise ValueError(f"rollout: state must have shape (4,) and the inputs one shape (N,), got "
                         f"{x0.shape}, {wr.shape} and {wt.shape}")
    return rollout_unchecked(x0, wr, wt, float(speed), float(dt))


def command_velocity(theta_t: float, speed: float) -> tuple[float, float]:
    """Body-frame velocity ``(u_x, u_y)`` [m/s] of one command: ``speed`` along the direction of
    motion ``theta_t`` [rad] (:func:`body_velocity` for one angle, as plain floats)."""
    return speed * math.cos(theta_t), speed * math.sin(theta_t)


def body_velocity(theta_t: ArrayLike, speed: float) -> F:
    """Body-frame velocity ``(u_x, u_y)`` [m/s] for direction of motion ``theta_t`` (Fig. 8)."""
    if isinstance(theta_t, float | int | np.floating):  # one command: no array round trip
        return np.array(command_velocity(float(theta_t), speed))
    t = np.asarray(theta_t, dtype=float)
    return np.stack([speed * np.cos(t), speed * np.sin(t)], axis=-1)
