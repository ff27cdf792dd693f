"""The bad-input matrix of the readers: each case a one-line ReaderError naming the file, or a valid flight
with the right DataQualityWarning.

Formats: CSV, a folder of topic CSVs, Parquet, MCAP (JSON and ROS 2 CDR), ULog and
DataFlash.  Cases: missing, empty, truncated, corrupt, wrong format for the suffix,
unreadable, huge values, NaN/Inf samples, non-monotonic times, duplicate stamps,
null and wild time cells, epoch-ns integers, mixed types, a span longer than any
flight.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from fdtool import DataQualityWarning, ReaderError
from fdtool.io import read
from fdtool.io._common import MAX_SPAN_S, check_flight_times

from . import makers

FORMATS = ["csv", "csv-folder", "parquet", "mcap-json", "mcap-ros2", "ulog", "dataflash"]


def _make(kind: str, d: Path) -> Path:
    """A small valid file (or folder) of ``kind``."""
    d.mkdir(parents=True, exist_ok=True)
    if kind == "csv":
        return makers.make_csv(d / "f.csv")
    if kind == "csv-folder":
        makers.make_topic_csvs(d / "topics")
        return d / "topics"
    if kind == "parquet":
        return makers.make_parquet(d / "f.parquet")
    if kind == "mcap-json":
        return makers.make_json_mcap(d / "f.mcap", chunk_size=4000)
    if kind == "mcap-ros2":
        return makers.make_ros2_mcap(d / "r.mcap", n=120)[0]
    if kind == "ulog":
        pytest.importorskip("pyulog")
        return makers.make_ulog(d / "f.ulg")[0]
    if kind == "dataflash":
        pytest.importorskip("pymavlink")
        return makers.make_dataflash(d / "f.bin")[0]
    raise AssertionError(kind)


def _victim(path: Path) -> Path:
    """The file to damage: the file itself, or the first file of a folder."""
    return sorted(path.iterdir())[0] if path.is_dir() else path


def _error(path, *texts, **options) -> str:
    """Read ``path``: it must raise a one-line ReaderError naming ``path`` and containing ``texts``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataQualityWarning)
        with pytest.raises(ReaderError) as e:
            read(path, **options)
    msg = str(e.value)
    assert "\n" not in msg, msg
    assert str(path) in msg, msg
    for t in texts:
        assert t in msg, msg
    return msg


