"""Figures of simulated runs, after the paper's figures.

* :func:`plot_snapshots` - the xy plane with the robot and the obstacles every few seconds
  (Figs. 6/7);
* :func:`plot_snapshot_panels` - a grid of close-ups with the predicted horizon (Fig. 9);
* :func:`plot_inputs` - body-frame velocity and angular rates over time (Fig. 8);
* :func:`plot_prohibited_ranges` - predicted poses, obstacle models and prohibited ranges over the
  horizon, one column per method (Fig. 4);
* :func:`plot_comparison` - the paths of several runs of one scenario.

Each function draws one figure on matplotlib's Agg canvas (no pyplot, so no global state and no
figures left open), writes it as a PNG to ``path`` and returns that path. matplotlib is imported
only when a figure is drawn. Every function copes with runs without obstacles, without recorded
diagnostics, and runs that ended at ``t = 0``.

Poses between control periods are reconstructed exactly from the recorded state and inputs of the
period (the inputs are constant over a period), so a snapshot at any time shows where the robot was.
Obstacles are drawn where they really are (``Scenario.obstacles_at`` and ``velocities_at``: waypoint
and weaving motions included), not where a constant velocity would take them. Walls are filled
dark grey capsules in every xy view.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.model.robot import step as robot_step
from fpmpc.sim.simulate import COLUMNS

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.colors import Colormap, Normalize
    from matplotlib.figure import Figure

    from fpmpc.method.controller import Diagnostics
    from fpmpc.model.obstacles import Walls
    from fpmpc.model.robot import RobotSpec
    from fpmpc.sim.simulate import Trajectory

F = NDArray[np.float64]

DPI = 130  #: resolution of every figure [dots per inch]
TRAJECTORY_COLOR = "tab:blue"
OBSTACLE_COLOR = "tab:orange"
COMPARE_OBSTACLE = "0.45"  #: obstacles in comparisons (the runs take the colour cycle)
PREDICTION_COLOR = "tab:green"
ALLOWED_COLOR = "darkgreen"
FAILURE_COLOR = "red"
WALL_COLOR = "0.3"  #: walls (filled capsules)
TIME_CMAP = "viridis"  #: colormap over time (snapshots)
STEP_CMAP = "plasma"  #: colormap over the predictive step k (prohibited ranges)
ARROW_TIME = 2.0  #: [s] velocity arrows show the displacement over this time
WEDGE_RADIUS = 1.5  #: [m] radius of the prohibited-range wedges
TRACK_STEP = 0.1  #: [s] time between the points of an obstacle's drawn track

_STATE = [COLUMNS.index(c) for c in ("X", "Y", "theta_r", "theta_t")]
_INPUTS = [COLUMNS.index(c) for c in ("omega_r", "omega_t")]
_T = COLUMNS.index("t")
_EPS = 1e-9


# ------------------------------------------------------------------------------ public figures


def plot_snapshots(
    traj: Trajectory,
    path: str | Path,
    every: float = 2.0,
    times: Sequence[float] | None = None,
) -> Path:
    """The run in the xy plane with the robot and the obstacles at several instants (Figs. 6/7).

    The path is a blue line; at every ``every`` seconds (or at the given ``times``) the robot's true
    rectangle (solid, with a tick towards its front) and its capsule (dashed) and every obstacle are
    drawn in one colour of a time colormap. The final pose at ``end_time`` is drawn thicker, with a
    red cross when the run ended in a collision or infeasibility. Times after the end are skipped.
    """
    from matplotlib.cm import ScalarMappable

    if times is None and not every > 0.0:
        raise ValueError(f"every: must be > 0 s, got {every!r}")
    spec = traj.scenario.robot
    end = traj.end_time
    cmap, norm = _time_colors(end)
    fig = _figure(10.0, 6.0)
    ax = fig.add_subplot()

    _draw_walls(ax, traj)
    snaps, skipped = _snapshot_times(end, every, times)
    for t in snaps:
        colour = cmap(norm(t))
        pose = _state_at(traj, t)
        _draw_obstacles(ax, traj, t, colour)
        _draw_robot(ax, spec, pose, colour)
        _label_time(ax, spec, pose, t, colour)
    final = _state_at(traj, end)
    colour = cmap(norm(end))
    _draw_obstacles(ax, traj, end, colour, alpha=0.15, hatch="///")
    _draw_robot(ax, spec, final, colour, lw=2.4, zorder=6)
    xy = _path_xy(traj)
    ax.plot(xy[:, 0], xy[:, 1], color=TRAJECTORY_COLOR, lw=1.6, zorder=5)
    _draw_start_goal(ax, traj)
    _mark_end(ax, traj, final)

    _style_xy(ax, _run_title(traj))
    if skipped:
        _note(ax, f"{skipped} requested time(s) after the end ({end:.2f} s) skipped", "upper left")
    if traj.scenario.obstacles.count == 0:
        _note(ax, "no obstacles", "lower left")
    fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="time [s]", shrink=0.9)
    _xy_legend(fig, traj, extra=[("final pose", {"lw": 2.4, "color": "0.3"})])
    _fit_height(fig, ax, width=10.0, extra=1.8)
    return _save(fig, path)


def plot_snapshot_panels(
    traj: Trajectory,
    path: str | Path,
    times: Sequence[float],
    window: float | None = 3.0,
) -> Path:
    """A grid of close-ups, one per time in ``times`` (Fig. 9).

    Each panel shows the robot (rectangle + capsule) at that time, the obstacles then (with arrows
    of their velocity times ``ARROW_TIME``), the path up to then and the horizon poses the
    controller predicted in that control period. ``window`` is the half-size of the view around
    the robot [m] (``None``: the whole scene). Times outside the run say so in their panel.
    """
    times = [float(t) for t in times]
    n = max(len(times), 1)
    ncols = min(n, 4)
    nrows = math.ceil(n / ncols)
    fig = _figure(4.0 * ncols, 4.0 * nrows + 1.0)
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax in axes[len(times):]:
        ax.set_axis_off()
    if not times:
        _annotate(axes[0], "no times requested")
    scene = _scene_limits(traj) if window is None else None
    for ax, t in zip(axes, times, strict=False):
        _draw_panel(ax, traj, t, window, scene)
    fig.suptitle(_run_title(traj))
    _xy_legend(fig, traj, obstacle_color=OBSTACLE_COLOR, arrows=True,
               extra=[("predicted horizon", {"color": PREDICTION_COLOR, "lw": 0.8, "marker": "o",
                                             "ms": 3})])
    return _save(fig, path)


def plot_inputs(traj: Trajectory, path: str | Path) -> Path:
    """Inputs over time (Fig. 8): (a) body-frame velocity ``u_x, u_y``; (b) ``omega_r, omega_t``.

    Inputs are constant over a control period and drawn as steps up to ``end_time``.
    """
    fig = _figure(9.0, 6.0)
    ax_u, ax_w = fig.subplots(2, 1, sharex=True)
    series = [
        (ax_u, [("u_x", r"$u_x$", "tab:blue", 1.0), ("u_y", r"$u_y$", "tab:red", 1.0)],
         "(a) body-frame velocity", "velocity [m/s]"),
        (ax_w, [("omega_r", r"$\omega_r$", "tab:blue", 1.0),
                ("omega_t", r"$\omega_t$", "tab:gray", 0.6)],
         "(b) angular rates", "angular rate [rad/s]"),
    ]
    t = traj.column("t")
    for ax, cols, title, ylabel in series:
        ax.set_title(title, loc="left", fontsize=10)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if t.size == 0:
            _annotate(ax, "no control periods recorded")
            continue
        for name, label, colour, alpha in cols:
            _plot_steps(ax, t, traj.column(name), traj.end_time, label=label, color=colour,
                        alpha=alpha)
        _mark_end_time(ax, traj)
        ax.legend(loc="upper right", fontsize=8)
    ax_w.set_xlabel("time [s]")
    ax_w.set_xlim(0.0, max(traj.end_time, traj.control_period) * 1.02)
    fig.suptitle(_run_title(traj))
    return _save(fig, path)


def plot_prohibited_ranges(trajs: Mapping[str, Trajectory], time: float, path: str | Path) -> Path:
    """Predicted poses, obstacle models and prohibited ranges over the horizon (Fig. 4).

    One column per trajectory (in the mapping's order), at the control period nearest ``time`` that
    all runs with diagnostics have. Top: predicted capsules ``P_0..P_N`` and the obstacle model of
    each step ``k`` (the capsule from ``start[k]`` to ``end[k]``), coloured by ``k``, and the
    prohibited ranges of steps ``0, N/2, N`` as wedges from ``P_k``. Bottom: step ``k`` against
    direction, with the prohibited intervals as bars, the allowed bounds ``psi_bounds`` as a green
    segment, the predicted direction (dot) and the reference (cross).
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    if not trajs:
        raise ValueError("trajs: need at least one trajectory")
    picks = _common_periods(trajs, time)
    steps = max((len(trajs[name].diagnostics[i].predicted) - 1 for name, i in picks.items()
                 if i is not None), default=10)
    cmap = _colormap(STEP_CMAP, 0.0, 0.9)
    norm = Normalize(0, max(steps, 1))
    boxes = [_horizon_box(trajs[name].diagnostics[i], trajs[name].scenario.obstacles.radii)
             for name, i in picks.items() if i is not None]
    box = (np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)) \
        if boxes else None
    ncols = len(trajs)
    width = 5.5
    top = 4.0 if box is None else float(np.clip(width * _aspect(box), 2.5, 6.5))
    fig = _figure(width * ncols + 1.2, top + 5.0)
    axes = fig.subplots(2, ncols, squeeze=False, height_ratios=[top + 0.6, 4.0])
    for col, (name, tr) in enumerate(trajs.items()):
        ax_xy, ax_k = axes[0, col], axes[1, col]
        i = picks[name]
        label = tr.method if name == tr.method else f"{name} ({tr.method})"
        if i is None:
            for ax in (ax_xy, ax_k):
                _annotate(ax, f"{label}: no diagnostics recorded", blank=True)
            ax_xy.set_title(label)
            continue
        d = tr.diagnostics[i]
        t = float(tr.column("t")[i])
        ax_xy.set_title(f"{label}, t = {t:.2f} s")
        _draw_horizon(ax_xy, tr, d, cmap, norm)
        if box is not None:
            _set_box(ax_xy, box)
        _draw_range_chart(ax_k, d, cmap, norm)
    fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=axes[0, :].tolist(),
                 label="predictive step k", shrink=0.9)
    _range_legend(fig)
    fig.suptitle(f"{next(iter(trajs.values())).scenario.name}: prohibited ranges over the horizon "
                 f"(near t = {time:g} s)")
    return _save(fig, path)


