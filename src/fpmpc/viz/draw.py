"""Drawing primitives of the viewer, on a matplotlib ``Axes`` (imported only when drawing).

The robot (true rectangle, a tick towards its front, its capsule), capsules, circular obstacles
with velocity arrows, walls (filled dark grey capsules), start and goal, the marks of a run's end,
piecewise-constant signals, the legend of the xy views, and the prohibited ranges of one control
period: over the horizon in the xy plane (:func:`draw_horizon`) and per predictive step against
direction (:func:`draw_range_chart`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.viz.canvas import note
from fpmpc.viz.trajectory import (
    EPS,
    is_failure,
    obstacle_centres,
    obstacle_velocities,
    start_state,
    walls_of,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.colors import Colormap, Normalize
    from matplotlib.figure import Figure

    from fpmpc.method.controller import Diagnostics
    from fpmpc.model.robot import RobotSpec
    from fpmpc.sim.simulate import Trajectory

F = NDArray[np.float64]

TRAJECTORY_COLOR = "tab:blue"
OBSTACLE_COLOR = "tab:orange"
COMPARE_OBSTACLE = "0.45"  #: obstacles in comparisons (the runs take the colour cycle)
PREDICTION_COLOR = "tab:green"
ALLOWED_COLOR = "darkgreen"
FAILURE_COLOR = "red"
WALL_COLOR = "0.3"  #: walls (filled capsules)
ARROW_TIME = 2.0  #: [s] velocity arrows show the displacement over this time
WEDGE_RADIUS = 1.5  #: [m] radius of the prohibited-range wedges


def capsule_outline(p0: ArrayLike, p1: ArrayLike, radius: float, n: int = 24) -> F:
    """Vertices of the capsule of segment ``[p0, p1]`` and ``radius`` (a circle if ``p0 == p1``)."""
    a, b = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    d = b - a
    phi = math.atan2(d[1], d[0]) if np.hypot(d[0], d[1]) > EPS else 0.0
    back = phi + np.linspace(0.5 * math.pi, 1.5 * math.pi, n)
    front = phi + np.linspace(-0.5 * math.pi, 0.5 * math.pi, n)
    ring = np.concatenate([back, front])
    centre = np.concatenate([np.tile(a, (n, 1)), np.tile(b, (n, 1))])
    return centre + radius * np.column_stack([np.cos(ring), np.sin(ring)])


def draw_capsule(ax: Axes, p0: ArrayLike, p1: ArrayLike, radius: float, color: Any,
                 **style: Any) -> None:
    """A capsule outline (``style``: Polygon keywords, e.g. ``ls``, ``lw``, ``fill``, ``alpha``)."""
    from matplotlib.patches import Polygon

    kw = {"fill": False, "lw": 1.0} | style
    ax.add_patch(Polygon(capsule_outline(p0, p1, radius), closed=True, edgecolor=color,
                         facecolor=color, **kw))


def robot_capsule(spec: RobotSpec, pose: ArrayLike) -> tuple[F, F]:
    """Ends of the robot's capsule axis (body y) at ``pose``."""
    p = np.asarray(pose, dtype=float)
    axis = float(spec.capsule_axis(p[2]))
    e = spec.capsule_half_length * np.array([math.cos(axis), math.sin(axis)])
    return p[:2] - e, p[:2] + e


def robot_corners(spec: RobotSpec, pose: ArrayLike) -> F:
    """The rectangle's corners in the world frame, shape (4, 2)."""
    p = np.asarray(pose, dtype=float)
    c, s = math.cos(p[2]), math.sin(p[2])
    body = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [spec.half_depth, spec.half_width]
    return p[:2] + body @ np.array([[c, s], [-s, c]])


def draw_robot(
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
    ax.add_patch(Polygon(robot_corners(spec, p), closed=True, fill=False, edgecolor=color, lw=lw,
                         alpha=alpha, zorder=zorder))
    front = p[:2] + spec.half_depth * np.array([math.cos(p[2]), math.sin(p[2])])
    ax.plot([p[0], front[0]], [p[1], front[1]], color=color, lw=lw, alpha=alpha, zorder=zorder)
    if capsule:
        a, b = robot_capsule(spec, p)
        draw_capsule(ax, a, b, spec.capsule_radius, color, ls="--", lw=0.6 * lw + 0.2,
                     alpha=alpha, zorder=zorder)


def draw_obstacle(ax: Axes, centre: ArrayLike, radius: float, color: Any, *, alpha: float = 0.4,
                  hatch: str | None = None, zorder: float = 2) -> None:
    """A circular obstacle: translucent fill and a solid edge."""
    from matplotlib.colors import to_rgba
    from matplotlib.patches import Circle

    ax.add_patch(Circle(tuple(np.asarray(centre, dtype=float)), radius,
                        facecolor=to_rgba(color, alpha), edgecolor=color, lw=1.0, hatch=hatch,
                        zorder=zorder))


def draw_arrow(ax: Axes, start: ArrayLike, vector: ArrayLike, color: Any) -> None:
    """An arrow from ``start`` by ``vector`` (not counted in the axes' data limits)."""
    a = np.asarray(start, dtype=float)
    b = a + np.asarray(vector, dtype=float)
    ax.annotate("", xy=tuple(b), xytext=tuple(a), zorder=7,
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.2, "shrinkA": 0,
                            "shrinkB": 0, "mutation_scale": 10})


