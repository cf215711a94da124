"""Tests of the space-time guide (fpmpc.method.spacetime): its moves, its occupancy, its ways."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fpmpc import ParameterError
from fpmpc.method.spacetime import GuideParams, SpaceTimeGuide, moves, reachable_columns, stamp_layers
from fpmpc.model.geometry import segment_segment_distance
from fpmpc.model.obstacles import Obstacles, Walls
from fpmpc.model.robot import RobotSpec

ROBOT = RobotSpec()
CAPSULE = (ROBOT.capsule_half_length, ROBOT.capsule_radius)
MARGIN, STATIC = 0.05, 0.1
GOAL = np.array([10.0, 0.0])


def _guide(**kw: float) -> SpaceTimeGuide:
    return SpaceTimeGuide(ROBOT.speed, CAPSULE, MARGIN, STATIC, GuideParams(**kw))


def _people(positions: list[list[float]], velocities: list[list[float]]) -> Obstacles:
    return Obstacles(np.array(positions, dtype=float), np.array(velocities, dtype=float),
                     np.full(len(positions), 0.25))


NOBODY = Obstacles(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))


def _clearance(way_points: np.ndarray, times: np.ndarray, people: Obstacles, attitude: float,
               samples: int = 12) -> float:
    """Least distance [m] between the robot's capsule axis moving straight between the way's
    points and the people at constant velocity, minus their radii (sampled in time)."""
    e = CAPSULE[0] * np.array([-math.sin(attitude), math.cos(attitude)])
    least = math.inf
    for k in range(len(times) - 1):
        for s in np.linspace(0.0, 1.0, samples):
            c = way_points[k] + s * (way_points[k + 1] - way_points[k])
            t = times[k] + s * (times[k + 1] - times[k])
            p = people.positions + people.velocities * t
            d = segment_segment_distance(np.broadcast_to(c - e, p.shape), np.broadcast_to(c + e, p.shape),
                                         p, p) - people.radii
            least = min(least, float(d.min()))
    return least


def test_moves_stay_first_and_are_never_faster_than_the_robot() -> None:
    off = moves(3.0)
    assert off[0].tolist() == [0, 0]
    length = np.hypot(off[:, 0], off[:, 1])
    assert length.max() <= 3.0 + 1e-12
    assert np.all(np.diff(length) >= -1e-12)  # shortest first
    assert len(off) == 29  # every offset within 3 cells: 1 + 4 + 4 + 4 + 8 + 4 + 4
    assert {tuple(o) for o in off} == {(-x, -y) for x, y in off}  # symmetric


def test_full_pace_is_the_slowest_direction_of_the_moves_hull() -> None:
    g = _guide(cell=0.1, layer_time=0.6)  # 3 cells a layer: hull edge (3, 0)-(2, 2)
    assert g.full_pace == pytest.approx(6.0 / math.sqrt(5.0) * 0.1 / 0.6, rel=1e-4)
    assert g.full_pace < ROBOT.speed


@pytest.mark.parametrize("reach", [1.0, 1.5, 3.0])
def test_reachable_columns_are_the_extent_of_every_sum_of_moves(reach: float) -> None:
    off, half = moves(reach), 12
    table = reachable_columns(off, 4, half)
    reached = {(0, 0)}
    for m in range(5):
        if m:
            reached = {(a + x, b + y) for a, b in reached for x, y in off}
        for di in range(-half, half + 1):
            row = [abs(b) for a, b in reached if a == di]
            assert table[m, di + half] == (max(row) if row else -1), (m, di)


def test_stamp_leaves_the_cells_out_of_reach_unmarked() -> None:
    n, cell, e = 21, 0.1, np.array([0.0, 0.3])
    a = np.array([[[1.0, 1.0]]])  # a standing person at the grid's centre covers it all
    columns = reachable_columns(moves(3.0), 2, n // 2)[1:2]
    occupied, close = np.zeros((1, n, n), dtype=bool), np.zeros((1, n, n))
    stamp_layers(0.0, 0.0, cell, e[0], e[1], a, a, a, a, np.array([[3.0]]), np.array([[0.1]]), columns,
                 occupied, close)
    within = np.abs(np.arange(n) - n // 2)[None, :] <= columns[0][:, None]
    assert within.sum() == 29  # the cells one layer of moves reaches
    np.testing.assert_array_equal(occupied[0], within)


@pytest.mark.parametrize("seed", range(4))
def test_looking_only_at_reachable_cells_changes_no_way(seed: int) -> None:
    """The search and the stamp skip the cells the moves cannot reach by each layer: a guide that
    looks at every cell finds the same way among a random crowd."""
    rng = np.random.default_rng(seed)
    people = Obstacles(rng.uniform(-3.0, 5.0, (15, 2)), rng.uniform(-1.3, 1.3, (15, 2)), np.full(15, 0.25))
    walls = Walls(np.array([[-2.0, -1.6]]), np.array([[6.0, -1.6]]), np.array([0.1]))
    start = np.array([0.0, 0.0])
    for obstacles in (people, people.subset(np.arange(6))):
        g, everything = _guide(), _guide()
        everything._columns = np.full_like(everything._columns, everything._shape[1])
        attitude = float(rng.uniform(-math.pi, math.pi))
        w = g.way(start, attitude, GOAL, 0.2, obstacles, walls, np.array([0.3, 0.1]))
        w_all = everything.way(start, attitude, GOAL, 0.2, obstacles, walls, np.array([0.3, 0.1]))
        assert (w is None) == (w_all is None)
        if w is not None and w_all is not None:
            np.testing.assert_array_equal(w.points, w_all.points)
            assert w.complete == w_all.complete


def _stamp_reference(a: np.ndarray, b: np.ndarray, e: np.ndarray, reach: float, soft: float,
                     n: int, cell: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Occupied, closeness and distance of every cell, segment to segment, in numpy."""
    xs = cell * np.arange(n)
    centres = np.stack(np.meshgrid(xs, xs, indexing="ij"), axis=-1).reshape(-1, 2)
    d = segment_segment_distance(centres - e, centres + e, np.broadcast_to(a, centres.shape),
                                 np.broadcast_to(b, centres.shape)).reshape(n, n)
    close = np.where((d > reach) & (d < reach + soft), 1.0 - (d - reach) / soft, 0.0)
    return d <= reach, close, d


