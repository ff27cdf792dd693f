"""Method 1, the control mixer, against seed 003's test vectors and closed-form cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fdtool.accommodation import control_mixer

from . import seed003 as s3


def _mixer(A: np.ndarray, B: np.ndarray, failed: int, u1: float) -> object:
    return control_mixer(B[:, [failed]], [u1], B[:, [2]], A)


def test_aileron_stuck_seed003_vectors() -> None:
    """Ailerons at 0.1 rad, stabilizer as slow effector: u2 = -0.0753 rad, residual/u1 = [0, -4.11e-4, 6.4e-3, 0]."""
    m = _mixer(s3.A, s3.B, 0, 0.1)
    tol_u2 = s3.rounding_bound(lambda A, B: _mixer(A, B, 0, 0.1).u2[0])
    assert m.u2[0] == pytest.approx(-0.0753, abs=tol_u2 + 5e-5)  # + half the seed's own last digit
    res = m.residual / 0.1
    assert res[0] == 0.0 and res[3] == 0.0
    for i, want, half in ((1, -4.11e-4, 5e-6), (2, 6.4e-3, 5e-5)):
        tol = s3.rounding_bound(lambda A, B, i=i: _mixer(A, B, 0, 0.1).residual[i] / 0.1)
        assert res[i] == pytest.approx(want, abs=tol + half), i
    # the seed's steady-state roll angle with the mixer's stabilizer held: 9.47 deg
    phi = math.degrees(m.x_ss[3])
    tol = math.degrees(s3.rounding_bound(lambda A, B: _mixer(A, B, 0, 0.1).x_ss[3]))
    assert phi == pytest.approx(9.47, abs=tol + 0.005)
    assert m.residual_ratio < 0.05  # "quite small"


def test_rudder_stuck_seed003_vector() -> None:
    """Rudder at -5.7 deg: the mixer's stabilizer angle is +3.5 deg, and the roll angle diverges."""
    u1 = math.radians(-5.7)
    m = _mixer(s3.A, s3.B, 1, u1)
    tol = math.degrees(s3.rounding_bound(lambda A, B: _mixer(A, B, 1, u1).u2[0]))
    assert math.degrees(m.u2[0]) == pytest.approx(3.5, abs=tol + 0.05)
    # the residual is nearly all of the failure: the yawing moment is not cancelled
    assert m.residual_ratio > 0.99
    assert abs(math.degrees(m.x_ss[3])) > 90.0


def test_residual_is_the_projection_and_pinv_solution() -> None:
    rng = np.random.default_rng(3)
    B1, B2, u1 = rng.normal(size=(5, 2)), rng.normal(size=(5, 2)), rng.normal(size=2)
    m = control_mixer(B1, u1, B2)
    P = np.eye(5) - B2 @ np.linalg.pinv(B2)
    assert np.allclose(m.u2, -np.linalg.pinv(B2) @ B1 @ u1, atol=1e-12)
    assert np.allclose(m.residual, P @ B1 @ u1, atol=1e-12)
    assert m.x_ss is None


def test_exact_and_impossible_cancellation() -> None:
    B2 = np.array([[1.0], [2.0], [0.0]])
    m = control_mixer(-3.0 * B2, [0.5], B2)  # B1 in the span of B2: cancelled exactly
    assert m.u2[0] == pytest.approx(1.5) and m.residual_ratio == pytest.approx(0.0, abs=1e-15)
    m = control_mixer(np.array([[0.0], [0.0], [1.0]]), [0.5], B2)  # orthogonal: nothing to do
    assert m.u2[0] == pytest.approx(0.0, abs=1e-15) and m.residual_ratio == pytest.approx(1.0)
