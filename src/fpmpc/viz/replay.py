"""Interactive HTML replay of one run, or of two runs of the same scenario side by side.

:func:`write_replay` writes ONE self-contained HTML file (no network access, no external scripts or
fonts): the page template ``replay_template.html`` (package data next to this module) with the
run data embedded as JSON in a ``<script type="application/json" id="replay-data">`` tag, drawn by
plain JavaScript on canvases.

Per run the page shows, at the selected instant: the xy plane (robot rectangle and capsule, the
walls, the true obstacles where they really are, the path so far, the predicted horizon poses,
each obstacle's model per predictive step, the allowed-direction bounds and prohibited arcs per
step, the references), the translational and rotational PMFs of pose 0, and the inputs over time
with a cursor.

Embedded data (all floats rounded to :data:`DECIMALS` decimals, non-finite numbers as ``null``)::

    {"version": 1, "title": str, "bounds": [xmin, xmax, ymin, ymax],
     "frame_times": [t_0, ...],                      # strictly increasing [s]
     "pmf_grid": {"psi_deg": [...], "theta_deg": [...]},
     "runs": [{"method", "outcome", "end_time", "event_time", "min_clearance", "control_period",
               "scenario": {..., "obstacles": {"positions", "velocities", "radii"},
                            "walls": {"starts", "ends", "thickness"}},
               "rows": {"t": [...], "X": [...], ...},
               "frames": [{"row": i, "pose": [X, Y, theta_r, theta_t], "diag": null | d,
                           "obstacles": [[x, y], ...], "obstacle_velocities": [[vx, vy], ...]}],
               "diags": [{"pred", "psi_ref", "psi_bounds", "theta_ref", "prohibited",
                          "seg_start", "seg_end", "pmf_t", "pmf_r"}, ...]}]}

Every run has one entry in ``frames`` per entry of ``frame_times``: the last control period that
started at or before that time (a run that ended earlier keeps showing its last period); its
``diag`` indexes the run's ``diags`` (the diagnostics of period ``row``; ``null`` when that period
recorded none). A frame's ``obstacles`` and ``obstacle_velocities`` are the true centres [m] and
velocities [m/s] of the obstacles (``Trajectory.obstacles_at`` and ``velocities_at``: in a reactive
scene, the run's log) at the frame's time, or at the run's end for a run that ended earlier;
``scenario.obstacles`` holds them at t = 0. Walls are segments ``starts[w]`` to ``ends[w]`` [m]
grown by half their ``thickness``.
``prohibited`` lists, per pose 0..N, the prohibited arcs ``[lo, hi]`` [rad] counter-clockwise;
``psi_bounds`` has ``null`` for an unbounded side; ``pmf_t`` (over ``pmf_grid.psi_deg``) and
``pmf_r`` (over ``pmf_grid.theta_deg``) are the PMFs of pose 0 as integers, grade *
``pmf_grid.scale``.
"""

from __future__ import annotations

import html
import json
import math
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from fpmpc.method.pmf import Notches, RotationField, rotational_pmf, translational_pmf
from fpmpc.method.translation import goal_bearings
from fpmpc.sim.simulate import COLUMNS
from fpmpc.viz.trajectory import obstacle_centres, obstacle_velocities, track_times, walls_of

if TYPE_CHECKING:
    from fpmpc.method.controller import Diagnostics
    from fpmpc.sim.simulate import Trajectory

F = NDArray[np.float64]

#: Largest number of frames embedded (every k-th control period, plus the last one).
MAX_FRAMES = 400
#: Decimals kept of every embedded float.
DECIMALS = 4
#: Directions at which the PMF curves of pose 0 are evaluated.
PMF_POINTS = 181
#: PMF curves are embedded as integers: grade * PMF_SCALE.
PMF_SCALE = 10_000
#: Columns of the trajectory embedded for the path and the input charts.
ROW_COLUMNS = ("t", "X", "Y", "theta_r", "theta_t", "omega_r", "omega_t", "u_x", "u_y", "clearance")
#: Placeholders of the template.
DATA_PLACEHOLDER = "__FPMPC_REPLAY_DATA__"
TITLE_PLACEHOLDER = "__FPMPC_REPLAY_TITLE__"

_PSI_GRID = np.linspace(-math.pi, math.pi, PMF_POINTS)
_THETA_GRID = np.linspace(-0.5 * math.pi, 0.5 * math.pi, PMF_POINTS)


def write_replay(trajs: list[Trajectory], path: Path) -> Path:
    """Write the interactive HTML replay of one run, or two runs side by side, to ``path``.

    The runs should be of the same scenario (their control periods are matched by time). Returns
    the path written.
    """
    if not 1 <= len(trajs) <= 2:
        raise ValueError(f"write_replay: expected one or two trajectories, got {len(trajs)}")
    if any(tr.rows.shape[0] == 0 for tr in trajs):
        raise ValueError("write_replay: a trajectory has no recorded control period")
    data = replay_data(trajs)
    page = render_html(data)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page, encoding="utf-8")
    return path


