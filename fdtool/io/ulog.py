"""PX4 ULog reader (pyulog, the ``ulog`` extra).

Each logged topic's fields become channels ``<topic>/<field>`` on that topic's
own time base (its ``timestamp`` field, µs since boot); a second instance of a
topic (``multi_id`` k > 0) is ``<topic>_<k>/<field>``, so that the primary
instance keeps one name whether or not others were logged.  Parameters, logged
text messages, info records and dropouts are kept in ``meta["ulog"]``.
Units follow PX4's naming convention (``_m_s``, ``_rad``, ``gyro_rad`` is rad/s).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ..errors import ReaderError
from ..flight import FlightData
from ._common import (EPOCH_NS_MIN, RawChannel, build_flight, lazy_import, require_file, sha256_file, stdout_to_stderr,
                      time_base, unit_from_rules)

MAGIC = b"ULog\x01\x12\x35"

# PX4 field-name suffixes -> unit (first match wins; "gyro_rad" holds rad/s in PX4)
_UNIT_RULES = (
    (re.compile(r"gyro_rad(\[\d+\])?$"), "rad/s"),
    (re.compile(r"_rad_s(\[\d+\])?$"), "rad/s"),
    (re.compile(r"^(roll|pitch|yaw)speed$"), "rad/s"),
    (re.compile(r"_m_s2(\[\d+\])?$"), "m/s^2"),
    (re.compile(r"_m_s(\[\d+\])?$"), "m/s"),
    (re.compile(r"_rad(\[\d+\])?$"), "rad"),
    (re.compile(r"_deg(\[\d+\])?$"), "deg"),
    (re.compile(r"_(m|meter)(\[\d+\])?$"), "m"),
    (re.compile(r"_pa$"), "Pa"),
    (re.compile(r"_celcius$|_celsius$"), "degC"),
    (re.compile(r"^q(\[\d\])?$|^q_d(\[\d\])?$"), "1"),
    (re.compile(r"^(x|y|z|dist_bottom)$"), "m"),
    (re.compile(r"^(vx|vy|vz)$"), "m/s"),
    (re.compile(r"^(ax|ay|az)$"), "m/s^2"),
)


def px4_unit(field: str) -> str:
    """Unit of a PX4 message field from its name (``""`` when the name says nothing)."""
    return unit_from_rules(field, _UNIT_RULES)


def read_ulog(path: str | Path, topics: Iterable[str] | None = None) -> FlightData:
    """Read a PX4 ULog file.

    Parameters
    ----------
    path : str or Path
        The ``.ulg`` file.
    topics : iterable of str, optional
        Only these topics (pyulog's message filter: faster on big logs).

    Returns
    -------
    FlightData
        Channels ``<topic>/<field>`` (``<topic>_<k>/<field>`` for instance k > 0),
        times in s from the earliest sample (the log's clock is time since boot;
        ``meta["ulog"]["clock_t0_ns"]`` keeps it); ``meta["start_time_ns"]`` from the
        GPS UTC time (``time_utc_usec``) when the log has one, else None.

    Raises
    ------
    ReaderError
        Not a ULog file, corrupt header, or pyulog missing (extra ``ulog``).
    """
    p = require_file(Path(path))
    with open(p, "rb") as f:
        head = f.read(8)
    if not head.startswith(MAGIC):
        raise ReaderError(f"{p}: not a ULog file (bad magic)")
    core = lazy_import("pyulog", "ulog", p, "PX4 ULog files")
    try:
        with stdout_to_stderr():  # pyulog prints diagnostics with print()
            ulog = core.ULog(str(p), message_name_filter_list=list(topics) if topics is not None else None,
                             disable_str_exceptions=True)
    except Exception as e:  # pyulog raises bare Exception / struct.error / IndexError on corrupt files
        raise ReaderError(f"{p}: corrupt ULog ({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})") from None
    raw: list[RawChannel] = []
    topic_meta: dict[str, Any] = {}
    for d in ulog.data_list:
        topic = d.name if d.multi_id == 0 else f"{d.name}_{d.multi_id}"
        ts = np.asarray(d.data.get("timestamp", ()))
        if ts.size == 0:
            continue
        # µs since boot (uint64): converted without overflow, by the shared rule
        t_ns, order = time_base(ts, 1000, f"{p}: topic {topic!r}")
        n_fields = 0
        for fd in d.field_data:
            name = fd.field_name
            if name == "timestamp" or name.startswith("_padding"):
                continue
            v = np.asarray(d.data[name])
            if v.dtype.kind not in "iufb":
                continue
            v = v.astype(np.float64)
            if order is not None:
                v = v[order]
            raw.append(RawChannel(f"{topic}/{name}", t_ns, v, px4_unit(name),
                                  {"topic": d.name, "multi_id": int(d.multi_id), "type": fd.type_str}))
            n_fields += 1
        topic_meta[topic] = {"name": d.name, "multi_id": int(d.multi_id), "samples": int(ts.size), "fields": n_fields}
    if not raw:
        raise ReaderError(f"{p}: no logged data in the ULog file")
    messages = [{"timestamp_us": int(m.timestamp), "level": _level(m), "message": _value(m.message, as_float=False)}
                for m in ulog.logged_messages]
    extras = {
        "start_timestamp_us": int(ulog.start_timestamp),
        "parameters": {str(k): _value(v) for k, v in ulog.initial_parameters.items()},
        "changed_parameters": [[int(t), str(k), _value(v)] for t, k, v in ulog.changed_parameters],
        "messages": messages,
        "info": {str(k): _value(v, as_float=False) for k, v in ulog.msg_info_dict.items()},
        "dropouts": [{"timestamp_us": int(x.timestamp), "duration_ms": int(x.duration)} for x in ulog.dropouts],
        "topics": topic_meta,
    }
    flight = build_flight(raw, fmt="ulog", path=p, sha256=sha256_file(p), time_unit="ns", epoch=False,
                          extras=extras, options={"topics": sorted(topics) if topics is not None else None})
    start = gps_start_time_ns(flight)
    return flight.with_meta(start_time_ns=start) if start is not None else flight


def _value(v: Any, as_float: bool = True) -> Any:
    """A parameter, info or message value as JSON-ready: a number (as float with ``as_float``), else text.

    pyulog gives the raw bytes of a field it cannot parse (a corrupt parameter); they are kept as text.
    """
    if isinstance(v, (int, float)):
        return float(v) if as_float else v
    if isinstance(v, (bytes, bytearray)):
        return bytes(v).decode("utf-8", "replace")
    return str(v)


def _level(m: Any) -> str:
    """The log level name of a logged message (its number when pyulog does not know it)."""
    try:
        return str(m.log_level_str())
    except (KeyError, IndexError, ValueError, TypeError):
        return str(getattr(m, "log_level", ""))


def gps_start_time_ns(flight: FlightData) -> int | None:
    """UTC epoch ns of t = 0 from the first GPS sample with a UTC time (``time_utc_usec``); None without one."""
    for topic in ("vehicle_gps_position", "sensor_gps"):
        name = f"{topic}/time_utc_usec"
        if name in flight:
            c = flight[name]
            ok = np.flatnonzero(c.values > 0)
            if ok.size:
                i = int(ok[0])
                start = int(c.values[i]) * 1000 - int(round(float(c.time[i]) * 1e9))
                # a corrupt GPS time is no start time (a wall clock of 2001-2146 is)
                return start if EPOCH_NS_MIN <= start < (1 << 62) else None
    return None
