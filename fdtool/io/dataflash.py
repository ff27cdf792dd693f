"""ArduPilot DataFlash ``.bin`` reader (pymavlink, the ``dataflash`` extra).

Driven by the log's own FMT records, so other firmware versions with other
field layouts read the same way.  pymavlink only indexes the file (offsets of
every record per message type); each message type is then decoded in one shot:
a numpy structured dtype from the FMT format string, a row gather of all its
records, and a view (ecosystem notes §2.3: ~170× pymavlink's message loop).
pymavlink's clock search (``init_clock``, which can walk the whole log when
there is no GPS) is skipped: ``TimeUS`` (µs since boot) is the time base.

Units: FMTU records give each field a unit id and a multiplier id (UNIT, MULT).
Format characters with their own scaling (``c C e E`` ×0.01, ``L`` ×1e-7) are
scaled as pymavlink does; other fields get the FMTU multiplier applied, so values
are in the base unit.  Messages with an instance field (``IMU.I``) are split per
instance: ``IMU[0]/GyrX``, ``IMU[1]/GyrX``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ..errors import ReaderError
from ..flight import FlightData
from ._common import (EPOCH_NS_MIN, RawChannel, build_flight, lazy_import, require_file, sha256_file, stdout_to_stderr,
                      time_base)

HEAD = b"\xa3\x95"

#: format character -> (numpy dtype, scale applied by ArduPilot's convention)
NP_FORMATS: dict[str, tuple[Any, float | None]] = {
    "b": ("i1", None), "B": ("u1", None), "h": ("<i2", None), "H": ("<u2", None),
    "i": ("<i4", None), "I": ("<u4", None), "f": ("<f4", None), "d": ("<f8", None),
    "n": ("S4", None), "N": ("S16", None), "Z": ("S64", None),
    "c": ("<i2", 0.01), "C": ("<u2", 0.01), "e": ("<i4", 0.01), "E": ("<u4", 0.01),
    "L": ("<i4", 1e-7), "M": ("u1", None), "q": ("<i8", None), "Q": ("<u8", None),
    "a": (("<i2", (32,)), None),
}

#: ArduPilot UNIT labels -> fdtool unit spelling
_UNIT_LABELS = {
    "m/s/s": "m/s^2", "rad/s/s": "rad/s^2", "deg/s/s": "deg/s^2", "µs": "us", "us": "us", "s": "s",
    "instance": "", "": "", "degheading": "deg", "deglatitude": "deg", "deglongitude": "deg",
    "Gauss": "gauss", "mGauss": "gauss", "A.h": "", "Ah": "", "UNKNOWN": "",
}
_MGAUSS = {"mGauss"}


def _unit_label(label: str) -> tuple[str, float]:
    """fdtool unit and an extra factor for an ArduPilot unit label."""
    if label in _MGAUSS:
        return "gauss", 1e-3
    return _UNIT_LABELS.get(label, label), 1.0


def _dtype(fmt: str, columns: list[str]) -> np.dtype:
    fields = []
    for ch, col in zip(fmt, columns):
        if ch not in NP_FORMATS:
            raise KeyError(ch)
        fields.append((col, NP_FORMATS[ch][0]))
    return np.dtype(fields)  # packed (no alignment), little-endian, as ArduPilot writes


def _decode(buf: np.ndarray, offsets: np.ndarray, dt: np.dtype) -> np.ndarray:
    """All records of one type at ``offsets`` (start of payload) viewed as ``dt``."""
    size = dt.itemsize
    offsets = offsets[offsets + size <= buf.size]  # a record cut off by the end of the file
    if offsets.size == 0:
        return np.empty(0, dtype=dt)
    view = np.lib.stride_tricks.as_strided(buf, (buf.size - size + 1, size), (1, 1))
    return np.ascontiguousarray(view[offsets]).view(dt).ravel()


def _text(x: Any) -> str:
    return x.split(b"\0", 1)[0].decode("utf-8", "replace") if isinstance(x, bytes) else str(x)


def read_dataflash(path: str | Path, messages: Iterable[str] | None = None) -> FlightData:
    """Read an ArduPilot DataFlash ``.bin`` log.

    Parameters
    ----------
    path : str or Path
        The log.
    messages : iterable of str, optional
        Only these message types (``"IMU"``, ``"ATT"``...).

    Returns
    -------
    FlightData
        Channels ``<MSG>/<field>`` or ``<MSG>[<instance>]/<field>``, times from
        ``TimeUS`` in s from the earliest sample; parameters (PARM) and text
        messages (MSG) in ``meta["dataflash"]``; ``meta["start_time_ns"]`` from the
        GPS week and time of week of the first 3-D fix, else None.

    Raises
    ------
    ReaderError
        Not a DataFlash log, no FMT records, or pymavlink missing (extra ``dataflash``).
    """
    p = require_file(Path(path))
    with open(p, "rb") as f:
        head = f.read(3)
    if head[:2] != HEAD:
        raise ReaderError(f"{p}: not an ArduPilot DataFlash log (bad magic)")
    DFReader = lazy_import("pymavlink.DFReader", "dataflash", p, "ArduPilot DataFlash logs")

    class _IndexOnly(DFReader.DFReader_binary):  # type: ignore[name-defined,misc]
        def init_clock(self) -> None:  # pymavlink's clock search can scan the whole log; TimeUS is enough
            self.clock = None

    try:
        with stdout_to_stderr():  # the C indexer prints 'bad header' at fd level
            log = _IndexOnly(str(p))
    except Exception as e:  # pymavlink raises bare Exceptions on unsupported formats
        raise ReaderError(f"{p}: corrupt DataFlash log ({type(e).__name__}: {e})") from None
    try:
        return _extract(p, log, set(messages) if messages is not None else None)
    finally:
        try:
            log.filehandle.close()
        except Exception:  # already closed / mmap still referenced: nothing to leak on read-only
            pass


def _extract(p: Path, log: Any, want: set[str] | None) -> FlightData:
    buf = np.frombuffer(log.data_map, dtype=np.uint8)
    formats = log.formats
    by_name = {f.name: tid for tid, f in formats.items()}
    if len(formats) <= 1:
        raise ReaderError(f"{p}: no FMT records (not a DataFlash log?)")

    def records(name: str, *fields: str) -> np.ndarray | None:
        """All records of message ``name`` (None when absent or without the named fields)."""
        tid = by_name.get(name)
        if tid is None or not log.offsets[tid]:
            return None
        fmt = formats[tid]
        try:
            dt = _dtype(fmt.format, fmt.columns)
        except (KeyError, ValueError, TypeError):  # unknown format character, repeated column names
            return None
        if dt.itemsize != fmt.len - 3 or any(f not in dt.names for f in fields):
            return None
        return _decode(buf, np.asarray(log.offsets[tid], dtype=np.int64) + 3, dt)

    # units and multipliers, from the log itself
    unit_lookup: dict[str, str] = {}
    mult_lookup: dict[str, float] = {}
    fmtu: dict[int, tuple[str, str]] = {}
    r = records("UNIT", "Id", "Label")
    if r is not None:
        for rec in r:
            unit_lookup[chr(int(rec["Id"]) & 0xFF)] = _text(rec["Label"])
    r = records("MULT", "Id", "Mult")
    if r is not None:
        for rec in r:
            mult_lookup[chr(int(rec["Id"]) & 0xFF)] = float(rec["Mult"])
    r = records("FMTU", "FmtType", "UnitIds", "MultIds")
    if r is not None:
        for rec in r:
            fmtu[int(rec["FmtType"])] = (_text(rec["UnitIds"]), _text(rec["MultIds"]))
    params: dict[str, float] = {}
    r = records("PARM", "Name", "Value")
    if r is not None:
        for rec in r:
            params[_text(rec["Name"])] = float(rec["Value"])
    texts = []
    r = records("MSG", "Message")
    if r is not None:
        tcol = "TimeUS" if "TimeUS" in r.dtype.names else None
        texts = [{"TimeUS": int(rec[tcol]) if tcol else None, "message": _text(rec["Message"])} for rec in r]

    raw: list[RawChannel] = []
    skipped: dict[str, str] = {}
    skip_types = {"FMT", "FMTU", "UNIT", "MULT", "PARM", "MSG"}
    for tid, fmt in sorted(formats.items()):
        name = fmt.name
        if name in skip_types or not log.offsets[tid] or (want is not None and name not in want):
            continue
        if "TimeUS" not in fmt.columns:
            skipped[name] = "no TimeUS field"
            continue
        try:
            dt = _dtype(fmt.format, fmt.columns)
        except KeyError as e:
            skipped[name] = f"unknown format character {e}"
            continue
        except (ValueError, TypeError) as e:  # e.g. a column name given twice
            skipped[name] = f"unusable FMT record ({e})"
            continue
        if dt.itemsize != fmt.len - 3:
            skipped[name] = f"FMT length {fmt.len} does not match format {fmt.format!r}"
            continue
        rec = _decode(buf, np.asarray(log.offsets[tid], dtype=np.int64) + 3, dt)
        if rec.size == 0:
            continue
        uids, mids = fmtu.get(tid, ("", ""))
        inst_field = fmt.instance_field
        groups: list[tuple[str, np.ndarray]]
        if inst_field is not None and inst_field in dt.names:
            inst = rec[inst_field]
            groups = [(f"{name}[{int(k)}]", rec[inst == k]) for k in np.unique(inst)]
        else:
            groups = [(name, rec)]
        for label, g in groups:
            # µs since boot (uint64 in most formats): converted without overflow, by the shared rule
            t_ns, order = time_base(g["TimeUS"], 1000, f"{p}: message {label}")
            if order is not None:
                g = g[order]
            for i, (col, ch) in enumerate(zip(fmt.columns, fmt.format)):
                if col == "TimeUS" or col == inst_field or ch in "nNZ":
                    continue
                base, extra = _unit_label(unit_lookup.get(uids[i], "")) if i < len(uids) else ("", 1.0)
                fscale = NP_FORMATS[ch][1]
                mult = mult_lookup.get(mids[i]) if i < len(mids) else None
                # the format's own scaling wins (it already is ArduPilot's multiplier for c/C/e/E/L);
                # otherwise FMTU's multiplier brings raw integers to the base unit
                scale = fscale if fscale is not None else (mult if mult not in (None, 0.0) else 1.0)
                vals = g[col]
                if ch == "a":
                    for k in range(vals.shape[1]):
                        raw.append(RawChannel(f"{label}/{col}[{k}]", t_ns, vals[:, k].astype(np.float64), "",
                                              {"message": name}))
                    continue
                with np.errstate(invalid="ignore", over="ignore"):  # a corrupt multiplier: Inf/NaN samples
                    v = vals.astype(np.float64) * (scale * extra)
                raw.append(RawChannel(f"{label}/{col}", t_ns, v, base, {"message": name, "format": ch}))
    if not raw:
        raise ReaderError(f"{p}: no timed messages in the DataFlash log")
    extras = {"parameters": params, "messages": texts, "skipped": skipped,
              "types": {f.name: len(log.offsets[t]) for t, f in formats.items() if log.offsets[t]}}
    flight = build_flight(raw, fmt="dataflash", path=p, sha256=sha256_file(p), time_unit="ns", epoch=False,
                          extras=extras, options={"messages": sorted(want) if want else None})
    start = gps_start_time_ns(flight)
    return flight.with_meta(start_time_ns=start) if start is not None else flight


GPS_EPOCH_NS = 315_964_800 * 1_000_000_000  # 1980-01-06T00:00:00Z
GPS_UTC_LEAP_S = 18  # GPS - UTC since 2017-01-01


def gps_start_time_ns(flight: FlightData) -> int | None:
    """UTC epoch ns of t = 0 from the first GPS sample with a 3-D fix (GPS week ``GWk``, ms of week ``GMS``).

    Returns None when the log has no GPS time.  GPS time is converted to UTC with
    the 18 s leap-second offset in force since 2017.
    """
    for inst in ("GPS", "GPS[0]"):
        names = [f"{inst}/{k}" for k in ("GWk", "GMS", "Status")]
        if not all(n in flight for n in names):
            continue
        wk, ms, st = (flight[n] for n in names)
        ok = np.flatnonzero((st.values >= 3) & (wk.values > 0))
        if ok.size == 0:
            continue
        i = int(ok[0])
        utc_ns = GPS_EPOCH_NS + int(wk.values[i]) * 604_800 * 1_000_000_000 + int(ms.values[i]) * 1_000_000 \
            - GPS_UTC_LEAP_S * 1_000_000_000
        start = utc_ns - int(round(float(wk.time[i]) * 1e9))
        # a corrupt GPS week is no start time (a wall clock of 2001-2146 is)
        return start if EPOCH_NS_MIN <= start < (1 << 62) else None
    return None
