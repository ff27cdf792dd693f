"""Smoothed numerical differentiation (angular accelerations from measured rates).

Differentiating measured rates amplifies their noise by ω; the derivative must
come from a smoothed signal.  ``method="fourier"`` differentiates the global
Fourier (Wiener) smoothed signal analytically — the sine series of
:func:`fdtool.dsp.smoothing.fourier_smoothing` becomes a cosine series, plus the
slope of the end-point line — so there is no finite-difference error on top of
the smoothing.  ``"savgol"`` uses the Savitzky–Golay derivative filter with its
window from the same data-driven cut-off; ``"central"`` is plain second-order
central differences (one-sided at the ends) of the raw samples, only for clean
or already smoothed signals.

The frequency-domain method does not need any of this: there a derivative is jω
times the transform.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from .smoothing import _check, _savgol_window, fourier_smoothing, fourier_smoothing_columns

__all__ = ["derivative", "fourier_derivative_columns", "DERIVATIVE_METHODS"]

DERIVATIVE_METHODS = ("fourier", "savgol", "central")


def fourier_derivative_columns(X: np.ndarray, dt: float, noise_fraction: float = 0.5,
                               cutoff_hz: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The Fourier-smoothed signals and their analytic derivatives, columns of ``X`` (N, p) at once.

    One smoothing pass (:func:`fdtool.dsp.smoothing.fourier_smoothing_columns`) gives
    both: the smoothed signal is the sine series plus the end-point line, its
    derivative the cosine series plus the line's slope.

    Returns
    -------
    x_smooth, x_dot : numpy.ndarray, shape (N, p)
        ``[x]`` and ``[x]/s``.
    """
    from scipy.fft import dct

    xs, infos = fourier_smoothing_columns(X, dt, noise_fraction, cutoff_hz)
    n = X.shape[0]
    k = np.arange(1, n - 1)
    v = np.zeros((n, X.shape[1]))
    v[1:-1] = np.column_stack([i["coef"] for i in infos]) * (np.pi * k / ((n - 1) * dt))[:, None]
    # r_i = √(2/(N−1)) Σ b_k sin(πki/(N−1)) (orthonormal DST-I), so
    # r'(t_i) = √(2/(N−1)) Σ b_k ω_k cos(πki/(N−1)) = √(2/(N−1)) · DCT-I(v)_i / 2.
    slopes = np.array([i["slope"] for i in infos])
    return xs, np.sqrt(2.0 / (n - 1)) * 0.5 * dct(v, type=1, axis=0) + slopes


def derivative(x: np.ndarray, dt: float, method: str = "fourier", *, window_s: float | None = None,
               polyorder: int = 3, cutoff_hz: float | None = None, noise_fraction: float = 0.5) -> np.ndarray:
    """Time derivative of noisy, uniformly sampled signal(s).

    Parameters
    ----------
    x : array_like, shape (N,) or (N, p)
        Signal(s), time along axis 0 (e.g. ``p q r`` in rad/s).
    dt : float
        Sample interval, s.
    method : {"fourier", "savgol", "central"}
        See the module notes.
    window_s : float, optional
        Savitzky–Golay window, s (default from the data-driven cut-off).
    polyorder : int
        Savitzky–Golay polynomial order (≥ 2 for a derivative).
    cutoff_hz : float, optional
        Impose the smoothing cut-off, Hz.
    noise_fraction : float
        Upper fraction of the spectrum used for the noise estimate.

    Returns
    -------
    numpy.ndarray
        Same shape as ``x``, in ``[x]/s`` (rad/s² for rates in rad/s).

    Raises
    ------
    ConfigError
        Unknown method or bad Savitzky–Golay settings.
    EstimationError
        Too few samples, non-finite values, bad ``dt``.
    """
    if method not in DERIVATIVE_METHODS:
        raise ConfigError(f"estimation.smoothing: derivative method must be one of {DERIVATIVE_METHODS}, "
                          f"got {method!r}")
    arr = _check(x, dt)
    cols = arr.reshape(arr.shape[0], -1)
    if method == "fourier":
        return fourier_derivative_columns(cols, dt, noise_fraction, cutoff_hz)[1].reshape(arr.shape)
    out = np.empty_like(cols)
    for j in range(cols.shape[1]):
        c = cols[:, j]
        if method == "central":
            out[:, j] = np.gradient(c, dt, edge_order=2)
        else:
            from scipy.signal import savgol_filter

            if window_s is not None:
                if not window_s > 0:
                    raise ConfigError(f"derivative: window_s must be positive, got {window_s!r}")
                win = int(round(window_s / dt)) | 1
            else:
                cut = fourier_smoothing(c, dt, noise_fraction, cutoff_hz)[1]["cutoff_hz"]
                win = _savgol_window(cut, dt, polyorder, c.size)
            if not 2 <= polyorder < win or win > c.size:
                raise ConfigError(f"derivative: Savitzky–Golay needs 2 <= polyorder < window <= N, got polyorder "
                                  f"{polyorder}, window {win}, N {c.size}")
            out[:, j] = savgol_filter(c, win, polyorder, deriv=1, delta=dt, mode="interp")
    return out.reshape(arr.shape)

