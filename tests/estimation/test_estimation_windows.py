"""estimate() fits detected maneuvers over their estimation window (maneuver + free response)."""

from __future__ import annotations

import pytest

from fdtool.errors import ConfigError
from fdtool.estimation import estimate
from fdtool.estimation.api import estimation_ranges
from fdtool.maneuvers import Segment
from fdtool.settings import EstimationSettings

from .helpers import simulate


def _seg(a: float, b: float, axis: str = "lateral", kind: str = "doublet") -> Segment:
    return Segment(a, b, axis, kind, controls=("da",), rating="good")


@pytest.fixture(scope="module")
def flight():
    fl, ac, th = simulate(3, duration=30.0)
    return fl, ac


def test_detected_segments_extended_manual_and_pairs_not(flight):
    fl, ac = flight
    segs = [_seg(2.0, 6.0), _seg(9.0, 12.0, kind="manual"), (14.0, 16.0), _seg(20.0, 24.0, "longitudinal")]
    st = EstimationSettings(free_response_s=6.0)
    w = estimation_ranges(fl, segs, st)
    # 2-6 s stops 0.5 s before the manual segment; the manual one and the pair stay as given;
    # the last one stops at the flight's end
    assert w[0] == (2.0, 8.5) and w[1] == (9.0, 12.0) and w[2] == (14.0, 16.0)
    assert w[3] == (20.0, pytest.approx(fl.t_end))
    assert estimation_ranges(fl, segs, EstimationSettings(free_response_s=0.0)) == [
        (2.0, 6.0), (9.0, 12.0), (14.0, 16.0), (20.0, 24.0)]
    # a Segment as a mapping (Segment.to_dict) is detected too
    assert estimation_ranges(fl, [_seg(2.0, 6.0).to_dict()], st) == [(2.0, 12.0)]


def test_results_report_the_ranges_fitted(flight):
    fl, ac = flight
    segs = [_seg(2.0, 6.0), _seg(12.0, 15.0, "longitudinal")]
    res = estimate(fl, ac, segs, EstimationSettings(methods=("ee",), free_response_s=4.0))
    lat = next(r for r in res if r.model == "Cl")
    lon = next(r for r in res if r.model == "Cm")
    assert lat.segments == ((2.0, 10.0),) and lon.segments == ((12.0, 19.0),)
    assert lat.fit["n"] == pytest.approx(8.0 / fl.dt + 1, abs=1)
    off = estimate(fl, ac, segs, EstimationSettings(methods=("ee",), free_response_s=0.0))
    assert next(r for r in off if r.model == "Cl").segments == ((2.0, 6.0),)


def test_bad_free_response_setting(flight):
    fl, ac = flight
    with pytest.raises(ConfigError, match="free_response_s"):
        estimate(fl, ac, [_seg(2.0, 6.0)], EstimationSettings(free_response_s=-1.0))


def test_manual_segments_fitted_as_given(flight):
    """--segment / [maneuvers] segments arrive as kind="manual" Segments (manual_segments): never extended."""
    from fdtool.maneuvers import manual_segments

    fl, ac = flight
    segs = manual_segments([(2.0, 6.0), (12.0, 15.0)], fl, ac)
    assert {s.kind for s in segs} == {"manual"}
    res = estimate(fl, ac, segs, EstimationSettings(methods=("ee",), free_response_s=6.0))
    assert {r.segments for r in res} <= {((2.0, 6.0), (12.0, 15.0)), ((2.0, 6.0),), ((12.0, 15.0),)}
