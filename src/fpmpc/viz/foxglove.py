"""A recorded run as an MCAP file that Foxglove opens with no set-up (``fpmpc simulate --mcap``).

Messages use Foxglove's own schemas (the ``foxglove-sdk`` package, an optional dependency:
``pip install 'fpmpc[foxglove]'``), one of each topic per control period, stamped with the
period's start time ``t`` (nanoseconds from the run's start) in frame ``world``:

* ``/robot``: ``PoseInFrame``, the robot's centre and attitude;
* ``/scene``: ``SceneUpdate``, the robot's true rectangle, the obstacles (cylinders of their
  radius at their true positions), the walls, the predicted poses of the horizon (a line) and
  the prohibited directions of pose 0 (one fan of lines per prohibited range, 1 m long);
* ``/prediction``: ``PosesInFrame``, the predicted poses ``P_0..P_N`` of the period;
* ``/control``: JSON, the inputs, speed, references and bounds of step 1, the clearance, the
  fallback and the step and solver times, for Foxglove's plots.

The prediction and the prohibited directions come from the controller's diagnostics, so the run
must record them (``SimulationSettings(record_diagnostics=True)``, the default).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from fpmpc.sim.simulate import Trajectory

#: [m] height of the drawn robot, obstacles and walls
DRAW_HEIGHT = 0.3
#: [m] length of the lines that show the prohibited directions of pose 0
FAN_LENGTH = 1.0
#: [rad] angle between two lines of a prohibited range's fan
FAN_STEP = 0.05
FRAME = "world"
TOPICS = ("/robot", "/scene", "/prediction", "/control")


def _fox() -> Any:
    try:
        import foxglove
        from foxglove import messages
    except ImportError as err:
        from fpmpc.errors import ParameterError

        raise ParameterError("mcap: needs the foxglove-sdk package; install it with: "
                             "pip install 'fpmpc[foxglove]'") from err
    return foxglove, messages


def write_mcap(traj: Trajectory, path: str | Path) -> Path:
    """Write ``traj`` to ``path`` (an ``.mcap`` file, replaced if it exists); returns the path."""
    from fpmpc.sim.simulate import COLUMNS

    foxglove, m = _fox()
    path = Path(path)
    ctx = foxglove.Context()
    channels = {
        "/robot": foxglove.channels.PoseInFrameChannel("/robot", context=ctx),
        "/scene": foxglove.channels.SceneUpdateChannel("/scene", context=ctx),
        "/prediction": foxglove.channels.PosesInFrameChannel("/prediction", context=ctx),
        "/control": foxglove.Channel("/control", message_encoding="json", context=ctx),
    }
    sc, rb = traj.scenario, traj.scenario.robot
    col = {c: k for k, c in enumerate(COLUMNS)}
    diags = traj.diagnostics
    with foxglove.open_mcap(path, allow_overwrite=True, context=ctx):
        for i, row in enumerate(traj.rows):
            t = float(row[col["t"]])
            ns = round(t * 1e9)
            stamp = m.Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)
            x, y, theta = float(row[col["X"]]), float(row[col["Y"]]), float(row[col["theta_r"]])
            pose = _pose(m, x, y, theta)
            channels["/robot"].log(m.PoseInFrame(timestamp=stamp, frame_id=FRAME, pose=pose), log_time=ns)
            diag = diags[i] if i < len(diags) else None
            entities = [_robot(m, stamp, x, y, theta, rb), *_obstacles(m, stamp, traj.obstacles_at(t),
                                                                 sc.obstacles.radii),
                        *_walls(m, stamp, sc.walls)]
            control: dict[str, Any] = {name: float(row[col[name]]) for name in (
                "omega_r", "omega_t", "u_x", "u_y", "speed", "clearance", "fallback", "relaxation",
                "step_time_ms", "solve_time_ms")}
            if diag is not None:
                pred = np.asarray(diag.predicted)
                channels["/prediction"].log(m.PosesInFrame(
                    timestamp=stamp, frame_id=FRAME,
                    poses=[_pose(m, float(p[0]), float(p[1]), float(p[2])) for p in pred]), log_time=ns)
                blue = m.Color(r=0.2, g=0.4, b=1.0, a=1.0)
                entities.append(_line(m, stamp, "prediction", pred[:, :2], blue))
                entities += _fan(m, stamp, pred[0, :2], diag.prohibited[0] if len(diag.prohibited) else [])
                control.update(theta_r_ref=_first(diag.theta_r_ref), psi_ref=_first(diag.psi_ref),
                               psi_min=_first(diag.psi_bounds[:, 0]), psi_max=_first(diag.psi_bounds[:, 1]))
            channels["/scene"].log(m.SceneUpdate(entities=entities), log_time=ns)
            channels["/control"].log(control, log_time=ns)
    return path


def _first(values: Any) -> float | None:
    v = float(np.asarray(values, dtype=float)[0]) if len(values) else math.nan
    return v if math.isfinite(v) else None


def _pose(m: Any, x: float, y: float, theta: float) -> Any:
    return m.Pose(position=m.Vector3(x=x, y=y, z=0.0),
                  orientation=m.Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * theta), w=math.cos(0.5 * theta)))


def _robot(m: Any, stamp: Any, x: float, y: float, theta: float, rb: Any) -> Any:
    half = 0.5 * theta
    cube = m.CubePrimitive(pose=m.Pose(position=m.Vector3(x=x, y=y, z=0.5 * DRAW_HEIGHT),
                                       orientation=m.Quaternion(z=math.sin(half), w=math.cos(half))),
                           size=m.Vector3(x=rb.depth, y=rb.width, z=DRAW_HEIGHT),
                           color=m.Color(r=0.1, g=0.3, b=0.9, a=0.8))
    return m.SceneEntity(timestamp=stamp, frame_id=FRAME, id="robot", cubes=[cube])


def _obstacles(m: Any, stamp: Any, centres: Any, radii: Any) -> list[Any]:
    cyl = [m.CylinderPrimitive(pose=_pose(m, float(c[0]), float(c[1]), 0.0),
                               size=m.Vector3(x=2 * float(r), y=2 * float(r), z=DRAW_HEIGHT),
                               bottom_scale=1.0, top_scale=1.0, color=m.Color(r=0.9, g=0.3, b=0.2, a=0.7))
           for c, r in zip(np.asarray(centres), np.asarray(radii), strict=True)]
    return [m.SceneEntity(timestamp=stamp, frame_id=FRAME, id="obstacles", cylinders=cyl)] if cyl else []


def _walls(m: Any, stamp: Any, walls: Any) -> list[Any]:
    out = []
    for k in range(walls.count):
        pts = np.stack([walls.starts[k], walls.ends[k]])
        out.append(_line(m, stamp, f"wall-{k}", pts, m.Color(r=0.3, g=0.3, b=0.3, a=1.0),
                         float(walls.thickness[k])))
    return out


def _line(m: Any, stamp: Any, name: str, xy: Any, color: Any, thickness: float = 0.03) -> Any:
    line = m.LinePrimitive(type=m.LinePrimitiveLineType.LineStrip, thickness=thickness,
                           points=[m.Point3(x=float(p[0]), y=float(p[1]), z=0.05) for p in xy],
                           color=color)
    return m.SceneEntity(timestamp=stamp, frame_id=FRAME, id=name, lines=[line])


def _fan(m: Any, stamp: Any, origin: Any, ranges: Any) -> list[Any]:
    """The prohibited directions of one pose as fans of lines from it (one entity)."""
    pts = []
    o = [float(origin[0]), float(origin[1])]
    for lo, hi in ranges:
        for a in np.arange(float(lo), float(hi) + 1e-12, FAN_STEP):
            pts += [m.Point3(x=o[0], y=o[1], z=0.05),
                    m.Point3(x=o[0] + FAN_LENGTH * math.cos(a), y=o[1] + FAN_LENGTH * math.sin(a), z=0.05)]
    if not pts:
        return []
    line = m.LinePrimitive(type=m.LinePrimitiveLineType.LineList, thickness=0.01, points=pts,
                           color=m.Color(r=1.0, g=0.2, b=0.2, a=0.5))
    return [m.SceneEntity(timestamp=stamp, frame_id=FRAME, id="prohibited", lines=[line])]
