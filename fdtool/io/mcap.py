"""MCAP reader (columnar fast path) and writer.

Reading
-------
The pure-Python ``mcap`` reader parses every record of every chunk (~10-25 µs
per record) and ``mcap_ros2`` adds ~40 µs per decoded message, so a one-hour
flight would take minutes.  The fast path (the design verified in the project's
ecosystem notes, §1.4) works per channel and column-wise instead:

1. the summary's chunk indexes give each chunk's file offset and, per channel,
   the offset of its MessageIndex record;
2. a MessageIndex is an array of ``(log_time, offset)`` pairs: one
   ``np.frombuffer`` gives every message of that channel in the chunk;
3. each chunk is decompressed once (zstd / lz4 / none) and its CRC checked; the
   message records' own headers are checked against the index (opcode, channel,
   log time), and the summary and data-section CRCs are checked when present;
4. ROS 2 CDR payloads of one length are gathered as rows and *viewed* through a
   numpy structured dtype built from the ``ros2msg`` definition (checked:
   itemsize equals the payload length and every string / sequence length field
   equals the sample's); JSON payloads are joined into one JSON array and parsed
   in one call, then columnised.

Anything else (variable layouts, protobuf, other encodings) is decoded message by
message with the library's decoders and flattened the same way.  Files without a
summary or chunk indexes are read with the library's reader.

Names are ``<topic>/<field path>`` (``/imu/angular_velocity.y``, arrays
``/joy/data[2]``).  A message's own header stamp (``header.stamp`` of ROS, or
``timestamp`` of Foxglove schemas) is the time base when present
(``time_source="header"``); the other clock is kept as a channel
(``<topic>/log_time`` or ``<topic>/header.stamp``, s from the flight start).

Writing
-------
:func:`write_mcap` writes JSON messages with a ``jsonschema`` per topic: one
topic per channel-name prefix (``/imu/p`` -> topic ``/imu``, field ``p``; names
without a slash go to ``/fdtool``), ``log_time`` = sample time, units and the
original names in the channel metadata, so that reading gives back names, units
and values.

Modules
-------
This module holds the reader's entry point and the per-topic time base; the
work is split by job: :mod:`fdtool.io.mcap_records` (file access, chunks,
CRCs, summary), :mod:`fdtool.io.mcap_collect` (payloads per channel),
:mod:`fdtool.io.mcap_decode` (payloads to columns) and
:mod:`fdtool.io.mcap_write` (writers, re-exported here).
"""

from __future__ import annotations

import json
import re
import struct
import warnings
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from ..errors import DataQualityWarning, ReaderError
from ..flight import FlightData
from ._common import (EPOCH_NS_MIN, RawChannel, build_flight, require_file, sha256_file, stamps_to_ns, time_base,
                      unit_from_rules)
from .mcap_collect import _collect_indexed, _collect_library
from .mcap_decode import _channel_columns
from .mcap_records import MAGIC, _check_file_crcs, _Source, _summary
from .mcap_write import IMU_MSGDEF, write_mcap, write_ros2_imu_mcap

__all__ = ["IMU_MSGDEF", "MAGIC", "ROS_UNITS", "STAMP_PATHS", "read_mcap", "ros_unit", "write_mcap",
           "write_ros2_imu_mcap"]

#: candidate (seconds, nanoseconds) paths of a message's own stamp, in order of preference
STAMP_PATHS = (("header.stamp.sec", "header.stamp.nanosec"), ("timestamp.sec", "timestamp.nsec"),
               ("timestamp.seconds", "timestamp.nanos"), ("header.stamp.sec", "header.stamp.nsec"))


#: units of ROS message fields by REP 103 (SI), matched on the end of the field path
ROS_UNITS = (
    (re.compile(r"(^|\.)orientation\.[xyzw]$"), "1"),
    (re.compile(r"(^|\.)angular_velocity\.[xyz]$"), "rad/s"),
    (re.compile(r"(^|\.)linear_acceleration\.[xyz]$"), "m/s^2"),
    (re.compile(r"(^|\.)position\.[xyz]$"), "m"),
    (re.compile(r"(^|\.)twist\.linear\.[xyz]$"), "m/s"),
    (re.compile(r"(^|\.)twist\.angular\.[xyz]$"), "rad/s"),
    (re.compile(r"(^|\.)fluid_pressure$"), "Pa"),
    (re.compile(r"(^|\.)temperature$"), "degC"),
    (re.compile(r"(^|\.)(latitude|longitude)$"), "deg"),
    (re.compile(r"(^|\.)altitude$"), "m"),
)


