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


#: longest plausible flight log, s (10 days; the longest crewed non-stop flight without
#: refuelling took 9 days): a longer span is a clock glitch or unrelated clocks, not a flight
MAX_SPAN_S = 10 * 86400
MAX_SPAN_NS = MAX_SPAN_S * 1_000_000_000
#: largest magnitude of a stamp in ns: 2**62 (146 years) leaves headroom so that the
#: difference of any two valid stamps fits int64 (no overflow, no negative duration)
_NS_LIMIT = 1 << 62

#: spellings of "no sample" in text tables (pandas' default NA strings without the NaN
#: spellings: ``nan`` / ``NaN`` in a cell is a NaN sample, reported as such)
MISSING_STRINGS = ("", "#N/A", "#N/A N/A", "#NA", "<NA>", "N/A", "NA", "NULL", "None", "n/a", "null")


def stamps_to_ns(t: np.ndarray, ns_per_unit: int, where: str,
                 missing: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """Convert a clock column to int64 ns without overflow; mark the stamps that are not valid.

    A stamp is invalid when it is null or not finite, when its magnitude in ns is
    2**62 or more (146 years: it would overflow differences), or when it lies more
    than :data:`MAX_SPAN_S` from the median stamp of the column (a 1e30 cell, a
    stamp of another clock).

    Parameters
    ----------
    t : numpy.ndarray
        Stamps in the column's unit (any integer or float dtype; object arrays of
        Python numbers are converted to float64).
    ns_per_unit : int
        Nanoseconds per unit of ``t`` (1 for ns, 1000 for µs, 10**9 for s).
    where : str
        File / column for errors.
    missing : numpy.ndarray, optional
        Boolean mask of null stamps (a column type without NaN: Parquet integers).

    Returns
    -------
    ns : numpy.ndarray
        int64 ns, 0 at invalid stamps.
    ok : numpy.ndarray or None
        Boolean mask of valid stamps, or None when all are valid.
    """
    a = np.asarray(t)
    f = int(ns_per_unit)
    lim = _NS_LIMIT // f
    if a.dtype.kind == "b":
        a = a.astype(np.int64)
    ok: np.ndarray | None = None
    if a.dtype.kind in "iu":
        # one min/max pass decides for the usual clean clock; a mask only when it is not
        wide = a.dtype.itemsize == 8
        if a.size and wide and not (int(a.max()) <= lim and (a.dtype.kind == "u" or int(a.min()) >= -lim)):
            ok = (a <= np.uint64(lim)) if a.dtype.kind == "u" else ((a >= -lim) & (a <= lim))
            ns = np.where(ok, a, 0).astype(np.int64) * np.int64(f)
        else:
            ns = a.astype(np.int64) * np.int64(f)
    elif a.dtype.kind not in "fO":
        raise ReaderError(f"{where}: time stamps are not numbers ({a.dtype})")
    else:
        try:
            x = a.astype(np.float64)
        except (TypeError, ValueError, OverflowError):
            raise ReaderError(f"{where}: time stamps are not numbers") from None
        with np.errstate(invalid="ignore", over="ignore"):
            y = x * float(f)
            # NaN and Inf fail the comparison too: one pass decides for a clean clock
            if not (y.size == 0 or float(np.max(np.abs(y))) < float(_NS_LIMIT)):
                ok = np.isfinite(y) & (np.abs(y) < float(_NS_LIMIT))
                y = np.where(ok, y, 0.0)
            ns = np.round(y).astype(np.int64)
    if missing is not None and np.any(missing):
        ok = ~np.asarray(missing, dtype=bool) if ok is None else ok & ~np.asarray(missing, dtype=bool)
        ns[~ok] = 0
    if ns.size and (ok is None or ok.any()):
        good = ns if ok is None else ns[ok]
        # the median of at most ~1000 evenly spread stamps: robust to a minority of wild
        # stamps, and cheap on a long log
        med = int(np.median(good[:: max(1, good.size // 1000)]))
        lo, hi = med - MAX_SPAN_NS, med + MAX_SPAN_NS
        if not (int(good.min()) >= lo and int(good.max()) <= hi):
            near = (ns >= lo) & (ns <= hi)
            ok = near if ok is None else ok & near
    if ok is None or bool(ok.all()):
        return ns, None
    return ns, ok


def time_base(t: np.ndarray, ns_per_unit: int, where: str,
              missing: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """The shared time-base rule of every reader: valid stamps, in order, without repeats.

    Invalid stamps (see :func:`stamps_to_ns`) are dropped with their samples and
    a :class:`DataQualityWarning` giving the count; if they are half the stamps
    or more, the column is not a clock and a :class:`ReaderError` is raised.
    Then decreasing and repeated stamps are sorted / de-duplicated by
    :func:`check_time`.

    Parameters
    ----------
    t : numpy.ndarray
        Stamps in the column's unit.
    ns_per_unit : int
        Nanoseconds per unit of ``t``.
    where : str
        File / column for warnings and errors.
    missing : numpy.ndarray, optional
        Boolean mask of null stamps.

    Returns
    -------
    ns : numpy.ndarray
        Strictly increasing int64 ns.
    index : numpy.ndarray or None
        Index to apply to the column's samples (None when nothing was dropped or moved).
    """
    ns, ok = stamps_to_ns(t, ns_per_unit, where, missing)
    index: np.ndarray | None = None
    if ok is not None:
        n_bad = int(ok.size - np.count_nonzero(ok))
        if 2 * n_bad >= ok.size:
            raise ReaderError(f"{where}: not a clock: {n_bad} of {ok.size} time stamps are missing, not finite "
                              f"or out of range")
        warnings.warn(f"{where}: {n_bad} sample(s) with an invalid time stamp (missing, not finite, out of "
                      f"range or more than {MAX_SPAN_S // 86400} days from the others) dropped",
                      DataQualityWarning, stacklevel=3)
        index = np.flatnonzero(ok)
        ns = ns[index]
    order = check_time(ns, where)
    if order is not None:
        ns = ns[order]
        index = order if index is None else index[order]
    return ns, index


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
    if t.dtype.kind == "f" and not np.all(np.isfinite(t)):  # pragma: no cover - programming error
        raise ValueError(f"{where}: check_time needs finite times")
    if bool(np.all(t[1:] > t[:-1])):
        return None
    n_back = int(np.count_nonzero(t[1:] < t[:-1]))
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


def _time_bases(raw: list[RawChannel], time_unit: str, where: str) -> None:
    """Put every raw channel's time on valid, strictly increasing int64 ns (in place).

    Channels that share one time array (one topic, one table) are fixed together,
    so they keep sharing it.  A reader that already applied :func:`time_base`
    passes through unchanged; one that did not cannot hand over invalid, unsorted
    or overflowing stamps.
    """
    groups: dict[int, list[RawChannel]] = {}
    for r in raw:
        groups.setdefault(id(r.time), []).append(r)
    for members in groups.values():
        t = np.asarray(members[0].time)
        if t.ndim != 1 or any(np.shape(m.values)[:1] != t.shape for m in members):
            raise ReaderError(f"{where}: channel {members[0].name!r}: times and samples differ in length")
        if time_unit == "ns" and t.dtype == np.int64 and (t.size < 2 or bool(np.all(t[1:] > t[:-1]))) \
                and (t.size == 0 or (-_NS_LIMIT < int(t[0]) and int(t[-1]) < _NS_LIMIT)):
            continue  # already clean: no copy
        ns, index = time_base(t, 1 if time_unit == "ns" else 1_000_000_000,
                              f"{where}: channel {members[0].name!r}" if len(members) == 1 else
                              f"{where}: time base of {members[0].name!r} and {len(members) - 1} other channel(s)")
        for m in members:
            m.time = ns
            if index is not None:
                m.values = np.asarray(m.values)[index]


def _finite_samples(chans: list[Channel], where: str) -> tuple[list[Channel], dict[str, int], list[str]]:
    """Drop NaN / Inf samples of every channel: the one rule of all readers.

    A missing cell (an empty CSV cell, a Parquet or JSON null, a field a message
    lacks) is no sample and never reaches here; a NaN or ±Inf value that was
    logged is a bad sample: dropped, counted per channel and reported with one
    :class:`DataQualityWarning` per channel.  A channel left without samples is
    left out (one warning lists them).
    """
    out: list[Channel] = []
    counts: dict[str, int] = {}
    empty: list[str] = []
    for c in chans:
        with np.errstate(over="ignore", invalid="ignore"):
            total = np.sum(c.values)
        if np.isfinite(total):  # a finite sum: every sample is finite (one pass, no mask)
            out.append(c)
            continue
        ok = np.isfinite(c.values)
        if ok.all():  # finite samples whose sum overflowed
            out.append(c)
            continue
        n_bad = int(c.values.size - np.count_nonzero(ok))
        counts[c.name] = n_bad
        if n_bad == c.values.size:
            empty.append(c.name)
            continue
        warnings.warn(f"{where}: channel {c.name!r}: {n_bad} of {c.values.size} samples are NaN or Inf (dropped)",
                      DataQualityWarning, stacklevel=4)
        out.append(c.replace(time=c.time[ok], values=c.values[ok]))
    if empty:
        warnings.warn(f"{where}: {len(empty)} channel(s) hold only NaN / Inf samples, skipped: "
                      f"{', '.join(empty[:6])}{', ...' if len(empty) > 6 else ''}", DataQualityWarning, stacklevel=4)
    return out, counts, empty


def check_flight_times(flight: FlightData) -> None:
    """Assert the promises of a read flight's time bases (the check the fuzzer applies).

    Every channel: float64 times, finite, strictly increasing, at or after
    t = 0, within :data:`MAX_SPAN_S` of the flight start; finite values of the
    same length.

    Raises
    ------
    ReaderError
        Naming the flight and the channel that breaks a promise.
    """
    where = flight.meta.get("path", flight.flight_id)
    for c in flight:
        t = c.time
        bad = None
        if t.dtype != np.float64 or t.shape != c.values.shape:
            bad = "times are not float64 of the samples' length"
        elif t.size == 0:
            bad = "no samples"
        elif not (np.all(np.isfinite(t)) and np.all(np.isfinite(c.values))):
            bad = "non-finite times or samples"
        elif t.size > 1 and not bool(np.all(t[1:] > t[:-1])):
            bad = "times not strictly increasing"
        elif t[0] < 0.0 or t[-1] > MAX_SPAN_S:
            bad = f"times outside [0, {MAX_SPAN_S}] s"
        if bad:
            raise ReaderError(f"{where}: channel {c.name!r}: {bad}")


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
        Unit of the raw times: int64 ns or float64 s.  Whatever a reader hands
        over passes the shared time-base rule here (:func:`time_base`): invalid
        stamps dropped, sorted, de-duplicated, no overflow, a span of at most
        :data:`MAX_SPAN_S`; NaN / Inf samples are dropped and counted per channel
        (``meta["nonfinite_samples"]`` and the ``read`` step's params).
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
    p = Path(path)
    seen: set[str] = set()
    for r in raw:
        if r.name in seen:  # two columns / fields of one name (a Parquet schema may repeat one)
            raise ReaderError(f"{p}: two channels named {r.name!r}")
        seen.add(r.name)
    # the shared time-base check: valid stamps, strictly increasing, no overflow
    _time_bases(raw, time_unit, str(p))
    firsts = [int(r.time[0]) for r in raw if r.time.size]
    lasts = [int(r.time[-1]) for r in raw if r.time.size]
    t0 = min(firsts) if firsts else 0
    if firsts and max(lasts) - t0 > MAX_SPAN_NS:
        first = next(r.name for r in raw if r.time.size and int(r.time[0]) == t0)
        last = next(r.name for r in raw if r.time.size and int(r.time[-1]) == max(lasts))
        raise ReaderError(f"{p}: channel {last!r} ends {(max(lasts) - t0) * 1e-9:.4g} s after channel {first!r} "
                          f"starts: longer than any flight log ({MAX_SPAN_S // 86400} days); a clock glitch or "
                          f"channels on unrelated clocks")
    chans = []
    # channels of one topic share one time array: convert it once and share the (read-only)
    # result, so that Channel does not copy it per channel
    shared: dict[int, np.ndarray] = {}
    for r in raw:
        t = shared.get(id(r.time))
        if t is None:
            t = (r.time - np.int64(t0)).astype(np.float64)  # no overflow: the span is checked above
            t *= 1e-9
            t.setflags(write=False)
            shared[id(r.time)] = t
        try:
            v = np.asarray(r.values, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):
            raise ReaderError(f"{p}: channel {r.name!r}: samples are not numbers") from None
        chans.append(Channel(r.name, t, v, r.unit, meta=r.meta))
    chans, nonfinite, _empty = _finite_samples(chans, str(p))
    if raw and not chans:
        raise ReaderError(f"{p}: no finite samples in any channel")
    t0_ns = t0 if (epoch and firsts) else None
    if start_time_ns is not None:
        t0_ns = int(start_time_ns)
    from ..units import is_known_unit

    unknown = sorted({f"{c.name} [{c.unit}]" for c in chans if c.unit and not is_known_unit(c.unit)})
    if unknown:
        # still usable as raw numbers; apply_mapping refuses them if they are mapped
        warnings.warn(f"{path}: unknown unit(s) on {len(unknown)} channel(s): {', '.join(unknown[:6])}"
                      f"{', ...' if len(unknown) > 6 else ''}", DataQualityWarning, stacklevel=3)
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
    meta[fmt]["clock_t0_ns"] = t0 if firsts else None
    params: dict[str, Any] = {"format": fmt, "path": str(p), "sha256": sha256,
                              "options": {k: jsonable(v) for k, v in (options or {}).items()}}
    if nonfinite:
        # NaN / Inf samples dropped per channel: in the meta and the provenance, as data quality
        meta["nonfinite_samples"] = dict(nonfinite)
        params["nonfinite_samples"] = dict(nonfinite)
    step = ProcessingStep("read", params)
    return FlightData(chans, meta, (step,))




def require_file(path: Path) -> Path:
    """Check that ``path`` is an existing, non-empty, readable file (one-line ReaderError otherwise)."""
    if not path.exists():
        raise ReaderError(f"{path}: no such file")
    if path.is_dir():
        raise ReaderError(f"{path}: is a directory, not a log file")
    if path.stat().st_size == 0:
        raise ReaderError(f"{path}: empty file")
    try:  # unreadable (permissions, an I/O error): one line now, not a traceback from a library later
        with open(path, "rb") as f:
            f.read(1)
    except OSError as e:
        raise ReaderError(f"{path}: cannot read ({e.strerror or e})") from None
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
