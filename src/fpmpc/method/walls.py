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
  (:func:`blocked_attitudes`), dilated by one grid cell so that the result is conservative.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from fpmpc.compiled import R1, R2, compiled, f8, i8
from fpmpc.model.geometry import DEGENERATE_SQ, closest_on_segment, closest_point_on_segment, segment_distance

F = NDArray[np.float64]

#: [-] attitudes sampled over a half turn when checking the robot's capsule against walls
#: (2 degree cells; blocked cells are dilated by one cell on each side).
WALL_ATTITUDE_SAMPLES = 90

_HALF_PI = 0.5 * math.pi


@compiled(R2, R2, R2, f8)
def clip_to_disc(starts: np.ndarray, ends: np.ndarray, centres: np.ndarray,
                 radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The part of each segment within ``radius`` [m] of each centre.

    ``starts``, ``ends`` (W, 2); ``centres`` (K, 2). Returns (K, W, 2) arrays. A segment that does
    not reach into the disc is replaced by its point nearest the centre (a degenerate segment, at
    more than ``radius``), so it still has a well-defined distance and notch.
    """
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


def nearest_points(poses: F, starts: F, ends: F) -> F:
    """Point of each wall nearest each pose: (K, W, 2) for ``poses`` (K, >=2) [m]."""
    return closest_point_on_segment(poses[:, None, :2], starts[None], ends[None])


@compiled(R2, R2, R2, R1, f8, f8, f8, i8)
def blocked_attitudes(poses: np.ndarray, starts: np.ndarray, ends: np.ndarray, radii: np.ndarray,
                      half_length: float, capsule_radius: float, margin: float,
                      samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per pose, the attitude intervals at which the capsule touches a wall, as arrays
    ``(lo, hi, on)`` of shape ``(K, samples)`` [rad]: cell ``c`` is the interval
    ``lo[k, c] .. hi[k, c]`` where ``on[k, c]``.

    ``poses`` (K, >=2); walls ``starts``, ``ends`` (W, 2) [m] grown by ``radii`` (W,). The capsule
    at attitude ``theta`` is the segment of half-length ``half_length`` along ``theta + pi/2``
    grown by ``capsule_radius``; it touches wall ``w`` grown by ``margin`` when the
    segment-to-segment distance is at most ``capsule_radius + radii[w] + margin``. Attitudes are
    sampled on ``samples`` cells of a half turn (:data:`WALL_ATTITUDE_SAMPLES` in the controller;
    the capsule is symmetric), cell ``c`` at attitude ``c pi / samples``, and each blocked cell
    blocks ``[theta - 1.5 cell, theta + 1.5 cell]``, its neighbours' cells too (a blocked arc
    narrower than one cell can be missed; the margin covers it). Intervals are given over one
    half turn: the caller repeats them a half turn later. Walls too far away to touch any
    attitude are skipped."""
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
                if near[w] and segment_distance(px - ex, py - ey, px + ex, py + ey, starts[w, 0],
                                                 starts[w, 1], ends[w, 0], ends[w, 1]) <= (
                        capsule_radius + radii[w] + margin):
                    lo[k, c], hi[k, c], on[k, c] = theta - 1.5 * cell, theta + 1.5 * cell, True
                    break
    return lo, hi, on
