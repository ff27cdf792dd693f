"""Whitespace-separated ASCII tables (FVSysID ``.asc`` files and the like), with or without a header.

A file is a block of numeric rows, a column per signal, optionally after header lines.
Header lines are the lines before the first numeric row.  Among them, a line with one
word per column names the columns; a line right after it with one word per column gives
their units (Jategaonkar's ``_withHeader`` files: a title, a count line, names, units)::

    Date file: .../hfb320_10.cdf
    19 Variables plus time, with 601 values each

                  T           DELV           PDYN ...
                  S            RAD             PA ...

            0.00000    -0.00799120       4467.594 ...

Without such lines the columns are ``col1``, ``col2``... or named by ``layout=``
(:mod:`fdtool.io.layouts`) or ``names=``.  Fortran ``D`` exponents are read. Text that is
not UTF-8 is read as Latin-1 (the ATTAS stall file writes ``°K`` in Latin-1).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import ReaderError
from ..flight import FlightData
from ..units import is_known_unit
from ._common import build_flight, require_file, sha256_file
from .layouts import column_names
from .matrix import matrix_channels

_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eEdD][+-]?\d+)?$|^[+-]?(nan|inf|infinity)$", re.IGNORECASE)
#: header unit spellings of FVSysID files that are not fdtool unit names
_HEADER_UNITS = {"prozent": "%", "--": "1", "m/s**2": "m/s^2"}


def _is_row(tokens: Sequence[str]) -> bool:
    return bool(tokens) and all(_NUMBER.match(t) for t in tokens)


def _text(path: Path, encoding: str | None) -> str:
    data = path.read_bytes()
    if encoding is not None:
        try:
            return data.decode(encoding)
        except (LookupError, UnicodeDecodeError) as e:
            raise ReaderError(f"{path}: cannot decode as {encoding!r} ({e})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def _unit(word: str) -> str:
    u = _HEADER_UNITS.get(word.lower(), word)
    return u if is_known_unit(u) else word


def sniff_ascii(head: bytes) -> bool:
    """Whether the first bytes of a file look like a whitespace-separated numeric table."""
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError:
        text = head.decode("latin-1")
    lines = [ln for ln in text.splitlines()[:-1] if ln.strip()]  # the last line may be cut off
    rows = [ln.split() for ln in lines if _is_row(ln.split())]
    return bool(rows) and len(rows[0]) >= 2 and not any(d in lines[0] for d in (",", ";", "\t"))


def read_ascii(
    path: str | Path,
    header_lines: int | None = None,
    names: Sequence[str] | None = None,
    units: Sequence[str] | None = None,
    layout: str | None = None,
    time_column: int | str | None = None,
    dt: float | None = None,
    encoding: str | None = None,
) -> FlightData:
    """Read a whitespace-separated ASCII flight.

    Parameters
    ----------
    path : str or Path
        The file.
    header_lines : int, optional
        Lines before the data; by default every line before the first numeric row.
    names, units : sequence of str, optional
        Column names and units (override the header's); ``units`` needs ``names`` or a header.
    layout : str, optional
        Column layout (a key of :data:`fdtool.io.layouts.LAYOUTS`) for files without names.
    time_column : int or str, optional
        1-based column number or name of the time (s); by default a column named
        ``T``/``time``, else column 1 when it increases.
    dt : float, optional
        Sample interval (s) when no column holds the time.
    encoding : str, optional
        Text encoding; by default UTF-8, else Latin-1.

    Returns
    -------
    FlightData
        Channels in the header's (or layout's) units; times in s from the first row;
        ``meta["columns"]`` lists the column names in order.

    Raises
    ------
    ReaderError
        No numeric rows, rows of different lengths, names that do not match the columns.
    """
    path = require_file(Path(path))
    where = str(path)
    lines = _text(path, encoding).splitlines()
    if header_lines is None:
        start = next((i for i, ln in enumerate(lines) if _is_row(ln.split())), None)
        if start is None:
            raise ReaderError(f"{path}: no numeric rows (not a whitespace-separated table)")
    else:
        if not (isinstance(header_lines, int) and 0 <= header_lines < len(lines)):
            raise ReaderError(f"{path}: header_lines = {header_lines!r} must be 0..{len(lines) - 1}")
        start = header_lines
    body = [(i, ln.split()) for i, ln in enumerate(lines[start:], start + 1) if ln.strip()]
    bad = next((i for i, toks in body if not _is_row(toks)), None)
    if bad is not None:
        raise ReaderError(f"{path}: line {bad} is not a row of numbers")
    widths = sorted({len(toks) for _, toks in body})
    if len(widths) > 1:
        raise ReaderError(f"{path}: rows have different numbers of columns ({', '.join(map(str, widths))})")
    # Fortran writes double-precision exponents with D (1.0D-02)
    M = np.array([[float(x.replace("D", "E").replace("d", "e")) for x in toks] for _, toks in body])
    n = M.shape[1]
    head = [ln.split() for ln in lines[:start] if ln.strip()]
    col_names, col_units = column_names(n, layout, where)
    fit = [i for i, toks in enumerate(head) if len(toks) == n and not _is_row(toks)]
    if names is None and layout is None and fit:
        col_names = list(head[fit[0]])
        if len(fit) > 1 and fit[1] == fit[0] + 1:
            col_units = [_unit(u) for u in head[fit[1]]]
    if names is not None:
        if len(names) != n:
            raise ReaderError(f"{path}: {len(names)} names given for {n} columns")
        col_names = [str(x) for x in names]
    if units is not None:
        if len(units) != n:
            raise ReaderError(f"{path}: {len(units)} units given for {n} columns")
        col_units = [str(x) for x in units]
    raw, info = matrix_channels(M, col_names, col_units, where=where, time_column=time_column, dt=dt)
    extras = {"header": [" ".join(t) for t in head], "layout": layout, "time_column": info["time_column"],
              "dt": info["dt"], "rows": int(M.shape[0])}
    fl = build_flight(raw, fmt="ascii", path=path, sha256=sha256_file(path), time_unit="s", extras=extras,
                      options={"header_lines": header_lines, "layout": layout, "time_column": time_column,
                               "dt": dt, "encoding": encoding})
    return fl.with_meta(columns=list(info["columns"]))


__all__ = ["read_ascii", "sniff_ascii"]
