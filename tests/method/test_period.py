"""The fused stages of the control period against the chains of Python-level functions they fuse.

Each stage must give exactly (bit for bit) the numbers of its pieces called one after the other.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fpmpc.method import period, rotation, translation
from fpmpc.method.params import ControllerParams
from fpmpc.method.passage import slim_attitude
from fpmpc.method.pmf import attitude_free_table, rotation_field, translational_notches
from fpmpc.method.rotation import relative_motion_samples, rotational_reference
from fpmpc.method.translation import goal_bearings, half_plane_rules
from fpmpc.method.walls import WALL_ATTITUDE_SAMPLES, nearest_points
from fpmpc.model import arcs
from fpmpc.model.angles import channel_indices
from fpmpc.model.obstacles import swept_segments
from fpmpc.model.robot import RobotSpec, rollout
from oracles import blocked_attitude_table, slew_limited_reference

HALF_LENGTH, CAPSULE_RADIUS, MARGIN, INFLUENCE, PROHIBIT = 0.3, 0.2, 0.05, 1.5, 0.5


def _rotation_from_pieces(scene, p, rb, turn_reach):
    """The rotation stage written with the Python-level functions of pmf, walls and angles."""
    state, omega_r, omega_t, goal, positions, velocities, radii, starts, ends, walls = scene
    w_starts, w_ends, w_radii = walls
    pred = rollout(state, omega_r, omega_t, rb.speed, p.step_time)
    goal_bearing = goal_bearings(pred, goal, rb.speed * p.step_time)
    field_at, field_radii = starts[1:], radii
    if w_radii.size:
        field_at = np.concatenate([field_at, nearest_points(pred[1:], w_starts, w_ends)], axis=1)
        field_radii = np.concatenate([field_radii, w_radii])
    rf = rotation_field(pred[1:], field_at, field_radii, goal_bearing[1:], rb.capsule_radius,
                        p.rot_influence)
    theta_pred = pred[1:, 2]
    theta_ref = rotational_reference(rf.bearings, rf.depth, rf.goal_bearing, p.rot_goal_grade,
                                     theta_pred)
    slim = math.nan
    if p.passage_gain < math.inf and rf.depth.size:
        slim = slim_attitude(
            state, float(goal_bearing[0]), float(theta_ref[0]), positions, starts[0], ends[0],
            velocities, radii, w_starts, w_ends, w_radii, p.static_speed, p.passage_lookahead,
            p.wall_view_distance, rb.capsule_half_length, rb.capsule_radius, p.margin,
            p.trans_influence, p.prohibit_distance, p.passage_gain, p.passage_arc_max)
        if not math.isnan(slim):
            theta_ref = slim + math.pi * np.round((theta_pred - slim) / math.pi)
    theta_ref = slew_limited_reference(theta_ref, float(state[2]), p.attitude_ref_rate, p.step_time)
    blocked = None
    if w_radii.size:
        blocked = blocked_attitude_table(pred[1:], w_starts, w_ends, w_radii, rb.capsule_half_length,
                                         rb.capsule_radius, p.margin)
    if p.attitude_motion_samples > 1 and radii.size:
        reach = rb.capsule_half_length + rb.capsule_radius + p.margin
        points, bound_radii = relative_motion_samples(pred, starts, radii,
                                                              p.attitude_motion_samples, reach)
        bound_rf = rotation_field(pred[1:], points, bound_radii, goal_bearing[1:], rb.capsule_radius,
                                  p.rot_influence)
    else:
        bound_rf, bound_radii = rf.select(slice(0, radii.size)), radii
    free = attitude_free_table(bound_rf, bound_radii, rb.capsule_half_length, rb.capsule_radius,
                               p.margin, blocked).full_where_empty(1)
    start, length = arcs.chosen_arcs(free.start, free.length, channel_indices(free, theta_pred))
    bounds = arcs.chain_bounds(start, length, theta_pred, state[2] - turn_reach,
                                      state[2] + turn_reach)
    packed = np.column_stack([rf.bearings, rf.distance, rf.depth, rf.goal_bearing])
    return pred, theta_ref, bounds, not math.isnan(slim), packed


def _rotation_scene(seed, p, rb):
    """A random period: last inputs, movers (some standing) about the way, walls (some periods)."""
    rng = np.random.default_rng(seed)
    n = p.steps
    state = np.array([0.0, rng.uniform(-0.3, 0.3), rng.uniform(-math.pi, math.pi),
                      rng.uniform(-1.0, 1.0)])
    omega_r = rng.uniform(-p.omega_r_max, p.omega_r_max, n)
    omega_t = rng.uniform(-p.omega_t_max, p.omega_t_max, n)
    goal = np.array([rng.uniform(0.5, 6.0), rng.uniform(-1.0, 1.0)])
    j = int(rng.integers(0, 7))
    positions = np.column_stack([rng.uniform(0.3, 4.0, j), rng.uniform(-1.5, 1.5, j)])
    velocities = rng.uniform(-1.0, 1.0, (j, 2)) * (rng.random((j, 1)) < 0.6)
    radii = rng.uniform(0.1, 0.4, j)
    starts, ends = swept_segments(positions, velocities, p.step_time * np.arange(n + 1))
    w = int(rng.integers(0, 3)) * (rng.random() < 0.5)
    half_gap = rng.uniform(0.2, 0.7)
    w_starts = np.array([[rng.uniform(0.5, 2.0), s * half_gap] for s in (1.0, -1.0)])[:w]
    w_ends = w_starts + np.array([[0.0, s * 2.0] for s in (1.0, -1.0)])[:w]
    walls = (w_starts, w_ends, rng.uniform(0.02, 0.1, w))
    return state, omega_r, omega_t, goal, positions, velocities, radii, starts, ends, walls


def _rotation_stage(scene, p, rb, turn_reach):
    state, omega_r, omega_t, goal, positions, velocities, radii, starts, ends, walls = scene
    settings = rotation.RotationSettings(
        turn_reach, rb.speed, p.step_time, rb.capsule_half_length, rb.capsule_radius, p.margin,
        p.rot_influence, p.rot_goal_grade, p.attitude_ref_rate * p.step_time,
        p.attitude_motion_samples, WALL_ATTITUDE_SAMPLES, p.passage_gain, p.passage_arc_max,
        p.passage_lookahead, p.wall_view_distance, p.static_speed, p.trans_influence,
        p.prohibit_distance)
    return rotation.rotation_stage(state, omega_r, omega_t, goal, positions, velocities, radii,
                                   starts, ends, *walls, settings.arguments())


def test_rotation_stage_is_the_rotation_pipeline_in_one_call():
    """Over random periods, with and without walls, motion samples, the passage check and the
    reference's ramp: the same numbers as the chain of pieces, and every branch taken."""
    rb = RobotSpec()
    variants = [ControllerParams(), ControllerParams(attitude_motion_samples=1),
                ControllerParams(passage_gain=math.inf, attitude_ref_rate=math.inf),
                ControllerParams(passage_gain=1e-3, passage_arc_max=math.pi)]
    seen = {"walls": 0, "passing": 0, "movers": 0, "empty": 0}
    for seed in range(240):
        p = variants[seed % len(variants)]
        turn_reach = np.arange(1, p.steps + 1) * (p.step_time * p.omega_r_max)
        scene = _rotation_scene(seed, p, rb)
        got = _rotation_stage(scene, p, rb, turn_reach)
        want = _rotation_from_pieces(scene, p, rb, turn_reach)
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g, w)
        seen["walls"] += scene[-1][2].size > 0
        seen["passing"] += got.passing
        seen["movers"] += scene[6].size > 0
        seen["empty"] += scene[6].size == 0 and scene[-1][2].size == 0
    assert all(v > 0 for v in seen.values()), seen


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_obstacles=st.integers(0, 6), enough=st.sampled_from([1, 11]))
def test_direction_stage_is_the_translation_pipeline_in_one_call(seed, n_obstacles, enough):
    """The fused translation stage gives exactly the numbers of its pieces called from Python."""
    from fpmpc.method.pmf import translational_reference
    from fpmpc.model.angles import channel_indices, unwrap_near
    from oracles import allowed_table

    rng = np.random.default_rng(seed)
    k = 11
    poses = np.column_stack([np.linspace(0.0, 1.7, k), rng.uniform(-0.2, 0.2, k),
                             rng.uniform(-math.pi, math.pi, k), rng.uniform(-1.0, 1.0, k)])
    starts = rng.uniform(-2.0, 8.0, (k, n_obstacles, 2))  # some beyond the influence throughout
    ends = starts + rng.uniform(-1.0, 1.0, (1, n_obstacles, 2))
    radii = rng.uniform(0.1, 0.5, n_obstacles)
    goal = unwrap_near(rng.uniform(-0.5, 0.5, k), 0.0)
    psi_pred = poses[:, 2] + poses[:, 3]
    reach = (float(poses[1, 2] + poses[0, 3]), 0.35 * math.pi)
    escape = rng.choice([0.0, 0.5], n_obstacles)
    fixed = rng.random(n_obstacles) < 0.5
    got = translation.direction_stage(poses, starts, ends, radii, escape, fixed, HALF_LENGTH,
                                  CAPSULE_RADIUS, MARGIN, INFLUENCE, PROHIBIT, goal, 0.3, psi_pred,
                                  reach[1], enough)
    notches = translational_notches(poses, starts, ends, radii, HALF_LENGTH, CAPSULE_RADIUS, MARGIN,
                                    INFLUENCE, PROHIBIT, escape, fixed)
    ref = unwrap_near(translational_reference(goal[1:], notches.select(slice(1, None)), 0.3),
                      psi_pred[1:])
    table = allowed_table(notches)
    chain = channel_indices(table, goal, reach, enough)
    start, length = arcs.chosen_arcs(table.start, table.length, chain)
    reach = np.arange(1, k) * reach[1]
    centre = poses[1:, 2] + poses[0, 3]
    bounds = arcs.consecutive_bounds(start, length, goal, psi_pred[1:], centre - reach,
                                            centre + reach)
    widened = bool(np.any((notches.clearance < MARGIN) & (escape > 0.0)))
    # the stage leaves out what nothing reads (translation.notches): the edges of obstacles without
    # depth where they prohibit nothing, and the exact clearance beyond the notches' reach
    needed = np.any(notches.depth > 0.0, axis=0)[None, :] | notches.prohibits
    lo, hi = np.where(needed, notches.lo, np.nan), np.where(needed, notches.hi, np.nan)
    far = notches.clearance >= max(INFLUENCE, PROHIBIT)
    assert np.all(got[3][far] <= notches.clearance[far] + 1e-12)
    clearance = np.where(far, got[3], notches.clearance)
    want = (lo, hi, notches.depth, clearance, notches.prohibits, ref,
            table.start, table.length, table.count, bounds, widened)
    for g, w in zip(got, want, strict=True):
        np.testing.assert_array_equal(g, w)




