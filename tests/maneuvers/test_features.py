"""Window-feature kernels against brute force and closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.maneuvers.features import (
    band_content,
    block_moments,
    condition_number,
    correlation,
    correlation_summary,
    excess_spectrum,
    noise_std,
    window_features,
    window_layout,
    window_moments,
)


def test_noise_std_recovers_white_noise_on_smooth_signal():
    rng = np.random.default_rng(1)
    t = np.arange(0, 60, 0.02)
    x = 0.1 * np.sin(2 * np.pi * 0.5 * t) + 0.003 * rng.standard_normal(t.size)
    # a doublet-like step adds a few large differences the median ignores
    x[1000:1050] += 0.05
    assert noise_std(x) == pytest.approx(0.003, rel=0.06)


def test_noise_std_noise_free_and_quantised():
    t = np.arange(0, 10, 0.01)
    assert noise_std(np.zeros_like(t)) == 0.0
    rng = np.random.default_rng(2)
    q = np.round(rng.standard_normal(t.size) * 0.4) * 1.0  # coarse quantisation: many zero differences
    s = noise_std(q)
    assert 0.2 < s < 1.0
    with pytest.raises(ValueError):
        noise_std(q, order=7)


def test_window_moments_match_brute_force():
    rng = np.random.default_rng(3)
    X = rng.standard_normal((1000, 3)) @ np.array([[1, 0.5, 0], [0, 1, 0.3], [0, 0, 1]]) + 5.0
    step, m = 25, 4
    mean_b, css_b = block_moments(X, step)
    mean, cov = window_moments(mean_b, css_b, step, m)
    assert mean.shape == (1000 // step - m + 1, 3)
    for w in (0, 7, mean.shape[0] - 1):
        seg = X[w * step: w * step + step * m]
        np.testing.assert_allclose(mean[w], seg.mean(axis=0), rtol=1e-12)
        np.testing.assert_allclose(cov[w], np.cov(seg, rowvar=False, bias=True), rtol=1e-10, atol=1e-12)


def test_correlation_summary_and_condition_number():
    cov = np.array([[1.0, 0.95, 0.0], [0.95, 1.0, 0.0], [0.0, 0.0, 4.0]])
    R = correlation(cov)
    mx, sm = correlation_summary(R)
    assert mx == pytest.approx(0.95)
    assert sm == pytest.approx(0.95)
    assert condition_number(R) == pytest.approx(1.95 / 0.05)
    # an unexcited channel neither correlates nor makes the matrix singular
    R2 = correlation(cov, excited=np.array([True, False, True]))
    assert correlation_summary(R2)[0] == 0.0
    assert condition_number(R2) == pytest.approx(1.0)
    assert np.isinf(condition_number(np.array([[1.0, 1.0], [1.0, 1.0]])))


def test_spectrum_finds_sinusoid_and_band_fraction():
    fs, n = 50.0, 2000
    rng = np.random.default_rng(4)
    t = np.arange(n) / fs
    y = np.column_stack([0.5 * np.sin(2 * np.pi * 1.0 * t) + 0.1 * rng.standard_normal(n)])
    starts = np.array([0, 500, 1000])
    freqs, exc = excess_spectrum(y, starts, 400, fs, np.array([0.1]))
    dom, frac, tot = band_content(freqs, exc, (0.5, 1.5))
    np.testing.assert_allclose(dom, 1.0, atol=fs / 400)
    assert np.all(frac > 0.95)
    _, frac_out, _ = band_content(freqs, exc, (2.0, 5.0))
    assert np.all(frac_out < 0.05)
    # pure noise: hardly any power above the noise floor
    freqs, exc = excess_spectrum(0.1 * rng.standard_normal((n, 1)), starts, 400, fs, np.array([0.1]))
    sig_tot = band_content(freqs, excess_spectrum(y, starts, 400, fs, np.array([0.1]))[1], (0.5, 1.5))[2]
    assert np.all(band_content(freqs, exc, (0.5, 1.5))[2] < 0.05 * sig_tot)


def test_window_snr_noise_only_and_sinusoid():
    fs = 50.0
    rng = np.random.default_rng(5)
    t = np.arange(0, 60, 1 / fs)
    sigma, amp = 0.01, 0.2
    on = (t >= 20) & (t < 36)
    x = np.where(on, amp * np.sin(2 * np.pi * 0.5 * t), 0.0) + sigma * rng.standard_normal(t.size)
    f = window_features({"x": x}, fs, ["x"], [], [], 4.0, 1.0, (0.1, 3.0))
    quiet = f.t_end <= 20
    loud = (f.t_start >= 20) & (f.t_end <= 36)
    assert np.all(f.snr["x"][quiet] < 1.0)
    # RMS SNR of a sinusoid: amplitude / sqrt(2) / sigma
    # (the MAD noise estimate has a few per cent scatter)
    np.testing.assert_allclose(f.snr["x"][loud], amp / np.sqrt(2) / sigma, rtol=0.15)
    # seed 002's peak SNR: the largest excursion, amplitude plus a few σ of noise
    pk = f.snr_peak["x"][loud]
    assert np.all(pk > 0.9 * amp / sigma) and np.all(pk < 1.15 * (amp / sigma + 4.0))
    assert np.all(f.snr_peak["x"][quiet] < 6.0)
    np.testing.assert_allclose(f.dominant_freq_hz[loud], 0.5, atol=0.25)


@pytest.mark.parametrize("f0", [0.3, 0.7])
def test_window_length_sets_frequency_resolution(f0):
    """Seed 002's batch length: a longer window resolves the modal frequency more finely."""
    fs = 50.0
    rng = np.random.default_rng(6)
    t = np.arange(0, 60, 1 / fs)
    y = np.sin(2 * np.pi * f0 * t) + 0.05 * rng.standard_normal(t.size)
    err = {}
    for w in (2.0, 8.0):
        f = window_features({"y": y}, fs, ["y"], [], [], w, 1.0, (0.05, 5.0))
        err[w] = float(np.max(np.abs(f.dominant_freq_hz - f0)))
        assert err[w] <= 1.0 / w + 1e-9
    assert err[8.0] < err[2.0]


def test_window_layout_rounds_to_whole_steps():
    assert window_layout(1000, 50.0, 4.0, 0.5) == (25, 8)
    assert window_layout(1000, 50.0, 4.1, 0.5) == (25, 8)
    with pytest.raises(ValueError):
        window_layout(1000, 0.0, 4.0, 0.5)
