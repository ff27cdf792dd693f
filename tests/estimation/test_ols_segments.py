"""ols_segments: the stacked fit with one bias per maneuver, without the stacked matrix."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.errors import EstimationError
from fdtool.estimation.ols import ols, ols_segments, stack_segments


def _segments(k: int, n: int, seed: int):
    rng = np.random.default_rng(seed)
    scale = np.array([1.0, 10.0, 0.1, 5.0])[:n]
    Xs = [rng.standard_normal((int(rng.integers(50, 300)), n)) * scale + rng.standard_normal(n) for _ in range(k)]
    # coloured residuals (a moving average), so the corrected covariance and its dof are exercised
    zs = [X @ np.arange(1.0, n + 1) + 0.3 * i + np.convolve(rng.standard_normal(len(X)), np.ones(5) / 5, "same")
          for i, X in enumerate(Xs)]
    return Xs, zs


@pytest.mark.parametrize("k,n", [(1, 3), (3, 4), (12, 2)])
def test_same_fit_as_the_stacked_matrix(k: int, n: int) -> None:
    Xs, zs = _segments(k, n, seed=k)
    a = ols(*stack_segments(Xs, zs))
    b = ols_segments(Xs, zs)
    for f in ("theta", "cov_conventional", "cov_colored", "fitted", "residuals", "dof_colored", "correlation"):
        x, y = getattr(a, f), getattr(b, f)
        np.testing.assert_allclose(y, x, rtol=1e-8, atol=1e-12 * np.nanmax(np.abs(x)), err_msg=f)
    assert b.condition_number == pytest.approx(a.condition_number, rel=1e-8)
    assert (b.n, b.dof) == (a.n, a.dof)
    for f in ("s2", "r2", "pse"):
        assert getattr(b, f) == pytest.approx(getattr(a, f), rel=1e-10)


def test_without_intercept_is_plain_stacking() -> None:
    Xs, zs = _segments(3, 2, seed=7)
    a = ols(*stack_segments(Xs, zs, intercept=False))
    b = ols_segments(Xs, zs, intercept=False)
    np.testing.assert_allclose(b.theta, a.theta, rtol=1e-12)


def test_regressor_constant_within_every_segment_is_dependent_on_the_biases() -> None:
    Xs, zs = _segments(3, 2, seed=3)
    Xs = [np.column_stack([X[:, 0], np.full(len(X), float(i + 1))]) for i, X in enumerate(Xs)]
    with pytest.raises(EstimationError, match="linearly dependent"):
        ols_segments(Xs, zs)
