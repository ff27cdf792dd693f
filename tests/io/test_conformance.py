"""The shared conformance check against every reader, on files the tests write."""

from __future__ import annotations

import pytest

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
