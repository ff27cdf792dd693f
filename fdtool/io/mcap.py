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
"""

from __future__ import annotations

import gc
import json
import mmap
import re
import struct
import warnings
import zlib
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from ..errors import DataQualityWarning, ReaderError
from ..flight import FlightData
from ._common import (EPOCH_NS_MIN, RawChannel, build_flight, check_time, lazy_import, require_file, sha256_file,
                      stdout_to_stderr)

MAGIC = b"\x89MCAP0\r\n"
_OP_CHUNK = 0x06
_OP_MESSAGE_INDEX = 0x07
_OP_MESSAGE = 0x05
_MSG_HEAD = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel id, sequence, log time, publish time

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
    for pat, unit in ROS_UNITS:
        if pat.search(field):
            return unit
    return ""


# --------------------------------------------------------------------------- loading JSON
def _json_loads() -> Any:
    try:
        import orjson  # optional: 3-5x faster than json

        return orjson.loads
    except ImportError:
        return json.loads


# --------------------------------------------------------------------------- flattening
def _flatten_value(v: Any, path: str, out: dict[str, Any]) -> None:
    """Flatten a decoded message (dict, list, ROS dynamic object, protobuf message) into ``out``."""
    if isinstance(v, bool):
        out[path] = float(v)
    elif isinstance(v, (int, float)):
        out[path] = v
    elif v is None:
        out[path] = None
    elif isinstance(v, str):
        out[path] = v
    elif isinstance(v, dict):
        for k, x in v.items():
            _flatten_value(x, f"{path}.{k}" if path else str(k), out)
    elif isinstance(v, (list, tuple, bytes, bytearray, np.ndarray)):
        for i, x in enumerate(v):
            _flatten_value(x, f"{path}[{i}]", out)
    elif hasattr(v, "DESCRIPTOR") and hasattr(v.DESCRIPTOR, "fields"):  # protobuf message
        for fd in v.DESCRIPTOR.fields:
            x = getattr(v, fd.name)
            rep = getattr(fd, "is_repeated", None)  # protobuf >= 6; older versions have 'label'
            if rep is None:
                rep = getattr(fd, "label", 0) == 3
            if rep:
                x = list(x)
            _flatten_value(x, f"{path}.{fd.name}" if path else fd.name, out)
    elif hasattr(v, "__slots__"):  # mcap_ros2 dynamic message
        for k in v.__slots__:
            _flatten_value(getattr(v, k), f"{path}.{k}" if path else k, out)
    else:
        out[path] = str(v)


def _columnise(objs: Sequence[Any]) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Columns (float64, NaN where a message lacks the field) and text fields of decoded messages."""
    n = len(objs)
    if n == 0:
        return {}, {}
    first: dict[str, Any] = {}
    _flatten_value(objs[0], "", first)
    if isinstance(objs[0], dict):
        fast = _columnise_dicts(objs, first)
        if fast is not None:
            return fast
    # general: flatten each message; fields may come and go
    cols: dict[str, np.ndarray] = {}
    text: dict[str, str] = {}
    for i, o in enumerate(objs):
        flat: dict[str, Any] = {}
        _flatten_value(o, "", flat)
        for k, x in flat.items():
            if isinstance(x, str):
                text.setdefault(k, x)
                continue
            col = cols.get(k)
            if col is None:
                col = cols[k] = np.full(n, np.nan)
            col[i] = np.nan if x is None else x
    return cols, text


def _split_path(path: str) -> list[Any]:
    keys: list[Any] = []
    for part in path.replace("]", "").split("."):
        bits = part.split("[")
        keys.append(bits[0])
        keys.extend(int(b) for b in bits[1:])
    return keys


def _columnise_dicts(objs: Sequence[dict], first: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, str]] | None:
    """Column-wise extraction when every message has the first message's fields (None otherwise)."""
    cols: dict[str, np.ndarray] = {}
    text: dict[str, str] = {}
    try:
        for path, x0 in first.items():
            level: Any = objs
            for k in _split_path(path):
                level = [o[k] for o in level]
            if isinstance(x0, str):
                text[path] = x0
                continue
            arr = np.array(level, dtype=np.float64) if None not in level else np.array(
                [np.nan if x is None else x for x in level], dtype=np.float64)
            if arr.ndim != 1:
                return None
            cols[path] = arr
    except (KeyError, IndexError, TypeError, ValueError):
        return None
    # a later message with *more* fields would be missed: check the key count of the top level
    if len(set(map(len, objs))) != 1:
        return None
    return cols, text