def _error_or_valid(path) -> None:
    """A one-line ReaderError naming the file, or a flight whose time bases pass the shared check."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DataQualityWarning)
            f = read(path)
    except ReaderError as e:
        assert "\n" not in str(e) and str(path) in str(e), str(e)
        return
    check_flight_times(f)


def _warns(path, pattern: str, **options):
    """Read ``path``: a valid flight, with a DataQualityWarning matching ``pattern``."""
    with pytest.warns(DataQualityWarning, match=pattern):
        f = read(path, **options)
    check_flight_times(f)
    return f


# --------------------------------------------------------------------------- every format
@pytest.mark.parametrize("kind", FORMATS)
def test_missing(kind, tmp_path):
    good = _make(kind, tmp_path / "src")
    _error(tmp_path / ("gone" + good.suffix), "no such file")


@pytest.mark.parametrize("kind", FORMATS)
def test_empty(kind, tmp_path):
    good = _make(kind, tmp_path)
    v = _victim(good)
    v.write_bytes(b"")
    _error(v if not good.is_dir() else good, "empty file")


#: what a file cut to 40 % of its length gives: an error for formats with a footer
#: or an index, the rows before the cut for streams of records
TRUNCATED = {"csv": "valid", "csv-folder": "valid", "parquet": "error", "mcap-json": "error",
             "mcap-ros2": "error", "ulog": "valid", "dataflash": "valid"}


@pytest.mark.parametrize("kind", FORMATS)
def test_truncated(kind, tmp_path):
    good = _make(kind, tmp_path)
    full = read(good)
    v = _victim(good)
    data = v.read_bytes()
    v.write_bytes(data[: int(len(data) * 0.4)])
    if TRUNCATED[kind] == "error":
        _error(good, "")
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataQualityWarning)
        f = read(good)
    check_flight_times(f)
    assert sum(c.samples for c in f) < sum(c.samples for c in full)


@pytest.mark.parametrize("kind", FORMATS)
@pytest.mark.parametrize("where", [0.1, 0.5, 0.9])
def test_corrupt_block(kind, where, tmp_path):
    """64 bytes of 0xFF over the file: an error naming it, or a flight with sound time bases."""
    good = _make(kind, tmp_path)
    v = _victim(good)
    data = bytearray(v.read_bytes())
    i = int(len(data) * where)
    data[i:i + 64] = b"\xff" * len(data[i:i + 64])
    v.write_bytes(bytes(data))
    _error_or_valid(good)


#: the contents of one format under another format's suffix
WRONG = [("mcap-json", ".csv", ""), ("parquet", ".mcap", "not an MCAP file"), ("csv", ".mcap", "not an MCAP file"),
         ("mcap-json", ".parquet", "not a readable Parquet file"), ("csv", ".ulg", "not a ULog file"),
         ("parquet", ".bin", "not an ArduPilot DataFlash log"), ("ulog", ".bin", "not an ArduPilot DataFlash log"),
         ("dataflash", ".ulg", "not a ULog file"), ("dataflash", ".parquet", "not a readable Parquet file")]


@pytest.mark.parametrize("kind, suffix, text", WRONG)
def test_wrong_format_for_suffix(kind, suffix, text, tmp_path):
    good = _make(kind, tmp_path / "src")
    other = tmp_path / f"other{suffix}"
    other.write_bytes(good.read_bytes())
    _error(other, text)


_UNREADABLE = r"""
import sys
sys.path.insert(0, sys.argv[1])
from fdtool import ReaderError
from fdtool.io import read
try:
    read(sys.argv[2])
except ReaderError as e:
    print("ReaderError:", e)