def ros_unit(field: str) -> str:
    """SI unit of a standard ROS message field (REP 103), ``""`` when not known."""
    return unit_from_rules(field, ROS_UNITS)


def _stamp_ns(cols: dict[str, np.ndarray]) -> tuple[np.ndarray, tuple[str, str], np.ndarray | None] | None:
    """A message's own stamp (int64 ns), its field paths, and the mask of valid stamps (None: all valid)."""
    for sec, nsec in STAMP_PATHS:
        if sec in cols and nsec in cols:
            s, n = cols[sec], cols[nsec]
            if not (np.any(np.isfinite(s)) and np.any(np.isfinite(n))):
                continue
            # seconds converted without overflow; nanoseconds must be a uint32 (ROS, Foxglove)
            ns, ok = stamps_to_ns(s, 1_000_000_000, "")
            with np.errstate(invalid="ignore"):
                n_ok = np.isfinite(n) & (n >= 0) & (n < 2.0 ** 32)
            ok = n_ok if ok is None else ok & n_ok
            ns = ns + np.where(n_ok, n, 0).astype(np.int64)
            return ns, (sec, nsec), None if ok.all() else ok
    return None


# --------------------------------------------------------------------------- reader
def read_mcap(
    path: str | Path,
    time_source: str = "header",
    topics: Iterable[str] | None = None,
    validate_crc: bool = True,
    fast: bool = True,
) -> FlightData:
    """Read an MCAP file.

    Parameters
    ----------
    path : str or Path
        The file.
    time_source : {"header", "log"}
        Time base of each topic: the message's own header stamp when it has one
        (default; the log time is then kept as ``<topic>/log_time``), or the log
        time (the stamp is then kept as ``<topic>/header.stamp``).  Both in s
        from the flight start.
    topics : iterable of str, optional
        Only these topics.
    validate_crc : bool
        Check chunk CRCs (a bad CRC is a ReaderError).
    fast : bool
        Use the columnar index path when the file has a summary (default); False
        reads with the library's message iterator (for comparison and tests).

    Returns
    -------
    FlightData
        Channels ``<topic>/<field path>`` in float64, units from fdtool's channel
        metadata when present; ``meta["mcap"]`` has the profile, topics (schema,
        encoding, count, decode path) and the file's metadata records.

    Raises
    ------
    ReaderError
        Empty file, bad magic, truncated, bad CRC, undecodable messages.
    """
    if time_source not in ("header", "log"):
        raise ReaderError(f"{path}: time_source must be 'header' or 'log', not {time_source!r}")
    p = require_file(Path(path))
    where = str(p)
    want = set(topics) if topics is not None else None
    src = _Source(p)
    try:
        if src.size < len(MAGIC) or src.mm[: len(MAGIC)] != MAGIC:
            raise ReaderError(f"{where}: not an MCAP file (bad magic)")
        if validate_crc:
            _check_file_crcs(src)
        summary, header, file_meta = _summary(src)
        raw: list[RawChannel] = []
        topics_meta: dict[str, Any] = {}
        try:
            if fast and summary is not None and summary.chunk_indexes:
                collected, channels, schemas, how = _collect_indexed(src, summary, want, validate_crc)
            else:
                collected, channels, schemas, how, header, file_meta = _collect_library(src, want, validate_crc)
            for cid, col in sorted(collected.items()):  # channel-id order, whichever path
                ch = channels[cid]
                schema = schemas.get(ch.schema_id)
                cols, text, used, missing = _channel_columns(col, schema, ch, where)
                # log times are uint64: kept so, and converted by the shared time-base rule
                log_ns = np.concatenate(col.log_times) if col.log_times else np.empty(0, np.uint64)
                raw.extend(_topic_channels(ch, cols, text, log_ns, time_source, where, topics_meta, schema, used,
                                           missing))
        except (IndexError, KeyError, ValueError, OverflowError, struct.error) as e:
            # a corrupt summary or index that passed the checks above (offsets, counts, text)
            raise ReaderError(f"{where}: corrupt MCAP ({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})") from None
    finally:
        src.close()
    if not raw:
        raise ReaderError(f"{where}: no numeric channels in the MCAP file" + (f" for topics {sorted(want)}" if want else ""))
    t0 = min((int(r.time[0]) for r in raw if r.time.size), default=0)
    for r in raw:
        if r.meta.pop("values_ns", False):
            r.values = (np.asarray(r.values, dtype=np.int64) - np.int64(t0)).astype(np.float64) * 1e-9
            bad = r.meta.pop("values_bad", None)
            if bad is not None:
                r.values[bad] = np.nan
    extras = {"profile": getattr(header, "profile", ""), "library": getattr(header, "library", ""),
              "topics": topics_meta, "metadata": file_meta, "time_source": time_source, "read_path": how}
    return build_flight(raw, fmt="mcap", path=p, sha256=sha256_file(p), time_unit="ns",
                        epoch=t0 >= EPOCH_NS_MIN, extras=extras,
                        options={"time_source": time_source, "topics": sorted(want) if want else None,
                                 "validate_crc": validate_crc, "fast": fast})


