"""Animations of simulated runs: an H.264 MP4 and a small GIF from the same frames.

:func:`animate` renders one frame per ``1/fps`` s of simulated time up to the run's end: the xy
plane at fixed limits covering the whole run, the walls, the robot's true rectangle and (dashed)
capsule, the obstacles where they really are at that time with their velocity arrows, the path so
far, the horizon poses the controller predicted in the nearest control period (when diagnostics
were recorded), the goal with its tolerance circle, a clock and the method; the final frame, held
for ``hold`` seconds, states the outcome (and marks a collision or infeasibility with a red cross).

The figure is built once on a matplotlib Agg canvas (no pyplot) with the drawing primitives of
:mod:`fpmpc.viz.draw`; the static part (axes, grid, goal, walls, legend) is rendered once and every
frame only restores it and redraws the moving artists (blitting). The MP4 is written through
``imageio-ffmpeg`` (which ships its own ffmpeg binary), the GIF with Pillow.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpmpc.errors import AnimationDependencyError
from fpmpc.viz.canvas import new_figure, set_box
from fpmpc.viz.draw import (
    ARROW_TIME,
    FAILURE_COLOR,
    OBSTACLE_COLOR,
    PREDICTION_COLOR,
    TRAJECTORY_COLOR,
    capsule_outline,
    draw_arrow,
    draw_obstacles,
    draw_robot,
    draw_start_goal,
    draw_walls,
    mark_end,
    robot_capsule,
    robot_corners,
    xy_legend,
)
from fpmpc.viz.trajectory import (
    EPS,
    diag_index,
    is_failure,
    obstacle_centres,
    obstacle_velocities,
    path_xy,
    scene_limits,
    state_at,
    track_times,
)

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Polygon
    from matplotlib.text import Annotation, Text

    from fpmpc.model.robot import RobotSpec
    from fpmpc.sim.simulate import Trajectory

F = NDArray[np.float64]
U8 = NDArray[np.uint8]

DPI = 100  #: frame resolution [dots per inch]; frame sizes are whole, even pixel counts
FRAME_WIDTH = 960  #: [px] width of the MP4 frames
GIF_WIDTH = 480  #: [px] default width of the GIF (downscaled from the MP4 frames)
GIF_COLORS = 128  #: size of the GIF's (single, shared) palette
MP4_NAME = "animation.mp4"
GIF_NAME = "animation.gif"


def frame_times(traj: Trajectory, fps: int = 10) -> F:
    """Simulated times of the frames: ``0, 1/fps, 2/fps, ...`` up to ``end_time``, which is always
    the last frame (so the final pose is shown). At least one frame (``t = 0``)."""
    if fps <= 0:
        raise ValueError(f"fps: must be > 0, got {fps!r}")
    end = max(float(traj.end_time), 0.0)
    n = math.floor(end * fps + 1e-6)
    times = np.arange(n + 1, dtype=float) / fps
    if end - times[-1] > 1e-6:
        times = np.append(times, end)
    return times


def animate(
    traj: Trajectory,
    out_dir: Path,
    fps: int = 10,
    *,
    hold: float = 1.0,
    gif_width: int | None = GIF_WIDTH,
) -> dict[str, Path]:
    """Write ``out_dir/animation.mp4`` and ``out_dir/animation.gif`` of the run; return their paths.

    ``fps`` frames per second of simulated time (played back in real time); the final frame,
    which marks the outcome, is held for ``hold`` seconds. The MP4 is H.264 (yuv420p) at
    ``FRAME_WIDTH`` px wide; the GIF is made from the same frames, downscaled to ``gif_width`` px
    (``None``: full size) and quantised to one shared palette. Returns ``{"mp4": ..., "gif": ...}``.

    Raises :class:`AnimationDependencyError` when ``imageio-ffmpeg`` is not installed.
    """
    try:
        import imageio_ffmpeg
    except ImportError as exc:
        raise AnimationDependencyError(
            "writing animations needs the 'imageio-ffmpeg' package: pip install imageio-ffmpeg"
        ) from exc
    from PIL import Image

    if hold < 0.0 or not math.isfinite(hold):
        raise ValueError(f"hold: must be a finite number >= 0 s, got {hold!r}")
    if gif_width is not None and gif_width < 2:
        raise ValueError(f"gif_width: must be >= 2 px or None, got {gif_width!r}")
    times = frame_times(traj, fps)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"mp4": out / MP4_NAME, "gif": out / GIF_NAME}

    scene = _Scene(traj)
    width, height = scene.size
    writer = imageio_ffmpeg.write_frames(
        str(paths["mp4"]), (width, height), fps=fps, codec="libx264", pix_fmt_in="rgb24",
        pix_fmt_out="yuv420p", quality=6, macro_block_size=2, ffmpeg_log_level="error",
        output_params=["-movflags", "+faststart"],
    )
    writer.send(None)  # start ffmpeg
    gif_frames: list[Any] = []
    gif_size = _gif_size(width, height, gif_width)
    try:
        for t in times:
            frame = scene.render(float(t))
            writer.send(frame.tobytes())
            img = Image.fromarray(frame)
            if gif_size != (width, height):
                img = img.resize(gif_size, Image.Resampling.BILINEAR)
            gif_frames.append(img)
        for _ in range(round(hold * fps)):
            writer.send(frame.tobytes())
    finally:
        writer.close()
    _write_gif(paths["gif"], gif_frames, fps, hold)
    return paths


# ------------------------------------------------------------------------------ the scene


class _Robot:
    """The artists of one robot drawing by :func:`fpmpc.viz.draw.draw_robot`, movable to a pose."""

    def __init__(self, ax: Axes, spec: RobotSpec, pose: ArrayLike, color: Any, **style: Any):
        n_patches, n_lines = len(ax.patches), len(ax.lines)
        draw_robot(ax, spec, pose, color, **style)
        new_patches: list[Polygon] = list(ax.patches[n_patches:])
        self.rect = new_patches[0]
        self.capsule = new_patches[1] if len(new_patches) > 1 else None
        self.tick: Line2D = ax.lines[n_lines]
        self.spec = spec

    @property
    def artists(self) -> list[Artist]:
        return [a for a in (self.rect, self.tick, self.capsule) if a is not None]

    def move(self, pose: ArrayLike) -> None:
        p = np.asarray(pose, dtype=float)
        self.rect.set_xy(robot_corners(self.spec, p))
        front = p[:2] + self.spec.half_depth * np.array([math.cos(p[2]), math.sin(p[2])])
        self.tick.set_data([p[0], front[0]], [p[1], front[1]])
        if self.capsule is not None:
            a, b = robot_capsule(self.spec, p)
            self.capsule.set_xy(capsule_outline(a, b, self.spec.capsule_radius))


class _Scene:
    """The figure of the animation, built once; :meth:`render` draws the frame at a time."""

    def __init__(self, traj: Trajectory):
        self.traj = traj
        spec = traj.scenario.robot
        x0, x1, y0, y1 = scene_limits(traj)
        aspect = (y1 - y0) / max(x1 - x0, EPS)
        width = FRAME_WIDTH
        height = _even(float(np.clip(0.8 * width * aspect + 125.0, 320.0, 1080.0)))
        self.size = (width, height)
        fig: Figure = new_figure(width / DPI, height / DPI)
        fig.set_dpi(DPI)
        self.fig = fig
        ax = fig.add_subplot()
        self.ax = ax
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("X [m]")
        ax.set_ylabel("Y [m]")
        ax.set_title(f"{traj.scenario.name}: {traj.method}")
        draw_start_goal(ax, traj)
        draw_walls(ax, traj)

        moving: list[Artist] = []
        # Obstacles (circles), then an arrow for each one that moves at some time of the run
        # (hidden in the frames where it stands still).
        n_patches, n_texts = len(ax.patches), len(ax.texts)
        draw_obstacles(ax, traj, 0.0, OBSTACLE_COLOR, alpha=0.5)
        self.circles: list[Circle] = list(ax.patches[n_patches:])
        speeds = np.linalg.norm(obstacle_velocities(traj, track_times(traj.end_time)), axis=-1)
        self.arrow_of = np.flatnonzero(np.any(speeds > EPS, axis=0))
        centres = obstacle_centres(traj, 0.0)
        for j in self.arrow_of:
            draw_arrow(ax, centres[j], (ARROW_TIME, 0.0), "0.25")
        self.arrows: list[Annotation] = list(ax.texts[n_texts:])
        moving += [*self.circles, *self.arrows]

        # Path so far.
        (self.path,) = ax.plot([], [], color=TRAJECTORY_COLOR, lw=1.6, zorder=5)
        moving.append(self.path)

        # Predicted horizon: a dotted line of every pose, outlines at every second step.
        start = state_at(traj, 0.0)
        n_pred = max((d.predicted.shape[0] for d in traj.diagnostics), default=0)
        self.pred_robots = [_Robot(ax, spec, start, PREDICTION_COLOR, lw=0.7, alpha=0.55,
                                   capsule=False, zorder=3) for _ in range(2, n_pred, 2)]
        (self.pred_line,) = ax.plot([], [], "o-", color=PREDICTION_COLOR, ms=2.5, lw=0.8,
                                    zorder=4)
        moving.append(self.pred_line)
        for r in self.pred_robots:
            moving += r.artists

        # The robot.
        self.robot = _Robot(ax, spec, start, "k", lw=1.8, zorder=6)
        moving += self.robot.artists

        # Clock, outcome banner and (for failures) the red cross of mark_end.
        box = {"boxstyle": "round,pad=0.25", "fc": "white", "ec": "0.6", "alpha": 0.85}
        self.clock: Text = ax.text(0.015, 0.975, "", transform=ax.transAxes, ha="left", va="top",
                                   fontsize=11, family="monospace", bbox=box, zorder=10)
        colour = (FAILURE_COLOR if is_failure(traj)
                  else "darkgreen" if traj.outcome.value == "reached_goal" else "0.3")
        self.banner: Text = ax.text(
            0.985, 0.975, f"{traj.outcome.value.replace('_', ' ')} at {traj.end_time:.2f} s",
            transform=ax.transAxes, ha="right", va="top", fontsize=12, fontweight="bold",
            color=colour, bbox=box | {"ec": colour}, zorder=10)
        n_lines, n_texts = len(ax.lines), len(ax.texts)
        mark_end(ax, traj, state_at(traj, traj.end_time))
        self.final_marks: list[Artist] = [*ax.lines[n_lines:], *ax.texts[n_texts:]]
        moving += [self.clock, self.banner, *self.final_marks]

        xy_legend(fig, traj, obstacle_color=OBSTACLE_COLOR, arrows=True,
                  extra=[("predicted horizon", {"color": PREDICTION_COLOR, "lw": 0.8,
                                                "marker": "o", "ms": 3})])
        for a in moving:
            a.set_animated(True)
        set_box(ax, (np.array([x0, y0]), np.array([x1, y1])))  # the whole run, equal aspect
        self.moving = sorted(moving, key=lambda a: a.get_zorder())
        # Lay out and render the static part once, then freeze the layout.
        canvas = fig.canvas
        canvas.draw()
        fig.set_layout_engine("none")
        ax.set_autoscale_on(False)
        self.canvas = canvas
        self.background = canvas.copy_from_bbox(fig.bbox)
        w, h = canvas.get_width_height()
        if (w, h) != self.size:  # pragma: no cover - guards against rounding in matplotlib
            raise RuntimeError(f"frame size {(w, h)} differs from the planned {self.size}")

    def render(self, t: float) -> U8:
        """The RGB frame at time ``t``, shape (height, width, 3)."""
        traj = self.traj
        final = t >= traj.end_time - 1e-6
        pose = state_at(traj, t)
        self.robot.move(pose)
        xy = path_xy(traj, until=t)
        self.path.set_data(xy[:, 0], xy[:, 1])
        centres = obstacle_centres(traj, t)
        for c, centre in zip(self.circles, centres, strict=True):
            c.set_center((float(centre[0]), float(centre[1])))
        vel = obstacle_velocities(traj, t)
        for arrow, j in zip(self.arrows, self.arrow_of, strict=True):
            arrow.set_position((float(centres[j, 0]), float(centres[j, 1])))  # the tail (xytext)
            tip = centres[j] + vel[j] * ARROW_TIME
            arrow.xy = (float(tip[0]), float(tip[1]))
            arrow.set_visible(bool(np.hypot(vel[j, 0], vel[j, 1]) > EPS))
        i = diag_index(traj, t)
        pred = None if i is None else traj.diagnostics[i].predicted
        if pred is None:
            self.pred_line.set_data([], [])
        else:
            self.pred_line.set_data(pred[:, 0], pred[:, 1])
        for k, robot in zip(range(2, 10**9, 2), self.pred_robots, strict=False):
            shown = pred is not None and k < pred.shape[0]
            for a in robot.artists:
                a.set_visible(shown)
            if shown:
                robot.move(pred[k])
        self.clock.set_text(f"t = {t:.1f} s")
        for a in [self.banner, *self.final_marks]:
            a.set_visible(final)

        canvas = self.canvas
        canvas.restore_region(self.background)
        for a in self.moving:
            self.fig.draw_artist(a)
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()


# ------------------------------------------------------------------------------ output helpers


def _even(x: float) -> int:
    """The nearest even whole number >= 2."""
    return max(2, 2 * round(x / 2.0))


def _gif_size(width: int, height: int, gif_width: int | None) -> tuple[int, int]:
    if gif_width is None or gif_width >= width:
        return width, height
    return gif_width, max(1, round(height * gif_width / width))


def _write_gif(path: Path, frames: list[Any], fps: int, hold: float) -> None:
    """Quantise ``frames`` (PIL RGB images) to one palette taken from a few of them; save a GIF."""
    from PIL import Image

    picks = sorted({0, len(frames) // 2, len(frames) - 1})
    w, h = frames[0].size
    sample = Image.new("RGB", (w, h * len(picks)))
    for n, idx in enumerate(picks):
        sample.paste(frames[idx], (0, n * h))
    palette = sample.quantize(GIF_COLORS, method=Image.Quantize.MEDIANCUT)
    indexed = [f.quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    step = 1000.0 / fps
    durations = [round(step)] * len(indexed)
    durations[-1] = round(step + 1000.0 * hold)
    indexed[0].save(path, format="GIF", save_all=True, append_images=indexed[1:],
                    duration=durations, loop=0, optimize=False, disposal=1)
