"""The real flights in ../shared/flight-data through fdtool.read (skipped when the folder is absent)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fdtool import DataQualityWarning
from fdtool.io import read

from .conformance import check_reader

pytestmark = pytest.mark.realdata

CUB = "cubs2/cub_stabilize_2025_11_13.mcap"


@pytest.fixture(scope="module")
def cub(flight_data_dir):
    return read(flight_data_dir / CUB)


def test_cubs2_channels_and_rates(cub):
    assert cub.meta["format"] == "mcap"
    pose = cub["/cub1/pose/pose.position.x"]
    assert pose.samples == 19703
    assert pose.rate_hz == pytest.approx(100.0, rel=0.01)  # median dt 10.04 ms
    assert pose.unit == "m" and cub["/cub1/pose/pose.orientation.w"].unit == "1"
    joy = [cub[f"/cub1/joy_serial_status/data[{i}]"] for i in range(5)]
    assert all(j.samples == 1555 for j in joy)
    assert joy[0].rate_hz == pytest.approx(10.0, rel=0.05)
    assert cub.duration == pytest.approx(198.0, abs=0.1)
    x = pose.values
    assert -8.6 < x.min() < -8.4 and 21.8 < x.max() < 22.0
    z = cub["/cub1/pose/pose.position.z"].values
    assert 1.1 < z.min() and z.max() < 3.6
    q = np.column_stack([cub[f"/cub1/pose/pose.orientation.{k}"].values for k in "xyzw"])
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-3)
    assert cub.meta["mcap"]["topics"]["/cub1/pose"]["decode"] == "columnar-cdr"
    assert cub.meta["mcap"]["topics"]["/cub1/joy_serial_status"]["decode"] == "columnar-cdr"
    assert cub.meta["mcap"]["topics"]["/cub1/pose"]["text"]["header.frame_id"] == "qualisys"
    assert cub.meta["start_time_ns"] > 1.7e18


def test_cubs2_header_stamp_vs_log_time(cub):
    lt = cub["/cub1/pose/log_time"]  # time base = header stamp; values = log time
    d = lt.values - lt.time
    assert np.abs(d).max() < 1e-3
    assert lt.time[0] == 0.0 or cub["/cub1/joy_serial_status/data[0]"].time[0] == 0.0


def test_cubs2_fast_equals_library(flight_data_dir, cub):
    slow = read(flight_data_dir / CUB, fast=False)
    assert slow.names == cub.names
    for c in cub:
        np.testing.assert_array_equal(c.values, slow[c.name].values)
        np.testing.assert_array_equal(c.time, slow[c.name].time)


def test_cubs2_conformance(flight_data_dir):
    check_reader(flight_data_dir / CUB, "mcap")


def test_alfa_multi_csv(flight_data_dir):
    folder = flight_data_dir / "alfa"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataQualityWarning)  # frame_id text columns
        f = read(folder)
        g = read(sorted(folder.glob("*.csv")))
        h = read(str(folder / "*.csv"))
    assert f.names == g.names == h.names
    assert f.meta["start_time_ns"] == pytest.approx(1531943810.82e9, abs=0.01e9)
    assert f.duration == pytest.approx(132.4, abs=0.2)
    gx = f["/mavros/imu/data_raw/angular_velocity.x"]
    assert gx.rate_hz == pytest.approx(10.0, rel=0.05)
    assert f["/mavros/nav_info/airspeed/measured"].rate_hz == pytest.approx(19.4, rel=0.05)
    assert f["/mavros/nav_info/roll/measured"].rate_hz == pytest.approx(20.0, rel=0.05)
    assert f["/mavctrl/rpy/x"].rate_hz == pytest.approx(50.0, rel=0.05)
    az = f["/mavros/imu/data_raw/linear_acceleration.z"].values
    assert 8.0 < np.median(az) < 11.0  # ROS FLU: +g up in level flight
    # one time base for all topics: the failure flag rises at t = 116.31 s after the common t0
    fail = f["/failure_status/engines/data"]
    assert fail.time[0] == pytest.approx(116.31, abs=0.05)
    assert min(c.time[0] for c in f) == 0.0
    # throttle PWM ~1390 us before the engine cut, ~1100 us after
    thr = f["/mavros/rc/out/channels2"]
    before = thr.values[thr.time < 110].mean()
    after = thr.values[thr.time > 118].mean()
    assert 1300 < before < 1500 and after < 1200


def test_alfa_single_topic_and_header_stamp(flight_data_dir):
    p = next((flight_data_dir / "alfa").glob("*mavros-imu-data_raw.csv"))
    with pytest.warns(DataQualityWarning, match="frame_id"):
        f = read(p)
    assert "field.angular_velocity.x" in f
    st = f["field.header.stamp"]
    # stamp (sensor clock) and receive time differ by less than 50 ms
    assert np.abs(st.values - st.time).max() < 0.05
