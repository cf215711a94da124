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
from typing import NamedTuple

import numpy as np
from numba import types

from fpmpc.compiled import R1, R2, R3, W1, b1, compiled, f8, i8
from fpmpc.method.qp import solve_native
from fpmpc.method.rotation import ROTATION_SETTINGS, RotationSettings, rotation_stage
from fpmpc.method.translation import TRANSLATION_SETTINGS, TranslationSettings, translation_stage
from fpmpc.model.robot import rollout_unchecked

#: A horizon QP's fixed arguments of :func:`fpmpc.method.qp.solve_native`, before and after the
#: period's own (:attr:`fpmpc.method.qp.HorizonQP.native_arguments`).
QP_HEAD = types.Tuple((i8, i8, i8, W1, types.Array(types.int32, 1, "A"), R1, W1, W1, W1, i8))
QP_TAIL = types.Tuple((f8, f8, b1, f8, f8, f8, R2))


class PeriodSettings(NamedTuple):
    """The arguments of :func:`period` that stay the same from period to period, built once by
    the controller."""

    rotation: RotationSettings
    translation: TranslationSettings
    escape_angle: float  # [rad] the escape rule's widening of the first translation attempt
    prohibit_distance: float  # [m]
    rotation_head: tuple  # the rotation QP's fixed arguments (HorizonQP.native_arguments)
    rotation_tail: tuple
    translation_head: tuple  # the translation QP's
    translation_tail: tuple

    def arguments(self) -> tuple:
        """The settings as :func:`period` takes them, plain tuples throughout: numba types a
        named tuple argument anew on every call (microseconds), a plain one from a cached
        fingerprint."""
        return (self.rotation.arguments(), self.translation.arguments(), *self[2:])


#: numba's type of :meth:`PeriodSettings.arguments`.
PERIOD_SETTINGS = types.Tuple((ROTATION_SETTINGS, TRANSLATION_SETTINGS, f8, f8, QP_HEAD, QP_TAIL,
                               QP_HEAD, QP_TAIL))


class Period(NamedTuple):
    """What :func:`period` computed, the controller's first attempt at each stage: what the
    controller reads every period, flat (each record and array returned to Python costs about
    half a microsecond)."""

    #: [m, m, rad, rad] (N+1, 4) the poses predicted with both QPs' inputs when both were solved,
    #: else those of the stage whose QP failed
    poses: np.ndarray
    theta_ref: np.ndarray  # [rad] (N,) of :class:`fpmpc.method.rotation.RotationStage`
    theta_bounds: np.ndarray  # [rad] (N, 2) its bounds
    passing: bool
    rotation_field: np.ndarray  # (N, 3 M + 1) its field
    rotation_qp: tuple  # what fpmpc.method.qp.solve_native returned for the rotation QP
    #: of :class:`fpmpc.method.translation.TranslationStage`, with no poses when the rotation QP
    #: failed
    lo: np.ndarray
    hi: np.ndarray
    depth: np.ndarray
    clearance: np.ndarray
    prohibits: np.ndarray
    psi_ref: np.ndarray
    psi_bounds: np.ndarray
    widened: bool
    translation_qp: tuple  # the translation QP's (not solved when the rotation QP failed)


@compiled(R1, R1, R1, R1, R2, R2, R1, R3, R3, R2, R2, R1, f8, f8, PERIOD_SETTINGS)
def period(state: np.ndarray, omega_r: np.ndarray, omega_t: np.ndarray, goal: np.ndarray,
           positions: np.ndarray, velocities: np.ndarray, radii: np.ndarray, starts: np.ndarray,
           ends: np.ndarray, wall_starts: np.ndarray, wall_ends: np.ndarray,
           wall_radii: np.ndarray, last_r: float, last_t: float,
           settings: tuple) -> Period:
    """One control period's two stages and their QPs, in the usual case in one call.

    ``settings`` are :meth:`PeriodSettings.arguments`.
    :func:`fpmpc.method.rotation.rotation_stage` with ``settings.rotation``, the rotation QP
    (``settings.rotation_head`` and ``rotation_tail``; from ``theta_r,0``, the last input
    ``last_r``), then, if it was solved, :func:`fpmpc.method.translation.translation_stage` with
    ``settings.translation``, the escape rule's ``escape_angle`` and ``prohibit_distance``, the
    translation QP (from ``theta_t,0``, the last input ``last_t``) and, if that was solved too,
    the roll-out with both QPs' inputs. Returns a :class:`Period`.

    These are the controller's first attempt at each stage; where a QP failed, it goes on from
    there (relaxation, the escape rule's second attempt, the fallbacks).
    """
    settings = PeriodSettings(*settings)
    rot_stage = rotation_stage(state, omega_r, omega_t, goal, positions, velocities, radii,
                               starts, ends, wall_starts, wall_ends, wall_radii,
                               settings.rotation)
    rot = solve_native(*settings.rotation_head, state[2], rot_stage.theta_ref,
                       rot_stage.bounds[:, 0], rot_stage.bounds[:, 1], last_r,
                       *settings.rotation_tail)
    n_j = radii.shape[0] + wall_radii.shape[0]
    if rot[0] != 0:  # not solved: the controller goes on
        empty = np.empty((0, n_j))
        trans = (1, np.empty(0), np.empty(0), math.nan, 0.0, math.nan, 0.0, 0, 0.0)
        return Period(rot_stage.poses, rot_stage.theta_ref, rot_stage.bounds, rot_stage.passing,
                      rot_stage.field, rot, empty, empty, empty, empty,
                      np.empty((0, n_j), dtype=np.bool_), np.empty(0), np.empty((0, 2)), False,
                      trans)
    trans_stage = translation_stage(state, rot[1], omega_t, goal, starts, ends, velocities, radii,
                                    wall_starts, wall_ends, wall_radii, settings.translation,
                                    settings.escape_angle, settings.prohibit_distance,
                                    rot_stage.passing)
    relative = trans_stage.relative
    trans = solve_native(*settings.translation_head, state[3], relative[:, 0], relative[:, 1],
                         relative[:, 2], last_t, *settings.translation_tail)
    poses = trans_stage.poses
    if trans[0] == 0:
        rs = RotationSettings(*settings.rotation)
        poses = rollout_unchecked(state, rot[1], trans[1], rs.speed, rs.step_time)
    t = trans_stage
    return Period(poses, rot_stage.theta_ref, rot_stage.bounds, rot_stage.passing, rot_stage.field,
                  rot, t.lo, t.hi, t.depth, t.clearance, t.prohibits, t.psi_ref, t.psi_bounds,
                  t.widened, trans)
