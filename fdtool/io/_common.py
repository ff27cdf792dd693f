"""Helpers shared by the readers: time bases, channel assembly, warnings.

Readers collect *raw* channels (sample times as integer nanoseconds or float
seconds in the log's own clock, values, unit) and hand them to
:func:`build_flight`, which puts every channel on float64 seconds from the
flight start (the earliest sample of the file) so that all formats agree.
Integer clocks are subtracted in integer arithmetic first: epoch nanoseconds
(~1.5e18) do not fit a float64 mantissa, their differences do.
"""

from __future__ import annotations

import hashlib
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from ..errors import DataQualityWarning, ReaderError
from ..flight import Channel, FlightData, ProcessingStep
from .._json import jsonable

#: epoch nanoseconds below this are not a plausible wall clock (before 2001-09-09)
EPOCH_NS_MIN = 1_000_000_000 * 1_000_000_000


@dataclass
class RawChannel:
    """A channel as found in the log, before the common time base.

    Attributes
    ----------
    name : str
        Source name.
    time : numpy.ndarray
        Sample times: int64 nanoseconds (``time_unit="ns"``) or float64 seconds.
    values : numpy.ndarray
        Samples (converted to float64 by :func:`build_flight`).
    unit : str
        Unit as written in the log ("" when unknown).
    meta : dict
        Format extras for :attr:`fdtool.flight.Channel.meta`.
    """

    name: str
    time: np.ndarray
    values: np.ndarray
    unit: str = ""
    meta: dict[str, Any] = field(default_factory=dict)


def sha256_file(path: str | Path) -> str:
    """SHA-256 hex digest of a file's bytes.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    str
        64 lowercase hex digits.
    """
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def check_time(t: np.ndarray, where: str) -> np.ndarray | None:
    """Check a time column; return the index that sorts it and drops duplicates, or None if clean.

    Decreasing or repeated stamps can still be used (a logger that re-sent a
    sample, records flushed out of order): they are sorted (stable) and repeats
    dropped, keeping the last sample at a stamp, with a
    :class:`DataQualityWarning` naming ``where``.

    Parameters
    ----------
    t : numpy.ndarray
        Times (any numeric dtype), finite.
    where : str
        File / channel for the warning.

    Returns
    -------
    numpy.ndarray or None
        Index array to apply to times and values, or None when ``t`` is already
        strictly increasing.
    """
    if t.size < 2:
        return None
    d = np.diff(t)
    if np.all(d > 0):
        return None
    n_back = int(np.count_nonzero(d < 0))
    order = np.argsort(t, kind="stable")
    ts = t[order]
    keep = np.r_[ts[1:] != ts[:-1], True]  # last of each run of equal stamps
    n_dup = int(keep.size - np.count_nonzero(keep))
    parts = []
    if n_back:
        parts.append(f"{n_back} decreasing timestamp(s) (sorted)")
    if n_dup:
        parts.append(f"{n_dup} duplicate timestamp(s) (dropped, last kept)")
    warnings.warn(f"{where}: {' and '.join(parts)}", DataQualityWarning, stacklevel=3)
    return order[keep]