def _topic_channels(ch: Any, cols: dict[str, np.ndarray], text: dict[str, str], log_ns: np.ndarray,
                    time_source: str, where: str, topics_meta: dict, schema: Any, used: str,
                    missing: Mapping[str, np.ndarray] | None = None) -> list[RawChannel]:
    """Raw channels of one topic on its chosen time base."""
    topic = ch.topic.rstrip("/")
    missing = missing or {}
    units = _json_meta(ch.metadata, "units")
    names = _json_meta(ch.metadata, "fdtool_names")
    stamp = _stamp_ns(cols)
    n = log_ns.size
    for k, c in cols.items():
        if c.size != n:
            raise ReaderError(f"{where}: topic {topic!r} field {k!r}: {c.size} values for {n} messages")
    extra: dict[str, np.ndarray] = {}
    source = "log"
    t = log_ns
    if stamp is not None:
        st, (sp, np_), st_ok = stamp
        cols = {k: v for k, v in cols.items() if k not in (sp, np_)}
        use = time_source == "header"
        if use and (st_ok is not None or not np.all(st != 0)):
            # unset stamps (0) or unusable ones (not finite, out of range) in some messages:
            # the header clock cannot be the time base
            set_ = (st != 0) if st_ok is None else st_ok & (st != 0)
            if np.any(set_):
                warnings.warn(f"{where}: topic {topic!r}: {int(st.size - np.count_nonzero(set_))} of {st.size} "
                              f"messages have no header stamp (unset or unusable); using the log time",
                              DataQualityWarning, stacklevel=4)
            use = False
        if use and st.size and abs(float(np.median(st - log_ns.astype(np.int64)))) > 60e9:
            # a sensor or simulation clock unrelated to the recorder's: mixing it with other
            # topics' log times would misalign them, so the log time is the time base
            warnings.warn(f"{where}: topic {topic!r}: header stamps differ from the log time by "
                          f"{float(np.median(st - log_ns.astype(np.int64))) * 1e-9:.3g} s (another clock); "
                          f"using the log time", DataQualityWarning, stacklevel=4)
            use = False
        if use:
            t, source = st, "header"
            extra["log_time"] = log_ns
        else:
            extra["header.stamp"] = st
    # the shared rule: invalid stamps dropped, then sorted and de-duplicated
    t, order = time_base(t, 1, f"{where}: topic {topic!r} ({source} time)")
    out = []
    for field, v in cols.items():
        miss = missing.get(field)
        if order is not None:
            v = v[order]
            miss = miss[order] if miss is not None else None
        tt = t
        if miss is not None:
            # a field a message lacks (or holds null in) is no sample; a NaN it carries is one
            if miss.all():
                continue  # a field no message carries: nothing to keep
            have = ~miss
            tt, v = t[have], v[have]
        name = names.get(field) or f"{topic}/{field}"
        unit = units.get(field, ros_unit(field) if ch.message_encoding == "cdr" else "")
        out.append(RawChannel(name, tt, v, unit,
                              {"topic": ch.topic, "field": field, "time_source": source}))
    for field, v in extra.items():
        meta = {"topic": ch.topic, "field": field, "time_source": source, "values_ns": True}
        if field == "header.stamp" and stamp is not None and stamp[2] is not None:
            meta["values_bad"] = ~stamp[2]  # unusable stamps: NaN samples once in seconds
        if order is not None:
            v = v[order]
            if "values_bad" in meta:
                meta["values_bad"] = meta["values_bad"][order]
        out.append(RawChannel(f"{topic}/{field}", t, v, "s", meta))
    topics_meta[ch.topic] = {
        "schema": getattr(schema, "name", ""), "encoding": ch.message_encoding, "messages": int(n),
        "decode": used, "time_source": source, "text": text, "metadata": dict(ch.metadata),
    }
    return out


def _json_meta(md: Mapping[str, str], key: str) -> dict[str, str]:
    try:
        v = json.loads(md.get(key, "{}"))
        return v if isinstance(v, dict) else {}
    except ValueError:
        return {}
