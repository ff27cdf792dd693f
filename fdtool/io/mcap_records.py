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
