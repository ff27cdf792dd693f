"""Residual diagnostics of a fit: autocorrelation with its bounds, and a whiteness score.

Pure kernels on arrays with an explicit sample interval ``dt`` (s).  The report draws the
autocorrelation; :mod:`fdtool.verdict` turns the score into a finding.

Why lags from 0.2 s: the equation-error outputs are built from smoothed and differentiated
signals, so their noise is correlated over the smoother's span (a few samples, < 0.1 s at the
usual cut-offs) even when the model explains the data.  What a missing term leaves in the
residual is correlated over the aircraft's own time scales (0.2 s to a few seconds), so the
test looks there: on the sample flights the residuals of the F-4's and B-747's fits leave the
bounds at 2-8 % of those lags, the Aerosonde's (turbulence) at 18-26 %, the body-axis CX fits (R² 0.87
on the F-4) at 73 % and 91 % (``docs/report.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

#: lags (s) over which the whiteness score is taken (see the module notes)
WHITENESS_LAGS_S: tuple[float, float] = (0.2, 1.0)
#: two-sided normal quantile of the autocorrelation bounds (95 %)
ACF_Z = 1.959963984540054


def autocorrelation(e: np.ndarray, max_lag: int) -> np.ndarray:
    """Normalised autocorrelation ρ(k), k = 0 … ``max_lag``, of one residual record.

    Parameters
    ----------
    e : numpy.ndarray
        Residuals (any unit), 1-D; their mean is removed.
    max_lag : int
        Largest lag, samples (clipped to ``len(e) - 1``).

    Returns
    -------
    numpy.ndarray
        ρ(0) = 1, …; zeros after ρ(0) for a constant record.
    """
    x = np.asarray(e, dtype=float)
    x = x - x.mean()
    n = x.size
    k = int(max(0, min(max_lag, n - 1)))
    den = float(x @ x)
    out = np.zeros(k + 1)
    out[0] = 1.0
    if den <= 0.0 or n < 2:
        return out
    # direct sums: records are maneuvers (hundreds to a few thousand samples), lags up to ~1 s
    for j in range(1, k + 1):
        out[j] = float(x[:-j] @ x[j:]) / den
    return out


@dataclass(frozen=True)
class Whiteness:
    """Residual whiteness of a fit over its maneuvers.

    Attributes
    ----------
    lags_s : numpy.ndarray
        Lags, s.
    acf : tuple of numpy.ndarray
        ρ at ``lags_s`` per maneuver.
    bounds : tuple of float
        ±z/√N bound per maneuver (N its samples).
    fraction_outside : float
        Fraction of the (maneuver, lag) pairs with lag in :data:`WHITENESS_LAGS_S` whose |ρ|
        exceeds the bound (about 0.05 for white residuals).
    """

    lags_s: np.ndarray
    acf: tuple[np.ndarray, ...]
    bounds: tuple[float, ...]
    fraction_outside: float


def residual_whiteness(residuals: np.ndarray, slices: Sequence[tuple[int, int]], dt: float,
                       max_lag_s: float = 2.0, lags_s: tuple[float, float] = WHITENESS_LAGS_S) -> Whiteness:
    """Autocorrelation of the residuals of each maneuver and the fraction of lags outside the bounds.

    Parameters
    ----------
    residuals : numpy.ndarray
        Measured minus modelled output, the maneuvers end to end.
    slices : sequence of (int, int)
        ``(start, stop)`` of each maneuver's samples in ``residuals`` (one slice: the whole array).
    dt : float
        Sample interval, s.
    max_lag_s : float
        Longest lag computed, s.
    lags_s : (float, float)
        Lag range of the score, s.

    Returns
    -------
    Whiteness
    """
    e = np.asarray(residuals, dtype=float)
    if not slices:
        slices = [(0, e.size)]
    if not (dt > 0):
        raise ValueError(f"dt must be positive, got {dt!r}")
    k = int(round(max_lag_s / dt))
    lags = np.arange(k + 1) * dt
    acfs, bounds = [], []
    outside = total = 0
    sel = (lags >= lags_s[0] - 1e-12) & (lags <= lags_s[1] + 1e-12)
    for a, b in slices:
        seg = e[a:b]
        seg = seg[np.isfinite(seg)]
        if seg.size < 8:
            continue
        rho = np.full(k + 1, np.nan)
        r = autocorrelation(seg, k)
        rho[:r.size] = r
        bound = ACF_Z / np.sqrt(seg.size)
        acfs.append(rho)
        bounds.append(float(bound))
        m = sel & np.isfinite(rho)
        outside += int(np.sum(np.abs(rho[m]) > bound))
        total += int(m.sum())
    return Whiteness(lags, tuple(acfs), tuple(bounds), outside / total if total else float("nan"))


__all__ = ["ACF_Z", "WHITENESS_LAGS_S", "Whiteness", "autocorrelation", "residual_whiteness"]
