"""Frequency-domain output error: transfer functions with delay, state-space models, CIFER ratings, SIDPAC examples."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.io as sio
from scipy import signal

from fdtool.dynamics import build_model, simulate
from fdtool.errors import ConfigError, EstimationError
from fdtool.estimation.output_error import Maneuver
from fdtool.estimation.transfer import FrequencyFitSettings, cifer_cost, fit_frequency_output_error

LOES = {"kind": "transfer_function", "input": "de", "output": "q", "numerator_order": 1, "denominator_order": 2,
        "delay": True, "parameters": {"b_1": 0.3, "b_0": 0.2, "a_1": 1.0, "a_0": 1.5, "tau": 0.1}}
TRUE = np.array([0.4, 0.1, 0.9, 2.0, 0.2])  # SIDPAC's fdoe_example: (0.4 s + 0.1) e^{-0.2 s} / (s² + 0.9 s + 2)


def quiet(fn, *a, **k):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*a, **k)


def sweep(T=60.0, dt=0.02):
    t = np.arange(int(round(T / dt)) + 1) * dt
    f = 0.05 + (1.2 - 0.05) * t / T
    return t, np.sin(2 * np.pi * np.cumsum(f) * dt) * np.exp(-((t - T / 2) / (0.6 * T)) ** 8)


def test_transfer_function_with_delay_recovers_truth_and_calibrated_sigma():
    m = build_model("loes", LOES)
    t, u = sweep()
    y = m.simulate(TRUE, u, 0.02)
    st = FrequencyFitSettings(frequencies_hz=tuple(np.arange(0.05, 1.2, 0.05)))
    z_scores = []
    for seed in range(12):
        z = y + 0.1 * np.sqrt(np.mean(y ** 2)) * np.random.default_rng(seed).normal(size=y.size)
        r = quiet(fit_frequency_output_error, m, [Maneuver(t, u[:, None], z[:, None])], st)
        assert r.method == "tf" and r.table.names == ("b_1", "b_0", "a_1", "a_0", "tau")
        z_scores.append((r.table.values - TRUE) / r.table.stderr)
    z_scores = np.array(z_scores)
    assert np.all(np.abs(z_scores) < 4)
    assert 0.6 < np.std(z_scores) < 1.4  # the Cramér–Rao bound matches the scatter
    rating = r.extra["cifer"]
    assert rating.acceptable and rating.cost < 100 and set(rating.cr_percent) == set(r.table.names)


def test_boundary_terms_of_a_record_that_ends_away_from_rest():
    m = build_model("loes", LOES)
    t, u = sweep(T=30.0)
    u = u + 0.5 * (t > 25)  # the input steps at the end: the output does not return to rest
    y = m.simulate(TRUE, u, 0.02) + 0.003 * np.random.default_rng(1).normal(size=t.size)
    freqs = tuple(np.arange(0.1, 1.2, 0.05))
    man = [Maneuver(t, u[:, None], y[:, None])]
    est = quiet(fit_frequency_output_error, m, man, FrequencyFitSettings(frequencies_hz=freqs))
    none = quiet(fit_frequency_output_error, m, man, FrequencyFitSettings(frequencies_hz=freqs, boundary="none"))
    assert np.all(np.abs(est.table.values - TRUE) < 4 * est.table.stderr)
    assert np.max(np.abs(none.table.values - TRUE) / none.table.stderr) > 5  # dropped, the term biases the fit
    assert list(est.extra["boundary"]) == ["s1"] and len(est.extra["boundary"]["s1"]["xT"]) == 2


def test_state_space_frequency_domain_output_error():
    sp = {"kind": "linear", "states": ["alpha", "q"], "inputs": ["de"], "outputs": ["alpha", "q"],
          "A": [["Z_alpha", 1], ["M_alpha", "M_q"]], "B": [["Z_de"], ["M_de"]], "state_biases": ["Z_0", 0],
          "parameters": {"Z_alpha": -0.6, "M_alpha": -3.0, "M_q": -1.0, "Z_de": -0.05, "M_de": -5.0,
                         "Z_0": {"value": 0.0, "bias": True}}}
    m = build_model("sp", sp)
    truth = {"Z_alpha": -0.8, "M_alpha": -4.0, "M_q": -1.5, "Z_de": -0.1, "M_de": -6.0}
    t, u = sweep(T=40.0)
    Y = simulate(m, m.with_values(truth).values(), [0.0, 0.0], 0.02 * u[:, None], 0.02)[0]
    Z = Y + np.random.default_rng(2).normal(size=Y.shape) * [2e-4, 5e-4]
    st = FrequencyFitSettings(frequencies_hz=tuple(np.arange(0.05, 1.2, 0.05)))
    with pytest.warns(UserWarning, match="bias Z_0 held"):
        r = fit_frequency_output_error(m, [Maneuver(t, 0.02 * u[:, None], Z)], st)
    assert r.method == "fdoe" and "Z_0" not in r.table.names
    for n, v in truth.items():
        assert abs(r.table.value(n) - v) < 4 * r.table.se(n), n
    assert set(r.extra["cifer"].costs) == {"alpha/de", "q/de"}


def test_cifer_cost_closed_form():
    H = np.exp(1j * np.linspace(0, 2, 20))
    assert cifer_cost(H, H, np.ones(20)) == 0.0
    w = (1.58 * (1 - np.exp(-1.0))) ** 2
    # 1 dB magnitude error and 10 deg phase error at every frequency, coherence 1
    Hm = H * 10 ** (1 / 20) * np.exp(1j * np.radians(10))
    assert cifer_cost(Hm, H, np.ones(20)) == pytest.approx(20 * w * (1 + 0.01745 * 100))


def test_bad_frequency_fits():
    m = build_model("loes", LOES)
    t, u = sweep(T=10.0)
    man = [Maneuver(t, u[:, None], u[:, None])]
    with pytest.raises(EstimationError, match="no frequencies"):
        fit_frequency_output_error(m, man, FrequencyFitSettings())
    with pytest.raises(EstimationError, match="Nyquist"):
        fit_frequency_output_error(m, man, FrequencyFitSettings(frequencies_hz=(1.0, 30.0)))
    nl = build_model("nl", {"kind": "longitudinal", "inputs": ["de"], "outputs": ["q"],
                            "coefficients": {"CL": "0.1", "CD": "0.02", "Cm": "Cm_de*de"}, "parameters": {"Cm_de": -1.0},
                            "constants": {"S": 1, "c": 1, "m": 1, "Iyy": 1, "rho": 1}})
    with pytest.raises(ConfigError, match="transfer function or a linear model"):
        fit_frequency_output_error(nl, man, FrequencyFitSettings(frequencies_hz=(0.5,)))
    with pytest.raises(ConfigError, match="boundary"):
        FrequencyFitSettings(boundary="taper")


@pytest.mark.realdata
def test_sidpac_fdoe_example(flight_data_dir):
    """The low-order equivalent system of SIDPAC's fdoe demo, with the demo's data: the stored noise-free
    response plus 10 % (of its rms) white noise, as the demo makes them (fresh noise: seeds 0-19).

    The file's own ``z`` is not that: it is 0.89 ytrue plus coloured low-frequency error, and a fit of it
    lands 7 sigma from ptrue (docs/model-based.md)."""
    d = sio.loadmat(str(flight_data_dir / "sidpac" / "fdoe_example.mat"))
    t, u, yt, ptrue = (d[k].ravel() for k in ("t", "u", "ytrue", "ptrue"))
    m = build_model("loes", LOES)
    st = FrequencyFitSettings(frequencies_hz=tuple(np.arange(0.02, 1.0001, 0.02)))  # the demo's band
    inside = []
    for seed in range(20):
        z = yt + 0.1 * np.sqrt(np.mean(yt ** 2)) * np.random.default_rng(seed).normal(size=yt.size)
        r = quiet(fit_frequency_output_error, m, [Maneuver(t, u[:, None], z[:, None])], st)
        inside.append(np.abs(r.table.values - ptrue) < 2 * r.table.stderr)
    inside = np.array(inside)
    assert inside[0].all()  # the first seed: every parameter within 2 sigma
    assert np.all(inside.mean(axis=0) >= 0.8)  # and about 95 % of them over the seeds


@pytest.mark.realdata
def test_sidpac_tfest_roll_mode(flight_data_dir):
    """F-16 roll rate to aileron (10 % noise on p): the roll-mode and Dutch-roll transfer function, the truth
    from the stored linear model A, B (its spiral pole and the zero beside it cancelled)."""
    d = sio.loadmat(str(flight_data_dir / "sidpac" / "tfest_example.mat"))
    A, B, fd = d["A"], d["B"], d["fdata"]
    num, den = signal.ss2tf(A, B[:, [0]], np.array([[0.0, 1.0, 0.0, 0.0]]), np.zeros((1, 1)))
    zeros, poles = np.roots(num[0][1:]), np.roots(den)
    zeros = np.delete(zeros, np.argmin(np.abs(zeros)))
    poles = np.delete(poles, np.argmin(np.abs(poles)))
    truth = np.concatenate([num[0][1] * np.real(np.poly(zeros)), np.real(np.poly(poles))[1:]])
    m = build_model("p_da", {"kind": "transfer_function", "input": "da", "output": "p", "numerator_order": 2,
                             "denominator_order": 3, "parameters": {"b_2": -1.0, "b_0": -5.0, "a_2": 3.0,
                                                                    "a_1": 10.0, "a_0": 30.0}})
    t, u, p = fd[:, 0], fd[:, 14], np.radians(fd[:, 4])
    st = FrequencyFitSettings(frequencies_hz=tuple(np.arange(0.1, 1.5001, 0.05)))  # tfest_demo's band
    r = quiet(fit_frequency_output_error, m, [Maneuver(t, u[:, None], p[:, None])], st)
    assert np.all(np.abs(r.table.values - truth) < 2 * r.table.stderr)
    # the roll mode: the real pole of the fit, its sigma by the delta method, against eig(A)
    a = r.table.values[3:]
    roots = np.roots(np.r_[1.0, a])
    lam = np.real(roots[np.argmin(np.abs(np.imag(roots)))])
    g = -np.array([lam ** 2, lam, 1.0]) / np.polyval(np.polyder(np.r_[1.0, a]), lam)  # d lambda / d a
    sig = float(np.sqrt(g @ r.table.cov[3:, 3:] @ g))
    roll = np.real(np.linalg.eigvals(A))[np.argmin(np.abs(np.linalg.eigvals(A) + 3.5))]
    assert abs(lam - roll) < 2 * sig