def replay_data(trajs: list[Trajectory]) -> dict[str, Any]:
    """The JSON-ready data embedded in the page (see the module docstring)."""
    longest = max(trajs, key=lambda tr: tr.rows.shape[0])
    times = longest.column("t")
    periods = frame_periods(times.shape[0])
    frame_times = times[periods]
    runs = [_run_data(tr, frame_times) for tr in trajs]
    names = " vs ".join(tr.method for tr in trajs)
    return {
        "version": 1,
        "title": f"{trajs[0].scenario.name}: {names}",
        "bounds": _bounds(trajs),
        "frame_times": _clean(frame_times),
        "pmf_grid": {"psi_deg": _clean(np.degrees(_PSI_GRID)),
                     "theta_deg": _clean(np.degrees(_THETA_GRID)), "scale": PMF_SCALE},
        "runs": runs,
    }


def render_html(data: dict[str, Any]) -> str:
    """The page: the template with ``data`` embedded (safe inside a ``<script>`` element)."""
    template = resources.files("fpmpc.viz").joinpath("replay_template.html").read_text(encoding="utf-8")
    payload = json.dumps(data, separators=(",", ":"), allow_nan=False)
    payload = payload.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    page = template.replace(TITLE_PLACEHOLDER, html.escape(str(data.get("title", "fpmpc replay"))))
    return page.replace(DATA_PLACEHOLDER, payload)


def frame_periods(n: int, max_frames: int = MAX_FRAMES) -> NDArray[np.int64]:
    """Indices of the control periods shown: every k-th of ``n``, and always the last one."""
    k = max(1, math.ceil(n / max_frames))
    idx = np.arange(0, n, k)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def pose0_pmfs(traj: Trajectory, diag: Diagnostics, state: F) -> tuple[F, F]:
    """Translational PMF over ``psi`` and rotational PMF over ``theta_r`` at the start of the
    period, on the grids ``pmf_grid`` of the page, from what the controller computed.

    The translational PMF is that of pose 0 (the measured ``state``) with the notches the period
    used (``diag.notches``: the obstacles as the controller saw them, grown by their uncertainty,
    the walls, the escape rule's widening); without them (the rotation QP failed, so the
    translation stage did not run) it is the goal's alone. The rotational PMF is that of pose 1,
    the first pose at which the rotation stage evaluates its field (``diag.rotation_field``, walls
    included). The goal bearing of pose 0 is the goal's from the measured state, as the
    controller takes it.
    """
    sc, p, rb = traj.scenario, traj.scenario.controller, traj.scenario.robot
    pose = np.asarray(state, dtype=float)[None, :4]
    gb = goal_bearings(pose, sc.goal, rb.speed * p.step_time)
    notches = diag.notches
    if notches is None:
        none = np.zeros((1, 0))
        notches = Notches(none, none, none, none, np.zeros((1, 0), dtype=bool))
    pmf_t = translational_pmf(_PSI_GRID[None, :], gb, notches.select(slice(0, 1)),
                              p.trans_goal_opposite)[0]
    rf = diag.rotation_field
    if rf is None:  # no field: the goal's part alone
        none = np.zeros((1, 0))
        rf = RotationField(none, none, none, gb)
    first = RotationField(rf.bearings[:1], rf.distance[:1], rf.depth[:1], rf.goal_bearing[:1])
    pmf_r = rotational_pmf(_THETA_GRID[None, :], first, p.rot_goal_grade, p.rot_dip_halfwidth)[0]
    return pmf_t, pmf_r


# ---------------------------------------------------------------------------------- internals