# --------------------------------------------------------------------------- file access
class _Source:
    """An MCAP file mapped in memory, with bounds-checked record access."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._f = open(path, "rb")
        try:
            self.mm = mmap.mmap(self._f.fileno(), 0, access=mmap.ACCESS_READ)
        except ValueError:
            self._f.close()
            raise ReaderError(f"{path}: empty file") from None
        self.size = len(self.mm)

    def close(self) -> None:
        self.mm.close()
        self._f.close()

    def bytes(self, off: int, n: int, what: str) -> bytes:
        if off < 0 or n < 0 or off + n > self.size:
            raise ReaderError(f"{self.path}: truncated or corrupt MCAP ({what} at byte {off} runs past the end "
                              f"of the {self.size}-byte file)")
        return self.mm[off: off + n]


def _decompress(path: Path, compression: str, data: bytes, size: int) -> bytes:
    if compression == "":
        return data
    try:
        if compression == "zstd":
            import zstandard

            return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
        if compression == "lz4":
            import lz4.frame

            return lz4.frame.decompress(data)
    except Exception as e:  # zstd.ZstdError, RuntimeError of lz4: a corrupt chunk
        raise ReaderError(f"{path}: corrupt MCAP chunk ({compression}: {e})") from None
    raise ReaderError(f"{path}: MCAP chunk compression {compression!r} not supported")


def _read_chunk(src: _Source, ci: Any, validate_crc: bool) -> bytes:
    """The decompressed records of one chunk (CRC checked)."""
    head = src.bytes(ci.chunk_start_offset, 1 + 8 + 8 + 8 + 8 + 4 + 4, "chunk")
    if head[0] != _OP_CHUNK:
        raise ReaderError(f"{src.path}: corrupt MCAP (no chunk at byte {ci.chunk_start_offset})")
    usize, crc, clen = _chunk_fields(head)
    pos = ci.chunk_start_offset + len(head)
    compression = src.bytes(pos, clen, "chunk compression").decode("ascii", "replace")
    pos += clen
    (rlen,) = struct.unpack("<Q", src.bytes(pos, 8, "chunk"))
    data = src.bytes(pos + 8, rlen, "chunk records")
    out = _decompress(src.path, compression, data, usize)
    if len(out) != usize:
        raise ReaderError(f"{src.path}: corrupt MCAP chunk at byte {ci.chunk_start_offset} "
                          f"(decompressed {len(out)} bytes, expected {usize})")
    if validate_crc and crc != 0 and zlib.crc32(out) != crc:
        raise ReaderError(f"{src.path}: bad CRC in MCAP chunk at byte {ci.chunk_start_offset}")
    return out


def _chunk_fields(head: bytes) -> tuple[int, int, int]:
    """(uncompressed size, uncompressed CRC, compression string length) from a chunk record head."""
    usize, crc, clen = struct.unpack_from("<QII", head, 1 + 8 + 8 + 8)
    return usize, crc, clen


def _scan_chunk(cb: bytes) -> dict[int, tuple[list[int], list[int]]]:
    """Message positions per channel by walking a chunk's records (for chunks without MessageIndex)."""
    out: dict[int, tuple[list[int], list[int]]] = {}
    pos, n = 0, len(cb)
    while pos + 9 <= n:
        op, length = struct.unpack_from("<BQ", cb, pos)
        if op == _OP_MESSAGE and pos + _MSG_HEAD <= n:
            cid, _seq, lt = struct.unpack_from("<HIQ", cb, pos + 9)
            lts, offs = out.setdefault(cid, ([], []))
            lts.append(lt)
            offs.append(pos)
        pos += 9 + length
    return out


# --------------------------------------------------------------------------- per-channel collection
class _Collected:
    """Payloads of one channel gathered chunk by chunk."""

    __slots__ = ("log_times", "rows", "blobs", "json_parts")

    def __init__(self) -> None:
        self.log_times: list[np.ndarray] = []
        self.rows: list[np.ndarray] | None = []   # CDR: (n, L) uint8 arrays while lengths agree
        self.blobs: list[bytes] = []               # payloads one by one (generic path)
        self.json_parts: list[bytes] = []          # JSON: comma-joined payloads per chunk

    def to_blobs(self) -> list[bytes]:
        if self.rows:
            self.blobs = [r.tobytes() for part in self.rows for r in part] + self.blobs
        self.rows = None
        return self.blobs


_MSG_DTYPE = np.dtype([("op", "u1"), ("length", "<u8"), ("channel", "<u2"), ("sequence", "<u4"),
                       ("log_time", "<u8"), ("publish_time", "<u8")])  # packed: 31 bytes