"""


@pytest.mark.parametrize("kind", ["csv", "parquet", "mcap-json", "ulog", "dataflash"])
def test_unreadable_permissions(kind, tmp_path, repo_dir):
    """A file the user may not read: a ReaderError naming it (as root, with the override capabilities dropped)."""
    import tempfile

    d = Path(tempfile.mkdtemp(prefix="fdtool-perm-"))
    try:
        os.chmod(d, 0o755)
        good = _make(kind, d)
        os.chmod(good, 0)
        if os.geteuid() != 0:
            _error(good, "ermission denied")
            return
        import shutil

        setpriv = shutil.which("setpriv")
        if setpriv is None:
            pytest.skip("running as root without util-linux's setpriv to drop the file-permission override")
        # root reads any file: drop the capabilities that let it (CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH)
        res = subprocess.run([setpriv, "--bounding-set=-dac_override,-dac_read_search", sys.executable, "-c",
                              _UNREADABLE, str(repo_dir), str(good)], capture_output=True, text=True, timeout=120,
                             env=dict(os.environ, MPLBACKEND="Agg"))
        assert res.returncode == 0, res.stderr[-2000:]
        line = res.stdout.strip()
        assert line.startswith("ReaderError:") and "\n" not in line, res.stdout + res.stderr[-2000:]
        assert str(good) in line and "ermission denied" in line, line
    finally:
        for p in sorted(d.rglob("*"), reverse=True):
            os.chmod(p, 0o700)
        import shutil

        shutil.rmtree(d, ignore_errors=True)


# --------------------------------------------------------------------------- values
def test_csv_huge_values(tmp_path):
    p = tmp_path / "huge.csv"
    p.write_text("time,x,y\n0,1e308,1\n0.1," + "9" * 400 + ",2\n0.2,1e309,3\n0.3,-" + "9" * 400 + ",4\n")
    f = _warns(p, r"channel 'x': 3 of 4 samples are NaN or Inf \(dropped\)")
    np.testing.assert_array_equal(f["x"].values, [1e308])
    assert f.meta["nonfinite_samples"] == {"x": 3}
    assert f.history[0].params["nonfinite_samples"] == {"x": 3}


@pytest.mark.parametrize("kind", FORMATS)
def test_nan_and_inf_samples_counted_per_channel(kind, tmp_path):
    """Every reader drops NaN/Inf samples by one rule, says so per channel with the count, and records it."""
    if kind == "csv":
        p = tmp_path / "n.csv"
        p.write_text("time,a,b\n0,1,nan\n0.1,inf,2\n0.2,3,\n0.3,-inf,NaN\n0.4,5,6\n")
        expect = {"a": 2, "b": 2}
    elif kind == "csv-folder":
        makers.make_topic_csvs(tmp_path / "t")
        f0 = sorted((tmp_path / "t").iterdir())[0]
        lines = f0.read_text().splitlines()
        lines[3] = ",".join(lines[3].split(",")[:1] + ["nan"] * (len(lines[3].split(",")) - 1))
        f0.write_text("\n".join(lines) + "\n")
        p = tmp_path / "t"
        fields = lines[0].split(",")[1:]
        expect = {"/air/" + k.removeprefix("field."): 1 for k in fields}
    elif kind == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        p = tmp_path / "n.parquet"
        pq.write_table(pa.table({"time": np.arange(6) * 0.1, "a": [1.0, np.nan, 3.0, np.inf, 5.0, 6.0],
                                 "b": pa.array([1.0, None, 3.0, 4.0, None, 6.0])}), p)
        expect = {"a": 2}  # nulls in b are no samples, not NaN samples
    elif kind == "mcap-json":
        cells = [("1", "2"), ("NaN", "3"), ("Infinity", "null"), ("4", "5")]
        p = makers.make_json_payload_mcap(tmp_path / "n.mcap", [(10**9 + i * 10**7, f'{{"a": {a}, "b": {b}}}'.encode())
                                                               for i, (a, b) in enumerate(cells)])
        expect = {"/j/a": 2}  # the null in b is no sample
    elif kind == "mcap-ros2":
        from fdtool.io.mcap import write_ros2_imu_mcap

        p = tmp_path / "n.mcap"
        n = 50
        t = makers.T0_NS + np.arange(n) * 10_000_000
        gyro = np.ones((n, 3))
        gyro[[3, 7, 9], 1] = [np.nan, np.inf, np.nan]
        write_ros2_imu_mcap(p, t, gyro, np.ones((n, 3)))
        expect = {"/imu/data/angular_velocity.y": 3}
    elif kind == "ulog":
        pytest.importorskip("pyulog")
        p = makers.make_ulog(tmp_path / "n.ulg", nan_rows=(2, 5, 8))[0]
        expect = {"vehicle_attitude/rollspeed": 3}
    else:
        pytest.importorskip("pymavlink")
        p = makers.make_dataflash(tmp_path / "n.bin", nan_rows=(4, 6))[0]
        expect = {"IMU[0]/GyrX": 2, "ATT/Yaw": 1}  # ATT is logged every second row: rows 4 and 6 -> 2, 3
        expect["ATT/Yaw"] = 2
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        f = read(p)
    check_flight_times(f)
    msgs = [str(w.message) for w in rec if issubclass(w.category, DataQualityWarning)]
    for name, count in expect.items():
        hits = [m for m in msgs if f"channel {name!r}: {count} of " in m and "NaN or Inf (dropped)" in m]
        assert len(hits) == 1, (name, msgs)
        assert np.all(np.isfinite(f[name].values))
    assert f.meta["nonfinite_samples"] == expect
    assert f.history[0].params["nonfinite_samples"] == expect


def test_all_nan_channel_is_left_out_with_a_warning(tmp_path):
    p = tmp_path / "allnan.csv"
    p.write_text("time,a,b\n0,1,nan\n0.1,2,nan\n0.2,3,inf\n")
    f = _warns(p, r"1 channel\(s\) hold only NaN / Inf samples, skipped: b")
    assert f.names == ["a"] and f.meta["nonfinite_samples"] == {"b": 3}


def test_valid_file_has_no_nonfinite_record(tmp_path):
    f = read(makers.make_csv(tmp_path / "ok.csv"))
    assert "nonfinite_samples" not in f.meta and "nonfinite_samples" not in f.history[0].params


# --------------------------------------------------------------------------- time bases
@pytest.mark.parametrize("kind", ["csv", "parquet", "mcap-json", "ulog", "dataflash"])
def test_non_monotonic_and_duplicate_times_are_sorted_with_a_warning(kind, tmp_path):
    if kind == "csv":
        p = tmp_path / "t.csv"
        p.write_text("time,x\n0,1\n0.2,3\n0.1,2\n0.2,4\n0.3,5\n")
        f = _warns(p, r"1 decreasing timestamp.*1 duplicate")
        np.testing.assert_array_equal(f["x"].values, [1, 2, 4, 5])
        return
    if kind == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        p = tmp_path / "t.parquet"
        pq.write_table(pa.table({"time": [0.0, 0.2, 0.1, 0.2, 0.3], "x": [1.0, 3.0, 2.0, 4.0, 5.0]}), p)
        f = _warns(p, r"1 decreasing timestamp.*1 duplicate")
        np.testing.assert_array_equal(f["x"].values, [1, 2, 4, 5])
        return
    if kind == "mcap-json":
        p = makers.make_json_payload_mcap(tmp_path / "t.mcap", [(10**9 + lt * 10**6, json.dumps({"x": i}).encode())
                                                               for i, lt in enumerate([0, 20, 10, 20, 30])])
        f = _warns(p, r"1 decreasing timestamp.*1 duplicate")
        np.testing.assert_array_equal(f["/j/x"].values, [0, 2, 3, 4])
        return
    if kind == "ulog":
        pytest.importorskip("pyulog")
        p = makers.make_ulog(tmp_path / "t.ulg", disorder=True)[0]
        f = _warns(p, r"topic 'vehicle_attitude': 1 decreasing timestamp")
        assert np.all(np.diff(f["vehicle_attitude/rollspeed"].time) > 0)
        return
    pytest.importorskip("pymavlink")
    p = makers.make_dataflash(tmp_path / "t.bin", disorder=True)[0]
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        f = read(p)
    msgs = [str(w.message) for w in rec if issubclass(w.category, DataQualityWarning)]
    for inst in (0, 1):  # both IMU instances were logged with the swapped stamps
        assert any(f"message IMU[{inst}]: 1 decreasing timestamp" in m for m in msgs), msgs
    check_flight_times(f)
    assert np.all(np.diff(f["IMU[0]/GyrX"].time) > 0)


@pytest.mark.parametrize("cell", ["", "nan", "1e30", "-1e30", "inf", "9" * 400, "1e9"])
def test_csv_bad_time_cell_is_dropped_with_a_warning(cell, tmp_path):
    """A null, NaN, huge or far-off time cell is an invalid stamp: its row dropped, the count said."""
    p = tmp_path / "t.csv"
    p.write_text(f"time,x\n0,1\n0.1,2\n{cell},3\n0.3,4\n0.4,5\n")
    f = _warns(p, r"time column 'time': 1 sample\(s\) with an invalid time stamp")
    np.testing.assert_array_equal(f["x"].values, [1, 2, 4, 5])
    assert f.duration == pytest.approx(0.4)


def test_time_column_mostly_invalid_is_an_error(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("time,x\n0,1\n1e30,2\nnan,3\n,4\n")
    _error(p, "time column", "")


def test_parquet_null_and_wild_time_cells(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    p = tmp_path / "t.parquet"
    pq.write_table(pa.table({"time": pa.array([0.0, None, 0.2, 1e30, 0.4, 0.5]), "x": np.arange(6.0)}), p)
    f = _warns(p, r"2 sample\(s\) with an invalid time stamp")
    np.testing.assert_array_equal(f["x"].values, [0, 2, 4, 5])


def test_span_longer_than_any_flight_is_an_error(tmp_path):
    """Evenly spread stamps over 30 days: no glitch to drop, a clock no flight has."""
    p = tmp_path / "long.csv"
    t = np.linspace(0, 30 * 86400, 200)
    p.write_text("time,x\n" + "\n".join(f"{float(a)!r},{i}" for i, a in enumerate(t)) + "\n")
    _error(p, f"longer than any flight log ({MAX_SPAN_S // 86400} days)")


def test_topic_files_on_unrelated_clocks_are_an_error(tmp_path):
    """A folder of topics where one file has an epoch clock and one a clock from zero: not one flight."""
    makers.make_topic_csvs(tmp_path / "t")
    (tmp_path / "t" / "flight-zero.csv").write_text("time,v\n0,1\n0.1,2\n0.2,3\n")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataQualityWarning)
        with pytest.raises(ReaderError, match="unrelated clocks") as e:
            read(tmp_path / "t")
    assert "\n" not in str(e.value) and str(tmp_path / "t") in str(e.value)


def test_uint64_clocks_do_not_overflow(tmp_path):
    """Stamps near 2**64 µs (a corrupt DataFlash / ULog clock) never wrap into negative durations."""
    from fdtool.io._common import time_base

    t = np.array([1_000, 2_000, (1 << 64) - 5, 3_000, 4_000, 5_000], dtype=np.uint64)
    with pytest.warns(DataQualityWarning, match="1 sample"):
        ns, index = time_base(t, 1000, "f")
    np.testing.assert_array_equal(ns, [1_000_000, 2_000_000, 3_000_000, 4_000_000, 5_000_000])
    np.testing.assert_array_equal(index, [0, 1, 3, 4, 5])


# --------------------------------------------------------------------------- integers and types
def test_parquet_epoch_ns_int64_columns(tmp_path):
    """An int64 epoch-ns time column and an int64 epoch-ns data column (was ArrowInvalid)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    t = makers.T0_NS + np.arange(10) * 10_000_000
    p = tmp_path / "e.parquet"
    pq.write_table(pa.table({"time_ns": pa.array(t, pa.int64()), "stamp": pa.array(t + 123, pa.int64()),
                             "x": np.arange(10.0)}), p)
    f = read(p)
    check_flight_times(f)
    assert f.meta["start_time_ns"] == makers.T0_NS
    np.testing.assert_allclose(f["x"].time, np.arange(10) * 0.01, atol=1e-12)
    assert f["stamp"].values[0] == pytest.approx(float(t[0] + 123), rel=1e-15)


