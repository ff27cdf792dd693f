"""Frequency responses: closed-form systems, coherence, conditioning, random-error bounds."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter

from fdtool.dsp.freqresp import effective_averages, frequency_response
from fdtool.errors import ConfigError, EstimationError

DT = 0.02
FIR = np.array([0.0, 0.5, 0.3, 0.15, 0.05])  # short memory: no leakage bias worth the name


def fir_response(f):
    z = np.exp(-2j * np.pi * f * DT)
    return sum(c * z ** k for k, c in enumerate(FIR))


def test_gain_and_delay_free_system_has_unit_coherence_and_exact_response():
    rng = np.random.default_rng(0)
    u = rng.normal(size=4000)
    r = frequency_response(u, 2.5 * u, DT)
    np.testing.assert_allclose(r.coherence[:, 0], 1.0, atol=1e-12)
    np.testing.assert_allclose(r.H[:, 0, 0], 2.5, rtol=1e-12)
    np.testing.assert_allclose(r.magnitude_error, 0.0, atol=1e-5)


def test_noise_free_linear_system():
    """Coherence is 1 without noise (to the leakage of a 5-sample memory in 600-sample windows)."""
    rng = np.random.default_rng(1)
    u = rng.normal(size=6000)
    f = np.geomspace(0.1, 10.0, 50)
    r = frequency_response(u, lfilter(FIR, [1.0], u), DT, f)
    assert np.nanmin(r.coherence) > 0.9999
    np.testing.assert_allclose(r.H[:, 0, 0], fir_response(f), rtol=5e-3)


@pytest.mark.parametrize("window_s,overlap", [(None, 0.8), (5.0, 0.5), (20.0, 0.0)])
def test_response_with_noise_lies_within_its_random_error_bounds(window_s, overlap):
    f = np.geomspace(0.1, 10.0, 60)
    H0 = fir_response(f)
    inside_m, inside_p, n = 0, 0, 0
    for seed in range(12):
        rng = np.random.default_rng(seed)
        u = rng.normal(size=6000)
        y = lfilter(FIR, [1.0], u) + 0.3 * rng.normal(size=6000)
        r = frequency_response(u, y, DT, f, window_s=window_s, overlap=overlap)
        bm, bp = r.bounds(0.95)
        ok = np.isfinite(bm[:, 0, 0])
        inside_m += np.sum((np.abs(np.abs(r.H[:, 0, 0]) / np.abs(H0) - 1) <= bm[:, 0, 0])[ok])
        inside_p += np.sum((np.abs(np.angle(r.H[:, 0, 0] / H0)) <= bp[:, 0, 0])[ok])
        n += ok.sum()
    # 95 % intervals: about 95 % inside (the composite's errors are the correlated windows' mean)
    assert 0.88 <= inside_m / n <= 0.99 and 0.88 <= inside_p / n <= 0.99


def test_two_correlated_inputs_are_separated_by_conditioning():
    rng = np.random.default_rng(3)
    n = 8000
    a = rng.normal(size=n)
    b = 0.7 * a + 0.7 * rng.normal(size=n)  # correlated inputs
    y = 2.0 * a - 1.0 * np.r_[0.0, b[:-1]] + 0.05 * rng.normal(size=n)
    f = np.geomspace(0.2, 10.0, 40)
    both = frequency_response(np.column_stack([a, b]), y, DT, f, input_names=("a", "b"), output_names=("y",))
    np.testing.assert_allclose(both.H[:, 0, 0], 2.0, rtol=0.05)
    np.testing.assert_allclose(both.H[:, 0, 1], -np.exp(-2j * np.pi * f * DT), rtol=0.05, atol=0.05)
    assert np.nanmin(both.partial_coherence) > 0.97 and np.nanmin(both.coherence) > 0.99
    single = frequency_response(a, y, DT, f)
    # one input alone takes the other's correlated part: biased, and coherence below 1
    assert np.nanmedian(np.abs(single.H[:, 0, 0] - 2.0)) > 0.3 and np.nanmedian(single.coherence) < 0.9
    assert both.index("y", "b") == (0, 1)
    with pytest.raises(EstimationError):
        both.index("q", "a")


def test_effective_averages():
    w = np.hanning(100)
    assert effective_averages(w, 100, 7) == pytest.approx(7.0)  # no overlap: independent
    assert 7.0 < effective_averages(w, 50, 13) < 13.0


def test_bad_input():
    u = np.zeros(100)
    with pytest.raises(EstimationError, match="same samples"):
        frequency_response(u, np.zeros(99), DT)
    with pytest.raises(ConfigError, match="overlap"):
        frequency_response(u, u, DT, overlap=1.0)
    with pytest.raises(EstimationError, match="longer than the record"):
        frequency_response(u, u, DT, window_s=10.0)
    with pytest.raises(ConfigError, match="Nyquist"):
        frequency_response(np.arange(1000.0), np.arange(1000.0), DT, [30.0], window_s=5.0)
