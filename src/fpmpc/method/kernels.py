"""Compiled loops of the per-period path (numba).

The controller evaluates the same few formulas for every predictive step and every obstacle, on
arrays of a few dozen elements. Written with numpy, each of them is a chain of small array calls
whose fixed cost dominates; here each is one compiled loop over plain floats. The formulas are the
ones documented where they are used:

* :func:`notches` - :func:`fpmpc.method.pmf.translational_notches`, built on the exact segment-segment
  distance and the tangent view of a hull of circles of :mod:`fpmpc.model.geometry`;
* :func:`translational_maximiser` - the candidate search of :func:`fpmpc.method.pmf.translational_reference`;
* :func:`slim_attitude` - the passage check of the rotation stage (:mod:`fpmpc.method.stages`);
* :func:`half_plane_rules` - which obstacles the escape rule widens (movers faster than the
  robot) and which have the capsule's exact half-plane (walls and standing obstacles);
* :func:`attitude_free` - :func:`fpmpc.method.pmf.attitude_free_table`, built on
  :func:`blocked_halfwidth` (also :func:`fpmpc.model.geometry.capsule_blocked_axis_halfwidth`);
* :func:`goal_bearings`, :func:`rotation_field`, :func:`rotational_reference` - the functions of
  the same names in :mod:`fpmpc.method.pmf`;
* :func:`blocked_attitudes`, :func:`clip_to_disc` - :func:`fpmpc.method.walls.blocked_attitude_table`
  and :func:`fpmpc.method.walls.clip_to_disc`;
* :func:`rollout` - the exact piecewise-constant-input integration of :func:`fpmpc.model.robot.rollout`;
* :func:`separation_limit` - :func:`fpmpc.method.fallback.separation_speed`, with the rectangle-circle
  distance of :func:`fpmpc.model.geometry.rectangle_circle_distance`.

The tests check each against its vectorised counterpart in :mod:`fpmpc.model.geometry` or against the
properties the callers rely on. How they are compiled: :mod:`fpmpc.compiled`.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import vectorize

from fpmpc.compiled import B1, B2, R1, R2, R3, b1, compiled, f8, helper, i8
from fpmpc.model.arc_kernels import TWO_PI as _TWO_PI
from fpmpc.model.arc_kernels import (
    complement_rows,
    complement_using,
    distance_to,
    nearest_index,
    unwrap,
)

#: Segments shorter than this are treated as points when dividing by their squared length [m^2]
#: (here and in :mod:`fpmpc.model.geometry`).
DEGENERATE_SQ = 1e-18
#: Distances below this are treated as zero when taking a bearing or dividing by a distance [m].
TINY = 1e-12
#: A robot centre closer than this to an obstacle's core segment has no bearing to it [m].
ON_CORE = 1e-9
#: A pose closer than this to an obstacle's core segment counts as lying on it when the
#: translational notch takes the half-plane towards the core: the side is then decided once for
#: the whole horizon (:func:`_towards_core`), not by rounding noise in the predicted poses [m].
CORE_TIE = 1e-6
#: How far beyond the reach of the notches the cheap lower bound of a clearance must lie before
#: the exact distance is skipped (:func:`notches`), against its rounding [m].
FAR_SLACK = 1e-9
#: Offset used to evaluate the translational PMF just inside / outside a notch edge [rad].
EDGE_EPS = 1e-9

_HALF_PI = 0.5 * math.pi


@helper
def closest_on_segment(px: float, py: float, ax: float, ay: float, bx: float,
                        by: float) -> tuple[float, float, float]:
    """Distance from ``p`` to segment ``[a, b]`` and the nearest point of the segment."""
    abx, aby = bx - ax, by - ay
    den = abx * abx + aby * aby
    t = 0.0
    if den > DEGENERATE_SQ:
        t = min(max(((px - ax) * abx + (py - ay) * aby) / den, 0.0), 1.0)
    cx, cy = ax + t * abx, ay + t * aby
    return math.hypot(px - cx, py - cy), cx, cy


@helper
def _closest_pair(p0x: float, p0y: float, p1x: float, p1y: float, q0x: float, q0y: float,
                  q1x: float, q1y: float) -> tuple[float, float, float, float, float]:
    """Distance between segments ``[p0, p1]`` and ``[q0, q1]``, and a closest point ``a`` of the
    first and ``b`` of the second: ``(distance, ax, ay, bx, by)``. Crossing segments give distance
    0 and ``a = b = p0`` (no closest pair is meaningful there); otherwise the least of the four
    endpoint-to-segment distances."""
    ux, uy, vx, vy = p1x - p0x, p1y - p0y, q1x - q0x, q1y - q0y
    d1 = ux * (q0y - p0y) - uy * (q0x - p0x)
    d2 = ux * (q1y - p0y) - uy * (q1x - p0x)
    d3 = vx * (p0y - q0y) - vy * (p0x - q0x)
    d4 = vx * (p1y - q0y) - vy * (p1x - q0x)
    if d1 * d2 < 0.0 and d3 * d4 < 0.0:
        return 0.0, p0x, p0y, p0x, p0y
    e0, c0x, c0y = closest_on_segment(p0x, p0y, q0x, q0y, q1x, q1y)
    e1, c1x, c1y = closest_on_segment(p1x, p1y, q0x, q0y, q1x, q1y)
    f0, g0x, g0y = closest_on_segment(q0x, q0y, p0x, p0y, p1x, p1y)
    f1, g1x, g1y = closest_on_segment(q1x, q1y, p0x, p0y, p1x, p1y)
    if e1 < e0:
        e0, p0x, p0y, c0x, c0y = e1, p1x, p1y, c1x, c1y
    if f1 < f0:
        f0, q0x, q0y, g0x, g0y = f1, q1x, q1y, g1x, g1y
    if f0 < e0:
        return f0, g0x, g0y, q0x, q0y
    return e0, p0x, p0y, c0x, c0y


@helper
def _segment_distance(p0x: float, p0y: float, p1x: float, p1y: float, q0x: float, q0y: float,
                      q1x: float, q1y: float) -> float:
    """Distance between segments ``[p0, p1]`` and ``[q0, q1]`` (:func:`_closest_pair`)."""
    return _closest_pair(p0x, p0y, p1x, p1y, q0x, q0y, q1x, q1y)[0]


@helper
def _towards_core(poses: np.ndarray, starts: np.ndarray, k: int, j: int, sx: float, sy: float,
                  tx: float, ty: float) -> tuple[float, float]:
    """The direction from pose ``k``, lying on the core segment ``[s, t]`` of obstacle ``j``,
    that counts as towards it: across the segment, coming from the side of the line on which the
    first pose of the horizon that is off the core lies (the left side if none is). A robot on a
    mover's path, ahead of it or behind it, thus has the same side prohibited at every step (the
    poses' rounding noise would otherwise flip it from one step to the next and leave no
    direction for the horizon). A point core has no side: towards its centre, nudged."""
    dx, dy = tx - sx, ty - sy
    length = math.hypot(dx, dy)
    if length * length <= DEGENERATE_SQ:
        return sx - poses[k, 0] + ON_CORE, sy - poses[k, 1] + ON_CORE
    nx, ny = -dy / length, dx / length  # the left normal of the segment
    side = 1.0
    for i in range(poses.shape[0]):
        off = (poses[i, 0] - starts[i, j, 0]) * nx + (poses[i, 1] - starts[i, j, 1]) * ny
        if abs(off) >= CORE_TIE:
            side = 1.0 if off > 0.0 else -1.0
            break
    return -side * nx, -side * ny


@compiled(R2, R2, R1)
def swept_segments(positions: np.ndarray, velocities: np.ndarray,
                   times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The swept obstacle model's segments (:class:`fpmpc.model.obstacles.SweptModel`): for each step
    time ``t_k`` (K,) [s], the segment an obstacle at ``positions`` (J, 2) [m] moving at
    ``velocities`` (J, 2) [m/s] covers from ``t_k`` to the last time; ``(start, end)``, (K, J, 2)."""
    k, j = times.shape[0], positions.shape[0]
    start, end = np.empty((k, j, 2)), np.empty((k, j, 2))
    last = times[k - 1]
    for i in range(k):
        for o in range(j):
            for c in range(2):
                start[i, o, c] = positions[o, c] + velocities[o, c] * times[i]
                end[i, o, c] = positions[o, c] + velocities[o, c] * last
    return start, end


