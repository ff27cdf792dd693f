"""Writers: ``read(write(f))`` gives back names, units, values and times, for every writable format."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool import Channel, FlightData, ReaderError
from fdtool.io import read, write


def _flight(uniform: bool) -> FlightData:
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 20.0, 0.01)
    t_slow = np.arange(0.0, 20.0, 0.1) if not uniform else t
    return FlightData(
        [
            Channel("q", t, rng.normal(size=t.size), "deg/s"),
            Channel("/imu/p", t, rng.normal(size=t.size) * 1e-3, "rad/s"),
            Channel("/imu/angular_velocity.y", t, rng.normal(size=t.size), "rad/s"),
            Channel("/air/V", t_slow, 30.0 + rng.normal(size=t_slow.size), "m/s"),
            Channel("/a/b/c.d[0]", t_slow, np.arange(t_slow.size, dtype=float), ""),
        ],
        meta={"flight_id": "rt"},
    )


@pytest.mark.parametrize("fmt", ["csv", "parquet", "mcap"])
@pytest.mark.parametrize("uniform", [True, False])
def test_round_trip(tmp_path, fmt, uniform):
    f = _flight(uniform)
    path = write(f, tmp_path / f"flight.{fmt}")
    assert path.exists()
    g = read(path)
    assert g.meta["format"] == fmt
    assert sorted(g.names) == sorted(f.names)
    for c in f:
        h = g[c.name]
        assert h.unit == c.unit, c.name
        np.testing.assert_array_equal(h.values, c.values)
        np.testing.assert_allclose(h.time, c.time, rtol=0, atol=1e-9)
    assert g.history[0].name == "read"


def test_round_trip_keeps_epoch_start_in_mcap(tmp_path):
    f = _flight(True).with_meta(start_time_ns=1_700_000_000_123_456_789)
    g = read(write(f, tmp_path / "e.mcap"))
    assert g.meta["start_time_ns"] == 1_700_000_000_123_456_789
    np.testing.assert_allclose(g["q"].time, f["q"].time, atol=1e-9)


def test_round_trip_keeps_start_in_parquet(tmp_path):
    f = _flight(True).with_meta(start_time_ns=1_700_000_000_000_000_000)
    g = read(write(f, tmp_path / "e.parquet"))
    assert g.meta["start_time_ns"] == 1_700_000_000_000_000_000


def test_write_never_overwrites_silently(tmp_path):
    f = _flight(True)
    p = write(f, tmp_path / "x.csv")
    with pytest.raises(ReaderError, match="exists"):
        write(f, p)
    write(f, p, overwrite=True)


def test_write_unknown_format(tmp_path):
    with pytest.raises(ReaderError, match="cannot write format 'ulog'"):
        write(_flight(True), tmp_path / "x.ulg", format="ulog")
    with pytest.raises(ReaderError, match="suffix"):
        write(_flight(True), tmp_path / "x.unknown")


def test_csv_header_units_and_lossless_values(tmp_path):
    f = FlightData([Channel("alpha", [0.0, 0.1, 0.2], [1 / 3, 2 / 3, np.pi], "deg")])
    p = write(f, tmp_path / "a.csv")
    assert p.read_text().splitlines()[0] == "time [s],alpha [deg]"
    np.testing.assert_array_equal(read(p)["alpha"].values, f["alpha"].values)
