"""Legacy analysis data: MATLAB v5 matrices, whitespace ASCII tables, layouts, records, column maps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fdtool
from fdtool.aircraft import AircraftConfig
from fdtool.channels import ChannelMap, apply_mapping
from fdtool.errors import ConfigError, MappingError, ReaderError
from fdtool.io import detect_format, read, read_records
from fdtool.io.layouts import LAYOUTS

from .conformance import check_reader

DEG = np.pi / 180.0


def _matrix(n: int = 50, dt: float = 0.04, t0: float = 100.0) -> np.ndarray:
    t = t0 + dt * np.arange(n)
    return np.column_stack([t, np.sin(t), np.cos(t), 2.0 * t, np.full(n, 7.0)])


def _savemat(path: Path, **variables) -> Path:
    from scipy.io import savemat

    savemat(str(path), variables)
    return path


# -- MATLAB ---------------------------------------------------------------------------------------

def test_mat_matrix_conformance_and_columns(tmp_path):
    M = _matrix()
    p = _savemat(tmp_path / "flt1.mat", flt1=M, sarea=64.0, label="attas")
    f = check_reader(p, "mat")
    assert list(f.names) == ["col2", "col3", "col4", "col5"]
    assert f.meta["columns"] == ["col1", "col2", "col3", "col4", "col5"]
    np.testing.assert_allclose(f["col2"].time, M[:, 0] - M[0, 0], atol=1e-12)
    np.testing.assert_array_equal(f["col3"].values, M[:, 2])
    assert f.meta["mat"]["scalars"] == {"sarea": 64.0, "label": "attas"}
    assert f.meta["mat"]["variable"] == "flt1"
    # the raw clock of the first sample is kept
    assert f.meta["mat"]["clock_t0_ns"] == round(100.0 * 1e9)


def test_mat_layout_names_and_units(tmp_path):
    M = np.zeros((20, 45))
    M[:, 0] = 0.04 * np.arange(20)
    M[:, 7] = np.linspace(-2, 2, 20)  # QRGY, deg/s
    p = _savemat(tmp_path / "fAttasX.mat", fAttasX=M)
    f = read(p, layout="attas")
    assert "QRGY" in f and f["QRGY"].unit == "deg/s"
    np.testing.assert_array_equal(f["QRGY"].values, M[:, 7])
    assert f.meta["columns"][0] == "T"
    with pytest.raises(ReaderError, match="unknown layout 'nope'"):
        read(p, layout="nope")
    narrow = _savemat(tmp_path / "narrow.mat", narrow=M[:, :10])
    with pytest.raises(ReaderError, match="needs at least 16 columns"):
        read(narrow, layout="attas")


def test_mat_varlab_labels(tmp_path):
    M = _matrix(n=30)[:, :4]
    labels = np.array(["* time       (sec)     ", "* airspeed   (ft/sec)  ", "                       ",
                       "* meas  ax   (g)       "])
    p = _savemat(tmp_path / "sid.mat", fdata=M, varlab=labels, t=M[:, :1])
    f = read(p)
    assert list(f.names) == ["airspeed", "col3", "meas_ax"]
    assert f["airspeed"].unit == "ft/s" and f["meas_ax"].unit == "g"


def test_mat_vectors(tmp_path):
    t = 0.05 * np.arange(40)
    p = _savemat(tmp_path / "vec.mat", t=t[:, None], z=np.sin(t)[:, None], u=np.cos(t)[None, :],
                 ptrue=np.ones((5, 1)))
    with pytest.warns(fdtool.errors.DataQualityWarning, match="ptrue"):
        f = read(p)
    assert set(f.names) == {"z", "u"}
    np.testing.assert_allclose(f["u"].values, np.cos(t))
    no_time = _savemat(tmp_path / "notime.mat", z=np.sin(t)[:, None], u=np.cos(t)[:, None])
    with pytest.raises(ReaderError, match="no time vector"):
        read(no_time)
    g = read(no_time, dt=0.05)
    np.testing.assert_allclose(g["z"].time, t)


def test_mat_choice_of_matrix_and_errors(tmp_path):
    M = _matrix()
    two = _savemat(tmp_path / "two.mat", a=M, b=M)
    with pytest.raises(ReaderError, match="several data matrices"):
        read(two)
    assert read(two, variable="b").meta["mat"]["variable"] == "b"
    with pytest.raises(ReaderError, match="no variable 'c'"):
        read(two, variable="c")
    bad = tmp_path / "bad.mat"
    bad.write_bytes(b"MATLAB 5.0 MAT-file" + b"\x00" * 200)
    with pytest.raises(ReaderError, match="bad.mat: not a MATLAB v5 file"):
        read(bad)
    desc = M.copy()
    desc[:, 0] = desc[::-1, 0]
    nontime = _savemat(tmp_path / "desc.mat", desc=desc)
    with pytest.raises(ReaderError, match="cannot tell the time column"):
        read(nontime)
    assert len(read(nontime, time_column=4)) == 4
    with pytest.raises(ReaderError, match="time_column 9 is outside"):
        read(nontime, time_column=9)


def test_mat_compressed_cut_and_bombs(tmp_path):
    """fdtool's own MAT v5 parser: compressed variables, truncation and inflation bombs are one-line errors."""
    import struct
    import zlib

    from scipy.io import savemat

    M = _matrix()
    p = tmp_path / "packed.mat"
    savemat(str(p), {"packed": M, "note": "x"}, do_compression=True)
    np.testing.assert_array_equal(read(p)["col3"].values, M[:, 2])
    cut = tmp_path / "cut.mat"
    cut.write_bytes(p.read_bytes()[:-40])
    with pytest.raises(ReaderError, match="cut.mat: corrupt MATLAB v5 file"):
        read(cut)
    # a compressed element that inflates to 1 GiB of zeros from a ~1 MB file
    head = p.read_bytes()[:128]
    z = zlib.compressobj(9)
    blob = b"".join(z.compress(b"\0" * (1 << 24)) for _ in range(64)) + z.flush()
    bomb = tmp_path / "bomb.mat"
    bomb.write_bytes(head + struct.pack("<II", 15, len(blob)) + blob)
    with pytest.raises(ReaderError, match="inflate past the size limit"):
        read(bomb)


