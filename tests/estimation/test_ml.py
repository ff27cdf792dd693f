"""The maximum-likelihood engine on problems with closed-form answers."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.errors import ConfigError, IdentifiabilityWarning
from fdtool.estimation.ml import MLSettings, colored_middle, invert_information, maximum_likelihood


class Regression:
    """y = X θ (a linear predictor): ML with R estimated is least squares, F⁻¹ its covariance."""

    def __init__(self, X, complex_=False):
        self.X = X
        self.n_free = X.shape[2]

    def predict(self, th):
        return [np.einsum("nip,p->ni", self.X, th)]

    def predict_with_jacobian(self, th):
        return self.predict(th), [self.X]


def test_colored_middle_equals_the_double_sum():
    rng = np.random.default_rng(1)
    for N in (7, 8, 31):
        J = rng.normal(size=(N, 2, 3))
        v = rng.normal(size=(N, 2))
        Ri = np.linalg.inv(np.array([[2.0, 0.3], [0.3, 1.0]]))

        def Rh(k):
            return sum(np.outer(v[t + k], v[t]) for t in range(max(0, -k), min(N, N - k))) / N

        M = sum(J[i].T @ Ri @ Rh(i - j) @ Ri @ J[j] for i in range(N) for j in range(N))
        np.testing.assert_allclose(colored_middle([J], [v], Ri), M, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("algorithm", ["gauss-newton", "levenberg-marquardt"])
def test_linear_problem_gives_least_squares_and_its_covariance(algorithm):
    rng = np.random.default_rng(2)
    N = 400
    X = rng.normal(size=(N, 1, 3))
    theta = np.array([1.0, -2.0, 0.5])
    y = X[:, 0] @ theta + 0.1 * rng.normal(size=N)
    fit = maximum_likelihood(Regression(X), [y[:, None]], np.zeros(3), settings=MLSettings(algorithm=algorithm))
    A = X[:, 0]
    ols = np.linalg.lstsq(A, y, rcond=None)[0]
    s2 = np.mean((y - A @ ols) ** 2)  # ML: divided by N
    np.testing.assert_allclose(fit.theta, ols, rtol=1e-8)
    np.testing.assert_allclose(fit.cov_crb, s2 * np.linalg.inv(A.T @ A), rtol=1e-6)
    assert fit.converged and fit.R[0, 0] == pytest.approx(s2, rel=1e-8)
    # white residuals: the coloured correction stays near the bound
    ratio = np.sqrt(np.diag(fit.cov_colored) / np.diag(fit.cov_crb))
    assert np.all((ratio > 0.7) & (ratio < 1.3))


def test_coloured_residuals_widen_the_correction():
    rng = np.random.default_rng(3)
    N = 2000
    t = np.arange(N) * 0.01
    X = np.column_stack([np.sin(0.5 * t), np.cos(0.3 * t)])[:, None, :]
    e = np.convolve(rng.normal(size=N + 200), np.ones(200) / 200 ** 0.5, "valid")[:N]  # strongly coloured
    y = X[:, 0] @ np.array([1.0, 2.0]) + 0.05 * e
    fit = maximum_likelihood(Regression(X), [y[:, None]], np.zeros(2))
    assert np.all(np.diag(fit.cov_colored) > 4 * np.diag(fit.cov_crb))


def test_bounds_hold_a_parameter_and_report_it():
    rng = np.random.default_rng(4)
    X = rng.normal(size=(300, 1, 2))
    y = X[:, 0] @ np.array([1.0, -0.5]) + 0.05 * rng.normal(size=300)
    fit = maximum_likelihood(Regression(X), [y[:, None]], np.array([0.5, 0.0]), lower=np.array([-np.inf, 0.0]),
                             upper=np.array([np.inf, 1.0]), names=["a", "b"])
    assert fit.theta[1] == 0.0 and fit.at_bounds == (False, True)
    assert np.isnan(fit.cov_crb[1, 1]) and np.isfinite(fit.cov_crb[0, 0])
    assert any("on a bound" in w for w in fit.warnings)


def test_complex_residuals_use_the_circular_information():
    """Frequency domain: Y = X θ with complex X and noise; F = 2 Re Σ Xᴴ R⁻¹ X."""
    rng = np.random.default_rng(5)
    M = 300
    X = (rng.normal(size=(M, 1, 2)) + 1j * rng.normal(size=(M, 1, 2)))
    th = np.array([0.7, -1.1])
    noise = 0.2 * (rng.normal(size=M) + 1j * rng.normal(size=M)) / np.sqrt(2)
    y = X[:, 0] @ th + noise
    fit = maximum_likelihood(Regression(X), [y[:, None]], np.zeros(2), colored=False)
    A = X[:, 0]
    ols = np.real(np.linalg.solve(A.conj().T @ A, A.conj().T @ y))
    # real parameters: the solution of the stacked real problem [Re; Im]
    Ar = np.vstack([A.real, A.imag])
    yr = np.concatenate([y.real, y.imag])
    ref = np.linalg.lstsq(Ar, yr, rcond=None)[0]
    np.testing.assert_allclose(fit.theta, ref, rtol=1e-8)
    s2 = np.mean(np.abs(y - A @ ref) ** 2)
    np.testing.assert_allclose(fit.cov_crb, np.linalg.inv(2 * np.real(A.conj().T @ A) / s2), rtol=1e-6)
    assert ols.shape == (2,)


def test_singular_information_is_an_identifiability_warning():
    F = np.array([[1.0, 1.0], [1.0, 1.0]])
    inv, notes = invert_information(F, ["a", "b"])
    assert any("not separately identifiable" in n for n in notes) and np.all(np.isfinite(inv))
    rng = np.random.default_rng(6)
    x = rng.normal(size=(100, 1, 1))
    X = np.concatenate([x, 2 * x], axis=2)  # two parameters, one direction
    y = x[:, 0, 0] + 0.1 * rng.normal(size=100)
    with pytest.warns(IdentifiabilityWarning, match="a and b are not separately identifiable"):
        maximum_likelihood(Regression(X), [y[:, None]], np.zeros(2), names=["a", "b"])


def test_settings_validation():
    for kw in ({"algorithm": "newton"}, {"noise": "white"}, {"tol": 0.0}, {"max_iter": -1}):
        with pytest.raises(ConfigError):
            MLSettings(**kw)
