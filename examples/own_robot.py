"""Drive your own robot with fpmpc: a toy plant, a tracker, and the controller loop.

The plant is integrated every ``PLANT_STEP`` (1 ms) with a first-order lag on its body velocity,
like a real drive; the controller runs every ``ControllerParams.control_period`` (here 0.1 s, not
the simulator's 0.05 s). Two people walk across; their positions are measured with noise and a
tiny constant-velocity tracker gives fpmpc their velocities and covariance. Run::

    python examples/own_robot.py            # prints one line per second and the outcome

It exits 0 when the goal is reached without touching anyone, 1 otherwise.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from fpmpc import FPMPC, ControllerParams, Observation, Obstacles, RobotSpec
from fpmpc.model.obstacles import Walls

PLANT_STEP = 0.001  # [s] integration step of the toy plant
DRIVE_LAG = 0.05  # [s] time constant of the plant's velocity response
MEASUREMENT_NOISE = 0.02  # [m] standard deviation of the people's measured positions
PERSON_RADIUS = 0.25  # [m]
GOAL = np.array([8.0, 0.0])  # [m]
GOAL_TOLERANCE = 0.3  # [m]
DURATION = 40.0  # [s]
PEOPLE = np.array([[3.5, -4.0, 0.0, 0.8], [6.0, 5.0, 0.0, -0.7]])  # [m, m, m/s, m/s] at t = 0


class Tracker:
    """Constant-velocity estimates of the people from noisy positions (alpha-beta filter), with a
    covariance that fpmpc grows their radii by (``uncertainty_sigmas``)."""

    def __init__(self, first: np.ndarray, period: float) -> None:
        self.x = np.hstack([first, np.zeros_like(first)])  # [x, y, vx, vy] per person
        self.period = period

    def update(self, measured: np.ndarray) -> Obstacles:
        predicted = self.x[:, :2] + self.x[:, 2:] * self.period
        residual = measured - predicted
        self.x[:, :2] = predicted + 0.5 * residual
        self.x[:, 2:] = self.x[:, 2:] + 0.3 * residual / self.period
        cov = np.zeros((len(measured), 4, 4))
        cov[:, 0, 0] = cov[:, 1, 1] = (0.5 * MEASUREMENT_NOISE) ** 2
        cov[:, 2, 2] = cov[:, 3, 3] = 0.05 ** 2
        return Obstacles(self.x[:, :2].copy(), self.x[:, 2:].copy(),
                         np.full(len(measured), PERSON_RADIUS), cov)


def main(duration: float = DURATION, seed: int = 0, verbose: bool = True) -> bool:
    """Run the loop; True if the goal is reached without touching anyone."""
    rng = np.random.default_rng(seed)
    robot = RobotSpec(width=1.0, depth=0.4, speed=0.5)
    params = ControllerParams(control_period=0.1, fallback="brake")
    controller = FPMPC(robot, params, "swept")
    state = np.zeros(4)  # [m, m, rad, rad]: X, Y, attitude theta_r, direction of motion theta_t
    body_velocity = np.zeros(2)  # [m/s] the plant's actual body-frame velocity
    people = PEOPLE.copy()
    tracker = Tracker(people[:, :2], params.control_period)
    t, next_control, periods = 0.0, 0.0, 0
    command = None
    while t < duration:
        if t >= next_control - 1e-12:  # one control period: observe, step, apply
            measured = people[:, :2] + rng.normal(0.0, MEASUREMENT_NOISE, people[:, :2].shape)
            obs = Observation(state.copy(), GOAL, tracker.update(measured), Walls.empty())
            command = controller.step(obs)
            if not command.applicable:  # no solution and no fallback: stop the robot
                command = None
            next_control += params.control_period
            periods += 1
            if verbose and periods % 10 == 1:
                print(f"t = {t:4.1f} s  x = {state[0]:5.2f} m  y = {state[1]:5.2f} m  "
                      f"status {command.status.value if command else 'stopped'}")
        # the plant: rates as commanded, the body velocity lagging behind the command
        omega_r, omega_t = (command.omega_r, command.omega_t) if command else (0.0, 0.0)
        speed = command.speed if command else 0.0  # along theta_t, which turns at omega_t
        target = speed * np.array([math.cos(state[3]), math.sin(state[3])])
        body_velocity += (target - body_velocity) * (PLANT_STEP / DRIVE_LAG)
        c, s = math.cos(state[2]), math.sin(state[2])
        state[0] += (c * body_velocity[0] - s * body_velocity[1]) * PLANT_STEP
        state[1] += (s * body_velocity[0] + c * body_velocity[1]) * PLANT_STEP
        state[2] += omega_r * PLANT_STEP
        state[3] += omega_t * PLANT_STEP
        people[:, :2] += people[:, 2:] * PLANT_STEP
        t += PLANT_STEP
        clearance = robot.rectangle_clearance(state, people[:, :2], np.full(len(people), PERSON_RADIUS))
        if np.min(clearance) <= 0.0:
            if verbose:
                print(f"contact at t = {t:.2f} s")
            return False
        if np.linalg.norm(state[:2] - GOAL) <= GOAL_TOLERANCE:
            if verbose:
                print(f"goal reached at t = {t:.2f} s")
            return True
    if verbose:
        print(f"goal not reached in {duration} s")
    return False


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
