"""Step and sweep excitation signals: doublet, 3-2-1-1, pulse and frequency sweep.

One job: pure signal generators of a time array ``t`` (s), returning a
perturbation in the unit of ``amplitude`` (rad for surfaces), plus the argument
checks that the other input modules share.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ...errors import ConfigError

_DEG = math.pi / 180.0


def _as_time(t: np.ndarray) -> np.ndarray:
    tt = np.asarray(t, dtype=np.float64)
    if tt.ndim != 1:
        raise ConfigError(f"input time array must be 1-D, got shape {tt.shape}")
    return tt


def _check_positive(name: str, value: float) -> float:
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise ConfigError(f"input {name} must be a positive number, got {value!r}")
    return v


def _steps(t: np.ndarray, t_start: float, widths: Sequence[float], levels: Sequence[float]) -> np.ndarray:
    """Piecewise-constant signal: ``levels[i]`` on ``[edge_i, edge_i+1)`` from ``t_start``.

    Half-open intervals make every sample belong to exactly one step, so the
    levels are exact and the switch times are at the sample at or after each edge.
    """
    u = np.zeros_like(t)
    edge = float(t_start)
    for w, lev in zip(widths, levels):
        m = (t >= edge) & (t < edge + w)
        u[m] = lev
        edge += w
    return u


def doublet(t: np.ndarray, t_start: float, width_s: float, amplitude: float) -> np.ndarray:
    """Doublet: ``+amplitude`` for ``width_s``, then ``-amplitude`` for ``width_s``.

    Parameters
    ----------
    t : numpy.ndarray
        Time, s.
    t_start : float
        Start of the doublet, s.
    width_s : float
        Duration of each half, s (total ``2 * width_s``).
    amplitude : float
        Level of the first half (rad for a surface); the second is its negative.

    Returns
    -------
    numpy.ndarray
        Perturbation, same unit as ``amplitude``; zero outside ``[t_start, t_start + 2 width_s)``.
    """
    tt = _as_time(t)
    w = _check_positive("doublet width", width_s)
    return _steps(tt, t_start, (w, w), (amplitude, -amplitude))


def three_two_one_one(t: np.ndarray, t_start: float, dt_s: float, amplitude: float) -> np.ndarray:
    """3-2-1-1: alternating steps of 3, 2, 1 and 1 units ``dt_s``, starting positive.

    Parameters
    ----------
    t : numpy.ndarray
        Time, s.
    t_start : float
        Start, s.
    dt_s : float
        Unit step duration, s (total ``7 * dt_s``).
    amplitude : float
        Step level (rad for a surface): ``+A, -A, +A, -A``.

    Returns
    -------
    numpy.ndarray
        Perturbation, same unit as ``amplitude``.
    """
    tt = _as_time(t)
    d = _check_positive("3-2-1-1 dt", dt_s)
    return _steps(tt, t_start, (3 * d, 2 * d, d, d), (amplitude, -amplitude, amplitude, -amplitude))


def pulse(t: np.ndarray, t_start: float, width_s: float, amplitude: float) -> np.ndarray:
    """Rectangular pulse of ``amplitude`` for ``width_s`` from ``t_start``.

    Parameters
    ----------
    t : numpy.ndarray
        Time, s.
    t_start, width_s : float
        Start and duration, s.
    amplitude : float
        Level (rad for a surface).

    Returns
    -------
    numpy.ndarray
        Perturbation, same unit as ``amplitude``.
    """
    tt = _as_time(t)
    w = _check_positive("pulse width", width_s)
    return _steps(tt, t_start, (w,), (amplitude,))


def frequency_sweep(
    t: np.ndarray,
    t_start: float,
    duration_s: float,
    f0_hz: float,
    f1_hz: float,
    amplitude: float,
    kind: str = "linear",
) -> np.ndarray:
    """Constant-amplitude frequency sweep (chirp) from ``f0_hz`` to ``f1_hz``.

    The instantaneous frequency rises linearly (``kind="linear"``) or
    exponentially (``kind="log"``) in time; the signal starts at zero (sine).

    Parameters
    ----------
    t : numpy.ndarray
        Time, s.
    t_start, duration_s : float
        Start and length of the sweep, s.
    f0_hz, f1_hz : float
        Start and end frequency, Hz (positive).
    amplitude : float
        Amplitude (rad for a surface).
    kind : {"linear", "log"}
        Frequency law.

    Returns
    -------
    numpy.ndarray
        Perturbation, zero outside ``[t_start, t_start + duration_s)``.
    """
    tt = _as_time(t)
    T = _check_positive("sweep duration", duration_s)
    f0 = _check_positive("sweep f0", f0_hz)
    f1 = _check_positive("sweep f1", f1_hz)
    tau = tt - float(t_start)
    m = (tau >= 0) & (tau < T)
    x = tau[m]
    if kind == "linear":
        phase = 2 * np.pi * (f0 * x + 0.5 * (f1 - f0) * x**2 / T)
    elif kind == "log":
        if f1 == f0:
            phase = 2 * np.pi * f0 * x
        else:
            k = math.log(f1 / f0) / T
            phase = 2 * np.pi * f0 * (np.expm1(k * x)) / k
    else:
        raise ConfigError(f"sweep kind must be 'linear' or 'log', got {kind!r}")
    u = np.zeros_like(tt)
    u[m] = amplitude * np.sin(phase)
    return u
