"""Parquet reader and writer (wide tables).

Units come from each field's metadata (key ``unit``), else from a
``name [unit]`` column name.  The writer stores units in field metadata and the
flight's ``meta`` (JSON) in the schema metadata under ``fdtool``; nulls mean
"no sample", so flights with several time bases are stored on the union of
their times and read back per channel.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ReaderError
from ..flight import FlightData
from ._common import RawChannel, build_flight, require_file, sha256_file, time_base
from .csv import NS_PER_UNIT, TIME_NAMES, _NAME_UNIT, _time_scale, _wide, split_header


def read_parquet(path: str | Path, time_column: str | None = None) -> FlightData:
    """Read a wide Parquet table.

    Parameters
    ----------
    path : str or Path
        The file.
    time_column : str, optional
        Name of the time column (default: the first of the CSV reader's time names).

    Returns
    -------
    FlightData
        Numeric columns as channels, nulls dropped per column; ``meta["parquet"]``
        holds the schema metadata written by fdtool (``fdtool_meta``) when present.

    Raises
    ------
    ReaderError
        Not a Parquet file, no time column.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    p = require_file(Path(path))
    where = str(p)
    try:
        table = pq.read_table(p)
    except (pa.ArrowException, OSError, ValueError, MemoryError) as e:
        # ArrowInvalid / ArrowNotImplementedError / thrift errors (OSError) of a corrupt file
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ReaderError(f"{where}: not a readable Parquet file ({msg})") from None
    schema = table.schema
    stored: dict[str, Any] = {}
    if schema.metadata and b"fdtool" in schema.metadata:
        try:
            stored = json.loads(schema.metadata[b"fdtool"])
        except (ValueError, UnicodeDecodeError):
            stored = {}
        if not isinstance(stored, dict):
            stored = {}
    names, units = [], []
    try:
        for fld in schema:
            n, u = split_header(fld.name)
            md = fld.metadata or {}
            if b"unit" in md:
                u = md[b"unit"].decode("utf-8", "replace")
            names.append(n)
            units.append(u)
    except UnicodeDecodeError:  # pyarrow decodes field names as UTF-8 when asked for them
        raise ReaderError(f"{where}: corrupt Parquet schema (a column name is not UTF-8)") from None
    keys = [n.strip().lower().replace(" ", "") for n in names]
    if time_column is not None:
        tn = split_header(time_column)[0]
        if tn not in names:
            raise ReaderError(f"{where}: time_column {time_column!r} not found")
        ti = names.index(tn)
    else:
        ti = next((keys.index(k) for k in TIME_NAMES if k in keys), None)
        if ti is None:
            raise ReaderError(f"{where}: no time column (looked for {', '.join(TIME_NAMES[:5])}, ...); give time_column=")
    tcol = table.column(ti)
    if not (pa.types.is_integer(tcol.type) or pa.types.is_floating(tcol.type) or pa.types.is_timestamp(tcol.type)):
        raise ReaderError(f"{where}: time column {schema[ti].name!r} is not numeric ({tcol.type})")
    where_t = f"{where}: time column {schema[ti].name!r}"
    # nulls are missing stamps: filled with 0 for the conversion and marked invalid, so that
    # an int64 epoch-ns column keeps its exact values (to_numpy would make it float64)
    tnull = np.asarray(tcol.is_null().to_numpy(zero_copy_only=False), dtype=bool)
    if pa.types.is_timestamp(tcol.type):
        tv = tcol.cast(pa.int64()).fill_null(0).to_numpy(zero_copy_only=False)
        tunit, epoch = tcol.type.unit, True
    else:
        tv = tcol.fill_null(0).to_numpy(zero_copy_only=False)
        tf = tv.astype(np.float64)
        tunit, epoch = _time_scale(keys[ti], units[ti] or _NAME_UNIT.get(keys[ti], ""),
                                   tf[~tnull] if tnull.any() else tf, where)
    t_ns, order = time_base(tv, NS_PER_UNIT[tunit], where_t, missing=tnull if tnull.any() else None)
    raw: list[RawChannel] = []
    skipped = []
    for i, (n, u) in enumerate(zip(names, units)):
        if i == ti:
            continue
        col = table.column(i)
        if not (pa.types.is_integer(col.type) or pa.types.is_floating(col.type) or pa.types.is_boolean(col.type)):
            skipped.append(n)
            continue
        # safe=False: an int64 epoch-ns column is not exactly a float64, and need not be
        v = col.cast(pa.float64(), safe=False).to_numpy(zero_copy_only=False)
        t = t_ns
        if order is not None:
            v = v[order]
        null = col.null_count > 0
        if null:
            # a null is no sample (how fdtool stores several time bases in one table); a NaN
            # value is a sample that build_flight counts and drops
            have = ~np.asarray(col.is_null().to_numpy(zero_copy_only=False), dtype=bool)
            if order is not None:
                have = have[order]
            if not have.any():
                continue
            v, t = v[have], t[have]
        raw.append(RawChannel(n, t, v, u, {}))
    if skipped:
        import warnings

        from ..errors import DataQualityWarning

        warnings.warn(f"{where}: {len(skipped)} non-numeric column(s) skipped: {', '.join(skipped[:6])}",
                      DataQualityWarning, stacklevel=2)
    start = stored.get("start_time_ns") if not epoch else None
    if not isinstance(start, int) or isinstance(start, bool):
        start = None
    return build_flight(raw, fmt="parquet", path=p, sha256=sha256_file(p), time_unit="ns", epoch=epoch,
                        extras={"fdtool_meta": stored, "skipped": skipped, "time_column": schema[ti].name},
                        options={"time_column": time_column}, start_time_ns=start)


def write_parquet(flight: FlightData, path: Path, compression: str = "zstd") -> Path:
    """Write a flight as a wide Parquet table (atomically).

    Parameters
    ----------
    flight : FlightData
        The flight; channels on different time bases are stored on the union of
        their times with nulls where a channel has no sample.
    path : Path
        Output file.
    compression : str
        Parquet codec (``"zstd"``, ``"snappy"``, ``"none"``).

    Returns
    -------
    Path
        ``path``.  Column ``time`` (unit ``s``) and one float64 column per
        channel, its unit in the field metadata; ``meta`` in the schema metadata.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    from .atomic import atomic_path

    cols, times = _wide(flight)
    fields = [pa.field("time", pa.float64(), nullable=False, metadata={"unit": "s"})]
    arrays = [pa.array(times, type=pa.float64())]
    for c, col in zip(flight, cols):
        md = {"unit": c.unit}
        if c.source and c.source != c.name:
            md["source"] = c.source
        if c.source_unit and c.source_unit != c.unit:
            md["source_unit"] = c.source_unit
        fields.append(pa.field(c.name, pa.float64(), metadata=md))
        arrays.append(pa.array(col, type=pa.float64(), from_pandas=True))  # NaN -> null: no sample
    meta = {k: v for k, v in flight.meta.items() if isinstance(v, (str, int, float, bool)) or v is None}
    meta["history"] = [s.to_dict() for s in flight.history]
    schema = pa.schema(fields, metadata={"fdtool": json.dumps(meta, default=str)})
    table = pa.Table.from_arrays(arrays, schema=schema)
    with atomic_path(Path(path)) as tmp:
        pq.write_table(table, tmp, compression=None if compression == "none" else compression)
    return Path(path)