def plot_comparison(trajs: Mapping[str, Trajectory], path: str | Path) -> Path:
    """The paths of several runs of one scenario on one xy plot.

    Each run in its own colour, labelled with its method and outcome, with its final pose; the
    obstacles at ``t = 0`` with velocity arrows and their tracks (faint, dashed) up to the latest
    end time, and the walls. The scenario (start, goal, obstacles, walls) is taken from the first
    run.
    """
    if not trajs:
        raise ValueError("trajs: need at least one trajectory")
    first = next(iter(trajs.values()))
    obst = first.scenario.obstacles
    t_max = max(tr.end_time for tr in trajs.values())
    fig = _figure(10.0, 6.0)
    ax = fig.add_subplot()
    _draw_walls(ax, first)
    tracks = _obstacle_centres(first, _track_times(t_max))  # (M, J, 2)
    for j in range(obst.count):
        ax.plot(tracks[:, j, 0], tracks[:, j, 1], ls="--", lw=0.9, color=COMPARE_OBSTACLE, alpha=0.6)
    _draw_obstacles(ax, first, 0.0, COMPARE_OBSTACLE, arrows=True)
    for idx, (name, tr) in enumerate(trajs.items()):
        colour = f"C{idx % 10}"
        method = tr.method if name == tr.method else f"{name} ({tr.method})"
        xy = _path_xy(tr)
        ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=1.8, zorder=5,
                label=f"{method}: {tr.outcome.value} at {tr.end_time:.1f} s")
        final = _state_at(tr, tr.end_time)
        _draw_robot(ax, tr.scenario.robot, final, colour, lw=1.6, zorder=6)
        _mark_end(ax, tr, final)
    _draw_start_goal(ax, first)
    _style_xy(ax, f"{first.scenario.name}: paths (obstacles at t = 0, tracks to {t_max:.1f} s)")
    if obst.count == 0:
        _note(ax, "no obstacles", "lower left")
    _xy_legend(fig, first, paths=ax.get_legend_handles_labels()[0], obstacle_color=COMPARE_OBSTACLE,
               arrows=True, robot=False, failed=any(_failed(tr) for tr in trajs.values()))
    _fit_height(fig, ax, width=10.0, extra=1.6)
    return _save(fig, path)


