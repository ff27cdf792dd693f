"""Per-maneuver estimates: each maneuver fitted alone with :func:`fdtool.estimation.estimate`."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from typing import Any, Sequence

import numpy as np

from ..aircraft import AircraftConfig
from ..errors import EstimationError
from ..estimation import estimate
from ..estimation.results import is_bias_parameter
from ..flight import FlightData
from ..settings import EstimationSettings


@dataclass(frozen=True)
class ManeuverEstimate:
    """One model fitted on one maneuver (equation error).

    Attributes
    ----------
    model : str
        Model name (``Cm``...).
    axis : str
        ``longitudinal`` or ``lateral``.
    t_start, t_end : float
        The range fitted (maneuver plus free response), s.
    maneuver : tuple of float
        The maneuver itself ``(t_start, t_end)``, s.
    names : tuple of str
        Parameters (biases included).
    values : numpy.ndarray
        Estimates, each in its unit (1/rad for derivatives).
    cov : numpy.ndarray
        Their covariance (coloured-residual corrected), unit².
    dominant_freq_hz : float
        Dominant frequency of the maneuver's input, Hz (nan when unknown).
    rating : str
        The maneuver's rating.
    """

    model: str
    axis: str
    t_start: float
    t_end: float
    maneuver: tuple[float, float]
    names: tuple[str, ...]
    values: np.ndarray
    cov: np.ndarray
    dominant_freq_hz: float = math.nan
    rating: str = "usable"

    @property
    def stderr(self) -> np.ndarray:
        """σ of each parameter."""
        return np.sqrt(np.clip(np.diag(self.cov), 0.0, None))

    def subset(self, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """``(values, cov)`` of ``names`` (all must be present)."""
        idx = [self.names.index(n) for n in names]
        return self.values[idx], self.cov[np.ix_(idx, idx)]

    def without_biases(self) -> tuple[str, ...]:
        """Names of the non-bias parameters."""
        return tuple(n for n in self.names if not is_bias_parameter(n))


def _ee_settings(settings: EstimationSettings | None) -> EstimationSettings:
    s = settings or EstimationSettings()
    # one model per maneuver by equation error: the frequency-domain fit of a few seconds has
    # too few frequencies to be a second opinion, and stepwise selection would change the
    # parameter set from maneuver to maneuver (the tests compare like with like)
    return replace(s, methods=("ee",), stepwise=False)


def fit_maneuvers(flight: FlightData, aircraft: AircraftConfig, segments: Sequence[Any],
                  settings: EstimationSettings | None = None,
                  models: Sequence[str] | None = None) -> list[ManeuverEstimate]:
    """Fit every model on every maneuver alone, in time order.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight (corrected when compatibility ran).
    aircraft : AircraftConfig
    segments : sequence of Segment
        Maneuvers (detected: each is fitted over its estimation window, which stops short of
        the next maneuver; poor ones are skipped).
    settings : EstimationSettings, optional
        Estimation settings (models, smoothing, free response); the method is forced to
        equation error.
    models : sequence of str, optional
        Models to fit instead of ``settings.models``.

    Returns
    -------
    list of ManeuverEstimate
        Ordered by start time, then model.  Maneuvers that no model can be fitted on are
        left out (with a warning from the estimator).
    """
    es = _ee_settings(settings)
    if models is not None:
        es = replace(es, models=tuple(models))
    segs = sorted((s for s in segments if getattr(s, "rating", "usable") != "poor"), key=lambda s: s.t_start)
    out: list[ManeuverEstimate] = []
    if not segs:
        return out
    from ..estimation.api import estimation_ranges

    # every window at once: the other maneuvers bound each one's free-response extension
    windows = estimation_ranges(flight, segs, es)
    axis_of: dict[str, str] = {}
    for seg, window in zip(segs, windows):
        fitted = replace(seg, t_start=float(window[0]), t_end=float(window[1]), kind="manual")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                results = estimate(flight, aircraft, [fitted], es)
        except EstimationError:
            continue
        for r in results:
            # a maneuver informs the models of its own axis: the other axis's motion on it is the
            # small coupled response, whose fits are noise (a lateral model on an elevator doublet)
            if axis_of.setdefault(r.model, _model_axis(r.model, aircraft)) != getattr(seg, "axis", axis_of[r.model]):
                continue
            tb = r.table
            t0, t1 = window
            out.append(ManeuverEstimate(
                model=r.model, axis=getattr(seg, "axis", ""), t_start=float(t0), t_end=float(t1),
                maneuver=(float(seg.t_start), float(seg.t_end)), names=tuple(tb.names),
                values=np.asarray(tb.values, dtype=float), cov=np.asarray(tb.cov, dtype=float),
                dominant_freq_hz=float(getattr(seg, "dominant_freq_hz", math.nan) or math.nan),
                rating=str(getattr(seg, "rating", "usable"))))
    return out


def _model_axis(model: str, aircraft: AircraftConfig) -> str:
    """``longitudinal`` or ``lateral``: the axis a fitted model belongs to."""
    from ..errors import ConfigError
    from ..estimation.models import resolve_models

    try:
        return resolve_models((model,), aircraft.extra)[0].axis
    except ConfigError:
        return ""