@helper
def _notch_edges(poses: np.ndarray, starts: np.ndarray, ends: np.ndarray, k: int, j: int,
                 ex: float, ey: float, grown: float, c: float, margin: float, escape: float,
                 fixed: bool, cx: np.ndarray, cy: np.ndarray) -> tuple[float, float]:
    """``(lo, hi)`` of the notch of obstacle ``j`` at pose ``k`` (see :func:`notches`): the capsule's
    axis runs from ``pose - e`` to ``pose + e``, ``grown`` is the grown hull's radius and ``c`` the
    clearance; ``cx``, ``cy`` are scratch arrays of 4."""
    px, py = poses[k, 0], poses[k, 1]
    sx, sy, tx, ty = starts[k, j, 0], starts[k, j, 1], ends[k, j, 0], ends[k, j, 1]
    if c < margin:
        # no tangent cone within the margin: a half-plane of the directions towards the core,
        # across the normal of the closest points of the capsule's axis and a fixed core (the
        # directions in which the capsule gets closer), else from the centre
        wx, wy = 0.0, 0.0
        if fixed:
            _, ax, ay, bx, by = _closest_pair(px - ex, py - ey, px + ex, py + ey, sx, sy, tx, ty)
            wx, wy = bx - ax, by - ay
        if math.hypot(wx, wy) < CORE_TIE:  # a moving core, or the axis reaches the core
            _, nx, ny = closest_on_segment(px, py, sx, sy, tx, ty)
            wx, wy = nx - px, ny - py
            if math.hypot(wx, wy) < CORE_TIE:
                wx, wy = _towards_core(poses, starts, k, j, sx, sy, tx, ty)
        b = math.atan2(wy, wx)
        return b - _HALF_PI - escape, b + _HALF_PI + escape
    # the four circles of the grown hull, seen from the pose through exact tangents
    cx[0], cx[1], cx[2], cx[3] = sx - ex, sx + ex, tx + ex, tx - ex
    cy[0], cy[1], cy[2], cy[3] = sy - ey, sy + ey, ty + ey, ty - ey
    ref = math.atan2(0.25 * (cy[0] + cy[1] + cy[2] + cy[3]) - py,
                     0.25 * (cx[0] + cx[1] + cx[2] + cx[3]) - px)
    low, high = math.inf, -math.inf
    for i in range(4):
        rx, ry = cx[i] - px, cy[i] - py
        delta = (math.atan2(ry, rx) - ref + math.pi) % _TWO_PI - math.pi
        half = math.asin(min(max(grown / max(math.hypot(rx, ry), TINY), 0.0), 1.0))
        low, high = min(low, delta - half), max(high, delta + half)
    return ref + low, ref + high


