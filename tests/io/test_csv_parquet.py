"""CSV / TSV and Parquet readers: time columns, unit headers, multi-file flights."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool import DataQualityWarning, apply_mapping
from fdtool.io import read
from fdtool.io.csv import split_header


@pytest.mark.parametrize("col, expected", [
    ("alpha [deg]", ("alpha", "deg")), ("q (deg/s)", ("q", "deg/s")), ("V", ("V", "")),
    ("data[3]", ("data[3]", "")), ("data[3] [rad]", ("data[3]", "rad")), ("time [s]", ("time", "s")),
    ("  ax [g] ", ("ax", "g")),
])
def test_split_header(col, expected):
    assert split_header(col) == expected


def test_canonical_columns_map_without_a_map(tmp_path):
    p = tmp_path / "canon.csv"
    p.write_text("time [s],alpha [deg],q [deg/s],V [ft/s],ax [g],de [deg],qbar [psf]\n"
                 "0,2,10,100,1,1,50\n0.02,3,20,110,0.5,-1,60\n")
    m = apply_mapping(read(p))
    np.testing.assert_allclose(m["alpha"].values, np.deg2rad([2, 3]))
    np.testing.assert_allclose(m["q"].values, np.deg2rad([10, 20]))
    np.testing.assert_allclose(m["V"].values, [30.48, 33.528])
    np.testing.assert_allclose(m["ax"].values, [9.80665, 4.903325])
    np.testing.assert_allclose(m["qbar"].values, [50 * 47.880258889, 60 * 47.880258889], rtol=1e-6)


def test_unit_row_and_tsv(tmp_path):
    p = tmp_path / "two_rows.tsv"
    p.write_text("T\tALPHA\tQ\ns\tdeg\tdeg/s\n0\t1\t2\n0.1\t3\t4\n", encoding="utf-8")
    f = read(p, time_column="T")
    assert f["ALPHA"].unit == "deg" and f["Q"].unit == "deg/s"
    np.testing.assert_array_equal(f["Q"].values, [2, 4])
    np.testing.assert_allclose(f["Q"].time, [0, 0.1])


def test_semicolon_and_paren_units(tmp_path):
    p = tmp_path / "semi.csv"
    p.write_text("t (s);p (rad/s);r (rad/s)\n0;1;2\n0.5;3;4\n")
    f = read(p)
    assert f.names == ["p", "r"] and f["p"].unit == "rad/s"


@pytest.mark.parametrize("header, scale, epoch", [
    ("time [ms]", 1e-3, False), ("TimeUS", 1e-6, False), ("timestamp", 1e-9, True), ("time", 1e-6, True),
])
def test_time_units_by_name_unit_and_magnitude(tmp_path, header, scale, epoch):
    base = {1e-3: 0, 1e-6: 0, 1e-9: 1_600_000_000_000_000_000}[scale]
    if header == "time":  # µs epoch, found by magnitude
        base = 1_600_000_000_000_000
    rows = [f"{base + k * 20_000 if scale < 1e-3 else k * 20},{k}" for k in range(5)]
    if scale == 1e-9:
        rows = [f"{base + k * 20_000_000},{k}" for k in range(5)]
    p = tmp_path / "t.csv"
    p.write_text(f"{header},x\n" + "\n".join(rows) + "\n")
    f = read(p)
    np.testing.assert_allclose(f["x"].time, np.arange(5) * 0.02, atol=1e-12)
    if epoch:
        assert f.meta["start_time_ns"] == base * (1 if scale == 1e-9 else 1000)
    else:
        assert f.meta["start_time_ns"] is None


def test_empty_cells_are_missing_samples(tmp_path):
    p = tmp_path / "wide.csv"
    p.write_text("time,fast,slow\n0,1,10\n0.1,2,\n0.2,3,\n0.3,4,13\n")
    f = read(p)
    np.testing.assert_allclose(f["slow"].time, [0, 0.3])
    assert f["slow"].meta["missing_rows"] == 2
    assert f["fast"].samples == 4


def test_multi_file_topics_and_alignment(tmp_path):
    (tmp_path / "run7-imu-raw.csv").write_text(
        "%time,field.header.stamp,field.header.frame_id,field.x\n"
        "1700000000100000000,1700000000099000000,base,1\n1700000000200000000,1700000000199000000,base,2\n")
    (tmp_path / "run7-airspeed.csv").write_text("%time,field.measured\n1700000000000000000,20\n1700000000500000000,21\n")
    with pytest.warns(DataQualityWarning, match="frame_id"):
        f = read(tmp_path)
    assert sorted(f.names) == ["/airspeed/measured", "/imu/raw/header.stamp", "/imu/raw/x"]
    np.testing.assert_allclose(f["/imu/raw/x"].time, [0.1, 0.2])
    np.testing.assert_allclose(f["/imu/raw/header.stamp"].values, [0.099, 0.199], atol=1e-12)
    assert f.meta["start_time_ns"] == 1_700_000_000_000_000_000
    assert f.flight_id == "run7"
    assert len(f.meta["csv"]["files"]) == 2


def test_parquet_units_from_field_metadata_and_names(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    t = pa.table({"time": [0.0, 0.1, 0.2], "a": [1.0, 2.0, 3.0], "q [deg/s]": [4.0, 5.0, 6.0], "mode": ["x", "y", "z"]})
    sch = t.schema.set(1, t.schema.field("a").with_metadata({"unit": "deg"}))
    t = t.cast(sch)
    p = tmp_path / "x.parquet"
    pq.write_table(t, p)
    with pytest.warns(DataQualityWarning, match="non-numeric.*mode"):
        f = read(p)
    assert f["a"].unit == "deg" and f["q"].unit == "deg/s"
    np.testing.assert_allclose(f["q"].time, [0, 0.1, 0.2])


def test_parquet_timestamp_column(tmp_path):
    import pandas as pd

    df = pd.DataFrame({"timestamp": pd.to_datetime([1_700_000_000_000_000_000 + k * 10_000_000 for k in range(4)]),
                       "x": np.arange(4.0)})
    p = tmp_path / "ts.parquet"
    df.to_parquet(p)
    f = read(p)
    np.testing.assert_allclose(f["x"].time, [0, 0.01, 0.02, 0.03], atol=1e-12)
    assert f.meta["start_time_ns"] == 1_700_000_000_000_000_000


def test_dimensionless_unit_is_not_an_array_index():
    from fdtool.io.csv import split_header

    assert split_header("mach [1]") == ("mach", "1")
    assert split_header("throttle (1)") == ("throttle", "1")
    assert split_header("data[3]") == ("data[3]", "")
    assert split_header("data[0] [deg]") == ("data[0]", "deg")