def test_mat_detected_by_magic(tmp_path):
    p = _savemat(tmp_path / "f.mat", f=_matrix())
    q = tmp_path / "f.bin_matlab"
    q.write_bytes(p.read_bytes())
    assert detect_format(q) == "mat"


# -- ASCII ----------------------------------------------------------------------------------------

HEADER = """Date file: /somewhere/case.cdf
3 Variables plus time, with 5 values each

              T           DELV           QDOT          TEMP
              S            RAD         RAD/S2            °K

"""


def _rows(n: int = 5) -> str:
    return "".join(f"  {0.1 * i:.5f}  {-0.008 + 0.001 * i:.8f}  {0.02 * i:.6E}  {288.0 + i:.3f}\n" for i in range(n))


def test_ascii_header_names_units_latin1(tmp_path):
    p = tmp_path / "case_withHeader.asc"
    p.write_bytes((HEADER + _rows()).encode("latin-1"))
    f = check_reader(p, "ascii")
    assert list(f.names) == ["DELV", "QDOT", "TEMP"]
    assert [f[n].unit for n in f.names] == ["RAD", "RAD/S2", "°K"]
    np.testing.assert_allclose(f["QDOT"].values, 0.02 * np.arange(5))
    assert f.meta["columns"] == ["T", "DELV", "QDOT", "TEMP"]
    assert f.meta["ascii"]["header"][0].startswith("Date file:")


def test_ascii_no_header_fortran_exponents_and_layout(tmp_path):
    p = tmp_path / "plain.asc"
    p.write_text("0.0 1.0D-02 3\n0.1 2.0D-02 4\n0.2 3.0d-02 5\n")
    f = check_reader(p, "ascii")
    assert list(f.names) == ["col2", "col3"]
    np.testing.assert_allclose(f["col2"].values, [0.01, 0.02, 0.03])
    g = read(p, names=["time", "x", "y"], units=["s", "rad", "m"])
    assert g["x"].unit == "rad"
    with pytest.raises(ReaderError, match="2 names given for 3 columns"):
        read(p, names=["a", "b"])
    M = np.column_stack([0.1 * np.arange(4), np.ones((4, 19))])
    hfb = tmp_path / "hfb.asc"
    np.savetxt(hfb, M)
    h = read(hfb, layout="hfb320")
    assert "TASCG" in h and h["TASCG"].unit == "m/s"