def _gather(cb: bytes, cbuf: np.ndarray, offs: np.ndarray, encoding: str, col: _Collected,
            cid: int, index_times: np.ndarray | None) -> np.ndarray:
    """Append the messages at chunk offsets ``offs`` to ``col``; return their log times (int64 ns).

    The message records' own headers (inside the CRC-checked chunk) are read in one
    gather and checked against the MessageIndex (which no CRC covers): opcode,
    channel id and log time must agree.
    """
    if offs.size == 0:
        return np.empty(0, np.int64)
    if int(offs.min()) < 0 or int(offs.max()) + _MSG_HEAD > cbuf.size:
        raise ReaderError("message index points past the end of its chunk")
    head = np.ascontiguousarray(cbuf[offs[:, None] + np.arange(_MSG_HEAD)]).view(_MSG_DTYPE).ravel()
    if np.any(head["op"] != _OP_MESSAGE) or np.any(head["channel"] != cid):
        raise ReaderError("message index does not point at messages of its channel")
    lt = head["log_time"].astype(np.int64)
    if index_times is not None and not np.array_equal(lt, index_times.astype(np.int64)):
        raise ReaderError("message index log times do not match the messages")
    lens = head["length"].astype(np.int64) - (_MSG_HEAD - 9)
    starts = offs.astype(np.int64) + _MSG_HEAD
    if np.any(lens < 0) or int((starts + lens).max()) > cbuf.size:
        raise ReaderError("message runs past the end of its chunk")
    _append(cb, cbuf, starts, lens, encoding, col)
    return lt


def _append(cb: bytes, cbuf: np.ndarray, starts: np.ndarray, lens: np.ndarray, encoding: str, col: _Collected) -> None:
    """Store payloads (``starts``, ``lens`` in the chunk) the way the channel's decoder wants them."""
    if encoding == "json":
        col.json_parts.append(b",".join([cb[s:s + n] for s, n in zip(starts.tolist(), lens.tolist())]))
        return
    if encoding == "cdr" and col.rows is not None and lens.size and np.all(lens == lens[0]) and \
            (not col.rows or col.rows[0].shape[1] == lens[0]):
        L = int(lens[0])
        if L > 0:
            # row gather through a strided view: one fancy index instead of n slices
            view = np.lib.stride_tricks.as_strided(cbuf, (cbuf.size - L + 1, L), (1, 1))
            col.rows.append(view[starts])
            return
    if col.rows:
        col.to_blobs()
    col.rows = None
    col.blobs.extend(cb[s:s + n] for s, n in zip(starts.tolist(), lens.tolist()))


# --------------------------------------------------------------------------- decoding
def _decode_cdr_fixed(col: _Collected, schema: Any, where: str) -> tuple[dict[str, np.ndarray], dict[str, str], tuple | None] | None:
    """Columns of fixed-layout CDR messages via a structured dtype (None if the layout is not fixed)."""
    from ._cdr import NotFixed, build_layout, header_stamp_fields, parse_msgdef

    if not col.rows or schema is None or schema.encoding != "ros2msg":
        return None
    first = col.rows[0][0].tobytes()
    try:
        types = parse_msgdef(schema.name, schema.data.decode("utf-8"))
        main = next(iter(types))
        dt, numeric, checks, strings = build_layout(types, main, first)
    except (NotFixed, UnicodeDecodeError, StopIteration):
        return None
    ref = np.frombuffer(first, dtype=dt)[0]
    n = sum(part.shape[0] for part in col.rows)
    cols = {p: np.empty(n, dtype=np.float64) for p in numeric}
    # chunk by chunk (~1 MB each): the strided field reads stay in cache, unlike one pass
    # per field over the whole topic
    a = 0
    for part in col.rows:
        rec = np.ascontiguousarray(part).view(dt).ravel()
        for c in checks:
            if not np.all(rec[c] == ref[c]):
                return None  # a string or sequence of another length: the layout does not hold
        if not np.all(part[:, :2] == part[0, :2]):
            return None  # mixed encapsulation
        b = a + rec.size
        for p in numeric:
            cols[p][a:b] = rec[p]
        a = b
    text = {}
    for s in strings:
        text[s] = ref[s].rstrip(b"\0").decode("utf-8", "replace") if s in dt.names else ""
    stamp = header_stamp_fields(types, main)
    return cols, text, stamp