# ------------------------------------------------------------------------------ run data


def _start_state(traj: Trajectory) -> F:
    """The state at ``t = 0``: the first recorded row, else the scenario's start."""
    if traj.rows.shape[0]:
        return traj.rows[0, _STATE].astype(float)
    start = getattr(traj.scenario, "start", None)
    return np.zeros(4) if start is None else np.asarray(start, dtype=float).reshape(4)


def _state_at(traj: Trajectory, t: float) -> F:
    """The robot's state at time ``t`` (clipped to ``[0, end_time]``), exact between periods."""
    rows = traj.rows
    if rows.shape[0] == 0:
        return _start_state(traj)
    t = min(max(t, 0.0), traj.end_time)
    i = max(int(np.searchsorted(rows[:, _T], t + _EPS, side="right")) - 1, 0)
    x = rows[i, _STATE]
    tau = t - rows[i, _T]
    if tau <= _EPS:
        return x.astype(float)
    return robot_step(x, rows[i, _INPUTS], traj.scenario.robot.speed, tau)


def _path_xy(traj: Trajectory, until: float | None = None) -> F:
    """Robot centres along the run (fine-grained when recorded), or up to time ``until``."""
    if until is None:
        fine = getattr(traj, "path", None)
        if fine is not None and len(fine):
            return np.asarray(fine, dtype=float).reshape(-1, 2)
        until = traj.end_time
    rows = traj.rows
    keep = rows[rows[:, _T] < until - _EPS][:, _STATE[:2]] if rows.shape[0] else np.zeros((0, 2))
    return np.vstack([_start_state(traj)[None, :2], keep, _state_at(traj, until)[None, :2]])


def _obstacle_centres(traj: Trajectory, t: float | F) -> F:
    """True obstacle centres at time(s) ``t`` [s] (negative times as 0): (J, 2), or (M, J, 2)."""
    return traj.scenario.obstacles_at(np.maximum(np.asarray(t, dtype=float), 0.0))


