"""Coefficients from accelerations and rates: kernels, full inertia tensor, thrust, lever arm."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.aircraft import Sensor
from fdtool.errors import EstimationError
from functools import partial

from fdtool.estimation.coefficients import aero_moments, force_coefficients, nondimensional_rates
from fdtool.estimation.coefficients import compute_coefficients as _compute_coefficients
from fdtool.estimation.coefficients import segment_coefficients as _compute_segments
from fdtool.flight import Channel, FlightData

# these tests check the coefficient formulas to machine precision: regressors as logged
compute_coefficients = partial(_compute_coefficients, smooth_regressors=False)

from .helpers import F4, simulate


def test_moments_with_product_of_inertia() -> None:
    J = F4.inertia
    Ixx, Iyy, Izz, Ixz = F4.Ixx_kgm2, F4.Iyy_kgm2, F4.Izz_kgm2, F4.Ixz_kgm2
    rng = np.random.default_rng(0)
    w, wd = rng.standard_normal((5, 3)), rng.standard_normal((5, 3))
    p, q, r = w.T
    pd, qd, rd = wd.T
    # textbook form (Etkin; Klein & Morelli eq. 3.36)
    L = Ixx * pd - Ixz * (rd + p * q) + (Izz - Iyy) * q * r
    M = Iyy * qd + (Ixx - Izz) * p * r + Ixz * (p**2 - r**2)
    N = Izz * rd - Ixz * (pd - q * r) + (Iyy - Ixx) * p * q
    np.testing.assert_allclose(aero_moments(w, wd, J), np.column_stack([L, M, N]), rtol=1e-12)


def test_force_coefficients_and_lift_drag() -> None:
    a = np.array([0.5]), np.array([0.0]), np.array([-9.8])
    out = force_coefficients(*a, qbar=np.array([1000.0]), mass_kg=1000.0, wing_area_m2=10.0,
                             alpha=np.array([0.1]), thrust_body=np.array([[2000.0, 0, 0]]))
    assert out["CX"][0] == pytest.approx((500 - 2000) / 1e4)
    assert out["CZ"][0] == pytest.approx(-0.98)
    assert out["CL"][0] == pytest.approx(0.98 * np.cos(0.1) + out["CX"][0] * np.sin(0.1))
    assert out["CD"][0] == pytest.approx(-out["CX"][0] * np.cos(0.1) + 0.98 * np.sin(0.1))


def test_nondimensional_rates() -> None:
    ph, qh, rh = nondimensional_rates(0.2, 0.1, -0.3, 50.0, 10.0, 2.0)
    assert (ph, qh, rh) == pytest.approx((0.02, 0.002, -0.03))


def test_simulated_coefficients_equal_model() -> None:
    fl, ac, th = simulate(1, duration=8.0)
    cd = compute_coefficients(fl, ac)
    model = th["Cm_0"] + th["Cm_alpha"] * cd["alpha"] + th["Cm_q"] * cd["qhat"] + th["Cm_de"] * cd["de"]
    np.testing.assert_allclose(cd["Cm"], model, atol=1e-13)
    model = (th["Cn_beta"] * cd["beta"] + th["Cn_p"] * cd["phat"] + th["Cn_r"] * cd["rhat"]
             + th["Cn_da"] * cd["da"] + th["Cn_dr"] * cd["dr"])
    np.testing.assert_allclose(cd["Cn"], model, atol=1e-13)
    assert cd.sources["qdot"] == "logged"


def test_differentiated_rates_close_to_logged() -> None:
    fl, ac, _ = simulate(1, duration=8.0, log_accels=False)
    ref = compute_coefficients(simulate(1, duration=8.0)[0], ac)
    cd = compute_coefficients(fl, ac)
    assert cd.sources["qdot"].startswith("differentiated")
    err = np.sqrt(np.mean((cd["Cm"] - ref["Cm"]) ** 2)) / np.std(ref["Cm"])
    assert err < 0.05


def test_accelerometer_lever_arm_moved_to_cg() -> None:
    fl, ac, _ = simulate(2, duration=6.0)
    ref = compute_coefficients(fl, ac)
    r = np.array([3.0, 0.0, -0.5])
    w = fl.matrix(["p", "q", "r"])
    wd = fl.matrix(["pdot", "qdot", "rdot"])
    a_sensor = fl.matrix(["ax", "ay", "az"]) + np.cross(wd, r) + np.cross(w, np.cross(w, r))
    t = fl.time
    moved = fl.with_channels([Channel(k, t, a_sensor[:, i], "m/s^2") for i, k in enumerate(("ax", "ay", "az"))])
    ac2 = ac.replace(sensors={"accelerometer": Sensor(tuple(r))})
    cd = compute_coefficients(moved, ac2)
    np.testing.assert_allclose(cd["CZ"], ref["CZ"], atol=1e-12)
    assert "moved to CG" in cd.sources["accel"]


def test_thrust_removed_when_configured() -> None:
    fl, ac, _ = simulate(2, duration=4.0)
    ref = compute_coefficients(fl, ac)
    T = np.full(fl.time.size, 5000.0)
    fl2 = fl.with_channels([Channel("thrust", fl.time, T, "N"),
                            Channel("ax", fl.time, fl.values("ax") + T / ac.mass_kg, "m/s^2")])
    ac2 = ac.replace(propulsion={"thrust_channel": "thrust", "thrust_position_m": [0.0, 0.0, 0.5]})
    cd = compute_coefficients(fl2, ac2)
    np.testing.assert_allclose(cd["CX"], ref["CX"], atol=1e-12)
    # thrust 0.5 m below the CG pitches the nose up: removed from Cm
    dCm = 0.5 * 5000.0 / (fl.values("qbar") * ac.wing_area_m2 * ac.chord_m)
    np.testing.assert_allclose(cd["Cm"], ref["Cm"] - dCm, atol=1e-12)


def test_bad_input() -> None:
    fl, ac, _ = simulate(2, duration=4.0)
    with pytest.raises(EstimationError, match="fewer than 8 samples"):
        compute_coefficients(fl, ac, (1.0, 1.05))
    with pytest.raises(EstimationError, match="thrust_channel 'fn'"):
        compute_coefficients(fl, ac.replace(propulsion={"thrust_channel": "fn"}))
    bad = fl.with_channels([Channel("qbar", fl.time, np.zeros(fl.time.size), "Pa")])
    with pytest.raises(EstimationError, match="qbar"):
        compute_coefficients(bad, ac)
    nonuni = FlightData([Channel("q", np.array([0.0, 0.1, 0.3]), np.zeros(3), "rad/s")])
    with pytest.raises(EstimationError, match="uniform"):
        compute_coefficients(nonuni, ac)
    nan = fl.with_channels([Channel("alpha", fl.time, np.full(fl.time.size, np.nan), "rad")])
    with pytest.raises(EstimationError, match="'alpha' has NaN"):
        compute_coefficients(nan, ac)


def test_vane_lever_arm_and_compat_history() -> None:
    from fdtool.flight import ProcessingStep

    fl, ac, _ = simulate(3, duration=6.0)
    ref = compute_coefficients(fl, ac)
    r = np.array([6.0, 0.5, 0.4])
    p, q, rr, V = (fl.values(k) for k in ("p", "q", "r", "V"))
    a_v = fl.values("alpha") + (p * r[1] - q * r[0]) / V
    b_v = fl.values("beta") + (rr * r[0] - p * r[2]) / V
    moved = fl.with_channels([Channel("alpha", fl.time, a_v, "rad"), Channel("beta", fl.time, b_v, "rad")])
    ac2 = ac.replace(sensors={"alpha_vane": Sensor(tuple(r)), "beta_vane": Sensor(tuple(r))})
    cd = compute_coefficients(moved, ac2)
    np.testing.assert_allclose(cd["alpha"], ref["alpha"], atol=1e-15)
    np.testing.assert_allclose(cd["beta"], ref["beta"], atol=1e-15)
    # after the compatibility stage moved the vanes, they are not moved again
    done = moved.with_step(ProcessingStep("compat", {"vanes_to_cg": True, "accelerometer_to_cg": True}))
    np.testing.assert_allclose(compute_coefficients(done, ac2)["alpha"], a_v)


def test_smoothing_and_differentiation_chosen_per_segment() -> None:
    """The ATTAS pre-processing: Spencer-smoothed rates differentiated by the 17-point stencil, each segment alone."""
    from fdtool.dsp.stencils import central17, spencer15

    fl, ac, _ = simulate(1, duration=8.0, log_accels=False)
    segs = [(0.5, 3.5), (4.0, 7.5)]
    datas = _compute_segments(fl, ac, segs, smoothing="spencer", differentiation="central17")
    for (lo, hi), cd in zip(segs, datas):
        part = fl.slice(lo, hi)
        dt = float(np.median(np.diff(part.time)))
        for k in ("p", "q", "r", "alpha", "beta"):
            sm = spencer15(part.values(k))
            np.testing.assert_allclose(cd[k], sm, rtol=0, atol=1e-15)  # regressors take the smoothed copy
            np.testing.assert_allclose(cd[k + "dot"], central17(sm, dt), rtol=0, atol=1e-15)
        assert cd.sources["qdot"] == "differentiated (central17, spencer smoothing)"
        assert cd.sources["q (regressor)"] == "smoothed (spencer)"
    # the moments use the derivatives of the smoothed rates, the rates as measured
    raw = _compute_segments(fl, ac, segs, smoothing="none", differentiation="central17")[0]
    np.testing.assert_allclose(raw["q"], fl.slice(*segs[0]).values("q"), rtol=0, atol=0)
    assert "q (regressor)" not in raw.sources


def test_settings_choose_the_preprocessing(tmp_path) -> None:
    from fdtool.errors import ConfigError
    from fdtool.estimation.api import check_settings
    from fdtool.estimation.coefficients import preprocessing_options
    from fdtool.settings import EstimationSettings, Settings

    f = tmp_path / "s.toml"
    f.write_text('[estimation]\nsmoothing = "spencer"\ndifferentiation = "central17"\n')
    es = Settings.from_toml(f).estimation
    check_settings(es)
    assert preprocessing_options(es) == {"smoothing": "spencer", "differentiation": "central17",
                                         "smooth_regressors": True, "savgol_window_s": 0.0, "savgol_polyorder": 3,
                                         "rate_source": "regressor"}
    default = EstimationSettings()
    assert (default.smoothing, default.differentiation) == ("fourier", "fourier")
    for bad, match in (({"smoothing": "kalman"}, "estimation.smoothing = 'kalman'"),
                       ({"differentiation": "spline"}, "estimation.differentiation = 'spline'"),
                       ({"savgol_window_s": -1.0}, "estimation.savgol_window_s"),
                       ({"differentiation": "savgol", "savgol_polyorder": 0}, "estimation.savgol_polyorder")):
        with pytest.raises(ConfigError, match=match):
            check_settings(EstimationSettings(**bad))


def test_settings_limits_know_the_methods() -> None:
    """The load-time limits name the same methods as the kernels, and reject others as settings load."""
    from fdtool.dsp.differentiate import DERIVATIVE_METHODS
    from fdtool.dsp.smoothing import SMOOTHING_METHODS
    from fdtool.errors import ConfigError
    from fdtool.settings import LIMITS, Settings

    assert LIMITS["estimation"]["smoothing"].options == SMOOTHING_METHODS
    assert LIMITS["estimation"]["differentiation"].options == DERIVATIVE_METHODS
    ok = Settings.from_dict({}, overrides={"estimation.smoothing": "sidpac", "estimation.differentiation": "savgol",
                                           "estimation.savgol_window_s": 0.2, "estimation.savgol_polyorder": 2})
    assert ok.estimation.smoothing == "sidpac"
    for key, value, match in (("smoothing", "kalman", "estimation.smoothing = 'kalman'"),
                              ("differentiation", "central9", "estimation.differentiation = 'central9'"),
                              ("savgol_window_s", -0.1, "estimation.savgol_window_s"),
                              ("savgol_polyorder", 11, "estimation.savgol_polyorder")):
        with pytest.raises(ConfigError, match=match):
            Settings.from_dict({}, overrides={f"estimation.{key}": value})
    with pytest.raises(ConfigError, match="savgol_polyorder = 0 must be at least 1"):
        Settings.from_dict({}, overrides={"estimation.differentiation": "savgol", "estimation.savgol_polyorder": 0})