def _generic_decoder(schema: Any, channel: Any, where: str) -> Any:
    enc = channel.message_encoding
    if enc in ("cdr", "protobuf"):
        if enc == "cdr":
            mod = lazy_import("mcap_ros2.decoder", "ros2", where, "ROS 2 CDR messages that are not of a fixed layout")
        else:
            mod = lazy_import("mcap_protobuf.decoder", "protobuf", where, "protobuf MCAP messages")
        try:
            with stdout_to_stderr():  # mcap_ros2's msgdef parser prints its complaints
                fn = mod.DecoderFactory().decoder_for(enc, schema)
        except Exception as e:  # the decoders raise their own errors on a schema they cannot parse
            raise ReaderError(f"{where}: topic {channel.topic!r}: cannot parse its {getattr(schema, 'encoding', '')} "
                              f"schema {getattr(schema, 'name', '')!r} ({type(e).__name__}: {e})") from None
    elif enc == "json":
        fn = _json_loads()
    else:
        fn = None
    return fn


def _channel_columns(col: _Collected, schema: Any, channel: Any, where: str) -> tuple[dict[str, np.ndarray], dict[str, str], str]:
    """Decode one channel: columns by field path, text fields, and the path used."""
    enc = channel.message_encoding
    if enc == "json":
        data = b"[" + b",".join(p for p in col.json_parts if p) + b"]"
        # hundreds of thousands of small dicts trigger the cyclic GC over and over (they hold
        # no cycles): pausing it halves the time of a large topic
        was_enabled = gc.isenabled()
        gc.disable()
        try:
            objs = _json_loads()(data)
            cols, text = _columnise(objs)
        except ValueError as e:
            raise ReaderError(f"{where}: topic {channel.topic!r} holds invalid JSON ({e})") from None
        finally:
            if was_enabled:
                gc.enable()
        return cols, text, "columnar-json"
    if enc == "cdr":
        fixed = _decode_cdr_fixed(col, schema, where)
        if fixed is not None:
            return fixed[0], fixed[1], "columnar-cdr"
    fn = _generic_decoder(schema, channel, where)
    if fn is None:
        warnings.warn(f"{where}: topic {channel.topic!r}: message encoding {enc!r} not supported; skipped",
                      DataQualityWarning, stacklevel=4)
        return {}, {}, "skipped"
    blobs = col.to_blobs()
    try:
        objs = [fn(b) for b in blobs]
    except Exception as e:  # a decoder's own error on a corrupt payload
        raise ReaderError(f"{where}: topic {channel.topic!r}: cannot decode a {enc} message ({e})") from None
    cols, text = _columnise(objs)
    return cols, text, f"decoded-{enc}"


def _stamp_ns(cols: dict[str, np.ndarray]) -> tuple[np.ndarray, tuple[str, str]] | None:
    for sec, nsec in STAMP_PATHS:
        if sec in cols and nsec in cols:
            s, n = cols[sec], cols[nsec]
            if not (np.all(np.isfinite(s)) and np.all(np.isfinite(n))):
                continue
            return s.astype(np.int64) * np.int64(1_000_000_000) + n.astype(np.int64), (sec, nsec)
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
                collected, channels, schemas, how, header, file_meta = _collect_library(p, want, validate_crc)
            for cid, col in sorted(collected.items()):  # channel-id order, whichever path
                ch = channels[cid]
                schema = schemas.get(ch.schema_id)
                cols, text, used = _channel_columns(col, schema, ch, where)
                log_ns = np.concatenate(col.log_times).astype(np.int64) if col.log_times else np.empty(0, np.int64)
                raw.extend(_topic_channels(ch, cols, text, log_ns, time_source, where, topics_meta, schema, used))
        except (IndexError, KeyError, ValueError, OverflowError, struct.error) as e:
            # a corrupt summary or index that passed the checks above (offsets, counts, text)
            raise ReaderError(f"{where}: corrupt MCAP ({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})") from None
    finally:
        src.close()
    if not raw:
        raise ReaderError(f"{where}: no numeric channels in the MCAP file" + (f" for topics {sorted(want)}" if want else ""))
    t0 = min(int(r.time[0]) for r in raw if r.time.size)
    for r in raw:
        if r.meta.pop("values_ns", False):
            r.values = (np.asarray(r.values, dtype=np.int64) - np.int64(t0)).astype(np.float64) * 1e-9
    extras = {"profile": getattr(header, "profile", ""), "library": getattr(header, "library", ""),
              "topics": topics_meta, "metadata": file_meta, "time_source": time_source, "read_path": how}
    return build_flight(raw, fmt="mcap", path=p, sha256=sha256_file(p), time_unit="ns",
                        epoch=t0 >= EPOCH_NS_MIN, extras=extras,
                        options={"time_source": time_source, "topics": sorted(want) if want else None,
                                 "validate_crc": validate_crc, "fast": fast})


