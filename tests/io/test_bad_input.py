"""Bad input: one-line errors (or warnings when the data can be used) naming the file, channel or setting."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from fdtool import DataQualityWarning, MappingError, ReaderError, apply_mapping
from fdtool.channels import ChannelMap
from fdtool.cli.main import cli
from fdtool.io import read

from . import makers


def _one_line(exc) -> str:
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_missing_file(tmp_path):
    p = tmp_path / "nope.mcap"
    with pytest.raises(ReaderError) as e:
        read(p)
    assert str(p) in _one_line(e) and "no such file" in str(e.value)


def test_directory_instead_of_file(tmp_path):
    with pytest.raises(ReaderError, match="is a directory") as e:
        read(tmp_path)
    assert str(tmp_path) in _one_line(e)
    (tmp_path / "x.mcap").mkdir()
    with pytest.raises(ReaderError, match="is a directory"):
        read(tmp_path / "x.mcap")


def test_unknown_format(tmp_path):
    p = tmp_path / "x.dat"
    p.write_bytes(b"\x00\x01\x02binary junk")
    with pytest.raises(ReaderError, match="unknown format") as e:
        read(p)
    assert str(p) in _one_line(e)
    with pytest.raises(ReaderError, match="unknown format 'xyz'"):
        read(makers.make_csv(tmp_path / "a.csv"), format="xyz")


@pytest.mark.parametrize("suffix", [".mcap", ".csv", ".parquet", ".ulg", ".bin", ".dat"])
def test_empty_file(tmp_path, suffix):
    p = tmp_path / f"empty{suffix}"
    p.write_bytes(b"")
    with pytest.raises(ReaderError, match="empty file") as e:
        read(p)
    assert str(p) in _one_line(e)


def _mcap(tmp_path, compression="zstd"):
    # several chunks so that a cut lands mid-chunk
    return makers.make_json_mcap(tmp_path / f"ok_{compression}.mcap", compression=compression, chunk_size=4000)


def test_truncated_mcap_mid_chunk(tmp_path):
    data = _mcap(tmp_path).read_bytes()
    for frac in (0.3, 0.5, 0.9):
        p = tmp_path / f"cut{frac}.mcap"
        p.write_bytes(data[: int(len(data) * frac)])
        with pytest.raises(ReaderError, match="truncated or corrupt") as e:
            read(p)
        assert str(p) in _one_line(e)


def test_bad_magic(tmp_path):
    data = bytearray(_mcap(tmp_path).read_bytes())
    data[1:5] = b"XXXX"
    p = tmp_path / "magic.mcap"
    p.write_bytes(bytes(data))
    with pytest.raises(ReaderError, match="bad magic") as e:
        read(p)
    assert str(p) in _one_line(e)


def test_bad_crc(tmp_path):
    src = _mcap(tmp_path, compression="none")
    data = bytearray(src.read_bytes())
    # flip a byte inside a JSON payload of the first chunk (a digit stays a digit: only the CRC can tell)
    i = data.index(b'"q": ') + 6
    while not chr(data[i]).isdigit():
        i += 1
    data[i] = ord("7") if data[i] != ord("7") else ord("3")
    p = tmp_path / "crc.mcap"
    p.write_bytes(bytes(data))
    with pytest.raises(ReaderError, match="bad CRC") as e:
        read(p)
    assert str(p) in _one_line(e)
    # and the library fallback path says so too
    with pytest.raises(ReaderError, match="(?i)crc"):
        read(p, fast=False)


def test_csv_without_time_column(tmp_path):
    p = tmp_path / "notime.csv"
    p.write_text("a,b\n1,2\n3,4\n")
    with pytest.raises(ReaderError, match="no time column") as e:
        read(p)
    assert str(p) in _one_line(e)
    f = read(p, time_column="a")
    assert f.names == ["b"]
    with pytest.raises(ReaderError, match="time_column 'zz' not found"):
        read(p, time_column="zz")


def test_csv_garbage_time_column(tmp_path):
    p = tmp_path / "garbage.csv"
    p.write_text("time,x\nabc,1\ndef,2\nghi,3\n")
    with pytest.raises(ReaderError, match="time column 'time' is not numeric") as e:
        read(p)
    assert str(p) in _one_line(e)
    p2 = tmp_path / "const.csv"
    p2.write_text("time,x\n5,1\n5,2\n5,3\n")
    with pytest.raises(ReaderError, match="constant"):
        read(p2)


def test_csv_non_numeric_and_nan_columns_warn(tmp_path):
    p = tmp_path / "mixed.csv"
    p.write_text("time,mode,x,empty\n0,GUIDED,1,\n0.1,GUIDED,2,\n0.2,AUTO,3,\n")
    with pytest.warns(DataQualityWarning) as rec:
        f = read(p)
    text = " ".join(str(w.message) for w in rec)
    assert "non-numeric" in text and "mode" in text
    assert "no numbers" in text and "empty" in text
    assert f.names == ["x"]
    assert f.meta["csv"]["text"] == {"mode": "GUIDED"}


def test_csv_duplicate_and_decreasing_timestamps_warn(tmp_path):
    p = tmp_path / "dup.csv"
    p.write_text("time,x\n0,1\n0.1,2\n0.1,3\n0.3,4\n0.2,5\n")
    with pytest.warns(DataQualityWarning, match=r"1 decreasing timestamp.*1 duplicate"):
        f = read(p)
    np.testing.assert_allclose(f["x"].time, [0, 0.1, 0.2, 0.3])
    np.testing.assert_array_equal(f["x"].values, [1, 3, 5, 4])


def test_unknown_unit_warns_and_mapping_refuses(tmp_path):
    p = tmp_path / "unit.csv"
    p.write_text("time [s],alpha [furlong],q [deg/s]\n0,1,2\n0.1,2,3\n")
    with pytest.warns(DataQualityWarning, match=r"unknown unit.*alpha \[furlong\]"):
        f = read(p)
    with pytest.raises(MappingError, match="'alpha' has unknown unit 'furlong'"):
        apply_mapping(f)


def test_channel_map_naming_absent_channels(tmp_path):
    f = read(makers.make_csv(tmp_path / "a.csv"))
    cmap = ChannelMap.from_dict({"p": {"source": "/imu/gyro.x", "unit": "rad/s"}})
    with pytest.raises(MappingError, match=r"not in the log: p <- /imu/gyro.x") as e:
        apply_mapping(f, cmap)
    assert "\n" not in str(e.value)


def test_wrong_time_unit(tmp_path):
    p = tmp_path / "tu.csv"
    p.write_text("time [deg],x\n0,1\n1,2\n")
    with pytest.raises(ReaderError, match="time column has unit 'deg'"):
        read(p)


# --------------------------------------------------------------------------- the CLI
@pytest.mark.parametrize("case", ["missing", "directory", "empty", "corrupt", "notime", "format"])
def test_cli_info_bad_input_exit_2(tmp_path, case):
    if case == "missing":
        args = [str(tmp_path / "nope.csv")]
    elif case == "directory":
        args = [str(tmp_path)]
    elif case == "empty":
        (tmp_path / "e.mcap").write_bytes(b"")
        args = [str(tmp_path / "e.mcap")]
    elif case == "corrupt":
        data = _mcap(tmp_path).read_bytes()
        (tmp_path / "c.mcap").write_bytes(data[: len(data) // 2])
        args = [str(tmp_path / "c.mcap")]
    elif case == "notime":
        (tmp_path / "n.csv").write_text("a,b\n1,2\n")
        args = [str(tmp_path / "n.csv")]
    else:
        args = ["--format", "nope", str(makers.make_csv(tmp_path / "a.csv"))]
    res = CliRunner().invoke(cli, ["info", *args])
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output and "Traceback" not in res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("fdtool: error:")


def test_cli_subprocess_exit_2_without_traceback(tmp_path):
    p = tmp_path / "missing.mcap"
    res = subprocess.run([sys.executable, "-m", "fdtool", "info", str(p)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    assert res.stdout == ""
    assert res.stderr.strip().count("\n") == 0 and str(p) in res.stderr


def test_bad_summary_crc(tmp_path):
    data = bytearray(_mcap(tmp_path).read_bytes())
    # a byte inside the channel metadata of the summary section (the units JSON): only the summary CRC covers it
    i = data.rindex(b'"units"') if b'"units"' in data else data.rindex(b"units")
    data[i + 1] ^= 0x20
    p = tmp_path / "summary.mcap"
    p.write_bytes(bytes(data))
    with pytest.raises(ReaderError, match="bad CRC of the MCAP summary") as e:
        read(p)
    assert str(p) in _one_line(e)


@pytest.mark.parametrize("kind", ["json", "ros2"])
def test_random_corruption_is_an_error_or_harmless(tmp_path, kind):
    """Any flipped byte gives a one-line ReaderError or (padding, statistics) the same flight."""
    import random
    import warnings

    path = _mcap(tmp_path) if kind == "json" else makers.make_ros2_mcap(tmp_path / "r.mcap", n=120)[0]
    data = path.read_bytes()
    good = read(path)
    rnd = random.Random(42)
    bad = tmp_path / "flipped.mcap"
    for _ in range(120):
        b = bytearray(data)
        i = rnd.randrange(8, len(b))
        b[i] ^= rnd.randrange(1, 256)
        bad.write_bytes(bytes(b))
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                f = read(bad)
        except ReaderError as e:
            assert "\n" not in str(e) and str(bad) in str(e)
            continue
        assert f.names == good.names, i
        for c in good:
            assert f[c.name].unit == c.unit, i
            np.testing.assert_array_equal(f[c.name].values, c.values)
            np.testing.assert_array_equal(f[c.name].time, c.time)
