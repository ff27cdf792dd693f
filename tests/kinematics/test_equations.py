"""Kinematic equations: closed-form checks and integration accuracy against exact truth."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.kinematics import equations as eq

from ._truth import truth


def test_integration_reproduces_exact_trajectory():
    tr = truth(30.0, 50.0)
    x0 = np.array([tr[k][0] for k in ("u", "v", "w", "phi", "theta", "psi", "h")])
    X = eq.integrate(0.02, np.stack([tr["p"], tr["q"], tr["r"]]),
                     np.stack([tr["ax_cg"], tr["ay_cg"], tr["az_cg"]]), x0)
    for i, k in enumerate(("u", "v", "w")):
        assert np.max(np.abs(X[i] - tr[k])) < 5e-3, k  # m/s, far below a pitot's noise
    for i, k in enumerate(("phi", "theta", "psi")):
        assert np.max(np.abs(X[3 + i] - tr[k])) < 5e-5, k  # rad
    assert np.max(np.abs(X[6] - tr["h"])) < 0.05  # m


def test_integration_batch_columns_are_independent():
    tr = truth(5.0, 50.0)
    x0 = np.array([tr[k][0] for k in ("u", "v", "w", "phi", "theta", "psi", "h")])
    pqr = np.stack([tr["p"], tr["q"], tr["r"]])
    acc = np.stack([tr["ax_cg"], tr["ay_cg"], tr["az_cg"]])
    one = eq.integrate(0.02, pqr, acc, x0)
    x0b = np.stack([x0, x0 + 1.0], axis=1)
    both = eq.integrate(0.02, pqr, acc, x0b)
    np.testing.assert_allclose(both[:, :, 0], one, rtol=0, atol=1e-12)
    assert not np.allclose(both[:, :, 1], one)


def test_air_data_round_trip_and_definitions():
    V, a, b = 80.0, np.radians(7.0), np.radians(-3.0)
    uvw = eq.body_velocity(V, a, b)
    np.testing.assert_allclose(eq.air_data(uvw), [V, a, b], rtol=1e-12)
    # seed 002 eqs. 1.10-1.12 directly
    u, v, w = uvw
    assert np.isclose(np.arctan(w / u), a) and np.isclose(np.arcsin(v / V), b)


def test_vane_lever_arm_first_order_matches_seed_001_eq_15():
    uvw = eq.body_velocity(30.0, np.radians(4.0), 0.0)[:, None]
    pqr = np.array([[0.05], [0.08], [0.0]])
    pos = np.array([0.2794, -0.7493, 0.0])  # the Timber UAV's vane (seed 001)
    V, a_vane, _ = eq.vane_angles(uvw, pqr, pos, np.zeros(3))
    a_cg = np.radians(4.0)
    # seed 001 eq. 15: alpha = alpha_measured + (q x_a - p y_a) / V
    approx = a_vane + (pqr[1] * pos[0] - pqr[0] * pos[1]) / 30.0
    assert abs(float(approx[0]) - a_cg) < 2e-5
    assert abs(float(a_vane[0]) - a_cg) > 1e-3  # the correction is not negligible


def test_accelerometer_lever_arm_inverse():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(3, 10))
    w = rng.normal(size=(3, 10)) * 0.3
    wd = rng.normal(size=(3, 10))
    r = np.array([1.2, -0.3, 0.4])
    meas = eq.accel_at_sensor(a, w, wd, r)
    np.testing.assert_allclose(eq.accel_to_cg(meas, w, wd, r), a, atol=1e-12)
    # pure yaw rate at a sensor ahead of the CG: centripetal -r² x along x
    m = eq.accel_at_sensor(np.zeros((3, 1)), np.array([[0.0], [0.0], [0.5]]), np.zeros((3, 1)),
                           np.array([2.0, 0.0, 0.0]))
    np.testing.assert_allclose(m[:, 0], [-0.5, 0.0, 0.0], atol=1e-12)


def test_euler_rates_inverse_and_dcm_orthonormal():
    ang = np.array([0.3, -0.2, 2.0])
    rates = np.array([0.1, -0.05, 0.2])
    pqr = eq.body_rates_from_euler(ang, rates)
    np.testing.assert_allclose(eq.euler_rates(ang[0], ang[1], pqr), rates, atol=1e-12)
    C = eq.dcm_body_to_ned(*ang)
    np.testing.assert_allclose(C @ C.T, np.eye(3), atol=1e-12)
    # level flight heading east: body x points east
    np.testing.assert_allclose(eq.dcm_body_to_ned(0.0, 0.0, np.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-12)


def test_level_flight_is_an_equilibrium():
    d = eq.translational_rates(np.array([50.0, 0.0, 0.0]), np.zeros(3), np.array([0.0, 0.0, -eq.G0]), 0.0, 0.0)
    np.testing.assert_allclose(d, 0.0, atol=1e-12)
    assert eq.climb_rate(np.array([50.0, 0.0, 0.0]), 0.0, np.radians(5)) == pytest.approx(50 * np.sin(np.radians(5)))
