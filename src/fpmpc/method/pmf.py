"""Potential membership functions (PMFs) of the fuzzy potential method, section III-A and IV.

Everything here is a pure function of arrays over ``K`` predictive poses and ``J`` obstacles. The
obstacle at each pose is a capsule ``[start, end]`` of radius ``rho`` (see :mod:`fpmpc.model.obstacles`).

Translation (Fig. 3, *higher is better*), over the world direction of motion ``psi``:

* goal PMF: 1 at the goal bearing, ``eta`` opposite it, linear in the angle between;
* obstacle PMF: a flat-bottomed notch over the directions whose rays from the pose meet the obstacle
  grown by the robot's capsule (exact tangents), of depth 0 at ``trans_influence`` clearance rising
  linearly to 1 at ``margin``;
* integration: pointwise minimum; the reference is its maximiser; obstacles nearer than
  ``prohibit_distance`` prohibit their notch, and the allowed arc nearest the goal is the constraint.

Rotation (Fig. 2, *lower is better*), over the attitude ``theta_r``. The rectangle and its capsule
are symmetric under a half-turn, so the rotational PMFs are functions of the attitude modulo ``pi``:

* goal PMF: ``rot_goal_grade`` when facing the goal, 1 at right angles, linear between;
* obstacle PMF: a dip at the obstacle's bearing of depth 0 at ``rot_influence`` surface distance
  rising linearly to 1 when the capsule's round end would touch it;
* integration: pointwise minimum; the reference is its minimiser, which is simply the centre of the
  deepest of the individual minima. Attitude bounds are the ends of the free arc of attitudes (the
  capsule touching no grown obstacle) that holds the predicted attitude.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import overload

import numpy as np
from numpy.typing import NDArray

from fpmpc.method.rotation import attitude_free, rotational_dips
from fpmpc.method.translation import half_plane_rules, notches, translational_maximiser
from fpmpc.model.angles import TWO_PI, Arc, ArcTable, unwrap_near
from fpmpc.model.arcs import complement_rows

F = NDArray[np.float64]

@dataclass(frozen=True, slots=True)
class Notches:
    """Translational obstacle notches at K poses for J obstacles."""

    lo: F  # [rad] (K, J) counter-clockwise start of the notch, unwrapped
    hi: F  # [rad] (K, J) end of the notch, hi > lo
    depth: F  # [-] (K, J) depth of the notch in [0, 1]
    clearance: F  # [m] (K, J) capsule-to-obstacle-model clearance
    prohibits: NDArray[np.bool_]  # (K, J) whether this notch is a prohibited range

    def select(self, poses: slice | NDArray = slice(None), obstacles: slice | NDArray = slice(None)
               ) -> Notches:
        """The notches of some poses and obstacles."""
        return Notches(self.lo[poses][:, obstacles], self.hi[poses][:, obstacles],
                       self.depth[poses][:, obstacles], self.clearance[poses][:, obstacles],
                       self.prohibits[poses][:, obstacles])


def translational_notches(
    poses: F,
    starts: F,
    ends: F,
    radii: F,
    half_length: float,
    capsule_radius: float,
    margin: float,
    influence: float,
    prohibit_distance: float,
    escape: F | None = None,
    fixed: NDArray[np.bool_] | None = None,
) -> Notches:
    """Obstacle notches of the translational PMF at each pose (``poses`` (K, >=3), obstacles (K, J)).

    The clearance is the exact distance between the robot's capsule and the obstacle's capsule.
    The notch is the arc of directions under which the obstacle, grown by the robot's capsule at
    the pose's attitude and by ``margin``, is seen from the pose
    (a hull of four circles seen through exact tangents).
    Within the margin of the grown obstacle no tangent cone exists: the notch is then the
    half-plane of directions towards the obstacle's segment: for a wall or a standing obstacle
    (``fixed`` (J,), none by default; :func:`standing`), the directions in which the capsule gets
    closer to it, across the normal between their closest points; for a mover, the directions from
    the robot's centre towards the segment's nearest point. ``escape`` [rad] (J,), zero by
    default, widens that half-plane by as much on each side, so that only directions leading out at
    least that steeply remain. Compiled in
    :func:`fpmpc.method.translation.notches`.
    """
    poses = np.asarray(poses, dtype=float)
    starts, ends = np.asarray(starts, dtype=float), np.asarray(ends, dtype=float)
    if starts.shape[0] != poses.shape[0] or starts.shape != ends.shape:
        shape = (poses.shape[0], *np.broadcast_shapes(starts.shape[1:], ends.shape[1:]))
        starts, ends = np.broadcast_to(starts, shape), np.broadcast_to(ends, shape)
    radii = np.asarray(radii, dtype=float)
    widen = np.zeros(radii.shape) if escape is None else np.asarray(escape, dtype=float)
    if fixed is None:
        fixed = np.zeros(radii.shape, dtype=bool)
    lo, hi, depth, clearance, prohibits = notches(
        poses, starts, ends, radii, widen, np.asarray(fixed, dtype=bool), float(half_length),
        float(capsule_radius),
        float(margin), float(influence), float(prohibit_distance), True)
    return Notches(lo, hi, depth, clearance, prohibits)


def standing(velocities: F, static_speed: float) -> NDArray[np.bool_]:
    """Which obstacles stand (no faster than ``static_speed`` [m/s]): for them the half-plane within
    the margin is across the capsule's closest-point normal (:func:`translational_notches`;
    :func:`fpmpc.method.translation.half_plane_rules`)."""
    v = np.ascontiguousarray(velocities, dtype=float).reshape(-1, 2)
    return half_plane_rules(v, v.shape[0], math.inf, 0.0, float(static_speed))[1]


def translational_goal_pmf(psi: F, goal_bearing: F, eta: float) -> F:
    """Translational goal PMF: 1 at ``goal_bearing``, ``eta`` opposite, linear in the angle."""
    d = np.abs((psi - goal_bearing + math.pi) % TWO_PI - math.pi)
    return 1.0 - (1.0 - eta) * d / math.pi


def translational_pmf(psi: F, goal_bearing: F, notches: Notches, eta: float) -> F:
    """Integrated translational PMF at directions ``psi`` (K, C) for the K poses."""
    g = translational_goal_pmf(psi, goal_bearing[:, None], eta)
    if notches.lo.shape[1] == 0:
        return g
    rel = (psi[:, :, None] - notches.lo[:, None, :]) % TWO_PI
    inside = rel <= (notches.hi - notches.lo)[:, None, :]
    obst = np.min(np.where(inside, 1.0 - notches.depth[:, None, :], 1.0), axis=-1)
    return np.minimum(g, obst)


def translational_reference(goal_bearing: F, notches: Notches, eta: float) -> F:
    """Maximiser of the integrated translational PMF at each pose [rad], near the goal bearing.

    The obstacle part is piecewise constant between notch edges and the goal part falls off
    linearly from the goal bearing, so the maximum is at the goal bearing or at a notch edge (taken
    from either side); these candidates are evaluated exactly. Ties go to the goal bearing.
    Obstacles whose notch has no depth at any pose leave the PMF unchanged and are skipped.
    Compiled in :func:`fpmpc.method.translation.translational_maximiser`.
    """
    goal_bearing = np.asarray(goal_bearing, dtype=float)
    psi = translational_maximiser(goal_bearing, notches.lo, notches.hi, notches.depth, float(eta))
    return unwrap_near(psi, goal_bearing)


class ProhibitedRanges(Sequence[list[tuple[float, float]]]):
    """Prohibited ranges ``(lo, hi)`` [rad] at every pose, a sequence over the poses.

    Kept as the notch arrays and turned into lists of pairs only when read: the controller makes
    one per control period for its diagnostics, and most periods' diagnostics are never read.
    """

    __slots__ = ("_hi", "_lo", "_on")

    def __init__(self, lo: F, hi: F, prohibits: NDArray[np.bool_]) -> None:
        """The ranges ``lo[k, j] .. hi[k, j]`` [rad] where ``prohibits[k, j]``, (K, J) arrays."""
        self._lo, self._hi, self._on = lo, hi, prohibits

    def __len__(self) -> int:
        return self._lo.shape[0]

    @overload
    def __getitem__(self, k: int) -> list[tuple[float, float]]: ...

    @overload
    def __getitem__(self, k: slice) -> list[list[tuple[float, float]]]: ...

    def __getitem__(self, k: int | slice) -> list[tuple[float, float]] | list[list[tuple[float, float]]]:
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(len(self)))]
        on = self._on[k]
        return list(zip(self._lo[k][on].tolist(), self._hi[k][on].tolist(), strict=True))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Sequence) and list(self) == list(other)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"ProhibitedRanges({list(self)!r})"


def allowed_arcs(notches: Notches) -> list[list[Arc]]:
    """Allowed arcs of directions at every pose: the complement of its prohibited ranges."""
    return ArcTable(*complement_rows(notches.lo, notches.hi, notches.prohibits)).lists()


# ----------------------------------------------------------------------------------- rotation


@dataclass(frozen=True, slots=True)
class RotationField:
    """Rotational PMF data at K poses for J obstacles."""

    bearings: F  # [rad] (K, J) bearing of each obstacle (its step position) from the pose
    distance: F  # [m] (K, J) centre distance from the pose to the obstacle's step position
    depth: F  # [-] (K, J) depth of each obstacle's dip
    goal_bearing: F  # [rad] (K,)

    @classmethod
    def unpack(cls, packed: F) -> RotationField:
        """The field from the one array :func:`fpmpc.method.rotation.rotation_stage` packs it
        into (:attr:`fpmpc.method.rotation.RotationStage.field`): ``(K, 3 J + 1)``, bearings,
        distances and depths of the J obstacles, then the goal bearing."""
        j = (packed.shape[1] - 1) // 3
        return cls(packed[:, :j], packed[:, j:2 * j], packed[:, 2 * j:3 * j], packed[:, 3 * j])

    def select(self, obstacles: slice | NDArray) -> RotationField:
        """The field of some obstacles only."""
        return RotationField(self.bearings[:, obstacles], self.distance[:, obstacles],
                             self.depth[:, obstacles], self.goal_bearing)


def rotation_field(
    poses: F,
    positions: F,
    radii: F,
    goal_bearing: F,
    capsule_radius: float,
    influence: float,
) -> RotationField:
    """Rotational PMF data; ``positions`` (K, J, 2) are the obstacles' positions at each step and
    ``goal_bearing`` (K,) the goal's bearing from each pose [rad]."""
    bearings, distance, depth = rotational_dips(
        np.asarray(poses, dtype=float), np.asarray(positions, dtype=float),
        np.asarray(radii, dtype=float), float(capsule_radius), float(influence))
    return RotationField(bearings, distance, depth, np.asarray(goal_bearing, dtype=float))


