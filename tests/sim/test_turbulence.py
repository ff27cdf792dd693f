"""Dryden turbulence: MIL-F-8785C parameters, variance and spectrum within sampling error."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import curve_fit
from scipy.signal import welch

from fdtool.errors import ConfigError
from fdtool.sim.turbulence import dryden, dryden_parameters, dryden_psd
from fdtool.units import FT, KT


def test_low_altitude_parameters():
    h = 100.0  # m, 328 ft
    p = dryden_parameters(h, "moderate")
    h_ft = h / FT
    d = 0.177 + 0.000823 * h_ft
    assert p.regime == "low"
    assert p.sigma_w == pytest.approx(0.1 * 30 * KT)  # 0.1 W20, W20 = 30 kt
    assert p.sigma_u == pytest.approx(p.sigma_w / d**0.4) and p.sigma_v == p.sigma_u
    assert p.L_w == pytest.approx(h)
    assert p.L_u == pytest.approx(h_ft / d**1.2 * FT) and p.L_v == p.L_u
    assert dryden_parameters(h, "light").sigma_w == pytest.approx(0.1 * 15 * KT)
    assert dryden_parameters(h, "severe").sigma_w == pytest.approx(0.1 * 45 * KT)


def test_high_altitude_parameters_and_transition():
    p = dryden_parameters(35000 * FT, "moderate")
    assert p.regime == "medium/high"
    assert p.sigma_u == p.sigma_v == p.sigma_w == pytest.approx(5.0 * FT)  # MIL-F-8785C Fig. 7, 1e-3
    assert p.L_u == p.L_v == p.L_w == pytest.approx(1750 * FT)
    assert dryden_parameters(35000 * FT, "severe").sigma_w == pytest.approx(16.0 * FT)
    # continuity at the ends of the 1000-2000 ft transition
    lo, lo_t = dryden_parameters(1000 * FT, "light"), dryden_parameters(1000 * FT + 1e-6, "light")
    hi, hi_t = dryden_parameters(2000 * FT, "light"), dryden_parameters(2000 * FT - 1e-6, "light")
    for a, b in ((lo, lo_t), (hi, hi_t)):
        for k in ("sigma_u", "sigma_w", "L_u", "L_w"):
            assert getattr(a, k) == pytest.approx(getattr(b, k), rel=1e-6)
    s = dryden_parameters(5000.0, 1.7)
    assert s.sigma_u == s.sigma_w == pytest.approx(1.7)


def test_analytic_psd_integrates_to_variance():
    p = dryden_parameters(300.0, "moderate")
    w = np.linspace(0, 3000, 3_000_001)
    psd = dryden_psd(w, 30.0, p, 10.0)
    for k, s in (("u_g", p.sigma_u), ("v_g", p.sigma_v), ("w_g", p.sigma_w)):
        assert np.trapezoid(psd[k], w) == pytest.approx(s**2, rel=2e-3)


@pytest.fixture(scope="module")
def long_record():
    V, h, b, dt = 25.0, 100.0, 3.0, 0.05
    n = 2**20
    t = np.arange(n) * dt
    g = dryden(t, V, h, "moderate", b, np.random.default_rng(2024))
    return g, dryden_parameters(h, "moderate"), V, b, dt


@pytest.fixture(scope="module")
def fast_record():
    # the roll gust breaks near 1 Hz: a faster record keeps aliasing out of the fitted band
    V, h, b, dt = 25.0, 100.0, 3.0, 0.01
    t = np.arange(2**19) * dt
    g = dryden(t, V, h, "moderate", b, np.random.default_rng(77))
    return g, dryden_parameters(h, "moderate"), V, b, dt


def test_variance_within_sampling_error(long_record):
    g, p, V, b, dt = long_record
    n = g["u_g"].size
    T = n * dt
    w = np.linspace(0, 2000, 2_000_001)
    psd = dryden_psd(w, V, p, b)
    for k, s, L in (("u_g", p.sigma_u, p.L_u), ("v_g", p.sigma_v, p.L_v), ("w_g", p.sigma_w, p.L_w),
                    ("p_g", None, 4 * b / math.pi)):
        var = float(np.trapezoid(psd[k], w)) if s is None else s**2
        # sample variance over T of a process with correlation time L/V: standard error
        # σ² √(2 L / (V T)) (exact for the first-order u-gust; the 1.5 covers the v/w form)
        se = var * math.sqrt(2.0 * (L / V) / T) * 1.5
        assert abs(g[k].var() - var) < 4 * se, (k, g[k].var(), var)


def test_u_gust_correlation_time_is_the_scale_length(long_record):
    # the sampled u-gust is exactly an AR(1) process with coefficient exp(-V dt / L_u)
    g, p, V, b, dt = long_record
    x = g["u_g"]
    a = math.exp(-V * dt / p.L_u)
    a_hat = float(np.dot(x[:-1], x[1:]) / np.dot(x[:-1], x[:-1]))
    assert abs(a_hat - a) < 4 * math.sqrt((1 - a * a) / x.size)
    L_hat = -V * dt / math.log(a_hat)
    assert L_hat == pytest.approx(p.L_u, rel=0.05)


@pytest.mark.parametrize("name", ["u_g", "w_g", "p_g"])
def test_psd_matches_dryden_form_and_break_frequency(long_record, fast_record, name):
    g, p, V, b, dt = fast_record if name == "p_g" else long_record
    nper, f_top = (2048, 3.0) if name == "p_g" else (2**14, 0.8)  # Hz; aliasing < 0.5 % below f_top
    f, P = welch(g[name], fs=1 / dt, window="hann", nperseg=nper, noverlap=0)
    K = g[name].size // nper
    w = 2 * np.pi * f
    P_w = P / (2 * np.pi)  # one-sided per Hz -> per rad/s
    # every other bin (Hann-window neighbours are correlated), away from DC leakage
    sel = np.arange(3, int(np.searchsorted(f, f_top)), 2)
    ana = dryden_psd(w, V, p, b)[name]
    ratio = P_w[sel] / ana[sel]
    # each bin is σ²χ²(2K)/(2K): relative standard error 1/√K, averaged over the bins
    assert abs(ratio.mean() - 1) < 4 / math.sqrt(K * sel.size), ratio.mean()
    # fit level and break frequency of the Dryden form with those bin errors
    if name == "u_g":
        def model(w_, s2, wb):
            return s2 * 2 / (math.pi * wb) / (1 + (w_ / wb) ** 2)
        truth = V / p.L_u
        p0 = (p.sigma_u**2 * 0.8, truth * 1.3)
    elif name == "w_g":
        def model(w_, s2, wb):
            x = (w_ / wb) ** 2
            return s2 / (math.pi * wb) * (1 + 3 * x) / (1 + x) ** 2
        truth = V / p.L_w
        p0 = (p.sigma_w**2 * 0.8, truth * 1.3)
    else:
        def model(w_, c, wb):
            return c / (1 + (w_ / wb) ** 2)
        truth = math.pi * V / (4 * b)
        p0 = (ana[1] * 0.8, truth * 1.3)
    popt, pcov = curve_fit(model, w[sel], P_w[sel], p0=p0, sigma=ana[sel] / math.sqrt(K), absolute_sigma=True)
    wb, se = popt[1], math.sqrt(pcov[1, 1])
    assert abs(wb - truth) < 4 * se, (name, wb, truth, se)
    assert se < 0.1 * truth  # the record pins the break frequency down


def test_stationary_from_first_sample():
    p = dryden_parameters(100.0, "light")
    t = np.arange(4) * 0.02
    first = np.array([dryden(t, 25.0, 100.0, "light", 3.0, s)["w_g"][0] for s in range(400)])
    assert abs(first.var() / p.sigma_w**2 - 1) < 4 * math.sqrt(2 / 400)


def test_same_seed_same_gusts():
    t = np.arange(2000) * 0.01
    a = dryden(t, 60.0, 500.0, "severe", 8.0, np.random.default_rng(5))
    b = dryden(t, 60.0, 500.0, "severe", 8.0, np.random.default_rng(5))
    c = dryden(t, 60.0, 500.0, "severe", 8.0, np.random.default_rng(6))
    for k in ("u_g", "v_g", "w_g", "p_g"):
        np.testing.assert_array_equal(a[k], b[k])
        assert not np.array_equal(a[k], c[k])


def test_fast_roll_gust_filter_much_shorter_than_the_step():
    # a small span at high speed: 4b/(πV) = 2e-4 s, far below dt; the samples are then
    # independent with the variance of the continuous process
    V, b = 300.0, 0.05
    t = np.arange(20000) * 0.5
    g = dryden(t, V, 10000.0, "moderate", b, np.random.default_rng(1))
    assert np.all(np.isfinite(g["p_g"]))
    p = dryden_parameters(10000.0, "moderate")
    var = p.sigma_w**2 / (V * p.L_w) * 0.8 * (math.pi * p.L_w / (4 * b)) ** (1 / 3) * math.pi * V / (4 * b) * math.pi / 2
    assert abs(g["p_g"].var() / var - 1) < 4 * math.sqrt(2 / t.size)


@pytest.mark.parametrize(
    "args,match",
    [
        ((np.arange(10) * 0.1, 50.0, 100.0, "stormy", 5.0, 0), "intensity must be light"),
        ((np.arange(10) * 0.1, -5.0, 100.0, "light", 5.0, 0), "airspeed must be positive"),
        ((np.arange(10) * 0.1, 50.0, -1.0, "light", 5.0, 0), "altitude"),
        ((np.arange(10) * 0.1, 50.0, 100.0, "light", 0.0, 0), "span must be positive"),
        ((np.array([0.0, 0.1, 0.3]), 50.0, 100.0, "light", 5.0, 0), "uniform"),
        ((np.arange(10) * 0.1, 50.0, 100.0, -2.0, 5.0, 0), "sigma must be"),
        ((np.arange(10) * 0.1, 50.0, 100.0, "light", 5.0, "x"), "rng must be"),
    ],
)
def test_bad_turbulence_input(args, match):
    with pytest.raises(ConfigError, match=match):
        dryden(*args)