def test_ascii_bad_tables(tmp_path):
    ragged = tmp_path / "ragged.asc"
    ragged.write_text("0 1 2\n1 2\n")
    with pytest.raises(ReaderError, match="different numbers of columns"):
        read(ragged)
    text = tmp_path / "text.asc"
    text.write_text("hello world\nno numbers here\n")
    with pytest.raises(ReaderError, match="no numeric rows"):
        read(text)
    mid = tmp_path / "mid.asc"
    mid.write_text("0 1\n1 2\nfoo bar\n2 3\n")
    with pytest.raises(ReaderError, match="line 3 is not a row of numbers"):
        read(mid)


def test_ascii_sniffed_without_suffix(tmp_path):
    p = tmp_path / "case.data"
    p.write_text(HEADER + _rows())
    assert detect_format(p) == "ascii"


# -- channel maps by column and weighted sums -------------------------------------------------------

def _attas_like(tmp_path: Path) -> Path:
    n = 25
    M = np.zeros((n, 45))
    M[:, 0] = 0.04 * np.arange(n)
    M[:, 7] = np.linspace(-1, 1, n)      # QRGY deg/s
    M[:, 27] = np.linspace(0, 2, n)      # DAIL_L deg
    M[:, 28] = np.linspace(0, -2, n)     # DAIL_R deg
    return _savemat(tmp_path / "fAttasT.mat", fAttasT=M)


def test_channel_map_by_column_number_and_weights(tmp_path):
    p = _attas_like(tmp_path)
    f = read(p, layout="attas")
    cmap = ChannelMap.from_dict({"q": {"column": 8, "unit": "deg/s"},
                                 "da": {"source": ["DAIL_R", "DAIL_L"], "weights": [0.5, -0.5], "unit": "deg"}})
    m = apply_mapping(f, cmap)
    np.testing.assert_allclose(m["q"].values, f["QRGY"].values * DEG)
    np.testing.assert_allclose(m["da"].values, (f["DAIL_R"].values - f["DAIL_L"].values) / 2 * DEG)
    assert "DAIL_R" in m["da"].source and "DAIL_L" in m["da"].source
    assert ChannelMap.from_dict(cmap.to_dict()).to_dict() == cmap.to_dict()
    # without layout the same column number still works (col8)
    plain = apply_mapping(read(p), ChannelMap.from_dict({"q": {"column": 8, "unit": "deg/s"}}))
    np.testing.assert_allclose(plain["q"].values, m["q"].values)


def test_channel_map_column_errors(tmp_path):
    with pytest.raises(ConfigError, match="not both"):
        ChannelMap.from_dict({"q": {"column": 8, "source": "x"}})
    with pytest.raises(ConfigError, match="1-based column number"):
        ChannelMap.from_dict({"q": {"column": 0}})
    with pytest.raises(ConfigError, match="source needs 2 name"):
        ChannelMap.from_dict({"da": {"source": ["a"], "weights": [0.5, -0.5]}})
    with pytest.raises(ConfigError, match="weights apply to a single channel"):
        ChannelMap.from_dict({"rates": {"source": ["a", "b", "c"], "weights": [1, 1, 1]}})
    f = read(_attas_like(tmp_path), layout="attas")
    with pytest.raises(MappingError, match="column 99 asked for, the log has 45 columns"):
        apply_mapping(f, ChannelMap.from_dict({"q": {"column": 99}}))
    csv = tmp_path / "a.csv"
    csv.write_text("time [s],x [deg/s]\n0,1\n0.1,2\n")
    with pytest.raises(MappingError, match="does not record a column order"):
        apply_mapping(read(csv), ChannelMap.from_dict({"q": {"column": 2}}))


# -- records -----------------------------------------------------------------------------------------

