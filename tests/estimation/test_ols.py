"""Least squares kernel: exactness, covariance estimates, statistics, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.errors import EstimationError
from fdtool.estimation.ols import colored_middle, ols, residual_autocorrelation, stack_segments


def _design(n: int = 500, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.02
    return np.column_stack([np.sin(1.3 * t), np.cos(0.7 * t) + 0.1 * rng.standard_normal(n), np.ones(n)])


def test_noise_free_returns_truth_to_machine_precision() -> None:
    X = _design()
    theta = np.array([-0.4, 2.5, 0.03])
    fit = ols(X, X @ theta)
    np.testing.assert_allclose(fit.theta, theta, rtol=0, atol=1e-13)
    assert fit.r2 == pytest.approx(1.0, abs=1e-12)
    assert fit.s2 < 1e-25


def test_white_noise_conventional_and_colored_agree_with_closed_form() -> None:
    rng = np.random.default_rng(1)
    X = _design(2000)
    z = X @ np.array([1.0, -2.0, 0.5]) + 0.1 * rng.standard_normal(2000)
    fit = ols(X, z)
    XtXi = np.linalg.inv(X.T @ X)
    np.testing.assert_allclose(fit.cov_conventional, fit.s2 * XtXi, rtol=1e-10)
    # white residuals: the corrected errors are close to the conventional ones
    ratio = fit.stderr_colored / fit.stderr_conventional
    assert np.all((ratio > 0.6) & (ratio < 1.6)), ratio


def test_colored_middle_equals_double_sum() -> None:
    rng = np.random.default_rng(2)
    X = rng.standard_normal((60, 3))
    v = np.convolve(rng.standard_normal(80), np.ones(8) / 8, "same")[:60]
    R = residual_autocorrelation(v)
    brute = np.zeros((3, 3))
    for i in range(60):
        for j in range(60):
            brute += np.outer(X[i], X[j]) * R[abs(i - j)]
    np.testing.assert_allclose(colored_middle(X, v), brute, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(R[0], v @ v / 60)
    np.testing.assert_allclose(R[5], v[:-5] @ v[5:] / 60)


def test_colored_residuals_inflate_the_corrected_errors() -> None:
    rng = np.random.default_rng(3)
    n = 1500
    X = _design(n)
    e = np.zeros(n)
    w = rng.standard_normal(n)
    for k in range(1, n):
        e[k] = 0.97 * e[k - 1] + w[k]
    fit = ols(X, X @ np.array([1.0, -2.0, 0.5]) + 0.01 * e)
    assert np.all(fit.stderr_colored[:2] > 2.0 * fit.stderr_conventional[:2])


def test_statistics() -> None:
    rng = np.random.default_rng(4)
    X = _design(400)
    z = X @ np.array([1.0, -2.0, 0.5]) + 0.2 * rng.standard_normal(400)
    fit = ols(X, z)
    sse = fit.residuals @ fit.residuals
    assert fit.dof == 397 and fit.n == 400
    assert fit.r2 == pytest.approx(1 - sse / np.sum((z - z.mean()) ** 2))
    assert fit.pse == pytest.approx(sse / 400 + np.var(z) * 3 / 400)
    assert 1.0 <= fit.condition_number < 10.0
    assert fit.correlation.shape == (3, 3) and fit.correlation[0, 0] == pytest.approx(1.0)


def test_segments_get_own_bias_and_local_correction() -> None:
    rng = np.random.default_rng(5)
    Xa, Xb = rng.standard_normal((300, 2)), rng.standard_normal((200, 2))
    th = np.array([0.7, -1.1])
    X, z, sl = stack_segments([Xa, Xb], [Xa @ th + 0.2, Xb @ th - 0.3])
    assert X.shape == (500, 4) and sl[1] == slice(300, 500)
    fit = ols(X, z, sl)
    np.testing.assert_allclose(fit.theta, [0.7, -1.1, 0.2, -0.3], atol=1e-12)


@pytest.mark.parametrize("X, z, match", [
    (np.ones((3, 4)), np.ones(3), "not enough"),
    (np.column_stack([np.arange(10.0), 2 * np.arange(10.0)]), np.ones(10), "linearly dependent"),
    (np.column_stack([np.arange(10.0), np.zeros(10)]), np.ones(10), "identically zero"),
    (np.column_stack([np.arange(10.0), np.full(10, np.nan)]), np.ones(10), "NaN"),
    (np.ones((10, 2)), np.ones(9), "does not match"),
])
def test_bad_input(X: np.ndarray, z: np.ndarray, match: str) -> None:
    with pytest.raises(EstimationError, match=match):
        ols(X, z)
