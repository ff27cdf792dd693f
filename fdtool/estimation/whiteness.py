"""Residual whiteness: autocorrelation with its ±1.96/√N band and the Ljung–Box portmanteau test.

A model that explains the data leaves white residuals.  For each output the
normalised autocorrelation ρ(k) = R̂(k)/R̂(0) at lags 1…h is compared with the band
±z/√N that 95 % of the lags of white noise stay inside, and the Ljung–Box
statistic

    Q = N (N + 2) Σ_{k=1}^{h} ρ(k)² / (N − k)

is referred to χ² with h degrees of freedom (Ljung & Box 1978).  Several records
are pooled: their lagged products are summed record by record (no products
across the joins) and divided by the total number of samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from scipy import special


@dataclass(frozen=True)
class Whiteness:
    """Whiteness test of one output's residuals.

    Attributes
    ----------
    output : str
    lags : numpy.ndarray
        1…h.
    acf : numpy.ndarray
        ρ(k) at those lags.
    bound : float
        z/√N (the band of white noise at ``confidence``).
    fraction_outside : float
        Share of the lags with |ρ| above the bound (≈ 1 − confidence for white noise).
    ljung_box_q : float
        Q statistic.
    dof : int
        h.
    p_value : float
        P(χ²_h > Q): small values (< 0.05) reject whiteness.
    n : int
        Samples.
    """

    output: str
    lags: np.ndarray
    acf: np.ndarray
    bound: float
    fraction_outside: float
    ljung_box_q: float
    dof: int
    p_value: float
    n: int

    @property
    def white(self) -> bool:
        """True when the Ljung–Box test does not reject whiteness at 5 %."""
        return self.p_value >= 0.05

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {"output": self.output, "lags": self.lags.tolist(), "acf": self.acf.tolist(), "bound": self.bound,
                "fraction_outside": self.fraction_outside, "ljung_box_q": self.ljung_box_q, "dof": self.dof,
                "p_value": self.p_value, "n": self.n, "white": self.white}


def residual_whiteness(records: Sequence[np.ndarray] | np.ndarray, output: str = "", max_lag: int | None = None,
                       confidence: float = 0.95) -> Whiteness:
    """Whiteness of one output's residuals over one or more records.

    Parameters
    ----------
    records : array_like or sequence of array_like
        Residuals (units of the output), one 1-D array per record.
    output : str
        Name of the output.
    max_lag : int, optional
        h (default min(25, N_min/5), at least 1).
    confidence : float
        Level of the band.

    Returns
    -------
    Whiteness
    """
    recs = [np.asarray(records, dtype=float).ravel()] if isinstance(records, np.ndarray) else \
        [np.asarray(r, dtype=float).ravel() for r in records]
    recs = [r - r.mean() for r in recs if r.size > 1]
    n = sum(r.size for r in recs)
    if not recs or n < 3:
        return Whiteness(output, np.zeros(0, int), np.zeros(0), float("nan"), float("nan"), float("nan"), 0,
                         float("nan"), n)
    h = max_lag if max_lag is not None else max(1, min(25, min(r.size for r in recs) // 5))
    h = int(max(1, min(h, min(r.size for r in recs) - 1)))
    c = np.zeros(h + 1)
    for r in recs:
        m = r.size
        L = 1 << int(np.ceil(np.log2(2 * m)))
        f = np.fft.rfft(r, L)
        c += np.fft.irfft(f * np.conj(f), L)[:h + 1]
    c /= n
    acf = c[1:] / c[0] if c[0] > 0 else np.zeros(h)
    z = float(special.ndtri(0.5 * (1.0 + confidence)))
    bound = z / np.sqrt(n)
    k = np.arange(1, h + 1)
    q = float(n * (n + 2) * np.sum(acf ** 2 / (n - k)))
    p = float(special.chdtrc(h, q))
    return Whiteness(output, k, acf, float(bound), float(np.mean(np.abs(acf) > bound)), q, h, p, n)