def test_records_laid_end_to_end(tmp_path):
    a = _savemat(tmp_path / "rec1.mat", rec1=_matrix(n=30, t0=50.0))
    b = _savemat(tmp_path / "rec2.mat", rec2=_matrix(n=20, t0=10.0))
    c = _savemat(tmp_path / "rec3.mat", rec3=_matrix(n=25, t0=0.0))
    f = read_records([a, b, c])
    recs = f.meta["records"]
    assert [r["index"] for r in recs] == [1, 2, 3]
    assert recs[0]["t_start"] == 0.0 and recs[1]["t_start"] == pytest.approx(29 * 0.04 + 0.04)
    assert recs[1]["source_t0"] == pytest.approx(10.0) and recs[0]["source_t0"] == pytest.approx(50.0)
    t = f["col2"].time
    assert t.size == 75 and np.all(np.diff(t) > 0)
    # one uniform grid: every step is the records' sample interval
    np.testing.assert_allclose(np.diff(t), 0.04, atol=1e-9)
    np.testing.assert_array_equal(f["col3"].values[30:50], _matrix(n=20, t0=10.0)[:, 2])
    assert f.flight_id == "rec1+rec2+rec3"
    assert f.meta["sha256"] not in {r["sha256"] for r in recs}
    from fdtool.io.records import record_ranges

    assert record_ranges(f) == [(r["t_start"], r["t_end"]) for r in recs]
    with pytest.raises(ReaderError, match="no files given"):
        read_records([])


def test_records_need_common_channels_and_units(tmp_path):
    a = tmp_path / "a.csv"
    a.write_text("time [s],x [deg]\n0,1\n0.1,2\n")
    b = tmp_path / "b.csv"
    b.write_text("time [s],y [deg]\n0,1\n0.1,2\n")
    with pytest.raises(ReaderError, match="share no channel"):
        read_records([a, b])
    c = tmp_path / "c.csv"
    c.write_text("time [s],x [rad]\n0,1\n0.1,2\n")
    with pytest.raises(ReaderError, match="different units"):
        read_records([a, c])


# -- the real legacy files ----------------------------------------------------------------------------

@pytest.mark.realdata
def test_real_attas_and_hfb_files(flight_data_dir):
    from scipy.io import loadmat

    jd = flight_data_dir / "jategaonkar"
    f = read(jd / "fAttasElv1.mat", layout="attas")
    raw = loadmat(str(jd / "fAttasElv1.mat"))["fAttasElv1"]
    np.testing.assert_array_equal(f["QRGY"].values, raw[:, 7])
    np.testing.assert_allclose(f["QRGY"].time, raw[:, 0] - raw[0, 0], atol=1e-9)
    h = read(jd / "hfb320_1_10_withHeader.asc")
    g = read(jd / "hfb320_1_10.asc", layout="hfb320")
    for name in ("TASCG", "ALFCG", "QDOT", "THRUST"):
        np.testing.assert_array_equal(h[name].values, g[name].values)
    q = read(jd / "fAttas_qst01_withHeader.asc")
    assert q["HQNH"].unit == "M" and q["SAT"].unit == "°K" and q.duration == pytest.approx(120.0)
    u = read(jd / "unStabAC_sim_header.asc")
    assert list(u.names) == ["DPlt", "W", "Q", "DE", "AZ"]
    y = read(jd / "y13aus_da1.asc", layout="y13aus")
    assert y["P"].time[0] == 0.0 and y.duration == pytest.approx(16.0)
    recs = read_records([jd / "fAttasElv1.mat", jd / "fAttasAil1.mat", jd / "fAttasRud1.mat"], layout="attas")
    assert recs["QRGY"].time.size == 626 + 751 + 751


@pytest.mark.realdata
def test_real_sidpac_files(flight_data_dir):
    sd = flight_data_dir / "sidpac"
    f = read(sd / "totter_lon_020213f1_018.mat")  # varlab labels
    assert f["airspeed"].unit == "ft/s" and f["qbar"].unit == "psf"
    g = read(sd / "totter_lon_020213f1_018.mat", layout="sidpac")
    for name in ("airspeed", "alpha", "q", "elevator", "qbar", "Cm"):
        np.testing.assert_array_equal(f[name].values, g[name].values)
    h = read(sd / "compat_lon_example.mat", layout="harv")
    assert h["ax"].unit == "g" and h.meta["mat"]["variable"] == "fdata_250h"
    with pytest.warns(fdtool.errors.DataQualityWarning, match="ptrue"):
        v = read(sd / "fdoe_example.mat")
    assert {"z", "u"} <= set(v.names)
    assert set(LAYOUTS) >= {"sidpac", "harv", "attas", "hfb320", "y13aus"}
