"""The shared conformance check against every reader, on files the tests write."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.io import read

from . import makers
from .conformance import check_reader


def _path(kind, tmp_path):
    if kind == "csv":
        return makers.make_csv(tmp_path / "c.csv"), "csv"
    if kind == "parquet":
        return makers.make_parquet(tmp_path / "p.parquet"), "parquet"
    if kind == "mcap-json":
        return makers.make_json_mcap(tmp_path / "j.mcap"), "mcap"
    if kind == "mcap-ros2":
        return makers.make_ros2_mcap(tmp_path / "r.mcap")[0], "mcap"
    if kind == "ulog":
        pytest.importorskip("pyulog")
        return makers.make_ulog(tmp_path / "u.ulg")[0], "ulog"
    if kind == "dataflash":
        pytest.importorskip("pymavlink")
        return makers.make_dataflash(tmp_path / "d.bin")[0], "dataflash"
    raise AssertionError(kind)


@pytest.mark.parametrize("kind", ["csv", "parquet", "mcap-json", "mcap-ros2", "ulog", "dataflash"])
def test_conformance(kind, tmp_path):
    path, fmt = _path(kind, tmp_path)
    check_reader(path, fmt)


@pytest.mark.parametrize("kind, suffix", [("mcap-json", ".dat"), ("parquet", ".data"), ("ulog", ".log"),
                                          ("dataflash", ".raw"), ("csv", ".log")])
def test_format_from_magic_bytes(kind, suffix, tmp_path):
    path, fmt = _path(kind, tmp_path)
    other = path.with_suffix(suffix)
    other.write_bytes(path.read_bytes())
    f = read(other)
    assert f.meta["format"] == fmt
    assert f.names == read(path).names


def test_raw_clock_recoverable(tmp_path):
    path, tr = _path("ulog", tmp_path)
    f = read(path)
    t = f["vehicle_attitude/rollspeed"].time
    raw_us = (f.meta["ulog"]["clock_t0_ns"] + np.round(t * 1e9).astype(np.int64)) // 1000
    np.testing.assert_array_equal(raw_us, makers.make_ulog(tmp_path / "again.ulg")[1]["t_att_us"])
