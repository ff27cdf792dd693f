"""Readers and writers behind :func:`read` and :func:`write`.

The format of a log is chosen by explicit name, then by the file suffix, then by
the file's first bytes (each format's own sniffing).  Formats are registered in
:mod:`fdtool.io.registry`: fdtool's own, and those other packages add through the
``fdtool.readers`` entry points.  Every reader returns a
:class:`~fdtool.flight.FlightData` with times in float64 seconds from the
earliest sample of the file and ``meta`` keys ``format``, ``path``, ``sha256``,
``start_time_ns`` and ``flight_id``; the ``read`` step is in its history.

Optional formats import their libraries lazily (pyulog for ULog, pymavlink for
DataFlash, mcap_ros2 / mcap_protobuf for MCAP messages that need them) and say
which extra to install when one is missing.
"""

from __future__ import annotations

import glob as _glob
import inspect
import os
import stat
from pathlib import Path
from typing import Any, Sequence

from .._paths import checked_stat, special_kind
from ..errors import ReaderError, os_error
from ..flight import FlightData
from ._common import RawChannel, build_flight, sha256_file
from .registry import BUILTIN, Format, formats, sniff


#: fdtool's own formats by name (:data:`fdtool.io.registry.BUILTIN`); :func:`fdtool.io.registry.formats`
#: adds those of installed plugins
FORMATS: dict[str, Format] = BUILTIN


def _sniff(path: Path) -> str | None:
    """Format from the first bytes of ``path`` (None when nothing matches), each format's own sniffing."""
    with open(path, "rb") as f:
        head = f.read(4096)
    return sniff(head)


#: what an input path stands for (:func:`classify_input`)
INPUT_KINDS = ("file", "folder", "glob", "list")

def _stat(path: Path) -> os.stat_result:
    """``os.stat`` of an input, or a one-line ReaderError: missing, broken link, link loop, no access."""
    return checked_stat(path, ReaderError)


def check_input_file(path: str | Path) -> Path:
    """``path`` if it is a non-empty regular file (symbolic links followed), else a one-line ReaderError.

    Checked before anything opens the file: opening a named pipe waits for a writer
    for ever, and reading ``/dev/zero`` never ends.

    Raises
    ------
    ReaderError
        Missing, a broken link or a link loop, a folder, a named pipe, a device or a
        socket, an empty file, not readable.
    """
    p = Path(path)
    st = _stat(p)
    if stat.S_ISDIR(st.st_mode):
        raise ReaderError(f"{p}: is a directory, not a log file")
    kind = special_kind(st)
    if kind:
        raise ReaderError(f"{p}: is a {kind}, not a regular file (fdtool reads only regular files)")
    if st.st_size == 0:
        raise ReaderError(f"{p}: empty file")
    if not os.access(p, os.R_OK):
        raise ReaderError(f"{p}: permission denied")
    return p


def folder_files(folder: str | Path) -> list[Path]:
    """The files of a folder that make one flight: **the folder rule, in this one place**.

    Today: every ``*.csv`` / ``*.tsv`` regular file directly in the folder, sorted by
    name (one file per topic, read as one CSV flight; :func:`fdtool.io.csv.read_csv`).

    Raises
    ------
    ReaderError
        The folder holds no such file, or cannot be listed.
    """
    p = Path(folder)
    try:
        names = sorted(os.listdir(p))
    except OSError as e:
        raise ReaderError(os_error(e, f"{p}: cannot list the folder")) from None
    files = []
    for n in names:
        q = p / n
        if q.suffix.lower() in (".csv", ".tsv") and q.is_file():
            files.append(q)
    if not files:
        raise ReaderError(f"{p}: is a directory, not a log file (and holds no CSV files to read as one flight)")
    return files


def classify_input(path: Any) -> tuple[str, list[Path]]:
    """What a flight input is, and the regular files it stands for, before any of them is opened.

    Parameters
    ----------
    path : str, Path or sequence of them
        A log file, a folder (:func:`folder_files`), a glob pattern, or a list of
        files that together make one flight.

    Returns
    -------
    (str, list of Path)
        The kind (one of :data:`INPUT_KINDS`) and the files, each checked by
        :func:`check_input_file`.

    Raises
    ------
    ReaderError
        One line naming the path: missing, link loop, special file, empty, no match.
    """
    if isinstance(path, (list, tuple)):
        if not path:
            raise ReaderError("read: empty list of files")
        return "list", [check_input_file(p) for p in path]
    p = Path(path)
    s = str(path)
    if any(ch in s for ch in "*?[") and not os.path.lexists(p):
        hits = sorted(_glob.glob(s))
        if not hits:
            raise ReaderError(f"{s}: no files match")
        return "glob", [check_input_file(h) for h in hits]
    st = _stat(p)
    if stat.S_ISDIR(st.st_mode):
        return "folder", [check_input_file(q) for q in folder_files(p)]
    return "file", [check_input_file(p)]


def input_sha256(path: Any) -> str:
    """sha256 of a flight input: of the file, or (several files) of their sha256 hex digests
    joined in order, as the CSV reader records it for a multi-file flight.

    Raises
    ------
    ReaderError
        As :func:`classify_input`, or the file cannot be read.
    """
    _, files = classify_input(path)
    try:
        digests = [sha256_file(f) for f in files]
    except OSError as e:
        raise ReaderError(os_error(e, str(files[0]))) from None
    if len(digests) == 1:
        return digests[0]
    import hashlib

    return hashlib.sha256("".join(digests).encode()).hexdigest()