@compiled(R2, R3, R3, R1, R1, B1, f8, f8, f8, f8, f8, b1)
def notches(poses: np.ndarray, starts: np.ndarray, ends: np.ndarray, radii: np.ndarray,
            escape: np.ndarray, fixed: np.ndarray, half_length: float, capsule_radius: float,
            margin: float, influence: float, prohibit_distance: float,
            complete: bool) -> tuple[np.ndarray, ...]:
    """``(lo, hi, depth, clearance, prohibits)``, each ``(K, J)``, of the translational notches.

    ``poses`` (K, >=3); ``starts``, ``ends`` (K, J, 2) the obstacle models' core segments; ``radii``
    (J,); ``escape`` (J,) [rad] widens each side of the half-plane of a pose within the margin;
    ``fixed`` (J,) marks walls and standing obstacles, whose half-plane is across the normal of the
    closest points of the capsule's axis and the core (for movers it is read from the robot's
    centre; :func:`half_plane_rules`).
    See :func:`fpmpc.method.pmf.translational_notches` for the meaning of each output.

    ``complete`` computes everything. Otherwise only what the controller reads is: an obstacle
    whose capsule is certainly at least ``max(influence, prohibit_distance)`` from the robot's
    (centre distance less both half-lengths and radii) gets that lower bound as its clearance,
    without the exact distance (it has no depth and prohibits nothing either way); and the edges
    are computed only where the notch prohibits, and at every pose for an obstacle with depth at
    some pose (the reference's candidates, :func:`translational_maximiser`), ``lo`` and ``hi``
    being nan elsewhere. Most obstacles are that far most of the time, and their distances and
    tangents are most of the cost.
    """
    n_k, n_j = starts.shape[0], starts.shape[1]
    lo, hi = np.full((n_k, n_j), math.nan), np.full((n_k, n_j), math.nan)
    depth, clearance = np.empty((n_k, n_j)), np.empty((n_k, n_j))
    prohibits = np.empty((n_k, n_j), dtype=np.bool_)
    scale = max(influence - margin, 1e-9)
    far = max(influence, prohibit_distance)  # no depth and no prohibition from here on
    ex, ey = np.empty(n_k), np.empty(n_k)
    for k in range(n_k):
        axis = poses[k, 2] + _HALF_PI
        ex[k], ey[k] = math.cos(axis) * half_length, math.sin(axis) * half_length
    active = np.full(n_j, complete)  # obstacles with depth at some pose
    for k in range(n_k):
        px, py = poses[k, 0], poses[k, 1]
        for j in range(n_j):
            sx, sy, tx, ty = starts[k, j, 0], starts[k, j, 1], ends[k, j, 0], ends[k, j, 1]
            radius_sum = capsule_radius + radii[j]
            if not complete:
                bound = (math.hypot(0.5 * (sx + tx) - px, 0.5 * (sy + ty) - py) - half_length
                         - 0.5 * math.hypot(tx - sx, ty - sy) - radius_sum)
                if bound >= far + FAR_SLACK:
                    clearance[k, j], depth[k, j], prohibits[k, j] = bound, 0.0, False
                    continue
            c = _segment_distance(px - ex[k], py - ey[k], px + ex[k], py + ey[k], sx, sy, tx, ty)
            c -= radius_sum
            clearance[k, j] = c
            depth[k, j] = min(max((influence - c) / scale, 0.0), 1.0)
            prohibits[k, j] = c < prohibit_distance
            active[j] |= depth[k, j] > 0.0
    cx, cy = np.empty(4), np.empty(4)
    for k in range(n_k):
        for j in range(n_j):
            if active[j] or prohibits[k, j]:
                lo[k, j], hi[k, j] = _notch_edges(poses, starts, ends, k, j, ex[k], ey[k],
                                                  capsule_radius + radii[j] + margin,
                                                  clearance[k, j], margin, escape[j], fixed[j],
                                                  cx, cy)
    return lo, hi, depth, clearance, prohibits