def test_translation_stage_is_its_inputs_and_the_direction_stage_in_one_call():
    """Roll-out, walls clipped and joined to the obstacles, half-plane rules, goal bearings, the
    direction stage and the QP's data: the numbers of the pieces, with and without walls."""
    from fpmpc.method.walls import clip_to_disc

    rb, p = RobotSpec(), ControllerParams()
    seen_walls = 0
    for seed in range(60):
        state, _, omega_t, goal, _, velocities, radii, starts, ends, walls = _rotation_scene(seed, p, rb)
        omega_r = np.random.default_rng(seed + 1).uniform(-p.omega_r_max, p.omega_r_max, p.steps)
        w_starts, w_ends, w_radii = walls
        seen_walls += w_radii.size > 0
        escape, passing = (0.0, False) if seed % 3 else (p.escape_angle, True)
        cap = p.channel_enough if passing else p.steps + 1
        settings = translation.TranslationSettings(
            p.wall_view_distance, rb.speed, p.step_time, p.static_speed, rb.capsule_half_length,
            rb.capsule_radius, p.margin, p.trans_influence, p.trans_goal_opposite,
            p.step_time * p.omega_t_max, p.channel_enough)
        got = translation.translation_stage(
            state, omega_r, omega_t, goal, starts, ends, velocities, radii, w_starts, w_ends,
            w_radii, settings.arguments(), escape, p.prohibit_distance, passing)
        pred = rollout(state, omega_r, omega_t, rb.speed, p.step_time)
        s, e, r = starts, ends, radii
        if w_radii.size:
            c_s, c_e = clip_to_disc(w_starts, w_ends, pred[:, :2], p.wall_view_distance)
            s, e = np.concatenate([s, c_s], axis=1), np.concatenate([e, c_e], axis=1)
            r = np.concatenate([r, w_radii])
        widen, fixed = half_plane_rules(velocities, r.size, rb.speed, escape, p.static_speed)
        direction = translation.direction_stage(
            pred, s, e, r, widen, fixed, rb.capsule_half_length, rb.capsule_radius, p.margin,
            p.trans_influence, p.prohibit_distance, goal_bearings(pred, goal, rb.speed * p.step_time),
            p.trans_goal_opposite, pred[:, 2] + pred[:, 3], p.step_time * p.omega_t_max, cap)
        theta_r = pred[1:, 2]
        lo, hi, depth, clearance, prohibits, ref, _, _, _, bounds, widened = direction
        relative = np.column_stack([ref - theta_r, bounds[:, 0] - theta_r, bounds[:, 1] - theta_r])
        want = (pred, lo, hi, depth, clearance, prohibits, ref, bounds, widened, relative)
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g, w)
        # the allowed arcs, left to the caller, are the complement of what is returned
        for g, w in zip(arcs.complement_rows(lo, hi, prohibits), direction[6:9], strict=True):
            np.testing.assert_array_equal(g, w)
    assert seen_walls > 0


