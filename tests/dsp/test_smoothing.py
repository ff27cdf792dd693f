"""Global Fourier / Savitzky–Golay smoothing and smoothed differentiation."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.dsp.differentiate import derivative
from fdtool.dsp.smoothing import smooth
from fdtool.errors import ConfigError, EstimationError

DT = 0.02
T = np.arange(1500) * DT


def _signal() -> tuple[np.ndarray, np.ndarray]:
    """A pitch-rate-like signal (rad/s) with a trend, and its exact derivative (rad/s²)."""
    w1, w2 = 2 * np.pi * 0.5, 2 * np.pi * 0.13
    e = np.exp(-0.3 * T)
    q = 0.1 * e * np.sin(w1 * T) + 0.05 * np.sin(w2 * T + 1) + 0.02 * T / 30
    qd = 0.1 * e * (-0.3 * np.sin(w1 * T) + w1 * np.cos(w1 * T)) + 0.05 * w2 * np.cos(w2 * T + 1) + 0.02 / 30
    return q, qd


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(a ** 2)))


@pytest.mark.parametrize("sigma", [0.001, 0.005])
def test_fourier_smoothing_estimates_noise_and_removes_it(sigma: float) -> None:
    q, _ = _signal()
    x = q + sigma * np.random.default_rng(0).standard_normal(T.size)
    xs, info = smooth(x, DT)
    assert info["noise_std"] == pytest.approx(sigma, rel=0.1)
    assert 0.3 < info["cutoff_hz"] < 3.0  # signal up to ~0.5 Hz, white noise above
    assert _rms(xs - q) < 0.3 * sigma
    assert xs[0] == x[0] and xs[-1] == x[-1]  # the end-point line is kept


def test_noise_free_signal_passes_through() -> None:
    q, _ = _signal()
    xs, info = smooth(q, DT)
    assert info["noise_std"] < 1e-5
    assert _rms(xs - q) < 1e-6


def test_savgol_window_from_the_data() -> None:
    q, _ = _signal()
    x = q + 0.005 * np.random.default_rng(1).standard_normal(T.size)
    xs, info = smooth(x, DT, method="savgol")
    assert info["window"] % 2 == 1 and info["window"] > 5
    assert _rms(xs - q) < 0.5 * 0.005
    xs2, info2 = smooth(x, DT, method="savgol", window_s=0.5)
    assert info2["window"] == 25


def test_two_d_input_column_wise() -> None:
    q, _ = _signal()
    rng = np.random.default_rng(2)
    X = np.column_stack([q + 0.001 * rng.standard_normal(T.size), 2 * q + 0.004 * rng.standard_normal(T.size)])
    xs, info = smooth(X, DT)
    assert xs.shape == X.shape
    np.testing.assert_allclose(info["noise_std"], [0.001, 0.004], rtol=0.15)
    np.testing.assert_allclose(derivative(X, DT)[:, 0], derivative(X[:, 0], DT))


def test_derivative_accuracy_ranking() -> None:
    q, qd = _signal()
    sigma = 0.002
    x = q + sigma * np.random.default_rng(3).standard_normal(T.size)
    inner = slice(50, -50)
    err = {m: _rms((derivative(x, DT, m) - qd)[inner]) for m in ("fourier", "savgol", "central3")}
    # Central differences amplify the noise by ~1/(√2 dt); the smoothed derivatives do not.
    assert err["central3"] == pytest.approx(sigma / (np.sqrt(2) * DT), rel=0.15)
    assert err["fourier"] < 0.05 * err["central3"]
    assert err["savgol"] < 0.25 * err["central3"]
    # Relative to the signal's derivative (≈0.2 rad/s² peak): a few per cent.
    assert err["fourier"] < 0.01


def test_derivative_noise_free_is_accurate() -> None:
    q, qd = _signal()
    inner = slice(50, -50)
    assert _rms((derivative(q, DT, "fourier") - qd)[inner]) < 1e-5
    assert _rms((derivative(q, DT, "central3") - qd)[inner]) < 1e-4  # O(dt²)
    # A straight line is differentiated exactly.
    np.testing.assert_allclose(derivative(3.0 * T - 2.0, DT), 3.0, rtol=1e-10)


def test_bad_input() -> None:
    with pytest.raises(ConfigError, match="smoothing"):
        smooth(np.ones(100), DT, method="kalman")
    with pytest.raises(ConfigError, match="derivative method"):
        derivative(np.ones(100), DT, method="spline")
    with pytest.raises(EstimationError, match="NaN"):
        smooth(np.r_[np.ones(50), np.nan], DT)
    with pytest.raises(EstimationError, match="samples"):
        derivative(np.ones(5), DT)
    with pytest.raises(EstimationError, match="dt"):
        smooth(np.ones(100), -1.0)
    with pytest.raises(ConfigError, match="polyorder"):
        derivative(np.ones(100), DT, method="savgol", polyorder=0)  # a slope needs a line at least
    with pytest.raises(ConfigError, match="ends"):
        smooth(np.ones(100), DT, ends="mirror")
    with pytest.raises(ConfigError, match="window_s"):
        smooth(np.ones(100), DT, method="savgol", window_s=0.0)