def _obstacle_velocities(traj: Trajectory, t: float | F) -> F:
    """True obstacle velocities at time(s) ``t`` [s] (negative times as 0): (J, 2), or (M, J, 2)."""
    return traj.scenario.velocities_at(np.maximum(np.asarray(t, dtype=float), 0.0))


def _walls(traj: Trajectory) -> Walls:
    """The scenario's static walls."""
    return traj.scenario.walls


def _track_times(end: float) -> F:
    """Times from 0 to ``end`` [s] at most ``TRACK_STEP`` apart (both ends included)."""
    end = max(float(end), 0.0)
    return np.linspace(0.0, end, max(2, math.ceil(end / TRACK_STEP) + 1))


def _snapshot_times(
    end: float, every: float, times: Sequence[float] | None
) -> tuple[list[float], int]:
    """Snapshot times before the end (the final pose is drawn apart) and how many were skipped."""
    if times is None:
        grid = np.arange(0.0, end, every) if end > 0.0 else np.zeros(0)
        return [float(t) for t in grid if t < end - 1e-6], 0
    wanted = [float(t) for t in times]
    kept = [t for t in wanted if 0.0 <= t < end - 1e-6]
    return kept, sum(t > end for t in wanted)


def _diag_index(traj: Trajectory, t: float) -> int | None:
    """Index of the recorded control period nearest time ``t`` (None: no diagnostics)."""
    n = min(len(traj.diagnostics), traj.rows.shape[0])
    if n == 0:
        return None
    return int(np.argmin(np.abs(traj.rows[:n, _T] - t)))


def _common_periods(trajs: Mapping[str, Trajectory], time: float) -> dict[str, int | None]:
    """Per run, the control period nearest ``time`` clipped to the range that all runs recorded."""
    last = [tr.rows[min(len(tr.diagnostics), tr.rows.shape[0]) - 1, _T] for tr in trajs.values()
            if _diag_index(tr, 0.0) is not None]
    target = min(max(time, 0.0), min(last)) if last else time
    return {name: _diag_index(tr, target) for name, tr in trajs.items()}


def _run_title(traj: Trajectory) -> str:
    return (f"{traj.scenario.name} - {traj.method}: {traj.outcome.value} "
            f"at t = {traj.end_time:.2f} s")


def _failed(traj: Trajectory) -> bool:
    return traj.outcome.value in ("collision", "collision_while_stopped", "infeasible")


# ------------------------------------------------------------------------------ figure plumbing


def _figure(width: float, height: float) -> Figure:
    """A new figure on an Agg canvas with constrained layout."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: str | Path) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=DPI, format="png")
    return out


def _colormap(name: str, lo: float = 0.0, hi: float = 1.0) -> Colormap:
    """``name`` restricted to ``[lo, hi]`` (to avoid colours too pale on white)."""
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap

    return ListedColormap(colormaps[name](np.linspace(lo, hi, 256)), name=f"{name}_cut")


def _time_colors(end: float) -> tuple[Colormap, Normalize]:
    from matplotlib.colors import Normalize

    return _colormap(TIME_CMAP, 0.0, 0.92), Normalize(0.0, end if end > 0.0 else 1.0)


def _fit_height(fig: Figure, ax: Axes, width: float, extra: float) -> None:
    """Resize the figure so an equal-aspect plot of the current limits fills the width."""
    ax.autoscale_view()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    aspect = _aspect((np.array([x0, y0]), np.array([x1, y1])))
    fig.set_size_inches(width, float(np.clip(0.8 * width * aspect + extra, 3.5, 11.0)))


def _style_xy(ax: Axes, title: str | None = None) -> None:
    ax.set_aspect("equal", adjustable="datalim")
    ax.margins(0.04)
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    if title:
        ax.set_title(title)


def _annotate(ax: Axes, text: str, *, blank: bool = False) -> None:
    """A grey message in the middle of an axes (for missing data); ``blank`` also drops the ticks."""
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=10,
            color="0.35", wrap=True)
    if blank:
        ax.set_xticks([])
        ax.set_yticks([])


def _note(ax: Axes, text: str, loc: str) -> None:
    """A small grey note in a corner of an axes."""
    x = 0.02 if "left" in loc else 0.98
    y = 0.98 if "upper" in loc else 0.02
    ax.text(x, y, text, transform=ax.transAxes, fontsize=8, color="0.35",
            ha="left" if "left" in loc else "right", va="top" if "upper" in loc else "bottom")


def _xy_legend(
    fig: Figure,
    traj: Trajectory,
    *,
    paths: Sequence[Any] | None = None,
    obstacle_color: Any = "0.6",
    arrows: bool = False,
    robot: bool = True,
    failed: bool | None = None,
    extra: Sequence[tuple[str, dict[str, Any]]] = (),
) -> None:
    """One legend below the figure, of proxy artists for the xy elements.

    ``paths``: handles of the drawn paths (default: one blue "path"); ``failed``: whether to explain
    the red cross (default: whether ``traj`` failed).
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles: list[Any] = list(paths) if paths is not None else [
        Line2D([], [], color=TRAJECTORY_COLOR, lw=1.6, label="path")]
    if robot:
        handles.append(Line2D([], [], color="0.3", lw=1.3, label="robot (front tick)"))
        handles.append(Line2D([], [], color="0.3", lw=0.9, ls="--", label="capsule"))
    handles.extend(Line2D([], [], label=label, **kw) for label, kw in extra)
    if _walls(traj).count:
        handles.append(Patch(facecolor=WALL_COLOR, edgecolor=WALL_COLOR, label="wall"))
    if traj.scenario.obstacles.count:
        handles.append(Patch(facecolor=obstacle_color, edgecolor=obstacle_color, alpha=0.6,
                             label="obstacle"))
        if arrows:
            handles.append(Line2D([], [], color="0.25", lw=1.0, marker=">", ms=5,
                                  label=f"velocity x {ARROW_TIME:g} s"))
    handles.append(Line2D([], [], ls="", marker="s", color="k", ms=6, label="start"))
    handles.append(Line2D([], [], ls="", marker="*", color="gold", mec="k", ms=11,
                          label="goal (tolerance)"))
    if _failed(traj) if failed is None else failed:
        handles.append(Line2D([], [], ls="", marker="x", color=FAILURE_COLOR, mew=2.2, ms=9,
                              label="collision / infeasible"))
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 5), fontsize=8,
               frameon=False)


