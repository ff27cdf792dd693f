"""What the paths given to ``identify`` and ``batch`` stand for: **the one rule for folders**.

:func:`flight_inputs` turns the command line's paths into flights, before any of them is read:

* a **glob** (``'logs/*.ulg'``, quoted so that the shell leaves it alone) is expanded, sorted; a
  pattern that matches nothing is an error;
* a **file** is one flight;
* a **folder** is either *one flight* or *a folder of flights*:

  - it is **one flight** when it holds only CSV/TSV files (two or more) that **share one time
    base**: every file's time column is an absolute (epoch) clock and their time spans overlap,
    as the per-topic exports of one recording do (``rostopic echo -p``: ALFA).  :func:`fdtool.read`
    merges them into one flight (channels ``<topic>/<field>``);
  - otherwise it is **a folder of flights**: each log file in it (a suffix some reader knows:
    ``.csv .mcap .ulg .bin .parquet .mat ...``; ``FILE.truth.json`` and other files are left
    alone) is one flight, and each sub-folder is one input again (one flight or, by this same
    rule, not descended into further: a sub-folder of flights is an error).  Logs that start
    their clocks at zero (fdtool's simulator, most exporters) or whose clocks do not overlap are
    separate flights;
  - ``flight_per_file=True`` (``--flight-per-file``) makes every file of a folder its own flight,
    ``False`` (``--one-flight``) makes a folder one flight whatever its clocks say;

* every path is checked to exist before any flight starts: a missing one among several is an
  error naming all that are missing (the CLI's exit status 2, nothing analysed).
"""

from __future__ import annotations

import glob as _glob
import os
from pathlib import Path
from typing import Any, Sequence

from .._paths import checked_stat
from ..errors import ReaderError

#: suffixes read as topic files of one flight when a folder holds nothing else
TOPIC_SUFFIXES = (".csv", ".tsv")
#: bytes read from a CSV file's end to find its last time stamp
_TAIL_BYTES = 65536


def _is_glob(s: str) -> bool:
    return any(ch in s for ch in "*?[")


def log_suffixes() -> set[str]:
    """File suffixes some registered reader knows (``.csv``, ``.mcap``, ``.ulg``...)."""
    from .registry import formats

    return {s.lower() for f in formats().values() for s in f.suffixes}


def folder_logs(folder: Path) -> tuple[list[Path], list[Path]]:
    """The log files (known suffix, regular, not hidden) and the sub-folders of ``folder``, sorted by name."""
    try:
        names = sorted(os.listdir(folder))
    except OSError as e:
        from ..errors import os_error

        raise ReaderError(os_error(e, f"{folder}: cannot list the folder")) from None
    known = log_suffixes()
    files, dirs = [], []
    for n in names:
        if n.startswith("."):
            continue
        q = folder / n
        if q.is_dir():
            dirs.append(q)
        elif q.suffix.lower() in known and q.is_file():
            files.append(q)
    return files, dirs


def csv_time_span(path: Path) -> tuple[int, int] | None:
    """First and last stamp of a CSV file's time column, epoch ns, from its first and last lines only;
    None when the file has no readable time column or its clock is not absolute (starts near zero)."""
    import numpy as np

    from .csv import NS_PER_UNIT, TIME_NAMES, _delimiter, _time_scale, split_header

    try:
        with open(path, "rb") as f:
            head = f.readline().decode("utf-8", "replace")
            first = f.readline().decode("utf-8", "replace")
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(0, size - _TAIL_BYTES))
            tail = [ln for ln in f.read().decode("utf-8", "replace").splitlines() if ln.strip()]
    except OSError:
        return None
    if not head.strip() or not first.strip() or not tail:
        return None
    sep = _delimiter(path, head)
    names, units = zip(*(split_header(h) for h in head.rstrip("\r\n").split(sep)))
    keys = [n.strip().lower().replace(" ", "") for n in names]
    ti = next((keys.index(k) for k in TIME_NAMES if k in keys), None)
    if ti is None:
        return None
    try:
        t0 = float(first.split(sep)[ti])
        t1 = float(tail[-1].split(sep)[ti])
        unit, epoch = _time_scale(keys[ti], units[ti], np.array([t0, t1]), str(path))
    except (ValueError, IndexError, ReaderError):
        return None
    if not (epoch and np.isfinite(t0) and np.isfinite(t1)):
        return None
    k = NS_PER_UNIT[unit]
    return int(t0 * k), int(t1 * k)