def detect_format(path: str | Path, format: str | None = None) -> str:  # noqa: A002
    """The format name :func:`read` would use for ``path``.

    Raises
    ------
    ReaderError
        Missing or empty file, unknown explicit format, or a file nobody recognises.
    """
    p = Path(path)
    known = formats()
    if format is not None:
        if format not in known:
            raise ReaderError(f"{p}: unknown format {format!r} (known: {', '.join(known)})")
        return format
    if stat.S_ISDIR(_stat(p).st_mode):
        folder_files(p)  # the folder rule: today CSV files only
        return "csv"
    check_input_file(p)
    suffix = p.suffix.lower()
    for fmt in known.values():
        if suffix in fmt.suffixes:
            return fmt.name
    sniffed = _sniff(p)
    if sniffed is None:
        raise ReaderError(f"{p}: unknown format (suffix {suffix or 'none'!r}, unrecognised content); "
                          f"give format= one of {', '.join(known)}")
    return sniffed


def read(path: str | Path | Sequence[str | Path], format: str | None = None, **options: Any) -> FlightData:  # noqa: A002
    """Read a flight log.

    Parameters
    ----------
    path : str, Path or sequence of them
        A log file; for CSV also a folder, a glob pattern or a list of files that
        together make one flight (one file per topic, each on its own time base).
    format : str, optional
        One of :data:`FORMATS` (``"csv"``, ``"parquet"``, ``"mcap"``, ``"ulog"``,
        ``"dataflash"``); by default from the suffix, then the magic bytes.
    **options
        Reader options (see each reader, e.g. ``time_column=`` for CSV,
        ``time_source="header"|"log"`` and ``topics=`` for MCAP).

    Returns
    -------
    FlightData
        Source names and units as logged; times in float64 s from the flight start.

    Raises
    ------
    ReaderError
        One line naming the file: missing, unknown format, empty, corrupt.
    """
    # what the input is, before anything opens it (a named pipe or a device would hang the reader)
    kind, files = classify_input(path)
    if kind in ("list", "glob"):
        fmt = format or detect_format(files[0])
        if fmt != "csv":
            if len(files) == 1:
                return read(files[0], format=fmt, **options)
            # a format that holds a whole flight per file (MATLAB, ASCII tables, binary logs): the
            # files are records of one analysis, end to end on one time axis (fdtool.io.records)
            return read_records(files, format=format, **options)
        from .csv import read_csv

        return read_csv(files, **options)
    p = Path(path)
    fmt = detect_format(p, format)
    if kind == "folder" and fmt != "csv":
        raise ReaderError(f"{p}: is a directory, not a log file")
    f = formats()[fmt]
    reader = f.load(f.reader)
    if options:
        # an option this format's reader does not take (``read.dt`` on a CSV log) is a setting error
        params = inspect.signature(reader).parameters
        if not any(v.kind is v.VAR_KEYWORD for v in params.values()):
            unknown = sorted(set(options) - set(params))
            if unknown:
                raise ReaderError(f"{p}: reader option(s) {', '.join(unknown)} not known to the {fmt} reader")
    return reader(p, **options)


def write(flight: FlightData, path: str | Path, format: str | None = None, **options: Any) -> Path:  # noqa: A002
    """Write a flight atomically.

    Parameters
    ----------
    flight : FlightData
        The flight (channels may be on different time bases).
    path : str or Path
        Output file; an existing file is replaced only with ``overwrite=True``.
    format : {"csv", "parquet", "mcap"}, optional
        By default from the suffix.
    **options
        ``overwrite=False`` and writer options.

    Returns
    -------
    Path
        The written file.  ``read(write(f, p))`` gives back the names, units and values.
    """
    p = Path(path)
    known = formats()
    if format is None:
        suffix = p.suffix.lower()
        format = next((f.name for f in known.values() if suffix in f.suffixes and f.writer), None)
        if format is None:
            raise ReaderError(f"{p}: cannot tell the output format from suffix {suffix!r}; give format=")
    if format not in known or known[format].writer is None:
        writable = [f.name for f in known.values() if f.writer]
        raise ReaderError(f"{p}: cannot write format {format!r} (writable: {', '.join(writable)})")
    overwrite = bool(options.pop("overwrite", False))
    if p.exists() and not overwrite:
        raise ReaderError(f"{p}: exists; pass overwrite=True (--overwrite) to replace it")
    if p.is_dir():
        raise ReaderError(f"{p}: is a directory")
    writer = known[format].load(known[format].writer)  # type: ignore[arg-type]
    return writer(flight, p, **options)


def read_records(paths: Sequence[str | Path], format: str | None = None, **options: Any) -> FlightData:  # noqa: A002
    """Several files as the records of one analysis (:func:`fdtool.io.records.read_records`)."""
    from .records import read_records as _read_records

    return _read_records(paths, format=format, **options)


__all__ = ["FORMATS", "INPUT_KINDS", "Format", "RawChannel", "build_flight", "check_input_file", "classify_input",
           "detect_format", "folder_files", "formats", "input_sha256", "read", "read_records", "write", "sha256_file"]
