"""The rotation stage: the rotational PMFs, the rotational reference and its ramp, the free
attitudes and the attitude bounds (12), compiled (numba).

Everything the rotation stage computes before its QP, per pose of the horizon (world frame, [m],
[rad]): the obstacles' bearings, distances and dips (:func:`rotational_dips`), the centre of the
lowest PMF part (:func:`rotational_reference`), the reference's slew limit (:func:`slew_limited`),
the attitudes at which the capsule touches nothing (:func:`attitude_free`), each obstacle's motion
relative to the robot between the steps (:func:`relative_motion_samples`), and the whole chain in
one call (:func:`rotation_stage`). Their Python-level faces, with the PMFs themselves, are in
:mod:`fpmpc.method.pmf`. How they are compiled: :mod:`fpmpc.compiled`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import types

from fpmpc.compiled import B2, R1, R2, R3, compiled, f8, i8
from fpmpc.method.passage import slim_attitude
from fpmpc.method.translation import goal_bearings
from fpmpc.method.walls import blocked_attitudes
from fpmpc.model.arcs import TWO_PI, chain_bounds, channel, chosen_arcs, complement_using
from fpmpc.model.geometry import blocked_halfwidth, closest_on_segment
from fpmpc.model.robot import rollout_unchecked

_HALF_PI = 0.5 * math.pi


class RotationSettings(NamedTuple):
    """The arguments of :func:`rotation_stage` that stay the same from period to period."""

    turn_reach: np.ndarray  # [rad] (N,) how far the attitude can turn by steps 1..N
    speed: float  # [m/s] v_c
    step_time: float  # [s] Ts
    half_length: float  # [m] the robot's capsule
    capsule_radius: float  # [m]
    margin: float  # [m]
    influence: float  # [m] rot_influence
    goal_grade: float  # [-] rot_goal_grade
    ref_step: float  # [rad] attitude_ref_rate * Ts (inf: no ramp)
    motion_samples: int  # [-] attitude_motion_samples
    wall_samples: int  # [-] attitude cells of a half turn for walls
    passage_gain: float  # [rad]
    passage_arc_max: float  # [rad]
    passage_lookahead: float  # [m]
    wall_view: float  # [m] wall_view_distance
    static_speed: float  # [m/s]
    trans_influence: float  # [m]
    prohibit_distance: float  # [m]

    def arguments(self) -> tuple:
        """The settings as the compiled stages take them, a plain tuple: numba types a named tuple
        argument anew on every call (microseconds), a plain one from a cached fingerprint."""
        return tuple(self)


#: numba's type of :meth:`RotationSettings.arguments`.
ROTATION_SETTINGS = types.Tuple((R1, *[f8] * 8, i8, i8, *[f8] * 7))


class RotationStage(NamedTuple):
    """What :func:`rotation_stage` computed (world frame)."""

    poses: np.ndarray  # [m, m, rad, rad] (N+1, 4) rolled out with last period's inputs
    theta_ref: np.ndarray  # [rad] (N,) rotational references of steps 1..N (ramped)
    bounds: np.ndarray  # [rad] (N, 2) attitude bounds (12) of steps 1..N
    passing: bool  # the passage check turned the reference to the slim attitude
    #: (N, 3 M + 1) the rotational PMFs' data at poses 1..N for the M obstacles (their step
    #: positions) and walls (their nearest points): bearings [rad], centre distances [m] and dip
    #: depths [-], M columns each, then the goal bearing [rad]
    #: (:meth:`fpmpc.method.pmf.RotationField.unpack`)
    field: np.ndarray


@compiled(R2, R3, R1, f8, f8)
def rotational_dips(poses: np.ndarray, positions: np.ndarray, radii: np.ndarray,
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


@compiled(R1, f8, f8)
def slew_limited(reference: np.ndarray, start: float, max_step: float) -> np.ndarray:
    """``reference`` followed from ``start`` with each step moving at most ``max_step`` from the
    previous one (``attitude_ref_rate``, docs/method.md 3.4)."""
    out = np.empty(reference.shape[0])
    prev = start
    for k in range(reference.shape[0]):
        prev = min(max(reference[k], prev - max_step), prev + max_step)
        out[k] = prev
    return out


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


@compiled(R2, R3, R1, i8, f8)
def relative_motion_samples(poses: np.ndarray, positions: np.ndarray, radii: np.ndarray,
                            samples: int, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """``(points, point_radii)``: for poses 1..K-1 (``poses`` (K, >=2), ``positions`` (K, J, 2)),
    each obstacle at ``2 samples - 1`` points of its position relative to the robot, evenly spread
    from step k-1 to step k+1 (the last pose: from k-1 to k), placed about pose k; obstacles no
    point of which comes within ``reach + radii[j]`` of its pose are left out (they block no
    attitude). See :func:`fpmpc.method.rotation.rotation_stage`."""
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


@compiled(R1, R1, R1, R1, R2, R2, R1, R3, R3, R2, R2, R1, ROTATION_SETTINGS)
def rotation_stage(state: np.ndarray, omega_r: np.ndarray, omega_t: np.ndarray, goal: np.ndarray,
                   positions: np.ndarray, velocities: np.ndarray, radii: np.ndarray,
                   starts: np.ndarray, ends: np.ndarray, wall_starts: np.ndarray,
                   wall_ends: np.ndarray, wall_radii: np.ndarray,
                   settings: tuple) -> RotationStage:
    """The rotation stage before its QP (:class:`RotationStage`), with the ``settings`` of
    :meth:`RotationSettings.arguments`.

    ``poses`` (N+1, 4) are rolled out from ``state`` with last period's ``omega_r`` and
    ``omega_t`` (N,) at ``speed``; ``theta_ref`` (N,) [rad] are the rotational references of steps
    ``1..N`` and ``bounds`` (N, 2) [rad] the attitude bounds (12); ``passing`` tells whether the
    passage check turned the reference to the slim attitude; ``field`` is the rotational PMFs'
    data of step 1..N, the obstacles and then the walls.

    The obstacles are at ``positions`` with ``velocities`` (J, 2) now, with ``radii`` (J,) [m], and
    their models' core segments are ``starts``, ``ends`` (N+1, J, 2); the walls are the capsules
    ``wall_starts``, ``wall_ends`` (W, 2), ``wall_radii`` (W,). ``turn_reach`` (N,) [rad] is how far
    the attitude can turn by each step.

    1. Rotational PMFs at poses ``1..N``: each obstacle at its position of that step, each wall at
       its point nearest the pose (:func:`rotational_dips`); the reference is the
       lowest part's centre (:func:`rotational_reference`).
    2. The passage check (``passage_gain`` finite; :func:`fpmpc.method.passage.slim_attitude`): the
       attitude that turns the robot's narrow profile into the goal direction replaces the
       reference when that brings the allowed directions at the current pose ``passage_gain``
       nearer the goal through an opening of at most ``passage_arc_max``; only walls and
       obstacles slower than ``static_speed`` within the look-ahead count.
    3. The reference ramps away from the current attitude at most ``ref_step`` per step
       (``attitude_ref_rate * Ts``; infinite: unchanged).
    4. The free attitudes of each pose. With ``motion_samples > 1``, pose k sees each obstacle at
       ``2 motion_samples - 1`` points of its position relative to the robot, spread from step k-1
       to step k+1 (:func:`relative_motion_samples`): the attitude is linear within
       a step, while the edge of the free attitudes seen from a pose moving past an obstacle is
       not, and bounds that held only at the poses could be broken between them. Walls block the
       attitudes of their own exact check on ``wall_samples`` cells of a half turn
       (:func:`fpmpc.method.walls.blocked_attitudes`). A later pose at which every attitude touches is
       left unbounded (it was predicted with last period's inputs, and the translation
       constraints keep the robot away from it); at the first step that is imminent contact, and
       its empty bounds make the QP infeasible.
    5. The bounds: the channel of free arcs nearest the predicted attitudes
       (:func:`fpmpc.model.arcs.channel`), placed on a branch the attitude can reach
       (:func:`fpmpc.model.arcs.chain_bounds`).
    """
    s = RotationSettings(*settings)
    turn_reach, speed, step_time = s.turn_reach, s.speed, s.step_time
    half_length, capsule_radius = s.half_length, s.capsule_radius
    margin, rot_influence, goal_grade = s.margin, s.influence, s.goal_grade
    ref_step, motion_samples, wall_samples = s.ref_step, s.motion_samples, s.wall_samples
    passage_gain, passage_arc_max = s.passage_gain, s.passage_arc_max
    passage_lookahead, wall_view, static_speed = s.passage_lookahead, s.wall_view, s.static_speed
    trans_influence, prohibit_distance = s.trans_influence, s.prohibit_distance
    poses = rollout_unchecked(state, omega_r, omega_t, speed, step_time)
    n, n_j, n_w = omega_r.shape[0], radii.shape[0], wall_radii.shape[0]
    later = poses[1:]
    goal_bearing = goal_bearings(poses, goal, speed * step_time)
    field_at = np.empty((n, n_j + n_w, 2))
    field_radii = np.empty(n_j + n_w)
    field_at[:, :n_j] = starts[1:]
    field_radii[:n_j] = radii
    field_radii[n_j:] = wall_radii
    for k in range(n):
        for w in range(n_w):
            _, field_at[k, n_j + w, 0], field_at[k, n_j + w, 1] = closest_on_segment(
                later[k, 0], later[k, 1], wall_starts[w, 0], wall_starts[w, 1], wall_ends[w, 0],
                wall_ends[w, 1])
    bearings, distance, depth = rotational_dips(later, field_at, field_radii, capsule_radius,
                                               rot_influence)
    m = n_j + n_w
    field = np.empty((n, 3 * m + 1))  # what the rotational PMFs of this period saw
    for k in range(n):
        for j in range(m):
            field[k, j], field[k, m + j], field[k, 2 * m + j] = (bearings[k, j], distance[k, j],
                                                                 depth[k, j])
        field[k, 3 * m] = goal_bearing[k + 1]
    theta_pred = later[:, 2]
    theta_ref = rotational_reference(bearings, depth, goal_bearing[1:], goal_grade, theta_pred)
    passing = False
    if passage_gain < math.inf and n_j + n_w > 0:
        slim = slim_attitude(state, goal_bearing[0], theta_ref[0], positions, starts[0], ends[0],
                             velocities, radii, wall_starts, wall_ends, wall_radii, static_speed,
                             passage_lookahead, wall_view, half_length, capsule_radius, margin,
                             trans_influence, prohibit_distance, passage_gain, passage_arc_max)
        if not math.isnan(slim):
            passing = True
            for k in range(n):
                theta_ref[k] = slim + math.pi * np.round((theta_pred[k] - slim) / math.pi)
    if ref_step < math.inf:
        theta_ref = slew_limited(theta_ref, state[2], ref_step)
    if n_w:
        extra_lo, extra_hi, extra_on = blocked_attitudes(later, wall_starts, wall_ends, wall_radii,
                                                         half_length, capsule_radius, margin,
                                                         wall_samples)
    else:
        extra_lo, extra_hi = np.zeros((0, 0)), np.zeros((0, 0))
        extra_on = np.zeros((0, 0), dtype=np.bool_)
    if motion_samples > 1 and n_j:
        reach = half_length + capsule_radius + margin
        points, bound_radii = relative_motion_samples(poses, starts, radii, motion_samples, reach)
        bearings, distance, _ = rotational_dips(later, points, bound_radii, capsule_radius,
                                               rot_influence)
    else:
        bearings, distance, bound_radii = bearings[:, :n_j], distance[:, :n_j], radii
    free_reach = np.empty(bound_radii.shape[0])
    for j in range(bound_radii.shape[0]):
        free_reach[j] = capsule_radius + bound_radii[j] + margin
    start, length, count = attitude_free(bearings, distance, free_reach, half_length, extra_lo,
                                         extra_hi, extra_on)
    for k in range(1, n):
        if count[k] == 0:
            start[k, 0], length[k, 0], count[k] = -math.pi, TWO_PI, 1
    chosen = channel(start, length, count, theta_pred, 0.0, -1.0, n)
    s, ln = chosen_arcs(start, length, chosen)
    reach_lo, reach_hi = np.empty(n), np.empty(n)
    for k in range(n):
        reach_lo[k], reach_hi[k] = state[2] - turn_reach[k], state[2] + turn_reach[k]
    bounds = chain_bounds(s, ln, theta_pred, reach_lo, reach_hi)
    return RotationStage(poses, theta_ref, bounds, passing, field)
