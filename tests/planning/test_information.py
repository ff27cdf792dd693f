"""Closed-form checks of the design kernels: regressor responses, information, covariance, D/A criteria."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fdtool.planning.information import (covariance, criterion, criterion_weight, discretize, frequency_response,
                                         simulate_regressors, sinusoid_information, window_information)


def _first_order(a: float = 2.0, b: float = 3.0) -> tuple[np.ndarray, ...]:
    """ẋ = −a x + b u with regressors y = [x, u]."""
    return np.array([[-a]]), np.array([[b]]), np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]])


def test_frequency_response_of_a_first_order_system() -> None:
    a, b = 2.0, 3.0
    A, B, C, D = _first_order(a, b)
    f = np.array([0.0, 0.1, 0.5, 2.0])
    G = frequency_response(A, B, C, D, f)
    w = 2 * np.pi * f
    np.testing.assert_allclose(G[:, 0, 0], b / (a + 1j * w), rtol=1e-13)
    np.testing.assert_allclose(G[:, 1, 0], 1.0, rtol=0, atol=0)


def test_sinusoid_information_closed_form() -> None:
    a, b, amp, n = 2.0, 3.0, 0.7, 1000
    w = 2 * np.pi * 0.5
    G = b / (a + 1j * w)
    M = sinusoid_information(np.array([G, 1.0]), amp, n)
    # Σ x² = N a²|G|²/2, Σ x u = N a² Re(G)/2, Σ u² = N a²/2
    k = n * amp**2 / 2
    np.testing.assert_allclose(M, k * np.array([[b**2 / (a**2 + w**2), a * b / (a**2 + w**2)],
                                                [a * b / (a**2 + w**2), 1.0]]), rtol=1e-13)


def test_time_domain_information_of_a_sinusoid_matches_the_frequency_domain() -> None:
    """The steady response to a held sinusoid over whole periods gives (N a²/2) Re(g gᴴ) to O((ω dt)²)."""
    a, b, amp, f, dt = 2.0, 3.0, 0.7, 0.5, 1e-3
    A, B, C, D = _first_order(a, b)
    T = 1.0 / f
    n_per = int(round(T / dt))
    t = np.arange(40 * n_per) * dt
    u = amp * np.cos(2 * np.pi * f * t)
    y, x = simulate_regressors(A, B, C, D, u[:, None], dt)
    # the last 10 periods: the transient e^{-a t} has died (e^{-60})
    win = [(30 * n_per, 40 * n_per)]
    M_td = window_information(y, win)
    G = frequency_response(A, B, C, D, [f])[0, :, 0]
    M_fd = sinusoid_information(G, amp, 10 * n_per)
    # the held input lags its samples by dt/2: the difference is O(ω dt) = 3e-3 here
    np.testing.assert_allclose(M_td, M_fd, rtol=5e-3)


def test_discretize_is_the_exact_zero_order_hold() -> None:
    a, b, dt = 2.0, 3.0, 0.1
    Phi, Gam = discretize(np.array([[-a]]), np.array([[b]]), dt)
    assert Phi[0, 0] == pytest.approx(math.exp(-a * dt), rel=1e-14)
    assert Gam[0, 0] == pytest.approx(b * (1 - math.exp(-a * dt)) / a, rel=1e-13)


def test_window_information_removes_each_window_mean() -> None:
    t = np.arange(10.0)
    y = np.column_stack([5.0 + t, np.where(t < 5, 1.0, -1.0)])
    M = window_information(y, [(0, 5), (5, 10)])
    # within each window: column 0 is 0..4 less its mean, column 1 is constant (no information)
    c = np.arange(5.0) - 2.0
    np.testing.assert_allclose(M, [[2 * c @ c, 0.0], [0.0, 0.0]], atol=1e-12)


def test_covariance_inverts_and_marks_undetermined_parameters() -> None:
    rng = np.random.default_rng(1)
    X = rng.normal(size=(50, 3)) * [1.0, 1e3, 1e-3]
    J = X.T @ X
    np.testing.assert_allclose(covariance(J), np.linalg.inv(J), rtol=1e-9)
    # a parameter without information: inf variance, zero covariances, the rest as if it were absent
    J0 = np.zeros((4, 4))
    J0[:3, :3] = J
    C = covariance(J0)
    assert math.isinf(C[3, 3]) and np.all(C[3, :3] == 0) and np.all(C[:3, 3] == 0)
    np.testing.assert_allclose(C[:3, :3], np.linalg.inv(J), rtol=1e-9)
    # two parameters only their sum is known of: both undetermined, the third still determined
    g = np.array([1.0, 1.0, 0.0])
    Js = np.outer(g, g) + np.diag([0.0, 0.0, 4.0])
    Cs = covariance(Js)
    assert math.isinf(Cs[0, 0]) and math.isinf(Cs[1, 1]) and Cs[2, 2] == pytest.approx(0.25)


def test_d_and_a_criteria_on_known_matrices() -> None:
    C = np.diag([4.0, 9.0, 1.0])
    assert criterion(C, [0, 1], "D") == pytest.approx(math.log(36.0), rel=1e-14)
    assert criterion(C, [0, 1], "A", [1.0, 2.0]) == pytest.approx(22.0, rel=1e-14)
    C2 = np.array([[2.0, 1.0], [1.0, 2.0]])
    assert criterion(C2, [0, 1], "D") == pytest.approx(math.log(3.0), rel=1e-14)
    assert criterion(C2, [1], "A") == pytest.approx(2.0)
    assert criterion(np.diag([1.0, math.inf]), [1], "D") == math.inf
    with pytest.raises(ValueError):
        criterion(C, [0], "E")


@pytest.mark.parametrize("kind", ["D", "A"])
def test_criterion_weight_is_the_gradient(kind: str) -> None:
    rng = np.random.default_rng(2)
    X = rng.normal(size=(30, 4))
    J = X.T @ X
    g = rng.normal(size=4)
    F = np.outer(g, g)
    T, w = [0, 2], [1.0, 3.0]
    W = criterion_weight(np.linalg.inv(J), T, kind, w)
    eps = 1e-6
    d = (criterion(np.linalg.inv(J + eps * F), T, kind, w) - criterion(np.linalg.inv(J - eps * F), T, kind, w)) / (2 * eps)
    assert -d == pytest.approx(float(np.trace(W @ F)), rel=1e-6)
