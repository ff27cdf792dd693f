"""Seed 002's formulae against closed-form values: eq. 2.18 (Fig. 2.2), eq. 2.20 (Fig. 2.3), eqs. 2.21-2.22."""

import math

import numpy as np
import pytest

from fdtool.changes.blending import frequency_covariance_factor
from fdtool.changes.probability import (
    combined_failure_probability,
    empirical_failure_probability,
    servo_failure_cdf,
    trust_gain,
)


def test_measurement_covariance_curve_of_fig_2_2():
    """μ_f = 0.5 Hz, σ_f = 0.1 Hz, K_R = 1: zero on the natural frequency, 1 − e^(−k²/2) at k σ_f away."""
    f = np.array([0.5, 0.6, 0.4, 0.7, 0.2, 0.0, 2.0])
    g = frequency_covariance_factor(f, 0.5, 0.1, 1.0)
    expected = [0.0, 1 - math.exp(-0.5), 1 - math.exp(-0.5), 1 - math.exp(-2.0), 1 - math.exp(-4.5),
                1 - math.exp(-12.5), 1.0]
    np.testing.assert_allclose(g, expected, rtol=0, atol=1e-12)
    # K_R scales it; a scalar in, a float out
    assert frequency_covariance_factor(0.7, 0.5, 0.1, 5e6) == pytest.approx(5e6 * (1 - math.exp(-2.0)), rel=1e-12)
    assert isinstance(frequency_covariance_factor(0.7, 0.5, 0.1, 1.0), float)
    with pytest.raises(ValueError):
        frequency_covariance_factor(0.5, 0.5, 0.0, 1.0)


def test_servo_failure_cdf_of_fig_2_3():
    """Mean 50 h, σ 1 h: the normal CDF (Φ(1) = 0.841344746..., Φ(2) = 0.977249868...)."""
    t = np.array([47.0, 49.0, 50.0, 51.0, 52.0])
    p = servo_failure_cdf(t, 50.0, 1.0)
    np.testing.assert_allclose(p, [0.0013498980316301, 0.1586552539314571, 0.5, 0.8413447460685429,
                                   0.9772498680518208], rtol=0, atol=1e-13)
    # time in service shifts the curve: a servo with 49 h has P(1 h more) = Φ(0) = 0.5
    assert servo_failure_cdf(1.0, 50.0, 1.0, service_h=49.0) == pytest.approx(0.5, abs=1e-15)
    assert np.all(np.diff(servo_failure_cdf(np.linspace(44, 56, 50), 50.0, 1.0)) > 0)
    with pytest.raises(ValueError):
        servo_failure_cdf(1.0, 50.0, 0.0)


def test_empirical_trust_and_combined():
    assert empirical_failure_probability(-0.55, -0.58, 0.1) == 0.0
    assert empirical_failure_probability(-0.40, -0.58, 0.1) == 1.0
    # K_S = clip(1 − k_s σ²/tol², 0, 1)
    assert trust_gain(0.0, 0.1, 1.0) == 1.0
    assert trust_gain(0.0025, 0.1, 1.0) == pytest.approx(0.75)
    assert trust_gain(0.02, 0.1, 1.0) == 0.0
    assert trust_gain(math.inf, 0.1, 1.0) == 0.0
    # P = P_T + K_S (P_E − P_T): the theoretical model when K_S = 0, the empirical one when 1
    assert combined_failure_probability(0.2, 1.0, 0.0) == pytest.approx(0.2)
    assert combined_failure_probability(0.2, 1.0, 1.0) == pytest.approx(1.0)
    assert combined_failure_probability(0.2, 0.0, 0.75) == pytest.approx(0.05)
