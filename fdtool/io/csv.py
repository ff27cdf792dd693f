"""CSV / TSV reader and writer.

One file is one table: a time column and numeric columns; units come from the
header (``alpha [deg]``, ``q (deg/s)``) or from a second header row of units.
Several files can make one flight (``rostopic echo -p`` exports write one file
per topic, each with its own ``%time`` column): channels are then named
``<topic>/<field>`` with the topic taken from the part of the file name that
differs between the files, so that columns of different topics do not collide.

Empty cells mean "no sample": a column's missing rows are dropped for that
column only, which is how a multi-rate flight is stored in one wide table.
"""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..errors import DataQualityWarning, ReaderError
from ..flight import FlightData
from ..units import is_known_unit
from ._common import EPOCH_NS_MIN, MISSING_STRINGS, RawChannel, build_flight, require_file, sha256_file, time_base

# the unit is the last bracket group; the name may hold brackets itself ("data[0] [deg]")
_HEADER_UNIT = re.compile(r"^\s*(?P<name>.+?)\s*[\[(](?P<unit>[^\[\]()]*)[\])]\s*$")

#: time column names (normalised: lowercase, no spaces), most specific first
TIME_NAMES = ("%time", "time", "t", "timestamp", "time_s", "times", "time_sec", "timeus", "time_us",
              "time_ms", "time_ns", "time_boot_ms", "time_usec", "sec", "seconds", "elapsed")

#: cell texts that are a NaN sample (not a missing cell, not text)
_NAN_SPELLINGS = ("nan", "-nan", "+nan", "1.#qnan", "-1.#qnan", "1.#ind", "-1.#ind", "inf", "-inf", "+inf",
                  "infinity", "-infinity", "+infinity")

#: unit implied by a time column's name when the header gives none
_NAME_UNIT = {"%time": "ns", "timeus": "us", "time_us": "us", "time_usec": "us", "time_ms": "ms",
              "time_boot_ms": "ms", "time_ns": "ns"}


def split_header(col: str) -> tuple[str, str]:
    """Split ``"alpha [deg]"`` / ``"alpha (deg)"`` into ``("alpha", "deg")``; no unit gives ``""``."""
    m = _HEADER_UNIT.match(col)
    if m and m.group("name"):
        unit = m.group("unit").strip()
        # "data[3]" (no space before the bracket) is an array index; "mach [1]" is the
        # dimensionless unit, as fdtool's own writer spells it
        is_index = unit.isdigit() and not col[: m.start("unit") - 1].endswith((" ", "\t"))
        if not is_index:
            return m.group("name").strip(), unit
    return col.strip(), ""


def _delimiter(path: Path, first_line: str) -> str:
    if path.suffix.lower() == ".tsv" or "\t" in first_line:
        return "\t"
    if first_line.count(";") > first_line.count(","):
        return ";"
    return ","


def _time_scale(name_key: str, unit: str, t: np.ndarray, where: str) -> tuple[str, bool]:
    """Unit of a time column (``"s"``, ``"ms"``, ``"us"``, ``"ns"``) and whether it is an epoch."""
    u = unit.strip().lower().replace("µ", "u")
    u = {"sec": "s", "secs": "s", "seconds": "s", "second": "s", "usec": "us", "msec": "ms", "nsec": "ns"}.get(u, u)
    if u and u not in ("s", "ms", "us", "ns"):
        raise ReaderError(f"{where}: time column has unit {unit!r}; expected s, ms, us or ns")
    if not u:
        u = _NAME_UNIT.get(name_key, "")
    # the magnitude of the clock from its median finite stamp: one wild cell (1e30) must
    # not turn a clock in seconds into one in nanoseconds
    fin = np.abs(t[np.isfinite(t)]) if t.size else t
    mag = float(np.median(fin)) if fin.size else 0.0
    if not u:
        # magnitude of an epoch clock in 2001-2286: 1e9 s, 1e12 ms, 1e15 us, 1e18 ns
        if mag >= 1e17:
            u = "ns"
        elif mag >= 1e14:
            u = "us"
        elif mag >= 1e11:
            u = "ms"
        else:
            u = "s"
    scale = {"s": 1e9, "ms": 1e6, "us": 1e3, "ns": 1.0}[u]
    return u, mag * scale >= EPOCH_NS_MIN


#: nanoseconds per unit of a time column
NS_PER_UNIT = {"s": 1_000_000_000, "ms": 1_000_000, "us": 1_000, "ns": 1}


