"""What every baseline shares: the tracking law from desired angles to inputs, and the Command.

A baseline decides, once per control period, a desired world direction of motion ``psi*`` and a
desired attitude ``theta*``. The robot of the paper (constant speed ``v_c`` along
``psi = theta_r + theta_t``) is then steered towards them by one law, the same for all baselines,
which tries to close each error within one control period ``dt`` and saturates at the input limits:

    omega_r = clip(wrap(theta* - theta_r) / dt, -omega_r_max, omega_r_max)
    omega_t = clip(wrap(psi* - psi) / dt - omega_r, -omega_t_max, omega_t_max)

``psi`` turns at ``omega_r + omega_t``, so the second line asks for the rate that closes the
direction error in one period given the attitude rate just chosen; the attitude has priority and the
direction may lag when ``omega_t`` saturates. ``wrap`` takes the shorter way round (onto
``[-pi, pi)``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from fpmpc.method.controller import Command
from fpmpc.method.qp import SolveStatus
from fpmpc.model.angles import wrap
from fpmpc.model.robot import command_velocity

F = NDArray[np.float64]


def clip(value: float, limit: float) -> float:
    """``value`` limited to ``[-limit, limit]``."""
    return min(max(value, -limit), limit)


def tracking_inputs(
    state: F,
    psi_star: float,
    theta_star: float,
    dt: float,
    omega_r_max: float,
    omega_t_max: float,
) -> tuple[float, float]:
    """Inputs ``(omega_r, omega_t)`` [rad/s] steering ``state`` towards ``(psi*, theta*)``.

    ``state`` is ``[X, Y, theta_r, theta_t]``; ``psi_star`` and ``theta_star`` are world angles
    [rad] on any branch; ``dt`` [s] is the control period; the limits are in rad/s.
    """
    if not dt > 0.0:
        raise ValueError(f"dt: must be > 0 s, got {dt!r}")
    theta_r, theta_t = float(state[2]), float(state[3])
    psi = theta_r + theta_t
    omega_r = clip(float(wrap(float(theta_star) - theta_r)) / dt, omega_r_max)
    omega_t = clip(float(wrap(float(psi_star) - psi)) / dt - omega_r, omega_t_max)
    return omega_r, omega_t


def half_turn_near(angle: float, reference: float) -> float:
    """``angle + k*pi`` on the branch nearest ``reference`` [rad] (the robot is symmetric under a
    half-turn, so an attitude and its opposite are equally good)."""
    return angle + math.pi * round((reference - angle) / math.pi)


def solved(state: F, omega_r: float, omega_t: float, speed: float, solve_time: float) -> Command:
    """A SOLVED command; ``(u_x, u_y)`` is the body-frame velocity ``v_c (cos theta_t, sin theta_t)``."""
    ux, uy = command_velocity(float(state[3]), speed)
    return Command(float(omega_r), float(omega_t), ux, uy, SolveStatus.SOLVED, None,
                   solve_time=float(solve_time), qp_time=float(solve_time))


def failed(state: F, stage: str, speed: float, solve_time: float,
           status: SolveStatus = SolveStatus.INFEASIBLE) -> Command:
    """A failed command (zero inputs, like FPMPC's); the closed loop stops the run as infeasible."""
    ux, uy = command_velocity(float(state[3]), speed)
    return Command(0.0, 0.0, ux, uy, status, stage, solve_time=float(solve_time),
                   qp_time=float(solve_time))
