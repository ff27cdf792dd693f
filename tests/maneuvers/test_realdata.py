"""Real flights (Jategaonkar's ATTAS and HFB-320 data): maneuvers found on the right axis."""

from __future__ import annotations

import pytest

from fdtool.maneuvers import detect_maneuvers

from .realdata import ATTAS, HFB320, attas, hfb320

pytestmark = pytest.mark.realdata


def _data(flight_data_dir, name):
    p = flight_data_dir / "jategaonkar" / name
    if not p.exists():
        pytest.skip(f"{p} not found")
    return p


@pytest.mark.parametrize("name", ["fAttasElv1.mat", "fAttasElv2.mat"])
def test_attas_elevator_3211(flight_data_dir, name):
    segs = detect_maneuvers(attas(_data(flight_data_dir, name)), ATTAS)
    assert segs and all(s.axis == "longitudinal" and s.controls == ("de",) for s in segs)
    first = segs[0]
    assert first.kind == "3-2-1-1" and first.rating in ("usable", "good")
    assert 3.0 < first.t_start < 7.0 and 11.0 < first.t_end < 15.0


def test_attas_aileron_bank_to_bank(flight_data_dir):
    segs = detect_maneuvers(attas(_data(flight_data_dir, "fAttasAil1.mat")), ATTAS)
    lat = [s for s in segs if s.axis == "lateral"]
    assert len(lat) == 1 and lat[0].controls == ("da",) and lat[0].rating != "poor"
    # the roll rate reaches ±30 deg/s: the dominant response is in the band
    assert 0.1 < lat[0].dominant_freq_hz < 1.0
    # the predicted standard errors say what the maneuver can pin down: aileron yes, rudder not moved
    assert lat[0].predicted_stderr["Cl_da"] < 0.01 and lat[0].predicted_stderr["Cl_dr"] == float("inf")


def test_attas_rudder_doublet(flight_data_dir):
    segs = detect_maneuvers(attas(_data(flight_data_dir, "fAttasRud1.mat")), ATTAS)
    assert len(segs) == 1
    s = segs[0]
    assert s.axis == "lateral" and s.controls == ("dr",) and s.kind == "doublet"


def test_attas_aileron_then_rudder_across_time_jump(flight_data_dir):
    segs = detect_maneuvers(attas(_data(flight_data_dir, "fAttasAilRud1.mat")), ATTAS)
    rud = detect_maneuvers(attas(_data(flight_data_dir, "fAttasRud1.mat")), ATTAS)[0]
    assert all(s.axis == "lateral" for s in segs)
    assert segs[0].controls == ("da",) and all(s.controls == ("dr",) for s in segs[1:])
    # the rudder record starts 60.08 s after the aileron record (30 s of data plus the 30 s time jump);
    # the rudder doublet sits where it does in fAttasRud1 (the pilot's rudder return after it may
    # come out as a pulse of its own here)
    doublet = segs[1]
    assert doublet.kind == "doublet"
    assert doublet.t_start - 60.08 == pytest.approx(rud.t_start, abs=0.5)


def test_hfb320_3211_then_pulse(flight_data_dir):
    segs = detect_maneuvers(hfb320(_data(flight_data_dir, "hfb320_1_10.asc")), HFB320)
    assert segs and all(s.axis == "longitudinal" for s in segs)
    assert segs[0].kind == "3-2-1-1" and segs[0].rating in ("usable", "good")
    assert segs[0].t_end < 15.0
    assert all(s.kind == "pulse" for s in segs[1:]) and len(segs) >= 2
