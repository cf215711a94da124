"""The passage check of the rotation stage: whether turning the robot's narrow side into the
goal direction opens a way through a gap narrower than its width, compiled (numba).

See :func:`slim_attitude` and docs/method.md 3.13 (world frame, [m], [rad]).
"""

from __future__ import annotations

import math

import numpy as np

from fpmpc.compiled import R1, R2, compiled, f8
from fpmpc.method.translation import notches, stands
from fpmpc.method.walls import clip_to_disc
from fpmpc.model.arcs import complement_rows, distance_to, nearest_index, unwrap
from fpmpc.model.geometry import closest_on_segment

_HALF_PI = 0.5 * math.pi


@compiled(R1, f8, f8, R2, R2, R2, R2, R1, R2, R2, R1, f8, f8, f8, f8, f8, f8, f8, f8, f8, f8)
def slim_attitude(state: np.ndarray, goal_bearing: float, pmf_attitude: float,
                  positions: np.ndarray, starts: np.ndarray, ends: np.ndarray,
                  velocities: np.ndarray, radii: np.ndarray,
                  wall_starts: np.ndarray, wall_ends: np.ndarray, wall_radii: np.ndarray,
                  static_speed: float, lookahead: float, wall_view: float, half_length: float,
                  capsule_radius: float, margin: float, influence: float,
                  prohibit_distance: float, passage_gain: float, passage_arc_max: float) -> float:
    """The passage check of :func:`fpmpc.method.rotation.rotation_stage` in one call: the slim attitude
    [rad], or nan when it does not open a passage.

    The obstacles are at ``positions`` with ``velocities`` (J, 2) now, and ``starts``, ``ends``
    (J, 2) are their models' core segments at step 0; walls are
    clipped to ``wall_view`` about the robot (:func:`clip_to_disc`). Only obstacles slower than
    ``static_speed`` and walls within the look-ahead count. The allowed arc nearest
    ``goal_bearing`` is found at both attitudes by :func:`notches` (prohibiting within
    ``prohibit_distance + lookahead``), :func:`fpmpc.model.arcs.complement_rows` and
    :func:`fpmpc.model.arcs.nearest_index`.
    """
    px, py, theta = state[0], state[1], state[2]
    reach = prohibit_distance + lookahead + half_length + capsule_radius  # centre distance
    use = np.empty(radii.shape[0], dtype=np.bool_)
    n = 0
    for j in range(radii.shape[0]):
        near = math.hypot(positions[j, 0] - px, positions[j, 1] - py) - radii[j] < reach
        use[j] = stands(velocities[j, 0], velocities[j, 1], static_speed) and near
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