# ------------------------------------------------------------------------------ drawing helpers


def _capsule_outline(p0: ArrayLike, p1: ArrayLike, radius: float, n: int = 24) -> F:
    """Vertices of the capsule of segment ``[p0, p1]`` and ``radius`` (a circle if ``p0 == p1``)."""
    a, b = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    d = b - a
    phi = math.atan2(d[1], d[0]) if np.hypot(d[0], d[1]) > _EPS else 0.0
    back = phi + np.linspace(0.5 * math.pi, 1.5 * math.pi, n)
    front = phi + np.linspace(-0.5 * math.pi, 0.5 * math.pi, n)
    ring = np.concatenate([back, front])
    centre = np.concatenate([np.tile(a, (n, 1)), np.tile(b, (n, 1))])
    return centre + radius * np.column_stack([np.cos(ring), np.sin(ring)])


def _draw_capsule(ax: Axes, p0: ArrayLike, p1: ArrayLike, radius: float, color: Any,
                  **style: Any) -> None:
    """A capsule outline (``style``: Polygon keywords, e.g. ``ls``, ``lw``, ``fill``, ``alpha``)."""
    from matplotlib.patches import Polygon

    kw = {"fill": False, "lw": 1.0} | style
    ax.add_patch(Polygon(_capsule_outline(p0, p1, radius), closed=True, edgecolor=color,
                         facecolor=color, **kw))


def _robot_capsule(spec: RobotSpec, pose: ArrayLike) -> tuple[F, F]:
    """Ends of the robot's capsule axis (body y) at ``pose``."""
    p = np.asarray(pose, dtype=float)
    axis = float(spec.capsule_axis(p[2]))
    e = spec.capsule_half_length * np.array([math.cos(axis), math.sin(axis)])
    return p[:2] - e, p[:2] + e


def _robot_corners(spec: RobotSpec, pose: ArrayLike) -> F:
    """The rectangle's corners in the world frame, shape (4, 2)."""
    p = np.asarray(pose, dtype=float)
    c, s = math.cos(p[2]), math.sin(p[2])
    body = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [spec.half_depth, spec.half_width]
    return p[:2] + body @ np.array([[c, s], [-s, c]])


def _draw_robot(
    ax: Axes,
    spec: RobotSpec,
    pose: ArrayLike,
    color: Any,
    *,
    lw: float = 1.3,
    alpha: float = 1.0,
    capsule: bool = True,
    zorder: float = 4,
) -> None:
    """The robot's true rectangle, a tick from its centre to its front and (dashed) its capsule."""
    from matplotlib.patches import Polygon

    p = np.asarray(pose, dtype=float)
    ax.add_patch(Polygon(_robot_corners(spec, p), closed=True, fill=False, edgecolor=color, lw=lw,
                         alpha=alpha, zorder=zorder))
    front = p[:2] + spec.half_depth * np.array([math.cos(p[2]), math.sin(p[2])])
    ax.plot([p[0], front[0]], [p[1], front[1]], color=color, lw=lw, alpha=alpha, zorder=zorder)
    if capsule:
        a, b = _robot_capsule(spec, p)
        _draw_capsule(ax, a, b, spec.capsule_radius, color, ls="--", lw=0.6 * lw + 0.2,
                      alpha=alpha, zorder=zorder)


def _draw_obstacle(ax: Axes, centre: ArrayLike, radius: float, color: Any, *, alpha: float = 0.4,
                   hatch: str | None = None, zorder: float = 2) -> None:
    """A circular obstacle: translucent fill and a solid edge."""
    from matplotlib.colors import to_rgba
    from matplotlib.patches import Circle

    ax.add_patch(Circle(tuple(np.asarray(centre, dtype=float)), radius,
                        facecolor=to_rgba(color, alpha), edgecolor=color, lw=1.0, hatch=hatch,
                        zorder=zorder))


