"""Finite Fourier transform of sampled signals at arbitrary frequencies.

The frequency-domain estimators need the finite Fourier integral

    X(ω) = ∫₀ᵀ x(t) e^{−jωt} dt

of uniformly sampled signals at a few dozen frequencies of the rigid-body band,
which are in general *not* on the FFT grid ``k/(N dt)``.  The plain sum
``dt Σ x_i e^{−jω t_i}`` (seed 000 eq. 4) is only accurate to first order in
``ω dt`` and ignores the ends of the record.  Following Morelli's ``fint`` (SIDPAC)
and Press et al., *Numerical Recipes*, §13.9, the integral is written as a
weighted sum of the samples, ``W(θ)`` times the discrete sum plus end
corrections built from the first and last four (cubic) or one (trapezoidal)
samples, with ``θ = ω dt``.  The discrete sum is evaluated either by the chirp-z
transform (evenly spaced frequencies; O(N log N)) or directly (any frequencies).

Time is measured from the first sample (``t_i = i dt``), so the phase of ``X`` is
referred to the start of the record.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from scipy import fft as sfft

from ..errors import ConfigError, EstimationError

__all__ = ["fourier_transform", "assemble_transform", "quadrature_weights", "discrete_sum", "end_correction_name",
           "METHODS", "END_CORRECTIONS"]

METHODS = ("chirpz", "direct")
END_CORRECTIONS = ("cubic", "trapezoid", "none", "zoh")

# Below this |θ| the closed-form weights lose digits to cancellation (they divide
# by θ⁴), so their Taylor series are used instead.  With 80-bit long doubles the
# closed form is good to ~1e-14 at θ = 0.05 and the series (truncated after θ⁶)
# to ~4e-15; where long double is just double the crossover must be higher.
_THETA_SERIES = 0.05 if np.finfo(np.longdouble).eps < 1e-17 else 0.2


#: end-correction weights by frequency grid: every segment of a fit shares its grid θ = ωΔt
_WEIGHTS_CACHE: dict[tuple[str, bytes], tuple[np.ndarray, np.ndarray]] = {}


def _cached(kind: str, theta: np.ndarray, make: Any) -> tuple[np.ndarray, np.ndarray]:
    th = np.ascontiguousarray(theta, dtype=np.float64)
    key = (kind, th.tobytes())
    hit = _WEIGHTS_CACHE.get(key)
    if hit is None:
        W, alpha = make(th)
        W.flags.writeable = False
        alpha.flags.writeable = False
        if len(_WEIGHTS_CACHE) >= 32:  # a handful of grids per run; keep it bounded
            _WEIGHTS_CACHE.clear()
        hit = _WEIGHTS_CACHE[key] = (W, alpha)
    return hit


def _cubic_weights(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``W(θ)`` and ``α₀..α₃(θ)`` of Numerical Recipes eq. 13.9.14 (kernel e^{+iωt}).

    Returns ``W`` (real, shape ``theta.shape``) and ``alpha`` (complex, shape
    ``(4,) + theta.shape``), read-only: they are computed once per frequency grid.
    """
    return _cached("cubic", theta, _cubic_weights_of)


