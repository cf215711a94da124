"""Metrics of a recorded run: pure functions of a :class:`fpmpc.sim.simulate.Trajectory`."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fpmpc.sim.simulate import COLUMNS, Outcome, Trajectory

#: [m] "close": the true rectangle within this distance of an obstacle or a wall (among recorded
#: people, of a person), judged on the clearance recorded at the start of each control period
CLOSE_DISTANCE = 0.2


def path_length(traj: Trajectory) -> float:
    """Length of the robot centre's path [m] (sum over the collision-check samples)."""
    return float(traj.path_length)


def _max_abs(values: np.ndarray) -> float:
    return float(np.max(np.abs(values))) if values.size else 0.0


def step_time_summary(traj: Trajectory) -> dict[str, float]:
    """Median, 95th percentile and maximum wall time of ``Controller.step`` [ms]."""
    ms = traj.column("step_time_ms")
    if ms.size == 0:
        return {"median": math.nan, "p95": math.nan, "max": math.nan}
    return {"median": float(np.median(ms)), "p95": float(np.percentile(ms, 95)), "max": float(ms.max())}


def mean_abs_rate(values: np.ndarray, period: float) -> float:
    """Mean of ``|d value / dt|`` between consecutive control periods (smoothness) [unit/s]."""
    if values.size < 2:
        return 0.0
    return float(np.mean(np.abs(np.diff(values))) / period)


def close_time(applied: np.ndarray, period: float, distance: float = CLOSE_DISTANCE) -> float:
    """Time [s] of the applied periods that began with a clearance below ``distance`` [m]."""
    if not applied.size:
        return 0.0
    return float(np.count_nonzero(applied[:, COLUMNS.index("clearance")] < distance) * period)


def separations(traj: Trajectory, applied: np.ndarray) -> np.ndarray:
    """Clearance [m] of the true rectangle to the nearest obstacle (walls left out: among people,
    the nearest person) at the start of each applied period, from where the obstacles really were
    (``Trajectory.obstacles_at``: the run's log in reactive scenes)."""
    radii = traj.scenario.obstacles.radii
    if not applied.size or not radii.size:
        return np.full(applied.shape[0], math.inf)
    states = applied[:, [COLUMNS.index(c) for c in ("X", "Y", "theta_r", "theta_t")]]
    centres = traj.obstacles_at(applied[:, COLUMNS.index("t")])  # (T, J, 2)
    return np.min(traj.scenario.robot.rectangle_clearance(states, centres, radii), axis=1)


def close_share(traj: Trajectory, applied: np.ndarray, distance: float = CLOSE_DISTANCE) -> float:
    """Share of the applied periods that began with an obstacle within ``distance`` [m] of the true
    rectangle (CrowdNav's discomfort frequency: a person within 0.2 m) [-]."""
    if not applied.size:
        return 0.0
    return float(np.count_nonzero(separations(traj, applied) < distance) / applied.shape[0])


def stopped_time(applied: np.ndarray, period: float) -> float:
    """Time [s] of the applied periods whose commanded speed was 0."""
    if not applied.size:
        return 0.0
    return float(np.count_nonzero(applied[:, COLUMNS.index("speed")] <= 0.0) * period)


def metrics(traj: Trajectory) -> dict[str, Any]:
    """The ``metrics.json`` record of a run."""
    ok = traj.rows[:, 0] <= traj.end_time if traj.rows.size else np.zeros(0, bool)
    applied = traj.rows[ok]
    if traj.outcome is Outcome.INFEASIBLE:
        applied = applied[:-1]  # the failed period applied no input
    reached = traj.outcome is Outcome.REACHED_GOAL
    collided = traj.outcome in (Outcome.COLLISION, Outcome.COLLISION_WHILE_STOPPED)
    fallback = applied[:, COLUMNS.index("fallback")] if applied.size else np.zeros(0)
    return {
        "scenario": traj.scenario.name,
        "method": traj.method,
        "outcome": traj.outcome.value,
        "end_time": traj.end_time,
        "time_to_goal": traj.event_time if reached else None,
        "failure_time": traj.event_time if collided or traj.outcome is Outcome.INFEASIBLE else None,
        "collision_while_stopped": traj.outcome is Outcome.COLLISION_WHILE_STOPPED,
        "fallback_steps": int(np.count_nonzero(fallback)),
        "fallback_time": float(np.count_nonzero(fallback) * traj.control_period),
        "max_relaxation": _max_abs(applied[:, COLUMNS.index("relaxation")]) if applied.size else 0.0,
        "min_clearance": traj.min_clearance if math.isfinite(traj.min_clearance) else None,
        "min_separation": traj.min_separation if math.isfinite(traj.min_separation) else None,
        "close_share": close_share(traj, applied),
        "path_length": path_length(traj),
        "max_abs_omega_r": _max_abs(applied[:, COLUMNS.index("omega_r")]) if applied.size else 0.0,
        "max_abs_omega_t": _max_abs(applied[:, COLUMNS.index("omega_t")]) if applied.size else 0.0,
        "mean_abs_domega_r_dt": mean_abs_rate(applied[:, COLUMNS.index("omega_r")], traj.control_period),
        "mean_abs_domega_t_dt": mean_abs_rate(applied[:, COLUMNS.index("omega_t")], traj.control_period),
        "goals_reached": traj.goals_reached,
        "contacts_moving": traj.contacts_moving,
        "contacts_stopped": traj.contacts_stopped,
        "close_time": close_time(applied, traj.control_period),
        "stopped_time": stopped_time(applied, traj.control_period),
        "steps": int(traj.rows.shape[0]),
        "control_period": traj.control_period,
        "step_time_ms": step_time_summary(traj),
    }
