"""Outputs of an analysed flight: tables, figures, ``report.html``, ``outcome.json``.

This package is the one writer of every output file, whichever command asked for it
(``fdtool maneuvers``, ``compat``, ``estimate`` or ``identify``): a stage's files have
the same name and columns from each.  :func:`write_flight_outputs` writes the files
of every stage the run went through into one folder (the pipeline hands it a
temporary folder that is moved into place afterwards)::

    maneuvers    maneuvers.csv  maneuvers.json                 figures/timeline.png
    compat     + compat.json  compat.csv                       figures/compat_*.png
    estimate   + derivatives.csv  derivatives.json  derivatives.md   figures/estimates_*, fit_*, history_*
    report     + report.html

and ``outcome.json`` (:func:`write_outcome`) last; the pipeline writes it again once the
outcome is final (the report's own timing and warnings folded in).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..atomic import atomic_write_bytes, atomic_write_text
from .tables import (
    compat_csv,
    compat_dict,
    derivatives_csv,
    derivatives_frame,
    derivatives_json,
    derivatives_markdown,
    dumps_json,
    maneuvers_csv,
    maneuvers_frame,
    maneuvers_json,
    recipe_names,
)

#: stages of a run, in order; a run that stops after one writes the files of it and of those before
STAGE_ORDER = ("maneuvers", "compat", "estimate", "report")

#: files each stage adds (figures aside)
STAGE_FILES: dict[str, tuple[str, ...]] = {
    "maneuvers": ("maneuvers.csv", "maneuvers.json"),
    "compat": ("compat.json", "compat.csv"),
    "estimate": ("derivatives.csv", "derivatives.json", "derivatives.md"),
    "report": ("report.html",),
}

#: every file of a whole identification (``fdtool identify``), ``outcome.json`` included
FLIGHT_FILES = tuple(f for s in STAGE_ORDER for f in STAGE_FILES[s]) + ("outcome.json",)


def stage_files(last_stage: str) -> tuple[str, ...]:
    """The files (figures aside, ``outcome.json`` included) of a run that stops after ``last_stage``."""
    i = STAGE_ORDER.index(last_stage)
    return tuple(f for s in STAGE_ORDER[:i + 1] for f in STAGE_FILES[s]) + ("outcome.json",)


@dataclass(frozen=True)
class ReportWritten:
    """What :func:`write_flight_outputs` did.

    Attributes
    ----------
    files : tuple of Path
        The files written.
    warnings : tuple of str
        Problems of the report itself (a figure that could not be drawn); they do not
        fail the flight.
    seconds : float
        Wall time of the writing, s.
    """

    files: tuple[Path, ...]
    warnings: tuple[str, ...]
    seconds: float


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


def write_flight_outputs(outcome: Any, folder: str | Path, settings: Any, aircraft: Any,
                         truth: Mapping[str, Any] | None = None, jobs: Any = None) -> ReportWritten:
    """Write the outputs of a successful flight's stages into ``folder``, ``outcome.json`` last.

    The outcome is read, never changed; the report's own problems come back in the
    returned :class:`ReportWritten` for the caller to fold into the final outcome.

    Parameters
    ----------
    outcome : FlightOutcome
        With ``segments``, ``compat``, ``results``, ``flight`` and ``last_stage`` (which
        stages' files to write, :data:`STAGE_FILES`).
    folder : path
        Destination (created).
    settings : Settings
        Analysis settings (``report.figures``, ``report.html``, ``report.dpi``).
    aircraft : AircraftConfig
    truth : mapping, optional
        Simulator truth, shown beside the estimates.
    jobs : FlightJobs, optional
        The flight's figures and estimate histories started during the analysis
        (:class:`fdtool.report.schedule.FlightJobs`); without them everything is drawn now.

    Returns
    -------
    ReportWritten
    """
    from .figures import start_figures
    from .schedule import history_job

    t0 = time.perf_counter()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rep = settings.report
    if jobs is not None:
        history, early, ready = jobs.history, jobs.early, jobs.histories_ready
    else:
        def history(result: Any) -> Any:
            hist, err = history_job(outcome.flight, aircraft, settings, result)
            if err is not None:
                raise err
            return hist
        early, ready = None, None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # figures=false also leaves them out of the HTML (a quick report for batches of many flights);
        # they are drawn in the background while the tables are written
        started = (start_figures(outcome, truth=truth, dpi=rep.dpi, history=history, early=early,
                                 chord_m=getattr(aircraft, "chord_m", None), histories_ready=ready)
                   if rep.figures else None)
        try:
            files = _write_all(outcome, folder, settings, aircraft, truth, started)
        except BaseException:
            if started is not None:
                started.cancel()
            raise
    return ReportWritten(tuple(files), tuple(f"report: {w.message}" for w in caught), time.perf_counter() - t0)


def _write_all(outcome: Any, folder: Path, settings: Any, aircraft: Any, truth: Mapping[str, Any] | None,
               started: Any) -> list[Path]:
    from .html import figures_by_section, flight_report_context, render_flight_report

    rep = settings.report
    prov = provenance(outcome)
    names = set(stage_files(outcome.last_stage))
    texts = {
        "maneuvers.csv": lambda: maneuvers_csv(outcome.segments),
        "maneuvers.json": lambda: maneuvers_json(outcome.segments, outcome.flight, outcome.flight_id, prov,
                                                 settings),
        "compat.json": lambda: dumps_json({**compat_dict(outcome.compat), "provenance": prov}),
        "compat.csv": lambda: compat_csv(outcome.compat),
        "derivatives.csv": lambda: derivatives_csv(outcome.results, recipe_names(aircraft)),
        "derivatives.json": lambda: derivatives_json(outcome.results, outcome.flight_id, prov, recipe_names(aircraft)),
        "derivatives.md": lambda: derivatives_markdown(outcome.results, f"Derivatives of flight {outcome.flight_id}"),
    }
    written = [atomic_write_text(folder / name, make()) for name, make in texts.items() if name in names]
    html = rep.html and "report.html" in names
    # the report's tables and text while the figures are still being drawn
    ctx = flight_report_context(outcome, settings, aircraft, [], truth) if html else None
    figs = started.get() if started is not None else []
    for f in figs:
        written.append(atomic_write_bytes(folder / "figures" / f.name, f.png))
    if ctx is not None:
        ctx["figures"] = figures_by_section(figs)
        written.append(atomic_write_text(folder / "report.html", render_flight_report(ctx)))
    written.append(write_outcome(outcome, folder))
    return written


__all__ = ["FLIGHT_FILES", "STAGE_FILES", "STAGE_ORDER", "ReportWritten", "compat_csv", "compat_dict",
           "derivatives_csv", "derivatives_frame", "derivatives_json", "derivatives_markdown", "dumps_json",
           "maneuvers_csv", "maneuvers_frame", "maneuvers_json", "provenance", "stage_files",
           "write_flight_outputs", "write_outcome"]
