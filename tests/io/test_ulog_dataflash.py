"""PX4 ULog and ArduPilot DataFlash readers on small files written by the tests."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from fdtool import ReaderError
from fdtool.io import read

from . import makers
from .conformance import check_reader


# --------------------------------------------------------------------------- ULog
@pytest.fixture()
def ulog_file(tmp_path):
    pytest.importorskip("pyulog")
    return makers.make_ulog(tmp_path / "flight.ulg")


def test_ulog_channels_values_and_time_bases(ulog_file):
    path, tr = ulog_file
    f = read(path)
    assert f.meta["format"] == "ulog"
    for k in range(4):
        np.testing.assert_array_equal(f[f"vehicle_attitude/q[{k}]"].values, tr["q"][:, k].astype(np.float64))
    np.testing.assert_array_equal(f["airspeed/true_airspeed_m_s"].values, tr["v"].astype(np.float64))
    np.testing.assert_array_equal(f["airspeed_1/true_airspeed_m_s"].values, tr["v2"].astype(np.float64))
    t0 = min(tr["t_att_us"][0], tr["t_air_us"][0])
    np.testing.assert_allclose(f["vehicle_attitude/rollspeed"].time, (tr["t_att_us"] - t0) * 1e-6, atol=1e-12)
    np.testing.assert_allclose(f["airspeed_1/confidence"].time, (tr["t_air_us"] + 1 - t0) * 1e-6, atol=1e-12)
    assert f["vehicle_attitude/rollspeed"].rate_hz == pytest.approx(250.0)
    assert f["airspeed/true_airspeed_m_s"].rate_hz == pytest.approx(40.0)
    assert f["airspeed/true_airspeed_m_s"].unit == "m/s" and f["vehicle_attitude/rollspeed"].unit == "rad/s"
    assert not any("padding" in n or n.endswith("/timestamp") for n in f.names)
    m = f.meta["ulog"]
    assert m["parameters"] == {"MPC_XY_VEL_MAX": 12.5}
    assert m["messages"][0]["message"] == "takeoff detected"
    assert m["info"]["sys_name"].startswith("PX4")
    assert f.meta["start_time_ns"] is None  # time since boot


def test_ulog_conformance(ulog_file):
    check_reader(ulog_file[0], "ulog")


def test_ulog_bad_input(tmp_path, ulog_file, monkeypatch):
    bad = tmp_path / "bad.ulg"
    bad.write_bytes(b"NotULog" + bytes(40))
    with pytest.raises(ReaderError, match="not a ULog file"):
        read(bad)
    cut = tmp_path / "cut.ulg"
    cut.write_bytes(ulog_file[0].read_bytes()[:20])
    with pytest.raises(ReaderError, match=str(cut)):
        read(cut)
    monkeypatch.setitem(sys.modules, "pyulog", None)  # as if the extra were not installed
    with pytest.raises(ReaderError, match=r"'ulog' extra: pip install 'fdtool\[ulog\]'"):
        read(ulog_file[0])


# --------------------------------------------------------------------------- DataFlash
@pytest.fixture()
def bin_file(tmp_path):
    pytest.importorskip("pymavlink")
    return makers.make_dataflash(tmp_path / "flight.bin")


@pytest.mark.parametrize("variant", [False, True])
def test_dataflash_fmt_driven_decode(tmp_path, variant):
    pytest.importorskip("pymavlink")
    path, tr = makers.make_dataflash(tmp_path / "f.bin", variant=variant)
    f = read(path)
    assert f.meta["format"] == "dataflash"
    for inst in (0, 1):
        for k, ax in enumerate("XYZ"):
            np.testing.assert_array_equal(f[f"IMU[{inst}]/Gyr{ax}"].values, tr["gyro"][inst, :, k].astype(np.float64))
            np.testing.assert_array_equal(f[f"IMU[{inst}]/Acc{ax}"].values, tr["acc"][inst, :, k].astype(np.float64))
        assert f[f"IMU[{inst}]/GyrX"].unit == "rad/s" and f[f"IMU[{inst}]/AccZ"].unit == "m/s^2"
    # centidegrees in the file (format 'c'), degrees out
    np.testing.assert_allclose(f["ATT/Roll"].values, tr["roll_deg"][::2], rtol=0, atol=1e-12)
    assert f["ATT/Roll"].unit == "deg"
    t0 = tr["t_us"][0]
    np.testing.assert_allclose(f["IMU[1]/GyrX"].time, (tr["t_us"] + 1 - t0) * 1e-6, atol=1e-12)
    assert f["IMU[0]/GyrX"].rate_hz == pytest.approx(100.0) and f["ATT/Roll"].rate_hz == pytest.approx(50.0)
    assert f.meta["dataflash"]["parameters"] == {"ARSPD_FBW_MIN": 9.0}
    assert f.meta["dataflash"]["messages"][0]["message"] == "ArduPlane V4.5.0"
    if variant:
        assert "IMU[0]/T" in f


def test_dataflash_conformance(bin_file):
    check_reader(bin_file[0], "dataflash")


def test_dataflash_chatter_never_reaches_stdout(bin_file, capfd):
    read(bin_file[0])  # the file has junk bytes: pymavlink reports 'bad header'
    out, err = capfd.readouterr()
    assert out == ""
    assert "bad header" in err


def test_dataflash_info_json_stdout_is_clean(bin_file):
    res = subprocess.run([sys.executable, "-m", "fdtool", "info", "--json", str(bin_file[0])],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["format"] == "dataflash" and any(c["name"] == "IMU[1]/GyrZ" for c in d["channels"])


def test_dataflash_bad_input(tmp_path, bin_file, monkeypatch):
    bad = tmp_path / "bad.bin"
    bad.write_bytes(b"\x00\x01" + bytes(100))
    with pytest.raises(ReaderError, match="not an ArduPilot DataFlash log"):
        read(bad)
    monkeypatch.setitem(sys.modules, "pymavlink.DFReader", None)
    with pytest.raises(ReaderError, match=r"'dataflash' extra"):
        read(bin_file[0])


def test_start_time_from_gps(tmp_path):
    pytest.importorskip("pyulog")
    pytest.importorskip("pymavlink")
    utc_us = 1_700_000_000_000_000
    path, tr = makers.make_ulog(tmp_path / "g.ulg", gps_utc_us=utc_us)
    f = read(path)
    # t = 0 is the earliest sample (attitude, 5 ms after the log start); UTC at log start = utc_us
    t0_us = min(tr["t_att_us"][0], tr["t_air_us"][0])
    assert f.meta["start_time_ns"] == (utc_us + t0_us - 1_000_000) * 1000
    assert read(makers.make_ulog(tmp_path / "nogps.ulg")[0]).meta["start_time_ns"] is None
    # DataFlash: GPS week 2288, 100 s into the week at the first IMU sample
    path, tr = makers.make_dataflash(tmp_path / "g.bin", gps_week_ms=(2288, 100_000), junk=False)
    f = read(path)
    expect = (315_964_800 + 2288 * 604_800 + 100 - 18) * 10**9 - 7_000  # GPS stamps are 7 us after the IMU ones
    assert f.meta["start_time_ns"] == expect
