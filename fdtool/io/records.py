"""Several files analysed together, each its own record (FVSysID's ``attas_regLS`` on three maneuvers).

A legacy analysis often fits one model to maneuvers kept in separate files (``fAttasElv1.mat``,
``fAttasAil1.mat``, ``fAttasRud1.mat``).  :func:`read_records` reads each file and lays the
records end to end on one time axis, record ``k + 1`` starting one sample interval after the
end of record ``k``, so that a flight of equally sampled records stays on one uniform grid.
``meta["records"]`` says where each record lies and where it came from; an analysis treats
every record as its own segment (nothing is fitted across a record boundary).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..errors import ReaderError
from ..flight import Channel, FlightData, ProcessingStep


def _record_step(fl: FlightData) -> float:
    """Sample interval (s) of a record: the median step of its densest channel."""
    steps = [float(np.median(np.diff(c.time))) for c in fl if c.time.size > 1]
    if not steps:
        raise ReaderError(f"{fl.meta.get('path', fl.flight_id)}: a record needs channels of at least 2 samples")
    return min(steps)


def read_records(paths: Sequence[str | Path], format: str | None = None, **options: Any) -> FlightData:  # noqa: A002
    """Read several files as the records of one analysis.

    Parameters
    ----------
    paths : sequence of str or Path
        The files, in the order the records are laid out (at least one).
    format : str, optional
        Format of every file (by default each file's own, as :func:`fdtool.read` decides).
    **options
        Reader options, the same for every file (``layout=``, ``time_column=``...).

    Returns
    -------
    FlightData
        The channels every record has, each record shifted to start one sample interval
        after the previous one ends.  ``meta["records"]`` holds per record ``index``,
        ``path``, ``sha256``, ``t_start``, ``t_end`` (s, on the combined axis) and
        ``source_t0`` (s, the record's first time in its own clock, when the reader knew it);
        ``meta["sha256"]`` is the digest of the records' digests.

    Raises
    ------
    ReaderError
        No paths, an unreadable file, or records without a channel in common.
    """
    from . import read

    files = [Path(p) for p in paths]
    if not files:
        raise ReaderError("read_records: no files given")
    flights = [read(f, format=format, **options) for f in files]
    common = [n for n in flights[0].names if all(n in fl for fl in flights[1:])]
    if not common:
        raise ReaderError(f"{files[0]}: the records share no channel "
                          f"({', '.join(str(f) for f in files)})")
    dropped = sorted({n for fl in flights for n in fl.names} - set(common))
    offset = 0.0
    pieces: dict[str, list[Channel]] = {n: [] for n in common}
    records = []
    for k, (f, fl) in enumerate(zip(files, flights)):
        step = _record_step(fl)
        if k:
            # one sample interval between records (rounded to the ns clock of the readers, so that
            # the shifts of many records do not accumulate float error)
            offset = round(offset + step, 9)
        t0, t1 = float(fl.t_start), float(fl.t_end)
        for n in common:
            pieces[n].append(fl[n])
        fmt_meta = fl.meta.get(fl.meta.get("format", ""))
        clock = fmt_meta.get("clock_t0_ns") if isinstance(fmt_meta, dict) else None
        records.append({"index": k + 1, "path": str(f), "sha256": fl.meta.get("sha256", ""),
                        "flight_id": fl.flight_id, "t_start": offset + t0, "t_end": offset + t1,
                        "shift_s": offset,
                        "source_t0": None if clock is None else float(clock) * 1e-9})
        offset += t1
    chans = []
    for n in common:
        parts = pieces[n]
        t = np.concatenate([c.time + r["shift_s"] for c, r in zip(parts, records)])
        v = np.concatenate([c.values for c in parts])
        c0 = parts[0]
        units = {c.unit for c in parts}
        if len(units) > 1:
            raise ReaderError(f"{files[0]}: channel {n!r} has different units in the records ({', '.join(sorted(units))})")
        chans.append(Channel(n, t, v, c0.unit, source=c0.source, source_unit=c0.source_unit, meta=dict(c0.meta)))
    sha = hashlib.sha256("".join(r["sha256"] for r in records).encode()).hexdigest()
    stems = [fl.flight_id for fl in flights]
    fid = "+".join(stems) if len(stems) == 1 or len("+".join(stems)) <= 80 else f"{stems[0]}+{len(stems) - 1}more"
    first = flights[0].meta
    meta = {k: v for k, v in first.items() if k not in ("path", "sha256", "flight_id", "records")}
    meta.update({"path": str(files[0]), "sha256": sha, "flight_id": fid, "records": records,
                 "dropped_channels": dropped})
    step = ProcessingStep("read_records", {"files": [str(f) for f in files], "format": format,
                                           "options": {k: str(v) for k, v in options.items()},
                                           "dropped_channels": dropped})
    return FlightData(chans, meta, flights[0].history + (step,))


def record_ranges(flight: FlightData) -> list[tuple[float, float]]:
    """``(t_start, t_end)`` (s) of each record of a :func:`read_records` flight; ``[]`` otherwise."""
    return [(float(r["t_start"]), float(r["t_end"])) for r in flight.meta.get("records", ())]


__all__ = ["read_records", "record_ranges"]
