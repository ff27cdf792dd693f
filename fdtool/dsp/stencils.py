"""Fixed-weight filters of legacy analyses: Spencer's 15-point smoother and central differences.

All work along axis 0 of a 1-D or 2-D array (time along axis 0), segment by
segment: the caller hands in one maneuver at a time, and the end rules below
apply at both ends of it.  "Distance from the end" ``d`` is ``min(i, N − 1 − i)``
for sample ``i`` (0-based), so ``d = 0`` is the first or last sample.

**Spencer's 15-point moving average** (Jategaonkar 2015, eqs. 2.13–2.14;
``attas-regls.md`` step 3): weights (74, 67, 46, 21, 3, −5, −6, −3)/320, centre
first, symmetric.  It passes polynomials up to the third degree unchanged (its
weights sum to one and their second moment is zero).  End rules: samples with
``3 ≤ d ≤ 6`` use the 5-point filter (7, 24, 34, 24, 7)/96, which passes straight
lines but flattens curvature (second moment 104/96 samples²), and the first and
last three samples (``d ≤ 2``) stay raw.

**Central differences** ``ẋ_i = Σ_k c_k (x_{i+k} − x_{i−k}) / dt``:

* 3 points (``central3``): c = (1/2), with second-order one-sided differences at the two
  end samples (:func:`numpy.gradient`, ``edge_order=2``);
* 5 points (``central5``): c = (2/3, −1/12), exact on polynomials up to degree 4;
  the first and last two samples copy the third from their end (ATTAS recipe);
* 17 points (``central17``): the coefficients of ``attas-regls.md`` step 4 (the
  16th-order central difference, exact up to degree 16 apart from the last digits
  the book prints); samples with ``2 ≤ d ≤ 8`` use the 5-point stencil and
  ``d ≤ 1`` copy the value at ``d = 2`` — Jategaonkar's ``ndiff_Filter08``.

These are the analyses' own numbers: a stencil does not smooth, so it is meant
for a signal smoothed first (Spencer, then 17 points, is the ATTAS recipe); on a
raw noisy signal the 17-point stencil amplifies white noise by about 1.4/dt.
"""

from __future__ import annotations

import numpy as np

__all__ = ["spencer15", "central3", "central5", "central17", "SPENCER15", "SPENCER_END5",
           "CENTRAL5", "CENTRAL17"]

#: Spencer's 15-point weights, centre first (the other side mirrors them)
SPENCER15 = np.array([74.0, 67.0, 46.0, 21.0, 3.0, -5.0, -6.0, -3.0]) / 320.0
#: the 5-point filter of samples 4-7 from either end, centre first
SPENCER_END5 = np.array([34.0, 24.0, 7.0]) / 96.0
#: c_1, c_2 of the 5-point central difference
CENTRAL5 = np.array([2.0 / 3.0, -1.0 / 12.0])
#: c_1 ... c_8 of the 17-point central difference, as the ATTAS recipe (and the book) give them
CENTRAL17 = np.array([0.888888888876, -0.311111111099, 0.113131313125, -0.035353535351,
                      0.008702408702, -0.001554001554, 0.000177600178, -0.000009712510])


def _as_2d(x: np.ndarray) -> tuple[np.ndarray, bool]:
    arr = np.asarray(x, dtype=np.float64)
    return arr.reshape(arr.shape[0], -1), arr.ndim == 1