def _numeric(col: Any) -> Any:
    """``pandas.to_numeric(col, errors="coerce")`` that also takes integers beyond float range.

    pandas keeps a 400-digit integer cell as a Python int, which ``to_numeric``
    cannot convert (OverflowError); such a cell is a sample out of float range,
    ±Inf, which the readers' NaN/Inf rule then counts and drops.
    """
    import math

    import pandas as pd

    try:
        return pd.to_numeric(col, errors="coerce")
    except (OverflowError, ValueError, TypeError):
        def fix(x: Any) -> Any:
            if isinstance(x, int) and not isinstance(x, bool):
                try:
                    return float(x)
                except OverflowError:
                    return math.inf if x > 0 else -math.inf
            return x

        return pd.to_numeric(col.map(fix), errors="coerce")


def _read_table(path: Path, time_column: str | None, unit_row: bool | None, delimiter: str | None) -> dict[str, Any]:
    """Parse one CSV file into time (int64 ns), columns and units."""
    import pandas as pd

    require_file(path)
    where = str(path)
    with open(path, "r", encoding="utf-8", errors="replace") as f:
        first = f.readline()
        second = f.readline()
    if not first.strip():
        raise ReaderError(f"{where}: no header line")
    sep = delimiter or _delimiter(path, first)
    header = [h.strip() for h in first.rstrip("\r\n").split(sep)]
    # a second header row of units: every cell empty or a known unit, and at least one non-numeric
    cells = [c.strip() for c in second.rstrip("\r\n").split(sep)] if second else []
    if unit_row is None:
        def _num(s: str) -> bool:
            try:
                float(s)
                return True
            except ValueError:
                return False
        unit_row = (len(cells) == len(header) and any(c and not _num(c) for c in cells)
                    and all((not c) or is_known_unit(c.strip("[]()")) for c in cells))
    try:
        # only the spellings of "no cell" are missing; "nan" / "inf" are samples (counted as NaN)
        df = pd.read_csv(path, sep=sep, skiprows=[1] if unit_row else None, skipinitialspace=True,
                         low_memory=False, encoding="utf-8", encoding_errors="replace",
                         keep_default_na=False, na_values=list(MISSING_STRINGS))
    except pd.errors.EmptyDataError:
        raise ReaderError(f"{where}: empty file") from None
    except (pd.errors.ParserError, UnicodeDecodeError, ValueError, OverflowError, MemoryError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ReaderError(f"{where}: not a readable CSV table ({msg})") from None
    except OSError as e:
        raise ReaderError(f"{where}: cannot read ({e.strerror or e})") from None
    if df.shape[1] != len(header):
        header = [str(c) for c in df.columns]
    names, units = [], []
    for i, col in enumerate(header):
        n, u = split_header(col)
        if unit_row and i < len(cells) and cells[i]:
            u = cells[i].strip("[]()")
        names.append(n)
        units.append(u)
    # the time column
    keys = [n.strip().lower().replace(" ", "") for n in names]
    if time_column is not None:
        tn, tu = split_header(time_column)
        cand = [i for i, (n, c) in enumerate(zip(names, header)) if n == tn or c == time_column]
        if not cand:
            raise ReaderError(f"{where}: time_column {time_column!r} not found (columns: {', '.join(header[:12])}"
                              f"{', ...' if len(header) > 12 else ''})")
        ti = cand[0]
    else:
        ti = next((keys.index(k) for k in TIME_NAMES if k in keys), None)
        if ti is None:
            raise ReaderError(f"{where}: no time column (looked for {', '.join(TIME_NAMES[:5])}, ...); "
                              f"give time_column=")
    tcol = df.iloc[:, ti]
    if tcol.dtype.kind not in "iuf":
        tnum = _numeric(tcol)
        bad = int(tnum.isna().sum())
        if bad > 0.5 * len(tnum) or len(tnum) == 0:
            raise ReaderError(f"{where}: time column {header[ti]!r} is not numeric "
                              f"({bad} of {len(tnum)} rows unreadable)")
        tcol = tnum
    tvals = np.asarray(tcol)
    if tvals.size == 0:
        raise ReaderError(f"{where}: no data rows")
    tf = tvals.astype(np.float64)
    fin = tvals[np.isfinite(tf)]
    if fin.size > 1 and np.all(fin == fin[0]):
        raise ReaderError(f"{where}: time column {header[ti]!r} is constant ({fin[0]!r}); it is not a clock")
    tunit, epoch = _time_scale(keys[ti], units[ti], tf, where)
    # the shared rule: invalid stamps dropped with their rows, then sorted and de-duplicated
    t_ns, index = time_base(tvals, NS_PER_UNIT[tunit], f"{where}: time column {header[ti]!r}")
    if index is not None:
        df = df.iloc[index]
    return {"df": df, "ti": ti, "names": names, "units": units, "header": header, "t_ns": t_ns,
            "time_unit": tunit, "epoch": epoch, "sep": sep}


def _columns(tab: dict[str, Any], where: str, prefix: str, t0_ns_stamp: list[int],
             skipped: dict[str, Any], nan_cols: list[str]) -> list[RawChannel]:
    """Numeric columns of one parsed table as raw channels."""
    import pandas as pd

    df, ti, t_ns = tab["df"], tab["ti"], tab["t_ns"]
    out: list[RawChannel] = []
    for i, (name, unit) in enumerate(zip(tab["names"], tab["units"])):
        if i == ti:
            continue
        col = df.iloc[:, i]
        field = name[len("field."):] if prefix and name.startswith("field.") else name
        cname = f"{prefix}/{field}" if prefix else name
        missing = np.asarray(col.isna())
        if col.dtype.kind not in "iufb":
            num = _numeric(col)
            unreadable = np.asarray(num.isna()) & ~missing & ~np.asarray(col.astype(str).str.strip().str.lower()
                                                                         .isin(_NAN_SPELLINGS))
            if bool(missing.all()) or unreadable.any():
                if bool(missing.all()):
                    nan_cols.append(cname)
                    continue
                # text: kept in meta (first value), not a channel
                first = col.dropna()
                skipped[cname] = str(first.iloc[0]) if len(first) else ""
                continue
            col = num
        v = np.asarray(col, dtype=np.float64) if col.dtype.kind != "i" else np.asarray(col)
        meta: dict[str, Any] = {}
        if v.dtype.kind in "iu" and field.endswith("stamp") and v.size and np.abs(v).max() >= EPOCH_NS_MIN:
            # a ROS header stamp (epoch ns): kept exactly as a time, in s from the flight start later
            t0_ns_stamp.append(int(v.min()))
            meta["stamp_epoch_ns"] = True
            out.append(RawChannel(cname, t_ns, v.astype(np.int64), "s", meta))
            continue
        v = v.astype(np.float64)
        t = t_ns
        if missing.any():
            # an empty cell is no sample (a multi-rate table); a NaN / Inf cell is a sample
            # that build_flight counts and drops
            if bool(missing.all()):
                nan_cols.append(cname)
                continue
            have = ~missing
            t, v = t_ns[have], v[have]
            meta["missing_rows"] = int(missing.sum())
        out.append(RawChannel(cname, t, v, unit, meta))
    return out


def _topics(files: Sequence[Path]) -> list[str]:
    """Topic names from the part of the file stems that differs (``a-mavros-imu-data.csv`` -> ``/mavros/imu/data``)."""
    stems = [f.stem for f in files]
    if len(stems) == 1:
        return [""]
    common = os.path.commonprefix(stems)
    # cut back to a separator so that '...failure-mavros-imu' and '...failure-mavctrl' keep 'mav'
    cut = max(common.rfind("-"), common.rfind("_"), common.rfind("."))
    common = common[: cut + 1] if cut >= 0 else ""
    topics = []
    for s in stems:
        rest = s[len(common):] or s
        topics.append("/" + rest.replace("-", "/").strip("/"))
    if len(set(topics)) != len(topics):
        topics = ["/" + s for s in stems]
    return topics


def read_csv(
    path: str | Path | Sequence[str | Path],
    time_column: str | None = None,
    unit_row: bool | None = None,
    delimiter: str | None = None,
) -> FlightData:
    """Read a CSV/TSV flight: one file, a folder of files, or a list of files of one flight.

    Parameters
    ----------
    path : str, Path or sequence
        A file; a folder (all ``*.csv`` / ``*.tsv`` in it); or a list of files.
        Several files make one flight with channels ``<topic>/<field>`` (a leading
        ``field.`` of ``rostopic`` exports is dropped), each on its file's time base.
    time_column : str, optional
        Name of the time column; by default the first of :data:`TIME_NAMES`.
    unit_row : bool, optional
        Whether the second line holds units; detected by default.
    delimiter : str, optional
        Field separator; detected by default (tab for ``.tsv``).

    Returns
    -------
    FlightData
        Numeric columns as channels with the header's units; time in s from the
        earliest sample over all files.  Time units: the header's (``time [ms]``),
        the name's (``%time`` is ns, ``TimeUS`` µs) or by magnitude (epoch
        ns / µs / ms / s); epoch clocks set ``meta["start_time_ns"]``.

    Raises
    ------
    ReaderError
        No time column, unreadable time column, empty file.
    """
    if isinstance(path, (list, tuple)):
        files = [Path(p) for p in path]
        where_path = files[0] if len(files) == 1 else files[0].parent
    else:
        p = Path(path)
        if p.is_dir():
            files = sorted(q for q in p.iterdir() if q.suffix.lower() in (".csv", ".tsv") and q.is_file())
            if not files:
                raise ReaderError(f"{p}: is a directory with no CSV files")
            where_path = p
        else:
            files = [p]
            where_path = p
    for f in files:
        require_file(f)
    topics = _topics(files)
    raw: list[RawChannel] = []
    skipped: dict[str, Any] = {}
    nan_cols: list[str] = []
    stamps: list[int] = []
    epochs = []
    file_meta = []
    for f, topic in zip(files, topics):
        tab = _read_table(f, time_column, unit_row, delimiter)
        epochs.append(tab["epoch"])
        raw.extend(_columns(tab, str(f), topic, stamps, skipped, nan_cols))
        file_meta.append({"path": str(f), "sha256": sha256_file(f), "topic": topic,
                          "time_column": tab["header"][tab["ti"]], "time_unit": tab["time_unit"],
                          "rows": int(tab["t_ns"].size)})
    if len(set(epochs)) > 1:
        warnings.warn(f"{where_path}: some files have epoch clocks and some do not; their times are not aligned",
                      DataQualityWarning, stacklevel=2)
    if skipped:
        warnings.warn(f"{where_path}: {len(skipped)} non-numeric column(s) skipped (kept in meta['csv']['text']): "
                      f"{', '.join(list(skipped)[:6])}{', ...' if len(skipped) > 6 else ''}",
                      DataQualityWarning, stacklevel=2)
    if nan_cols:
        warnings.warn(f"{where_path}: {len(nan_cols)} column(s) hold no numbers (all cells empty), skipped: "
                      f"{', '.join(nan_cols[:6])}{', ...' if len(nan_cols) > 6 else ''}",
                      DataQualityWarning, stacklevel=2)
    if not raw:
        raise ReaderError(f"{where_path}: no numeric data columns besides the time")
    # header-stamp columns hold epoch ns: express them in s from the same t0 as the time base
    t0 = min(int(r.time[0]) for r in raw if r.time.size)
    for r in raw:
        if r.meta.pop("stamp_epoch_ns", False):
            r.values = (r.values - np.int64(t0)).astype(np.float64) * 1e-9
    if len(files) == 1:
        sha = file_meta[0]["sha256"]
    else:
        import hashlib

        sha = hashlib.sha256("".join(m["sha256"] for m in file_meta).encode()).hexdigest()
    extras = {"files": file_meta, "text": skipped, "all_nan": nan_cols}
    opts = {"time_column": time_column, "unit_row": unit_row, "delimiter": delimiter,
            "files": [str(f) for f in files]}
    fid = files[0].stem if len(files) == 1 else os.path.commonprefix([f.stem for f in files]).rstrip("-_.") or where_path.name
    return build_flight(raw, fmt="csv", path=where_path, sha256=sha, time_unit="ns", epoch=all(epochs),
                        extras=extras, options=opts, flight_id=fid)


def write_csv(flight: FlightData, path: Path, delimiter: str = ",") -> Path:
    """Write a flight as one wide CSV table (atomically).

    Parameters
    ----------
    flight : FlightData
        The flight.  Channels on different time bases share the union of their
        times; cells where a channel has no sample are left empty.
    path : Path
        Output file.
    delimiter : str
        Field separator (``","``; ``"\\t"`` for TSV).

    Returns
    -------
    Path
        ``path``.  Header cells are ``name [unit]``; values are written with
        17 significant digits so that they read back bit for bit.
    """
    from .atomic import atomic_write_text

    cols, times = _wide(flight)
    # an empty "[]" keeps a name that ends in brackets from being read as name + unit
    header = ["time [s]"] + [f"{c.name} [{c.unit}]" if (c.unit or c.name.endswith((")", "]"))) else c.name
                             for c in flight]
    if any(delimiter in h for h in header):
        raise ReaderError(f"{path}: a channel name contains the delimiter {delimiter!r}")
    import pandas as pd

    # pandas writes floats with the shortest repr that reads back to the same double
    data = {"time [s]": times}
    for h, col in zip(header[1:], cols):
        data[h] = col
    text = pd.DataFrame(data, columns=header).to_csv(index=False, sep=delimiter, na_rep="", lineterminator="\n")
    return atomic_write_text(Path(path), text)


def _wide(flight: FlightData) -> tuple[list[np.ndarray], np.ndarray]:
    """Columns of a flight on the union of its time bases (NaN where a channel has no sample)."""
    chans = list(flight)
    if not chans:
        return [], np.empty(0)
    t0 = chans[0].time
    if all(c.time is t0 or np.array_equal(c.time, t0) for c in chans):
        return [c.values for c in chans], t0
    # union on an integer-nanosecond grid: 0.1 * k and 0.01 * 10k differ in the last bit
    # and must land in one row, as the readers put times on ns anyway
    keys = [np.round(c.time * 1e9).astype(np.int64) for c in chans]
    grid = np.unique(np.concatenate(keys))
    cols = []
    for c, k in zip(chans, keys):
        col = np.full(grid.size, np.nan)
        col[np.searchsorted(grid, k)] = c.values
        cols.append(col)
    return cols, grid.astype(np.float64) * 1e-9
