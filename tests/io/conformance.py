"""One conformance check that every reader must pass."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fdtool import FlightData
from fdtool.io import read, sha256_file
from fdtool.units import parse_unit

META_KEYS = ("format", "path", "sha256", "start_time_ns", "flight_id")


def check_reader(path: Path, format: str, **options) -> FlightData:  # noqa: A002
    """Assert the reader contract on ``path`` and return the flight.

    float64 times, strictly increasing per channel, the earliest sample at t = 0;
    float64 values of the same length; units that parse; the meta keys with the
    right format, path, sha256 and flight id; a ``read`` step; and the same file
    read twice gives identical channels.
    """
    f = read(path, format=format, **options)
    assert len(f) > 0, "no channels"
    for c in f:
        assert c.time.dtype == np.float64 and c.values.dtype == np.float64, c.name
        assert c.time.shape == c.values.shape, c.name
        assert c.samples > 0, c.name
        assert np.all(np.isfinite(c.time)), c.name
        assert np.all(np.diff(c.time) > 0), f"{c.name}: times not strictly increasing"
        assert c.time[0] >= 0.0, c.name
        if c.unit:
            parse_unit(c.unit)  # raises ConfigError for an unknown unit
    assert min(c.time[0] for c in f) == 0.0, "flight does not start at t = 0"
    meta = f.meta
    for k in META_KEYS:
        assert k in meta, f"meta key {k!r} missing"
    assert meta["format"] == format
    assert Path(meta["path"]) == Path(path)
    assert meta["sha256"] == sha256_file(path)
    assert meta["flight_id"] == Path(path).name.split(".")[0]
    assert meta["start_time_ns"] is None or isinstance(meta["start_time_ns"], int)
    assert format in meta, "format extras missing"
    assert f.history and f.history[0].name == "read"
    assert f.history[0].params["sha256"] == meta["sha256"]
    g = read(path, format=format, **options)
    assert g.names == f.names
    for c in f:
        d = g[c.name]
        assert c.unit == d.unit
        np.testing.assert_array_equal(c.time, d.time)
        np.testing.assert_array_equal(c.values, d.values)
    return f
