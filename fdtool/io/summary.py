"""What is in a log: the library side of ``fdtool info``."""

from __future__ import annotations

import datetime as _dt
import warnings
from pathlib import Path
from typing import Any, Sequence

from ..errors import DataQualityWarning
from ..flight import FlightData

#: canonical channels an identification normally needs (reported as found / missing)
STANDARD_SET = ("p", "q", "r", "ax", "ay", "az", "phi", "theta", "psi", "V", "alpha", "beta", "de", "da", "dr")


def describe(flight: FlightData, aircraft: Any = None, gap_factor: float = 3.0) -> dict[str, Any]:
    """A JSON-ready summary of a flight.

    Parameters
    ----------
    flight : FlightData
        A flight as read.
    aircraft : AircraftConfig, str or Path, optional
        With a config, its channel map is applied: ``canonical_found`` lists the
        canonical channels formed (with their sources) and ``canonical_missing``
        the channels of :data:`STANDARD_SET` that cannot be formed.  Map entries
        whose sources are not in the log are left out with a
        :class:`DataQualityWarning` naming them (and listed under ``map_absent``).
    gap_factor : float
        A gap is an interval longer than this many nominal sample intervals.

    Returns
    -------
    dict
        ``format``, ``path``, ``flight_id``, ``sha256``, ``start_time_ns``,
        ``start_time`` (ISO 8601 UTC or None), ``duration_s``, ``channels`` (list of
        ``name, unit, rate_hz, samples, t_start_s, t_end_s, gaps`` (list of
        ``[start, end]`` s), ``n_gaps``), and with an aircraft ``canonical_found``,
        ``canonical_missing``, ``map_absent``.
    """
    meta = flight.meta
    t0 = meta.get("start_time_ns")
    start_iso = None
    if t0 is not None:
        start_iso = _dt.datetime.fromtimestamp(t0 / 1e9, tz=_dt.timezone.utc).isoformat(timespec="milliseconds")
    chans = []
    for c in flight:
        g = c.gaps(gap_factor)
        chans.append({
            "name": c.name, "unit": c.unit, "rate_hz": round(c.rate_hz, 6), "samples": c.samples,
            "t_start_s": float(c.time[0]) if c.samples else None,
            "t_end_s": float(c.time[-1]) if c.samples else None,
            "gaps": [[round(a, 6), round(b, 6)] for a, b in g], "n_gaps": len(g),
        })
    out: dict[str, Any] = {
        "format": meta.get("format"), "path": meta.get("path"), "flight_id": flight.flight_id,
        "sha256": meta.get("sha256"), "start_time_ns": t0, "start_time": start_iso,
        "duration_s": float(flight.duration), "n_channels": len(flight), "channels": chans,
    }
    if aircraft is not None:
        out.update(_canonical(flight, aircraft))
    return out


def _canonical(flight: FlightData, aircraft: Any) -> dict[str, Any]:
    from ..aircraft import load_aircraft
    from ..channels import ChannelMap, apply_mapping

    ac = load_aircraft(aircraft)
    cmap = ac.channels or ChannelMap()
    usable, absent = {}, []
    for name, spec in cmap.specs.items():
        cands = (spec.source,) + tuple(spec.fallback)
        if any(all(s in flight for s in cand) for cand in cands) or spec.optional:
            usable[name] = spec
        else:
            absent.append({"channel": name, "missing_sources": [s for s in spec.source if s not in flight]})
    if absent:
        where = flight.meta.get("path", flight.flight_id)
        warnings.warn(
            f"{where}: the channel map names channels not in the log: "
            + "; ".join(f"{a['channel']} <- {', '.join(a['missing_sources'])}" for a in absent),
            DataQualityWarning, stacklevel=3)
    mapped = apply_mapping(flight, ChannelMap(usable), derive=True)
    found = {c.name: {"source": c.source, "source_unit": c.source_unit, "unit": c.unit,
                      "rate_hz": round(c.rate_hz, 6), "samples": c.samples} for c in mapped}
    return {
        "aircraft": ac.name,
        "canonical_found": found,
        "canonical_missing": [n for n in STANDARD_SET if n not in found],
        "map_absent": absent,
    }


def info(paths: str | Path | Sequence[str | Path], aircraft: Any = None, format: str | None = None,  # noqa: A002
         **options: Any) -> dict[str, Any]:
    """Read a log (or the files of one multi-file flight) and describe it.

    Parameters
    ----------
    paths : str, Path or sequence
        One log, or several files of one flight (CSV topics).
    aircraft : AircraftConfig, str or Path, optional
        Config whose channel map is checked against the log.
    format : str, optional
        Reader format (see :func:`fdtool.io.read`).
    **options
        Reader options.

    Returns
    -------
    dict
        See :func:`describe`.
    """
    from . import read

    if isinstance(paths, (list, tuple)) and len(paths) == 1:
        paths = paths[0]
    flight = read(paths, format=format, **options)
    return describe(flight, aircraft)


def format_text(d: dict[str, Any]) -> str:
    """A human-readable table of :func:`describe`'s result."""
    lines = [
        f"file:       {d['path']}",
        f"format:     {d['format']}",
        f"flight id:  {d['flight_id']}",
        f"start time: {d['start_time'] or 'unknown (clock is not an epoch)'}",
        f"duration:   {d['duration_s']:.3f} s",
        f"channels:   {d['n_channels']}",
        "",
    ]
    w = max([len(c["name"]) for c in d["channels"]] + [7])
    uw = max([len(c["unit"]) for c in d["channels"]] + [4])
    lines.append(f"{'channel':<{w}}  {'unit':<{uw}}  {'samples':>8}  {'rate Hz':>9}  gaps")
    for c in d["channels"]:
        gap = ""
        if c["n_gaps"]:
            longest = max(c["gaps"], key=lambda g: g[1] - g[0])
            gap = f"{c['n_gaps']} (longest {longest[1] - longest[0]:.3g} s at {longest[0]:.2f} s)"
        lines.append(f"{c['name']:<{w}}  {c['unit']:<{uw}}  {c['samples']:>8}  {c['rate_hz']:>9.3f}  {gap}")
    if "canonical_found" in d:
        lines.append("")
        lines.append(f"aircraft {d['aircraft']!r}: canonical channels found:")
        for n, f in d["canonical_found"].items():
            lines.append(f"  {n:<8} <- {f['source']} [{f['source_unit']}]  {f['rate_hz']:.3g} Hz")
        miss = d["canonical_missing"]
        lines.append(f"missing from the standard set: {', '.join(miss) if miss else 'none'}")
    return "\n".join(lines)
