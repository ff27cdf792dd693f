"""Standard errors of the output-error fit beyond the Cramér–Rao bound.

* :func:`colored_middle` — the middle matrix of the coloured-residual correction
  ``M⁻¹ [Σᵢ Σⱼ Sᵢᵀ R⁻¹ R̂ᵥᵥ(i−j) R⁻¹ Sⱼ] M⁻¹`` (Morelli & Klein 1997), with the residual
  auto- and cross-correlations estimated per segment, Bartlett-tapered.
* :func:`input_noise_cov` — the covariance caused by noise on the measured inputs
  (rates, accelerations), which output error treats as exact.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def colored_middle(E: list[np.ndarray], S: list[np.ndarray], rinv: np.ndarray, free: list[int],
                    mask: list[np.ndarray]) -> tuple[np.ndarray, int]:
    """Σᵢ Σⱼ Sᵢᵀ R⁻¹ R̂ᵥᵥ(i−j) R⁻¹ Sⱼ over segments, with tapered correlations; returns (matrix, max lag)."""
    P = len(free)
    mid = np.zeros((P, P))
    lag_max = 0
    for e, s, mk in zip(E, S, mask):
        e = np.where(mk, e, 0.0)
        n, m = e.shape
        A = s[:, :, free] * rinv[None, :, None]  # (n, m, P)
        L = correlation_lag(e)
        lag_max = max(lag_max, L)
        taper = 1.0 - np.arange(L + 1) / (L + 1)
        taus = np.arange(-L, L + 1)
        # zero padding beyond n + L keeps the circular correlations below free of wrap-around
        nfft = 1 << int(math.ceil(math.log2(n + L + 1)))
        Ef = np.fft.rfft(e, nfft, axis=0)  # (F, m)
        Af = np.fft.rfft(A, nfft, axis=0)  # (F, m, P)
        # weights of the one-sided spectrum in a full-spectrum sum (DC and Nyquist once)
        wf = np.full(Ef.shape[0], 2.0)
        wf[0] = 1.0
        if nfft % 2 == 0:
            wf[-1] = 1.0
        # r_kl(τ) = (1/n) Σ_i e_k(i) e_l(i+τ) for all pairs, τ = -L..L, Bartlett-tapered,
        # laid out as circular kernels
        cc = np.fft.irfft(np.conj(Ef)[:, :, None] * Ef[:, None, :], nfft, axis=0)  # (nfft, m, m)
        ker = np.zeros_like(cc)
        idx = taus % nfft
        ker[idx] = cc[idx] / n * taper[np.abs(taus)][:, None, None]
        Kf = np.fft.rfft(ker, axis=0)  # (F, m, m)
        # Σ_i Σ_j A_k(i)ᵀ r_kl(j−i) A_l(j) by Parseval: (1/N) Σ_f conj(Â_k) conj(K̂_kl) Â_l
        Bf = np.einsum("fkl,flq->fkq", np.conj(Kf) * wf[:, None, None], Af)
        mid += np.real(np.einsum("fkp,fkq->pq", np.conj(Af), Bf, optimize=True)) / nfft
    return 0.5 * (mid + mid.T), lag_max


def first_crossing(e: np.ndarray) -> int:
    """Lag (samples) at which the autocorrelation of ``e`` first drops inside ±2/√n; n//4 if it never does."""
    n = e.size
    ek = e - e.mean()
    c = np.correlate(ek, ek, "full")[n - 1:] if n < 2000 else acf_fft(ek)
    rho = c / c[0] if c[0] > 0 else np.zeros_like(c)
    below = np.flatnonzero(np.abs(rho[1:]) < 2.0 / math.sqrt(n))
    return int(below[0]) + 1 if below.size else n // 4


