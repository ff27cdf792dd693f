"""Smoothing of noisy, uniformly sampled signals, one segment at a time.

Methods (``method=``), each a kernel on arrays with an explicit ``dt``:

``fourier``
    fdtool's global Fourier (Wiener) smoothing with the noise estimated from the
    data and the segment's end values fitted robustly (:mod:`fdtool.dsp.wiener`).
``sidpac``
    SIDPAC's optimal Fourier smoothing, ``smoo`` (:mod:`fdtool.dsp.sidpac`): end
    values from low-passed neighbours, Wiener filter from a ``c/k³`` signal model.
``spencer``
    Spencer's 15-point moving average with the ATTAS recipe's end rules
    (:func:`fdtool.dsp.stencils.spencer15`); no noise estimate.
``savgol``
    Savitzky–Golay (local polynomial) smoothing; its window, unless given, is chosen
    so that its −3 dB frequency (Schafer, IEEE SP Magazine 2011) matches the Fourier
    cut-off estimated from the same data.
``none``
    The signal as given.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ConfigError, EstimationError
from .sidpac import sidpac_smoothing_columns
from .stencils import spencer15
from .wiener import END_RULES, fourier_smoothing, fourier_smoothing_columns

__all__ = ["smooth", "smooth_columns", "fourier_smoothing", "fourier_smoothing_columns", "savgol_window",
           "SMOOTHING_METHODS"]

SMOOTHING_METHODS = ("fourier", "sidpac", "spencer", "savgol", "none")


def _check(x: Any, dt: float, min_n: int = 8) -> np.ndarray:
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim not in (1, 2):
        raise EstimationError(f"smoothing: signal must be 1-D or 2-D (time along axis 0), got shape {arr.shape}")
    if not (np.isfinite(dt) and dt > 0):
        raise EstimationError(f"smoothing: dt must be a positive number of seconds, got {dt!r}")
    if arr.shape[0] < min_n:
        raise EstimationError(f"smoothing: {arr.shape[0]} samples, at least {min_n} needed")
    if not np.all(np.isfinite(arr)):
        raise EstimationError("smoothing: signal contains NaN or infinite samples")
    return arr


def savgol_window(cutoff_hz: float, dt: float, polyorder: int, n: int) -> int:
    """Odd Savitzky–Golay window (samples) whose −3 dB frequency is ``cutoff_hz`` (Schafer 2011).

    Parameters
    ----------
    cutoff_hz : float
        Wanted −3 dB frequency, Hz.
    dt : float
        Sample interval, s.
    polyorder : int
        Polynomial order.
    n : int
        Samples in the segment (the window never exceeds it).
    """
    wc = 2 * np.pi * cutoff_hz * dt  # rad/sample
    # ω_c ≈ (N + 1) / (3.2 M − 4.6) for half-width M, order N.
    half = int(round(((polyorder + 1) / max(wc, 1e-6) + 4.6) / 3.2)) if wc > 0 else n
    half = max(half, (polyorder + 2) // 2)
    win = 2 * half + 1
    return int(min(win, n if n % 2 else n - 1))


def _savgol_length(window_s: float | None, dt: float, cutoff_hz: float, polyorder: int, n: int,
                   min_order: int, what: str) -> int:
    if window_s is not None:
        if not (np.isfinite(window_s) and window_s > 0):
            raise ConfigError(f"{what}: window_s must be a positive number of seconds, got {window_s!r}")
        win = int(round(window_s / dt)) | 1
    else:
        win = savgol_window(cutoff_hz, dt, polyorder, n)
    if not min_order <= polyorder < win or win > n:
        raise ConfigError(f"{what}: Savitzky–Golay needs {min_order} <= polyorder < window <= N, got polyorder "
                          f"{polyorder}, window {win} samples, N {n}")
    return win


def smooth_columns(X: np.ndarray, dt: float, method: str = "fourier", *, window_s: float | None = None,
                   polyorder: int = 3, cutoff_hz: float | None = None, noise_fraction: float = 0.5,
                   ends: str = "robust") -> tuple[np.ndarray, list[dict[str, Any]]]:
    """Smooth each column of ``X`` (N, p) by ``method``; the checked core of :func:`smooth`.

    Returns the smoothed (N, p) array and one info dict per column (see :func:`smooth`).
    """
    if method == "fourier":
        return fourier_smoothing_columns(X, dt, noise_fraction, cutoff_hz, ends)
    if method == "sidpac":
        return sidpac_smoothing_columns(X, dt)
    if method == "spencer":
        return spencer15(X, dt), [{"method": "spencer"} for _ in range(X.shape[1])]
    if method == "none":
        return X.copy(), [{"method": "none"} for _ in range(X.shape[1])]
    # savgol: the Fourier pass gives each column's cut-off, hence its window
    from scipy.signal import savgol_filter

    _, finfo = fourier_smoothing_columns(X, dt, noise_fraction, cutoff_hz, ends)
    out = np.empty_like(X)
    infos = []
    for j, info in enumerate(finfo):
        win = _savgol_length(window_s, dt, info["cutoff_hz"], polyorder, X.shape[0], 0, "smoothing")
        out[:, j] = savgol_filter(X[:, j], win, polyorder, mode="interp")
        infos.append({"method": "savgol", "noise_std": info["noise_std"], "cutoff_hz": info["cutoff_hz"],
                      "window": win, "polyorder": polyorder})
    return out, infos


def smooth(x: np.ndarray, dt: float, method: str = "fourier", *, window_s: float | None = None,
           polyorder: int = 3, cutoff_hz: float | None = None, noise_fraction: float = 0.5,
           ends: str = "robust") -> tuple[np.ndarray, dict[str, Any]]:
    """Smooth the signal(s) of one segment.

    Parameters
    ----------
    x : array_like, shape (N,) or (N, p)
        Uniformly sampled signal(s), time along axis 0, any unit ``[x]``; N ≥ 8.
    dt : float
        Sample interval, s.
    method : {"fourier", "sidpac", "spencer", "savgol", "none"}
        See the module notes.
    window_s : float, optional
        Savitzky–Golay window length, s; default from the Fourier cut-off.
    polyorder : int
        Savitzky–Golay polynomial order.
    cutoff_hz : float, optional
        Impose the Fourier cut-off frequency, Hz, instead of choosing it from the data.
    noise_fraction : float
        Upper fraction of the spectrum used for the Fourier noise estimate.
    ends : {"robust", "raw"}
        End values of the Fourier smoothing (:mod:`fdtool.dsp.wiener`).

    Returns
    -------
    x_smooth : numpy.ndarray
        Same shape as ``x``, ``[x]``.
    info : dict
        ``method``; the Fourier and SIDPAC smoothers add ``noise_std`` (per-sample σ,
        ``[x]``) and ``cutoff_hz`` (arrays for 2-D input), Savitzky–Golay adds ``window``
        (samples) and ``polyorder``; for 1-D input the Fourier smoothers' filter details.

    Raises
    ------
    ConfigError
        Unknown method, bad window / order / noise fraction / end rule.
    EstimationError
        Too few samples, non-finite values, bad ``dt``.
    """
    if method not in SMOOTHING_METHODS:
        raise ConfigError(f"estimation.smoothing must be one of {', '.join(SMOOTHING_METHODS)}, got {method!r}")
    if not 0 < noise_fraction < 1:
        raise ConfigError(f"smoothing: noise_fraction must be in (0, 1), got {noise_fraction!r}")
    if ends not in END_RULES:
        raise ConfigError(f"smoothing: ends must be one of {', '.join(END_RULES)}, got {ends!r}")
    arr = _check(x, dt)
    cols = arr.reshape(arr.shape[0], -1)
    out, infos = smooth_columns(cols, dt, method, window_s=window_s, polyorder=polyorder, cutoff_hz=cutoff_hz,
                                noise_fraction=noise_fraction, ends=ends)
    if arr.ndim == 1:
        return out[:, 0], infos[0]
    summary: dict[str, Any] = {"method": method}
    for key in ("noise_std", "cutoff_hz", "window"):
        if key in infos[0]:
            summary[key] = np.array([i[key] for i in infos])
    if method == "savgol":
        summary["polyorder"] = polyorder
    return out.reshape(arr.shape), summary