def _draw_arrow(ax: Axes, start: ArrayLike, vector: ArrayLike, color: Any) -> None:
    """An arrow from ``start`` by ``vector`` (not counted in the axes' data limits)."""
    a = np.asarray(start, dtype=float)
    b = a + np.asarray(vector, dtype=float)
    ax.annotate("", xy=tuple(b), xytext=tuple(a), zorder=7,
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.2, "shrinkA": 0,
                            "shrinkB": 0, "mutation_scale": 10})


def _draw_obstacles(ax: Axes, traj: Trajectory, t: float, color: Any, *, arrows: bool = False,
                    alpha: float = 0.4, hatch: str | None = None) -> None:
    """Every obstacle of the run at time ``t``, optionally with its velocity arrow (then)."""
    ob = traj.scenario.obstacles
    for centre, vel, rad in zip(_obstacle_centres(traj, t), _obstacle_velocities(traj, t), ob.radii,
                                strict=True):
        _draw_obstacle(ax, centre, float(rad), color, alpha=alpha, hatch=hatch)
        if arrows and np.hypot(vel[0], vel[1]) > _EPS:
            _draw_arrow(ax, centre, vel * ARROW_TIME, "0.25")


def _draw_walls(ax: Axes, traj: Trajectory, *, zorder: float = 1.5) -> None:
    """Every wall of the scenario: a filled dark grey capsule (segment grown by half its thickness)."""
    walls = _walls(traj)
    for a, b, r in zip(walls.starts, walls.ends, walls.radii, strict=True):
        _draw_capsule(ax, a, b, float(r), WALL_COLOR, fill=True, lw=0.8, zorder=zorder)


def _draw_start_goal(ax: Axes, traj: Trajectory) -> None:
    """The start (square) and the goal (star) with its tolerance circle."""
    from matplotlib.patches import Circle

    s = _start_state(traj)
    g = np.asarray(traj.scenario.goal, dtype=float)
    ax.plot(s[0], s[1], "s", color="k", ms=6, zorder=8)
    ax.plot(g[0], g[1], "*", color="gold", mec="k", ms=13, zorder=8)
    ax.add_patch(Circle(tuple(g), traj.scenario.goal_tolerance, fill=False, edgecolor="k",
                        ls=":", lw=1.0, zorder=8))


def _label_time(ax: Axes, spec: RobotSpec, pose: ArrayLike, t: float, color: Any) -> None:
    """A small time label just above the robot drawn at ``pose``."""
    a, b = _robot_capsule(spec, pose)
    top = float(np.max(_capsule_outline(a, b, spec.capsule_radius)[:, 1]))
    ax.annotate(f"{t:g} s", xy=(float(np.asarray(pose)[0]), top), xytext=(0, 3),
                textcoords="offset points", ha="center", va="bottom", fontsize=7, color=color,
                bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.7})


def _mark_end(ax: Axes, traj: Trajectory, final: ArrayLike) -> None:
    """A red cross and label at the final pose of a run that ended in collision or infeasibility."""
    if not _failed(traj):
        return
    p = np.asarray(final, dtype=float)
    ax.plot(p[0], p[1], "x", color=FAILURE_COLOR, ms=12, mew=2.5, zorder=9)
    ax.annotate(f"{traj.outcome.value} at {traj.end_time:.2f} s", xy=(p[0], p[1]),
                xytext=(10, -16), textcoords="offset points", color=FAILURE_COLOR, fontsize=9,
                fontweight="bold", zorder=9,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.75})


def _mark_end_time(ax: Axes, traj: Trajectory) -> None:
    """A vertical line at the end of the run, labelled with the outcome."""
    colour = FAILURE_COLOR if _failed(traj) else "0.4"
    ax.axvline(traj.end_time, color=colour, ls=":", lw=1.2)
    ax.annotate(f"{traj.outcome.value} ({traj.end_time:.2f} s)", xy=(traj.end_time, 0.5),
                xycoords=("data", "axes fraction"), xytext=(-3, 0), textcoords="offset points",
                rotation=90, ha="right", va="center", fontsize=8, color=colour)


def _plot_steps(ax: Axes, t: F, values: F, end: float, **style: Any) -> None:
    """A piecewise-constant signal held from each sample to the next, the last one up to ``end``."""
    tt = np.append(t, max(end, t[-1]))
    vv = np.append(values, values[-1])
    ax.plot(tt, vv, drawstyle="steps-post", lw=1.2, marker="." if t.size < 3 else None, **style)


# ------------------------------------------------------------------------------ panel (Fig. 9)


