"""Standard errors of the output-error fit beyond the Cramér–Rao bound.

* :func:`colored_middle` — the middle matrix of the coloured-residual correction
  ``M⁻¹ [Σᵢ Σⱼ Sᵢᵀ R⁻¹ R̂ᵥᵥ(i−j) R⁻¹ Sⱼ] M⁻¹`` (Morelli & Klein 1997), with the residual
  auto- and cross-correlations estimated per segment, Bartlett-tapered.
* :func:`input_noise_cov` — the covariance caused by noise on the measured inputs
  (rates, accelerations), which output error treats as exact.
* :func:`gauss_markov_noise`, :func:`gauss_markov_cov` — a parametric coloured-residual
  covariance (first-order Gauss–Markov turbulence plus white noise, fitted by restricted
  maximum likelihood) for short records whose residuals stay correlated over a good part
  of the record, where a truncated, tapered correlation sum is biased low.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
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


@dataclass(frozen=True)
class GaussMarkovNoise:
    """Residuals modelled as first-order Gauss–Markov (turbulence) plus white noise.

    ``e_t = g_t + w_t`` with ``g_t = ρ g_{t−1} + η_t`` (stationary variance ``gust_var``)
    and white ``w_t`` (variance ``white_var``): the discrete ARMA(1, 1) process of a
    first-order turbulence filter seen through a noisy sensor.

    Attributes
    ----------
    rho : float
        Lag-one correlation of the Gauss–Markov part.
    gust_var, white_var : float
        Variances of the two parts, (unit of the residual)².
    tau_samples : float
        Correlation time of the Gauss–Markov part, samples (``−1/ln ρ``).
    """

    rho: float
    gust_var: float
    white_var: float

    @property
    def tau_samples(self) -> float:
        """Correlation time, samples."""
        return -1.0 / math.log(self.rho) if 0.0 < self.rho < 1.0 else 0.0

    def times(self, X: np.ndarray) -> np.ndarray:
        """Σ X for the residual covariance Σ (n × n Toeplitz), by two exponential filters (O(n log n))."""
        fwd = exponential_filter(X, self.rho)
        bwd = exponential_filter(X[::-1], self.rho)[::-1]
        return self.gust_var * (fwd + bwd - X) + self.white_var * X


def exponential_filter(X: np.ndarray, a: float) -> np.ndarray:
    """Causal ``y_t = Σ_{k≤t} a^k x_{t−k}`` (the recursion ``y_t = x_t + a y_{t−1}`` from rest) of columns X.

    Computed as an exact linear convolution by FFT, so that long records need neither a
    Python loop nor a signal-processing import.
    """
    X = np.asarray(X, dtype=float)
    n = X.shape[0]
    nfft = 1 << int(math.ceil(math.log2(max(2 * n, 2))))
    h = a ** np.arange(n, dtype=float)
    shape = (-1,) + (1,) * (X.ndim - 1)
    Y = np.fft.irfft(np.fft.rfft(X, nfft, axis=0) * np.fft.rfft(h, nfft).reshape(shape), nfft, axis=0)
    return Y[:n]


def _arma_whiten(Y: np.ndarray, rho: float, theta: float) -> tuple[np.ndarray, float]:
    """Innovations ``(1 − ρB)/(1 − θB) Y`` of columns Y, the first sample scaled by its stationary variance."""
    r = theta / rho
    q = max((1.0 + theta * theta) - r * (1.0 + rho * rho), 1e-12)
    var_y = q / (1.0 - rho * rho) + r
    D = Y.copy()
    D[1:] -= rho * Y[:-1]
    E = exponential_filter(D, theta)
    E[0] = Y[0] / math.sqrt(var_y)
    return E, var_y


def gauss_markov_noise(X: np.ndarray, y: np.ndarray, max_tau_fraction: float = 0.25) -> GaussMarkovNoise:
    """Fit :class:`GaussMarkovNoise` to the residuals of the regression ``y = X β + e`` by restricted ML.

    The restricted (REML) likelihood accounts for what the regression absorbs of the
    residuals' slow part, which the sample autocorrelation of fitted residuals does not.
    The ARMA(1, 1) form ``(1 − ρB) e = (1 − θB) ε`` is whitened by a recursive filter, so
    one evaluation costs O(n).  The correlation time is capped at ``max_tau_fraction`` of
    the record: longer correlations cannot be told from a trend in one record.

    Parameters
    ----------
    X : array, shape (n, p)
        Regressors (sensitivities).
    y : array, shape (n,)
        Observations (for a nonlinear fit at its solution: the residuals, β ≈ 0).
    max_tau_fraction : float
        Largest correlation time, as a fraction of the record.

    Returns
    -------
    GaussMarkovNoise
    """
    n = y.size
    z_min = math.log(-math.expm1(-1.0 / max(max_tau_fraction * n, 1.0)))  # log(1 − ρ) at the longest τ
    z_max = math.log(0.9)
    M0 = np.column_stack([X, y])

    def unpack(z: tuple[float, float]) -> tuple[float, float]:
        rho = 1.0 - math.exp(min(max(z[0], z_min), z_max))
        theta = rho / (1.0 + math.exp(-min(max(z[1], -10.0), 10.0)))
        return rho, theta

    def criterion(z: tuple[float, float]) -> tuple[float, float]:
        rho, theta = unpack(z)
        M, var_y = _arma_whiten(M0, rho, theta)
        Xt, yt = M[:, :-1], M[:, -1]
        beta, *_ = np.linalg.lstsq(Xt, yt, rcond=None)
        e = yt - Xt @ beta
        dof = max(n - Xt.shape[1], 1)
        s2 = float(e @ e) / dof
        _, logdet = np.linalg.slogdet(Xt.T @ Xt)
        return dof * math.log(max(s2, 1e-300)) + logdet + math.log(var_y), s2

    # a grid over (log(1 − ρ), logit θ/ρ), then two finer grids around the best point: two
    # parameters, a smooth criterion, and no optimiser to import or tune
    z0s, z1s = np.linspace(z_min, z_max, 14), np.linspace(-6.0, 6.0, 7)
    best = min(((a, b) for a in z0s for b in z1s), key=lambda z: criterion(z)[0])
    h0, h1 = z0s[1] - z0s[0], z1s[1] - z1s[0]
    for _ in range(2):
        grid = [(best[0] + i * h0 / 2, best[1] + j * h1 / 2) for i in range(-2, 3) for j in range(-2, 3)]
        best = min(grid, key=lambda z: criterion(z)[0])
        h0, h1 = h0 / 2, h1 / 2
    rho, theta = unpack(best)
    s2 = criterion(best)[1]
    r = theta / rho
    q = max((1.0 + theta * theta) - r * (1.0 + rho * rho), 0.0)
    return GaussMarkovNoise(rho, s2 * q / (1.0 - rho * rho), s2 * r)


def gauss_markov_cov(X: np.ndarray, noise: GaussMarkovNoise) -> np.ndarray:
    """Covariance of the least-squares estimate of ``y = X β + e`` with Gauss–Markov residuals.

    ``(XᵀX)⁻¹ Xᵀ Σ X (XᵀX)⁻¹`` with the full (untruncated) residual covariance Σ of
    ``noise``, in (unit of y / unit of X)².
    """
    A = np.linalg.pinv(X.T @ X)
    return A @ (X.T @ noise.times(X)) @ A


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
