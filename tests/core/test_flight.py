import warnings

import numpy as np
import pytest

from fdtool import Channel, DataQualityWarning, FdtoolError, FlightData, MappingError


def _flight():
    t1 = np.arange(0, 10, 0.01)
    t2 = np.arange(0, 10, 0.1)
    return FlightData(
        [Channel("fast", t1, np.sin(t1), "rad"), Channel("slow", t2, 2 * t2, "m")],
        meta={"path": "/x/flight42.csv", "format": "csv"},
    )


def test_basic_properties():
    f = _flight()
    assert f.names == ["fast", "slow"]
    assert f.flight_id == "flight42"
    assert f["fast"].rate_hz == pytest.approx(100.0)
    assert f["slow"].rate_hz == pytest.approx(10.0)
    assert not f.is_uniform
    with pytest.raises(FdtoolError, match="resample"):
        _ = f.time
    with pytest.raises(MappingError, match="'nope'"):
        f["nope"]


def test_arrays_are_read_only():
    f = _flight()
    with pytest.raises(ValueError):
        f["fast"].values[0] = 1.0


def test_resample_linear_is_exact_for_lines_and_keeps_history():
    f = _flight()
    g = f.resample(50.0)
    assert g.is_uniform
    assert g.dt == pytest.approx(0.02)
    np.testing.assert_allclose(g.values("slow"), 2 * g.time, atol=1e-12)
    assert g.history[-1].name == "resample"
    assert g.history[-1].params["rate_hz"] == 50.0


def test_resample_previous_holds():
    t = np.array([0.0, 1.0, 2.0])
    f = FlightData([Channel("d", t, [0.0, 1.0, 2.0], "1")])
    g = f.resample(4.0, method="previous")
    np.testing.assert_array_equal(g.values("d"), [0, 0, 0, 0, 1, 1, 1, 1, 2])


def test_slow_channel_and_gap_warnings_name_the_channel():
    f = _flight()
    with pytest.warns(DataQualityWarning, match="'slow'.*10 Hz"):
        f.resample(100.0, band_hz=3.0)
    t = np.r_[np.arange(0, 5, 0.1), np.arange(8, 10, 0.1)]
    g = FlightData([Channel("gappy", t, t, "m")])
    with pytest.warns(DataQualityWarning, match="'gappy' has 1 gap"):
        g.resample(10.0)


def test_no_warning_when_clean():
    f = _flight()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        f.resample(20.0, names=["fast"], band_hz=3.0)


def test_bad_resample_arguments():
    f = _flight()
    with pytest.raises(FdtoolError, match="rate_hz"):
        f.resample(0)
    with pytest.raises(FdtoolError, match="method"):
        f.resample(10, method="spline9")


def test_mismatched_lengths_rejected():
    with pytest.raises(FdtoolError, match="equal length"):
        Channel("x", [0.0, 1.0], [1.0], "m")