def _scene_limits(traj: Trajectory) -> tuple[float, float, float, float]:
    """A box holding the path, start, goal, the obstacles over the run and the walls."""
    pts = [_path_xy(traj), np.asarray(traj.scenario.goal, dtype=float)[None]]
    ob = traj.scenario.obstacles
    if ob.count:
        pts.append(_obstacle_centres(traj, _track_times(traj.end_time)).reshape(-1, 2))
    walls = _walls(traj)
    if walls.count:
        pts += [walls.starts, walls.ends]
    allp = np.vstack(pts)
    pad = 1.0 + float(np.max(np.concatenate([ob.radii, walls.radii]), initial=0.0))
    lo, hi = allp.min(axis=0) - pad, allp.max(axis=0) + pad
    return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


def _draw_panel(ax: Axes, traj: Trajectory, t: float, window: float | None,
                scene: tuple[float, float, float, float] | None) -> None:
    """One close-up of :func:`plot_snapshot_panels`."""
    spec = traj.scenario.robot
    end = traj.end_time
    ax.set_title(f"t = {t:g} s", fontsize=10)
    if t < 0.0 or t > end + 1e-6:
        _annotate(ax, f"after the end of the run\n({traj.outcome.value} at {end:.2f} s)"
                  if t > 0.0 else "before the start of the run", blank=True)
        return
    pose = _state_at(traj, t)
    xy = _path_xy(traj, until=t)
    ax.plot(xy[:, 0], xy[:, 1], color=TRAJECTORY_COLOR, lw=1.4, zorder=3)
    _draw_walls(ax, traj)
    _draw_obstacles(ax, traj, t, OBSTACLE_COLOR, arrows=True, alpha=0.5)
    i = _diag_index(traj, t)
    centre = pose[:2]
    if i is None:
        _note(ax, "no diagnostics: no prediction", "upper left")
    else:
        pred = traj.diagnostics[i].predicted
        for k in range(2, pred.shape[0], 2):
            _draw_robot(ax, spec, pred[k], PREDICTION_COLOR, lw=0.7, alpha=0.55, capsule=False,
                        zorder=3)
        ax.plot(pred[:, 0], pred[:, 1], "o-", color=PREDICTION_COLOR, ms=2.5, lw=0.8, zorder=4)
        centre = 0.5 * (pose[:2] + pred[-1, :2])
    _draw_robot(ax, spec, pose, "k", lw=1.8, zorder=6)
    _draw_start_goal(ax, traj)
    if t >= end - 1e-6:
        _mark_end(ax, traj, pose)
    if scene is None:
        w = 3.0 if window is None else window
        ax.set_xlim(centre[0] - w, centre[0] + w)
        ax.set_ylim(centre[1] - w, centre[1] + w)
    else:
        ax.set_xlim(scene[0], scene[1])
        ax.set_ylim(scene[2], scene[3])
    ax.set_aspect("equal", adjustable="box")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")


# ------------------------------------------------------------------------------ ranges (Fig. 4)


def _wrap_deg(a: float) -> float:
    """Degrees wrapped onto ``[-180, 180)``."""
    return (a + 180.0) % 360.0 - 180.0


def _spans(lo: float, hi: float) -> list[tuple[float, float]]:
    """The arc from ``lo`` counter-clockwise to ``hi`` [rad] as ``(left, width)`` spans [deg] on
    ``[-180, 180)``, split where it wraps; the full circle when ``hi - lo >= 2 pi``."""
    width = math.degrees(hi - lo)
    if width >= 360.0 - _EPS:
        return [(-180.0, 360.0)]
    left = _wrap_deg(math.degrees(lo))
    if left + width <= 180.0:
        return [(left, width)]
    return [(left, 180.0 - left), (-180.0, left + width - 180.0)]