def _check_file_crcs(src: _Source) -> None:
    """Check the summary CRC (footer) and the data-section CRC (DataEnd) when the writer set them.

    The chunk CRCs cover message payloads only; schemas, channels, the summary and
    the MessageIndex records are covered by these two.  A file without a valid
    footer (truncated) is left to the reader that follows.
    """
    foot_at = src.size - len(MAGIC) - 29
    if foot_at < len(MAGIC) or src.mm[src.size - len(MAGIC):] != MAGIC:
        return
    op, _ln, summary_start, _sos, summary_crc = struct.unpack_from("<BQQQI", src.mm, foot_at)
    if op != 0x02:
        return
    if summary_start and summary_crc:
        if summary_start > foot_at or zlib.crc32(src.mm[summary_start: src.size - len(MAGIC) - 4]) != summary_crc:
            raise ReaderError(f"{src.path}: bad CRC of the MCAP summary section")
    data_end = (summary_start or foot_at) - 13
    if data_end > len(MAGIC) and src.mm[data_end] == 0x0F:
        (crc,) = struct.unpack_from("<I", src.mm, data_end + 9)
        if crc and zlib.crc32(src.mm[:data_end]) != crc:
            raise ReaderError(f"{src.path}: bad CRC of the MCAP data section")


def _summary(src: _Source) -> tuple[Any, Any, dict[str, Any]]:
    """The file's summary, header and metadata records via the library (summary None when absent/unreadable)."""
    from mcap.reader import SeekingReader

    src._f.seek(0)
    reader = SeekingReader(src._f, validate_crcs=False)
    try:
        header = reader.get_header()
    except Exception:
        raise ReaderError(f"{src.path}: corrupt MCAP header") from None
    try:
        summary = reader.get_summary()
    except Exception:
        # no readable footer (a truncated file): the library's linear reader decides
        return None, header, {}
    meta: dict[str, Any] = {}
    if summary is not None and summary.metadata_indexes:
        try:
            for m in reader.iter_metadata():
                meta[m.name] = dict(m.metadata)
        except Exception:
            meta = {}
    return summary, header, meta


def _collect_indexed(src: _Source, summary: Any, want: set[str] | None, validate_crc: bool) -> tuple[dict, dict, dict, str]:
    channels = dict(summary.channels)
    schemas = dict(summary.schemas)
    wanted = {cid for cid, ch in channels.items() if want is None or ch.topic in want}
    collected: dict[int, _Collected] = {cid: _Collected() for cid in sorted(wanted)}
    how = "index"
    for ci in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
        mio = ci.message_index_offsets or {}
        if mio and not (wanted & set(mio)):
            continue  # no wanted channel in this chunk: not even decompressed
        cb = _read_chunk(src, ci, validate_crc)
        cbuf = np.frombuffer(cb, dtype=np.uint8)
        if mio:
            positions = {}
            for cid, off in mio.items():
                if cid not in wanted:
                    continue
                head = src.bytes(off, 15, "message index")
                op, _length, mcid, rlen = struct.unpack_from("<BQHI", head)
                if op != _OP_MESSAGE_INDEX or mcid != cid or rlen % 16:
                    raise ReaderError(f"{src.path}: corrupt MCAP message index at byte {off}")
                pairs = np.frombuffer(src.bytes(off + 15, rlen, "message index"), dtype="<u8").reshape(-1, 2)
                positions[cid] = (pairs[:, 0], pairs[:, 1].astype(np.int64))
        else:
            how = "index+scan"
            positions = {cid: (np.asarray(lt, dtype=np.uint64), np.asarray(of, dtype=np.int64))
                         for cid, (lt, of) in _scan_chunk(cb).items() if cid in wanted}
        for cid, (lts, offs) in positions.items():
            ch = channels.get(cid)
            if ch is None:
                continue
            try:
                lt = _gather(cb, cbuf, offs, ch.message_encoding, collected[cid], cid, lts if mio else None)
            except ReaderError as e:
                raise ReaderError(f"{src.path}: corrupt MCAP chunk at byte {ci.chunk_start_offset} ({e})") from None
            collected[cid].log_times.append(lt)
    return {cid: c for cid, c in collected.items() if c.log_times}, channels, schemas, how