def build_flight(
    raw: Iterable[RawChannel],
    *,
    fmt: str,
    path: str | Path,
    sha256: str,
    time_unit: str = "ns",
    epoch: bool = False,
    extras: Mapping[str, Any] | None = None,
    options: Mapping[str, Any] | None = None,
    flight_id: str | None = None,
    start_time_ns: int | None = None,
) -> FlightData:
    """Assemble a :class:`FlightData` on the common time base.

    Parameters
    ----------
    raw : iterable of RawChannel
        Channels with times in the log's clock.
    fmt : str
        Format name for ``meta["format"]``.
    path : str or Path
        Source file (or folder / first file of a multi-file flight).
    sha256 : str
        Digest of the source.
    time_unit : {"ns", "s"}
        Unit of the raw times: int64 ns or float64 s.
    epoch : bool
        True when the raw clock is the Unix epoch, so ``start_time_ns`` is known.
    extras : mapping, optional
        Format extras, stored under ``meta[fmt]``.
    options : mapping, optional
        Reader options (recorded in the ``read`` processing step).
    flight_id : str, optional
        Defaults to the file stem.
    start_time_ns : int, optional
        Epoch ns of t = 0 when known by other means (overrides ``epoch``).

    Returns
    -------
    FlightData
        Times in float64 s from the earliest sample of the file.
    """
    raw = [r for r in raw]
    firsts = [r.time[0] for r in raw if r.time.size]
    chans = []
    # channels of one topic share one time array: convert it once and share the (read-only)
    # result, so that Channel does not copy it per channel
    shared: dict[int, np.ndarray] = {}
    if time_unit == "ns":
        t0 = int(min(int(x) for x in firsts)) if firsts else 0
        for r in raw:
            t = shared.get(id(r.time))
            if t is None:
                t = (np.asarray(r.time, dtype=np.int64) - np.int64(t0)).astype(np.float64)
                t *= 1e-9
                t.setflags(write=False)
                shared[id(r.time)] = t
            chans.append(Channel(r.name, t, np.asarray(r.values, dtype=np.float64), r.unit, meta=r.meta))
        t0_ns = t0 if (epoch and firsts) else None
    elif time_unit == "s":
        t0f = float(min(float(x) for x in firsts)) if firsts else 0.0
        for r in raw:
            t = np.asarray(r.time, dtype=np.float64) - t0f
            chans.append(Channel(r.name, t, np.asarray(r.values, dtype=np.float64), r.unit, meta=r.meta))
        t0_ns = int(round(t0f * 1e9)) if (epoch and firsts) else None
    else:  # pragma: no cover - programming error
        raise ValueError(time_unit)
    if start_time_ns is not None:
        t0_ns = int(start_time_ns)
    from ..units import is_known_unit

    unknown = sorted({f"{c.name} [{c.unit}]" for c in chans if c.unit and not is_known_unit(c.unit)})
    if unknown:
        # still usable as raw numbers; apply_mapping refuses them if they are mapped
        warnings.warn(f"{path}: unknown unit(s) on {len(unknown)} channel(s): {', '.join(unknown[:6])}"
                      f"{', ...' if len(unknown) > 6 else ''}", DataQualityWarning, stacklevel=3)
    p = Path(path)
    meta: dict[str, Any] = {
        "format": fmt,
        "path": str(p),
        "sha256": sha256,
        "start_time_ns": t0_ns,
        "flight_id": flight_id or p.name.split(".")[0],
        fmt: dict(extras or {}),
    }
    # the log's own clock at t = 0, so that raw integer stamps can be recovered:
    # raw_ns = clock_t0_ns + round(t * 1e9)
    meta[fmt]["clock_t0_ns"] = (t0 if time_unit == "ns" else int(round(t0f * 1e9))) if firsts else None
    step = ProcessingStep("read", {"format": fmt, "path": str(p), "sha256": sha256,
                                   "options": {k: jsonable(v) for k, v in (options or {}).items()}})
    return FlightData(chans, meta, (step,))




def require_file(path: Path) -> Path:
    """Check that ``path`` is an existing, non-empty regular file (one-line ReaderError otherwise)."""
    if not path.exists():
        raise ReaderError(f"{path}: no such file")
    if path.is_dir():
        raise ReaderError(f"{path}: is a directory, not a log file")
    if path.stat().st_size == 0:
        raise ReaderError(f"{path}: empty file")
    return path


def lazy_import(module: str, extra: str, path: Path | str, what: str) -> Any:
    """Import an optional module or raise a ReaderError naming the extra to install."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise ReaderError(
            f"{path}: reading {what} needs the '{extra}' extra: pip install 'fdtool[{extra}]'"
        ) from None


class stdout_to_stderr:
    """Send everything written to stdout, at the file-descriptor level too, to stderr.

    pymavlink's C indexer and pyulog print diagnostics ("bad header ...") to the
    process stdout; with ``fdtool info --json`` that would corrupt the JSON, and
    ``contextlib.redirect_stdout`` cannot catch output of C code.  So fd 1 is
    pointed at fd 2 (``os.dup2``) for the duration, and ``sys.stdout`` at
    ``sys.stderr`` for Python-level prints.
    """

    def __enter__(self) -> "stdout_to_stderr":
        import os
        import sys

        self._saved_sys = sys.stdout
        try:
            sys.stdout.flush()
        except (AttributeError, ValueError, OSError):
            pass
        self._saved_fd = None
        try:
            self._saved_fd = os.dup(1)
            os.dup2(2, 1)
        except OSError:
            self._saved_fd = None
        sys.stdout = sys.stderr
        return self

    def __exit__(self, *exc: Any) -> None:
        import os
        import sys

        try:
            sys.stderr.flush()
        except (AttributeError, ValueError, OSError):
            pass
        if self._saved_fd is not None:
            os.dup2(self._saved_fd, 1)
            os.close(self._saved_fd)
        sys.stdout = self._saved_sys


def unit_from_rules(field: str, rules: Sequence[tuple[re.Pattern[str], str]]) -> str:
    """The unit of the first ``(pattern, unit)`` rule whose pattern matches ``field``; ``""`` if none."""
    for pat, unit in rules:
        if pat.search(field):
            return unit
    return ""
