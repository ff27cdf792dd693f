"""Estimate histories: the recursive frequency-domain estimates of one ``fd`` result over the flight.

:func:`estimate_history` follows a frequency-domain fit through the recursive Fourier
transform (seed 000 eqs. 13-14): each maneuver adds its information as it comes, and
the estimates with their ±σ settle on the batch values.  It is not a pipeline stage:
the report computes the histories beside the estimation for its figures
(:mod:`fdtool.report.schedule`), and notebooks call it directly.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..aircraft import AircraftConfig
from ..errors import EstimationError
from ..flight import FlightData
from ..settings import EstimationSettings
from .api import fd_output
from .coefficients import preprocessing_options, segment_coefficients
from .models import regressor_signal, resolve_models
from .recursive import EstimateHistory, recursive_fd
from .results import EstimationResult

#: samples between updates of the recursive estimate histories (0.25 s at 100 Hz), at least
HISTORY_UPDATE_EVERY = 25
#: most updates of one history (a plot shows no more; each update is one small least-squares solve)
HISTORY_MAX_UPDATES = 60
#: longest span of a history, s from the first maneuver: on long flights the estimates have long
#: settled by then, and the cost of every update grows with the record
HISTORY_MAX_SPAN_S = 300.0


def history_span(result: EstimationResult) -> tuple[float, float]:
    """Span (s) of a result's estimate history: from its first maneuver to its last, at most
    :data:`HISTORY_MAX_SPAN_S`."""
    t0 = min(float(s[0]) for s in result.segments)
    return t0, min(max(float(s[1]) for s in result.segments), t0 + HISTORY_MAX_SPAN_S)


def estimate_history(flight: FlightData, aircraft: AircraftConfig, result: EstimationResult,
                     settings: Any = None) -> EstimateHistory:
    """Recursive frequency-domain estimate history (seed 000 eqs. 13-14) of one ``fd`` result.

    The recursive Fourier transform runs over :func:`history_span` (one continuous
    record) with the result's regressors and frequencies, updated at most
    :data:`HISTORY_MAX_UPDATES` times.

    Parameters
    ----------
    flight : FlightData
        The uniform canonical flight the result was fitted on (SI units, radians).
    aircraft : AircraftConfig
        Geometry and mass (the coefficients).
    result : EstimationResult
        A frequency-domain result with its segments and regressors (``result.has_history``).
    settings : EstimationSettings or Settings, optional
        Frequencies (Hz), smoothing, confidence and covariance type; a whole
        :class:`~fdtool.settings.Settings` gives its ``estimation`` section.

    Returns
    -------
    EstimateHistory

    Raises
    ------
    EstimationError
        The result is not a frequency-domain fit, or the record cannot be transformed.
    """
    es = getattr(settings, "estimation", settings) or EstimationSettings()
    if not result.has_history:
        raise EstimationError(f"{result.model} ({result.method}): no frequency-domain fit to follow")
    spec = resolve_models((result.model,), aircraft.extra)[0]
    data = segment_coefficients(flight, aircraft, [history_span(result)], **preprocessing_options(es))[0]
    X = np.column_stack([regressor_signal(spec, g, data) for g in result.regressors])
    y, ydot = fd_output(spec, data)
    freqs = np.arange(es.freq_min_hz, es.freq_max_hz + 0.5 * es.freq_step_hz, es.freq_step_hz)
    freqs = freqs[(freqs > 0) & (freqs < 0.5 / data.dt)]
    every = max(HISTORY_UPDATE_EVERY, int(np.ceil(X.shape[0] / HISTORY_MAX_UPDATES)))
    return recursive_fd(X, y, data.dt, freqs, list(result.table.names), update_every=every, y_dot_of=ydot,
                        model=result.model, units=list(result.table.units), confidence=es.confidence,
                        cov_type=es.cov_type, t0=float(data.time[0]))


__all__ = ["HISTORY_MAX_SPAN_S", "HISTORY_MAX_UPDATES", "HISTORY_UPDATE_EVERY", "estimate_history", "history_span"]
