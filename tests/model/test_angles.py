"""Tests of fpmpc.model.angles: wrapping, arcs and arc-set algebra (checked on dense direction grids)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from fpmpc.model.angles import (
    FULL_CIRCLE,
    TWO_PI,
    Arc,
    angular_distance,
    complement,
    intersection,
    nearest_arc,
    overlaps,
    union,
    unwrap_near,
    wrap,
)

# Dense grid of directions used for set comparisons, and how close to an arc edge a grid direction
# may be before it is skipped (membership there is decided by rounding, not by the algebra).
GRID = np.linspace(-math.pi, math.pi, 20_000, endpoint=False)
EDGE_SKIP = 1e-6

finite_angles = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)
arc_starts = st.floats(-math.pi, math.pi, exclude_max=True, allow_nan=False)
arc_lengths = st.floats(1e-3, TWO_PI, allow_nan=False)
arcs_st = st.builds(Arc, arc_starts, arc_lengths)
arc_lists = st.lists(arcs_st, min_size=0, max_size=6)


def _ang_diff(a, b):
    """Signed angle a - b in (-pi, pi], computed independently of fpmpc via complex numbers."""
    return np.angle(np.exp(1j * (np.asarray(a, dtype=float) - np.asarray(b, dtype=float))))


def _covered(arcs: list[Arc], grid: np.ndarray = GRID) -> np.ndarray:
    """Grid directions inside any arc, decided independently of Arc.contains."""
    out = np.zeros(grid.shape, dtype=bool)
    for a in arcs:
        if a.length >= TWO_PI:
            out[:] = True
            continue
        half = 0.5 * a.length
        out |= np.abs(_ang_diff(grid, a.start + half)) <= half
    return out


def _near_edges(arcs: list[Arc], grid: np.ndarray = GRID) -> np.ndarray:
    near = np.zeros(grid.shape, dtype=bool)
    for a in arcs:
        if a.length >= TWO_PI:
            continue
        near |= np.abs(_ang_diff(grid, a.start)) < EDGE_SKIP
        near |= np.abs(_ang_diff(grid, a.start + a.length)) < EDGE_SKIP
    return near


def _assert_valid_arc(a: Arc) -> None:
    assert -math.pi <= a.start < math.pi
    assert 0.0 < a.length <= TWO_PI


# ----------------------------------------------------------------------------- wrap / unwrap


@settings(max_examples=300, deadline=None)
@given(finite_angles)
@example(math.pi)
@example(-math.pi)
@example(3.0 * math.pi)
@example(float(np.nextafter(-math.pi, -math.inf)))  # just below -pi: must not wrap to +pi
@example(float(np.nextafter(math.pi, math.inf)))
def test_wrap_range_and_congruence(x):
    w = wrap(x)
    assert isinstance(w, float)
    assert -math.pi <= w < math.pi
    # w - x is a whole number of turns
    turns = (w - x) / TWO_PI
    assert abs(turns - round(turns)) <= 1e-12 * max(1.0, abs(x))


@settings(max_examples=200, deadline=None)
@given(finite_angles, st.integers(-50, 50))
def test_wrap_invariant_mod_two_pi(x, k):
    a, b = wrap(x), wrap(x + k * TWO_PI)
    # equal as directions (they may sit on either side of the -pi/+pi seam by rounding)
    assert abs(_ang_diff(a, b)) <= 1e-9


def test_wrap_vectorised():
    x = np.array([-10.0, -math.pi, 0.0, math.pi, 10.0])
    w = wrap(x)
    assert isinstance(w, np.ndarray)
    assert w.shape == x.shape
    assert np.all((w >= -math.pi) & (w < math.pi))
    np.testing.assert_allclose(np.cos(w), np.cos(x), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(x), atol=1e-12)
    assert w[1] == -math.pi and w[3] == -math.pi and w[2] == 0.0


@settings(max_examples=300, deadline=None)
@given(finite_angles, finite_angles)
def test_unwrap_near(angle, ref):
    u = unwrap_near(angle, ref)
    tol = 1e-12 * max(1.0, abs(angle), abs(ref))
    assert abs(u - ref) <= math.pi + tol
    turns = (u - angle) / TWO_PI
    assert abs(turns - round(turns)) <= tol


@settings(max_examples=200, deadline=None)
@given(finite_angles)
@example(0.1)
@example(1e-20)
def test_unwrap_near_is_exact_on_the_reference_branch(angle):
    # angle + 2*pi*n with n = 0: nothing to round. (src rounds through reference + pi - pi, which
    # moves e.g. 0.1 to 0.10000000000000009 and 1e-20 to 0.0.)
    assert unwrap_near(angle, angle) == angle


@settings(max_examples=200, deadline=None)
@given(finite_angles, finite_angles)
def test_angular_distance(a, b):
    d = angular_distance(a, b)
    assert 0.0 <= d <= math.pi
    assert d == pytest.approx(abs(_ang_diff(a, b)), abs=1e-9)
    assert angular_distance(b, a) == pytest.approx(d, abs=1e-9)


# ----------------------------------------------------------------------------- Arc


@settings(max_examples=200, deadline=None)
@given(arcs_st, st.floats(-20.0, 20.0))
def test_arc_contains_and_distance_to(arc, angle):
    half = 0.5 * arc.length
    off = abs(_ang_diff(angle, arc.start + half))  # angle from the arc's midpoint
    if arc.is_full or off < half - 1e-9:
        assert arc.contains(angle)
        assert arc.distance_to(angle) == 0.0
    elif off > half + 1e-9:
        assert not arc.contains(angle)
        # distance to the nearest direction of the arc, by dense sampling of the arc
        samples = arc.start + np.linspace(0.0, arc.length, 20_001)
        brute = float(np.min(np.abs(_ang_diff(angle, samples))))
        assert arc.distance_to(angle) == pytest.approx(brute, abs=arc.length / 20_000 + 1e-9)
        assert arc.distance_to(angle) == pytest.approx(off - half, abs=1e-9)
        assert arc.distance_to(angle) > 0.0


def test_arc_from_bounds():
    a = Arc.from_bounds(3.0, 4.0)
    assert a.start == pytest.approx(3.0)
    assert a.length == pytest.approx(1.0)
    b = Arc.from_bounds(5.0, 6.0)  # start is wrapped
    assert b.start == pytest.approx(5.0 - TWO_PI)
    assert Arc.from_bounds(0.0, 10.0).length == TWO_PI
    assert Arc.from_bounds(0.0, 10.0).is_full
    with pytest.raises(ValueError):
        Arc.from_bounds(1.0, 1.0)
    with pytest.raises(ValueError):
        Arc.from_bounds(1.0, 0.5)


@settings(max_examples=300, deadline=None)
@given(arcs_st, st.floats(0.0, 1.0), st.integers(-5, 5))
def test_bounds_near_contains_reference(arc, frac, turns):
    # a reference inside the arc, on an arbitrary branch
    ref = arc.start + frac * arc.length + turns * TWO_PI
    lo, hi = arc.bounds_near(ref)
    assert hi - lo == pytest.approx(arc.length, abs=1e-9)
    lo_turns = (lo - arc.start) / TWO_PI
    assert abs(lo_turns - round(lo_turns)) <= 1e-9
    assert lo - 1e-9 <= ref <= hi + 1e-9


@settings(max_examples=200, deadline=None)
@given(arcs_st, st.floats(-30.0, 30.0))
def test_bounds_near_midpoint_branch(arc, ref):
    lo, hi = arc.bounds_near(ref)
    assert abs(0.5 * (lo + hi) - ref) <= math.pi + 1e-9


# ----------------------------------------------------------------------------- union / complement


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(arc_lists)
def test_union_covers_same_directions_and_is_disjoint(arcs):
    out = union(arcs)
    for a in out:
        _assert_valid_arc(a)
    if not arcs:
        assert out == []
        return
    # disjoint: no arc starts inside (or at the end of) another
    for i, a in enumerate(out):
        for j, b in enumerate(out):
            if i != j:
                assert (b.start - a.start) % TWO_PI > a.length - 1e-12
    skip = _near_edges(arcs)
    np.testing.assert_array_equal(_covered(out)[~skip], _covered(arcs)[~skip])


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(arc_lists)
def test_complement_covers_exactly_the_rest(arcs):
    comp = complement(arcs)
    for a in comp:
        _assert_valid_arc(a)
    skip = _near_edges(arcs)
    np.testing.assert_array_equal(_covered(comp)[~skip], ~_covered(arcs)[~skip])
    # complement arcs are pairwise disjoint as well
    for i, a in enumerate(comp):
        for j, b in enumerate(comp):
            if i != j:
                assert (b.start - a.start) % TWO_PI >= a.length - 1e-12


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(arc_lists)
def test_complement_of_complement_is_union(arcs):
    cc = complement(complement(arcs))
    u = union(arcs)
    skip = _near_edges(arcs)
    np.testing.assert_array_equal(_covered(cc)[~skip], _covered(u)[~skip])
    assert len(cc) == len(u)


def test_full_and_empty_cases():
    assert union([]) == []
    assert complement([]) == [FULL_CIRCLE]
    assert union([FULL_CIRCLE]) == [FULL_CIRCLE]
    assert union([Arc(0.5, 1.0), Arc(1.0, TWO_PI)]) == [FULL_CIRCLE]
    assert complement([FULL_CIRCLE]) == []
    assert complement([Arc(0.3, TWO_PI)]) == []
    # arcs that together go all the way round
    whole = union([Arc(-3.0, 2.5), Arc(-1.0, 2.0), Arc(0.5, 3.0), Arc(3.0, 0.5)])
    assert len(whole) == 1 and whole[0].is_full
    assert complement([Arc(-3.0, 2.5), Arc(-1.0, 2.0), Arc(0.5, 3.0), Arc(3.0, 0.5)]) == []
    # one arc: its complement is the rest of the circle
    (rest,) = complement([Arc(1.0, 2.0)])
    assert rest.start == pytest.approx(3.0)
    assert rest.length == pytest.approx(TWO_PI - 2.0)


def test_union_merges_across_the_seam():
    # an arc that runs past +pi into the arc starting just after -pi
    out = union([Arc(3.0, 0.5), Arc(-3.0, 0.5)])
    assert len(out) == 1
    assert out[0].start == pytest.approx(3.0)
    assert out[0].length == pytest.approx(0.5 + (-2.5 + TWO_PI - 3.5))
    # overlapping and touching arcs merge, separate ones stay apart
    out = union([Arc(0.0, 1.0), Arc(1.0, 1.0), Arc(0.5, 0.2), Arc(-2.0, 0.5)])
    assert sorted((round(a.start, 12), round(a.length, 12)) for a in out) == [(-2.0, 0.5), (0.0, 2.0)]


# ----------------------------------------------------------------------------- nearest_arc


@settings(max_examples=300, deadline=None)
@given(arc_lists, st.floats(-10.0, 10.0))
def test_nearest_arc(arcs, angle):
    got = nearest_arc(arcs, angle)
    if not arcs:
        assert got is None
        return
    assert got is not None
    assert any(got is a for a in arcs)

    def dist(a: Arc) -> float:  # independent of Arc.distance_to
        if a.is_full:
            return 0.0
        half = 0.5 * a.length
        return max(0.0, abs(float(_ang_diff(angle, a.start + half))) - half)

    # keep away from arc edges, where "inside" vs "just outside" is decided by rounding
    assume(
        all(
            a.is_full or abs(abs(float(_ang_diff(angle, a.start + 0.5 * a.length))) - 0.5 * a.length)
            > 1e-9
            for a in arcs
        )
    )
    dists = [dist(a) for a in arcs]
    assert dist(got) <= min(dists) + 1e-9
    strictly_inside = [
        a.is_full or abs(float(_ang_diff(angle, a.start + 0.5 * a.length))) < 0.5 * a.length - 1e-9
        for a in arcs
    ]
    if any(strictly_inside):
        assert got.contains(angle)


def test_nearest_arc_prefers_containing_arc():
    near_edge = Arc(0.0, 0.1)  # its end is 0.05 from the angle
    holder = Arc(0.15, 1.0)  # contains the angle
    assert nearest_arc([near_edge, holder], 0.5) is holder
    assert nearest_arc([near_edge, holder], 0.12) in (near_edge, holder)
    a, b = Arc(-1.0, 0.5), Arc(2.0, 0.5)
    assert nearest_arc([a, b], 0.0) is a  # 0.5 from a's end, 2.0 from b's start
    assert nearest_arc([a, b], 3.0) is b  # 0.5 from b's end
    assert nearest_arc([a, b], -2.8) is b  # across the seam: 0.98 from b's end, 1.8 from a's start


def _arc(lo: float, hi: float) -> Arc:
    return Arc.from_bounds(lo, hi)


def test_channel_prefers_the_longer_chain_then_the_goal():
    from fpmpc.model.angles import channel

    near_goal, away = _arc(-0.2, 0.2), _arc(2.0, 3.0)
    # the arc at the goal leads nowhere after step 1; the one away continues to the end
    arcs = [[near_goal, away], [near_goal, away], [away], [away]]
    chosen = channel(arcs, 0.0)
    assert chosen == [away, away, away, away]
    # with chains of one step counting as long enough, the arc nearest the goal is kept,
    # and past the dead end the steps get after_break
    full = Arc(-math.pi, 2 * math.pi)
    chosen = channel(arcs, 0.0, after_break=full, enough=1)
    assert chosen == [near_goal, near_goal, full, full]



@settings(max_examples=300, deadline=None)
@given(arcs_st, arcs_st)
@example(Arc.from_bounds(-0.009, 3.1325), Arc.from_bounds(3.1325, 2 * math.pi - 0.009))
def test_arcs_overlap_exactly_when_their_intersection_keeps_a_piece(a, b):
    """The channel links two steps' arcs by ``overlaps`` and then bounds the step by their
    intersection, so the two must agree: arcs touching end to end (two complementary half-planes,
    the example) do not overlap, and a chain does not continue through them."""
    assert overlaps(a, b) == bool(intersection([a], [b])) == overlaps(b, a)


def test_a_channel_stops_where_consecutive_arcs_only_touch():
    from fpmpc.model.angles import channel

    upper, lower = _arc(-0.009, 3.1325), _arc(3.1325, 2 * math.pi - 0.009)
    full = Arc(-math.pi, 2 * math.pi)
    assert channel([[upper], [upper], [lower], [lower]], 1.0, after_break=full) == [upper, upper,
                                                                                   full, full]

def test_channel_first_step_must_be_reachable_when_possible():
    from fpmpc.model.angles import channel

    a, b = _arc(-0.2, 0.2), _arc(1.0, 1.4)
    chosen = channel([[a, b], [a, b]], 0.0, first_near=(1.2, 0.0))
    assert chosen == [b, b]
    # nothing reachable: every arc of step 0 is a candidate again
    chosen = channel([[a, b], [a, b]], 0.0, first_near=(-2.0, 0.0))
    assert chosen == [a, a]


def test_channel_first_link_must_be_reachable_not_only_the_first_arc():
    """Step 1 is bounded by the directions common to the arcs of steps 0 and 1. The arc behind
    comes within reach at step 0 (its end, -1.283 rad, is 0.99 rad from the centre), but its link
    ends at -1.403 rad, 1.11 rad away: with a reach of 1.0 rad the chain ahead is taken even though
    the one behind is longer; with 1.2 rad the longer chain is."""
    from fpmpc.model.angles import channel

    ahead0, ahead1 = _arc(-0.1, 0.3), _arc(-0.08, 0.35)
    behind0, behind1 = _arc(2.3, 5.0), _arc(2.45, 4.88)
    arcs = [[ahead0, behind0], [ahead1, behind1], [behind1], [behind1]]
    assert channel(arcs, 0.0, first_near=(-0.29, 1.0)) == [ahead0, ahead1, None, None]
    assert channel(arcs, 0.0, first_near=(-0.29, 1.2)) == [behind0, behind1, behind1, behind1]
    # an arc that nothing in step 1 overlaps bounds step 1 by itself: it counts when within reach
    lone, other = _arc(0.0, 0.4), _arc(2.0, 2.5)
    assert channel([[lone, other], [other]], 0.0, first_near=(0.2, 0.1)) == [lone, None]
