"""What was achievable: a space-time reachability reference for a scenario, with its future known.

The robot is a disc whose centre moves at most ``v_max`` (the robot's speed) on a grid of square
cells (:data:`CELL`), in time steps of :data:`TIME_STEP`. A cell is *occupied* during a step when a
disc of the robot's shape radius centred on it overlaps a person (an obstacle, moving as the
scenario's true motion says: the swept segment between the step's two instants is tested) or a
wall. The set of cells the robot can be in is grown forward in time from the start cell: each step
it is dilated by the grid moves due by then (waiting is allowed; :data:`MOVE_RATE`) and the occupied
cells are removed. The moves mix axis and diagonal steps so that, in the open, the cells reached
after a time ``t`` form the regular octagon inscribed in the disc of radius ``v_max t``: the grid
robot is never faster than ``v_max`` in any direction, and at worst 7.6 % slower (along the axes
and the diagonals). The verdict:

- ``reachable``: a cell within the goal tolerance of the goal is reached, contact-free, at or before
  the scenario's duration (``time`` is that instant);
- ``survivable``: the goal is not reached in time, but some cell stays free until the end (at best
  a timeout);
- ``doomed``: the set becomes empty (``time`` is when): contact was unavoidable.

Two shapes bracket the 1.0 m x 0.4 m rectangle (:data:`SHAPES`): ``conservative``, the disc that
covers it at any attitude (half its diagonal, ~0.539 m), and ``optimistic``, its inscribed disc
(half its depth, 0.2 m). A conservative ``reachable`` proves that the rectangle could have arrived
without contact; an optimistic ``doomed`` proves that it could not have avoided contact. A verdict
never improves from optimistic to conservative (the conservative disc's occupied cells contain the
optimistic one's).

Scenes with reactive pedestrians (``orca``, ``social_force``) have no fixed future: their verdict
is ``not_applicable``, and campaigns leave them out of the reference's rates.

Limits: the people do not react to the robot (they replay their recording); the robot is a point
mass with no acceleration limit and no attitude (only its shape's disc); distances are resolved to
about a cell, and speeds to the octagon's 7.6 % (so the reference is on the cautious side for
time, for both shapes). The grid covers the bounding box of the ellipse of points ``p`` with
``|p - start| + |p - goal| <= v_max * duration``, which holds every path that could reach the goal
in time; ``survivable`` is judged within that box only.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from fpmpc.errors import ParameterError
from fpmpc.model.geometry import point_segment_distance

if TYPE_CHECKING:
    from fpmpc.model.robot import RobotSpec
    from fpmpc.scenarios.scenario import Scenario

F = NDArray[np.float64]

CELL = 0.05  # [m] side of a grid cell
TIME_STEP = 0.1  # [s] time step of the forward growth
MAX_CELLS = 20_000_000  # [-] largest grid accepted (memory: one byte per cell, a few arrays)
VERDICTS = ("reachable", "survivable", "doomed")
#: The verdict of a scene with reactive pedestrians: their future depends on the robot, so there is
#: no fixed future to judge (``time``, ``cells`` and ``steps`` are then empty / 0).
NOT_APPLICABLE = "not_applicable"
FIELDS = ("scenario", "shape", "radius", "verdict", "time", "cells", "steps")


def conservative_radius(robot: RobotSpec) -> float:
    """Radius of the disc that covers the rectangle at any attitude: half its diagonal [m]."""
    return math.hypot(robot.half_width, robot.half_depth)


def optimistic_radius(robot: RobotSpec) -> float:
    """Radius of the rectangle's inscribed disc: half its smaller side [m]."""
    return min(robot.half_width, robot.half_depth)


SHAPES = {"conservative": conservative_radius, "optimistic": optimistic_radius}


@dataclass(frozen=True)
class Reach:
    """The reachability verdict of one scenario for one shape."""

    scenario: str  # scenario name
    shape: str  # "conservative" or "optimistic"
    radius: float  # [m] the disc standing for the robot
    verdict: str  # "reachable", "survivable", "doomed", or "not_applicable" (reactive pedestrians)
    time: float | None  # [s] earliest arrival (reachable), or when the free set vanished (doomed)
    cells: int  # [-] grid cells
    steps: int  # [-] time steps grown


