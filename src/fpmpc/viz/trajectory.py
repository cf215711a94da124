"""Queries of a recorded run (:class:`~fpmpc.sim.simulate.Trajectory`) that the viewer draws from.

Poses between control periods are reconstructed exactly from the recorded state and inputs of the
period (the inputs are constant over a period), so a pose at any time is where the robot was.
Obstacles are where they really are (``Trajectory.obstacles_at`` and ``velocities_at``: waypoint and
weaving motions included, and reactive pedestrians where the run's log has them), not where a
constant velocity would take them. Every query copes with
runs without obstacles, without recorded diagnostics, and runs that ended at ``t = 0``. Nothing
here needs matplotlib.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from fpmpc.model.robot import step as robot_step
from fpmpc.sim.simulate import COLUMNS

if TYPE_CHECKING:
    from fpmpc.model.obstacles import Walls
    from fpmpc.sim.simulate import Trajectory

F = NDArray[np.float64]

TRACK_STEP = 0.1  #: [s] time between the points of an obstacle's drawn track
EPS = 1e-9  #: tolerance on times [s] and lengths [m]

_STATE = [COLUMNS.index(c) for c in ("X", "Y", "theta_r", "theta_t")]
_INPUTS = [COLUMNS.index(c) for c in ("omega_r", "omega_t")]
_T = COLUMNS.index("t")


def start_state(traj: Trajectory) -> F:
    """The state at ``t = 0``: the first recorded row, else the scenario's start."""
    if traj.rows.shape[0]:
        return traj.rows[0, _STATE].astype(float)
    start = getattr(traj.scenario, "start", None)
    return np.zeros(4) if start is None else np.asarray(start, dtype=float).reshape(4)


def state_at(traj: Trajectory, t: float) -> F:
    """The robot's state at time ``t`` (clipped to ``[0, end_time]``), exact between periods."""
    rows = traj.rows
    if rows.shape[0] == 0:
        return start_state(traj)
    t = min(max(t, 0.0), traj.end_time)
    i = max(int(np.searchsorted(rows[:, _T], t + EPS, side="right")) - 1, 0)
    x = rows[i, _STATE]
    tau = t - rows[i, _T]
    if tau <= EPS:
        return x.astype(float)
    return robot_step(x, rows[i, _INPUTS], traj.scenario.robot.speed, tau)


def path_xy(traj: Trajectory, until: float | None = None) -> F:
    """Robot centres along the run (fine-grained when recorded), or up to time ``until``."""
    if until is None:
        fine = getattr(traj, "path", None)
        if fine is not None and len(fine):
            return np.asarray(fine, dtype=float).reshape(-1, 2)
        until = traj.end_time
    rows = traj.rows
    keep = rows[rows[:, _T] < until - EPS][:, _STATE[:2]] if rows.shape[0] else np.zeros((0, 2))
    return np.vstack([start_state(traj)[None, :2], keep, state_at(traj, until)[None, :2]])


def obstacle_centres(traj: Trajectory, t: float | F) -> F:
    """True obstacle centres at time(s) ``t`` [s] (negative times as 0): (J, 2), or (M, J, 2)."""
    return traj.obstacles_at(np.maximum(np.asarray(t, dtype=float), 0.0))


def obstacle_velocities(traj: Trajectory, t: float | F) -> F:
    """True obstacle velocities at time(s) ``t`` [s] (negative times as 0): (J, 2), or (M, J, 2)."""
    return traj.velocities_at(np.maximum(np.asarray(t, dtype=float), 0.0))


def walls_of(traj: Trajectory) -> Walls:
    """The scenario's static walls."""
    return traj.scenario.walls


#: [m] figures frame the obstacles only while they are this close to the robot
SURROUNDINGS = 12.0


def track_times(end: float) -> F:
    """Times from 0 to ``end`` [s] at most ``TRACK_STEP`` apart (both ends included)."""
    end = max(float(end), 0.0)
    return np.linspace(0.0, end, max(2, math.ceil(end / TRACK_STEP) + 1))


def snapshot_times(
    end: float, every: float, times: Sequence[float] | None
) -> tuple[list[float], int]:
    """Snapshot times before the end (the final pose is drawn apart) and how many were skipped."""
    if times is None:
        grid = np.arange(0.0, end, every) if end > 0.0 else np.zeros(0)
        return [float(t) for t in grid if t < end - 1e-6], 0
    wanted = [float(t) for t in times]
    kept = [t for t in wanted if 0.0 <= t < end - 1e-6]
    return kept, sum(t > end for t in wanted)


def diag_index(traj: Trajectory, t: float) -> int | None:
    """Index of the recorded control period nearest time ``t`` (None: no diagnostics)."""
    n = min(len(traj.diagnostics), traj.rows.shape[0])
    if n == 0:
        return None
    return int(np.argmin(np.abs(traj.rows[:n, _T] - t)))


def common_periods(trajs: Mapping[str, Trajectory], time: float) -> dict[str, int | None]:
    """Per run, the control period nearest ``time`` clipped to the range that all runs recorded."""
    last = [tr.rows[min(len(tr.diagnostics), tr.rows.shape[0]) - 1, _T] for tr in trajs.values()
            if diag_index(tr, 0.0) is not None]
    target = min(max(time, 0.0), min(last)) if last else time
    return {name: diag_index(tr, target) for name, tr in trajs.items()}


def scene_limits(traj: Trajectory) -> tuple[float, float, float, float]:
    """A box holding the path, start, goal, the walls and the obstacles over the run where they
    are within :data:`SURROUNDINGS` of the robot (a recorded crowd's whole walk would make the
    robot a dot)."""
    pts = [path_xy(traj), np.asarray(traj.scenario.goal, dtype=float)[None]]
    ob = traj.scenario.obstacles
    if ob.count:
        times = track_times(traj.end_time)
        centres = obstacle_centres(traj, times)  # (M, J, 2)
        pts.append(centres[_near(traj, times, centres)].reshape(-1, 2))
    walls = walls_of(traj)
    if walls.count:
        pts += [walls.starts, walls.ends]
    allp = np.vstack(pts)
    pad = 1.0 + float(np.max(np.concatenate([ob.radii, walls.radii]), initial=0.0))
    lo, hi = allp.min(axis=0) - pad, allp.max(axis=0) + pad
    return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


def _near(traj: Trajectory, times: F, centres: F) -> NDArray[np.bool_]:
    """Which obstacle centres (M, J, 2) at ``times`` (M,) lie within :data:`SURROUNDINGS` of the
    robot then."""
    robot = np.array([state_at(traj, float(t))[:2] for t in times])
    return np.linalg.norm(centres - robot[:, None, :], axis=-1) <= SURROUNDINGS


def has_far_obstacles(traj: Trajectory) -> bool:
    """Whether some obstacle is ever farther than :data:`SURROUNDINGS` from the robot during the
    run (a recorded crowd): its figures then frame :func:`scene_limits`, not every walk."""
    if traj.scenario.obstacles.count == 0:
        return False
    times = track_times(traj.end_time)
    return not bool(np.all(_near(traj, times, obstacle_centres(traj, times))))


def run_title(traj: Trajectory) -> str:
    return (f"{traj.scenario.name} - {traj.method}: {traj.outcome.value} "
            f"at t = {traj.end_time:.2f} s")


def is_failure(traj: Trajectory) -> bool:
    return traj.outcome.value in ("collision", "collision_while_stopped", "infeasible")
