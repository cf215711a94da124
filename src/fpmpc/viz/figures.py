"""Figures of simulated runs, after the paper's figures.

* :func:`plot_snapshots` - the xy plane with the robot and the obstacles every few seconds
  (Figs. 6/7);
* :func:`plot_snapshot_panels` - a grid of close-ups with the predicted horizon (Fig. 9);
* :func:`plot_inputs` - body-frame velocity and angular rates over time (Fig. 8);
* :func:`plot_prohibited_ranges` - predicted poses, obstacle models and prohibited ranges over the
  horizon, one column per method (Fig. 4);
* :func:`plot_comparison` - the paths of several runs of one scenario.

Each function draws one figure (:func:`fpmpc.viz.canvas.new_figure`), writes it as a PNG to
``path`` and returns that path. matplotlib is imported only when a figure is drawn. Every function
copes with runs without obstacles, without recorded diagnostics, and runs that ended at ``t = 0``.
Poses and obstacles come from :mod:`fpmpc.viz.trajectory` (exact between control periods, the
obstacles' true motion); the shapes from :mod:`fpmpc.viz.draw`. Walls are filled dark grey
capsules in every xy view.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from fpmpc.viz.canvas import (
    STEP_CMAP,
    annotate,
    box_aspect,
    colormap,
    fit_height,
    new_figure,
    note,
    save_png,
    set_box,
    style_xy,
    time_colors,
)
from fpmpc.viz.draw import (
    COMPARE_OBSTACLE,
    OBSTACLE_COLOR,
    PREDICTION_COLOR,
    TRAJECTORY_COLOR,
    WEDGE_RADIUS,
    draw_horizon,
    draw_obstacles,
    draw_range_chart,
    draw_robot,
    draw_start_goal,
    draw_steps,
    draw_walls,
    label_time,
    mark_end,
    mark_end_time,
    range_legend,
    xy_legend,
)
from fpmpc.viz.trajectory import (
    common_periods,
    diag_index,
    has_far_obstacles,
    is_failure,
    obstacle_centres,
    path_xy,
    run_title,
    scene_limits,
    snapshot_times,
    state_at,
    track_times,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from fpmpc.method.controller import Diagnostics
    from fpmpc.sim.simulate import Trajectory

F = NDArray[np.float64]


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
    cmap, norm = time_colors(end)
    fig = new_figure(10.0, 6.0)
    ax = fig.add_subplot()

    draw_walls(ax, traj)
    snaps, skipped = snapshot_times(end, every, times)
    for t in snaps:
        colour = cmap(norm(t))
        pose = state_at(traj, t)
        draw_obstacles(ax, traj, t, colour)
        draw_robot(ax, spec, pose, colour)
        label_time(ax, spec, pose, t, colour)
    final = state_at(traj, end)
    colour = cmap(norm(end))
    draw_obstacles(ax, traj, end, colour, alpha=0.15, hatch="///")
    draw_robot(ax, spec, final, colour, lw=2.4, zorder=6)
    xy = path_xy(traj)
    ax.plot(xy[:, 0], xy[:, 1], color=TRAJECTORY_COLOR, lw=1.6, zorder=5)
    draw_start_goal(ax, traj)
    mark_end(ax, traj, final)

    style_xy(ax, run_title(traj))
    if has_far_obstacles(traj):  # a crowd's whole walk would make the robot a dot
        x0, x1, y0, y1 = scene_limits(traj)
        set_box(ax, (np.array([x0, y0]), np.array([x1, y1])))
    if skipped:
        note(ax, f"{skipped} requested time(s) after the end ({end:.2f} s) skipped", "upper left")
    if traj.scenario.obstacles.count == 0:
        note(ax, "no obstacles", "lower left")
    fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="time [s]", shrink=0.9)
    xy_legend(fig, traj, extra=[("final pose", {"lw": 2.4, "color": "0.3"})])
    fit_height(fig, ax, width=10.0, extra=1.8)
    return save_png(fig, path)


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
    fig = new_figure(4.0 * ncols, 4.0 * nrows + 1.0)
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax in axes[len(times):]:
        ax.set_axis_off()
    if not times:
        annotate(axes[0], "no times requested")
    scene = scene_limits(traj) if window is None else None
    for ax, t in zip(axes, times, strict=False):
        _draw_panel(ax, traj, t, window, scene)
    fig.suptitle(run_title(traj))
    xy_legend(fig, traj, obstacle_color=OBSTACLE_COLOR, arrows=True,
              extra=[("predicted horizon", {"color": PREDICTION_COLOR, "lw": 0.8, "marker": "o",
                                            "ms": 3})])
    return save_png(fig, path)


def plot_inputs(traj: Trajectory, path: str | Path) -> Path:
    """Inputs over time (Fig. 8): (a) body-frame velocity ``u_x, u_y``; (b) ``omega_r, omega_t``.

    Inputs are constant over a control period and drawn as steps up to ``end_time``.
    """
    fig = new_figure(9.0, 6.0)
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
            annotate(ax, "no control periods recorded")
            continue
        for name, label, colour, alpha in cols:
            draw_steps(ax, t, traj.column(name), traj.end_time, label=label, color=colour,
                       alpha=alpha)
        mark_end_time(ax, traj)
        ax.legend(loc="upper right", fontsize=8)
    ax_w.set_xlabel("time [s]")
    ax_w.set_xlim(0.0, max(traj.end_time, traj.control_period) * 1.02)
    fig.suptitle(run_title(traj))
    return save_png(fig, path)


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
    picks = common_periods(trajs, time)
    steps = max((len(trajs[name].diagnostics[i].predicted) - 1 for name, i in picks.items()
                 if i is not None), default=10)
    cmap = colormap(STEP_CMAP, 0.0, 0.9)
    norm = Normalize(0, max(steps, 1))
    boxes = [_horizon_box(trajs[name].diagnostics[i], trajs[name].scenario.obstacles.radii)
             for name, i in picks.items() if i is not None]
    box = (np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)) \
        if boxes else None
    ncols = len(trajs)
    width = 5.5
    top = 4.0 if box is None else float(np.clip(width * box_aspect(box), 2.5, 6.5))
    fig = new_figure(width * ncols + 1.2, top + 5.0)
    axes = fig.subplots(2, ncols, squeeze=False, height_ratios=[top + 0.6, 4.0])
    for col, (name, tr) in enumerate(trajs.items()):
        ax_xy, ax_k = axes[0, col], axes[1, col]
        i = picks[name]
        label = tr.method if name == tr.method else f"{name} ({tr.method})"
        if i is None:
            for ax in (ax_xy, ax_k):
                annotate(ax, f"{label}: no diagnostics recorded", blank=True)
            ax_xy.set_title(label)
            continue
        d = tr.diagnostics[i]
        t = float(tr.column("t")[i])
        ax_xy.set_title(f"{label}, t = {t:.2f} s")
        draw_horizon(ax_xy, tr, d, cmap, norm)
        if box is not None:
            set_box(ax_xy, box)
        draw_range_chart(ax_k, d, cmap, norm)
    fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=axes[0, :].tolist(),
                 label="predictive step k", shrink=0.9)
    range_legend(fig)
    fig.suptitle(f"{next(iter(trajs.values())).scenario.name}: prohibited ranges over the horizon "
                 f"(near t = {time:g} s)")
    return save_png(fig, path)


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
    fig = new_figure(10.0, 6.0)
    ax = fig.add_subplot()
    draw_walls(ax, first)
    tracks = obstacle_centres(first, track_times(t_max))  # (M, J, 2)
    for j in range(obst.count):
        ax.plot(tracks[:, j, 0], tracks[:, j, 1], ls="--", lw=0.9, color=COMPARE_OBSTACLE, alpha=0.6)
    draw_obstacles(ax, first, 0.0, COMPARE_OBSTACLE, arrows=True)
    for idx, (name, tr) in enumerate(trajs.items()):
        colour = f"C{idx % 10}"
        method = tr.method if name == tr.method else f"{name} ({tr.method})"
        xy = path_xy(tr)
        ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=1.8, zorder=5,
                label=f"{method}: {tr.outcome.value} at {tr.end_time:.1f} s")
        final = state_at(tr, tr.end_time)
        draw_robot(ax, tr.scenario.robot, final, colour, lw=1.6, zorder=6)
        mark_end(ax, tr, final)
    draw_start_goal(ax, first)
    style_xy(ax, f"{first.scenario.name}: paths (obstacles at t = 0, tracks to {t_max:.1f} s)")
    if obst.count == 0:
        note(ax, "no obstacles", "lower left")
    xy_legend(fig, first, paths=ax.get_legend_handles_labels()[0], obstacle_color=COMPARE_OBSTACLE,
              arrows=True, robot=False, failed=any(is_failure(tr) for tr in trajs.values()))
    fit_height(fig, ax, width=10.0, extra=1.6)
    return save_png(fig, path)


def _draw_panel(ax: Axes, traj: Trajectory, t: float, window: float | None,
                scene: tuple[float, float, float, float] | None) -> None:
    """One close-up of :func:`plot_snapshot_panels`."""
    spec = traj.scenario.robot
    end = traj.end_time
    ax.set_title(f"t = {t:g} s", fontsize=10)
    if t < 0.0 or t > end + 1e-6:
        annotate(ax, f"after the end of the run\n({traj.outcome.value} at {end:.2f} s)"
                 if t > 0.0 else "before the start of the run", blank=True)
        return
    pose = state_at(traj, t)
    xy = path_xy(traj, until=t)
    ax.plot(xy[:, 0], xy[:, 1], color=TRAJECTORY_COLOR, lw=1.4, zorder=3)
    draw_walls(ax, traj)
    draw_obstacles(ax, traj, t, OBSTACLE_COLOR, arrows=True, alpha=0.5)
    i = diag_index(traj, t)
    centre = pose[:2]
    if i is None:
        note(ax, "no diagnostics: no prediction", "upper left")
    else:
        pred = traj.diagnostics[i].predicted
        for k in range(2, pred.shape[0], 2):
            draw_robot(ax, spec, pred[k], PREDICTION_COLOR, lw=0.7, alpha=0.55, capsule=False,
                       zorder=3)
        ax.plot(pred[:, 0], pred[:, 1], "o-", color=PREDICTION_COLOR, ms=2.5, lw=0.8, zorder=4)
        centre = 0.5 * (pose[:2] + pred[-1, :2])
    draw_robot(ax, spec, pose, "k", lw=1.8, zorder=6)
    draw_start_goal(ax, traj)
    if t >= end - 1e-6:
        mark_end(ax, traj, pose)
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
