"""Walls as the controller sees them: capsules that are fixed in the world.

A wall is a segment grown by half its thickness, so it is already the shape the obstacle models
produce for a moving circle (:mod:`fpmpc.obstacles`); the translational PMFs and prohibited ranges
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

import math

import numpy as np
from numpy.typing import NDArray

from fpmpc.geometry import closest_point_on_segment, point_segment_distance, segment_segment_distance, unit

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
    a = np.broadcast_to(starts[None], (centres.shape[0], *starts.shape))
    d = np.broadcast_to((ends - starts)[None], a.shape)
    rel = a - centres[:, None, :]
    dd = np.sum(d * d, axis=-1)
    b = np.sum(rel * d, axis=-1)
    c = np.sum(rel * rel, axis=-1) - radius * radius
    disc = b * b - dd * c
    root = np.sqrt(np.maximum(disc, 0.0))
    safe = np.where(dd > 1e-18, dd, 1.0)
    t0 = np.clip((-b - root) / safe, 0.0, 1.0)
    t1 = np.clip((-b + root) / safe, 0.0, 1.0)
    near = closest_point_on_segment(centres[:, None, :], a, a + d)
    inside = (disc > 0.0) & (t1 > t0) & (dd > 1e-18)
    lo = np.where(inside[..., None], a + t0[..., None] * d, near)
    hi = np.where(inside[..., None], a + t1[..., None] * d, near)
    return lo, hi


def nearest_points(poses: F, starts: F, ends: F) -> F:
    """Point of each wall nearest each pose: (K, W, 2) for ``poses`` (K, >=2) [m]."""
    return closest_point_on_segment(poses[:, None, :2], starts[None], ends[None])


def blocked_attitude_intervals(
    poses: F, starts: F, ends: F, radii: F, half_length: float, capsule_radius: float, margin: float
) -> list[tuple[list[float], list[float]]]:
    """Per pose, the attitude intervals ``(lows, highs)`` [rad] at which the capsule touches a wall.

    The capsule at attitude ``theta`` is the segment of half-length ``half_length`` along
    ``theta + pi/2`` grown by ``capsule_radius``; it touches wall ``w`` grown by ``margin`` when the
    segment-to-segment distance is at most ``capsule_radius + radii[w] + margin``. Attitudes are
    sampled on :data:`WALL_ATTITUDE_SAMPLES` cells of a half turn (the capsule is symmetric), and
    each blocked cell blocks its neighbours' cells too (a blocked arc narrower than one cell can be
    missed; the margin covers it). Intervals are given over one half turn: the caller repeats them
    a half turn later. Walls too far away to touch any attitude are skipped.
    """
    k = poses.shape[0]
    out: list[tuple[list[float], list[float]]] = [([], []) for _ in range(k)]
    if radii.size == 0:
        return out
    reach = half_length + capsule_radius + radii + margin
    P = poses[:, :2]
    near = point_segment_distance(P[:, None, :], starts[None], ends[None]) <= reach[None, :]  # (K, W)
    if not np.any(near):
        return out
    cell = math.pi / WALL_ATTITUDE_SAMPLES
    theta = cell * np.arange(WALL_ATTITUDE_SAMPLES)
    e = unit(theta + 0.5 * math.pi) * half_length  # (C, 2)
    for i in np.flatnonzero(np.any(near, axis=1)):
        w = np.flatnonzero(near[i])
        dist = segment_segment_distance(P[i] - e[:, None, :], P[i] + e[:, None, :],
                                        starts[w][None], ends[w][None])  # (C, W')
        blocked = np.any(dist <= (capsule_radius + radii[w] + margin)[None, :], axis=1)
        if not np.any(blocked):
            continue
        lo = theta[blocked] - 1.5 * cell
        hi = theta[blocked] + 1.5 * cell
        out[i] = (lo.tolist(), hi.tolist())
    return out
