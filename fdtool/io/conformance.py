"""The reader conformance check: the contract every reader keeps, fdtool's own and a plugin's.

:func:`check_reader` reads a file twice and checks what :func:`fdtool.read` promises
(``docs/interfaces.md``): float64 times strictly increasing per channel with the
earliest sample at t = 0, float64 values of the same length, units fdtool parses,
the ``meta`` keys with the right format, path, sha256 and flight id, the format's
extras under ``meta[format]``, a ``read`` processing step, and the same channels
from a second read.  A plugin's tests call it on a file of their format::

    from fdtool.io.conformance import check_reader
    check_reader("sample.fake", "fake")
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, FdtoolError
from ..flight import FlightData
from ..units import parse_unit
from . import read, sha256_file

#: keys every reader puts in ``FlightData.meta``
META_KEYS = ("format", "path", "sha256", "start_time_ns", "flight_id")


class ConformanceError(FdtoolError, AssertionError):
    """A reader broke the reader contract (the message names the file, format and rule)."""


def check_reader(path: str | Path, format: str, **options: Any) -> FlightData:  # noqa: A002
    """Check the reader contract on ``path`` read as ``format``; return the flight.

    Parameters
    ----------
    path : str or Path
        A file of the format.
    format : str
        Format name (:func:`fdtool.io.registry.formats`).
    **options
        Reader options, passed to both reads.

    Raises
    ------
    ConformanceError
        The first rule broken (an ``AssertionError``, so test runners report it as a failure).
    ReaderError
        The file cannot be read at all.
    """
    where = f"{path} ({format})"

    def require(ok: Any, rule: str) -> None:
        if not ok:
            raise ConformanceError(f"{where}: {rule}")

    f = read(path, format=format, **options)
    require(len(f) > 0, "no channels")
    for c in f:
        require(c.time.dtype == np.float64 and c.values.dtype == np.float64, f"{c.name}: times and values must be float64")
        require(c.time.shape == c.values.shape, f"{c.name}: times and values differ in length")
        require(c.samples > 0, f"{c.name}: no samples")
        require(np.all(np.isfinite(c.time)), f"{c.name}: non-finite times")
        require(np.all(np.diff(c.time) > 0), f"{c.name}: times not strictly increasing")
        require(c.time[0] >= 0.0, f"{c.name}: a time before the flight start")
        if c.unit:
            try:
                parse_unit(c.unit)
            except ConfigError as e:
                require(False, f"{c.name}: unit {c.unit!r} does not parse ({e})")
    require(min(c.time[0] for c in f) == 0.0, "the flight does not start at t = 0")
    meta = f.meta
    for k in META_KEYS:
        require(k in meta, f"meta key {k!r} missing")
    require(meta["format"] == format, f"meta['format'] is {meta['format']!r}")
    require(Path(meta["path"]) == Path(path), f"meta['path'] is {meta['path']!r}")
    require(meta["sha256"] == sha256_file(path), "meta['sha256'] is not the file's sha256")
    require(meta["flight_id"] == Path(path).name.split(".")[0],
            f"meta['flight_id'] is {meta['flight_id']!r}, not the file name up to its first dot")
    require(meta["start_time_ns"] is None or isinstance(meta["start_time_ns"], int),
            "meta['start_time_ns'] must be None or an int (epoch ns)")
    require(format in meta, f"format extras meta[{format!r}] missing")
    require(f.history and f.history[0].name == "read", "no 'read' processing step first in the history")
    require(f.history[0].params.get("sha256") == meta["sha256"], "the 'read' step does not record the sha256")
    g = read(path, format=format, **options)
    require(g.names == f.names, "a second read gives other channels")
    for c in f:
        d = g[c.name]
        require(c.unit == d.unit and np.array_equal(c.time, d.time) and np.array_equal(c.values, d.values),
                f"{c.name}: a second read gives other samples")
    return f


__all__ = ["META_KEYS", "ConformanceError", "check_reader"]