def shares_time_base(files: Sequence[Path]) -> bool:
    """Whether CSV files are topics of one recording: each an epoch clock, their spans overlapping
    (joined end to end in time order without a gap)."""
    spans = []
    for f in files:
        s = csv_time_span(f)
        if s is None:
            return False
        spans.append(s)
    spans.sort()
    end = spans[0][1]
    for a, b in spans[1:]:
        if a > end:
            return False
        end = max(end, b)
    return True


def folder_is_one_flight(folder: Path) -> bool:
    """The folder rule (module docstring): only CSV/TSV files, two or more, sharing one time base."""
    files, dirs = folder_logs(folder)
    if dirs or len(files) < 2 or any(f.suffix.lower() not in TOPIC_SUFFIXES for f in files):
        return False
    return shares_time_base(files)


def flight_inputs(paths: Sequence[Any], flight_per_file: bool | None = None) -> list[Path]:
    """The flights the paths stand for, in order: files, and folders that are one flight each.

    Parameters
    ----------
    paths : sequence of str or Path
        Files, folders and glob patterns (module docstring).
    flight_per_file : bool, optional
        None: the folder rule decides; True: each file of a folder is a flight; False: each folder
        given is one flight.

    Returns
    -------
    list of Path
        One entry per flight (a file, or a folder read as one flight).

    Raises
    ------
    ReaderError
        No paths; paths that do not exist (all named in one line); a glob matching nothing; a
        folder with no log file; a folder of flights inside a folder of flights.
    """
    if not paths:
        raise ReaderError("no input files given")
    problems = missing_inputs(paths)
    if problems:
        raise ReaderError(f"{'; '.join(m for _, m in problems)} (nothing was analysed)")
    expanded = [Path(h) for p in paths for h in (sorted(_glob.glob(str(p))) if _is_glob(str(p))
                                                 and not os.path.lexists(str(p)) else [str(p)])]
    out: list[Path] = []
    for p in expanded:
        if not p.is_dir():
            out.append(p)
        elif flight_per_file is False:
            out.append(p)
        else:
            out.extend(_folder_flights(p, flight_per_file, nested=False))
    return out


def missing_inputs(paths: Sequence[Any]) -> list[tuple[str, str]]:
    """The inputs that cannot be had, each with a one-line reason: missing, a broken link or a link
    loop, no access (the readers' own words), a glob that matches nothing."""
    out = []
    for p in paths:
        s = str(p)
        if _is_glob(s) and not os.path.lexists(s):
            if not _glob.glob(s):
                out.append((s, f"{s}: no files match"))
            continue
        try:
            checked_stat(Path(s), ReaderError)
        except ReaderError as e:
            out.append((s, str(e)))
    return out


def _folder_flights(folder: Path, flight_per_file: bool | None, nested: bool) -> list[Path]:
    """The flights of a folder given (``nested=False``) or of a sub-folder of a folder of flights."""
    if flight_per_file is None and folder_is_one_flight(folder):
        return [folder]
    files, dirs = folder_logs(folder)
    if nested:
        if not dirs and len(files) == 1:
            return files
        raise ReaderError(f"{folder}: a folder of several flights inside the folder of flights {folder.parent} "
                          f"(not searched further); give it on its own, or use --one-flight")
    flights: list[Path] = list(files)
    for d in dirs:
        flights.extend(_folder_flights(d, None, nested=True) if flight_per_file is None else [d])
    if not flights:
        raise ReaderError(f"{folder}: holds no log file (no CSV files, nor any of {', '.join(sorted(log_suffixes()))})")
    return sorted(flights)


__all__ = ["TOPIC_SUFFIXES", "csv_time_span", "flight_inputs", "folder_is_one_flight", "folder_logs",
           "log_suffixes", "missing_inputs", "shares_time_base"]
