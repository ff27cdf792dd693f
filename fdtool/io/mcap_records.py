"""MCAP records: memory-mapped file access, chunks, and the file's summary and CRCs.

One job: bounds-checked access to the bytes of an MCAP file: decompress and
CRC-check chunks, walk a chunk's records, check the summary and data-section
CRCs, and read the summary, header and metadata records (via the library).
"""

from __future__ import annotations

import mmap
import struct
import zlib
from pathlib import Path
from typing import Any

from ..errors import ReaderError

MAGIC = b"\x89MCAP0\r\n"
_OP_CHUNK = 0x06
_OP_MESSAGE_INDEX = 0x07
_OP_MESSAGE = 0x05
_MSG_HEAD = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel id, sequence, log time, publish time
_OP_SCHEMA = 0x03
_OP_CHANNEL = 0x04
_CHUNK_OPS = frozenset((_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE))


#: decompressed bytes allowed per byte of file (the file's whole budget, all chunks together).
#: The most compressible files fdtool writes reach 30:1 in a chunk and 13:1 over the file
#: (a ROS 2 IMU topic of zeros, zstd); the real flight logs at hand store their chunks
#: uncompressed (1:1); a zip bomb reaches 250:1 (lz4) to 30,000:1 (zstd).  100:1 leaves a wide
#: margin above real logs, and bounds what the payloads of a file can hold in memory.
MAX_RATIO = 100
#: a small file may inflate to this much anyway (tiny, highly compressible logs), bytes
MIN_BUDGET = 16 << 20
#: hard caps whatever the file size: one chunk is held in memory while it is read (writers
#: use chunks of 1-8 MiB), and the total bounds the time, bytes
CHUNK_CAP = 512 << 20
TOTAL_CAP = 32 << 30


def decompression_budget(file_size: int) -> int:
    """Bytes the chunks of a ``file_size``-byte MCAP file may decompress to, all together.

    ``min(max(MAX_RATIO * file_size, MIN_BUDGET), TOTAL_CAP)``.
    """
    return min(max(MAX_RATIO * int(file_size), MIN_BUDGET), TOTAL_CAP)


class _Source:
    """An MCAP file mapped in memory, with bounds-checked record access and a decompression budget."""

    def __init__(self, path: Path) -> None:
        self.path = path
        try:
            self._f = open(path, "rb")
        except OSError as e:
            raise ReaderError(f"{path}: cannot read ({e.strerror or e})") from None
        try:
            self.mm = mmap.mmap(self._f.fileno(), 0, access=mmap.ACCESS_READ)
        except (ValueError, OSError):
            self._f.close()
            raise ReaderError(f"{path}: empty file or not a regular file") from None
        self.size = len(self.mm)
        self.budget = Budget(path, self.size)

    def close(self) -> None:
        self.mm.close()
        self._f.close()

    def bytes(self, off: int, n: int, what: str) -> bytes:
        if off < 0 or n < 0 or off + n > self.size:
            raise ReaderError(f"{self.path}: truncated or corrupt MCAP ({what} at byte {off} runs past the end "
                              f"of the {self.size}-byte file)")
        return self.mm[off: off + n]

    def stream(self) -> "_MapStream":
        """A file-like view for the mcap library (reads never allocate past the end of the file)."""
        return _MapStream(self.mm)


class _MapStream:
    """Read-only file object over a memory map.

    The library reads a record with ``read(length)`` of the record's length field;
    a buffered file allocates that length before reading (a corrupt 4 GiB length is
    a 4 GiB allocation), a slice of the map only what the file holds.
    """

    def __init__(self, mm: mmap.mmap) -> None:
        self._mm = mm
        self._pos = 0

    def read(self, n: int = -1) -> bytes:
        end = len(self._mm) if n is None or n < 0 else min(len(self._mm), self._pos + n)
        out = self._mm[self._pos: end]
        self._pos = max(self._pos, end)
        return out

    def seek(self, off: int, whence: int = 0) -> int:
        base = {0: 0, 1: self._pos, 2: len(self._mm)}[whence]
        self._pos = max(0, base + off)
        return self._pos

    def tell(self) -> int:
        return self._pos

    def seekable(self) -> bool:
        return True

    def readable(self) -> bool:
        return True