@compiled(R1, R2, R2, R2, f8)
def translational_maximiser(goal_bearing: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                            depth: np.ndarray, eta: float) -> np.ndarray:
    """Maximiser of ``min(goal PMF, notch PMFs)`` at each pose, among the goal bearing and the
    notch edges taken from either side; ties go to the first candidate: the goal bearing, then
    every edge ``- EDGE_EPS`` (the lower edges, then the upper ones, in obstacle order), then every
    edge ``+ EDGE_EPS``. Notches without depth at any pose are skipped."""
    n_k, n_j = lo.shape
    active = np.empty(n_j, dtype=np.int64)  # notches with no depth at any pose change nothing
    n_a = 0
    for j in range(n_j):
        for k in range(n_k):
            if depth[k, j] > 0.0:
                active[n_a] = j
                n_a += 1
                break
    out = np.empty(n_k)
    for k in range(n_k):
        g = goal_bearing[k]
        best, best_value = g, -math.inf
        for c in range(1 + 4 * n_a):
            if c == 0:
                psi = g
            else:
                i = (c - 1) % (2 * n_a)
                j = active[i % n_a]
                edge = lo[k, j] if i < n_a else hi[k, j]
                psi = edge - EDGE_EPS if c <= 2 * n_a else edge + EDGE_EPS
            value = 1.0 - (1.0 - eta) * abs((psi - g + math.pi) % _TWO_PI - math.pi) / math.pi
            for a in range(n_a):
                j = active[a]
                if (psi - lo[k, j]) % _TWO_PI <= hi[k, j] - lo[k, j]:
                    value = min(value, 1.0 - depth[k, j])
            if value > best_value:
                best, best_value = psi, value
        out[k] = best
    return out


@compiled(R1, R1, R1, f8, f8)
def rollout(state: np.ndarray, omega_r: np.ndarray, omega_t: np.ndarray, speed: float,
            dt: float) -> np.ndarray:
    """States ``(N + 1, 4)`` under piecewise-constant inputs, each interval integrated exactly:
    the chord of an arc of turn ``w dt`` is ``speed dt sin(w dt / 2) / (w dt / 2)`` along the mean
    direction of motion."""
    n = omega_r.shape[0]
    out = np.empty((n + 1, 4))
    out[0, :] = state[:4]
    for k in range(n):
        w = omega_r[k] + omega_t[k]
        half = 0.5 * w * dt
        chord = speed * dt * (math.sin(half) / half if half != 0.0 else 1.0)
        mid = out[k, 2] + out[k, 3] + half
        out[k + 1, 0] = out[k, 0] + chord * math.cos(mid)
        out[k + 1, 1] = out[k, 1] + chord * math.sin(mid)
        out[k + 1, 2] = out[k, 2] + omega_r[k] * dt
        out[k + 1, 3] = out[k, 3] + omega_t[k] * dt
    return out


@helper
def _rectangle_circle(rx: float, ry: float, cos: float, sin: float, half_depth: float,
                      half_width: float, radius: float) -> float:
    """Signed distance [m] from a rectangle to a circle at ``(rx, ry)`` from its centre (negative
    inside: minus the depth below the nearest side, minus the radius)."""
    qx = abs(cos * rx + sin * ry) - half_depth
    qy = abs(-sin * rx + cos * ry) - half_width
    return math.hypot(max(qx, 0.0), max(qy, 0.0)) + min(max(qx, qy), 0.0) - radius


@compiled(R1, b1, R2, R2, R1, f8, f8, f8, f8, f8)
def separation_limit(state: np.ndarray, driving: bool, positions: np.ndarray,
                     velocities: np.ndarray, radii: np.ndarray, half_depth: float,
                     half_width: float, decel: float, margin: float, moving_speed: float) -> float:
    """The speed limit of :func:`fpmpc.method.fallback.separation_speed` (``driving``: the robot moves,
    so its direction of motion ``state[2] + state[3]`` counts)."""
    x, y, psi = state[0], state[1], state[2] + state[3]
    cos, sin = math.cos(state[2]), math.sin(state[2])
    dx, dy = math.cos(psi), math.sin(psi)
    limit = math.inf
    for j in range(radii.shape[0]):
        rx, ry = positions[j, 0] - x, positions[j, 1] - y
        norm = max(math.hypot(rx, ry), ON_CORE)
        nx, ny = rx / norm, ry / norm
        vx, vy = velocities[j, 0], velocities[j, 1]
        u = math.hypot(vx, vy)
        if u <= moving_speed:
            continue  # standing: the MPC's constraints hold exactly for it
        c = _rectangle_circle(rx, ry, cos, sin, half_depth, half_width, radii[j]) - margin
        if c <= 0.0:
            return 0.0  # a mover within the margin, whichever way it heads
        closing = vx * nx + vy * ny < 0.0
        a = max(dx * nx + dy * ny, 0.0) if driving else 0.0
        if not (closing or a > 0.0):
            continue  # neither closing in nor driven towards
        qa, qb = a / (2.0 * decel), (u if closing else 0.0) / decel
        if qa > 1e-12:
            root = (-qb + math.sqrt(qb * qb + 4.0 * qa * c)) / (2.0 * qa)
        elif qb > 1e-12:
            root = c / qb
        else:
            root = math.inf
        limit = min(limit, root)
    return limit


