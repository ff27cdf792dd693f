"""The report's background work for one flight, behind one small interface: :class:`FlightJobs`.

A flight's report needs two kinds of work that do not wait for the whole analysis:

* the flight's own figures (time histories, data compatibility), which need no
  estimate: they start in a forked worker as soon as the flight is corrected and its
  maneuvers found, and are drawn on the other core while this one estimates;
* the recursive estimate history of every frequency-domain result
  (:func:`fdtool.estimation.history.estimate_history`), which starts in a second
  forked worker as soon as that result is fitted (``estimate(..., on_result=jobs.fitted)``),
  while the next models are fitted.

The pipeline only starts the jobs, hands ``fitted`` to the estimator and gives the
jobs to :func:`fdtool.report.write_flight_outputs`, which collects them; where forking
is not safe (:func:`fdtool.parallel.local_processes`) the same work is done in this
process when collected, with the same results.
"""

from __future__ import annotations

import functools
import warnings
from typing import Any, Sequence

from ..errors import FdtoolError
from ..estimation.history import estimate_history
from ..parallel import Worker
from .figures import StartedFigures, start_flight_figures


def history_job(flight: Any, aircraft: Any, settings: Any, result: Any) -> tuple[Any, Any]:
    """:func:`~fdtool.estimation.history.estimate_history` for the report, as ``(history, None)``
    or ``(None, error)``.

    Its warnings are not the flight's (the batch fits already gave theirs), as for every
    figure job; an error becomes the history figure's "could not be drawn" warning.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return estimate_history(flight, aircraft, result, settings), None
        except FdtoolError as e:  # reported with the figure, never a failed flight
            return None, e
        except Exception as e:  # the same, as an error that surely crosses the process boundary
            return None, FdtoolError(f"{type(e).__name__}: {e}")


class FlightJobs:
    """The background jobs of one flight's report (see the module notes).

    Parameters
    ----------
    flight : FlightData
        The analysed (uniform, canonical, corrected) flight.
    segments : sequence of Segment
        Its maneuvers (all, with their ratings).
    compat : CompatibilityResult or None
        The data-compatibility result.
    aircraft : AircraftConfig
    settings : Settings
        ``report.dpi`` and the ``estimation`` section (for the histories).
    """

    def __init__(self, flight: Any, segments: Sequence[Any], compat: Any, aircraft: Any, settings: Any) -> None:
        self._flight, self._aircraft, self._settings = flight, aircraft, settings
        self.early: StartedFigures | None = start_flight_figures(flight, segments, compat, settings.report.dpi)
        # a forked worker that inherits the flight; each fd result is sent to it when fitted
        self._worker: Worker | None = Worker(functools.partial(history_job, flight, aircraft, settings))
        self._keys: list[tuple[str, str]] = []
        self._done: dict[tuple[str, str], tuple[Any, Any]] = {}

    def fitted(self, result: Any) -> None:
        """Called by the estimator with each result as soon as it is fitted: starts its history."""
        if self._worker is not None and result.has_history:
            self._worker.submit(result)
            self._keys.append((result.model, result.method))

    def histories_ready(self) -> None:
        """Wait until every history started by :meth:`fitted` is done."""
        if self._worker is not None:
            self._done.update(zip(self._keys, self._worker.results()))
            self._worker = None

    def history(self, result: Any) -> Any:
        """The estimate history of ``result``: the one computed in the background, else computed now.

        Raises
        ------
        FdtoolError
            It could not be computed (the figure then says so).
        """
        hist, err = (self._done.get((result.model, result.method))
                     or history_job(self._flight, self._aircraft, self._settings, result))
        if err is not None:
            raise err
        return hist

    def cancel(self) -> None:
        """Stop every job (the outputs are not wanted any more)."""
        if self.early is not None:
            self.early.cancel()
            self.early = None
        if self._worker is not None:
            self._worker.cancel()
            self._worker = None


__all__ = ["FlightJobs", "history_job"]