class Budget:
    """The decompression budget of one file: every chunk's declared size is charged before it is inflated."""

    def __init__(self, path: Path, file_size: int) -> None:
        self.path = path
        self.file_size = int(file_size)
        self.limit = decompression_budget(file_size)
        self.used = 0

    def charge(self, usize: int, at: int) -> None:
        """Reserve ``usize`` bytes for the chunk at byte ``at``; ReaderError when over a limit."""
        if usize > CHUNK_CAP:
            raise ReaderError(f"{self.path}: MCAP chunk at byte {at} declares {usize} bytes uncompressed, more "
                              f"than the {CHUNK_CAP >> 20} MiB a chunk may hold (corrupt or a decompression bomb)")
        if self.used + usize > self.limit:
            raise ReaderError(f"{self.path}: MCAP chunks decompress to more than {self.limit} bytes "
                              f"(chunk at byte {at}: {usize} bytes; limit {MAX_RATIO}:1 of the "
                              f"{self.file_size}-byte file): corrupt or a decompression bomb")
        self.used += usize


def _decompress(path: Path, compression: str, data: bytes, size: int) -> bytes:
    """Decompress one chunk to at most ``size`` bytes (its declared, budget-checked size).

    Neither library is allowed to allocate more than ``size``: zstandard's
    ``decompress`` allocates the frame's own declared content size, so that is
    checked first; lz4 frames are inflated with an output limit.
    """
    if compression == "":
        return data
    try:
        if compression == "zstd":
            import zstandard

            declared = zstandard.get_frame_parameters(data).content_size
            if declared != zstandard.CONTENTSIZE_UNKNOWN and declared > size:
                raise ReaderError(f"{path}: corrupt MCAP chunk (zstd frame of {declared} bytes in a chunk of {size})")
            return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
        if compression == "lz4":
            import lz4.frame

            declared = lz4.frame.get_frame_info(data).get("content_size") or 0
            if declared > size:
                raise ReaderError(f"{path}: corrupt MCAP chunk (lz4 frame of {declared} bytes in a chunk of {size})")
            d = lz4.frame.LZ4FrameDecompressor()
            out = d.decompress(data, max_length=size)
            if not d.eof:
                raise ReaderError(f"{path}: corrupt MCAP chunk (lz4 frame longer than the chunk's {size} bytes, "
                                  f"or cut short)")
            return out
    except ReaderError:
        raise
    except Exception as e:  # zstd.ZstdError, RuntimeError of lz4: a corrupt chunk
        raise ReaderError(f"{path}: corrupt MCAP chunk ({compression}: {e})") from None
    raise ReaderError(f"{path}: MCAP chunk compression {compression!r} not supported")


def inflate_chunk(path: Path, budget: Budget, at: int, compression: str, data: bytes, usize: int,
                  crc: int, validate_crc: bool) -> bytes:
    """A chunk's records: the declared size charged to the budget, decompressed (bounded), length and CRC checked."""
    budget.charge(usize, at)
    out = _decompress(path, compression, data, usize)
    if len(out) != usize:
        raise ReaderError(f"{path}: corrupt MCAP chunk at byte {at} (decompressed {len(out)} bytes, expected {usize})")
    if validate_crc and crc != 0 and zlib.crc32(out) != crc:
        raise ReaderError(f"{path}: bad CRC in MCAP chunk at byte {at}")
    return out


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
    return inflate_chunk(src.path, src.budget, ci.chunk_start_offset, compression, data, usize, crc, validate_crc)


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
        if op not in _CHUNK_OPS:
            # a chunk holds schemas, channels and messages only (MCAP spec); anything else is
            # corruption, and walking it 9 bytes at a time would take long
            raise ReaderError(f"corrupt chunk record (opcode 0x{op:02x} at byte {pos} of the chunk)")
        if op == _OP_MESSAGE and pos + _MSG_HEAD <= n:
            cid, _seq, lt = struct.unpack_from("<HIQ", cb, pos + 9)
            lts, offs = out.setdefault(cid, ([], []))
            lts.append(lt)
            offs.append(pos)
        pos += 9 + length
    return out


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

    # records can be no longer than the file; the map stream never allocates past its end
    reader = SeekingReader(src.stream(), validate_crcs=False, record_size_limit=src.size)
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
