"""Estimation windows (fdtool.maneuvers.windows): maneuvers plus their free response."""

from __future__ import annotations

import pytest

from fdtool.maneuvers.windows import GUARD_S, estimation_windows


def test_extended_by_free_response():
    assert estimation_windows([(3.0, 5.0), (20.0, 24.0)], 6.0, 60.0) == [(3.0, 11.0), (20.0, 30.0)]


def test_zero_leaves_ranges_unchanged():
    r = [(3.0, 5.0), (5.2, 9.0), (30.0, 40.0)]
    assert estimation_windows(r, 0.0, 40.0) == r


def test_stops_guard_before_next_maneuver():
    w = estimation_windows([(3.0, 5.0), (8.0, 10.0)], 6.0, 60.0)
    assert w[0] == (3.0, 8.0 - GUARD_S) and w[1] == (8.0, 16.0)
    assert estimation_windows([(3.0, 5.0), (8.0, 10.0)], 6.0, 60.0, guard_s=1.0)[0] == (3.0, 7.0)


def test_never_past_flight_end():
    assert estimation_windows([(30.0, 38.0)], 6.0, 40.0) == [(30.0, 40.0)]
    assert estimation_windows([(30.0, 40.0)], 6.0, 40.0) == [(30.0, 40.0)]


def test_unsorted_input_keeps_order():
    w = estimation_windows([(20.0, 22.0), (3.0, 5.0), (9.0, 10.0)], 6.0, 30.0)
    assert w == [(20.0, 28.0), (3.0, 8.5), (9.0, 16.0)]


def test_never_shrinks_when_next_is_close_or_overlapping():
    # next maneuver starts within the guard: no extension, but never shorter than the maneuver
    assert estimation_windows([(3.0, 5.0), (5.2, 9.0)], 6.0, 60.0)[0] == (3.0, 5.0)
    # an overlapping maneuver on the other axis that runs on past this one's end: not extended
    assert estimation_windows([(3.0, 8.0), (6.0, 12.0)], 6.0, 60.0) == [(3.0, 8.0), (6.0, 18.0)]
    # one lying inside another does not stop the outer one
    assert estimation_windows([(3.0, 12.0), (5.0, 7.0)], 4.0, 60.0) == [(3.0, 16.0), (5.0, 7.0)]


def test_only_flagged_ranges_grow_but_all_bound():
    # the second range (manual) stays as given and still stops the first one
    w = estimation_windows([(3.0, 5.0), (9.0, 11.0)], 6.0, 60.0, extend=[True, False])
    assert w == [(3.0, 8.5), (9.0, 11.0)]
    assert estimation_windows([(3.0, 5.0)], 6.0, 60.0, extend=False) == [(3.0, 5.0)]


@pytest.mark.parametrize("kw, msg", [
    (dict(free_response_s=-1.0), "free_response_s"),
    (dict(free_response_s=float("nan")), "free_response_s"),
    (dict(guard_s=-0.1), "guard_s"),
    (dict(extend=[True, False]), "flags"),
])
def test_bad_arguments(kw, msg):
    args = dict(ranges=[(3.0, 5.0)], free_response_s=6.0, t_end=60.0)
    args.update(kw)
    with pytest.raises(ValueError, match=msg):
        estimation_windows(**args)


def test_empty_range_rejected():
    with pytest.raises(ValueError, match="empty"):
        estimation_windows([(5.0, 5.0)], 6.0, 60.0)