def _draw_horizon(ax: Axes, traj: Trajectory, d: Diagnostics, cmap: Colormap,
                  norm: Normalize) -> None:
    """The xy part of Fig. 4: predicted capsules, obstacle models per step and wedges."""
    from matplotlib.patches import Wedge

    spec = traj.scenario.robot
    pred = d.predicted
    n = pred.shape[0] - 1
    starts, ends = d.obstacle_segments
    radii = traj.scenario.obstacles.radii
    _draw_walls(ax, traj)
    for k in range(n + 1):
        colour = cmap(norm(k))
        for j in range(radii.shape[0]):
            _draw_capsule(ax, starts[k, j], ends[k, j], float(radii[j]), colour, lw=1.0,
                          fill=True, alpha=0.12 if k else 0.3, zorder=2)
            _draw_capsule(ax, starts[k, j], ends[k, j], float(radii[j]), colour, lw=0.9, zorder=2)
        a, b = _robot_capsule(spec, pred[k])
        _draw_capsule(ax, a, b, spec.capsule_radius, colour, lw=1.0, ls="--", zorder=4)
    _draw_robot(ax, spec, pred[0], "k", lw=1.6, capsule=False, zorder=5)
    ax.plot(pred[:, 0], pred[:, 1], "o-", color="0.3", ms=2.5, lw=0.8, zorder=5)
    shown = sorted({0, n // 2, n}) if d.prohibited else []
    for k in shown:
        colour = cmap(norm(k))
        for lo, hi in d.prohibited[k]:
            deg0 = math.degrees(lo)
            ax.add_patch(Wedge(tuple(pred[k, :2]), WEDGE_RADIUS, deg0,
                               deg0 + min(math.degrees(hi - lo), 360.0), facecolor=colour,
                               edgecolor=colour, alpha=0.22, lw=1.0, zorder=3))
    if not d.prohibited:
        _note(ax, "no prohibited ranges recorded (rotation QP failed)", "upper left")
    elif not any(d.prohibited):
        _note(ax, "no prohibited ranges in this period", "upper left")
    else:
        _note(ax, f"wedges: prohibited ranges at k = {', '.join(map(str, shown))}", "upper left")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")


def _horizon_box(d: Diagnostics, radii: F) -> tuple[F, F]:
    """Box of the predicted poses with their wedges and the obstacle models near them."""
    pred = d.predicted
    starts, ends = d.obstacle_segments
    reach = WEDGE_RADIUS + 0.3
    lo, hi = pred[:, :2].min(axis=0) - reach, pred[:, :2].max(axis=0) + reach
    if radii.size:
        pts = np.concatenate([starts, ends], axis=0)  # (2(N+1), J, 2)
        gaps = np.linalg.norm(pts[:, :, None, :] - pred[None, None, :, :2], axis=-1)
        near = gaps.min(axis=(0, 2))
        for j in np.flatnonzero(near < reach + 1.0 + radii):
            lo = np.minimum(lo, pts[:, j].min(axis=0) - radii[j] - 0.2)
            hi = np.maximum(hi, pts[:, j].max(axis=0) + radii[j] + 0.2)
    return lo, hi


def _aspect(box: tuple[F, F]) -> float:
    """Height over width of a box (lo, hi corners)."""
    size = np.asarray(box[1]) - np.asarray(box[0])
    return float(size[1] / max(size[0], _EPS))


def _set_box(ax: Axes, box: tuple[F, F]) -> None:
    """Show at least ``box`` (lo, hi corners) at equal aspect, widening it to fill the axes."""
    ax.dataLim.set_points(np.array([box[0], box[1]], dtype=float))
    ax.margins(0.0)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()


def _draw_range_chart(ax: Axes, d: Diagnostics, cmap: Colormap, norm: Normalize) -> None:
    """Step k against direction: prohibited bars, allowed bounds, predicted direction, reference."""
    pred = d.predicted
    n = pred.shape[0] - 1
    for k, ranges in enumerate(d.prohibited):
        spans = [s for lo, hi in ranges for s in _spans(lo, hi)]
        if spans:
            ax.broken_barh(spans, (k - 0.3, 0.6), facecolors=cmap(norm(k)), alpha=0.7, zorder=2)
    for k in range(1, n + 1):
        lo, hi = d.psi_bounds[k - 1]
        if np.isnan(lo) or np.isnan(hi):
            continue
        if lo > hi:
            ax.text(0.0, k, "nothing allowed", ha="center", va="center", fontsize=7,
                    color=FAILURE_COLOR, zorder=5)
            continue
        if np.isinf(lo) or np.isinf(hi):
            lo, hi = -math.pi, math.pi
        for left, width in _spans(lo, hi):
            ax.plot([left, left + width], [k, k], color=ALLOWED_COLOR, lw=1.6, zorder=3)
        if hi - lo < 2.0 * math.pi:
            ends = [_wrap_deg(math.degrees(lo)), _wrap_deg(math.degrees(hi))]
            ax.plot(ends, [k, k], ls="", marker="|", color=ALLOWED_COLOR, ms=9, mew=1.8, zorder=3)
    if np.all(np.isnan(d.psi_bounds)):
        _note(ax, "rotation QP failed: no direction bounds", "upper left")
    psi = np.array([_wrap_deg(math.degrees(p)) for p in pred[:, 2] + pred[:, 3]])
    ax.plot(psi, np.arange(n + 1), ls="", marker="o", color="k", ms=3.5, zorder=4)
    ref = [_wrap_deg(math.degrees(p)) for p in d.psi_ref]
    ax.plot(ref, np.arange(1, n + 1), ls="", marker="x", color="tab:blue", ms=5, zorder=4)
    ax.set_xlim(-180.0, 180.0)
    ax.set_xticks(np.arange(-180, 181, 45))
    ax.set_ylim(-0.7, n + 0.7)
    ax.set_yticks(range(n + 1))
    ax.tick_params(axis="y", labelsize=7)
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("world direction [deg]")
    ax.set_ylabel("predictive step k")


def _range_legend(fig: Figure) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [
        Patch(facecolor="0.5", alpha=0.7, label="prohibited (colour of k)"),
        Line2D([], [], color=ALLOWED_COLOR, lw=1.6, marker="|", ms=8,
               label=r"allowed $\psi$ bounds"),
        Line2D([], [], ls="", marker="o", color="k", ms=3.5, label=r"predicted $\psi_k$"),
        Line2D([], [], ls="", marker="x", color="tab:blue", ms=5, label=r"reference $\psi$"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8,
               frameon=False)
