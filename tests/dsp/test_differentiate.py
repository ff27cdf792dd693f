"""Smoothing then differentiating one segment: which differentiator acts on what, and closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.dsp.differentiate import (DERIVATIVE_METHODS, derivative, fourier_derivative_columns,
                                      smooth_differentiate)
from fdtool.dsp.smoothing import SMOOTHING_METHODS, smooth
from fdtool.dsp.stencils import central5, central17, spencer15
from fdtool.errors import ConfigError

DT = 0.04


def _noisy(seed: int = 0, n: int = 400) -> np.ndarray:
    t = np.arange(n) * DT
    x = 0.05 * np.sin(2 * np.pi * 0.3 * t) + 0.01 * np.cos(1.7 * t)
    return np.column_stack([x, -2 * x]) + 1e-3 * np.random.default_rng(seed).standard_normal((n, 2))


def test_the_attas_recipe_is_spencer_then_17_points() -> None:
    X = _noisy()
    xs, xd, _ = smooth_differentiate(X, DT, "spencer", "central17")
    np.testing.assert_array_equal(xs, spencer15(X))
    np.testing.assert_array_equal(xd, central17(spencer15(X), DT))


def test_fourier_differentiator_after_fourier_smoothing_is_its_series_derivative() -> None:
    X = _noisy(1)
    xs, xd, _ = smooth_differentiate(X, DT)
    xs2, xd2 = fourier_derivative_columns(X, DT)
    np.testing.assert_array_equal(xs, xs2)
    np.testing.assert_array_equal(xd, xd2)
    # after a smoother that is not a sine series, the smoothed signal is Fourier smoothed again
    xs3, xd3, _ = smooth_differentiate(X, DT, "spencer", "fourier")
    np.testing.assert_array_equal(xd3, fourier_derivative_columns(spencer15(X), DT)[1])


def test_stencil_acts_on_the_smoothed_signal() -> None:
    X = _noisy(2)
    for smoothing in SMOOTHING_METHODS:
        xs, xd, _ = smooth_differentiate(X, DT, smoothing, "central5")
        np.testing.assert_allclose(xs, smooth(X, DT, smoothing)[0], rtol=0, atol=0)
        np.testing.assert_array_equal(xd, central5(xs, DT))
    xs, xd, _ = smooth_differentiate(X, DT, "none", "central5")
    np.testing.assert_array_equal(xs, X)


def test_savgol_5_2_is_sidpacs_deriv() -> None:
    """Window 5, order 2: the five-point quadratic fit whose end formulas SIDPAC's deriv writes out."""
    x = np.random.default_rng(3).standard_normal(30)
    d = derivative(x, DT, "savgol", window_s=5 * DT, polyorder=2)
    ref = np.empty(30)
    ref[2:-2] = (-2 * x[:-4] - x[1:-3] + x[3:-1] + 2 * x[4:]) / (10 * DT)
    ref[0] = (-54 * x[0] + 13 * x[1] + 40 * x[2] + 27 * x[3] - 26 * x[4]) / (70 * DT)
    ref[1] = (-34 * x[0] + 3 * x[1] + 20 * x[2] + 17 * x[3] - 6 * x[4]) / (70 * DT)
    ref[-2] = (34 * x[-1] - 3 * x[-2] - 20 * x[-3] - 17 * x[-4] + 6 * x[-5]) / (70 * DT)
    ref[-1] = (54 * x[-1] - 13 * x[-2] - 40 * x[-3] - 27 * x[-4] + 26 * x[-5]) / (70 * DT)
    np.testing.assert_allclose(d, ref, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("method", DERIVATIVE_METHODS)
def test_every_differentiator_on_a_clean_sinusoid(method: str) -> None:
    t = np.arange(500) * DT
    w = 2 * np.pi * 0.25
    x, xd = np.sin(w * t), w * np.cos(w * t)
    d = derivative(x, DT, method, window_s=9 * DT if method == "savgol" else None)
    inner = slice(20, -20)
    # relative errors: 3-point (ω dt)²/6 = 6.6e-4, 5-point (ω dt)⁴/30 = 5.2e-7, 17-point the printed
    # coefficients' 2e-12; savgol (cubic, 9 points) 1e-5; Fourier 1.4e-5 (the Wiener filter of a
    # noise-free record still trims the leakage of the segment's end slopes)
    tol = {"central3": 7e-4, "savgol": 2e-5, "central5": 6e-7, "central17": 5e-12, "fourier": 2e-5}[method]
    np.testing.assert_allclose(d[inner], xd[inner], rtol=0, atol=tol * w)


def test_bad_options() -> None:
    X = _noisy()
    with pytest.raises(ConfigError, match="estimation.differentiation"):
        smooth_differentiate(X, DT, "fourier", "spline")
    with pytest.raises(ConfigError, match="estimation.smoothing"):
        smooth_differentiate(X, DT, "kalman", "fourier")
    with pytest.raises(ConfigError, match="window_s"):
        smooth_differentiate(X, DT, "none", "savgol", window_s=-1.0)
    with pytest.raises(ConfigError, match="polyorder"):
        smooth_differentiate(X, DT, "none", "savgol", window_s=3 * DT, polyorder=3)
