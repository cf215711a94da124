"""One control period's two stages and both horizon QPs in one compiled call (numba).

:class:`fpmpc.method.controller.FPMPC` runs, per period, a rotation stage
(:func:`fpmpc.method.rotation.rotation_stage`) and a translation stage
(:func:`fpmpc.method.translation.translation_stage`), each ending in a horizon QP
(:func:`fpmpc.method.qp.solve_native`). Called one by one from Python, the calls and the arrays
passed between them cost more than the arithmetic; :func:`period` makes the usual case one call,
and the controller takes over from Python where a QP fails.
"""

from __future__ import annotations

import math

import numpy as np
from numba import types

from fpmpc.compiled import R1, R2, R3, W1, b1, compiled, f8, i8
from fpmpc.method.qp import solve_native
from fpmpc.method.rotation import rotation_stage
from fpmpc.method.translation import translation_stage

#: The fixed arguments of :func:`fpmpc.method.rotation.rotation_stage`, ``turn_reach`` ...
#: ``prohibit_distance``.
ROTATION_SETTINGS = types.Tuple((R1, *[f8] * 8, i8, i8, *[f8] * 7))
#: The fixed arguments of :func:`fpmpc.method.translation.translation_stage`, ``wall_view`` ...
#: ``channel_enough``.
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

    :func:`fpmpc.method.rotation.rotation_stage` with the ``rotation`` settings, the rotation QP
    (``rot_head``, ``rot_tail``; from ``theta_r,0``, the last input ``last_r``), then, if it was
    solved, :func:`fpmpc.method.translation.translation_stage` with the ``translation`` settings,
    the escape rule's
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
