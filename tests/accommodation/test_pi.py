"""Method 2, the PI-type optimal regulator, against seed 003's Fig. 6 and closed-form facts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fdtool.accommodation import pi_regulator, pi_steady_state
from fdtool.errors import ConfigError

from . import seed003 as s3

ROLL_RATE = np.array([[0.0, 1.0, 0.0, 0.0]])


def _rudder_case(A: np.ndarray, B: np.ndarray, Q: float = 1.0, R: float = 1.0, C: np.ndarray = ROLL_RATE):
    d = B[:, 1] * math.radians(-5.7)
    design = pi_regulator(A, B[:, [2]], C, np.array([[Q]]), np.array([[R]]))
    return design, pi_steady_state(design, A, B[:, [2]], d)


def test_rudder_stuck_seed003_fig6() -> None:
    """Rudder at -5.7 deg, Q = I, R = 1: stabilizer -30.0 deg; x_ss = [-3.24, 0, 0, -9.35e-2].

    Decoded from the OCR: the steady state's first entry is the sideslip in degrees
    (v/V: -11.4 m/s / 205 m/s = -3.2 deg; in m/s it could not be -3.24), the last the
    roll angle in rad; p and r are zero because the regulator holds the roll rate.
    """
    _, ss = _rudder_case(s3.A, s3.B)
    assert math.degrees(ss.u2[0]) == pytest.approx(-30.0, rel=0.03)
    beta_deg = math.degrees(ss.x[0] / s3.V)
    assert beta_deg == pytest.approx(-3.24, rel=0.03)
    assert ss.x[3] == pytest.approx(-9.35e-2, rel=0.03)
    assert abs(ss.x[1]) < 1e-12 and abs(ss.x[2]) < 1e-12


def test_steady_state_is_the_equilibrium_whatever_the_weights() -> None:
    """As many tracked outputs as slow effectors: A x + B2 u2 = -d, C x = 0 fixes it; Q and R do not."""
    d1, s1 = _rudder_case(s3.A, s3.B)
    d2, s2 = _rudder_case(s3.A, s3.B, Q=30.0, R=0.2)
    M = np.block([[s3.A, s3.B[:, [2]]], [ROLL_RATE, np.zeros((1, 1))]])
    z = np.linalg.solve(M, np.concatenate([-s3.B[:, 1] * math.radians(-5.7), [0.0]]))
    for s in (s1, s2):
        assert np.allclose(s.x, z[:4], rtol=1e-9, atol=1e-12)
        assert s.u2[0] == pytest.approx(z[4], rel=1e-9)
    assert not np.allclose(d1.K1, d2.K1)  # the gains (the transient) do change


def test_design_solves_the_riccati_equation_and_stabilises() -> None:
    design, _ = _rudder_case(s3.A, s3.B)
    n, m = 4, 1
    Abar = np.block([[s3.A, np.zeros((n, m))], [ROLL_RATE, np.zeros((m, m))]])
    Bbar = np.vstack([s3.B[:, [2]], np.zeros((m, 1))])
    Cbar = np.hstack([np.zeros((m, n)), np.eye(m)])
    P = design.P
    res = P @ Abar + Abar.T @ P - P @ Bbar @ Bbar.T @ P + Cbar.T @ Cbar
    assert np.max(np.abs(res)) < 1e-8 * max(1.0, np.max(np.abs(P)))
    assert np.allclose(np.hstack([design.K1, design.K2]), -Bbar.T @ P)
    assert np.all(design.eigenvalues.real < 0)


def test_scalar_plant_closed_form() -> None:
    """x' = -a x + b u + d, hold x = 0: u_ss = -d/b, and the loop is stable for any a."""
    for a in (2.0, -0.5):  # a stable and an unstable plant
        design = pi_regulator(np.array([[-a]]), np.array([[3.0]]), np.array([[1.0]]))
        ss = pi_steady_state(design, np.array([[-a]]), np.array([[3.0]]), np.array([0.6]))
        assert ss.u2[0] == pytest.approx(-0.2, rel=1e-12)
        assert abs(ss.x[0]) < 1e-12
        assert np.all(design.eigenvalues.real < 0)


def test_closed_loop_reaches_the_steady_state() -> None:
    """Simulated in the loop (yaw rate held: no very slow closed-loop mode) it settles where eq. 22 says."""
    from fdtool.accommodation.response import simulate_responses

    C = np.array([[0.0, 0.0, 1.0, 0.0]])
    design, ss = _rudder_case(s3.A, s3.B, C=C)
    assert np.max(design.eigenvalues.real) < -0.05
    d = s3.B[:, 1] * math.radians(-5.7)
    r = simulate_responses(s3.A, s3.B[:, [2]], d, 300.0, 0.1, s3.STATES, ("dstab",), design=design)
    loop = r.cases["pi_loop"]
    assert np.allclose(loop.x[-1], ss.x, atol=1e-3 * np.max(np.abs(ss.x)))
    assert loop.u2[-1, 0] == pytest.approx(ss.u2[0], rel=1e-3)


@pytest.mark.parametrize("C, match", [
    (np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]), "tracked outputs but 1 slow"),
])
def test_too_many_outputs(C: np.ndarray, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        pi_regulator(s3.A, s3.B[:, [2]], C)


def test_outputs_that_cannot_be_held() -> None:
    """p = r = 0 with two effectors: phi' = p + tan(theta0) r makes the two conditions one."""
    C = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
    with pytest.raises(ConfigError, match="cannot be held"):
        pi_regulator(s3.A, s3.B[:, [0, 2]], C)


def test_bad_weights() -> None:
    with pytest.raises(ConfigError, match="R positive definite"):
        pi_regulator(s3.A, s3.B[:, [2]], ROLL_RATE, None, np.array([[0.0]]))
    with pytest.raises(ConfigError, match="Q must be 1"):
        pi_regulator(s3.A, s3.B[:, [2]], ROLL_RATE, np.eye(2))
