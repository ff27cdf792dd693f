"""The sequential GLR test on synthetic per-maneuver estimates with known covariances."""

import numpy as np
import pytest

from fdtool.changes.detect import detect_changes, n_tests, pool
from fdtool.changes.maneuver_fits import ManeuverEstimate
from fdtool.changes.settings import ChangeSettings

NAMES = ("Cm_alpha", "Cm_q", "Cm_de", "Cm_0")
TRUTH = np.array([-0.4, -4.0, -0.58, 0.025])
SIGMA = np.array([0.004, 0.15, 0.008, 0.0003])
# no model-error floor: the synthetic estimates have exactly their stated σ
EXACT = ChangeSettings(model_error_rel=0.0, model_error_abs=0.0)


def _flight(rng, n=8, change_at=None, scale=None, model="Cm", names=NAMES, truth=TRUTH, sigma=SIGMA):
    out = []
    for k in range(n):
        th = truth.copy()
        if change_at is not None and k >= change_at:
            th = th * scale
        t0 = 5.0 + 8.0 * k
        out.append(ManeuverEstimate(model, "longitudinal", t0, t0 + 5.0, (t0, t0 + 2.0), names,
                                    th + sigma * rng.standard_normal(len(names)), np.diag(sigma ** 2), 0.5))
    return out


def test_false_alarm_rate_is_within_the_stated_bound():
    """500 flights without change: alarms in at most α = 5 % (plus 3 binomial σ) of them."""
    cs = ChangeSettings(false_alarm=0.05, model_error_rel=0.0, model_error_abs=0.0)
    alarms = sum(bool(detect_changes(_flight(np.random.default_rng(s)), cs)) for s in range(500))
    assert alarms / 500 <= 0.05 + 3 * np.sqrt(0.05 * 0.95 / 500)


def test_a_change_is_found_at_the_right_maneuver():
    found = 0
    for s in range(50):
        scale = np.array([1.0, 1.0, 0.6, 1.0])  # 40 % loss of Cm_de before maneuver 4
        ch = detect_changes(_flight(np.random.default_rng(s), change_at=4, scale=scale), EXACT)
        if ch and ch[0].t_alarm == pytest.approx(5.0 + 8.0 * 4 + 5.0):
            found += 1
            m = ch[0].trigger
            assert m.names[int(np.argmax(np.abs(m.z)))] == "Cm_de"
            assert ch[0].t_low <= 5.0 + 8.0 * 3 and ch[0].t_high >= 5.0 + 8.0 * 4
    assert found == 50


def test_uninformative_maneuvers_widen_the_change_range():
    """Rudder doublets have no Cl_da: a loss of Cl_da between two aileron doublets with rudder
    doublets between them is placed between the aileron doublets."""
    rng = np.random.default_rng(1)
    est = []
    for k, kind in enumerate(["da", "dr", "dr", "da", "dr"]):
        names = ("Cl_beta", "Cl_p", "Cl_da") if kind == "da" else ("Cl_beta", "Cl_p", "Cl_dr")
        th = np.array([-0.08, -0.24, 0.042 * (0.5 if k >= 2 and kind == "da" else 1.0)]) \
            if kind == "da" else np.array([-0.08, -0.24, 0.006])
        sig = np.array([0.001, 0.008, 0.0006])
        t0 = 5.0 + 8.0 * k
        est.append(ManeuverEstimate("Cl", "lateral", t0, t0 + 5.0, (t0, t0 + 2.0), names,
                                    th + sig * rng.standard_normal(3), np.diag(sig ** 2)))
    ch = detect_changes(est, EXACT)
    assert len(ch) == 1
    assert ch[0].t_low == pytest.approx(5.0) and ch[0].t_high == pytest.approx(5.0 + 24.0 + 5.0)


def test_pool_is_gls_and_model_error_is_added_once():
    rng = np.random.default_rng(0)
    ests = _flight(rng, n=4)
    cs = ChangeSettings(model_error_rel=0.05, model_error_abs=0.0)
    theta, P = pool(ests, NAMES, cs)
    vals = np.array([e.values for e in ests])
    np.testing.assert_allclose(theta, vals.mean(axis=0), rtol=1e-10)  # equal covariances: the mean
    np.testing.assert_allclose(np.diag(P), SIGMA ** 2 / 4 + (0.05 * theta) ** 2, rtol=1e-10)


def test_n_tests_counts_every_pair():
    assert n_tests([1]) == 1  # nothing to test, but never zero
    assert n_tests([2]) == 1
    assert n_tests([4, 3]) == 6 + 3
