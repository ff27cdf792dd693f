"""Outputs of an identified flight: tables, figures, ``report.html``, ``outcome.json``.

:func:`write_flight_outputs` writes everything into one folder (the pipeline hands
it a temporary folder that is moved into place afterwards)::

    derivatives.csv  derivatives.json  derivatives.md  maneuvers.csv  compat.json
    outcome.json  figures/*.png  report.html
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Callable, Mapping

from ..io.atomic import atomic_write_bytes, atomic_write_text
from .tables import (
    derivatives_csv,
    derivatives_frame,
    derivatives_json,
    derivatives_markdown,
    dumps_json,
    maneuvers_csv,
    maneuvers_frame,
)

FLIGHT_FILES = ("derivatives.csv", "derivatives.json", "derivatives.md", "maneuvers.csv", "compat.json",
                "outcome.json", "report.html")


def provenance(outcome: Any) -> dict[str, Any]:
    """The provenance block written into the tables."""
    return {
        "fdtool_version": outcome.fdtool_version,
        "settings_hash": outcome.settings_hash,
        "input_sha256": outcome.input_sha256,
        "aircraft": outcome.aircraft,
        "aircraft_sha256": outcome.aircraft_sha256,
    }


def write_outcome(outcome: Any, folder: str | Path) -> Path:
    """Write ``folder/outcome.json``."""
    return atomic_write_text(Path(folder) / "outcome.json", dumps_json(outcome.to_dict()))


def compat_dict(compat: Any) -> dict[str, Any]:
    """JSON content of ``compat.json`` (``{"enabled": false}`` when the stage did not run)."""
    if compat is None:
        return {"enabled": False}
    d = compat.to_dict() if hasattr(compat, "to_dict") else {"result": str(compat)}
    return {"enabled": True, **d}


def write_flight_outputs(outcome: Any, folder: str | Path, settings: Any, aircraft: Any,
                         truth: Mapping[str, Any] | None = None, report_started: float | None = None,
                         history: Callable[[Any], Any] | None = None, early: Any = None,
                         histories_ready: Callable[[], None] | None = None) -> list[Path]:
    """Write all outputs of a successful flight into ``folder``.

    Parameters
    ----------
    outcome : FlightOutcome
        With ``results``, ``segments``, ``compat``, ``flight``.
    folder : path
        Destination (created).
    settings : Settings
        Analysis settings (``report.figures``, ``report.html``, ``report.dpi``).
    aircraft : AircraftConfig
    truth : mapping, optional
        Simulator truth, shown beside the estimates.
    report_started : float, optional
        ``time.perf_counter()`` when reporting began (for the timing in outcome.json).
    history : callable, optional
        ``history(result)`` -> estimate history of a frequency-domain result, for the
        history figures (computed in the figure jobs); results that carry one in
        ``extra["history"]`` use it.
    early : StartedFigures, optional
        The flight's own figures, started earlier (:func:`fdtool.report.figures.start_flight_figures`).
    histories_ready : callable, optional
        Waits until ``history`` answers at once; the history figures start after it, the
        others at once (:func:`fdtool.report.figures.start_figures`).

    Returns
    -------
    list of Path
        The files written.
    """
    from .figures import start_figures

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rep = settings.report
    # figures=false also leaves them out of the HTML (a quick report for batches of many flights);
    # they are drawn in the background while the tables are written
    started = (start_figures(outcome, truth=truth, dpi=rep.dpi, history=history, early=early,
                             chord_m=getattr(aircraft, "chord_m", None), histories_ready=histories_ready)
               if rep.figures else None)
    try:
        return _write_all(outcome, folder, settings, aircraft, truth, report_started, started)
    except BaseException:
        if started is not None:
            started.cancel()
        raise


def _write_all(outcome: Any, folder: Path, settings: Any, aircraft: Any, truth: Mapping[str, Any] | None,
               report_started: float | None, started: Any) -> list[Path]:
    from .html import figures_by_section, flight_report_context, render_flight_report

    rep = settings.report
    prov = provenance(outcome)
    written = [
        atomic_write_text(folder / "derivatives.csv", derivatives_csv(outcome.results)),
        atomic_write_text(folder / "derivatives.json", derivatives_json(outcome.results, outcome.flight_id, prov)),
        atomic_write_text(folder / "derivatives.md",
                          derivatives_markdown(outcome.results, f"Derivatives of flight {outcome.flight_id}")),
        atomic_write_text(folder / "maneuvers.csv", maneuvers_csv(outcome.segments)),
        atomic_write_text(folder / "compat.json", dumps_json(compat_dict(outcome.compat))),
    ]
    # the report's tables and text while the figures are still being drawn
    ctx = flight_report_context(outcome, settings, aircraft, [], truth) if rep.html else None
    figs = started.get() if started is not None else []
    if rep.figures:
        for f in figs:
            written.append(atomic_write_bytes(folder / "figures" / f.name, f.png))
    if ctx is not None:
        ctx["figures"] = figures_by_section(figs)
        written.append(atomic_write_text(folder / "report.html", render_flight_report(ctx)))
    if report_started is not None:
        outcome.timings["report"] = time.perf_counter() - report_started
    written.append(write_outcome(outcome, folder))
    return written


__all__ = ["FLIGHT_FILES", "compat_dict", "derivatives_csv", "derivatives_frame", "derivatives_json",
           "derivatives_markdown", "dumps_json", "maneuvers_csv", "maneuvers_frame", "provenance",
           "write_flight_outputs", "write_outcome"]