def test_period_is_both_stages_and_both_qps_in_one_call():
    """Over random periods, some with a rotation QP without solution: the numbers of the stages
    and of HorizonQP.solve called one after the other, on twin QPs with the same warm starts, and
    the roll-out with both QPs' inputs."""
    from fpmpc.method.controller import FPMPC

    rb, p = RobotSpec(), ControllerParams()
    fused, chained = FPMPC(rb, p), FPMPC(rb, p)  # their QPs see the same sequence of problems
    seen = {"rotation failed": 0, "translation failed": 0, "solved": 0}
    for seed in range(80):
        state, omega_r, omega_t, goal, positions, velocities, radii, starts, ends, walls = (
            _rotation_scene(seed, p, rb))
        last = tuple(np.random.default_rng(seed).uniform(-0.3, 0.3, 2))
        args = (state, omega_r, omega_t, goal, positions, velocities, radii, starts, ends, *walls)
        got = period.period(*args, *last, fused.settings.arguments())
        want_rot = rotation.rotation_stage(*args, chained.settings.rotation.arguments())
        for g, w in zip((got.theta_ref, got.theta_bounds, got.passing, got.rotation_field),
                        want_rot[1:], strict=True):
            np.testing.assert_array_equal(g, w)
        rot = fused.rotation_qp.finish(*got.rotation_qp)
        want = chained.rotation_qp.solve(state[2], want_rot.theta_ref, want_rot.bounds[:, 0],
                                         want_rot.bounds[:, 1], last[0])
        _assert_same_solution(rot, want)
        if not want.ok:
            assert got.lo.shape[0] == 0
            np.testing.assert_array_equal(got.poses, want_rot.poses)
            seen["rotation failed"] += 1
            continue
        want_trans = translation.translation_stage(
            state, want.omega, omega_t, goal, starts, ends, velocities, radii, *walls,
            chained.settings.translation.arguments(), p.escape_angle, p.prohibit_distance, want_rot.passing)
        for name in ("lo", "hi", "depth", "clearance", "prohibits", "psi_ref", "psi_bounds",
                     "widened"):
            np.testing.assert_array_equal(getattr(got, name), getattr(want_trans, name))
        relative = want_trans.relative
        trans = fused.translation_qp.finish(*got.translation_qp)
        want = chained.translation_qp.solve(state[3], relative[:, 0], relative[:, 1],
                                            relative[:, 2], last[1])
        _assert_same_solution(trans, want)
        poses = (rollout(state, rot.omega, trans.omega, rb.speed, p.step_time) if want.ok
                 else want_trans.poses)
        np.testing.assert_array_equal(got.poses, poses)
        seen["solved" if want.ok else "translation failed"] += 1
    assert seen["rotation failed"] > 0 and seen["solved"] > 0, seen


def _assert_same_solution(got, want):
    """Equal in everything but the two timings."""
    assert got.status is want.status and got.iterations == want.iterations
    for name in ("omega", "theta", "objective", "max_violation", "relaxation"):
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name))


def test_compiled_code_reads_the_clock_time_monotonic_ns_reads():
    """The clock that times the QPs inside period.period: the same monotonic clock as Python's
    (readings within a second of each other: a check of which clock, not of speed), never going
    back."""
    import time

    from numba import njit

    from fpmpc.compiled import monotonic_ns

    @njit
    def readings(n):
        out = np.empty(n, dtype=np.int64)
        for i in range(n):
            out[i] = monotonic_ns()
        return out

    before = time.monotonic_ns()
    got = readings(1000)
    after = time.monotonic_ns()
    assert np.all(np.diff(got) >= 0)
    assert before - 10**9 <= got[0] and got[-1] <= after + 10**9
