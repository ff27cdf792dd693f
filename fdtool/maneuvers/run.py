"""``fdtool maneuvers`` as a library call: read, map, resample, detect, write the tables and the figure."""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

from ..errors import FdtoolError, MappingError, OutputExistsError
from ..flight import FlightData
from ..settings import ResampleSettings, Settings
from ..version import __version__
from .segment import Segment

#: columns of maneuvers.csv (the JSON holds every field and the evidence)
CSV_COLUMNS = ("t_start", "t_end", "axis", "kind", "rating", "controls", "snr", "max_corr",
               "dominant_freq_hz", "condition_number", "band_fraction")

OUTPUT_FILES = ("maneuvers.csv", "maneuvers.json", "timeline.png")


@dataclass(frozen=True)
class ManeuverRun:
    """What ``fdtool maneuvers`` produced.

    Attributes
    ----------
    flight : FlightData
        The uniform canonical flight that was scanned.
    segments : list of Segment
    files : dict of str to Path
        Output name → path written.
    """

    flight: FlightData
    segments: list[Segment]
    files: dict[str, Path] = field(default_factory=dict)


def analysis_rate(flight: FlightData, rs: ResampleSettings) -> float:
    """Analysis rate, Hz: ``rs.rate_hz``, or the fastest channel's rate capped at ``rs.max_rate_hz``."""
    if rs.rate_hz and rs.rate_hz > 0:
        return float(rs.rate_hz)
    rates = [c.rate_hz for c in flight if c.samples >= 2]
    if not rates:
        raise MappingError(f"flight {flight.flight_id!r}: no channel with two or more samples")
    return float(min(max(rates), rs.max_rate_hz))


def prepare_flight(raw: FlightData, aircraft: Any, rs: ResampleSettings | None = None) -> FlightData:
    """Canonical SI channels on one uniform time base (``apply_mapping`` then ``resample``).

    Raises
    ------
    MappingError
        When no control channel (``de``, ``da``, ``dr``) results: nothing could be detected.
    """
    from ..channels import apply_mapping

    rs = rs or ResampleSettings()
    mapped = apply_mapping(raw, aircraft)
    if not any(c in mapped for c in ("de", "da", "dr")):
        raise MappingError(f"flight {raw.flight_id!r}: no control channel (de, da or dr) after mapping; "
                           "map one under [channels] in the aircraft config")
    names = [c.name for c in mapped if c.samples >= 2]
    if mapped.is_uniform:
        return mapped
    return mapped.resample(analysis_rate(mapped.select(names), rs), names=names, method=rs.method,
                           band_hz=rs.band_hz)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.6g}"
    return str(v)


def segments_csv(segments: Sequence[Segment]) -> str:
    """maneuvers.csv: one row per segment, :data:`CSV_COLUMNS` (times s, frequency Hz)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for s in segments:
        row = {"controls": " ".join(s.controls), "band_fraction": float(s.evidence.get("band_fraction", math.nan))}
        w.writerow([_fmt(row[c]) if c in row else _fmt(getattr(s, c)) for c in CSV_COLUMNS])
    return buf.getvalue()


def segments_json(segments: Sequence[Segment], flight: FlightData, settings: Settings,
                  source: dict[str, Any] | None = None) -> str:
    """maneuvers.json: provenance and every segment's :meth:`Segment.to_dict`."""
    doc = {
        "fdtool_version": __version__,
        "settings_hash": settings.hash(),
        "settings": settings.to_dict()["maneuvers"],
        "flight_id": flight.flight_id,
        "source": source or {},
        "rate_hz": 1.0 / flight.dt if flight.dt > 0 else None,
        "t_start": flight.t_start,
        "t_end": flight.t_end,
        "history": [h.to_dict() for h in flight.history],
        "segments": [s.to_dict() for s in segments],
    }
    return json.dumps(doc, indent=2, allow_nan=False, default=str) + "\n"


def write_maneuvers(segments: Sequence[Segment], flight: FlightData, out_dir: str | Path, settings: Settings,
                    overwrite: bool = False, source: dict[str, Any] | None = None,
                    figure: bool = True) -> dict[str, Path]:
    """Write maneuvers.csv, maneuvers.json and timeline.png into ``out_dir``, each atomically.

    Raises
    ------
    OutputExistsError
        Before writing anything, when one of the files exists and ``overwrite`` is False.
    """
    from ..io.atomic import atomic_path, atomic_write_text

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise FdtoolError(f"--out {out} is a file, not a directory")
    names = OUTPUT_FILES if figure else OUTPUT_FILES[:2]
    clash = [n for n in names if (out / n).exists()]
    if clash and not overwrite:
        raise OutputExistsError(f"{out / clash[0]} exists; use --overwrite to replace it")
    files = {
        "maneuvers.csv": atomic_write_text(out / "maneuvers.csv", segments_csv(segments)),
        "maneuvers.json": atomic_write_text(out / "maneuvers.json", segments_json(segments, flight, settings, source)),
    }
    if figure:
        from ..plotting.maneuvers import plot_maneuvers

        fig = plot_maneuvers(segments, flight)
        try:
            with atomic_path(out / "timeline.png") as tmp:
                fig.savefig(tmp, dpi=settings.report.dpi, format="png")
        finally:
            import matplotlib.pyplot as plt

            plt.close(fig)
        files["timeline.png"] = out / "timeline.png"
    return files


def run_maneuvers(log: str | Path, aircraft: Any, settings: Settings | None = None, out_dir: str | Path | None = None,
                  overwrite: bool = False, segments: Sequence[tuple[float, float]] = ()) -> ManeuverRun:
    """Read a log, find and rate its maneuvers, and write the outputs.

    Parameters
    ----------
    log : str or Path
        Flight log (any format :func:`fdtool.read` knows).
    aircraft : str, Path or AircraftConfig
        Aircraft config (channel map, geometry).
    settings : Settings, optional
        Analysis settings; ``settings.maneuvers.segments`` (or ``segments``)
        replace detection.
    out_dir : str or Path, optional
        Where to write maneuvers.csv, maneuvers.json and timeline.png; nothing is
        written when None.
    overwrite : bool
        Replace existing output files.
    segments : sequence of (float, float)
        Manual segments, s from the flight start (``--segment``); override the settings'.

    Returns
    -------
    ManeuverRun
    """
    import dataclasses

    from .. import read
    from ..aircraft import load_aircraft
    from ..io import sha256_file
    from .detect import detect_maneuvers

    settings = settings or Settings()
    if segments:
        settings = settings.replace(maneuvers=dataclasses.replace(settings.maneuvers, segments=tuple(segments)))
    ac = load_aircraft(aircraft)
    if out_dir is not None and not overwrite:
        clash = [n for n in OUTPUT_FILES if (Path(out_dir) / n).exists()]
        if clash:  # fail before the work, not after
            raise OutputExistsError(f"{Path(out_dir) / clash[0]} exists; use --overwrite to replace it")
    path = Path(log)
    raw = read(path)
    flight = prepare_flight(raw, ac, settings.resample)
    segs = detect_maneuvers(flight, ac, settings.maneuvers)
    files: dict[str, Path] = {}
    if out_dir is not None:
        source = {"path": str(path), "sha256": sha256_file(path), "aircraft": ac.name}
        files = write_maneuvers(segs, flight, out_dir, settings, overwrite=overwrite, source=source,
                                figure=settings.report.figures)
    return ManeuverRun(flight, segs, files)
