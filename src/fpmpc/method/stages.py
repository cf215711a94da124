"""The two stages of one control period before their QPs, each one compiled call (numba).

:class:`fpmpc.method.controller.FPMPC` runs, per period, a rotation stage and a translation stage, each
ending in a horizon QP (:mod:`fpmpc.method.qp`). Everything a stage computes before its QP is a chain of
the small kernels of :mod:`fpmpc.method.kernels` and :mod:`fpmpc.model.arc_kernels`; called one by one from
Python, the calls and the arrays passed between them cost more than the arithmetic. Here each
chain is one compiled function, which calls the same kernels in the same order and so gives the
same numbers (the tests check that against the chain of Python-level functions).

* :func:`rotation_stage` - the roll-out with last period's inputs, the rotational PMFs, the
  rotational reference (with the passage check and the reference's ramp), the free attitudes and
  the attitude bounds (12);
* :func:`translation_stage` - the roll-out with the new attitude inputs, the obstacles and the
  walls as the notches see them, then :func:`direction_stage`: the translational notches, the
  translational reference, the allowed arcs, their channel and the direction bounds (18);
* :func:`period` - both stages and both QPs (:func:`fpmpc.method.qp.solve_native`), the whole
  period of the usual case in one call; the controller takes over from Python where a QP fails.
"""

from __future__ import annotations

import math

import numpy as np
from numba import types

from fpmpc.compiled import B1, R1, R2, R3, W1, b1, compiled, f8, i8
from fpmpc.method.kernels import (
    attitude_free,
    blocked_attitudes,
    clip_to_disc,
    closest_on_segment,
    goal_bearings,
    half_plane_rules,
    notches,
    relative_motion_samples,
    rollout,
    rotation_field,
    rotational_reference,
    slew_limited,
    slim_attitude,
    translational_maximiser,
)
from fpmpc.method.qp import solve_native
from fpmpc.model.arc_kernels import (
    TWO_PI,
    chain_bounds,
    channel,
    chosen_arcs,
    complement_rows,
    consecutive_bounds,
    unwrap,
)


@compiled(R1, R1, R1, R1, R2, R2, R1, R3, R3, R2, R2, R1, R1, f8, f8, f8, f8, f8, f8, f8, f8, i8,
          i8, f8, f8, f8, f8, f8, f8, f8)
