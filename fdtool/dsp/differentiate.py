"""Numerical differentiation of measured signals (angular accelerations from rates).

Differentiating a measured signal amplifies its noise by ω, so a derivative comes
from a smoothed signal.  :func:`smooth_differentiate` does both steps for one
segment, the way an equation-error analysis prepares its outputs: the signal is
smoothed by ``smoothing`` (:mod:`fdtool.dsp.smoothing`), and the differentiator
acts on the smoothed signal:

``fourier``
    The derivative of the global Fourier (Wiener) smoothed signal, analytically: the
    sine series becomes a cosine series, plus the slope of the end line, so there is
    no finite-difference error on top of the smoothing.  After ``fourier`` or
    ``sidpac`` smoothing the smoothed signal *is* such a series and this is its exact
    derivative (SIDPAC's ``compzsd`` for ``sidpac``); after any other smoothing the
    smoothed signal is Fourier-smoothed once more and differentiated.
``savgol``
    Local polynomial (Savitzky–Golay) derivative of the smoothed signal; the window,
    unless given, from the Fourier cut-off of the measured signal.  Window 5 and
    order 2 is SIDPAC's ``deriv`` (its end formulas are the same fits' slopes).
``central3``, ``central5``, ``central17``
    Central-difference stencils with the legacy end rules
    (:mod:`fdtool.dsp.stencils`); they do not smooth, so they belong after a smoother
    (``spencer`` + ``central17`` is the ATTAS recipe).

:func:`derivative` is the differentiator alone, on the signal as given (no prior
smoothing).  The frequency-domain method needs none of this: there a derivative is
jω times the transform.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ConfigError
from .smoothing import SMOOTHING_METHODS, _check, _savgol_length, smooth_columns
from .stencils import central3, central5, central17
from .wiener import END_RULES, fourier_smoothing_columns, sine_series_derivative

__all__ = ["derivative", "smooth_differentiate", "fourier_derivative_columns", "DERIVATIVE_METHODS"]

DERIVATIVE_METHODS = ("fourier", "savgol", "central3", "central5", "central17")

_STENCILS = {"central3": central3, "central5": central5, "central17": central17}


def _series_derivative(infos: list[dict[str, Any]], dt: float) -> np.ndarray:
    coef = np.column_stack([i["coef"] for i in infos])
    return sine_series_derivative(coef, np.array([i["slope"] for i in infos]), dt)


def fourier_derivative_columns(X: np.ndarray, dt: float, noise_fraction: float = 0.5,
                               cutoff_hz: float | None = None,
                               ends: str = "robust") -> tuple[np.ndarray, np.ndarray]:
    """The Fourier-smoothed signals and their analytic derivatives, columns of ``X`` (N, p) at once.

    One smoothing pass (:func:`fdtool.dsp.wiener.fourier_smoothing_columns`) gives both:
    the smoothed signal is the sine series plus the end line, its derivative the
    cosine series plus the line's slope.

    Returns
    -------
    x_smooth, x_dot : numpy.ndarray, shape (N, p)
        ``[x]`` and ``[x]/s``.
    """
    xs, infos = fourier_smoothing_columns(X, dt, noise_fraction, cutoff_hz, ends)
    return xs, _series_derivative(infos, dt)


def _check_options(smoothing: str, differentiation: str, noise_fraction: float, ends: str) -> None:
    if smoothing not in SMOOTHING_METHODS:
        raise ConfigError(f"estimation.smoothing must be one of {', '.join(SMOOTHING_METHODS)}, got {smoothing!r}")
    if differentiation not in DERIVATIVE_METHODS:
        raise ConfigError(f"estimation.differentiation must be one of {', '.join(DERIVATIVE_METHODS)}, "
                          f"got {differentiation!r}")
    if not 0 < noise_fraction < 1:
        raise ConfigError(f"smoothing: noise_fraction must be in (0, 1), got {noise_fraction!r}")
    if ends not in END_RULES:
        raise ConfigError(f"smoothing: ends must be one of {', '.join(END_RULES)}, got {ends!r}")


def smooth_differentiate(x: np.ndarray, dt: float, smoothing: str = "fourier", differentiation: str = "fourier", *,
                         window_s: float | None = None, polyorder: int = 3, cutoff_hz: float | None = None,
                         noise_fraction: float = 0.5,
                         ends: str = "robust") -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
    """Smooth the signal(s) of one segment and differentiate the smoothed signal(s).

    Parameters
    ----------
    x : array_like, shape (N,) or (N, p)
        Uniformly sampled signal(s) of one segment, time along axis 0, ``[x]``; N ≥ 8.
    dt : float
        Sample interval, s.
    smoothing : {"fourier", "sidpac", "spencer", "savgol", "none"}
        Smoother (:func:`fdtool.dsp.smoothing.smooth`).
    differentiation : {"fourier", "savgol", "central3", "central5", "central17"}
        Differentiator (module notes).
    window_s : float, optional
        Savitzky–Golay window, s, for the ``savgol`` smoother and differentiator
        (default from the Fourier cut-off of the measured signal).
    polyorder : int
        Savitzky–Golay polynomial order (≥ 1 for the differentiator).
    cutoff_hz : float, optional
        Impose the Fourier cut-off, Hz.
    noise_fraction : float
        Upper fraction of the spectrum used for the Fourier noise estimate.
    ends : {"robust", "raw"}
        End values of the Fourier smoothing (:mod:`fdtool.dsp.wiener`).

    Returns
    -------
    x_smooth : numpy.ndarray
        Smoothed signal(s), same shape as ``x``, ``[x]``.
    x_dot : numpy.ndarray
        Derivative(s), same shape, ``[x]/s``.
    infos : list of dict
        The smoother's info per column (:func:`fdtool.dsp.smoothing.smooth_columns`).

    Raises
    ------
    ConfigError
        Unknown method or bad Savitzky–Golay settings.
    EstimationError
        Too few samples, non-finite values, bad ``dt``.
    """
    _check_options(smoothing, differentiation, noise_fraction, ends)
    arr = _check(x, dt)
    X = arr.reshape(arr.shape[0], -1)
    xs, infos = smooth_columns(X, dt, smoothing, window_s=window_s, polyorder=polyorder, cutoff_hz=cutoff_hz,
                               noise_fraction=noise_fraction, ends=ends)
    if differentiation == "fourier":
        if smoothing in ("fourier", "sidpac"):  # the smoothed signal is a sine series: differentiate it exactly
            xd = _series_derivative(infos, dt)
        else:
            xd = fourier_derivative_columns(xs, dt, noise_fraction, cutoff_hz, ends)[1]
    elif differentiation == "savgol":
        from scipy.signal import savgol_filter

        if window_s is None:  # the window follows the noise of the measured signal
            cut = ([i["cutoff_hz"] for i in infos] if smoothing in ("fourier", "savgol") else
                   [i["cutoff_hz"] for i in fourier_smoothing_columns(X, dt, noise_fraction, cutoff_hz, ends)[1]])
        else:
            cut = [0.0] * X.shape[1]
        xd = np.empty_like(xs)
        for j in range(X.shape[1]):
            win = _savgol_length(window_s, dt, cut[j], polyorder, X.shape[0], 1, "differentiation")
            xd[:, j] = savgol_filter(xs[:, j], win, polyorder, deriv=1, delta=dt, mode="interp")
    else:
        xd = _STENCILS[differentiation](xs, dt)
    return xs.reshape(arr.shape), xd.reshape(arr.shape), infos


def derivative(x: np.ndarray, dt: float, method: str = "fourier", *, window_s: float | None = None,
               polyorder: int = 3, cutoff_hz: float | None = None, noise_fraction: float = 0.5,
               ends: str = "robust") -> np.ndarray:
    """Time derivative of noisy, uniformly sampled signal(s), by ``method`` alone (no prior smoothing).

    Parameters
    ----------
    x : array_like, shape (N,) or (N, p)
        Signal(s), time along axis 0 (e.g. ``p q r`` in rad/s); N ≥ 8.
    dt : float
        Sample interval, s.
    method : {"fourier", "savgol", "central3", "central5", "central17"}
        See the module notes; ``fourier`` and ``savgol`` smooth as they differentiate,
        the stencils do not.
    window_s, polyorder, cutoff_hz, noise_fraction, ends
        As in :func:`smooth_differentiate`.

    Returns
    -------
    numpy.ndarray
        Same shape as ``x``, in ``[x]/s`` (rad/s² for rates in rad/s).  Errors are raised
        as by :func:`smooth_differentiate`.
    """
    if method not in DERIVATIVE_METHODS:
        raise ConfigError(f"derivative method must be one of {', '.join(DERIVATIVE_METHODS)}, got {method!r}")
    return smooth_differentiate(x, dt, "none", method, window_s=window_s, polyorder=polyorder, cutoff_hz=cutoff_hz,
                                noise_fraction=noise_fraction, ends=ends)[1]
