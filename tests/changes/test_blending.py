"""The Kalman blending: closed-form updates, process noise, diffuse new parameters, honest σ."""

import numpy as np
import pytest

from fdtool.changes.blending import BlendState, innovation, predict, prior_state, update


def test_scalar_update_is_the_inverse_variance_mean():
    s = prior_state({"Cm_de": -0.5}, rel_sigma=0.2)  # σ0 = 0.1
    out = update(s, ["Cm_de"], np.array([-0.6]), np.array([[0.05 ** 2]]))
    w0, w1 = 1 / 0.1 ** 2, 1 / 0.05 ** 2
    assert out.values[0] == pytest.approx((-0.5 * w0 - 0.6 * w1) / (w0 + w1), rel=1e-12)
    assert out.cov[0, 0] == pytest.approx(1 / (w0 + w1), rel=1e-12)
    assert out.n_updates == 1
    # the frequency factor inflates R: R = C (1 + g)
    out2 = update(s, ["Cm_de"], np.array([-0.6]), np.array([[0.05 ** 2]]), r_factor=4.0)
    w1 = 1 / (4 * 0.05 ** 2)
    assert out2.values[0] == pytest.approx((-0.5 * w0 - 0.6 * w1) / (w0 + w1), rel=1e-12)


def test_new_parameters_take_the_measurement_and_others_stay():
    s = prior_state({"Cm_alpha": -0.4}, rel_sigma=0.3)
    C = np.array([[1e-4, 2e-5], [2e-5, 4e-4]])
    out = update(s, ["Cl_da", "Cn_dr"], np.array([0.04, -0.06]), C)
    assert out.names == ("Cm_alpha", "Cl_da", "Cn_dr")
    np.testing.assert_allclose(out.values, [-0.4, 0.04, -0.06])
    np.testing.assert_allclose(out.cov[1:, 1:], C)
    assert out.cov[0, 0] == pytest.approx(0.12 ** 2)
    # non-finite or zero-variance entries are ignored
    same = update(out, ["Cl_da"], np.array([np.nan]), np.array([[1e-4]]))
    np.testing.assert_array_equal(same.values, out.values)


def test_process_noise_grows_the_variance_with_time():
    s = BlendState(("Cm_de",), np.array([-0.5]), np.array([[1e-4]]), 0.0, 1)
    p = predict(s, 1800.0, q_rel=0.2, q_floor=0.01)  # half an hour
    assert p.cov[0, 0] == pytest.approx(1e-4 + (0.2 * 0.5) ** 2 * 0.5, rel=1e-12)
    assert p.values[0] == -0.5 and p.time_s == 1800.0
    assert predict(p, 100.0, 0.2, 0.01).cov[0, 0] == p.cov[0, 0]  # no going back


def test_blending_many_estimates_equals_their_pool_and_sigma_is_honest():
    """With Q = 0 and a diffuse start the filter is the GLS pool; over 400 seeds its 95 % intervals
    hold the truth at the nominal rate (± 3 binomial σ)."""
    truth = np.array([-0.4, -0.58])
    L = np.array([[0.02, 0.0], [0.01, 0.015]])
    C = L @ L.T
    inside = 0
    for seed in range(400):
        rng = np.random.default_rng(seed)
        s = BlendState()
        for _ in range(5):
            z = truth + L @ rng.standard_normal(2)
            s = update(s, ["Cm_alpha", "Cm_de"], z, C)
        np.testing.assert_allclose(s.cov, C / 5, rtol=1e-9)
        inside += abs(s.values[0] - truth[0]) <= 1.96 * s.stderr()[0]
    rate = inside / 400
    assert abs(rate - 0.95) <= 3 * np.sqrt(0.95 * 0.05 / 400)


def test_innovation_and_round_trip():
    s = prior_state({"a": 1.0, "b": 2.0}, rel_sigma=0.1)
    names, nu, S = innovation(s, ["b", "c"], np.array([2.5, 0.0]), np.eye(2) * 0.01)
    assert names == ["b"] and nu[0] == pytest.approx(0.5) and S[0, 0] == pytest.approx(0.04 + 0.01)
    back = BlendState.from_dict(s.to_dict())
    assert back.names == s.names and np.array_equal(back.values, s.values) and np.array_equal(back.cov, s.cov)
