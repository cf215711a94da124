"""What FPMPC does in a period whose horizon QP has no solution (``ControllerParams.fallback``).

* ``none``: nothing; the command reports the failure and the closed loop stops (the paper).
* ``brake``: the robot decelerates at ``brake_decel`` towards a stop. Its attitude follows the
  rotation QP when that one was solved, otherwise it turns towards :func:`safest_attitude`; its
  direction of motion turns towards :func:`escape_direction`. Once both QPs are solved again the
  robot accelerates back to ``v_c`` at ``resume_accel``.
* ``relax``: the failed QP is solved again with soft bounds (an exact L1 penalty on the bound slack,
  :class:`fpmpc.method.qp.HorizonQP` with ``soft_penalty``); the command carries how far the solution lies
  inside prohibited directions or attitudes. Should even that fail, the robot brakes.

With ``brake`` the controller also monitors speed and separation (:func:`separation_speed`): the
commanded speed never exceeds the speed from which the robot can still stop before an approaching
obstacle, at its perceived speed, reaches it. Near a closing obstacle the robot slows down, and it
stands still before contact unless the obstacle speeds up or turns towards it.

The helpers here are pure functions of the observation; :class:`fpmpc.method.controller.FPMPC` owns the
state (the commanded speed).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from fpmpc.compiled import R1, R2, b1, compiled, f8
from fpmpc.model.angles import Arc, angular_distance, nearest_arc, unwrap_near
from fpmpc.model.geometry import ON_CORE, closest_point_on_segment, rectangle_circle
from fpmpc.model.obstacles import Obstacles, Walls
from fpmpc.model.robot import RobotSpec

F = NDArray[np.float64]


def clearances(robot: RobotSpec, states: F, obstacles: Obstacles, walls: Walls) -> F:
    """Least clearance [m] of the true rectangle at each of ``states`` (M, 4) to obstacles and walls."""
    out = np.full(states.shape[0], math.inf)
    if obstacles.count:
        d = robot.rectangle_clearance(states, obstacles.positions[None], obstacles.radii)
        out = np.minimum(out, np.min(d, axis=-1))
    if walls.count:
        d = robot.wall_clearance(states, walls.starts, walls.ends, walls.radii)
        out = np.minimum(out, np.min(d, axis=-1))
    return out


def safest_attitude(robot: RobotSpec, state: F, obstacles: Obstacles, walls: Walls, samples: int) -> float:
    """The attitude [rad] within a quarter turn either way whose rectangle clearance is largest.

    The rectangle looks the same after a half turn, so ``samples`` attitudes over one half turn
    centred on the current one cover every pose. Ties go to the smallest turn. With nothing around,
    the current attitude.
    """
    theta0 = float(state[2])
    turns = math.pi * (np.arange(samples) / samples - 0.5)
    states = np.repeat(state[None, :], samples, axis=0)
    states[:, 2] = theta0 + turns
    clear = clearances(robot, states, obstacles, walls)
    if not np.any(np.isfinite(clear)):
        return theta0
    best = np.flatnonzero(clear >= np.max(clear) - 1e-9)
    return theta0 + float(turns[best[np.argmin(np.abs(turns[best]))]])


def escape_direction(state: F, obstacles: Obstacles, walls: Walls, allowed: list[Arc] | None) -> float:
    """World direction of motion [rad] for braking, on the branch of the current one.

    The allowed direction nearest the current one when some direction is allowed; otherwise away from
    the nearest obstacle surface point (circle centre or wall point); with nothing around, the
    current direction.
    """
    psi = float(state[2] + state[3])
    if allowed:
        arc = nearest_arc(allowed, psi)
        if arc is not None:
            if arc.contains(psi):
                return psi
            edge = min(arc.bounds_near(psi), key=lambda a: float(angular_distance(a, psi)))
            return float(unwrap_near(edge, psi))
    p = state[:2]
    points, gaps = [], []
    if obstacles.count:
        points.append(obstacles.positions)
        gaps.append(np.linalg.norm(obstacles.positions - p, axis=1) - obstacles.radii)
    if walls.count:
        q = closest_point_on_segment(p, walls.starts, walls.ends)
        points.append(q)
        gaps.append(np.linalg.norm(q - p, axis=1) - walls.radii)
    if not points:
        return psi
    pts, gap = np.concatenate(points), np.concatenate(gaps)
    away = p - pts[int(np.argmin(gap))]
    if np.hypot(*away) < 1e-12:
        return psi
    return float(unwrap_near(math.atan2(away[1], away[0]), psi))


@compiled(R1, b1, R2, R2, R1, f8, f8, f8, f8, f8)
def separation_limit(state: np.ndarray, driving: bool, positions: np.ndarray,
                     velocities: np.ndarray, radii: np.ndarray, half_depth: float,
                     half_width: float, decel: float, margin: float, moving_speed: float) -> float:
    """The speed limit [m/s] of :func:`separation_speed`, on arrays (world frame): ``driving``, the
    robot moves, so its direction of motion ``state[2] + state[3]`` counts."""
    x, y, psi = state[0], state[1], state[2] + state[3]
    cos, sin = math.cos(state[2]), math.sin(state[2])
    dx, dy = math.cos(psi), math.sin(psi)
    limit = math.inf
    for j in range(radii.shape[0]):
        rx, ry = positions[j, 0] - x, positions[j, 1] - y
        norm = max(math.hypot(rx, ry), ON_CORE)
        nx, ny = rx / norm, ry / norm
        vx, vy = velocities[j, 0], velocities[j, 1]
        u = math.hypot(vx, vy)
        if u <= moving_speed:
            continue  # standing: the MPC's constraints hold exactly for it
        c = rectangle_circle(rx, ry, cos, sin, half_depth, half_width, radii[j]) - margin
        if c <= 0.0:
            return 0.0  # a mover within the margin, whichever way it heads
        closing = vx * nx + vy * ny < 0.0
        a = max(dx * nx + dy * ny, 0.0) if driving else 0.0
        if not (closing or a > 0.0):
            continue  # neither closing in nor driven towards
        qa, qb = a / (2.0 * decel), (u if closing else 0.0) / decel
        if qa > 1e-12:
            root = (-qb + math.sqrt(qb * qb + 4.0 * qa * c)) / (2.0 * qa)
        elif qb > 1e-12:
            root = c / qb
        else:
            root = math.inf
        limit = min(limit, root)
    return limit


def separation_speed(robot: RobotSpec, state: F, speed: float, obstacles: Obstacles,
                     decel: float, margin: float, moving_speed: float = 0.0) -> float:
    """Largest speed [m/s] from which the robot can stop, at ``decel``, before an approaching
    obstacle reaches it.

    Only obstacles faster than ``moving_speed`` [m/s] that close in, or that the robot drives
    towards, count (standing ones and walls are the MPC's: its constraints hold exactly for them).
    For obstacle ``j`` at rectangle clearance ``c`` in direction ``n`` from the robot's centre, with
    the robot driving in direction ``d``: stopping from speed ``v`` takes ``v / decel`` seconds and
    ``v^2 / (2 decel)`` metres, of which ``a = max(d . n, 0)`` of each metre closes the gap, while an
    obstacle that closes in (``v_j . n < 0``) covers ``u v / decel`` with ``u = |v_j|`` (its whole
    speed: it may turn towards the robot; ``u = 0`` for one that does not close in). The robot can
    stop in time when ``a v^2 / (2 decel) + u v / decel <= c - margin``; the positive root of that
    quadratic is the limit. Returns ``inf`` when nothing limits the speed, and 0 when an obstacle
    faster than ``moving_speed`` is already within ``margin``, whichever way it and the robot head
    (a mover passing that close can turn into the robot before a stop would help). ``speed`` is
    only used for the direction of motion (none when 0).
    """
    if obstacles.count == 0:
        return math.inf
    return float(separation_limit(
        np.ascontiguousarray(state, dtype=float), speed > 0.0, obstacles.positions,
        obstacles.velocities, obstacles.radii, robot.half_depth, robot.half_width, float(decel),
        float(margin), float(moving_speed)))