def _symmetric(X: np.ndarray, w: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """``w[0] x_i + Σ_k w[k] (x_{i+k} + x_{i−k})`` for ``lo ≤ i < hi`` (rows of X)."""
    out = w[0] * X[lo:hi]
    for k in range(1, w.size):
        out = out + w[k] * (X[lo + k:hi + k] + X[lo - k:hi - k])
    return out


def _antisymmetric(X: np.ndarray, c: np.ndarray, lo: int, hi: int, dt: float) -> np.ndarray:
    """``Σ_k c[k−1] (x_{i+k} − x_{i−k}) / dt`` for ``lo ≤ i < hi``."""
    out = np.zeros((hi - lo, X.shape[1]))
    for k in range(1, c.size + 1):
        out += c[k - 1] * (X[lo + k:hi + k] - X[lo - k:hi - k])
    return out / dt


def spencer15(x: np.ndarray, dt: float | None = None) -> np.ndarray:
    """Spencer's 15-point symmetric smoother with the ATTAS recipe's end rules.

    Parameters
    ----------
    x : array_like, shape (N,) or (N, p)
        Uniformly sampled signal(s) of one segment, time along axis 0, any unit ``[x]``.
    dt : float, optional
        Sample interval, s (unused: the weights are per sample; accepted so that every
        smoother has the signature ``f(x, dt)``).

    Returns
    -------
    numpy.ndarray
        Same shape and unit as ``x``: the 15-point average where ``d ≥ 7``, the
        5-point (7, 24, 34, 24, 7)/96 average where ``3 ≤ d ≤ 6``, the raw sample where
        ``d ≤ 2`` (``d`` = samples to the nearer end).
    """
    X, one_d = _as_2d(x)
    n = X.shape[0]
    Y = X.copy()
    if n >= 15:
        Y[7:n - 7] = _symmetric(X, SPENCER15, 7, n - 7)
    # 5-point samples: d = 3..6 at each end (fewer when the segment is short)
    for i in sorted({i for d in range(3, 7) for i in (d, n - 1 - d) if 0 <= i < n and min(i, n - 1 - i) == d}):
        Y[i:i + 1] = _symmetric(X, SPENCER_END5, i, i + 1)
    return Y[:, 0] if one_d else Y.reshape(np.shape(x))


def central3(x: np.ndarray, dt: float) -> np.ndarray:
    """3-point central difference ``(x_{i+1} − x_{i−1}) / 2dt``, second-order one-sided at the end samples.

    ``x`` (N ≥ 3 samples along axis 0, ``[x]``), ``dt`` (s) and the result (``[x]/s``, the
    shape of ``x``) as in :func:`central5`.
    """
    return np.gradient(np.asarray(x, dtype=np.float64), dt, axis=0, edge_order=2)


def central5(x: np.ndarray, dt: float) -> np.ndarray:
    """5-point central difference ``(2/3 (x_{i+1} − x_{i−1}) − 1/12 (x_{i+2} − x_{i−2})) / dt``.

    The first and last two samples copy the third from their end.

    Parameters
    ----------
    x : array_like, shape (N,) or (N, p)
        Signal(s), time along axis 0, ``[x]``; N ≥ 5.
    dt : float
        Sample interval, s.

    Returns
    -------
    numpy.ndarray
        ``[x]/s``, same shape as ``x``.
    """
    X, one_d = _as_2d(x)
    n = X.shape[0]
    Y = np.empty_like(X)
    Y[2:n - 2] = _antisymmetric(X, CENTRAL5, 2, n - 2, dt)
    Y[:2] = Y[2]
    Y[n - 2:] = Y[n - 3]
    return Y[:, 0] if one_d else Y.reshape(np.shape(x))


def central17(x: np.ndarray, dt: float) -> np.ndarray:
    """17-point central difference with the 5-point stencil near the ends (``ndiff_Filter08``).

    ``x``, ``dt`` and the result as in :func:`central5`; the result uses 17 points where
    ``d ≥ 9``, 5 points where ``2 ≤ d ≤ 8`` and copies the value at ``d = 2`` to ``d ≤ 1``.
    """
    X, one_d = _as_2d(x)
    n = X.shape[0]
    Y = central5(X, dt)
    if n > 18:
        Y[9:n - 9] = _antisymmetric(X, CENTRAL17, 9, n - 9, dt)
    return Y[:, 0] if one_d else Y.reshape(np.shape(x))
