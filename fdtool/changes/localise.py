"""When, within the range the sequential test gives: a change-point scan of the model residuals."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.special import chdtri

from ..aircraft import AircraftConfig
from ..estimation.coefficients import segment_coefficients
from ..estimation.models import output_signal, regressor_signal, resolve_models
from ..flight import FlightData


@dataclass(frozen=True)
class ChangeTime:
    """Estimated change time.

    Attributes
    ----------
    t : float
        Most likely change time, s.
    low, high : float
        Confidence interval, s.
    method : str
        ``"residual scan"``, ``"asymmetry onset"`` or ``"range"`` (only the test's range known).
    """

    t: float
    low: float
    high: float
    method: str

    @property
    def uncertainty(self) -> float:
        """Half-width of the interval, s."""
        return 0.5 * (self.high - self.low)


def _design(spec, names: Sequence[str], data) -> np.ndarray:
    cols = []
    for n in names:
        reg = n.split("_", 1)[1]
        cols.append(np.ones(len(data.time)) if reg == "0" else regressor_signal(spec, reg, data))
    return np.column_stack(cols)


def _effective_factor(e: np.ndarray) -> float:
    """N / N_eff of a residual series (Bartlett sum of its autocorrelation up to the first zero)."""
    e = e - e.mean()
    n = e.size
    var = float(e @ e) / n
    if not var > 0:
        return 1.0
    s = 1.0
    for lag in range(1, min(n // 4, 500)):
        r = float(e[:-lag] @ e[lag:]) / (n * var)
        if r <= 0:
            break
        s += 2.0 * r
    return s


def scan_change_time(flight: FlightData, aircraft: AircraftConfig, model: str, names: Sequence[str],
                     before: np.ndarray, after: np.ndarray, t_low: float, t_high: float,
                     confidence: float = 0.95, smoothing: str = "fourier") -> ChangeTime:
    """Most likely switch time from the ``before`` to the ``after`` parameters of ``model``.

    Over ``[t_low, t_high]`` the model's output is compared with both parameter sets'
    predictions; the switch time τ minimises the residual sum of squares of "before up
    to τ, after from τ".  The interval holds the τ whose increase of that sum, divided by
    the residual variance and the residuals' correlation factor (N / N_eff), is below the
    χ²₁ quantile (a likelihood-ratio interval).  Where neither model explains more (the
    aircraft in trim, no excitation), the interval spans the whole quiet stretch.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight.
    aircraft : AircraftConfig
    model : str
        Model name (default or configured).
    names : sequence of str
        Parameter names (``Cm_alpha``... and bias ``Cm_0``).
    before, after : numpy.ndarray
        The two parameter sets.
    t_low, t_high : float
        Range to scan, s.
    confidence : float
        Of the interval.
    smoothing : str
        Differentiation of the angular rates (the estimation setting).
    """
    spec = resolve_models((model,), aircraft.extra)[0]
    data = segment_coefficients(flight, aircraft, [(t_low, t_high)], smoothing)[0]
    t = np.asarray(data.time)
    X = _design(spec, names, data)
    y = output_signal(spec, data)
    eb = (y - X @ before) ** 2
    ea = (y - X @ after) ** 2
    # cost(τ_k) = Σ_{i<k} eb_i + Σ_{i>=k} ea_i
    cb = np.concatenate([[0.0], np.cumsum(eb)])
    ca = np.concatenate([np.cumsum(ea[::-1])[::-1], [0.0]])
    cost = (cb + ca)[:-1]
    k = int(np.argmin(cost))
    resid = np.where(np.arange(t.size) < k, y - X @ before, y - X @ after)
    var = float(resid @ resid) / max(t.size - len(names), 1)
    if not var > 0:
        return ChangeTime(float(t[k]), float(t[k]), float(t[k]), "residual scan")
    lim = float(chdtri(1, 1.0 - confidence)) * var * _effective_factor(resid)
    inside = np.flatnonzero(cost - cost[k] <= lim)
    return ChangeTime(float(t[k]), float(t[inside[0]]), float(t[inside[-1]]), "residual scan")


def range_only(t_low: float, t_high: float) -> ChangeTime:
    """The test's range with its midpoint, when no scan can be made."""
    return ChangeTime(0.5 * (t_low + t_high), t_low, t_high, "range")


def is_finite_time(ct: ChangeTime) -> bool:
    """All of the change time's numbers are finite."""
    return all(math.isfinite(x) for x in (ct.t, ct.low, ct.high))