def rotation_stage(state: np.ndarray, omega_r: np.ndarray, omega_t: np.ndarray, goal: np.ndarray,
                   positions: np.ndarray, velocities: np.ndarray, radii: np.ndarray,
                   starts: np.ndarray, ends: np.ndarray, wall_starts: np.ndarray,
                   wall_ends: np.ndarray, wall_radii: np.ndarray, turn_reach: np.ndarray,
                   speed: float, step_time: float, half_length: float, capsule_radius: float,
                   margin: float, rot_influence: float, goal_grade: float, ref_step: float,
                   motion_samples: int, wall_samples: int, passage_gain: float,
                   passage_arc_max: float, passage_lookahead: float, wall_view: float,
                   static_speed: float, trans_influence: float, prohibit_distance: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """The rotation stage before its QP: ``(poses, theta_ref, bounds, passing)``.

    ``poses`` (N+1, 4) are rolled out from ``state`` with last period's ``omega_r`` and
    ``omega_t`` (N,) at ``speed``; ``theta_ref`` (N,) [rad] are the rotational references of steps
    ``1..N`` and ``bounds`` (N, 2) [rad] the attitude bounds (12); ``passing`` tells whether the
    passage check turned the reference to the slim attitude.

    The obstacles are at ``positions`` with ``velocities`` (J, 2) now, with ``radii`` (J,) [m], and
    their models' core segments are ``starts``, ``ends`` (N+1, J, 2); the walls are the capsules
    ``wall_starts``, ``wall_ends`` (W, 2), ``wall_radii`` (W,). ``turn_reach`` (N,) [rad] is how far
    the attitude can turn by each step.

    1. Rotational PMFs at poses ``1..N``: each obstacle at its position of that step, each wall at
       its point nearest the pose (:func:`fpmpc.method.kernels.rotation_field`); the reference is the
       lowest part's centre (:func:`fpmpc.method.kernels.rotational_reference`).
    2. The passage check (``passage_gain`` finite; :func:`fpmpc.method.kernels.slim_attitude`): the
       attitude that turns the robot's narrow profile into the goal direction replaces the
       reference when that brings the allowed directions at the current pose ``passage_gain``
       nearer the goal through an opening of at most ``passage_arc_max``; only walls and
       obstacles slower than ``static_speed`` within the look-ahead count.
    3. The reference ramps away from the current attitude at most ``ref_step`` per step
       (``attitude_ref_rate * Ts``; infinite: unchanged).
    4. The free attitudes of each pose. With ``motion_samples > 1``, pose k sees each obstacle at
       ``2 motion_samples - 1`` points of its position relative to the robot, spread from step k-1
       to step k+1 (:func:`fpmpc.method.kernels.relative_motion_samples`): the attitude is linear within
       a step, while the edge of the free attitudes seen from a pose moving past an obstacle is
       not, and bounds that held only at the poses could be broken between them. Walls block the
       attitudes of their own exact check on ``wall_samples`` cells of a half turn
       (:func:`fpmpc.method.kernels.blocked_attitudes`). A later pose at which every attitude touches is
       left unbounded (it was predicted with last period's inputs, and the translation
       constraints keep the robot away from it); at the first step that is imminent contact, and
       its empty bounds make the QP infeasible.
    5. The bounds: the channel of free arcs nearest the predicted attitudes
       (:func:`fpmpc.model.arc_kernels.channel`), placed on a branch the attitude can reach
       (:func:`fpmpc.model.arc_kernels.chain_bounds`).
    """
    poses = rollout(state, omega_r, omega_t, speed, step_time)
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
    bearings, distance, depth = rotation_field(later, field_at, field_radii, capsule_radius,
                                               rot_influence)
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
        bearings, distance, _ = rotation_field(later, points, bound_radii, capsule_radius,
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
    return poses, theta_ref, bounds, passing


@compiled(R2, R3, R3, R1, R1, B1, f8, f8, f8, f8, f8, R1, f8, R1, f8, i8)
def direction_stage(poses: np.ndarray, starts: np.ndarray, ends: np.ndarray, radii: np.ndarray,
                    escape: np.ndarray, fixed: np.ndarray,
                    half_length: float, capsule_radius: float, margin: float, influence: float,
                    prohibit_distance: float, goal_bearing: np.ndarray, eta: float,
                    psi_pred: np.ndarray, reach_half: float, cap: int
                    ) -> tuple[np.ndarray, ...]:
    """The translation stage at the poses ``0..N`` before its QP, in one call.

    Returns ``(lo, hi, depth, clearance, prohibits)`` of :func:`notches` (only what the controller
    reads: a lower bound for the clearance of a far obstacle, nan edges where nothing reads them);
    the references for steps
    ``1..N`` (:func:`translational_maximiser`, on the branch nearest the goal bearing and then
    nearest ``psi_pred``); the allowed arcs ``(start, length, count)`` of every pose
    (:func:`fpmpc.model.arc_kernels.complement_rows` of the prohibited notches); the bounds of
    ``psi_1..psi_N`` from the channel of allowed arcs (:func:`fpmpc.model.arc_kernels.channel`, chains of
    ``cap`` steps long enough) through :func:`fpmpc.model.arc_kernels.consecutive_bounds`, on a branch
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
    return lo, hi, depth, clearance, prohibits, ref, start, length, count, bounds, widened


@compiled(R1, R1, R1, R1, R3, R3, R2, R1, R2, R2, R1, f8, f8, f8, f8, f8, f8, f8, f8, f8, f8, i8,
          f8, f8, b1)
def translation_stage(state: np.ndarray, omega_r: np.ndarray, omega_t: np.ndarray,
                      goal: np.ndarray, starts: np.ndarray, ends: np.ndarray,
                      velocities: np.ndarray, radii: np.ndarray, wall_starts: np.ndarray,
                      wall_ends: np.ndarray, wall_radii: np.ndarray, wall_view: float,
                      speed: float, step_time: float, static_speed: float, half_length: float,
                      capsule_radius: float, margin: float, influence: float, eta: float,
                      reach_half: float, channel_enough: int, escape_angle: float,
                      prohibit_distance: float, passing: bool) -> tuple[np.ndarray, ...]:
    """The translation stage before its QP: the poses, what :func:`direction_stage` returns, and
    the QP's data.

    The poses ``0..N`` are rolled out from ``state`` with the new attitude inputs ``omega_r`` and
    last period's ``omega_t`` (N,). The obstacles' models are the core segments ``starts``,
    ``ends`` (N+1, J, 2) with ``radii`` (J,), moving at ``velocities`` (J, 2) now; the walls
    (``wall_starts``, ``wall_ends`` (W, 2), ``wall_radii``) join them, each clipped to the part
    within ``wall_view`` of the pose (:func:`fpmpc.method.kernels.clip_to_disc`). Which half-planes the
    escape rule widens by ``escape_angle`` and which are the capsule's exact ones:
    :func:`fpmpc.method.kernels.half_plane_rules`. While ``passing`` a narrow passage, chains of
    ``channel_enough`` steps count as long enough (:func:`direction_stage`). Returns ``(poses,
    lo, hi, clearance, prohibits, ref, bounds, widened, relative)``, of :func:`direction_stage`
    what the controller reads in every
    period (each array returned to Python costs about half a microsecond; the allowed arcs are the
    complement of ``lo .. hi`` where ``prohibits``, if a fallback needs them). ``relative`` (N, 3)
    holds the QP's data for ``theta_t`` (the direction of motion less the attitude
    ``theta_r,k``): the reference, the lower and the upper bound.
    """
    poses = rollout(state, omega_r, omega_t, speed, step_time)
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
    lo, hi, _, clearance, prohibits, ref, _, _, _, bounds, widened = direction_stage(
        poses, seg_s, seg_e, seg_r, escape, fixed, half_length, capsule_radius, margin, influence,
        prohibit_distance, goal_bearing, eta, psi_pred, reach_half,
        channel_enough if passing else n_k)
    relative = np.empty((n_k - 1, 3))
    for k in range(n_k - 1):
        theta_r = poses[k + 1, 2]
        relative[k, 0] = ref[k] - theta_r
        relative[k, 1], relative[k, 2] = bounds[k, 0] - theta_r, bounds[k, 1] - theta_r
    return poses, lo, hi, clearance, prohibits, ref, bounds, widened, relative


#: The fixed arguments of :func:`rotation_stage` after ``turn_reach`` ... ``prohibit_distance``.
ROTATION_SETTINGS = types.Tuple((R1, *[f8] * 8, i8, i8, *[f8] * 7))
#: The fixed arguments of :func:`translation_stage`, ``wall_view`` ... ``channel_enough``.
TRANSLATION_SETTINGS = types.Tuple((*[f8] * 10, i8))
#: A horizon QP's fixed arguments of :func:`fpmpc.method.qp.solve_native`, before and after the
#: period's own (:attr:`fpmpc.method.qp.HorizonQP.native_arguments`).
QP_HEAD = types.Tuple((i8, i8, i8, W1, types.Array(types.int32, 1, "A"), R1, W1, W1, W1, i8))
QP_TAIL = types.Tuple((f8, f8, b1, f8, f8, f8, R2))


@compiled(R1, R1, R1, R1, R2, R2, R1, R3, R3, R2, R2, R1, f8, f8, ROTATION_SETTINGS,
          TRANSLATION_SETTINGS, f8, f8, QP_HEAD, QP_TAIL, QP_HEAD, QP_TAIL)
def period(state: np.ndarray, omega_r: np.ndarray, omega_t: np.ndarray, goal: np.ndarray,
           positions: np.ndarray, velocities: np.ndarray, radii: np.ndarray, starts: np.ndarray,
           ends: np.ndarray, wall_starts: np.ndarray, wall_ends: np.ndarray,
           wall_radii: np.ndarray, last_r: float, last_t: float, rotation: tuple,
           translation: tuple, escape_angle: float, prohibit_distance: float, rot_head: tuple,
           rot_tail: tuple, trans_head: tuple, trans_tail: tuple) -> tuple:
    """One control period's two stages and their QPs, in the usual case in one call.

    :func:`rotation_stage` with the ``rotation`` settings, the rotation QP (``rot_head``,
    ``rot_tail``; from ``theta_r,0``, the last input ``last_r``), then, if it was solved,
    :func:`translation_stage` with the ``translation`` settings, the escape rule's
    ``escape_angle`` and ``prohibit_distance``, and the translation QP. Returns
    ``(rotation_out, rotation_qp, translation_out, translation_qp)``: the stages' returns (the
    translation stage's without ``relative``, and empty when the rotation QP failed) and the QPs'
    :func:`fpmpc.method.qp.solve_native` returns.
    These are the controller's first attempt at each stage; where a QP failed, it goes on from
    there (relaxation, the escape rule's second attempt, the fallbacks).
    """
    poses, theta_ref, bounds, passing = rotation_stage(
        state, omega_r, omega_t, goal, positions, velocities, radii, starts, ends, wall_starts,
        wall_ends, wall_radii, *rotation)
    rot = solve_native(*rot_head, state[2], theta_ref, bounds[:, 0], bounds[:, 1], last_r,
                             *rot_tail)
    n_j = radii.shape[0] + wall_radii.shape[0]
    if rot[0] != 0:  # not solved: the controller goes on
        trans_out = (np.empty((0, 4)), np.empty((0, n_j)), np.empty((0, n_j)),
                     np.empty((0, n_j)), np.empty((0, n_j), dtype=np.bool_), np.empty(0),
                     np.empty((0, 2)), False)
        trans = (1, np.empty(0), np.empty(0), math.nan, 0.0, math.nan, 0.0, 0, 0.0)
        return (poses, theta_ref, bounds, passing), rot, trans_out, trans
    (t_poses, lo, hi, clearance, prohibits, psi_ref, psi_bounds, widened,
     relative) = translation_stage(state, rot[1], omega_t, goal, starts, ends, velocities, radii,
                                   wall_starts, wall_ends, wall_radii, *translation, escape_angle,
                                   prohibit_distance, passing)
    trans = solve_native(*trans_head, state[3], relative[:, 0], relative[:, 1],
                               relative[:, 2], last_t, *trans_tail)
    return ((poses, theta_ref, bounds, passing), rot,
            (t_poses, lo, hi, clearance, prohibits, psi_ref, psi_bounds, widened), trans)