def _collect_library(path: Path, want: set[str] | None, validate_crc: bool) -> tuple[dict, dict, dict, str, Any, dict]:
    """Messages via the mcap library's reader (files without summary or chunk index)."""
    from mcap.exceptions import McapError
    from mcap.reader import NonSeekingReader

    collected: dict[int, _Collected] = {}
    channels: dict[int, Any] = {}
    schemas: dict[int, Any] = {}
    lts: dict[int, list[int]] = {}
    meta: dict[str, Any] = {}
    header = None
    try:
        with open(path, "rb") as f:
            # one query only on a non-seeking reader: the header is not asked for separately
            reader = NonSeekingReader(f, validate_crcs=validate_crc)
            for schema, channel, message in reader.iter_messages(topics=list(want) if want else None,
                                                                log_time_order=False):
                cid = channel.id
                if cid not in collected:
                    collected[cid] = _Collected()
                    collected[cid].rows = None
                    channels[cid] = channel
                    if schema is not None:
                        schemas[channel.schema_id] = schema
                    lts[cid] = []
                lts[cid].append(message.log_time)
                if channel.message_encoding == "json":
                    collected[cid].json_parts.append(message.data)
                else:
                    collected[cid].blobs.append(message.data)
    except (McapError, struct.error, EOFError, ValueError, KeyError, OSError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        if "crc" in msg.lower():
            raise ReaderError(f"{path}: bad CRC in MCAP ({msg})") from None
        raise ReaderError(f"{path}: truncated or corrupt MCAP ({msg})") from None
    except Exception as e:  # zstd/lz4 errors on a cut chunk
        raise ReaderError(f"{path}: truncated or corrupt MCAP ({type(e).__name__}: {e})") from None
    for cid, c in collected.items():
        c.log_times = [np.asarray(lts[cid], dtype=np.int64)]
        if c.blobs and channels[cid].message_encoding == "cdr":
            # let the fixed-layout path try: it needs rows of one length
            lens = {len(b) for b in c.blobs}
            if len(lens) == 1 and next(iter(lens)) > 0:
                c.rows = [np.frombuffer(b"".join(c.blobs), dtype=np.uint8).reshape(len(c.blobs), -1)]
                c.blobs = []
    return collected, channels, schemas, "library", header, meta


def _topic_channels(ch: Any, cols: dict[str, np.ndarray], text: dict[str, str], log_ns: np.ndarray,
                    time_source: str, where: str, topics_meta: dict, schema: Any, used: str) -> list[RawChannel]:
    """Raw channels of one topic on its chosen time base."""
    topic = ch.topic.rstrip("/")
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
        st, (sp, np_) = stamp
        cols = {k: v for k, v in cols.items() if k not in (sp, np_)}
        use = time_source == "header"
        if use and not np.all(st != 0):
            # unset stamps (0) in some messages: the header clock cannot be the time base
            if np.any(st != 0):
                warnings.warn(f"{where}: topic {topic!r}: {int(np.count_nonzero(st == 0))} of {st.size} messages "
                              f"have no header stamp; using the log time", DataQualityWarning, stacklevel=4)
            use = False
        if use and st.size and abs(float(np.median(st - log_ns))) > 60e9:
            # a sensor or simulation clock unrelated to the recorder's: mixing it with other
            # topics' log times would misalign them, so the log time is the time base
            warnings.warn(f"{where}: topic {topic!r}: header stamps differ from the log time by "
                          f"{float(np.median(st - log_ns)) * 1e-9:.3g} s (another clock); using the log time",
                          DataQualityWarning, stacklevel=4)
            use = False
        if use:
            t, source = st, "header"
            extra["log_time"] = log_ns
        else:
            extra["header.stamp"] = st
    order = check_time(t, f"{where}: topic {topic!r} ({source} time)")
    if order is not None:
        t = t[order]
    out = []
    for field, v in cols.items():
        if order is not None:
            v = v[order]
        ok = np.isfinite(v)
        tt = t
        if not ok.all():
            if not ok.any():
                continue  # a field no message carries (NaN-only): nothing to keep
            tt, v = t[ok], v[ok]
        name = names.get(field) or f"{topic}/{field}"
        unit = units.get(field, ros_unit(field) if ch.message_encoding == "cdr" else "")
        out.append(RawChannel(name, tt, v, unit,
                              {"topic": ch.topic, "field": field, "time_source": source}))
    for field, v in extra.items():
        if order is not None:
            v = v[order]
        out.append(RawChannel(f"{topic}/{field}", t, v, "s",
                              {"topic": ch.topic, "field": field, "time_source": source, "values_ns": True}))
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


# --------------------------------------------------------------------------- writers
def _topic_of(name: str) -> tuple[str, str]:
    """``"/imu/p"`` -> ``("/imu", "p")``; ``"q"`` -> ``("/fdtool", "q")``."""
    if "/" in name.strip("/"):
        topic, _, field = name.rstrip("/").rpartition("/")
        return (topic if topic.startswith("/") else "/" + topic), field
    return "/fdtool", name.strip("/")


def write_mcap(flight: FlightData, path: Path, compression: str = "zstd", chunk_size: int = 1 << 20) -> Path:
    """Write a flight as an MCAP file of JSON messages (atomically).

    Parameters
    ----------
    flight : FlightData
        The flight; each channel-name prefix before the last ``/`` is a topic.
    path : Path
        Output file.
    compression : {"zstd", "lz4", "none"}
        Chunk compression.
    chunk_size : int
        Chunk size, bytes.

    Returns
    -------
    Path
        ``path``.  ``log_time`` = ``meta["start_time_ns"]`` (0 when unknown) plus
        the sample time; a message per distinct time of a topic with the fields
        sampled then; units (``units``) and original names (``fdtool_names``) as
        JSON in the channel metadata; the flight's scalar meta in a ``fdtool``
        metadata record.
    """
    from mcap.writer import CompressionType, Writer

    from .atomic import atomic_path

    comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}.get(compression)
    if comp is None:
        raise ReaderError(f"{path}: unknown MCAP compression {compression!r} (zstd, lz4, none)")
    groups: dict[str, list[tuple[str, Any]]] = {}
    for c in flight:
        topic, field = _topic_of(c.name)
        if not field:
            raise ReaderError(f"{path}: channel name {c.name!r} has no field part")
        groups.setdefault(topic, []).append((field, c))
    base = int(flight.meta.get("start_time_ns") or 0)
    # messages of all topics, merged in time order so that chunks are time-ordered
    events: list[tuple[int, int, bytes]] = []
    with atomic_path(Path(path)) as tmp, open(tmp, "wb") as f:
        w = Writer(f, compression=comp, chunk_size=chunk_size)
        w.start(profile="", library="fdtool")
        cids: dict[str, int] = {}
        for topic, members in groups.items():
            props = {fld: {"type": "number"} for fld, _ in members}
            sid = w.register_schema(name=f"fdtool{topic.replace('/', '.')}", encoding="jsonschema",
                                    data=json.dumps({"type": "object", "properties": props}).encode())
            md = {"units": json.dumps({fld: c.unit for fld, c in members}),
                  "fdtool_names": json.dumps({fld: c.name for fld, c in members if c.name != f"{topic}/{fld}"})}
            cids[topic] = w.register_channel(topic=topic, message_encoding="json", schema_id=sid, metadata=md)
            keys = [np.round(c.time * 1e9).astype(np.int64) for _, c in members]
            grid = np.unique(np.concatenate(keys)) if keys else np.empty(0, np.int64)
            table = []
            for (fld, c), k in zip(members, keys):
                col = np.full(grid.size, np.nan)
                have = np.zeros(grid.size, bool)
                idx = np.searchsorted(grid, k)
                col[idx] = c.values
                have[idx] = True
                table.append((fld, col.tolist(), have))
            all_have = all(h.all() for _, _, h in table)
            for i, tk in enumerate(grid.tolist()):
                msg = {fld: (None if x != x else x) for fld, vals, h in table
                       for x in (vals[i],) if all_have or h[i]}
                events.append((base + tk, cids[topic], json.dumps(msg, allow_nan=False).encode()))
        events.sort(key=lambda e: e[0])
        seq: dict[int, int] = {}
        for t_ns, cid, data in events:
            s = seq.get(cid, 0)
            seq[cid] = s + 1
            w.add_message(cid, log_time=t_ns, publish_time=t_ns, data=data, sequence=s)
        scalar = {k: str(v) for k, v in flight.meta.items() if isinstance(v, (str, int, float, bool))}
        w.add_metadata("fdtool", scalar)
        w.finish()
    return Path(path)


