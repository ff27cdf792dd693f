"""Smoothing of noisy, uniformly sampled signals with the noise estimated from the data.

``method="fourier"`` is the global Fourier smoothing of Morelli (SIDPAC ``smoo``;
Klein & Morelli, *Aircraft System Identification*, §11.2):

1. remove the straight line through the end points, so the residual starts and
   ends at zero and its odd periodic extension is continuous with a continuous
   slope (its sine-series coefficients fall off like k⁻³ instead of k⁻¹);
2. expand the residual in a sine series (orthonormal DST-I);
3. estimate the noise variance from the high-frequency part of that spectrum,
   where the signal has died out (white noise has a flat spectrum whose
   orthonormal coefficients each have the sample variance);
4. apply the Wiener filter ``Φ_k = max(0, 1 − σ²/P̄_k)`` (``P̄_k`` the locally
   averaged coefficient power), cut off at the first frequency where the averaged
   power reaches the noise floor;
5. transform back and add the line.

The derivative of the smoothed signal follows analytically from the sine series
(:func:`fdtool.dsp.differentiate.derivative`).

``method="savgol"`` is a Savitzky–Golay filter whose window, unless given, is
chosen so that its −3 dB frequency (Schafer, IEEE SP Magazine 2011) matches the
Fourier cut-off estimated from the same data.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ConfigError, EstimationError

__all__ = ["smooth", "fourier_smoothing", "fourier_smoothing_columns", "SMOOTHING_METHODS"]

SMOOTHING_METHODS = ("fourier", "savgol")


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


def fourier_smoothing(x: np.ndarray, dt: float, noise_fraction: float = 0.5,
                      cutoff_hz: float | None = None) -> tuple[np.ndarray, dict[str, Any]]:
    """Global Fourier (Wiener) smoothing of one signal; see the module notes.

    Parameters
    ----------
    x : numpy.ndarray, shape (N,)
        Signal, uniformly sampled, any unit ``[x]``.
    dt : float
        Sample interval, s.
    noise_fraction : float
        The upper fraction of the spectrum (by frequency) taken as noise only,
        for the noise-variance estimate (0.5: above half the Nyquist frequency).
    cutoff_hz : float, optional
        Impose the cut-off instead of choosing it from the data, Hz.

    Returns
    -------
    x_smooth : numpy.ndarray, shape (N,)
        Smoothed signal, ``[x]``.
    info : dict
        ``noise_std`` (estimated per-sample noise σ, ``[x]``), ``cutoff_hz``,
        ``gain`` (the filter Φ_k), ``coef`` (filtered sine coefficients),
        ``freqs_hz`` (of the coefficients), ``slope`` (of the end-point line,
        ``[x]/s``), ``n``.
    """
    xs, infos = fourier_smoothing_columns(np.asarray(x, dtype=np.float64)[:, None], dt, noise_fraction, cutoff_hz)
    return xs[:, 0], infos[0]


def fourier_smoothing_columns(X: np.ndarray, dt: float, noise_fraction: float = 0.5,
                              cutoff_hz: float | None = None) -> tuple[np.ndarray, list[dict[str, Any]]]:
    """:func:`fourier_smoothing` of each column of ``X`` (N, p), the transforms done for all columns at once.

    Each column gets its own noise estimate, cut-off and filter, exactly as if smoothed
    alone; only the sine transforms are shared calls (one per array instead of one per
    signal: most of the cost on short maneuvers is the call, not the arithmetic).

    Returns
    -------
    x_smooth : numpy.ndarray, shape (N, p)
        Smoothed signals, ``[x]``.
    infos : list of dict
        Per column, as the ``info`` of :func:`fourier_smoothing`.
    """
    from scipy.fft import dst, idst

    n = X.shape[0]
    tt = np.arange(n)
    slope_per_sample = (X[-1] - X[0]) / (n - 1)
    line = X[0] + slope_per_sample * tt[:, None]
    r = (X - line)[1:-1]  # r_0 = r_{N−1} = 0 by construction
    B = dst(r, type=1, norm="ortho", axis=0)  # orthonormal: white noise keeps its variance
    k = np.arange(1, n - 1)
    freqs = k / (2.0 * (n - 1) * dt)  # sin(π k i/(N−1)) has frequency k/(2 (N−1) dt)
    hi = freqs >= (1.0 - noise_fraction) * freqs[-1]
    # Local average of the coefficient power over ~1 % of the band (≥ 5 coefficients).
    w = max(5, int(0.01 * k.size) | 1)
    box = np.ones(w) / w
    coef = np.empty_like(B)
    infos = []
    for j in range(X.shape[1]):
        b = B[:, j]
        power = b * b
        # Median / median of χ²₁ (0.4549) is robust to the odd signal line in the band.
        noise_var = float(np.median(power[hi]) / 0.454936) if np.any(hi) else 0.0
        avg = np.convolve(power, box, mode="same")
        if cutoff_hz is None:
            above = avg > 2.0 * noise_var  # signal still clearly above the floor
            # The cut-off is where the averaged spectrum first sinks to the floor.
            first_low = np.flatnonzero(~above)
            kc = int(first_low[0]) if first_low.size else k.size
            cutoff = float(freqs[kc - 1]) if kc > 0 else 0.0
        else:
            cutoff = float(cutoff_hz)
            kc = int(np.searchsorted(freqs, cutoff, side="right"))
        with np.errstate(divide="ignore", invalid="ignore"):
            gain = np.where(avg > 0, np.clip(1.0 - noise_var / avg, 0.0, 1.0), 0.0)
        gain[kc:] = 0.0
        coef[:, j] = b * gain
        infos.append({"method": "fourier", "noise_std": float(np.sqrt(noise_var)), "cutoff_hz": cutoff,
                      "gain": gain, "coef": coef[:, j], "freqs_hz": freqs,
                      "slope": float(slope_per_sample[j] / dt), "n": n})
    xs = line.copy()
    xs[1:-1] += idst(coef, type=1, norm="ortho", axis=0)
    return xs, infos


def _savgol_window(cutoff_hz: float, dt: float, polyorder: int, n: int) -> int:
    """Odd window (samples) whose −3 dB frequency is ``cutoff_hz`` (Schafer 2011)."""
    wc = 2 * np.pi * cutoff_hz * dt  # rad/sample
    # ω_c ≈ (N + 1) / (3.2 M − 4.6) for half-width M, order N.
    half = int(round(((polyorder + 1) / max(wc, 1e-6) + 4.6) / 3.2)) if wc > 0 else n
    half = max(half, (polyorder + 2) // 2)
    win = 2 * half + 1
    return int(min(win, n if n % 2 else n - 1))


def smooth(x: np.ndarray, dt: float, method: str = "fourier", *, window_s: float | None = None,
           polyorder: int = 3, cutoff_hz: float | None = None,
           noise_fraction: float = 0.5) -> tuple[np.ndarray, dict[str, Any]]:
    """Smooth signal(s) with the noise level estimated from the data.

    Parameters
    ----------
    x : array_like, shape (N,) or (N, p)
        Uniformly sampled signal(s), time along axis 0, any unit ``[x]``.
    dt : float
        Sample interval, s.
    method : {"fourier", "savgol"}
        Global Fourier / Wiener smoothing (default) or Savitzky–Golay.
    window_s : float, optional
        Savitzky–Golay window length, s; default from the Fourier cut-off.
    polyorder : int
        Savitzky–Golay polynomial order.
    cutoff_hz : float, optional
        Impose the cut-off frequency, Hz, instead of choosing it from the data.
    noise_fraction : float
        Upper fraction of the spectrum used for the noise estimate.

    Returns
    -------
    x_smooth : numpy.ndarray
        Same shape as ``x``, ``[x]``.
    info : dict
        ``method``, ``noise_std`` (per-sample σ, ``[x]``; an array for 2-D
        input), ``cutoff_hz``; Savitzky–Golay adds ``window`` (samples) and
        ``polyorder``; Fourier adds the filter details (1-D input only).

    Raises
    ------
    ConfigError
        Unknown method or bad window / order.
    EstimationError
        Too few samples, non-finite values, bad ``dt``.
    """
    if method not in SMOOTHING_METHODS:
        raise ConfigError(f"estimation.smoothing must be one of {SMOOTHING_METHODS}, got {method!r}")
    if not 0 < noise_fraction < 1:
        raise ConfigError(f"smoothing: noise_fraction must be in (0, 1), got {noise_fraction!r}")
    arr = _check(x, dt)
    one_d = arr.ndim == 1
    cols = arr.reshape(arr.shape[0], -1)
    out, infos = fourier_smoothing_columns(cols, dt, noise_fraction, cutoff_hz)
    if method == "savgol":  # the Fourier pass gave each column's cut-off, hence its window
        from scipy.signal import savgol_filter

        for j, info in enumerate(list(infos)):
            if window_s is not None:
                if not window_s > 0:
                    raise ConfigError(f"smoothing: window_s must be positive, got {window_s!r}")
                win = int(round(window_s / dt)) | 1
            else:
                win = _savgol_window(info["cutoff_hz"], dt, polyorder, cols.shape[0])
            if not 0 <= polyorder < win or win > cols.shape[0]:
                raise ConfigError(f"smoothing: Savitzky–Golay needs polyorder < window <= N, got polyorder "
                                  f"{polyorder}, window {win}, N {cols.shape[0]}")
            out[:, j] = savgol_filter(cols[:, j], win, polyorder, mode="interp")
            infos[j] = {"method": "savgol", "noise_std": info["noise_std"], "cutoff_hz": info["cutoff_hz"],
                        "window": win, "polyorder": polyorder}
    if one_d:
        return out[:, 0], infos[0]
    summary = {"method": method, "noise_std": np.array([i["noise_std"] for i in infos]),
               "cutoff_hz": np.array([i["cutoff_hz"] for i in infos])}
    if method == "savgol":
        summary["window"] = np.array([i["window"] for i in infos])
        summary["polyorder"] = polyorder
    return out.reshape(arr.shape), summary
