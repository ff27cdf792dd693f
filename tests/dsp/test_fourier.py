"""Finite Fourier transform against closed-form integrals at off-grid frequencies."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.dsp.fourier import fourier_transform, quadrature_weights
from fdtool.errors import ConfigError, EstimationError

DT = 0.02
N = 751  # T = 15 s
T = (N - 1) * DT
# Off-grid frequencies (the FFT grid is k/(N dt)), evenly spaced for the chirp-z path.
F = np.linspace(0.1037, 2.0371, 97)
W = 2 * np.pi * F


def _sin_transform(w0: float, phi: float, w: np.ndarray, T: float) -> np.ndarray:
    """∫₀ᵀ sin(w0 t + phi) e^{−jwt} dt in closed form."""
    def e(a: np.ndarray) -> np.ndarray:
        return (np.exp(1j * a * T) - 1) / (1j * a)
    return (np.exp(1j * phi) * e(w0 - w) - np.exp(-1j * phi) * e(-w0 - w)) / 2j


def _ramp_transform(w: np.ndarray, T: float) -> np.ndarray:
    """∫₀ᵀ t e^{−jwt} dt in closed form."""
    return (np.exp(-1j * w * T) * (1 + 1j * w * T) - 1) / w ** 2


@pytest.mark.parametrize("method", ["chirpz", "direct"])
def test_sinusoid_matches_closed_form(method: str) -> None:
    t = np.arange(N) * DT
    x = 1.7 * np.sin(2 * np.pi * 0.43 * t + 0.3)
    exact = 1.7 * _sin_transform(2 * np.pi * 0.43, 0.3, W, T)
    err = np.max(np.abs(fourier_transform(x, DT, F, method=method) - exact)) / np.max(np.abs(exact))
    assert err < 3e-7
    # The plain sum of seed 000 eq. 4 is much worse: the end corrections matter.
    plain = fourier_transform(x, DT, F, method=method, end_correction=False)
    assert np.max(np.abs(plain - exact)) / np.max(np.abs(exact)) > 100 * err


def test_cubic_correction_is_fourth_order() -> None:
    errs = []
    for dt in (0.04, 0.02, 0.01):
        n = int(round(T / dt)) + 1
        t = np.arange(n) * dt
        x = np.sin(2 * np.pi * 0.43 * t + 0.3)
        exact = _sin_transform(2 * np.pi * 0.43, 0.3, W, T)
        errs.append(np.max(np.abs(fourier_transform(x, dt, F) - exact)))
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all(ratios > 12)  # 16 for O(dt⁴)


@pytest.mark.parametrize("corr", [True, "trapezoid"])
def test_ramp_is_exact(corr: bool | str) -> None:
    # Both the cubic and the linear interpolant reproduce a ramp exactly.
    t = np.arange(N) * DT
    X = fourier_transform(3.0 * t - 1.0, DT, F, end_correction=corr)
    exact = 3.0 * _ramp_transform(W, T) - (1 - np.exp(-1j * W * T)) / (1j * W)
    assert np.max(np.abs(X - exact)) / np.max(np.abs(exact)) < 1e-11


def test_nonuniform_frequencies_and_columns() -> None:
    t = np.arange(N) * DT
    f = np.array([0.05, 0.311, 0.9, 1.77, 3.3])
    x = np.column_stack([t, np.sin(2 * np.pi * 0.43 * t + 0.3)])
    X = fourier_transform(x, DT, f)  # chirpz falls back to direct
    w = 2 * np.pi * f
    assert X.shape == (5, 2)
    np.testing.assert_allclose(X[:, 0], _ramp_transform(w, T), rtol=1e-11)
    np.testing.assert_allclose(X[:, 1], _sin_transform(2 * np.pi * 0.43, 0.3, w, T), rtol=2e-6, atol=1e-8)


def test_small_theta_series_is_continuous() -> None:
    # Frequencies straddling the switch between the series and the closed form
    # (θ = ω dt = 0.05) must give a smooth transform of a smooth signal.
    dt = 0.01
    t = np.arange(1001) * dt
    f = np.linspace(0.5, 1.1, 61)  # θ from 0.031 to 0.069
    X = fourier_transform(np.exp(-t) * np.cos(3 * t), dt, f, method="direct")
    a, w = 1.0, 2 * np.pi * f
    Tt = t[-1]

    def piece(c: complex) -> np.ndarray:
        return (1 - np.exp(-(c + 1j * w) * Tt)) / (c + 1j * w)
    err = X - 0.5 * (piece(a - 3j) + piece(a + 3j))
    assert np.max(np.abs(err)) < 2e-8  # O((ω dt)⁴) discretisation error
    # ... which varies smoothly with frequency: no jump where the weights switch.
    assert np.max(np.abs(np.diff(err, 2))) < 1e-9


def test_quadrature_weights_match_transform() -> None:
    rng = np.random.default_rng(1)
    x = rng.standard_normal(40)
    K = quadrature_weights(40, 0.1, [0.3, 0.7])
    np.testing.assert_allclose(K @ x, fourier_transform(x, 0.1, [0.3, 0.7]), rtol=1e-12)


def test_bad_input() -> None:
    with pytest.raises(EstimationError, match="NaN"):
        fourier_transform(np.array([1.0, np.nan, 2, 3, 4]), 0.1, [0.5])
    with pytest.raises(EstimationError, match="dt"):
        fourier_transform(np.ones(10), 0.0, [0.5])
    with pytest.raises(EstimationError, match="samples"):
        fourier_transform(np.ones(3), 0.1, [0.5])
    with pytest.raises(EstimationError, match="non-negative"):
        fourier_transform(np.ones(10), 0.1, [-0.5])
    with pytest.raises(ConfigError, match="method"):
        fourier_transform(np.ones(10), 0.1, [0.5], method="fft")
    with pytest.raises(ConfigError, match="end_correction"):
        fourier_transform(np.ones(10), 0.1, [0.5], end_correction="simpson")


def test_zoh_transform_of_held_steps() -> None:
    # A doublet held between samples: x = 1 on [1, 1.5), −1 on [1.5, 2), else 0.
    t = np.arange(N) * DT
    k = np.round(t / DT)
    x = np.where((k >= 50) & (k < 75), 1.0, 0.0) - np.where((k >= 75) & (k < 100), 1.0, 0.0)

    def box(a: float, b: float) -> np.ndarray:
        return (np.exp(-1j * W * a) - np.exp(-1j * W * b)) / (1j * W)
    exact = box(1.0, 1.5) - box(1.5, 2.0)
    for method in ("chirpz", "direct"):
        np.testing.assert_allclose(fourier_transform(x, DT, F, method=method, end_correction="zoh"), exact,
                                   rtol=1e-10, atol=1e-13)
    # Read as a smooth signal the same samples describe steps dt/2 earlier.
    smooth = fourier_transform(x, DT, F)
    shifted = box(1.0 - DT / 2, 1.5 - DT / 2) - box(1.5 - DT / 2, 2.0 - DT / 2)
    assert np.max(np.abs(smooth - shifted)) < 0.05 * np.max(np.abs(smooth - exact))
