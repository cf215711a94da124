"""How far the goal is, the way round the walls: the guide's cost to go beyond its grid.

The space-time guide (:mod:`fpmpc.method.spacetime`) searches a few metres round the robot and
values where its way ends by the distance left to the goal. In a straight line, that distance
tells a robot in an aisle whose goal lies beyond a wall that the wall's far side is nearly as good
as the aisle's exit: the guide then leads out of the aisle and round the outside. This module
gives the distance the way round the walls instead, on a grid of its own that holds the robot,
the goal and the walls, and is worked out again only when the walls or the goal change (walls do
not move) or the robot leaves the grid.

- **Grid**: square cells of side ``cell`` over the box holding the goal, the walls and the
  robot's surroundings (``reach`` around it), plus ``pad``.
- **Walls**: a cell is inside a wall when its centre is within the wall's half thickness plus
  ``clearance`` of the wall's segment. Crossing such a cell costs ``wall_factor`` times its length
  rather than being impossible, so the distance is finite everywhere (a goal or a robot pressed
  against a wall still has a value) while any way round is preferred where one exists.
- **Distance**: Dijkstra's shortest paths from the goal's cell over the 8 neighbours of each
  cell and its 8 knight's moves (:data:`STEPS`), read back at the cell nearest a point. Without
  walls it is the straight line, exactly.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
from numba import types
from numpy.typing import NDArray

from fpmpc.compiled import B2, compiled, f8, i8
from fpmpc.errors import ParameterError
from fpmpc.model.geometry import point_segment_distance
from fpmpc.model.obstacles import Walls

F = NDArray[np.float64]
I2 = types.Array(types.int64, 2, "A", readonly=True)

#: The steps of the shortest paths [cells]: the 8 neighbours and the 8 knight's moves, so that
#: a path's length is within 3 % of the straight line's in every direction (8 neighbours: 8 %).
STEPS = np.array([(1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (-1, 1), (-1, -1), (1, -1),
                  (2, 1), (1, 2), (-1, 2), (-2, 1), (-2, -1), (-1, -2), (1, -2), (2, -1)], dtype=np.int64)


@compiled(B2, I2, i8, i8, f8, f8)
def grid_distances(blocked: NDArray[np.bool_], steps: NDArray[np.int64], gi: int, gj: int, cell: float,
                   wall_factor: float) -> F:
    """Shortest-path lengths [m] from cell ``(gi, gj)`` to every cell of the grid, by ``steps``
    (S, 2) [cells]; a step costs its length times the mean of its two cells' factors
    (``wall_factor`` for a ``blocked`` cell, else 1): a knight's move also passes the cells beside
    it, which is neglected."""
    nx, ny = blocked.shape
    dist = np.full((nx, ny), np.inf)
    dist[gi, gj] = 0.0
    heap = [(0.0, gi, gj)]
    while len(heap) > 0:
        d, i, j = heapq.heappop(heap)
        if d > dist[i, j]:
            continue
        here = wall_factor if blocked[i, j] else 1.0
        for s in range(steps.shape[0]):
            a, b = i + steps[s, 0], j + steps[s, 1]
            if a < 0 or a >= nx or b < 0 or b >= ny:
                continue
            there = wall_factor if blocked[a, b] else 1.0
            step = cell * math.hypot(steps[s, 0], steps[s, 1]) * 0.5 * (here + there)
            if d + step < dist[a, b]:
                dist[a, b] = d + step
                heapq.heappush(heap, (d + step, a, b))
    return dist


@dataclass(frozen=True, slots=True)
class GoalDistanceParams:
    """Parameters of :class:`GoalDistance`."""

    cell: float = 0.1  # [m] side of a cell of the distance grid
    pad: float = 2.0  # [m] the grid extends this far beyond the goal, the walls and the robot
    wall_factor: float = 20.0  # [-] a metre inside a wall costs this many metres of free floor

    def __post_init__(self) -> None:
        for name in ("cell", "pad"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v > 0):
                raise ParameterError(f"goal_distance.{name}: must be a finite number > 0 m, got {v!r}")
        v = self.wall_factor
        if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v >= 1):
            raise ParameterError(f"goal_distance.wall_factor: must be a finite number >= 1, got {v!r}")


class GoalDistance:
    """The distance to the goal round the walls (see the module), for a robot whose narrowest
    half-width is ``clearance`` [m] and whose surroundings of ``reach`` [m] are looked up."""

    def __init__(self, clearance: float, reach: float, params: GoalDistanceParams | None = None) -> None:
        self.params = params or GoalDistanceParams()
        self.clearance, self.reach = float(clearance), float(reach)
        self._key: tuple[bytes, bytes] | None = None
        self._origin = np.zeros(2)
        self._dist = np.zeros((0, 0))

    def __call__(self, points: F, goal: F, walls: Walls, position: F) -> F:
        """The distance [m] from each of ``points`` (..., 2) to ``goal`` round ``walls``, for a
        robot at ``position`` (whose surroundings the points are)."""
        d = points - goal
        if walls.count == 0:
            return np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2)
        key = (np.asarray(goal, dtype=float).tobytes(), walls.starts.tobytes() + walls.ends.tobytes()
               + walls.thickness.tobytes())
        if key != self._key or not self._holds(position):
            self._build(np.asarray(goal, dtype=float), walls, np.asarray(position, dtype=float))
            self._key = key
        cell = self.params.cell
        n = np.array(self._dist.shape) - 1
        idx = np.clip(np.rint((points - self._origin) / cell).astype(np.int64), 0, n)
        return self._dist[idx[..., 0], idx[..., 1]]

    def _holds(self, position: F) -> bool:
        """Whether the grid holds the robot's surroundings at ``position``."""
        top = self._origin + self.params.cell * (np.array(self._dist.shape) - 1)
        return bool(np.all(position - self.reach >= self._origin) and np.all(position + self.reach <= top))

    def _build(self, goal: F, walls: Walls, position: F) -> None:
        p, cell = self.params, self.params.cell
        pts = np.vstack([goal, walls.starts, walls.ends, position - self.reach, position + self.reach])
        lo, hi = pts.min(axis=0) - p.pad, pts.max(axis=0) + p.pad
        shape = np.ceil((hi - lo) / cell).astype(np.int64) + 1
        self._origin = lo
        gx = lo[0] + cell * np.arange(shape[0])
        gy = lo[1] + cell * np.arange(shape[1])
        centres = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1)
        blocked = np.zeros(tuple(shape), dtype=bool)
        for k in range(walls.count):
            near = point_segment_distance(centres, walls.starts[k], walls.ends[k])
            blocked |= near <= walls.radii[k] + self.clearance
        gi, gj = np.clip(np.rint((goal - lo) / cell).astype(np.int64), 0, shape - 1)
        self._dist = grid_distances(blocked, STEPS, int(gi), int(gj), cell, p.wall_factor)