def _cubic_weights_of(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    th = np.asarray(theta, dtype=np.float64)
    W = np.empty(th.shape)
    alpha = np.empty((4,) + th.shape, dtype=complex)
    small = np.abs(th) < _THETA_SERIES
    if np.any(~small):
        t = th[~small].astype(np.longdouble)
        c, s, c2, s2 = np.cos(t), np.sin(t), np.cos(2 * t), np.sin(2 * t)
        t2 = t * t
        t4 = t2 * t2
        a = 6 + t2
        W[~small] = (a / (3 * t4) * (3 - 4 * c + c2)).astype(np.float64)
        alpha[0, ~small] = (((-42 + 5 * t2) + a * (8 * c - c2)) / (6 * t4)).astype(np.float64) + 1j * (
            ((-12 * t + 6 * t2 * t) + a * s2) / (6 * t4)).astype(np.float64)
        alpha[1, ~small] = ((14 * (3 - t2) - 7 * a * c) / (6 * t4)).astype(np.float64) + 1j * (
            (30 * t - 5 * a * s) / (6 * t4)).astype(np.float64)
        alpha[2, ~small] = ((-4 * (3 - t2) + 2 * a * c) / (3 * t4)).astype(np.float64) + 1j * (
            (-12 * t + 2 * a * s) / (3 * t4)).astype(np.float64)
        alpha[3, ~small] = ((2 * (3 - t2) - a * c) / (6 * t4)).astype(np.float64) + 1j * (
            (6 * t - a * s) / (6 * t4)).astype(np.float64)
    if np.any(small):
        t = th[small]
        t2 = t * t
        t4 = t2 * t2
        t6 = t4 * t2
        W[small] = 1 - 11 / 720 * t4 + 23 / 15120 * t6
        alpha[0, small] = (-2 / 3 + t2 / 45 + 103 / 15120 * t4 - 169 / 226800 * t6) + 1j * t * (
            2 / 45 + 2 / 105 * t2 - 8 / 2835 * t4 + 86 / 467775 * t6)
        alpha[1, small] = (7 / 24 - 7 / 180 * t2 + 5 / 3456 * t4 - 7 / 259200 * t6) + 1j * t * (
            7 / 72 - t2 / 168 + 11 / 72576 * t4 - 13 / 5987520 * t6)
        alpha[2, small] = (-1 / 6 + t2 / 45 - 5 / 6048 * t4 + 1 / 64800 * t6) + 1j * t * (
            -7 / 90 + t2 / 210 - 11 / 90720 * t4 + 13 / 7484400 * t6)
        alpha[3, small] = (1 / 24 - t2 / 180 + 5 / 24192 * t4 - 1 / 259200 * t6) + 1j * t * (
            7 / 360 - t2 / 840 + 11 / 362880 * t4 - 13 / 29937600 * t6)
    return W, alpha


def _trapezoid_weights(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``W(θ)`` and ``α₀(θ)`` of Numerical Recipes eq. 13.9.8 (kernel e^{+iωt})."""
    th = np.asarray(theta, dtype=np.float64)
    W = np.empty(th.shape)
    alpha = np.zeros((4,) + th.shape, dtype=complex)
    small = np.abs(th) < _THETA_SERIES
    t = th[~small].astype(np.longdouble)
    one_m_cos = (1 - np.cos(t)) / (t * t)
    W[~small] = (2 * one_m_cos).astype(np.float64)
    alpha[0, ~small] = (-one_m_cos).astype(np.float64) + 1j * ((t - np.sin(t)) / (t * t)).astype(np.float64)
    t = th[small]
    t2 = t * t
    omc = 0.5 - t2 / 24 + t2 * t2 / 720 - t2 ** 3 / 40320
    W[small] = 2 * omc
    alpha[0, small] = -omc + 1j * t * (1 / 6 - t2 / 120 + t2 * t2 / 5040 - t2 ** 3 / 362880)
    return W, alpha


def end_correction_name(end_correction: bool | str) -> str:
    """The end correction's name for an ``end_correction`` option (True, False or a name of :data:`END_CORRECTIONS`)."""
    if end_correction is True:
        return "cubic"
    if end_correction is False or end_correction is None:
        return "none"
    if isinstance(end_correction, str) and end_correction in END_CORRECTIONS:
        return end_correction
    raise ConfigError(f"fourier_transform: end_correction must be one of {END_CORRECTIONS} or a bool, "
                      f"got {end_correction!r}")


def _is_uniform(f: np.ndarray) -> bool:
    if f.size < 3:
        return True
    d = np.diff(f)
    return bool(np.all(d > 0) and np.max(np.abs(d - d[0])) <= 1e-9 * abs(d[0]))


@dataclass(frozen=True)
class _ChirpZ:
    """Bluestein's chirp-z evaluation of ``S_k = Σ_n x_n e^{−j(θ₀ + k dθ) n}``, k < M.

    With ``kn = (k² + n² − (k − n)²) / 2`` the sum becomes a convolution of the
    pre-chirped samples with a chirp, done by FFT in O((N + M) log(N + M)).  Written
    here rather than taken from ``scipy.signal.CZT`` (the same algorithm) because
    importing ``scipy.signal`` costs ~1.5 s, more than all the transforms of a
    one-hour flight.
    """

    pre: np.ndarray    # (N,) e^{−jθ₀n − j dθ n²/2}
    kernel: np.ndarray  # (L,) FFT of the chirp e^{+j dθ m²/2}, m = −(N−1)…M−1
    post: np.ndarray   # (M,) e^{−j dθ k²/2}
    size: int          # FFT length L ≥ N + M − 1

    def __call__(self, x: np.ndarray) -> np.ndarray:
        n, m = self.pre.size, self.post.size
        y = sfft.fft(x * self.pre[:, None], self.size, axis=0)
        conv = sfft.ifft(y * self.kernel[:, None], axis=0)[n - 1:n - 1 + m]
        return conv * self.post[:, None]


def _chirp(phase: np.ndarray) -> np.ndarray:
    """``e^{j φ}`` of phases that grow as n²: reduced mod 2π in extended precision first,
    so that long records keep ~1e-15 relative accuracy (plain doubles lose ~1e-10 at
    N ≈ 36 000)."""
    return np.exp(1j * np.remainder(phase, 2 * np.pi * np.longdouble(1)).astype(np.float64))


@functools.lru_cache(maxsize=64)
def _chirpz_plan(n: int, m: int, theta0: float, d: float) -> _ChirpZ:
    """The chirp-z plan (chirps and FFT size), shared by the segments of equal length."""
    size = sfft.next_fast_len(n + m - 1)
    th0, half = np.longdouble(theta0), np.longdouble(d) / 2
    k = np.arange(n, dtype=np.longdouble)
    pre = _chirp(-(th0 * k + half * k * k))
    lags = np.arange(-(n - 1), m, dtype=np.longdouble)
    kernel = sfft.fft(_chirp(half * lags * lags), size)
    k = np.arange(m, dtype=np.longdouble)
    return _ChirpZ(pre, kernel, _chirp(-half * k * k), size)


def discrete_sum(x: np.ndarray, theta: np.ndarray, method: str) -> np.ndarray:
    """``S_k = Σ_n x_n e^{−jθ_k n}`` for the columns of ``x`` (N, p) -> (M, p)."""
    n = x.shape[0]
    if method == "chirpz" and theta.size >= 2 and _is_uniform(theta):
        return _chirpz_plan(n, theta.size, float(theta[0]), float(theta[1] - theta[0]))(x)
    # Direct evaluation, in chunks of samples so that the (M, chunk) kernel stays small.
    out = np.zeros((theta.size, x.shape[1]), dtype=complex)
    chunk = max(1, min(n, 2_000_000 // max(theta.size, 1)))
    for i0 in range(0, n, chunk):
        idx = np.arange(i0, min(n, i0 + chunk), dtype=np.float64)
        ph = np.outer(theta, idx)
        out += np.cos(ph) @ x[i0:i0 + idx.size] - 1j * (np.sin(ph) @ x[i0:i0 + idx.size])
    return out


def fourier_transform(x: np.ndarray | Sequence[float], dt: float, freqs_hz: np.ndarray | Sequence[float],
                      method: str = "chirpz", end_correction: bool | str = True) -> np.ndarray:
    """Finite Fourier transform ``X(ω) = ∫₀ᵀ x(t) e^{−jωt} dt`` at arbitrary frequencies.

    Parameters
    ----------
    x : array_like, shape (N,) or (N, p)
        Uniformly sampled signal(s), time along axis 0, any unit ``[x]``.  The
        record spans ``T = (N − 1) dt``; time is counted from the first sample.
    dt : float
        Sample interval, s.
    freqs_hz : array_like, shape (M,)
        Frequencies, Hz (≥ 0, any spacing; need not lie on the FFT grid).
    method : {"chirpz", "direct"}
        Evaluation of the discrete sum: chirp-z transform (used when the
        frequencies are evenly spaced, otherwise falls back to direct) or the
        direct sum (exact, O(N M)).
    end_correction : bool or {"cubic", "trapezoid", "none"}
        ``True``/``"cubic"``: the integral of the cubic interpolant (error
        O(dt⁴) for smooth signals, Numerical Recipes eq. 13.9.14);
        ``"trapezoid"``: of the linear interpolant (O(dt²));
        ``False``/``"none"``: the plain sum ``dt Σ_{i<N} x_i e^{−jωt_i}`` of seed 000 eq. 4;
        ``"zoh"``: the exact integral of the zero-order-hold signal (``x_i`` held over
        ``[t_i, t_{i+1})``), for inputs that really are held between samples —
        simulated or digitally commanded steps.  Treating such a signal as smooth
        shifts it by dt/2 in time and biases the control derivatives.

    Returns
    -------
    numpy.ndarray, complex, shape (M,) or (M, p)
        ``X(ω_k)`` in ``[x]·s``.

    Raises
    ------
    EstimationError
        Non-finite samples, fewer than 4 samples for the cubic correction (2 for the
        others), ``dt`` ≤ 0 or negative frequencies.
    ConfigError
        Unknown ``method`` or ``end_correction``.
    """
    if method not in METHODS:
        raise ConfigError(f"fourier_transform: method must be one of {METHODS}, got {method!r}")
    corr = end_correction_name(end_correction)
    arr = np.asarray(x, dtype=np.float64)
    one_d = arr.ndim == 1
    if arr.ndim not in (1, 2):
        raise EstimationError(f"fourier_transform: x must be 1-D or 2-D, got shape {arr.shape}")
    arr = arr.reshape(arr.shape[0], -1)
    f = np.atleast_1d(np.asarray(freqs_hz, dtype=np.float64))
    if f.ndim != 1:
        raise EstimationError(f"fourier_transform: freqs_hz must be 1-D, got shape {f.shape}")
    if not (np.isfinite(dt) and dt > 0):
        raise EstimationError(f"fourier_transform: dt must be a positive number of seconds, got {dt!r}")
    if f.size and (not np.all(np.isfinite(f)) or np.any(f < 0)):
        raise EstimationError("fourier_transform: freqs_hz must be finite and non-negative")
    n = arr.shape[0]
    need = 4 if corr == "cubic" else 2
    if n < need:
        raise EstimationError(f"fourier_transform: {n} samples, at least {need} needed ({corr} end correction)")
    if not np.all(np.isfinite(arr)):
        raise EstimationError("fourier_transform: x contains NaN or infinite samples")

    theta = 2.0 * np.pi * f * dt
    s = discrete_sum(arr, theta, method)  # (M, p)
    out = assemble_transform(s, arr[:4], arr[::-1][:4], n, theta, dt, corr)
    return out[:, 0] if one_d else out


def assemble_transform(s: np.ndarray, head: np.ndarray, tail: np.ndarray, n: int, theta: np.ndarray,
                       dt: float, corr: str) -> np.ndarray:
    """The finite Fourier integral from the discrete sum and the end samples.

    Parameters
    ----------
    s : numpy.ndarray, complex, shape (M, p)
        ``Σ_{i<n} x_i e^{−jθ_k i}``.
    head : numpy.ndarray, shape (≥min(n, 4), p)
        The first samples ``x_0, x_1, ...``.
    tail : numpy.ndarray, shape (≥min(n, 4), p)
        The last samples in reverse order ``x_{n−1}, x_{n−2}, ...``.
    n : int
        Number of samples summed.
    theta : numpy.ndarray, shape (M,)
        ``ω dt``, rad.
    dt : float
        Sample interval, s.
    corr : {"cubic", "trapezoid", "none"}
        End correction.

    Returns
    -------
    numpy.ndarray, complex, shape (M, p)
        ``X(ω_k)``, ``[x]·s``.

    Notes
    -----
    Split out so that the recursive transform (seed 000 eqs. 13–14), which keeps
    the running sum ``s``, gives at every update exactly the batch transform of
    the record so far.
    """
    if corr == "none":
        return dt * s
    if corr == "zoh":
        # x(t) = x_i on [t_i, t_i + dt): ∫ = Σ_{i<n−1} x_i e^{−jθi} (1 − e^{−jθ})/(jω), and
        # (1 − e^{−jθ})/(jθ) = e^{−jθ/2} sinc(θ/2) is evaluated without cancellation.
        s_hold = s - tail[0][None, :] * np.exp(-1j * theta * (n - 1))[:, None]
        factor = np.exp(-0.5j * theta) * np.sinc(theta / (2 * np.pi))
        return dt * factor[:, None] * s_hold
    W, alpha = _cubic_weights(theta) if corr == "cubic" else _trapezoid_weights(theta)
    # The NR weights are for the kernel e^{+iωt}; for e^{−iωt} they are conjugated
    # (W is even in θ, the real parts of α are even and the imaginary parts odd).
    k = 4 if corr == "cubic" else 1
    phase_end = np.exp(-1j * theta * (n - 1))  # e^{−jωT}
    corr_start = np.einsum("km,kp->mp", np.conj(alpha[:k]), head[:k])
    corr_end = np.einsum("km,kp->mp", alpha[:k], tail[:k]) * phase_end[:, None]
    return dt * (W[:, None] * s + corr_start + corr_end)


def quadrature_weights(n: int, dt: float, freqs_hz: np.ndarray | Sequence[float],
                       end_correction: bool | str = True) -> np.ndarray:
    """The matrix ``K`` with ``fourier_transform(x) = K @ x`` (complex, shape (M, n)).

    Useful for small problems (error propagation, tests); costs O(M n) memory.

    Parameters
    ----------
    n : int
        Number of samples.
    dt : float
        Sample interval, s.
    freqs_hz : array_like
        Frequencies, Hz.
    end_correction : bool or str
        As in :func:`fourier_transform`.
    """
    return fourier_transform(np.eye(n), dt, freqs_hz, method="direct", end_correction=end_correction)
