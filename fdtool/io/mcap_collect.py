"""MCAP per-channel collection: the payloads and log times of each wanted channel.

One job: gather the message payloads of each channel, chunk by chunk, either
through the summary's chunk and message indexes (the columnar fast path, with
the message headers checked against the index) or through the library's reader
for files without a summary.
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ReaderError
from .mcap_records import (_CHUNK_OPS, _MSG_HEAD, _OP_CHANNEL, _OP_MESSAGE, _OP_MESSAGE_INDEX, _OP_SCHEMA,
                           _read_chunk, _scan_chunk, _Source, inflate_chunk)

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
    """Append the messages at chunk offsets ``offs`` to ``col``; return their log times (uint64 ns).

    The message records' own headers (inside the CRC-checked chunk) are read in one
    gather and checked against the MessageIndex (which no CRC covers): opcode,
    channel id and log time must agree.
    """
    if offs.size == 0:
        return np.empty(0, np.uint64)
    if int(offs.min()) < 0 or int(offs.max()) + _MSG_HEAD > cbuf.size:
        raise ReaderError("message index points past the end of its chunk")
    head = np.ascontiguousarray(cbuf[offs[:, None] + np.arange(_MSG_HEAD)]).view(_MSG_DTYPE).ravel()
    if np.any(head["op"] != _OP_MESSAGE) or np.any(head["channel"] != cid):
        raise ReaderError("message index does not point at messages of its channel")
    lt = head["log_time"]  # uint64: the time-base rule converts it without wrapping
    if index_times is not None and not np.array_equal(lt, index_times):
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
            try:
                scanned = _scan_chunk(cb)
            except ReaderError as e:
                raise ReaderError(f"{src.path}: corrupt MCAP chunk at byte {ci.chunk_start_offset} ({e})") from None
            positions = {cid: (np.asarray(lt, dtype=np.uint64), np.asarray(of, dtype=np.int64))
                         for cid, (lt, of) in scanned.items() if cid in wanted}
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


def _collect_library(src: _Source, want: set[str] | None,
                     validate_crc: bool) -> tuple[dict, dict, dict, str, Any, dict]:
    """Messages via the mcap library's record reader (files without summary or chunk index).

    The library parses the records, but its chunks are inflated here, by
    :func:`~fdtool.io.mcap_records.inflate_chunk` under the file's decompression
    budget (the library would inflate any declared size), and it reads through a
    map of the file, so that a corrupt record length cannot make it allocate more
    than the file holds.
    """
    from io import BytesIO

    from mcap.data_stream import ReadDataStream
    from mcap.exceptions import McapError
    from mcap.records import Channel, Chunk, Header, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    collected: dict[int, _Collected] = {}
    channels: dict[int, Any] = {}
    schemas: dict[int, Any] = {}
    lts: dict[int, list[int]] = {}
    meta: dict[str, Any] = {}
    header = None
    path = src.path

    def take(record: Any) -> None:
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            if record.schema_id != 0 and record.schema_id not in schemas:
                raise ReaderError(f"{path}: corrupt MCAP (channel {record.id} names schema {record.schema_id}, "
                                  f"which no record defines)")
            channels[record.id] = record
        elif isinstance(record, Message):
            channel = channels.get(record.channel_id)
            if channel is None:
                raise ReaderError(f"{path}: corrupt MCAP (a message of channel {record.channel_id}, "
                                  f"which no record defines)")
            if want is not None and channel.topic not in want:
                return
            cid = channel.id
            if cid not in collected:
                collected[cid] = _Collected()
                collected[cid].rows = None
                lts[cid] = []
            lts[cid].append(record.log_time)
            if channel.message_encoding == "json":
                collected[cid].json_parts.append(record.data)
            else:
                collected[cid].blobs.append(record.data)

    readers = {_OP_SCHEMA: Schema.read, _OP_CHANNEL: Channel.read}
    try:
        mapped = src.stream()
        stream = StreamReader(mapped, emit_chunks=True, validate_crcs=validate_crc, record_size_limit=src.size)
        for record in stream.records:
            if isinstance(record, Header):
                header = record
            elif isinstance(record, Metadata):
                meta[record.name] = dict(record.metadata)
            elif isinstance(record, Chunk):
                # the chunk record just read ends here: its start, for the messages
                at = mapped.tell() - (9 + 8 + 8 + 8 + 4 + 4 + len(record.compression.encode()) + 8 + len(record.data))
                data = inflate_chunk(path, src.budget, at, record.compression, record.data,
                                     record.uncompressed_size, record.uncompressed_crc, validate_crc)
                inner = ReadDataStream(BytesIO(data))
                while inner.count < len(data):
                    op = inner.read1()
                    length = inner.read8()
                    if op not in _CHUNK_OPS:
                        raise ReaderError(f"{path}: corrupt MCAP chunk at byte {at} (record opcode 0x{op:02x} "
                                          f"inside it)")
                    take(Message.read(inner, length) if op == _OP_MESSAGE else readers[op](inner))
            else:
                take(record)
    except ReaderError:
        raise
    except (McapError, struct.error, EOFError, ValueError, KeyError, OSError, UnicodeDecodeError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        if "crc" in msg.lower():
            raise ReaderError(f"{path}: bad CRC in MCAP ({msg})") from None
        raise ReaderError(f"{path}: truncated or corrupt MCAP ({type(e).__name__}: {msg})") from None
    for cid, c in collected.items():
        c.log_times = [np.asarray(lts[cid], dtype=np.uint64)]
        if c.blobs and channels[cid].message_encoding == "cdr":
            # let the fixed-layout path try: it needs rows of one length
            lens = {len(b) for b in c.blobs}
            if len(lens) == 1 and next(iter(lens)) > 0:
                c.rows = [np.frombuffer(b"".join(c.blobs), dtype=np.uint8).reshape(len(c.blobs), -1)]
                c.blobs = []
    return collected, channels, schemas, "library", header, meta
