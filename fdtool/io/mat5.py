"""A bounds-checked reader of MATLAB Level 5 MAT-files (numeric matrices and character arrays).

Why not ``scipy.io.loadmat``: its compiled MAT v5 reader trusts the sizes written in
the file, and a mutated file made it crash the whole process (a segmentation fault,
found by the reader fuzzer, ``tests/io/fuzzing.py``).  A flight-data reader must turn
any file into a result or a one-line error, so this module parses the format itself
in Python and numpy, checking every length against the bytes that are there.

Format (MathWorks, "MAT-File Format", Level 5): a 128-byte header (text, subsystem
offset, version 0x0100, endian indicator ``IM``/``MI``), then data elements, each an
8-byte tag (type, byte count) or a 4-byte *small* tag with up to 4 bytes of data,
padded to 8 bytes.  A variable is a ``miMATRIX`` element (possibly inside a zlib
``miCOMPRESSED`` one) holding array flags (class), dimensions, a name and the real
(and imaginary) parts, stored column-major.

Read: numeric classes (double, single, integers, logical) as real 2-D+ arrays and
character arrays as a 1-D array of their rows.  Cells, structures, objects, sparse
and complex arrays are reported by shape and class and not read.  Decompression is
bounded (:data:`MAX_INFLATE_RATIO` of the file size, at most :data:`MAX_INFLATE_BYTES`).
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ReaderError

#: a compressed variable may inflate to at most this many times the file's size...
MAX_INFLATE_RATIO = 200
#: ...and never beyond this many bytes
MAX_INFLATE_BYTES = 4 << 30
#: deepest nesting of compressed elements accepted (MATLAB writes one level)
_MAX_DEPTH = 4

_MI = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 9: "f8", 12: "i8", 13: "u8",
       16: "u1", 17: "u2", 18: "u4"}
_MI_MATRIX, _MI_COMPRESSED = 14, 15
_MX_NAMES = {1: "cell", 2: "struct", 3: "object", 4: "char", 5: "sparse", 6: "double", 7: "single", 8: "int8",
             9: "uint8", 10: "int16", 11: "uint16", 12: "int32", 13: "uint32", 14: "int64", 15: "uint64"}
_MX_NUMERIC = set(range(6, 16))
#: numpy type of each numeric class (MATLAB may store values in a smaller type than their class)
_MX_DTYPE = {6: "f8", 7: "f8", 8: "i1", 9: "u1", 10: "i2", 11: "u2", 12: "i4", 13: "u4", 14: "i8", 15: "u8"}


class MatFormatError(Exception):
    """The bytes are not a well-formed Level 5 MAT-file (turned into a ReaderError by the caller)."""


@dataclass(frozen=True)
class Unread:
    """A variable that is kept only by its description (cell, struct, sparse, complex...)."""

    mat_class: str
    shape: tuple[int, ...]


class _Buffer:
    """Bytes with an endianness and bounds-checked reads."""

    def __init__(self, data: bytes | memoryview, endian: str) -> None:
        self.data = memoryview(data)
        self.e = endian

    def u4(self, pos: int) -> int:
        return int(np.frombuffer(self.data[pos:pos + 4], self.e + "u4")[0])

    def tag(self, pos: int) -> tuple[int, int, int, int]:
        """``(type, nbytes, data start, next element start)`` of the element at ``pos``."""
        if pos + 8 > len(self.data):
            raise MatFormatError(f"element tag at byte {pos} cut off")
        w = self.u4(pos)
        if w >> 16:  # small data element: type in the low, byte count in the high half-word
            typ, n = w & 0xFFFF, w >> 16
            if n > 4:
                raise MatFormatError(f"small element at byte {pos} claims {n} bytes")
            return typ, n, pos + 4, pos + 8
        n = self.u4(pos + 4)
        start = pos + 8
        if start + n > len(self.data):
            raise MatFormatError(f"element at byte {pos} claims {n} bytes, {len(self.data) - start} are there")
        # compressed elements are not padded; the others are padded to a multiple of 8 bytes
        nxt = start + n if w == _MI_COMPRESSED else start + ((n + 7) // 8) * 8
        return w, n, start, min(nxt, len(self.data))

    def array(self, typ: int, start: int, n: int) -> np.ndarray:
        code = _MI.get(typ)
        if code is None:
            raise MatFormatError(f"data type {typ} at byte {start} is not a numeric type")
        size = np.dtype(code).itemsize
        if n % size:
            raise MatFormatError(f"{n} bytes at byte {start} are not a whole number of {code} values")
        return np.frombuffer(self.data[start:start + n], self.e + code)


def _inflate(data: memoryview, budget: list[int]) -> bytes:
    d = zlib.decompressobj()
    try:
        out = d.decompress(bytes(data), budget[0] + 1)
    except zlib.error as e:
        raise MatFormatError(f"compressed variable is corrupt ({e})") from None
    if len(out) > budget[0]:
        raise MatFormatError("compressed variables inflate past the size limit "
                             f"({MAX_INFLATE_RATIO}x the file, at most {MAX_INFLATE_BYTES >> 30} GiB)")
    budget[0] -= len(out)
    return out


def _matrix(buf: _Buffer, start: int, end: int) -> tuple[str, Any]:
    """Name and value of the miMATRIX element whose data is ``buf.data[start:end]``."""
    if end == start:  # an empty matrix element
        return "", Unread("empty", (0, 0))
    sub = _Buffer(buf.data[start:end], buf.e)
    t, n, s, nxt = sub.tag(0)
    if t != 6 or n != 8:
        raise MatFormatError("matrix without its array-flags element")
    flags = sub.array(6, s, 8)
    cls, is_complex = int(flags[0]) & 0xFF, bool(int(flags[0]) & 0x0800)
    t, n, s, nxt2 = sub.tag(nxt)
    if t != 5:
        raise MatFormatError("matrix without its dimensions element")
    dims = tuple(int(x) for x in sub.array(5, s, n))
    if len(dims) < 2 or any(x < 0 for x in dims):
        raise MatFormatError(f"bad dimensions {dims}")
    t, n, s, nxt3 = sub.tag(nxt2)
    if t != 1:
        raise MatFormatError("matrix without its name element")
    name = bytes(sub.data[s:s + n]).decode("latin-1")
    cname = _MX_NAMES.get(cls, f"class {cls}")
    count = int(np.prod(dims, dtype=np.int64))
    if cls not in _MX_NUMERIC and cls != 4 or is_complex:
        return name, Unread(cname + (" (complex)" if is_complex else ""), dims)
    if count == 0:
        return name, Unread(cname, dims)
    t, n, s, _ = sub.tag(nxt3)
    vals = sub.array(t, s, n)
    if cls == 4:  # characters, one string per row (multi-byte UTF-8 text is not read)
        if vals.size != count or len(dims) != 2:
            return name, Unread("char", dims)
        codes = vals.reshape(dims, order="F")
        rows = ["".join(chr(c) if 0 <= c < 0x110000 else "?" for c in row) for row in codes.astype(np.int64)]
        return name, np.array(rows, dtype=str) if rows else np.array([], dtype=str)
    if vals.size != count:
        raise MatFormatError(f"variable {name!r}: {vals.size} values for dimensions {dims}")
    return name, vals.reshape(dims, order="F").astype(_MX_DTYPE[cls])


def _elements(buf: _Buffer, pos: int, budget: list[int], depth: int, out: dict[str, Any]) -> None:
    while pos < len(buf.data):
        if len(buf.data) - pos < 8 and not any(bytes(buf.data[pos:])):
            return  # trailing padding
        t, n, s, nxt = buf.tag(pos)
        if t == _MI_COMPRESSED:
            if depth >= _MAX_DEPTH:
                raise MatFormatError("compressed elements nested too deep")
            _elements(_Buffer(_inflate(buf.data[s:s + n], budget), buf.e), 0, budget, depth + 1, out)
        elif t == _MI_MATRIX:
            name, value = _matrix(buf, s, s + n)
            if name:
                out[name] = value
        else:
            raise MatFormatError(f"unexpected top-level data type {t} at byte {pos}")
        if nxt <= pos:
            raise MatFormatError(f"element at byte {pos} does not advance")
        pos = nxt


def read_mat5(path: str | Path) -> dict[str, Any]:
    """The variables of a Level 5 MAT-file.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    dict
        Name -> numpy array (numeric: as stored, dimensions as in MATLAB, at least 2-D; double and
        single as float64) or a 1-D array of strings (a character array's rows), or an
        :class:`Unread` for variables of other classes.

    Raises
    ------
    ReaderError
        Not a Level 5 file (v4, v7.3/HDF5, other), or a malformed one (every length is checked).
    """
    p = Path(path)
    data = p.read_bytes()
    if len(data) < 128:
        raise ReaderError(f"{p}: too short for a MATLAB v5 file ({len(data)} bytes)")
    text = data[:116].decode("latin-1")
    if data[512:520] == b"\x89HDF\r\n\x1a\n" or "MATLAB 7.3" in text:
        raise ReaderError(f"{p}: MATLAB v7.3 (HDF5) .mat files are not supported; save it with "
                          f"save(..., '-v7') or export the matrix to CSV")
    endian = {b"IM": "<", b"MI": ">"}.get(data[126:128])
    if endian is None or not text.startswith("MATLAB"):
        raise ReaderError(f"{p}: not a MATLAB v5 file (no Level 5 header; v4 files are not supported)")
    budget = [min(MAX_INFLATE_BYTES, MAX_INFLATE_RATIO * max(len(data), 1 << 16))]
    out: dict[str, Any] = {}
    try:
        _elements(_Buffer(data, endian), 128, budget, 0, out)
    except MatFormatError as e:
        raise ReaderError(f"{p}: corrupt MATLAB v5 file ({e})") from None
    return out


__all__ = ["read_mat5", "Unread", "MAX_INFLATE_RATIO", "MAX_INFLATE_BYTES"]