def draw_obstacles(ax: Axes, traj: Trajectory, t: float, color: Any, *, arrows: bool = False,
                   alpha: float = 0.4, hatch: str | None = None) -> None:
    """Every obstacle of the run at time ``t``, optionally with its velocity arrow (then)."""
    ob = traj.scenario.obstacles
    for centre, vel, rad in zip(obstacle_centres(traj, t), obstacle_velocities(traj, t), ob.radii,
                                strict=True):
        draw_obstacle(ax, centre, float(rad), color, alpha=alpha, hatch=hatch)
        if arrows and np.hypot(vel[0], vel[1]) > EPS:
            draw_arrow(ax, centre, vel * ARROW_TIME, "0.25")


def draw_walls(ax: Axes, traj: Trajectory, *, zorder: float = 1.5) -> None:
    """Every wall of the scenario: a filled dark grey capsule (segment grown by half its thickness)."""
    walls = walls_of(traj)
    for a, b, r in zip(walls.starts, walls.ends, walls.radii, strict=True):
        draw_capsule(ax, a, b, float(r), WALL_COLOR, fill=True, lw=0.8, zorder=zorder)


def draw_start_goal(ax: Axes, traj: Trajectory) -> None:
    """The start (square) and the goal (star) with its tolerance circle."""
    from matplotlib.patches import Circle

    s = start_state(traj)
    g = np.asarray(traj.scenario.goal, dtype=float)
    ax.plot(s[0], s[1], "s", color="k", ms=6, zorder=8)
    ax.plot(g[0], g[1], "*", color="gold", mec="k", ms=13, zorder=8)
    ax.add_patch(Circle(tuple(g), traj.scenario.goal_tolerance, fill=False, edgecolor="k",
                        ls=":", lw=1.0, zorder=8))


def label_time(ax: Axes, spec: RobotSpec, pose: ArrayLike, t: float, color: Any) -> None:
    """A small time label just above the robot drawn at ``pose``."""
    a, b = robot_capsule(spec, pose)
    top = float(np.max(capsule_outline(a, b, spec.capsule_radius)[:, 1]))
    ax.annotate(f"{t:g} s", xy=(float(np.asarray(pose)[0]), top), xytext=(0, 3),
                textcoords="offset points", ha="center", va="bottom", fontsize=7, color=color,
                bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.7})


def mark_end(ax: Axes, traj: Trajectory, final: ArrayLike) -> None:
    """A red cross and label at the final pose of a run that ended in collision or infeasibility."""
    if not is_failure(traj):
        return
    p = np.asarray(final, dtype=float)
    ax.plot(p[0], p[1], "x", color=FAILURE_COLOR, ms=12, mew=2.5, zorder=9)
    ax.annotate(f"{traj.outcome.value} at {traj.end_time:.2f} s", xy=(p[0], p[1]),
                xytext=(10, -16), textcoords="offset points", color=FAILURE_COLOR, fontsize=9,
                fontweight="bold", zorder=9,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.75})


def mark_end_time(ax: Axes, traj: Trajectory) -> None:
    """A vertical line at the end of the run, labelled with the outcome."""
    colour = FAILURE_COLOR if is_failure(traj) else "0.4"
    ax.axvline(traj.end_time, color=colour, ls=":", lw=1.2)
    ax.annotate(f"{traj.outcome.value} ({traj.end_time:.2f} s)", xy=(traj.end_time, 0.5),
                xycoords=("data", "axes fraction"), xytext=(-3, 0), textcoords="offset points",
                rotation=90, ha="right", va="center", fontsize=8, color=colour)


def draw_steps(ax: Axes, t: F, values: F, end: float, **style: Any) -> None:
    """A piecewise-constant signal held from each sample to the next, the last one up to ``end``."""
    tt = np.append(t, max(end, t[-1]))
    vv = np.append(values, values[-1])
    ax.plot(tt, vv, drawstyle="steps-post", lw=1.2, marker="." if t.size < 3 else None, **style)


