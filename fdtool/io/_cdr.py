"""ROS 2 message definitions (``ros2msg``) and their CDR layout as numpy dtypes.

A ROS 2 message whose strings and sequences have the same lengths in every
message has one fixed byte layout; this module builds that layout as a numpy
structured dtype from the message definition and one sample payload, so that
all messages of a channel can be viewed at once instead of decoded one by one.

CDR (little-endian, encapsulation ``00 01 00 00``): every primitive is aligned
to its own size (8 at most) counted from the end of the 4-byte encapsulation
header; strings are a uint32 length (including the NUL) and the bytes;
sequences a uint32 count and the elements; fixed arrays just the elements.
"""

from __future__ import annotations

import re
import struct
from dataclasses import dataclass

import numpy as np

PRIMITIVES: dict[str, str] = {
    "bool": "u1", "byte": "u1", "char": "u1", "octet": "u1", "uint8": "u1", "int8": "i1",
    "int16": "<i2", "uint16": "<u2", "int32": "<i4", "uint32": "<u4",
    "int64": "<i8", "uint64": "<u8", "float32": "<f4", "float64": "<f8",
}
_ORIGIN = 4  # alignment is counted from the end of the encapsulation header


@dataclass(frozen=True)
class Field:
    """One field of a message definition.

    Attributes
    ----------
    name : str
        Field name.
    type : str
        Primitive name, ``string``/``wstring`` or a resolved ``pkg/Name``.
    array : int or None
        None for a scalar, ``-1`` for a sequence (``T[]`` / ``T[<=N]``), else the fixed length.
    """

    name: str
    type: str
    array: int | None = None


_FIELD = re.compile(r"^\s*([A-Za-z0-9_/]+)(?:<=\d+)?(\[(?:<=)?(\d*)\])?\s+([A-Za-z0-9_]+)\s*(.*)$")


def parse_msgdef(name: str, text: str) -> dict[str, list[Field]]:
    """Parse a concatenated ros2msg definition (the main type, then ``MSG: pkg/Name`` sections).

    Parameters
    ----------
    name : str
        Schema name, e.g. ``"sensor_msgs/msg/Imu"``.
    text : str
        Schema data as rosbag2 writes it.

    Returns
    -------
    dict
        ``"pkg/Name"`` -> fields; the main type is under its own name.
    """
    def norm(t: str) -> str:
        parts = t.split("/")
        return f"{parts[0]}/{parts[-1]}" if len(parts) >= 2 else t

    main = norm(name)
    sections: list[tuple[str, list[str]]] = [(main, [])]
    for line in text.splitlines():
        if line.startswith("===="):
            continue
        if line.startswith("MSG:"):
            sections.append((norm(line[4:].strip()), []))
            continue
        sections[-1][1].append(line)
    types: dict[str, list[Field]] = {}
    for tname, lines in sections:
        pkg = tname.split("/")[0]
        fields = []
        for line in lines:
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            m = _FIELD.match(line)
            if not m:
                continue
            ftype, arr, n, fname, rest = m.groups()
            if rest.startswith("=") or "=" in fname:
                continue  # a constant
            if ftype not in PRIMITIVES and ftype not in ("string", "wstring"):
                if ftype == "Header":
                    ftype = "std_msgs/Header"
                elif "/" not in ftype:
                    ftype = f"{pkg}/{ftype}"
                ftype = norm(ftype)
            array = None if arr is None else (int(n) if n and "<=" not in arr else -1)
            fields.append(Field(fname, ftype, array))
        types[tname] = fields
    return types


class NotFixed(Exception):
    """The layout cannot be fixed from the sample (payload too short, unknown type, wstring)."""


def _align(pos: int, size: int) -> int:
    rel = pos - _ORIGIN
    return pos + (-rel) % size


def build_layout(types: dict[str, list[Field]], main: str, sample: bytes) -> tuple[np.dtype, list[str], list[str], list[str]]:
    """The structured dtype of messages laid out like ``sample``.

    Parameters
    ----------
    types : dict
        From :func:`parse_msgdef`.
    main : str
        Main type name (``"pkg/Name"``).
    sample : bytes
        One CDR payload (with the encapsulation header).

    Returns
    -------
    dtype : numpy.dtype
        Structured dtype with ``itemsize == len(sample)``; numeric leaves are named
        by their flattened path (``"angular_velocity.x"``, ``"data[3]"``).
    numeric : list of str
        Field paths that are numbers (channels).
    checks : list of str
        Length fields (``"...#len"``) that must equal the sample's in every message
        for the layout to hold.
    strings : list of str
        String field paths (kept as text, not channels).

    Raises
    ------
    NotFixed
        When the sample does not fit the definition.
    """
    if len(sample) < 4 or sample[1] != 1:
        raise NotFixed("not little-endian plain CDR")
    names: list[str] = []
    formats: list[str] = []
    offsets: list[int] = []
    numeric: list[str] = []
    checks: list[str] = []
    strings: list[str] = []

    def add(path: str, fmt: str, off: int) -> None:
        names.append(path)
        formats.append(fmt)
        offsets.append(off)

    def u32(pos: int) -> int:
        if pos + 4 > len(sample):
            raise NotFixed("payload too short")
        return struct.unpack_from("<I", sample, pos)[0]

    def walk_type(t: str, path: str, pos: int) -> int:
        if t in PRIMITIVES:
            fmt = PRIMITIVES[t]
            size = np.dtype(fmt).itemsize
            pos = _align(pos, size)
            if pos + size > len(sample):
                raise NotFixed("payload too short")
            add(path, fmt, pos)
            numeric.append(path)
            return pos + size
        if t == "string":
            pos = _align(pos, 4)
            n = u32(pos)
            add(path + "#len", "<u4", pos)
            checks.append(path + "#len")
            pos += 4
            if pos + n > len(sample):
                raise NotFixed("payload too short")
            if n:
                add(path, f"S{n}", pos)
            strings.append(path)
            return pos + n
        if t == "wstring":
            raise NotFixed("wstring")
        if t not in types:
            raise NotFixed(f"unknown type {t}")
        fields = types[t]
        if not fields:  # an empty struct is serialised as one uint8
            return walk_type("uint8", path + ".structure_needs_at_least_one_member", pos)
        for f in fields:
            pos = walk_field(f, f"{path}.{f.name}" if path else f.name, pos)
        return pos

    def walk_field(f: Field, path: str, pos: int) -> int:
        if f.array is None:
            return walk_type(f.type, path, pos)
        if f.array == -1:
            pos = _align(pos, 4)
            n = u32(pos)
            add(path + "#len", "<u4", pos)
            checks.append(path + "#len")
            pos += 4
        else:
            n = f.array
        if n > 1_000_000:
            raise NotFixed("implausible sequence length")
        for i in range(n):
            pos = walk_type(f.type, f"{path}[{i}]", pos)
        return pos

    end = walk_type(main, "", 4)
    # serialisers pad the payload to a multiple of 4 bytes: accept exactly that padding
    if not (end == len(sample) or (end + (-end) % 4 == len(sample) and not any(sample[end:]))):
        raise NotFixed(f"layout ends at {end}, payload is {len(sample)} bytes")
    dt = np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": len(sample)})
    return dt, numeric, checks, strings


def header_stamp_fields(types: dict[str, list[Field]], main: str) -> tuple[str, str] | None:
    """Paths of ``header.stamp.sec`` / ``nanosec`` when the message starts with a std_msgs Header."""
    fields = types.get(main, [])
    for f in fields:
        if f.name == "header" and f.array is None and f.type.endswith("/Header"):
            return "header.stamp.sec", "header.stamp.nanosec"
    return None