def test_parquet_timestamp_column(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    t = makers.T0_NS // 1000 + np.arange(5) * 20_000
    p = tmp_path / "ts.parquet"
    pq.write_table(pa.table({"time": pa.array(t, pa.timestamp("us")), "x": np.arange(5.0)}), p)
    f = read(p)
    assert f.meta["start_time_ns"] == makers.T0_NS
    np.testing.assert_allclose(f["x"].time, np.arange(5) * 0.02, atol=1e-12)


def test_csv_epoch_ns_integers(tmp_path):
    p = tmp_path / "e.csv"
    t = makers.T0_NS + np.arange(5) * 10_000_001
    p.write_text("%time,field.header.stamp,field.x\n" + "\n".join(f"{a},{a + 5},{i}" for i, a in enumerate(t)) + "\n")
    f = read(p)
    check_flight_times(f)
    assert f.meta["start_time_ns"] == makers.T0_NS
    np.testing.assert_allclose(f["field.x"].time, (t - t[0]) * 1e-9, atol=1e-12)


def test_mixed_types(tmp_path):
    p = tmp_path / "m.csv"
    p.write_text("time,mode,x,y\n0,A,1,2\n0.1,B,2,x\n0.2,C,3,4\n")
    f = _warns(p, r"2 non-numeric column\(s\) skipped")
    assert f.names == ["x"]
    import pyarrow as pa
    import pyarrow.parquet as pq

    q = tmp_path / "m.parquet"
    pq.write_table(pa.table({"time": [0.0, 0.1], "mode": ["A", "B"], "x": [1.0, 2.0]}), q)
    g = _warns(q, r"1 non-numeric column\(s\) skipped: mode")
    assert g.names == ["x"]


def test_parquet_time_column_of_text_is_an_error(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    q = tmp_path / "s.parquet"
    pq.write_table(pa.table({"time": ["a", "b"], "x": [1.0, 2.0]}), q)
    _error(q, "time column 'time' is not numeric")