def correlation_lag(e: np.ndarray) -> int:
    """Truncation lag (samples) of the tapered residual correlations for residual columns ``e`` (n, m).

    Twice the first crossing of ±2/√n (the longest over the columns) captures the tail
    of the correlation; at least a twentieth of the record so that slow correlations are
    not missed, at most a quarter (the correlation estimates get noisy beyond).
    """
    e = e.reshape(e.shape[0], -1)
    n = e.shape[0]
    L = max([1] + [first_crossing(e[:, k]) for k in range(e.shape[1])])
    return int(min(max(2 * L, n // 20, 1), max(n // 4, 1)))


def sandwich_cov(J: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, int]:
    """Least-squares covariance with Bartlett-tapered coloured residuals.

    ``(JᵀJ)⁻¹ Jᵀ Ω J (JᵀJ)⁻¹`` for the model ``y = J θ + e`` with Ω the tapered residual
    autocovariance up to :func:`correlation_lag` (Newey–West form).

    Parameters
    ----------
    J : array, shape (n, P)
        Sensitivities of the residuals' model part.
    e : array, shape (n,)
        Residuals.

    Returns
    -------
    cov : array, shape (P, P)
        Parameter covariance, in (unit of e / unit of J)².
    lag : int
        Truncation lag used, samples.
    """
    n = e.size
    L = correlation_lag(e[:, None])
    JtJi = np.linalg.pinv(J.T @ J)
    mid = np.zeros((J.shape[1], J.shape[1]))
    e = e - e.mean()
    for tau in range(L + 1):
        r = float(np.dot(e[: n - tau], e[tau:])) / n * (1.0 - tau / (L + 1))
        blk = J[: n - tau].T @ J[tau:]
        mid += r * (blk if tau == 0 else blk + blk.T)
    return JtJi @ mid @ JtJi, L


def acf_fft(x: np.ndarray) -> np.ndarray:
    """Autocovariance sums Σᵢ xᵢ xᵢ₊ₖ for k = 0..n−1, by FFT (zero-padded, no wrap-around)."""
    n = x.size
    nfft = 1 << int(math.ceil(math.log2(2 * n)))
    f = np.fft.rfft(x, nfft)
    return np.fft.irfft(f * np.conj(f), nfft)[:n]


def input_noise_std(x: np.ndarray) -> float:
    """White-noise standard deviation of a sampled signal from its third differences.

    For a smooth signal plus white noise of variance σ², the third difference has
    variance 20σ² (binomial weights 1, 3, 3, 1) while the signal's contribution is
    of order (ω·dt)³ and negligible at flight-test sample rates.  A robust (median
    absolute deviation) scale is used so that isolated spikes do not dominate.

    Parameters
    ----------
    x : array
        Samples (any unit).

    Returns
    -------
    float
        σ in the unit of ``x``.
    """
    d3 = np.diff(np.asarray(x, dtype=float), 3)
    d3 = d3[np.isfinite(d3)]
    if d3.size < 10:
        return 0.0
    mad = float(np.median(np.abs(d3 - np.median(d3))))
    return 1.4826 * mad / math.sqrt(20.0)


#: replicates of the input-noise propagation (fixed seed: same data, same σ)
N_NOISE = 64


def input_noise_cov(model: Any, th: np.ndarray, free: list[int], Sm: list[np.ndarray],
                     Y: list[np.ndarray], rinv: np.ndarray, Minv: np.ndarray,
                     mask: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Parameter covariance caused by noise on the measured inputs (rates, accelerations).

    Output error treats the inputs as exact, but their noise is integrated into random
    walks of the reconstructed attitude and velocity, which the fit partly absorbs into
    the biases; the residual-based corrections cannot see that part because the fit
    removes it from the residuals.  So white noise of the level measured on each input
    (:func:`input_noise_std`) is propagated: replicate inputs are integrated in one batch
    and each output perturbation is mapped to a parameter perturbation through the
    Gauss–Newton step ``δθ = M⁻¹ Σ Sᵀ R⁻¹ δy``.  The covariance of the replicates is added
    to the output-noise covariance.
    """
    sig = np.array([input_noise_std(model.pqr[k]) for k in range(3)]
                   + [input_noise_std(model.acc[k]) for k in range(3)])
    P = len(free)
    if not np.any(sig > 0):
        return np.zeros((P, P)), sig
    rng = np.random.default_rng(20240601)
    K = N_NOISE
    g = np.zeros((P, K))
    for s, (i0, i1) in enumerate(model.segs):
        n = i1 - i0
        noise = rng.standard_normal((6, n, K)) * sig[:, None, None]
        cols = np.repeat(th[:, None], K, axis=1)
        X, w = model.states(cols, s, dw=noise[:3], da=noise[3:])
        A = Sm[s][:, :, free] * rinv[None, :, None]  # (n, m, P)
        dy = (model.outputs_of(X, w, th, s) - Y[s][:, :, None]) * mask[s][:, :, None]  # (n, m, K)
        g += np.einsum("nmi,nmk->ik", A, dy, optimize=True)
    dth = Minv @ g
    return dth @ dth.T / K, sig
