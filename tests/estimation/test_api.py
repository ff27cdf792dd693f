"""estimate(): truth recovery, several segments, failure case, both methods, calibration, bad input."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fdtool.errors import ConfigError, EstimationError
from fdtool.estimation import estimate
from fdtool.estimation.api import compare_methods
from fdtool.settings import EstimationSettings

from .helpers import simulate

EE = EstimationSettings(methods=("ee",))


def _by(results, model, method="ee"):
    return next(r for r in results if r.model == model and r.method == method)


def test_noise_free_machine_precision() -> None:
    # the least squares itself: regressors as logged (no smoothing)
    fl, ac, th = simulate(0, duration=15.0)
    res = estimate(fl, ac, [(0.0, 15.0)], EstimationSettings(methods=("ee",), smooth_regressors=False))
    assert [r.model for r in res] == ["CZ", "CX", "Cm", "CY", "Cl", "Cn"]
    for r in res:
        for n, v in zip(r.table.names, r.table.values):
            assert v == pytest.approx(th[n], abs=1e-11), n
    # smoothing the regressors (the default) costs nothing measurable on clean data
    for r in estimate(fl, ac, [(0.0, 15.0)], EE):
        for n, v in zip(r.table.names, r.table.values):
            assert v == pytest.approx(th[n], rel=1e-4, abs=1e-5), n


def test_smoothed_regressors_remove_the_errors_in_variables_bias() -> None:
    """Noise on β, p, r biases equation error (least squares takes regressors as exact)."""
    from fdtool import load_aircraft
    from fdtool.sim.sensors import SensorSpec
    from fdtool.sim.simulate import simulate_flight

    ac = load_aircraft("f4").replace(sensors={})
    inputs = "da:doublet@3,width=1,amp=1.5;dr:doublet@12,width=1,amp=1.5;da:doublet@21,width=0.8,amp=1.5"
    z = {True: [], False: []}
    for seed in range(6):
        res = simulate_flight("f4", inputs, 30.0, dt=0.02, noise=SensorSpec(noise_level=0.05, lever_arms=False),
                              seed=200 + seed, fidelity="linear")
        truth = res.truth["derivatives"]
        for smooth in (True, False):
            st = EstimationSettings(methods=("ee",), smooth_regressors=smooth)
            r = _by(estimate(res.flight, ac, [(2.0, 30.0)], st), "Cl")
            z[smooth].append((r.table.value("Cl_beta") - truth["Cl_beta"]) / r.table.se("Cl_beta"))
    assert np.mean(z[False]) > 1.5        # unsmoothed: biased by several σ
    assert abs(np.mean(z[True])) < 1.0    # smoothed: the bias is gone


def test_truth_within_4_sigma_with_colored_noise() -> None:
    fl, ac, th = simulate(11, duration=30.0, coloured_noise=0.01, turbulence=0.005)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = estimate(fl, ac, [(0.0, 30.0)], EE)
    worst = 0.0
    for r in res:
        assert r.table.cov_type == "colored"
        for n in r.table.names:
            z = abs(r.table.value(n) - th[n]) / r.table.se(n)
            worst = max(worst, z)
            assert z < 4.0, (n, r.table.value(n), th[n], r.table.se(n))
        # coloured residuals: the corrected errors are larger than the conventional ones
        assert r.fit["se_ratio"] > 1.5
    assert worst > 0.1  # the noise is really there


def test_several_segments_each_with_bias() -> None:
    fl, ac, th = simulate(4, duration=20.0, axes="longitudinal", coloured_noise=0.003)
    res = estimate(fl, ac, [(0.0, 8.0), (9.0, 20.0)], EstimationSettings(methods=("ee",), models=("Cm",)))
    r = res[0]
    assert r.table.names == ("Cm_alpha", "Cm_q", "Cm_de", "Cm_0_s1", "Cm_0_s2")
    assert r.segments == ((0.0, 8.0), (9.0, 20.0)) and r.fit["n_segments"] == 2
    for n in ("Cm_alpha", "Cm_q", "Cm_de"):
        assert abs(r.table.value(n) - th[n]) < 4 * r.table.se(n)
    df = r.to_frame()
    assert list(df.columns[:4]) == ["model", "parameter", "value", "stderr"]


def test_axes_chosen_from_excitation() -> None:
    fl, ac, _ = simulate(5, duration=10.0, axes="longitudinal")
    res = estimate(fl, ac, [(0.0, 10.0)], EE)
    assert {r.model for r in res} == {"CZ", "CX", "Cm"}


def test_stepwise_drops_absent_terms() -> None:
    fl, ac, th = simulate(6, duration=20.0, coloured_noise=0.002)
    s = EstimationSettings(methods=("ee",), models=("CY",), stepwise=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = estimate(fl, ac, [(0.0, 20.0)], s)[0]
    # truth: CY_p = CY_r = 0
    assert "beta" in r.regressors and "dr" in r.regressors
    assert r.steps and any(st["chosen"] for st in r.steps)
    assert r.to_dict()["steps"][0]["action"] == "start"


def test_failure_separate_stabilators() -> None:
    """Seed 000 C1: left stabilator with 67 % loss; each side estimated, rolling moment appears."""
    fl, ac, th = simulate(7, duration=20.0, failure=True, coloured_noise=0.003)
    assert "de" not in fl and "de_left" in fl
    s = EstimationSettings(methods=("ee",), models=("Cm ~ alpha + q + de_left + de_right",
                                                     "Cl ~ beta + p + r + da + dr + de_left + de_right"))
    cm, cl = estimate(fl, ac, [(0.0, 20.0)], s)
    for r in (cm, cl):
        for n in r.table.names:
            if not n.endswith("_0"):
                assert abs(r.table.value(n) - th[n]) < 4 * r.table.se(n), n
    L, R = cl.table.value("Cl_de_left"), cl.table.value("Cl_de_right")
    sig = np.hypot(cl.table.se("Cl_de_left"), cl.table.se("Cl_de_right"))
    assert abs(L - R) > 5 * sig and R < 0 < L
    assert cm.table.value("Cm_de_left") / cm.table.value("Cm_de_right") == pytest.approx(0.33, abs=0.05)


def test_default_model_uses_split_controls() -> None:
    fl, ac, _ = simulate(8, duration=20.0, failure=True)
    with pytest.warns(UserWarning, match="de_left and de_right used"):
        res = estimate(fl, ac, [(0.0, 20.0)], EstimationSettings(methods=("ee",), models=("Cm",)))
    assert "Cm_de_left" in res[0].table.names


def test_both_methods_and_agreement_flag() -> None:
    fl, ac, th = simulate(9, duration=20.0, axes="longitudinal", coloured_noise=0.003)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = estimate(fl, ac, [(0.0, 20.0)], EstimationSettings(models=("Cm",)))
    ee, fd = _by(res, "Cm", "ee"), _by(res, "Cm", "fd")
    assert fd.regressors == ee.regressors and "Cm_0" not in fd.table.names
    for n in fd.table.names:
        assert abs(fd.table.value(n) - th[n]) < 4 * fd.table.se(n)
    assert ee.extra["agreement"]["with"] == "fd"
    # a tampered estimate is flagged in both results
    import dataclasses
    vals = np.array(fd.table.values)
    vals[0] += 10 * fd.table.se("Cm_alpha")
    bad = dataclasses.replace(fd, table=dataclasses.replace(fd.table, values=vals), warnings=())
    with pytest.warns(UserWarning, match="Cm_alpha differs"):
        a, b = compare_methods(dataclasses.replace(ee, warnings=()), bad)
    assert any("Cm_alpha differs" in w for w in a.warnings) and any("Cm_alpha differs" in w for w in b.warnings)


def test_state_space_rows() -> None:
    fl, ac, _ = simulate(10, duration=15.0, axes="longitudinal")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = estimate(fl, ac, [(0.0, 15.0)], EstimationSettings(methods=("ee",), models=("q_dot",),
                                                               smooth_regressors=False))[0]
    # noise-free: M_alpha = qbar S c Cm_alpha / Iyy
    from .helpers import QBAR0, TRUTH
    k = QBAR0 * ac.wing_area_m2 * ac.chord_m / ac.Iyy_kgm2
    assert r.table.value("M_alpha") == pytest.approx(k * TRUTH["Cm_alpha"], rel=1e-9)
    assert r.table.value("M_de") == pytest.approx(k * TRUTH["Cm_de"], rel=1e-9)
    assert r.table.units[r.table.index("M_q")] == "1/s"


@pytest.mark.slow
def test_calibration_small() -> None:
    """40 seeded flights with coloured residuals: corrected intervals cover the truth, both methods.

    benchmarks/calibration.py runs the 200-flight study; here a small one with a tolerance
    that holds at 40 runs (binomial σ of a 95 % coverage is 3.4 %).
    """
    hit: dict = {}
    for seed in range(40):
        fl, ac, th = simulate(500 + seed, duration=30.0, axes="longitudinal", coloured_noise=0.01, turbulence=0.005)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = estimate(fl, ac, [(0.0, 30.0)], EstimationSettings(models=("Cm", "CZ")))
        for r in res:
            ci = r.table.conf_int()
            hc = r.table.t_quantile * r.table.stderr_conventional
            for i, name in enumerate(r.table.names):
                if name not in th:
                    continue
                d = hit.setdefault((r.method, name), [0, 0])
                d[0] += ci[i, 0] <= th[name] <= ci[i, 1]
                d[1] += abs(r.table.values[i] - th[name]) <= hc[i]
    for method in ("ee", "fd"):
        cov = {n: c / 40 for (m, n), (c, _) in hit.items() if m == method}
        conv = {n: c / 40 for (m, n), (_, c) in hit.items() if m == method}
        assert len(cov) >= 6
        assert np.mean(list(cov.values())) >= 0.88, (method, cov)
        assert min(cov.values()) >= 0.8, (method, cov)
        assert np.mean(list(conv.values())) < np.mean(list(cov.values())) - 0.1, (method, conv)


def test_bad_input() -> None:
    fl, ac, _ = simulate(12, duration=6.0)
    with pytest.raises(EstimationError, match="no segments"):
        estimate(fl, ac, [], EE)
    with pytest.raises(EstimationError, match="empty"):
        estimate(fl, ac, [(3.0, 2.0)], EE)
    with pytest.raises(ConfigError, match="estimation.methods"):
        estimate(fl, ac, [(0.0, 6.0)], EstimationSettings(methods=("ml",)))
    with pytest.raises(ConfigError, match="estimation.cov_type"):
        estimate(fl, ac, [(0.0, 6.0)], EstimationSettings(cov_type="robust"))
    with pytest.raises(ConfigError, match="unknown model"):
        estimate(fl, ac, [(0.0, 6.0)], EstimationSettings(models=("Cx",)))
    with pytest.raises(EstimationError, match="model 'CX'.*'CX' is not available"):
        estimate(fl.drop(["ax"]), ac, [(0.0, 6.0)], EstimationSettings(methods=("ee",), models=("CX",)))
    calm = fl.slice(0.0, 0.9)  # before any input
    with pytest.raises(EstimationError, match="excite neither axis"):
        estimate(calm, ac, [(0.0, 0.9)], EE)


def test_fd_failure_keeps_ee_result() -> None:
    fl, ac, _ = simulate(13, duration=10.0, axes="longitudinal")
    one_freq = dict(models=("Cm",), freq_min_hz=0.5, freq_max_hz=0.51, freq_step_hz=1.0)
    with pytest.warns(UserWarning, match="frequency-domain fit failed"):
        res = estimate(fl, ac, [(0.0, 10.0)], EstimationSettings(**one_freq))
    assert [r.method for r in res] == ["ee"] and "frequency-domain fit failed" in res[0].warnings[-1]
    with pytest.raises(EstimationError):
        estimate(fl, ac, [(0.0, 10.0)], EstimationSettings(methods=("fd",), **one_freq))


def test_fd_uses_j_omega_when_accelerations_not_logged() -> None:
    """Without logged angular accelerations the frequency domain needs no numerical differentiation.

    The rates are noise-free here (the simulated noise sits on the logged accelerations),
    so the tolerance is 4 σ plus 1 % for the transform's discretisation.
    """
    fl, ac, th = simulate(14, duration=20.0, coloured_noise=0.003, log_accels=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = estimate(fl, ac, [(0.0, 20.0)], EstimationSettings(methods=("fd",), models=("Cm", "Cn", "q_dot")))
    for r in res[:2]:
        for n in r.table.names:
            assert abs(r.table.value(n) - th[n]) < 4 * r.table.se(n) + 0.01 * abs(th[n]), (n, r.table.value(n), th[n])
    from .helpers import QBAR0
    k = QBAR0 * ac.wing_area_m2 * ac.chord_m / ac.Iyy_kgm2
    qd = res[2].table
    assert abs(qd.value("M_alpha") - k * th["Cm_alpha"]) < 4 * qd.se("M_alpha") + 0.01 * abs(k * th["Cm_alpha"])