def _blocked_halfwidth(distance: float, half_length: float, reach: float) -> float:
    """Half-width [rad] of the capsule axis directions that bring a point at ``distance`` from
    the capsule's centre within ``reach`` of its axis segment (half-length ``half_length``): ``pi/2``
    within ``reach`` of the centre; beside the segment the tangent ``asin(reach / d)``; beyond its
    ends the angle at which the end's circle of radius ``reach`` meets the point (law of cosines);
    0 when no orientation reaches it."""
    d, a, r = distance, half_length, reach
    if d <= r:
        return _HALF_PI
    if d * d <= a * a + r * r:
        return math.asin(min(max(r / max(d, TINY), 0.0), 1.0))
    cap_cos = (d * d + a * a - r * r) / max(2.0 * a * d, TINY)
    if cap_cos >= 1.0:
        return 0.0
    return math.acos(min(max(cap_cos, -1.0), 1.0))


blocked_halfwidth = helper(_blocked_halfwidth)
#: :func:`blocked_halfwidth` as a numpy ufunc (broadcasts its arguments); numba's ``vectorize``
#: still compiles with ``NUMBA_DISABLE_JIT=1``, and fails there, so NumPy's then stands in.
blocked_halfwidth_ufunc = (np.vectorize(_blocked_halfwidth, otypes=[float]) if numba.config.DISABLE_JIT
                           else vectorize(["float64(float64, float64, float64)"], cache=True)(
                               _blocked_halfwidth))