def _check(name: str, value: Any, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not (
            math.isfinite(value) and value > 0.0):
        raise ParameterError(f"{name}: must be a number > 0 {unit}, got {value!r}")
    return float(value)


#: One grid move is to a cell's 4 neighbours (CROSS) or 8 (SQUARE). A mix of ``a`` cross and ``b``
#: square moves reaches the octagon ``|x|, |y| <= a + b``, ``|x| + |y| <= a + 2 b`` (in cells); with
#: ``a + b = r cos(22.5 deg)`` and ``b = r sin(22.5 deg)`` it is the regular octagon inscribed in the
#: disc of radius ``r``: never farther than ``v_max t``, and at worst cos(22.5 deg) = 92.4 % of it.
MOVE_RATE = math.cos(math.pi / 8)  # [-] grid moves per cell of v_max * t
SQUARE_RATE = math.sin(math.pi / 8)  # [-] of which square (diagonal) moves
CROSS = ((1, 0), (-1, 0), (0, 1), (0, -1))
SQUARE = (*CROSS, (1, 1), (1, -1), (-1, 1), (-1, -1))


def _dilate(a: NDArray[np.bool_], kernel: Sequence[tuple[int, int]]) -> NDArray[np.bool_]:
    """``a`` or any of its cells moved by an offset of ``kernel``."""
    out = a.copy()
    nx, ny = a.shape
    for dx, dy in kernel:
        out[max(dx, 0):nx + min(dx, 0), max(dy, 0):ny + min(dy, 0)] |= \
            a[max(-dx, 0):nx + min(-dx, 0), max(-dy, 0):ny + min(-dy, 0)]
    return out


def _stamp(occ: NDArray[np.bool_], origin: F, cell: float, a: F, b: F, reach: F) -> None:
    """Mark the cells of ``occ`` (its first cell's centre at ``origin``) whose centres are within
    ``reach`` (J,) of the segments ``a``-``b`` (J, 2)."""
    if not len(a):
        return
    ext = reach + 0.5 * np.linalg.norm(b - a, axis=1)
    k = math.ceil(float(ext.max()) / cell) + 1
    g = np.arange(-k, k + 1)
    off = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    off = off[np.hypot(off[:, 0], off[:, 1]) <= k]
    base = np.rint((0.5 * (a + b) - origin) / cell).astype(np.int64)
    idx = base[:, None, :] + off[None]  # (J, Q, 2)
    hit = point_segment_distance(origin + idx * cell, a[:, None, :], b[:, None, :]) <= reach[:, None]
    nx, ny = occ.shape
    hit &= (idx[..., 0] >= 0) & (idx[..., 0] < nx) & (idx[..., 1] >= 0) & (idx[..., 1] < ny)
    occ[idx[hit, 0], idx[hit, 1]] = True


def _box(start: F, goal: F, reach: float) -> tuple[F, F]:
    """Corners of the bounding box of the ellipse ``|p - start| + |p - goal| <= reach`` [m] (a
    box of half-size ``reach`` around the start when the goal is farther than ``reach``)."""
    d = float(np.linalg.norm(goal - start))
    if d >= reach:
        return start - reach, start + reach
    a = 0.5 * reach
    b = math.sqrt(max(a * a - 0.25 * d * d, 0.0))
    u = (goal - start) / d if d > 0.0 else np.array([1.0, 0.0])
    half = np.array([math.hypot(a * u[0], b * u[1]), math.hypot(a * u[1], b * u[0])])
    centre = 0.5 * (start + goal)
    return centre - half, centre + half


def reachability(scenario: Scenario, shape: str = "conservative", cell: float = CELL,
                 time_step: float = TIME_STEP) -> Reach:
    """The verdict of ``scenario`` for the robot as the disc of ``shape`` (see the module)."""
    if shape not in SHAPES:
        raise ParameterError(f"shape: unknown shape {shape!r}; use one of {', '.join(SHAPES)}")
    cell = _check("cell", cell, "m")
    dt = _check("time_step", time_step, "s")
    robot = scenario.robot
    radius = SHAPES[shape](robot)
    if scenario.is_reactive:
        return Reach(scenario.name, shape, radius, NOT_APPLICABLE, None, 0, 0)
    v, duration = robot.speed, scenario.duration
    start, goal = np.asarray(scenario.start[:2], float), np.asarray(scenario.goal, float)
    lo, hi = _box(start, goal, v * duration)
    lo, hi = lo - 2.0 * cell, hi + 2.0 * cell
    shape_xy = np.ceil((hi - lo) / cell).astype(int) + 1
    nx, ny = int(shape_xy[0]), int(shape_xy[1])
    if nx * ny > MAX_CELLS:
        raise ParameterError(f"cell: the grid would have {nx * ny} cells (at most {MAX_CELLS}); use "
                             f"larger cells for {scenario.name}")
    origin = lo
    xs = origin[0] + cell * np.arange(nx)
    ys = origin[1] + cell * np.arange(ny)

    blocked = np.zeros((nx, ny), bool)  # walls: static, each tested once over the whole grid
    grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)
    walls = scenario.walls
    for a, b, r in zip(np.asarray(walls.starts, float), np.asarray(walls.ends, float),
                       np.asarray(walls.radii, float), strict=True):
        blocked |= point_segment_distance(grid, a, b) <= r + radius
    in_goal = (xs[:, None] - goal[0]) ** 2 + (ys[None, :] - goal[1]) ** 2 <= scenario.goal_tolerance ** 2
    si, sj = (round((start[k] - origin[k]) / cell) for k in (0, 1))
    if not in_goal.any():
        gi, gj = (round((goal[k] - origin[k]) / cell) for k in (0, 1))
        in_goal[gi, gj] = True
    reach_cells = v * dt / cell  # [cells] v_max per time step
    moves_done = squares_done = 0
    radii = np.asarray(scenario.obstacles.radii, float) + radius
    motion = scenario.true_motion
    n_steps = math.ceil(duration / dt - 1e-9)
    times = np.minimum(dt * np.arange(n_steps + 1), duration)
    centres = motion.positions(times) if motion.count else np.zeros((n_steps + 1, 0, 2))

    def result(verdict: str, t: float | None, steps: int) -> Reach:
        return Reach(scenario.name, shape, radius, verdict, None if t is None else round(float(t), 6),
                     nx * ny, steps)

    occ0 = blocked.copy()
    _stamp(occ0, origin, cell, centres[0], centres[0], radii)
    if occ0[si, sj]:
        return result("doomed", 0.0, 0)
    if in_goal[si, sj]:
        return result("reachable", 0.0, 0)
    free = np.zeros((nx, ny), bool)
    free[si, sj] = True
    i0, i1, j0, j1 = si, si + 1, sj, sj + 1  # window holding every free cell
    for k in range(1, n_steps + 1):
        moves = math.floor(k * reach_cells * MOVE_RATE + 1e-9) - moves_done
        kernels = []
        for _ in range(moves):
            square = math.floor(k * reach_cells * SQUARE_RATE + 1e-9) > squares_done
            squares_done += square
            kernels.append(SQUARE if square else CROSS)
        moves_done += moves
        i0, j0 = max(i0 - moves, 0), max(j0 - moves, 0)
        i1, j1 = min(i1 + moves, nx), min(j1 + moves, ny)
        grown = free[i0:i1, j0:j1]
        for kernel in kernels:
            grown = _dilate(grown, kernel)
        occ = blocked[i0:i1, j0:j1].copy()
        if radii.size:
            a, b = centres[k - 1], centres[k]
            wlo, whi = origin + cell * np.array([i0, j0]), origin + cell * np.array([i1 - 1, j1 - 1])
            near = np.all((np.minimum(a, b) <= whi + radii[:, None]) &
                          (np.maximum(a, b) >= wlo - radii[:, None]), axis=1)
            _stamp(occ, wlo, cell, a[near], b[near], radii[near])
        grown &= ~occ
        free[i0:i1, j0:j1] = grown
        if not grown.any():
            return result("doomed", times[k], k)
        if (grown & in_goal[i0:i1, j0:j1]).any():
            return result("reachable", times[k], k)
    return result("survivable", None, n_steps)


