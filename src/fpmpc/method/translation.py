"""The translation stage: translational notches, the translational reference, the allowed
directions and their bounds (18), compiled (numba).

Everything the translation stage computes before its QP, per pose of the horizon (world frame,
[m], [rad]): the notches of the obstacles and walls (:func:`notches`, the exact segment-segment
distance and the tangent view of a hull of circles), the reference that maximises the integrated
translational PMF (:func:`translational_maximiser`), which half-planes the escape rule widens
and which are the capsule's exact ones (:func:`half_plane_rules`), the goal's bearing from each
pose (:func:`goal_bearings`), and the whole chain in one call each (:func:`direction_stage`,
:func:`translation_stage`). Their Python-level faces, with the PMFs themselves, are in
:mod:`fpmpc.method.pmf`. How they are compiled: :mod:`fpmpc.compiled`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import types

from fpmpc.compiled import B1, R1, R2, R3, b1, compiled, f8, helper, i8
from fpmpc.method.walls import clip_to_disc
from fpmpc.model.arcs import TWO_PI, channel, chosen_arcs, complement_rows, consecutive_bounds, unwrap
from fpmpc.model.geometry import (
    DEGENERATE_SQ,
    ON_CORE,
    TINY,
    closest_on_segment,
    closest_pair,
    segment_distance,
)
from fpmpc.model.robot import rollout_unchecked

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


class TranslationSettings(NamedTuple):
    """The arguments of :func:`translation_stage` that stay the same from period to period."""

    wall_view: float  # [m] wall_view_distance
    speed: float  # [m/s] v_c
    step_time: float  # [s] Ts
    static_speed: float  # [m/s]
    half_length: float  # [m] the robot's capsule
    capsule_radius: float  # [m]
    margin: float  # [m]
    influence: float  # [m] trans_influence
    eta: float  # [-] trans_goal_opposite
    reach_half: float  # [rad] Ts omega_t_max
    channel_enough: int  # [-] chain length that counts as long enough while passing

    def arguments(self) -> tuple:
        """The settings as the compiled stages take them, a plain tuple: numba types a named tuple
        argument anew on every call (microseconds), a plain one from a cached fingerprint."""
        return tuple(self)


#: numba's type of :meth:`TranslationSettings.arguments`.
TRANSLATION_SETTINGS = types.Tuple((*[f8] * 10, i8))


class DirectionStage(NamedTuple):
    """What :func:`direction_stage` computed at the poses ``0..N`` (world directions)."""

    lo: np.ndarray  # [rad] (N+1, M) notch edges, nan where nothing reads them
    hi: np.ndarray  # [rad] (N+1, M)
    depth: np.ndarray  # [-] (N+1, M) notch depths
    clearance: np.ndarray  # [m] (N+1, M) exact, or a lower bound for a far obstacle
    prohibits: np.ndarray  # (N+1, M) whether the notch is a prohibited range
    ref: np.ndarray  # [rad] (N,) translational references of steps 1..N
    start: np.ndarray  # [rad] (N+1, >=1) the allowed arcs of every pose: starts
    length: np.ndarray  # [rad] (N+1, >=1) their lengths
    count: np.ndarray  # (N+1,) how many
    bounds: np.ndarray  # [rad] (N, 2) direction bounds (18) of psi_1..psi_N
    widened: bool  # the escape rule widened a notch


class TranslationStage(NamedTuple):
    """What :func:`translation_stage` computed (world frame)."""

    poses: np.ndarray  # [m, m, rad, rad] (N+1, 4) rolled out with the new attitude inputs
    lo: np.ndarray  # [rad] (N+1, M) notch edges of the M obstacles and walls
    hi: np.ndarray  # [rad] (N+1, M)
    depth: np.ndarray  # [-] (N+1, M) notch depths
    clearance: np.ndarray  # [m] (N+1, M)
    prohibits: np.ndarray  # (N+1, M)
    psi_ref: np.ndarray  # [rad] (N,) translational references of steps 1..N
    psi_bounds: np.ndarray  # [rad] (N, 2) direction bounds (18)
    widened: bool  # the escape rule widened a notch
    #: [rad] (N, 3) the QP's data for theta_t (the direction of motion less theta_r,k): the
    #: reference, the lower and the upper bound
    relative: np.ndarray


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
            _, ax, ay, bx, by = closest_pair(px - ex, py - ey, px + ex, py + ey, sx, sy, tx, ty)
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
        delta = (math.atan2(ry, rx) - ref + math.pi) % TWO_PI - math.pi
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
            c = segment_distance(px - ex[k], py - ey[k], px + ex[k], py + ey[k], sx, sy, tx, ty)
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
            value = 1.0 - (1.0 - eta) * abs((psi - g + math.pi) % TWO_PI - math.pi) / math.pi
            for a in range(n_a):
                j = active[a]
                if (psi - lo[k, j]) % TWO_PI <= hi[k, j] - lo[k, j]:
                    value = min(value, 1.0 - depth[k, j])
            if value > best_value:
                best, best_value = psi, value
        out[k] = best
    return out


@helper
def stands(vx: float, vy: float, static_speed: float) -> bool:
    """Whether an obstacle moving at ``(vx, vy)`` [m/s] counts as standing (``static_speed``)."""
    return math.hypot(vx, vy) <= static_speed


@compiled(R2, i8, f8, f8, f8)
def half_plane_rules(velocities: np.ndarray, count: int, speed: float, escape_angle: float,
                     static_speed: float) -> tuple[np.ndarray, np.ndarray]:
    """``(escape, fixed)`` of :func:`notches` for ``count`` obstacles, movers first (their
    ``velocities`` (J, 2) [m/s]) and then walls: ``escape_angle`` [rad] for a mover faster than
    ``speed``, 0 for the rest; ``fixed`` for walls and standing obstacles (:func:`stands`)."""
    escape, fixed = np.zeros(count), np.ones(count, dtype=np.bool_)
    for j in range(velocities.shape[0]):
        vx, vy = velocities[j, 0], velocities[j, 1]
        if escape_angle > 0.0 and math.hypot(vx, vy) > speed:
            escape[j] = escape_angle
        fixed[j] = stands(vx, vy, static_speed)
    return escape, fixed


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


@compiled(R2, R3, R3, R1, R1, B1, f8, f8, f8, f8, f8, R1, f8, R1, f8, i8)
def direction_stage(poses: np.ndarray, starts: np.ndarray, ends: np.ndarray, radii: np.ndarray,
                    escape: np.ndarray, fixed: np.ndarray,
                    half_length: float, capsule_radius: float, margin: float, influence: float,
                    prohibit_distance: float, goal_bearing: np.ndarray, eta: float,
                    psi_pred: np.ndarray, reach_half: float, cap: int) -> DirectionStage:
    """The translation stage at the poses ``0..N`` before its QP, in one call.

    Returns a :class:`DirectionStage`: ``lo, hi, depth, clearance, prohibits`` of :func:`notches`
    (only what the controller reads: a lower bound for the clearance of a far obstacle, nan edges
    where nothing reads them); the references for steps ``1..N`` (:func:`translational_maximiser`,
    on the branch nearest the goal bearing and then nearest ``psi_pred``); the allowed arcs
    ``(start, length, count)`` of every pose (:func:`fpmpc.model.arcs.complement_rows` of the
    prohibited notches); the bounds of
    ``psi_1..psi_N`` from the channel of allowed arcs (:func:`fpmpc.model.arcs.channel`, chains of
    ``cap`` steps long enough) through :func:`fpmpc.model.arcs.consecutive_bounds`, on a branch
    that ``psi_k`` can reach; and whether ``escape`` widened any notch. ``psi_k = theta_r,k +
    theta_t,k`` can reach ``theta_r,k + theta_t,0 +- k reach_half`` (``reach_half`` is ``Ts
    omega_t_max``; step 0 of the channel must hold a direction within that of ``psi_1``'s
    centre). The same functions, called one after the other from Python, give the same numbers.
    """
    lo, hi, depth, clearance, prohibits = notches(poses, starts, ends, radii, escape, fixed,
                                                  half_length, capsule_radius, margin, influence,
                                                  prohibit_distance, False)
    psi = translational_maximiser(goal_bearing[1:], lo[1:], hi[1:], depth[1:], eta)
    ref = np.empty(psi.shape[0])
    for k in range(psi.shape[0]):
        ref[k] = unwrap(unwrap(psi[k], goal_bearing[k + 1]), psi_pred[k + 1])
    start, length, count = complement_rows(lo, hi, prohibits)
    chosen = channel(start, length, count, goal_bearing, poses[1, 2] + poses[0, 3], reach_half,
                     cap)
    s, ln = chosen_arcs(start, length, chosen)
    n = poses.shape[0] - 1
    reach_lo, reach_hi = np.empty(n), np.empty(n)
    for k in range(n):
        centre = poses[k + 1, 2] + poses[0, 3]
        reach_lo[k], reach_hi[k] = centre - (k + 1) * reach_half, centre + (k + 1) * reach_half
    bounds = consecutive_bounds(s, ln, goal_bearing, psi_pred[1:], reach_lo, reach_hi)
    widened = False
    for j in range(escape.shape[0]):
        if escape[j] > 0.0:
            for k in range(clearance.shape[0]):
                widened = widened or clearance[k, j] < margin
    return DirectionStage(lo, hi, depth, clearance, prohibits, ref, start, length, count, bounds,
                          widened)


@compiled(R1, R1, R1, R1, R3, R3, R2, R1, R2, R2, R1, TRANSLATION_SETTINGS, f8, f8, b1)
def translation_stage(state: np.ndarray, omega_r: np.ndarray, omega_t: np.ndarray,
                      goal: np.ndarray, starts: np.ndarray, ends: np.ndarray,
                      velocities: np.ndarray, radii: np.ndarray, wall_starts: np.ndarray,
                      wall_ends: np.ndarray, wall_radii: np.ndarray, settings: tuple,
                      escape_angle: float, prohibit_distance: float,
                      passing: bool) -> TranslationStage:
    """The translation stage before its QP: the poses, what :func:`direction_stage` returns, and
    the QP's data.

    The poses ``0..N`` are rolled out from ``state`` with the new attitude inputs ``omega_r`` and
    last period's ``omega_t`` (N,). The obstacles' models are the core segments ``starts``,
    ``ends`` (N+1, J, 2) with ``radii`` (J,), moving at ``velocities`` (J, 2) now; the walls
    (``wall_starts``, ``wall_ends`` (W, 2), ``wall_radii``) join them, each clipped to the part
    within ``wall_view`` of the pose (:func:`fpmpc.method.walls.clip_to_disc`); the fixed
    ``settings`` are :meth:`TranslationSettings.arguments`. Which half-planes the escape rule widens by
    ``escape_angle`` and which are the capsule's exact ones: :func:`half_plane_rules`. While
    ``passing`` a narrow passage, chains of ``channel_enough`` steps count as long enough
    (:func:`direction_stage`). Returns a :class:`TranslationStage`: of :func:`direction_stage`
    what the controller reads in every period (each array returned to Python costs about half a
    microsecond; the allowed arcs are the complement of ``lo .. hi`` where ``prohibits``, if a
    fallback needs them), and ``relative``.
    """
    s = TranslationSettings(*settings)
    wall_view, speed, step_time = s.wall_view, s.speed, s.step_time
    static_speed, half_length = s.static_speed, s.half_length
    capsule_radius, margin, influence = s.capsule_radius, s.margin, s.influence
    eta, reach_half, channel_enough = s.eta, s.reach_half, s.channel_enough
    poses = rollout_unchecked(state, omega_r, omega_t, speed, step_time)
    n_k, n_j, n_w = poses.shape[0], radii.shape[0], wall_radii.shape[0]
    seg_s, seg_e = np.empty((n_k, n_j + n_w, 2)), np.empty((n_k, n_j + n_w, 2))
    seg_r = np.empty(n_j + n_w)
    seg_s[:, :n_j], seg_e[:, :n_j], seg_r[:n_j] = starts, ends, radii
    if n_w:
        w_s, w_e = clip_to_disc(wall_starts, wall_ends, poses[:, :2], wall_view)
        seg_s[:, n_j:], seg_e[:, n_j:], seg_r[n_j:] = w_s, w_e, wall_radii
    escape, fixed = half_plane_rules(velocities, n_j + n_w, speed, escape_angle, static_speed)
    goal_bearing = goal_bearings(poses, goal, speed * step_time)
    psi_pred = np.empty(n_k)
    for k in range(n_k):
        psi_pred[k] = poses[k, 2] + poses[k, 3]
    d = direction_stage(poses, seg_s, seg_e, seg_r, escape, fixed, half_length, capsule_radius,
                        margin, influence, prohibit_distance, goal_bearing, eta, psi_pred,
                        reach_half, channel_enough if passing else n_k)
    relative = np.empty((n_k - 1, 3))
    for k in range(n_k - 1):
        theta_r = poses[k + 1, 2]
        relative[k, 0] = d.ref[k] - theta_r
        relative[k, 1], relative[k, 2] = d.bounds[k, 0] - theta_r, d.bounds[k, 1] - theta_r
    return TranslationStage(poses, d.lo, d.hi, d.depth, d.clearance, d.prohibits, d.ref, d.bounds,
                            d.widened, relative)