@compiled(R2, R2, R1, f8, R2, R2, B2)
def attitude_free(bearings: np.ndarray, distance: np.ndarray, reach: np.ndarray,
                  half_length: float, extra_lo: np.ndarray, extra_hi: np.ndarray,
                  extra_on: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Table ``(start, length, count)`` of the attitudes at which the capsule touches nothing.

    Obstacle ``j`` at ``bearings[k, j]`` and ``distance[k, j]`` blocks the attitudes within
    :func:`blocked_halfwidth` (for ``reach[j]``) of ``bearing - pi/2`` and a half turn from there;
    ``extra_*`` (K, W) are further blocked intervals, repeated a half turn later too.
    """
    n_k, n_j, n_w = bearings.shape[0], bearings.shape[1], extra_lo.shape[1]
    width = 2 * (n_j + n_w)
    lo, hi = np.empty(width), np.empty(width)
    on = np.zeros(width, dtype=np.bool_)
    start, length = np.zeros((n_k, max(width, 1))), np.zeros((n_k, max(width, 1)))
    count = np.empty(n_k, dtype=np.int64)
    s, ln = np.empty(width), np.empty(width)  # the complement's scratch
    for k in range(n_k):
        for j in range(n_j):
            half = blocked_halfwidth(distance[k, j], half_length, reach[j])
            centre = bearings[k, j] - _HALF_PI
            lo[j], hi[j], on[j] = centre - half, centre + half, half > 0.0
        for w in range(n_w):
            lo[n_j + w], hi[n_j + w], on[n_j + w] = extra_lo[k, w], extra_hi[k, w], extra_on[k, w]
        half_turn = n_j + n_w
        for i in range(half_turn):
            lo[half_turn + i], hi[half_turn + i] = lo[i] + math.pi, hi[i] + math.pi
            on[half_turn + i] = on[i]
        count[k] = complement_using(lo, hi, on, s, ln, start[k], length[k])
    return start, length, count


@compiled(R2, R1, f8)
def goal_bearings(poses: np.ndarray, goal: np.ndarray, reach: float) -> np.ndarray:
    """Bearing of ``goal`` from each pose [rad]; from the first pose within ``reach`` of it on,
    each pose keeps the bearing of the pose before it (see :func:`fpmpc.method.pmf.goal_bearings`)."""
    n = poses.shape[0]
    out = np.empty(n)
    held = -1
    for k in range(n):
        rx, ry = goal[0] - poses[k, 0], goal[1] - poses[k, 1]
        out[k] = math.atan2(ry, rx)
        if held < 0 and math.hypot(rx, ry) <= reach:
            held = k
    if held >= 0:
        out[held:] = out[max(held - 1, 0)]
    return out


@compiled(R2, R3, R1, f8, f8)
def rotation_field(poses: np.ndarray, positions: np.ndarray, radii: np.ndarray,
                   capsule_radius: float, influence: float) -> tuple[np.ndarray, ...]:
    """``(bearings, distance, depth)``, each ``(K, J)``: the obstacles' bearings and centre
    distances from the poses and the depth of their rotational dips
    (:func:`fpmpc.method.pmf.rotation_field`)."""
    n_k, n_j = positions.shape[0], positions.shape[1]
    bearings, distance, depth = np.empty((n_k, n_j)), np.empty((n_k, n_j)), np.empty((n_k, n_j))
    scale = max(influence - capsule_radius, 1e-9)
    for k in range(n_k):
        for j in range(n_j):
            rx, ry = positions[k, j, 0] - poses[k, 0], positions[k, j, 1] - poses[k, 1]
            d = math.sqrt(rx * rx + ry * ry)
            bearings[k, j], distance[k, j] = math.atan2(ry, rx), d
            depth[k, j] = min(max((influence - (d - radii[j])) / scale, 0.0), 1.0)
    return bearings, distance, depth


@compiled(R2, R2, R1, f8, R1)
def rotational_reference(bearings: np.ndarray, depth: np.ndarray, goal_bearing: np.ndarray,
                         goal_grade: float, theta_pred: np.ndarray) -> np.ndarray:
    """The centre of the lowest rotational PMF part (the deepest dip, or the goal when no dip is
    below ``goal_grade``; the first deepest on ties), on the half-turn branch nearest
    ``theta_pred`` [rad] (:func:`fpmpc.method.pmf.rotational_reference`)."""
    out = np.empty(goal_bearing.shape[0])
    for k in range(goal_bearing.shape[0]):
        target = goal_bearing[k]
        if depth.shape[1]:
            j = 0
            for i in range(1, depth.shape[1]):
                if depth[k, i] > depth[k, j]:
                    j = i
            if 1.0 - depth[k, j] < goal_grade:
                target = bearings[k, j]
        out[k] = target + math.pi * round((theta_pred[k] - target) / math.pi)
    return out


@compiled(R2, R3, R1, i8, f8)
def relative_motion_samples(poses: np.ndarray, positions: np.ndarray, radii: np.ndarray,
                            samples: int, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """``(points, point_radii)``: for poses 1..K-1 (``poses`` (K, >=2), ``positions`` (K, J, 2)),
    each obstacle at ``2 samples - 1`` points of its position relative to the robot, evenly spread
    from step k-1 to step k+1 (the last pose: from k-1 to k), placed about pose k; obstacles no
    point of which comes within ``reach + radii[j]`` of its pose are left out (they block no
    attitude). See :func:`fpmpc.method.stages.rotation_stage`."""
    n_k, n_j = positions.shape[0], positions.shape[1]
    m = 2 * samples - 1
    rel = np.empty((n_k, n_j, 2))
    for k in range(n_k):
        for j in range(n_j):
            rel[k, j, 0], rel[k, j, 1] = positions[k, j, 0] - poses[k, 0], positions[k, j, 1] - poses[k, 1]
    keep = np.zeros(n_j, dtype=np.bool_)
    n_keep = 0
    for j in range(n_j):
        nearest, moved = math.inf, 0.0
        for k in range(n_k):
            nearest = min(nearest, math.hypot(rel[k, j, 0], rel[k, j, 1]))
            if k > 0:
                moved = max(moved, math.hypot(rel[k, j, 0] - rel[k - 1, j, 0],
                                              rel[k, j, 1] - rel[k - 1, j, 1]))
        keep[j] = nearest - moved < reach + radii[j]
        n_keep += keep[j]
    # numpy.linspace(-1, 1, m): -1 + i * step, the last one exactly 1 (m = 1: the step itself)
    s = np.zeros(m)
    for i in range(1, m):
        s[i] = 1.0 if i == m - 1 else -1.0 + i * (2.0 / (m - 1))
    if m > 1:
        s[0] = -1.0
    points = np.empty((n_k - 1, m * n_keep, 2))
    point_radii = np.empty(m * n_keep)
    for k in range(1, n_k):
        c = 0
        for i in range(m):
            other, w = (k - 1 if s[i] < 0.0 else min(k + 1, n_k - 1)), abs(s[i])
            for j in range(n_j):
                if not keep[j]:
                    continue
                hx, hy = rel[k, j, 0], rel[k, j, 1]
                points[k - 1, c, 0] = (hx + w * (rel[other, j, 0] - hx)) + poses[k, 0]
                points[k - 1, c, 1] = (hy + w * (rel[other, j, 1] - hy)) + poses[k, 1]
                point_radii[c] = radii[j]
                c += 1
    return points, point_radii


@compiled(R1, f8, f8)
def slew_limited(reference: np.ndarray, start: float, max_step: float) -> np.ndarray:
    """``reference`` followed from ``start`` with each step moving at most ``max_step`` from the
    previous one (:func:`fpmpc.method.pmf.slew_limited_reference`)."""
    out = np.empty(reference.shape[0])
    prev = start
    for k in range(reference.shape[0]):
        prev = min(max(reference[k], prev - max_step), prev + max_step)
        out[k] = prev
    return out


@compiled(R2, R2, R2, R1, f8, f8, f8, i8)
def blocked_attitudes(poses: np.ndarray, starts: np.ndarray, ends: np.ndarray, radii: np.ndarray,
                      half_length: float, capsule_radius: float, margin: float,
                      samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(lo, hi, on)``, each ``(K, samples)``: attitude cell ``c`` of pose ``k`` (attitude
    ``c pi / samples``) is blocked when the capsule there is within ``capsule_radius + radii[w] +
    margin`` of wall segment ``w``; a blocked cell blocks ``[theta - 1.5 cell, theta + 1.5 cell]``
    (its neighbours too). Walls beyond any attitude's reach are skipped."""
    n_k, n_w = poses.shape[0], radii.shape[0]
    cell = math.pi / samples
    lo, hi = np.zeros((n_k, samples)), np.zeros((n_k, samples))
    on = np.zeros((n_k, samples), dtype=np.bool_)
    near = np.empty(n_w, dtype=np.bool_)
    for k in range(n_k):
        px, py = poses[k, 0], poses[k, 1]
        any_near = False
        for w in range(n_w):
            d = closest_on_segment(px, py, starts[w, 0], starts[w, 1], ends[w, 0], ends[w, 1])[0]
            near[w] = d <= half_length + capsule_radius + radii[w] + margin
            any_near |= near[w]
        if not any_near:
            continue
        for c in range(samples):
            theta = cell * c
            ex, ey = math.cos(theta + _HALF_PI) * half_length, math.sin(theta + _HALF_PI) * half_length
            for w in range(n_w):
                if near[w] and _segment_distance(px - ex, py - ey, px + ex, py + ey, starts[w, 0],
                                                 starts[w, 1], ends[w, 0], ends[w, 1]) <= (
                        capsule_radius + radii[w] + margin):
                    lo[k, c], hi[k, c], on[k, c] = theta - 1.5 * cell, theta + 1.5 * cell, True
                    break
    return lo, hi, on


@compiled(R2, R2, R2, f8)
def clip_to_disc(starts: np.ndarray, ends: np.ndarray, centres: np.ndarray,
                 radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The part of each segment within ``radius`` of each centre, ``(K, W, 2)`` twice; a segment
    that does not reach into the disc becomes its point nearest the centre
    (:func:`fpmpc.method.walls.clip_to_disc`)."""
    n_k, n_w = centres.shape[0], starts.shape[0]
    lo, hi = np.empty((n_k, n_w, 2)), np.empty((n_k, n_w, 2))
    for k in range(n_k):
        for w in range(n_w):
            ax, ay = starts[w, 0], starts[w, 1]
            dx, dy = ends[w, 0] - ax, ends[w, 1] - ay
            rx, ry = ax - centres[k, 0], ay - centres[k, 1]
            dd = dx * dx + dy * dy
            b = rx * dx + ry * dy
            disc = b * b - dd * (rx * rx + ry * ry - radius * radius)
            if dd > DEGENERATE_SQ and disc > 0.0:
                root = math.sqrt(disc)
                t0 = min(max((-b - root) / dd, 0.0), 1.0)
                t1 = min(max((-b + root) / dd, 0.0), 1.0)
                if t1 > t0:
                    lo[k, w, 0], lo[k, w, 1] = ax + t0 * dx, ay + t0 * dy
                    hi[k, w, 0], hi[k, w, 1] = ax + t1 * dx, ay + t1 * dy
                    continue
            _, nx, ny = closest_on_segment(centres[k, 0], centres[k, 1], ax, ay, ends[w, 0], ends[w, 1])
            lo[k, w, 0], lo[k, w, 1] = nx, ny
            hi[k, w, 0], hi[k, w, 1] = nx, ny
    return lo, hi


@helper
def _stands(vx: float, vy: float, static_speed: float) -> bool:
    """Whether an obstacle moving at ``(vx, vy)`` [m/s] counts as standing (``static_speed``)."""
    return math.hypot(vx, vy) <= static_speed


@compiled(R2, i8, f8, f8, f8)
def half_plane_rules(velocities: np.ndarray, count: int, speed: float, escape_angle: float,
                     static_speed: float) -> tuple[np.ndarray, np.ndarray]:
    """``(escape, fixed)`` of :func:`notches` for ``count`` obstacles, movers first (their
    ``velocities`` (J, 2) [m/s]) and then walls: ``escape_angle`` [rad] for a mover faster than
    ``speed``, 0 for the rest; ``fixed`` for walls and standing obstacles (:func:`_stands`)."""
    escape, fixed = np.zeros(count), np.ones(count, dtype=np.bool_)
    for j in range(velocities.shape[0]):
        vx, vy = velocities[j, 0], velocities[j, 1]
        if escape_angle > 0.0 and math.hypot(vx, vy) > speed:
            escape[j] = escape_angle
        fixed[j] = _stands(vx, vy, static_speed)
    return escape, fixed


@compiled(R1, f8, f8, R2, R2, R2, R2, R1, R2, R2, R1, f8, f8, f8, f8, f8, f8, f8, f8, f8, f8)
def slim_attitude(state: np.ndarray, goal_bearing: float, pmf_attitude: float,
                  positions: np.ndarray, starts: np.ndarray, ends: np.ndarray,
                  velocities: np.ndarray, radii: np.ndarray,
                  wall_starts: np.ndarray, wall_ends: np.ndarray, wall_radii: np.ndarray,
                  static_speed: float, lookahead: float, wall_view: float, half_length: float,
                  capsule_radius: float, margin: float, influence: float,
                  prohibit_distance: float, passage_gain: float, passage_arc_max: float) -> float:
    """The passage check of :func:`fpmpc.method.stages.rotation_stage` in one call: the slim attitude
    [rad], or nan when it does not open a passage.

    The obstacles are at ``positions`` with ``velocities`` (J, 2) now, and ``starts``, ``ends``
    (J, 2) are their models' core segments at step 0; walls are
    clipped to ``wall_view`` about the robot (:func:`clip_to_disc`). Only obstacles slower than
    ``static_speed`` and walls within the look-ahead count. The allowed arc nearest
    ``goal_bearing`` is found at both attitudes by :func:`notches` (prohibiting within
    ``prohibit_distance + lookahead``), :func:`fpmpc.model.arc_kernels.complement_rows` and
    :func:`fpmpc.model.arc_kernels.nearest_index`.
    """
    px, py, theta = state[0], state[1], state[2]
    reach = prohibit_distance + lookahead + half_length + capsule_radius  # centre distance
    use = np.empty(radii.shape[0], dtype=np.bool_)
    n = 0
    for j in range(radii.shape[0]):
        near = math.hypot(positions[j, 0] - px, positions[j, 1] - py) - radii[j] < reach
        use[j] = _stands(velocities[j, 0], velocities[j, 1], static_speed) and near
        n += use[j]
    n_w = wall_radii.shape[0]
    near_wall = False
    for w in range(n_w):
        d = closest_on_segment(px, py, wall_starts[w, 0], wall_starts[w, 1], wall_ends[w, 0],
                                wall_ends[w, 1])[0]
        near_wall = near_wall or d - wall_radii[w] < reach
    if n == 0 and not near_wall:
        return math.nan  # nothing standing close enough to prohibit a direction
    slim = unwrap(goal_bearing - _HALF_PI, theta)
    slim = slim + math.pi * np.round((theta - slim) / math.pi)
    poses = np.empty((2, 4))
    poses[:, 0], poses[:, 1], poses[:, 3] = px, py, state[3]
    poses[0, 2], poses[1, 2] = pmf_attitude, slim
    seg_s, seg_e, seg_r = np.empty((2, n + n_w, 2)), np.empty((2, n + n_w, 2)), np.empty(n + n_w)
    i = 0
    for j in range(radii.shape[0]):
        if use[j]:
            seg_s[:, i, 0], seg_s[:, i, 1] = starts[j, 0], starts[j, 1]
            seg_e[:, i, 0], seg_e[:, i, 1] = ends[j, 0], ends[j, 1]
            seg_r[i] = radii[j]
            i += 1
    if n_w:
        w_s, w_e = clip_to_disc(wall_starts, wall_ends, poses[:1, :2], wall_view)
        seg_s[:, n:], seg_e[:, n:], seg_r[n:] = w_s[0], w_e[0], wall_radii
    lo, hi, _, _, prohibits = notches(poses, seg_s, seg_e, seg_r, np.zeros(n + n_w),
                                      np.ones(n + n_w, dtype=np.bool_), half_length,
                                      capsule_radius, margin, influence,
                                      prohibit_distance + lookahead, False)
    start, length, count = complement_rows(lo, hi, prohibits)
    miss, arc = np.full(2, math.inf), np.zeros(2, dtype=np.int64)
    for k in range(2):
        arc[k] = nearest_index(start[k], length[k], count[k], goal_bearing)
        if arc[k] >= 0:
            miss[k] = distance_to(start[k, arc[k]], length[k, arc[k]], goal_bearing)
    if miss[1] + passage_gain >= miss[0]:
        return math.nan  # not nearer the goal (also when the slim attitude allows nothing)
    # a passage, not merely a slimmer way past one obstacle: the opening is narrow
    if length[1, arc[1]] > passage_arc_max:
        return math.nan
    return slim