def _run_data(traj: Trajectory, frame_times: F) -> dict[str, Any]:
    """One run's embedded data, with one frame per entry of ``frame_times``."""
    rows, t = traj.rows, traj.column("t")
    n_diag = min(len(traj.diagnostics), rows.shape[0])
    row_idx = np.clip(np.searchsorted(t, frame_times + 1e-9, side="right") - 1, 0, rows.shape[0] - 1)
    diags: list[dict[str, Any]] = []
    index: dict[int, int] = {}  # row -> position in diags
    # the true obstacles at each frame's time, held at the run's end once it is over
    shown = np.minimum(frame_times, max(float(traj.end_time), 0.0))
    centres, velocities = obstacle_centres(traj, shown), obstacle_velocities(traj, shown)
    frames = []
    for f, i in enumerate(row_idx.tolist()):
        if i < n_diag and i not in index:
            index[i] = len(diags)
            diags.append(_diag_data(traj, traj.diagnostics[i], rows[i, 1:5]))
        frames.append({"row": i, "pose": _clean(rows[i, 1:5]), "diag": index.get(i),
                       "obstacles": _clean(centres[f]), "obstacle_velocities": _clean(velocities[f])})
    sc = traj.scenario
    o = sc.obstacles
    w = walls_of(traj)
    return {
        "method": traj.method,
        "outcome": traj.outcome.value,
        "end_time": _clean(traj.end_time),
        "event_time": _clean(traj.event_time),
        "min_clearance": _clean(traj.min_clearance),
        "control_period": _clean(traj.control_period),
        "final_pose": _clean(_final_pose(traj)),
        "scenario": {
            "name": sc.name,
            "goal": _clean(sc.goal),
            "goal_tolerance": _clean(sc.goal_tolerance),
            "start": _clean(sc.start),
            "obstacles": {"positions": _clean(o.positions), "velocities": _clean(o.velocities),
                          "radii": _clean(o.radii)},
            "walls": {"starts": _clean(w.starts), "ends": _clean(w.ends),
                      "thickness": _clean(w.thickness)},
            "robot": {"width": _clean(sc.robot.width), "depth": _clean(sc.robot.depth),
                      "capsule_half_length": _clean(sc.robot.capsule_half_length),
                      "capsule_radius": _clean(sc.robot.capsule_radius)},
            "steps": sc.controller.steps,
            "step_time": _clean(sc.controller.step_time),
        },
        "rows": {name: _clean(rows[:, COLUMNS.index(name)]) for name in ROW_COLUMNS},
        "frames": frames,
        "diags": diags,
    }


def _diag_data(traj: Trajectory, d: Diagnostics, state: F) -> dict[str, Any]:
    """One control period's diagnostics, rounded, with the PMF curves of pose 0."""
    starts, ends = d.obstacle_segments
    out: dict[str, Any] = {
        "pred": _clean(d.predicted[:, :4]),
        "psi_ref": _clean(d.psi_ref),
        "psi_bounds": _clean(d.psi_bounds),
        "theta_ref": _clean(d.theta_r_ref),
        "prohibited": [[[_clean(lo), _clean(hi)] for lo, hi in pose] for pose in d.prohibited],
        "seg_start": _clean(starts),
        # the current-position model has degenerate segments: the page then uses seg_start
        "seg_end": None if np.allclose(starts, ends, atol=1e-9) else _clean(ends),
        "pmf_t": None,
        "pmf_r": None,
    }
    if traj.scenario.obstacles.radii.shape[0] == starts.shape[1]:
        pmf_t, pmf_r = pose0_pmfs(traj, d, state)
        out["pmf_t"], out["pmf_r"] = _pmf_ints(pmf_t), _pmf_ints(pmf_r)
    return out


def _pmf_ints(values: F) -> list[int]:
    """PMF grades in [0, 1] as integers in units of :data:`PMF_SCALE` (4 decimals, compact)."""
    return np.rint(np.clip(values, 0.0, 1.0) * PMF_SCALE).astype(int).tolist()


def _final_pose(traj: Trajectory) -> list[float]:
    """Robot centre at the end of the run (the last collision check), with the last attitude."""
    xy = traj.path[-1] if traj.path.size else traj.rows[-1, 1:3]
    return [float(xy[0]), float(xy[1]), float(traj.rows[-1, 3]), float(traj.rows[-1, 4])]


def _bounds(trajs: list[Trajectory]) -> list[float]:
    """xy limits covering every run's path, start, goal, walls and obstacles over its duration [m]."""
    pts: list[F] = []
    reach = 0.0
    for tr in trajs:
        sc = tr.scenario
        pts += [tr.rows[:, 1:3], sc.start[None, :2], sc.goal[None, :]]
        if tr.path.size:
            pts.append(tr.path)
        o = sc.obstacles
        if o.radii.size:
            pts.append(obstacle_centres(tr, track_times(tr.end_time)).reshape(-1, 2))
            reach = max(reach, float(np.max(o.radii)))
        w = walls_of(tr)
        if w.count:
            pts += [w.starts, w.ends]
            reach = max(reach, float(np.max(w.radii)))
        reach = max(reach, 0.5 * math.hypot(sc.robot.width, sc.robot.depth), sc.goal_tolerance)
    allp = np.concatenate(pts, axis=0)
    allp = allp[np.all(np.isfinite(allp), axis=1)]
    lo, hi = allp.min(axis=0) - reach - 0.5, allp.max(axis=0) + reach + 0.5
    return _clean([lo[0], hi[0], lo[1], hi[1]])


def _clean(value: Any) -> Any:
    """Nested lists of floats rounded to :data:`DECIMALS`, non-finite numbers as ``None``."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, int | np.integer):
        return int(value)
    v = float(value)
    if not math.isfinite(v):
        return None
    r = round(v, DECIMALS)
    return 0.0 if r == 0.0 else r
