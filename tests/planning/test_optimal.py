"""The frequency-domain design: known optimal designs, constraints, the harmonic assignment."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fdtool.planning.optimal import DesignProblem, harmonic_assignment, solve


def _line_fit(kind: str, targets: tuple[int, ...], n: int = 21, prior: float = 0.0,
              rows: np.ndarray | None = None, limits: np.ndarray | None = None) -> DesignProblem:
    """y = θ0 + θ1 t on design points t in [-1, 1]: the textbook design problem (one control, unit budget)."""
    t = np.linspace(-1.0, 1.0, n)
    G = np.column_stack([np.ones(n), t]).astype(complex)
    return DesignProblem((G,), (1.0,), (prior * np.eye(2),), (targets,), (np.ones(len(targets)),),
                         np.zeros(n, dtype=int), np.array([1.0]),
                         rows if rows is not None else np.zeros((0, 0)), limits if limits is not None else np.zeros(0),
                         kind)


def test_d_optimal_line_fit_puts_half_the_power_at_each_end() -> None:
    prob = _line_fit("D", (0, 1))
    sol = solve(prob, iterations=400, tol=1e-9)
    p = sol.power
    assert p[0] == pytest.approx(0.5, abs=0.02) and p[-1] == pytest.approx(0.5, abs=0.02)
    assert p[1:-1].sum() < 0.03
    # det of the optimal information diag(1, 1) is 1: log det of the covariance 0; the duality gap
    # bounds the distance of the conditional-gradient iterate to that optimum
    assert 0.0 <= sol.value <= sol.gap + 1e-12
    assert sol.value == pytest.approx(0.0, abs=5e-3)
    assert sol.value < sol.start_value
    # the flat start: information [[1, 0], [0, mean t²]], mean t² = (n+1)/(3(n−1))
    assert sol.start_value == pytest.approx(-math.log((21 + 1) / (3 * 20)), rel=1e-12)


def test_a_optimal_slope_only_puts_the_power_at_the_ends() -> None:
    sol = solve(_line_fit("A", (1,)), iterations=300, tol=1e-9)
    assert sol.power[0] + sol.power[-1] == pytest.approx(1.0, abs=0.02)
    assert sol.value == pytest.approx(1.0, abs=0.02)  # var(θ1) = 1 / Σ p t² = 1


def test_prior_information_moves_the_design() -> None:
    """With the intercept known already, only the slope needs information: the ends again, intercept unused."""
    prob = _line_fit("D", (0, 1), prior=0.0)
    prior = DesignProblem(prob.responses, prob.scales, (np.diag([1e6, 0.0]),), prob.targets, prob.weights,
                          prob.groups, prob.budgets, prob.constraint_rows, prob.constraint_limits, "D")
    sol = solve(prior, iterations=300, tol=1e-9)
    assert sol.power[0] + sol.power[-1] == pytest.approx(1.0, abs=0.02)


def test_response_constraint_is_kept() -> None:
    """A 'response' that grows with |t| caps the power at the ends: the constraint binds and holds."""
    t = np.linspace(-1.0, 1.0, 21)
    rows = np.array([t**2])
    prob = _line_fit("D", (0, 1), rows=rows, limits=np.array([0.3]))
    sol = solve(prob, iterations=300, tol=1e-9)
    assert float((rows @ sol.power)[0]) <= 0.3 * (1 + 1e-6)
    assert float((rows @ sol.power)[0]) == pytest.approx(0.3, rel=1e-3)
    assert sol.power.sum() <= 1.0 + 1e-9


def test_undeterminable_targets_return_the_flat_start() -> None:
    """Two points that cannot separate θ0 and θ1 at all (same t): Φ is infinite, nothing to optimise."""
    G = np.array([[1.0, 0.0], [1.0, 0.0]], dtype=complex)
    prob = DesignProblem((G,), (1.0,), (np.zeros((2, 2)),), ((0, 1),), (np.ones(2),), np.zeros(2, dtype=int),
                         np.array([1.0]), np.zeros((0, 0)), np.zeros(0), "D")
    sol = solve(prob)
    assert math.isinf(sol.value) and sol.iterations == 0


def test_harmonic_assignment_roll_first_then_pitch_then_yaw() -> None:
    got = harmonic_assignment(["dr", "de", "da"], 2, 7)
    assert got == [("da", 2), ("de", 3), ("dr", 4), ("da", 5), ("de", 6), ("dr", 7)]
    assert harmonic_assignment(["dr"], 3, 4) == [("dr", 3), ("dr", 4)]
