"""Walls as the controller sees them: capsules that are fixed in the world.

A wall is a segment grown by half its thickness, so it is already the shape the obstacle models
produce for a moving circle (:mod:`fpmpc.model.obstacles`); the translational PMFs and prohibited ranges
handle it unchanged. Two things are specific to walls:

* **Only the near part counts.** A long wall subtends nearly half of all directions, however far
  its ends are; prohibiting all of them would forbid driving along a corridor at a slant.
  :func:`clip_to_disc` keeps the part of each wall within ``wall_view_distance`` of the pose.
* **The rotational PMF and attitude bounds** see a circle obstacle as a point with a radius; a wall
  is seen at its point nearest the pose (:func:`nearest_points`), and the attitudes at which the
  robot's capsule would touch a wall are found on a grid of attitudes
  (:func:`blocked_attitude_intervals`), dilated by one grid cell so that the result is conservative.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from fpmpc.method import kernels
from fpmpc.model.geometry import closest_point_on_segment

F = NDArray[np.float64]

#: [-] attitudes sampled over a half turn when checking the robot's capsule against walls
#: (2 degree cells; blocked cells are dilated by one cell on each side).
WALL_ATTITUDE_SAMPLES = 90


def clip_to_disc(starts: F, ends: F, centres: F, radius: float) -> tuple[F, F]:
    """The part of each segment within ``radius`` [m] of each centre.

    ``starts``, ``ends`` (W, 2); ``centres`` (K, 2). Returns (K, W, 2) arrays. A segment that does
    not reach into the disc is replaced by its point nearest the centre (a degenerate segment, at
    more than ``radius``), so it still has a well-defined distance and notch.
    """
    return kernels.clip_to_disc(np.asarray(starts, dtype=float), np.asarray(ends, dtype=float),
                                np.asarray(centres, dtype=float), float(radius))


def nearest_points(poses: F, starts: F, ends: F) -> F:
    """Point of each wall nearest each pose: (K, W, 2) for ``poses`` (K, >=2) [m]."""
    return closest_point_on_segment(poses[:, None, :2], starts[None], ends[None])


def blocked_attitude_table(
    poses: F, starts: F, ends: F, radii: F, half_length: float, capsule_radius: float, margin: float
) -> tuple[F, F, NDArray[np.bool_]]:
    """Per pose, the attitude intervals at which the capsule touches a wall, as arrays
    ``(lo, hi, on)`` of shape ``(K, WALL_ATTITUDE_SAMPLES)`` [rad]: cell ``c`` is the interval
    ``lo[k, c] .. hi[k, c]`` where ``on[k, c]``.

    The capsule at attitude ``theta`` is the segment of half-length ``half_length`` along
    ``theta + pi/2`` grown by ``capsule_radius``; it touches wall ``w`` grown by ``margin`` when the
    segment-to-segment distance is at most ``capsule_radius + radii[w] + margin``. Attitudes are
    sampled on :data:`WALL_ATTITUDE_SAMPLES` cells of a half turn (the capsule is symmetric), and
    each blocked cell blocks its neighbours' cells too (a blocked arc narrower than one cell can be
    missed; the margin covers it). Intervals are given over one half turn: the caller repeats them
    a half turn later. Walls too far away to touch any attitude are skipped. Compiled in
    :func:`fpmpc.method.kernels.blocked_attitudes`.
    """
    return kernels.blocked_attitudes(np.asarray(poses, dtype=float), np.asarray(starts, dtype=float),
                                     np.asarray(ends, dtype=float), np.asarray(radii, dtype=float),
                                     float(half_length), float(capsule_radius), float(margin),
                                     WALL_ATTITUDE_SAMPLES)


def blocked_attitude_intervals(
    poses: F, starts: F, ends: F, radii: F, half_length: float, capsule_radius: float, margin: float
) -> list[tuple[list[float], list[float]]]:
    """:func:`blocked_attitude_table` as lists ``(lows, highs)`` per pose [rad]."""
    lo, hi, on = blocked_attitude_table(poses, starts, ends, radii, half_length, capsule_radius, margin)
    return [(lo_k[on_k].tolist(), hi_k[on_k].tolist()) for lo_k, hi_k, on_k in zip(lo, hi, on, strict=True)]