def _stamp_one(a: np.ndarray, b: np.ndarray, e: np.ndarray, reach: float, soft: float, n: int,
               cell: float) -> tuple[np.ndarray, np.ndarray]:
    occupied, close = np.zeros((1, n, n), dtype=bool), np.zeros((1, n, n))
    stamp_layers(0.0, 0.0, cell, e[0], e[1], a[None, None], b[None, None], a[None, None], b[None, None],
                 np.array([[reach]]), np.array([[soft]]), np.full((1, n), n), occupied, close)
    return occupied[0], close[0]


def test_stamp_marks_the_cells_within_reach_of_the_swept_segment() -> None:
    n, cell = 31, 0.1
    a, b, e = np.array([1.0, 1.0]), np.array([2.0, 1.5]), np.array([0.3, 0.0])  # axis along x
    occupied, close = _stamp_one(a, b, e, 0.4, 0.3, n, cell)
    want_occupied, want_close, d = _stamp_reference(a, b, e, 0.4, 0.3, n, cell)
    exact = np.abs(d - 0.4) > 1e-9  # cells exactly at the reach may fall either way in rounding
    assert exact.mean() > 0.95 and want_occupied.any() and want_close.any()  # a real comparison
    np.testing.assert_array_equal(occupied[exact], want_occupied[exact])
    np.testing.assert_allclose(close[exact], want_close[exact], atol=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_stamp_agrees_with_segment_distances_for_any_motion_and_attitude(seed: int) -> None:
    """Random segments and attitudes, with the flat cases: a standing person (a point), and one
    walking along the robot's axis (the swept shape degenerates to a segment)."""
    rng = np.random.default_rng(seed)
    n, cell = 41, 0.1
    for case in range(12):
        a = rng.uniform(0.5, 3.5, 2)
        u = rng.uniform(-1.0, 1.0, 2) * (case % 4 != 0)  # every fourth stands
        angle = rng.uniform(-math.pi, math.pi)
        e = 0.3 * np.array([-math.sin(angle), math.cos(angle)])
        if case % 4 == 1:
            u = 0.7 * e  # walking along the axis
        reach, soft = rng.uniform(0.2, 0.8), rng.uniform(0.1, 0.6)
        occupied, close = _stamp_one(a, a + u, e, reach, soft, n, cell)
        want_occupied, want_close, d = _stamp_reference(a, a + u, e, reach, soft, n, cell)
        exact = np.abs(d - reach) > 1e-9
        assert exact.sum() >= n * n - 8 and want_occupied.any()
        np.testing.assert_array_equal(occupied[exact], want_occupied[exact])
        np.testing.assert_allclose(close[exact], want_close[exact], atol=1e-9)


def test_stamp_of_two_people_is_their_union_and_the_closest_comfort_where_free() -> None:
    n, cell, e = 41, 0.1, np.array([0.0, 0.3])
    a = np.array([[[1.5, 2.0], [2.3, 2.2]]])
    b = np.array([[[2.0, 2.0], [2.3, 1.6]]])
    reach, soft = np.array([[0.4, 0.5]]), np.array([[0.3, 0.2]])
    occupied, close = np.zeros((1, n, n), dtype=bool), np.zeros((1, n, n))
    stamp_layers(0.0, 0.0, cell, e[0], e[1], a, b, a, b, reach, soft, np.full((1, n), n), occupied, close)
    refs = [_stamp_reference(a[0, k], b[0, k], e, reach[0, k], soft[0, k], n, cell) for k in range(2)]
    exact = np.all([np.abs(d - reach[0, k]) > 1e-9 for k, (_, _, d) in enumerate(refs)], axis=0)
    union = refs[0][0] | refs[1][0]
    np.testing.assert_array_equal(occupied[0][exact], union[exact])
    free = exact & ~union
    np.testing.assert_allclose(close[0][free], np.maximum(refs[0][1], refs[1][1])[free], atol=1e-9)
    assert union.sum() > 0 and (free & (close[0] > 0)).sum() > 0


def test_in_the_open_the_way_heads_for_the_goal_at_full_speed() -> None:
    g = _guide()
    way = g.way(np.zeros(2), 0.0, GOAL, 0.2, NOBODY, Walls.empty())
    assert way is not None and way.complete
    direction, speed = way.heading(2, ROBOT.speed)
    assert direction == pytest.approx(0.0)
    assert speed == ROBOT.speed
    np.testing.assert_allclose(way.times, 0.6 * np.arange(8))


def test_the_way_stays_at_the_goal_once_there() -> None:
    way = _guide().way(np.array([9.9, 0.0]), 0.0, GOAL, 0.2, NOBODY, Walls.empty())
    assert way is not None
    assert np.all(np.hypot(*(way.points[1:] - GOAL).T) <= 0.2 + 1e-9)
    assert way.heading(2, ROBOT.speed)[1] < ROBOT.speed


def _kept(move_growth: float) -> float:
    """The least clearance [m] a way keeps from a moving person's surface, anywhere along its
    moves: the capsule's radius and the margin, less what the occupancy's growth leaves uncovered
    of the half move the robot can be from a cell (3 cells a layer: the longest move 0.3 m)."""
    return CAPSULE[1] + MARGIN - (0.5 - move_growth) * 0.3


@pytest.mark.parametrize("move_growth", [0.5, 0.25])
def test_a_person_walking_at_the_robot_is_dodged_with_the_way_clear_of_them(move_growth: float) -> None:
    people = _people([[4.0, 0.0]], [[-1.3, 0.0]])
    way = _guide(move_growth=move_growth).way(np.zeros(2), 0.0, GOAL, 0.2, people, Walls.empty())
    assert way is not None and way.complete
    assert np.abs(way.points[:, 1]).max() > 0.5  # stepped aside
    assert _clearance(way.points, way.times, people, 0.0) > _kept(move_growth) - 1e-9


@pytest.mark.parametrize("move_growth", [0.5, 0.25])
def test_a_crossing_person_is_let_by_or_passed_clear(move_growth: float) -> None:
    people = _people([[2.0, -3.0]], [[0.0, 1.3]])
    way = _guide(move_growth=move_growth).way(np.zeros(2), 0.0, GOAL, 0.2, people, Walls.empty())
    assert way is not None and way.complete
    assert _clearance(way.points, way.times, people, 0.0) > _kept(move_growth) - 1e-9


def test_less_growth_for_the_moves_lets_the_way_through_a_narrower_gap() -> None:
    """A line of standing people across the way, 2.03 m apart: the capsule's axis (along y at
    attitude 0) midway between two of them ends 1.015 m - its half-length from each one's centre,
    more than their radius plus its own plus a quarter of a move, less than plus half."""
    gap = 1.015 - CAPSULE[0] - 0.25 - CAPSULE[1]  # [m] what is left for the growth
    assert 0.25 * 0.3 < gap < 0.5 * 0.3
    line = [[2.0, y] for y in (-5.075, -3.045, -1.015, 1.015, 3.045, 5.075)]
    people = _people(line, [[0.0, 0.0]] * len(line))
    start = np.array([1.0, 0.0])
    passed = {}
    for growth in (0.5, 0.25):
        way = _guide(move_growth=growth).way(start, 0.0, GOAL, 0.2, people, Walls.empty())
        assert way is not None
        passed[growth] = bool(way.points[-1, 0] > 2.5)
    assert passed == {0.5: False, 0.25: True}


def test_the_way_keeps_out_of_walls() -> None:
    walls = Walls(np.array([[2.0, -3.0]]), np.array([[2.0, 0.5]]), np.array([0.1]))
    way = _guide().way(np.zeros(2), 0.0, GOAL, 0.2, NOBODY, walls)
    assert way is not None and way.complete
    axis = np.array([0.0, CAPSULE[0]])  # the capsule's axis at attitude 0: along world y
    d = segment_segment_distance(way.points - axis, way.points + axis,
                                 np.broadcast_to(walls.starts[0], way.points.shape),
                                 np.broadcast_to(walls.ends[0], way.points.shape))
    assert d.min() > 0.05 + CAPSULE[1]


def test_no_way_when_the_robot_is_boxed_in() -> None:
    ring = 0.9 * np.stack([np.cos(np.linspace(0, 2 * math.pi, 16, endpoint=False)),
                           np.sin(np.linspace(0, 2 * math.pi, 16, endpoint=False))], axis=1)
    people = Obstacles(ring, np.zeros_like(ring), np.full(16, 0.25))
    assert _guide().way(np.zeros(2), 0.0, GOAL, 0.2, people, Walls.empty()) is None


def test_the_way_is_deterministic() -> None:
    people = _people([[4.0, 0.3], [2.0, -3.0], [6.0, 2.0]], [[-1.3, 0.0], [0.0, 1.3], [-0.5, -0.8]])
    g = _guide()
    a = g.way(np.zeros(2), 0.3, GOAL, 0.2, people, Walls.empty())
    b = g.way(np.zeros(2), 0.3, GOAL, 0.2, people, Walls.empty())
    assert a is not None and b is not None
    np.testing.assert_array_equal(a.points, b.points)


@pytest.mark.parametrize(("field", "value"), [("cell", 0.0), ("layer_time", math.inf), ("layers", 0),
                                              ("growth", -0.1), ("lookahead", 1.5), ("turn_weight", True),
                                              ("move_growth", -0.25)])
def test_bad_guide_parameters_name_the_field(field: str, value: object) -> None:
    with pytest.raises(ParameterError, match=rf"guide\.{field}"):
        GuideParams(**{field: value})


def test_a_lookahead_beyond_the_horizon_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"guide\.lookahead: must be <= guide\.layers"):
        GuideParams(layers=3, lookahead=4)


def test_a_layer_shorter_than_one_cell_of_travel_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"guide\.layer_time"):
        _guide(cell=0.1, layer_time=0.1)