def _half_turn_distance(a: F, b: F) -> F:
    """Angle between undirected axes ``a`` and ``b``, in ``[0, pi/2]`` [rad]."""
    return np.abs((a - b + 0.5 * math.pi) % math.pi - 0.5 * math.pi)


def rotational_pmf(theta: F, rf: RotationField, goal_grade: float, dip_halfwidth: float) -> F:
    """Integrated rotational PMF at attitudes ``theta`` (K, C) (lower is better)."""
    g = goal_grade + (1.0 - goal_grade) * _half_turn_distance(theta, rf.goal_bearing[:, None]) / (
        0.5 * math.pi
    )
    if rf.bearings.shape[1] == 0:
        return g
    d = _half_turn_distance(theta[:, :, None], rf.bearings[:, None, :])
    dip = 1.0 - rf.depth[:, None, :] * np.clip(1.0 - d / dip_halfwidth, 0.0, 1.0)
    return np.minimum(g, np.min(dip, axis=-1))


def attitude_free_table(
    rf: RotationField,
    radii: F,
    half_length: float,
    capsule_radius: float,
    margin: float,
    extra: tuple[F, F, NDArray[np.bool_]] | None = None,
) -> ArcTable:
    """Free arcs of attitudes at every pose: the capsule touches no obstacle grown by ``margin``.

    The capsule touches obstacle j when its axis lies within the half-width of
    :func:`fpmpc.model.geometry.blocked_halfwidth` of the obstacle's bearing; the axis is at
    ``theta_r + pi/2`` and undirected, so each obstacle blocks two opposite arcs of attitudes.
    ``extra = (lo, hi, on)``, each ``(K, M)``, adds blocked intervals ``lo[k, i] .. hi[k, i]`` where
    ``on[k, i]`` (walls, see :func:`fpmpc.method.walls.blocked_attitudes`), which are repeated a half
    turn later too. A pose without arcs is one at which every attitude touches.
    """
    if extra is None:
        extra = _NO_EXTRA
    reach = np.ascontiguousarray(capsule_radius + radii + margin, dtype=float)
    return ArcTable(*attitude_free(rf.bearings, rf.distance, reach, float(half_length), *extra))


#: No further blocked attitude intervals (any number of poses: the kernel reads no column).
_NO_EXTRA = (np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0), dtype=bool))
