"""A space-time guide: where the robot should be over the next seconds among predicted people.

The paper's controller, and the crowd controller's checks, look one horizon ahead and react to
what is in the way now. Among people walking at two or three times the robot's speed that is too
late: by the time a person's region covers the robot's path, the only answer left is to brake,
and braking in a person's path is being walked into. The guide looks further ahead: it searches a
grid of the robot's surroundings, layer by layer in time, for the cheapest way to the goal that
keeps the robot's capsule clear of every person as predicted (at constant velocity unless the
guide is given another :class:`~fpmpc.method.prediction.Prediction`), and hands the
controller the start of it (a direction and a speed). Waiting is a move (stay in the cell), and
so are stepping aside and backing off; the search finds when each is needed.

The search (:func:`stamp_layers`, :func:`search_layers`):

- **Grid**: square cells of side ``cell``, centred on the robot (its centre is a cell centre),
  large enough to hold every move over the horizon.
- **Layers**: ``layers`` instants ``layer_time`` apart. Between two layers the robot moves by a
  grid offset no longer than ``v_max * layer_time`` (:func:`moves`), or stays. By layer ``m``
  it can be only where ``m`` moves reach (:func:`reachable_columns`): the stamp and the search
  look at no other cell.
- **Shape**: the robot's capsule (``RobotSpec.capsule_half_length``, ``capsule_radius``) at its
  current attitude, which holds the rectangle; the controller that follows the way holds the
  attitude while it does.
- **Occupied**: each interval between two layers is cut in halves. During a half, a person
  occupies every cell where the capsule's axis comes within ``R`` of the segment the person walks
  along in that half, with ``R`` the person's radius, plus the capsule's radius, plus ``margin``
  for a moving person, plus ``move_growth`` times the longest move; walls occupy the cells within
  their half thickness plus the same. A move is allowed when its start cell is free in the
  interval's first half and its end cell in the second: during the first half the robot is within
  half the move of its start, during the second within half the move of its end, so with
  ``move_growth = 0.5`` the whole move keeps the capsule clear of the predicted people. The
  default, a quarter, lets a way pass up to a quarter of a move (0.075 m) closer mid-move: the
  guide finds more ways among people, and the controller's checks of the motion it takes, on
  the robot's real path every ``dodge_sample_time``, still keep the capsule and its margin clear.
- **Cost** of a way, in seconds: ``layer_time`` per layer spent outside the goal; ``close_weight *
  layer_time`` per layer at a cell within ``comfort`` of an occupied region, scaled by how close
  (a person's comfort distance grows by ``growth`` per second of prediction, and runs along their
  way over ``1 +- speed_spread`` times their speed: the uncertain part of the future is avoided
  where possible, not forbidden); ``move_weight`` per metre moved; for the first move,
  ``turn_weight`` times the change of velocity it asks for over ``v_max``; and at the way's end,
  the time to go to the goal at ``v_max`` (in a straight line, or the way round the walls
  where there are walls: :mod:`fpmpc.method.goal_distance`), plus ``tail_cost`` where people will
  walk within ``tail_time`` after the horizon (a way that ends in someone's path is a trap). The
  cheapest way to the deepest layer that can be reached wins: a way that lasts the whole horizon
  is always preferred to one that does not.

The grid's moves keep their full speed in a few directions only; between those, mixing them is
slower (down to :attr:`SpaceTimeGuide.full_pace`), so a way that moves as fast as the grid allows
in its direction is taken to mean the robot's top speed (:meth:`Way.heading`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import types
from numpy.typing import NDArray

from fpmpc.compiled import B2, R2, R3, compiled, f8, i8
from fpmpc.errors import ObservationError, ParameterError
from fpmpc.method.goal_distance import GoalDistance
from fpmpc.method.prediction import ConstantVelocity, Prediction
from fpmpc.model.geometry import parallelogram_sq_distance
from fpmpc.model.obstacles import Obstacles, Walls

F = NDArray[np.float64]

I2 = types.Array(types.int64, 2, "A", readonly=True)
R1 = types.Array(types.float64, 1, "A", readonly=True)
BW3 = types.Array(types.boolean, 3, "C")  # occupancy, written
FW3 = types.Array(types.float64, 3, "C")  # closeness, written
IW3 = types.Array(types.int64, 3, "C")  # chosen move of each cell and layer, written
RB3 = types.Array(types.boolean, 3, "C", readonly=True)  # occupancy, read
RF3 = types.Array(types.float64, 3, "C", readonly=True)  # closeness, read


@dataclass(frozen=True, slots=True)
class GuideParams:
    """Parameters of the space-time guide (:class:`SpaceTimeGuide`)."""

    cell: float = 0.1  # [m] side of a grid cell
    layer_time: float = 0.6  # [s] time between two layers of the search
    layers: int = 7  # [-] layers searched after now (horizon: layers * layer_time)
    growth: float = 0.1  # [m/s] a person's comfort distance grows by this per second ahead
    speed_spread: float = 0.0  # [-] the comfort region runs along a person's way from where
    #                            they would be at (1 - spread) to (1 + spread) times their speed
    comfort: float = 0.3  # [m] cells this close to an occupied region cost extra (scaled), now
    close_weight: float = 1.0  # [-] extra cost per second spent at an occupied region's edge
    move_weight: float = 0.05  # [s/m] cost per metre moved (prefers standing to jittering)
    #: [-] the occupied regions are grown by this fraction of the longest move (0.5: every point
    #: of every move is clear; less: ways may pass that much closer mid-move, see the module)
    move_growth: float = 0.25
    lookahead: int = 2  # [layers] the controller heads for the way's point this many layers on
    turn_weight: float = 0.3  # [s] a first move costs this times the change of velocity it asks
    #                           for, over v_max (turning back at full speed: twice this)
    tail_time: float = 2.0  # [s] after the horizon, people keep walking this long ...
    tail_cost: float = 4.0  # [s] ... and a way that ends where they will walk costs this more

    def __post_init__(self) -> None:
        for name in ("cell", "layer_time", "comfort"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v > 0):
                raise ParameterError(f"guide.{name}: must be a finite number > 0, got {v!r}")
        for name in ("growth", "speed_spread", "close_weight", "move_weight", "move_growth", "turn_weight",
                     "tail_time", "tail_cost"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v >= 0):
                raise ParameterError(f"guide.{name}: must be a finite number >= 0, got {v!r}")
        for name in ("layers", "lookahead"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ParameterError(f"guide.{name}: must be an integer >= 1, got {v!r}")
        if self.lookahead > self.layers:
            raise ParameterError(f"guide.lookahead: must be <= guide.layers ({self.layers}), "
                                 f"got {self.lookahead}")


def moves(reach: float) -> NDArray[np.int64]:
    """Grid offsets (M, 2) [cells] no longer than ``reach`` [cells], staying (0, 0) first, then by
    length (shortest first) and angle: the moves of one layer."""
    k = math.floor(reach + 1e-9)
    g = np.arange(-k, k + 1)
    off = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    length = np.hypot(off[:, 0], off[:, 1])
    off = off[length <= reach + 1e-9]
    length = np.hypot(off[:, 0], off[:, 1])
    order = np.lexsort((np.arctan2(off[:, 1], off[:, 0]), length))
    return np.ascontiguousarray(off[order], dtype=np.int64)


def hull_inradius(offsets: NDArray[np.int64]) -> float:
    """Distance from the origin to the nearest edge of the convex hull of ``offsets`` (M, 2) [cells]
    (which holds the origin): the fastest pace, per layer, that mixing the moves keeps in every
    direction."""
    pts = offsets.astype(float)
    best = math.inf
    for a in pts:
        for b in pts:
            n = np.array([b[1] - a[1], a[0] - b[0]])  # a normal of the line through a and b
            norm = float(np.hypot(n[0], n[1]))
            if norm == 0.0:
                continue
            side = pts @ n - a @ n
            if np.all(side <= 1e-9) or np.all(side >= -1e-9):  # an edge: every move on one side
                best = min(best, abs(float(a @ n)) / norm)
    return best


def reachable_columns(offsets: NDArray[np.int64], layers: int, half: int) -> NDArray[np.int64]:
    """For ``m = 0 .. layers`` moves of ``offsets`` (M, 2) [cells] from the centre of a grid of
    ``2 half + 1`` cells a side: the largest ``|dj|`` [cells] of a cell ``(di, dj)`` that they
    can reach, for each row offset ``di`` (index ``di + half``), -1 for a row they cannot reach;
    shape (layers + 1, 2 half + 1). The search reaches no cell beyond these by layer ``m``, so
    neither it nor the stamp looks at them."""
    n = 2 * half + 1
    reached = np.zeros((n, n), dtype=bool)
    reached[half, half] = True
    out = np.full((layers + 1, n), -1, dtype=np.int64)
    centre = np.abs(np.arange(n) - half)
    for m in range(layers + 1):
        if m:  # one more move from every cell reached so far
            grown = np.zeros_like(reached)
            for a, b in offsets:
                grown[max(a, 0):n + min(a, 0), max(b, 0):n + min(b, 0)] |= \
                    reached[max(-a, 0):n - max(a, 0), max(-b, 0):n - max(b, 0)]
            reached = grown
        rows = np.any(reached, axis=1)
        out[m, rows] = np.max(np.where(reached[rows], centre[None, :], -1), axis=1)
    return out


@compiled(f8, f8, f8, f8, f8, R3, R3, R3, R3, R2, R2, I2, BW3, FW3)
def stamp_layers(x0: float, y0: float, cell: float, ex: float, ey: float, starts: F, ends: F,
                 soft_starts: F, soft_ends: F, reach: F, comfort: F, columns: NDArray[np.int64],
                 occupied: NDArray[np.bool_], close: F) -> None:
    """Mark, for each layer ``l`` and region ``j``, the cells (first cell's centre at ``x0, y0``)
    whose segment ``centre - e``-``centre + e`` (the robot's capsule axis) comes within
    ``reach[l, j]`` of the segment ``starts[l, j]``-``ends[l, j]`` as occupied, and raise
    ``close`` to ``1 - (d - reach) / comfort[l, j]`` at the others whose distance ``d`` to the
    segment ``soft_starts[l, j]``-``soft_ends[l, j]`` (which holds the first) is below
    ``reach + comfort`` (none where ``comfort`` is 0; a cell already occupied is left as it is,
    since the search never reads its closeness). Only the cells of row ``i`` within
    ``columns[l, i]`` columns of the grid's centre column are marked (none where it is -1): those
    the search can reach by then (:func:`reachable_columns`).
    The distances are squared distances to the parallelogram that the person's segment sweeps
    along the capsule's axis (:func:`~fpmpc.model.geometry.parallelogram_sq_distance`)."""
    n_layers, nx, ny = occupied.shape
    cj = ny // 2
    vx, vy = 2.0 * ex, 2.0 * ey  # the capsule's axis, as the parallelogram's second side
    for layer in range(n_layers):
        row_columns = columns[layer]
        for j in range(starts.shape[1]):
            ax, ay = starts[layer, j, 0], starts[layer, j, 1]
            ux, uy = ends[layer, j, 0] - ax, ends[layer, j, 1] - ay
            sax, say = soft_starts[layer, j, 0], soft_starts[layer, j, 1]
            sux, suy = soft_ends[layer, j, 0] - sax, soft_ends[layer, j, 1] - say
            r, soft = reach[layer, j], comfort[layer, j]
            outer = r + soft
            outer_sq, r_sq = outer * outer, r * r
            same = sax == ax and say == ay and sux == ux and suy == uy
            cx, cy = sax - ex, say - ey  # the soft parallelogram's corner, and the hard one's
            hx, hy = ax - ex, ay - ey
            # the soft parallelogram's centre and circumradius: only cells within it plus ``outer``
            mx, my = sax + 0.5 * sux, say + 0.5 * suy
            bound = outer + math.sqrt(max((0.5 * sux + ex) ** 2 + (0.5 * suy + ey) ** 2,
                                          (0.5 * sux - ex) ** 2 + (0.5 * suy - ey) ** 2))
            i0 = max(math.floor((mx - bound - x0) / cell), 0)
            i1 = min(math.ceil((mx + bound - x0) / cell), nx - 1)
            for i in range(i0, i1 + 1):
                w = row_columns[i]
                if w < 0:
                    continue
                px = x0 + i * cell
                dx = px - mx
                if abs(dx) > bound:
                    continue
                chord = math.sqrt(bound * bound - dx * dx)
                j0 = max(math.floor((my - chord - y0) / cell), 0, cj - w)
                j1 = min(math.ceil((my + chord - y0) / cell), ny - 1, cj + w)
                for jj in range(j0, j1 + 1):
                    if occupied[layer, i, jj]:  # already: its closeness is never read
                        continue
                    py = y0 + jj * cell
                    d_sq = parallelogram_sq_distance(px, py, cx, cy, sux, suy, vx, vy)
                    if d_sq <= r_sq and (same or parallelogram_sq_distance(
                            px, py, hx, hy, ux, uy, vx, vy) <= r_sq):
                        occupied[layer, i, jj] = True
                    elif soft > 0.0 and d_sq < outer_sq:
                        c = 1.0 - max(math.sqrt(d_sq) - r, 0.0) / soft
                        if c > close[layer, i, jj]:
                            close[layer, i, jj] = c


@compiled(RB3, RF3, I2, R1, R1, i8, i8, B2, R2, f8, f8, f8, I2, IW3)
def search_layers(occupied: NDArray[np.bool_], close: F, offsets: NDArray[np.int64], lengths: F,
                  first: F, si: int, sj: int, in_goal: NDArray[np.bool_], to_go: F,
                  layer_time: float, close_weight: float, move_weight: float,
                  columns: NDArray[np.int64], chosen: NDArray[np.int64]) -> tuple[int, int, int]:
    """The cheapest way from cell ``(si, sj)`` through the layers (see the module; ``occupied``
    and ``close`` hold two halves per layer, ``chosen`` one entry per layer): fills
    ``chosen[l, i, j]`` with the move that reaches cell ``(i, j)`` at layer ``l + 1`` most cheaply
    and returns ``(layer, i, j)``, the way's end: the deepest layer reached and its cell of least
    cost plus ``to_go``. ``layer`` is 0 when not even one move is clear. ``first`` is the extra
    cost [s] of each move as the way's first. ``columns`` (two halves per layer, as
    ``occupied``): which cells of each row can be reached (:func:`reachable_columns`, the
    start at the grid's centre); the others are not looked at."""
    n_layers, nx, ny = chosen.shape
    inf = math.inf
    cost = np.full((nx, ny), inf)
    nxt = np.full((nx, ny), inf)
    cost[si, sj] = 0.0
    lo_i, hi_i, lo_j, hi_j = si, si, sj, sj  # window holding every reached cell
    k = 0
    for m in range(offsets.shape[0]):
        k = max(k, abs(offsets[m, 0]), abs(offsets[m, 1]))
    best = (0, si, sj)
    for layer in range(n_layers):
        occ_start, occ = occupied[2 * layer], occupied[2 * layer + 1]
        a0, a1 = max(lo_i - k, 0), min(hi_i + k, nx - 1)
        b0, b1 = max(lo_j - k, 0), min(hi_j + k, ny - 1)
        any_reached = False
        n_lo_i, n_hi_i, n_lo_j, n_hi_j = nx, -1, ny, -1
        best_value = inf
        row_columns = columns[2 * layer + 1]
        for i in range(a0, a1 + 1):
            w = row_columns[i]
            for j in range(b0, b1 + 1):
                nxt[i, j] = inf
                if occ[i, j] or abs(j - sj) > w:  # occupied, or out of reach by now
                    continue
                here = close_weight * layer_time * close[2 * layer + 1, i, j]
                for m in range(offsets.shape[0]):
                    pi, pj = i - offsets[m, 0], j - offsets[m, 1]
                    if pi < 0 or pi >= nx or pj < 0 or pj >= ny:
                        continue
                    c0 = cost[pi, pj]
                    if c0 == inf or occ_start[pi, pj]:
                        continue
                    wait = 0.0 if (m == 0 and in_goal[pi, pj]) else layer_time
                    c = c0 + wait + here + move_weight * lengths[m]
                    if layer == 0:
                        c += first[m]
                    if c < nxt[i, j]:
                        nxt[i, j] = c
                        chosen[layer, i, j] = m
                if nxt[i, j] < inf:
                    any_reached = True
                    n_lo_i, n_hi_i = min(n_lo_i, i), max(n_hi_i, i)
                    n_lo_j, n_hi_j = min(n_lo_j, j), max(n_hi_j, j)
                    value = nxt[i, j] + to_go[i, j]
                    if value < best_value:
                        best_value = value
                        best = (layer + 1, i, j)
        if not any_reached:
            break
        for i in range(a0, a1 + 1):
            for j in range(b0, b1 + 1):
                cost[i, j] = nxt[i, j]
        # cells outside the new window were unreached before and stay so
        lo_i, hi_i, lo_j, hi_j = n_lo_i, n_hi_i, n_lo_j, n_hi_j
    return best


@dataclass(frozen=True, slots=True)
class Way:
    """The guide's way: the robot's centre at each layer from now on [m] (L + 1, 2), the instants
    [s] (L + 1,) after now, and whether it lasts the whole horizon."""

    points: F
    times: F
    complete: bool

    full_pace: float  # [m/s] the pace at which the grid's moves run as fast as they can

    def heading(self, lookahead: int, speed: float, position: F | None = None,
                elapsed: float = 0.0) -> tuple[float, float]:
        """The direction [rad] and speed [m/s] from ``position`` (the way's start unless given),
        ``elapsed`` [s] after the way was found, to the way's point ``lookahead`` layers on from
        then (or its last); speed 0 and direction 0 when the way stands still there. Where that
        pace is the grid's fastest in its direction (at least :attr:`full_pace`), the speed is
        the robot's top ``speed``: the grid's moves, a few directions only, are slower than the
        robot between them."""
        k = min(lookahead, self.points.shape[0] - 1)
        if k == 0:
            return 0.0, 0.0
        if elapsed == 0.0 and position is None:
            target, dt = self.points[k], float(self.times[k])
        else:
            t = min(elapsed + float(self.times[k]), float(self.times[-1]))
            dt = t - elapsed
            if dt <= 1e-9:
                return 0.0, 0.0
            target = np.array([np.interp(t, self.times, self.points[:, 0]),
                               np.interp(t, self.times, self.points[:, 1])])
        d = target - (self.points[0] if position is None else position)
        dist = float(np.hypot(d[0], d[1]))
        if dist < 1e-9:
            return 0.0, 0.0
        pace = dist / dt
        return math.atan2(d[1], d[0]), speed if pace >= self.full_pace - 1e-9 else pace


class SpaceTimeGuide:
    """The space-time search of the module for one robot: its speed, and its capsule
    ``(half_length, radius)`` [m], whose axis is the robot's lateral axis at the current attitude
    (half-length 0: a disc)."""

    def __init__(self, speed: float, capsule: tuple[float, float], margin: float,
                 static_speed: float, params: GuideParams | None = None,
                 prediction: Prediction | None = None) -> None:
        self.params = p = params or GuideParams()
        if prediction is not None and not isinstance(prediction, Prediction):
            raise ParameterError(f"prediction: expected an object with positions(obstacles, times), "
                                 f"got {type(prediction).__name__}")
        #: where the people will be (:mod:`fpmpc.method.prediction`; constant velocity unless given)
        self.prediction = prediction or ConstantVelocity()
        self.speed = float(speed)  # [m/s]
        self.capsule = capsule
        radius = capsule[1]
        self.margin, self.static_speed = float(margin), float(static_speed)  # [m], [m/s]
        reach = self.speed * p.layer_time / p.cell  # [cells] per layer
        if reach < 1.0:
            raise ParameterError(f"guide.layer_time: the robot must cross at least one cell per layer "
                                 f"(v_max * layer_time = {self.speed * p.layer_time:.3g} m < "
                                 f"cell = {p.cell} m)")
        self.offsets = moves(reach)
        self.lengths = p.cell * np.hypot(self.offsets[:, 0], self.offsets[:, 1])
        #: [m] how far the occupied regions are grown for the robot's motion within a move
        self.move_growth = p.move_growth * float(self.lengths.max())
        #: [m/s] the slowest, over all directions, of the fastest pace the moves can keep in it
        self.full_pace = hull_inradius(self.offsets) * p.cell / p.layer_time
        self.half = math.ceil((self.speed * p.layer_time * p.layers) / p.cell) + 1  # [cells]
        n = 2 * self.half + 1
        self._shape = (p.layers, n, n)
        #: [cells] for each half-layer and row, how far from the centre column the search's cells
        #: checked in it can be: a move's start cell in the first half of its layer (as many moves
        #: as layers before), its end cell in the second (one more)
        reachable = reachable_columns(self.offsets, p.layers, self.half)
        self._columns = np.ascontiguousarray(reachable[np.repeat(np.arange(p.layers + 1), 2)[1:-1]])
        self.times = p.layer_time * np.arange(p.layers + 1)  # [s]
        #: [s] the half-layers' ends, and the tail's end after the horizon: the instants predicted
        self._halves = p.layer_time * 0.5 * np.arange(2 * p.layers + 1)
        self._tail = p.tail_cost > 0.0 and p.tail_time > 0.0
        tail_end = self.times[-1] + p.tail_time
        self._predicted = np.append(self._halves, tail_end) if self._tail else self._halves
        #: [m] the comfort distance of a person and of a wall in each half-layer: the closeness is
        #: read at each layer's end only, so the first halves are occupancy only
        second_half = np.arange(2 * p.layers) % 2 == 1
        self._person_comfort = np.where(second_half, p.comfort + p.growth * self._halves[1:], 0.0)
        self._wall_comfort = np.where(second_half, p.comfort, 0.0)
        self._grid = p.cell * np.arange(n)  # [m] each row's (and column's) offset from the first
        #: the distance to the goal round the walls, for the cost to go
        self._goal_distance = GoalDistance(radius, math.sqrt(2.0) * self.half * p.cell + p.cell)

    def _predict(self, obstacles: Obstacles, times: F) -> F:
        """The prediction's positions (T, J, 2) [m] at ``times`` [s], checked (all but the shipped
        constant velocity's, made of the observation's checked numbers)."""
        out = self.prediction.positions(obstacles, times)
        if type(self.prediction) is ConstantVelocity:
            return out
        shape = (times.shape[0], obstacles.count, 2)
        numbers = isinstance(out, np.ndarray) and out.dtype.kind in "fiu"
        if not numbers or out.shape != shape or not np.all(np.isfinite(out)):
            got = (f"{out.dtype} of shape {out.shape}" if isinstance(out, np.ndarray)
                   else type(out).__name__)
            raise ObservationError(f"prediction.positions ({type(self.prediction).__name__}): expected "
                                   f"finite numbers of shape {shape}, got {got}")
        return np.ascontiguousarray(out, dtype=np.float64)

    def way(self, position: F, attitude: float, goal: F, goal_tolerance: float,
            obstacles: Obstacles, walls: Walls, velocity: F | None = None) -> Way | None:
        """The cheapest way from ``position`` at ``attitude`` [rad] (see the module), or None when
        not a single move is clear. ``velocity`` [m/s]: the robot's, which
        makes first moves that change it cost more (``turn_weight``)."""
        first = np.zeros(self.offsets.shape[0])
        if velocity is not None:  # the change of velocity that each first move asks for
            move_velocity = self.offsets * (self.params.cell / self.params.layer_time)
            change = np.hypot(move_velocity[:, 0] - velocity[0], move_velocity[:, 1] - velocity[1])
            first = self.params.turn_weight * change / self.speed

        p, cell, h = self.params, self.params.cell, self.half
        half_length, radius = self.capsule
        ex, ey = half_length * -math.sin(attitude), half_length * math.cos(attitude)
        origin = np.asarray(position, dtype=float) - h * cell
        halves = self._halves
        t0, t1 = halves[:-1], halves[1:]
        n_halves, count = t0.shape[0], obstacles.count
        vel = obstacles.velocities
        moving = np.hypot(vel[:, 0], vel[:, 1]) > self.static_speed
        base = obstacles.radii + radius + self.move_growth + np.where(moving, self.margin, 0.0)
        # (2L + 1 [+ 1], J, 2): each half-layer's ends [and the tail's end]
        predicted = self._predict(obstacles, self._predicted)
        starts, ends = predicted[:n_halves], predicted[1:n_halves + 1]
        soft_starts, soft_ends = starts, ends
        if p.speed_spread > 0.0:  # where they would be at (1 -+ spread) times the time elapsed
            soft_starts = self._predict(obstacles, t0 * (1.0 - p.speed_spread))
            soft_ends = self._predict(obstacles, t1 * (1.0 + p.speed_spread))
        reach = np.repeat(base[None], n_halves, axis=0)
        comfort = np.repeat(self._person_comfort[:, None], count, axis=1)
        if walls.count:
            wall_starts = np.broadcast_to(walls.starts[None], (n_halves, walls.count, 2))
            wall_ends = np.broadcast_to(walls.ends[None], (n_halves, walls.count, 2))
            starts = np.concatenate([starts, wall_starts], axis=1)
            ends = np.concatenate([ends, wall_ends], axis=1)
            soft_starts = np.concatenate([soft_starts, wall_starts], axis=1)
            soft_ends = np.concatenate([soft_ends, wall_ends], axis=1)
            wall_reach = 0.5 * walls.thickness + radius + self.move_growth
            reach = np.concatenate([reach, np.repeat(wall_reach[None], n_halves, axis=0)], axis=1)
            wall_comfort = np.repeat(self._wall_comfort[:, None], walls.count, axis=1)
            comfort = np.concatenate([comfort, wall_comfort], axis=1)
        halves_shape = (2 * p.layers, *self._shape[1:])
        occupied = np.zeros(halves_shape, dtype=bool)
        close = np.zeros(halves_shape)
        stamp_layers(origin[0], origin[1], cell, ex, ey, np.ascontiguousarray(starts),
                     np.ascontiguousarray(ends), np.ascontiguousarray(soft_starts),
                     np.ascontiguousarray(soft_ends), reach, comfort, self._columns, occupied, close)
        n = self._shape[1]
        xs, ys = origin[0] + self._grid, origin[1] + self._grid  # [m] the rows' x, the columns' y
        dx, dy = xs[:, None] - goal[0], ys[None, :] - goal[1]
        dist = np.sqrt(dx * dx + dy * dy)
        in_goal = dist <= goal_tolerance
        if walls.count:  # the way round the walls
            centres = np.stack(np.broadcast_arrays(xs[:, None], ys[None, :]), axis=-1)
            dist = self._goal_distance(centres, goal, walls, position)
        to_go = np.maximum(dist - goal_tolerance, 0.0) / self.speed
        if self._tail and count:
            tail = np.zeros((1, n, n), dtype=bool)
            tail_a, tail_b = predicted[n_halves:n_halves + 1], predicted[n_halves + 1:]
            stamp_layers(origin[0], origin[1], cell, ex, ey, tail_a, tail_b, tail_a, tail_b,
                         base[None] - self.move_growth, np.zeros((1, count)), self._columns[-1:], tail,
                         np.zeros((1, n, n)))
            to_go = to_go + p.tail_cost * tail[0]
        chosen = np.empty(self._shape, dtype=np.int64)  # read along the way only, where written
        layer, i, j = search_layers(occupied, close, self.offsets, self.lengths, first, h, h, in_goal,
                                    to_go, p.layer_time, p.close_weight, p.move_weight, self._columns,
                                    chosen)
        if layer == 0:
            return None
        cells = [(i, j)]
        for k in range(layer - 1, -1, -1):
            m = chosen[k, i, j]
            i, j = i - int(self.offsets[m, 0]), j - int(self.offsets[m, 1])
            cells.append((i, j))
        idx = np.array(cells[::-1], dtype=float)
        return Way(origin[None, :] + cell * idx, self.times[:layer + 1].copy(), layer == p.layers,
                   self.full_pace)