IMU_MSGDEF = """std_msgs/Header header
geometry_msgs/Quaternion orientation
float64[9] orientation_covariance
geometry_msgs/Vector3 angular_velocity
float64[9] angular_velocity_covariance
geometry_msgs/Vector3 linear_acceleration
float64[9] linear_acceleration_covariance
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Quaternion
float64 x 0
float64 y 0
float64 z 0
float64 w 1
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
"""


def write_ros2_imu_mcap(
    path: str | Path,
    time_ns: np.ndarray,
    gyro: np.ndarray,
    accel: np.ndarray,
    quat_xyzw: np.ndarray | None = None,
    topic: str = "/imu/data",
    frame_id: str = "base_link",
    stamp_offset_ns: int = 0,
    json_topics: Mapping[str, tuple[np.ndarray, Mapping[str, np.ndarray]]] | None = None,
    compression: str = "zstd",
) -> Path:
    """Write a ROS 2 ``sensor_msgs/msg/Imu`` topic (CDR, via mcap_ros2) and optional JSON topics.

    For tests and the ingest benchmark: files as a ROS 2 recorder writes them.

    Parameters
    ----------
    path : str or Path
        Output file (written atomically).
    time_ns : numpy.ndarray
        Log times, int64 ns.
    gyro, accel : numpy.ndarray
        ``(n, 3)`` angular velocity (rad/s) and linear acceleration (m/s²), ROS FLU.
    quat_xyzw : numpy.ndarray, optional
        ``(n, 4)`` orientation; identity by default.
    topic, frame_id : str
        Topic and header frame.
    stamp_offset_ns : int
        Header stamp = log time + this (a sensor clock ahead of the recorder).
    json_topics : mapping, optional
        ``topic -> (time_ns, {field: values})`` written as JSON messages.
    compression : {"zstd", "lz4", "none"}
        Chunk compression.

    Returns
    -------
    Path
        ``path``.
    """
    ros2w = lazy_import("mcap_ros2.writer", "ros2", path, "ROS 2 messages (writing)")
    from mcap.writer import CompressionType

    from .atomic import atomic_path

    comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}[compression]
    time_ns = np.asarray(time_ns, dtype=np.int64)
    n = time_ns.size
    q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)) if quat_xyzw is None else np.asarray(quat_xyzw, dtype=float)
    events: list[tuple[int, int, Any]] = []  # (time, kind, payload) merged in time order
    for i in range(n):
        events.append((int(time_ns[i]), 0, i))
    json_topics = dict(json_topics or {})
    for k, (tt, _fields) in enumerate(json_topics.values()):
        tt = np.asarray(tt, dtype=np.int64)
        for i in range(tt.size):
            events.append((int(tt[i]), k + 1, i))
    events.sort(key=lambda e: (e[0], e[1]))
    zero9 = [0.0] * 9
    with atomic_path(Path(path)) as tmp, open(tmp, "wb") as f:
        w = ros2w.Writer(f, compression=comp)
        schema = w.register_msgdef("sensor_msgs/msg/Imu", IMU_MSGDEF)
        raw = w._writer  # the underlying mcap Writer: JSON channels go into the same file
        jcid = []
        cols = []
        for jt, (tt, fields) in json_topics.items():
            props = {fld: {"type": "number"} for fld in fields}
            sid = raw.register_schema(name=f"bench{jt.replace('/', '.')}", encoding="jsonschema",
                                      data=json.dumps({"type": "object", "properties": props}).encode())
            jcid.append(raw.register_channel(topic=jt, message_encoding="json", schema_id=sid, metadata={}))
            cols.append({fld: np.asarray(v, dtype=float).tolist() for fld, v in fields.items()})
        g, a = np.asarray(gyro, dtype=float).tolist(), np.asarray(accel, dtype=float).tolist()
        ql = q.tolist()
        seqs = [0] * (len(jcid) + 1)
        for t, kind, i in events:
            if kind == 0:
                st = int(time_ns[i]) + int(stamp_offset_ns)
                msg = {"header": {"stamp": {"sec": st // 1_000_000_000, "nanosec": st % 1_000_000_000},
                                  "frame_id": frame_id},
                       "orientation": dict(zip("xyzw", ql[i])), "orientation_covariance": zero9,
                       "angular_velocity": dict(zip("xyz", g[i])), "angular_velocity_covariance": zero9,
                       "linear_acceleration": dict(zip("xyz", a[i])), "linear_acceleration_covariance": zero9}
                w.write_message(topic, schema, msg, log_time=t, publish_time=t, sequence=seqs[0])
                seqs[0] += 1
            else:
                c = cols[kind - 1]
                raw.add_message(jcid[kind - 1], log_time=t, publish_time=t, sequence=seqs[kind],
                                data=json.dumps({fld: v[i] for fld, v in c.items()}).encode())
                seqs[kind] += 1
        w.finish()
    return Path(path)