def xy_legend(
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
    if walls_of(traj).count:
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
    if is_failure(traj) if failed is None else failed:
        handles.append(Line2D([], [], ls="", marker="x", color=FAILURE_COLOR, mew=2.2, ms=9,
                              label="collision / infeasible"))
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 5), fontsize=8,
               frameon=False)


def wrap_deg(a: float) -> float:
    """Degrees wrapped onto ``[-180, 180)``."""
    return (a + 180.0) % 360.0 - 180.0


def arc_spans(lo: float, hi: float) -> list[tuple[float, float]]:
    """The arc from ``lo`` counter-clockwise to ``hi`` [rad] as ``(left, width)`` spans [deg] on
    ``[-180, 180)``, split where it wraps; the full circle when ``hi - lo >= 2 pi``."""
    width = math.degrees(hi - lo)
    if width >= 360.0 - EPS:
        return [(-180.0, 360.0)]
    left = wrap_deg(math.degrees(lo))
    if left + width <= 180.0:
        return [(left, width)]
    return [(left, 180.0 - left), (-180.0, left + width - 180.0)]


def draw_horizon(ax: Axes, traj: Trajectory, d: Diagnostics, cmap: Colormap,
                 norm: Normalize) -> None:
    """The xy part of Fig. 4: predicted capsules, obstacle models per step and wedges."""
    from matplotlib.patches import Wedge

    spec = traj.scenario.robot
    pred = d.predicted
    n = pred.shape[0] - 1
    starts, ends = d.obstacle_segments
    radii = traj.scenario.obstacles.radii
    draw_walls(ax, traj)
    for k in range(n + 1):
        colour = cmap(norm(k))
        for j in range(radii.shape[0]):
            draw_capsule(ax, starts[k, j], ends[k, j], float(radii[j]), colour, lw=1.0,
                         fill=True, alpha=0.12 if k else 0.3, zorder=2)
            draw_capsule(ax, starts[k, j], ends[k, j], float(radii[j]), colour, lw=0.9, zorder=2)
        a, b = robot_capsule(spec, pred[k])
        draw_capsule(ax, a, b, spec.capsule_radius, colour, lw=1.0, ls="--", zorder=4)
    draw_robot(ax, spec, pred[0], "k", lw=1.6, capsule=False, zorder=5)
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
        note(ax, "no prohibited ranges recorded (rotation QP failed)", "upper left")
    elif not any(d.prohibited):
        note(ax, "no prohibited ranges in this period", "upper left")
    else:
        note(ax, f"wedges: prohibited ranges at k = {', '.join(map(str, shown))}", "upper left")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")


def draw_range_chart(ax: Axes, d: Diagnostics, cmap: Colormap, norm: Normalize) -> None:
    """Step k against direction: prohibited bars, allowed bounds, predicted direction, reference."""
    pred = d.predicted
    n = pred.shape[0] - 1
    for k, ranges in enumerate(d.prohibited):
        spans = [s for lo, hi in ranges for s in arc_spans(lo, hi)]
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
        for left, width in arc_spans(lo, hi):
            ax.plot([left, left + width], [k, k], color=ALLOWED_COLOR, lw=1.6, zorder=3)
        if hi - lo < 2.0 * math.pi:
            ends = [wrap_deg(math.degrees(lo)), wrap_deg(math.degrees(hi))]
            ax.plot(ends, [k, k], ls="", marker="|", color=ALLOWED_COLOR, ms=9, mew=1.8, zorder=3)
    if np.all(np.isnan(d.psi_bounds)):
        note(ax, "rotation QP failed: no direction bounds", "upper left")
    psi = np.array([wrap_deg(math.degrees(p)) for p in pred[:, 2] + pred[:, 3]])
    ax.plot(psi, np.arange(n + 1), ls="", marker="o", color="k", ms=3.5, zorder=4)
    ref = [wrap_deg(math.degrees(p)) for p in d.psi_ref]
    ax.plot(ref, np.arange(1, n + 1), ls="", marker="x", color="tab:blue", ms=5, zorder=4)
    ax.set_xlim(-180.0, 180.0)
    ax.set_xticks(np.arange(-180, 181, 45))
    ax.set_ylim(-0.7, n + 0.7)
    ax.set_yticks(range(n + 1))
    ax.tick_params(axis="y", labelsize=7)
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("world direction [deg]")
    ax.set_ylabel("predictive step k")


def range_legend(fig: Figure) -> None:
    """The legend of :func:`draw_range_chart`, below the figure."""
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