# --------------------------------------------------------------------------- files and tables


def reachability_rows(scenarios: Iterable[Scenario], shapes: Sequence[str] = tuple(SHAPES),
                      cell: float = CELL, time_step: float = TIME_STEP) -> list[dict[str, Any]]:
    """One row of :data:`FIELDS` per scenario and shape."""
    return [asdict(reachability(s, shape, cell, time_step)) for s in scenarios for shape in shapes]


def reach_item(item: tuple[Scenario, str, float, float]) -> dict[str, Any]:
    """Row of one ``(scenario, shape, cell, time_step)`` (for worker pools)."""
    return asdict(reachability(*item))


def reach_mapping(item: tuple[dict[str, Any], str, str]) -> dict[str, Any]:
    """Row of one ``(schema-v1 mapping, family, shape)`` with the family added (for worker pools)."""
    from fpmpc.scenarios.scenario import scenario_from_dict

    mapping, family, shape = item
    return {"family": family, **asdict(reachability(scenario_from_dict(mapping, mapping.get("name")),
                                                    shape))}


def rows_csv(rows: Sequence[dict[str, Any]], fields: Sequence[str] = FIELDS) -> str:
    """The rows as CSV text with a header."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(fields), lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def read_reach(path: Path) -> dict[tuple[str, str], dict[str, str]]:
    """``reachability.csv`` as ``(family, scenario) -> {shape: verdict}``."""
    out: dict[tuple[str, str], dict[str, str]] = {}
    with Path(path).open(newline="") as fh:
        for r in csv.DictReader(fh):
            out.setdefault((r.get("family", ""), r["scenario"]), {})[r["shape"]] = r["verdict"]
    return out
