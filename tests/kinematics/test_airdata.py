"""Air data without vanes or pitot: V, α, β from inertial velocity, attitude and an estimated wind."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fdtool.errors import EstimationError, IdentifiabilityWarning
from fdtool.flight import Channel, FlightData
from fdtool.kinematics import reconstruct
from fdtool.kinematics.airdata import airdata_from_inertial, estimate_wind
from fdtool.settings import CompatSettings

from ._truth import DEG, ERRORS, make_flight

INERTIAL = ("p", "q", "r", "ax", "ay", "az", "phi", "theta", "psi", "vn", "ve", "vd", "h")
WIND = (6.0, -4.0, 0.0)


def test_wind_triangle_with_airspeed_is_exact_without_noise():
    t = np.linspace(0.0, 60.0, 601)
    psi = 0.1 * t  # a slow turn through 344 deg
    V = 30.0
    vair = np.stack([V * np.cos(psi), V * np.sin(psi), np.zeros_like(t)])
    vned = vair + np.array(WIND)[:, None]
    W, se, method, det = estimate_wind(vned, np.zeros_like(t), np.zeros_like(t), psi, np.full_like(t, V))
    assert det and method == "airspeed"
    np.testing.assert_allclose(W, WIND, atol=1e-6)
    W2, _, method2, det2 = estimate_wind(vned, np.zeros_like(t), np.zeros_like(t), psi)
    assert det2 and method2 == "zero sideslip"
    np.testing.assert_allclose(W2, WIND, atol=1e-6)


def test_no_vane_flight_gets_air_data_and_imu_biases():
    fl, tr = make_flight(41, channels=INERTIAL, wind_ned=WIND, duration_s=30.0)
    res = reconstruct(fl, None)
    assert res.info["mode"] == "inertial"
    tb = res.table.set_index("parameter")
    for p in ("q_bias", "p_bias", "r_bias", "az_bias", "ax_bias", "ay_bias"):
        assert abs(tb.loc[p, "value"] - ERRORS[p]) < 3 * tb.loc[p, "stderr"], p
    # the zero-sideslip wind is biased by the true mean sideslip velocity (0.5 m/s here): within 3σ
    for k, p in enumerate(("wind_n", "wind_e")):
        assert tb.loc[p, "determined"]
        assert abs(tb.loc[p, "value"] - WIND[k]) < 3 * tb.loc[p, "stderr"], p
    c = res.corrected
    assert {"V", "alpha", "beta", "wind_n", "wind_e", "wind_d"} <= set(c.names)
    assert np.sqrt(np.mean((c.values("V") - tr["V"]) ** 2)) < 2.0
    assert np.sqrt(np.mean((c.values("alpha") - tr["alpha"]) ** 2)) < 1.0 * DEG
    checks = {k for k, _ in res.skipped}
    assert "air-data calibration (V, alpha, beta scale/bias)" in checks


def test_pitot_without_vanes_uses_the_wind_triangle():
    ch = INERTIAL + ("V",)
    fl, tr = make_flight(42, channels=ch, wind_ned=WIND, duration_s=30.0)
    # every estimated correction applied (the V bias injected is not significant on this flight)
    res = reconstruct(fl, None, CompatSettings(apply_significant_only=False))
    # with a pitot, the inertial velocity and the wind join the output-error fit
    assert res.info["wind"]["method"] == "output-error fit"
    assert "vn" in res.residuals
    tb = res.table.set_index("parameter")
    assert "V_bias" in tb.index and "alpha_bias" not in tb.index and "wind_d" not in tb.index
    for k, p in enumerate(("wind_n", "wind_e")):
        assert abs(tb.loc[p, "value"] - WIND[k]) < 3 * tb.loc[p, "stderr"], p
    c = res.corrected
    # the measured (bias-corrected) airspeed is kept, alpha and beta are added
    assert np.sqrt(np.mean((c.values("V") - tr["V"]) ** 2)) < 1.0
    assert np.sqrt(np.mean((c.values("beta") - tr["beta"]) ** 2)) < 1.5 * DEG


def test_straight_flight_cannot_separate_wind():
    t = np.arange(0.0, 20.0, 0.05)
    n = t.size
    zeros = np.zeros(n)
    chans = [Channel("vn", t, np.full(n, 30.0), "m/s"), Channel("ve", t, np.full(n, 2.0), "m/s"),
             Channel("vd", t, zeros, "m/s"), Channel("phi", t, zeros, "rad"), Channel("theta", t, zeros, "rad"),
             Channel("psi", t, zeros, "rad")]
    with pytest.warns(IdentifiabilityWarning, match="heading"):
        ad = airdata_from_inertial(FlightData(chans))
    assert not ad.determined and all(not r["determined"] for r in ad.rows())
    np.testing.assert_allclose(ad.flight.values("V"), np.hypot(30.0, 2.0))
    with pytest.raises(EstimationError, match="lacks psi"):
        airdata_from_inertial(FlightData(chans[:-1]))


def test_inertial_velocity_is_fitted_only_with_wind():
    ch = ("p", "q", "r", "ax", "ay", "az", "phi", "theta", "psi", "V", "alpha", "beta", "vn", "ve", "vd")
    fl, _ = make_flight(43, channels=ch, wind_ned=WIND, duration_s=10.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = reconstruct(fl, None)
    assert "vn" not in res.residuals
    assert any(k.startswith("inertial velocity") for k, _ in res.skipped)
    # vanes present: no air data are made up from the inertial velocity
    assert "wind_n" not in res.corrected.names


def _circling(n: int = 1200, dt: float = 0.1, V: float = 25.0, turn_rate: float = 0.06,
              ramp=(0.0, 0.0), wind=(4.0, -3.0)):
    """A level circling flight in a (possibly drifting) wind: exact inertial velocity and attitude."""
    t = np.arange(n) * dt
    psi = turn_rate * t
    W = np.stack([wind[0] + ramp[0] * t, wind[1] + ramp[1] * t, np.zeros(n)])
    vned = np.stack([V * np.cos(psi), V * np.sin(psi), np.zeros(n)]) + W
    zeros = np.zeros(n)
    return t, vned, zeros, zeros, psi, np.full(n, V), W


def test_piecewise_linear_wind_follows_a_drifting_wind():
    from fdtool.kinematics.airdata import fit_wind

    t, vned, phi, theta, psi, V, W = _circling(ramp=(0.02, -0.01))
    est = fit_wind(t, vned, phi, theta, psi, V, model="piecewise_linear", knot_s=30.0)
    assert est.determined and est.model == "piecewise_linear" and est.knots_s.size == 5
    truth = np.stack([np.interp(est.knots_s, t, W[k]) for k in range(2)], axis=1)
    np.testing.assert_allclose(est.coef, truth, atol=1e-6)  # exact kinematics, piecewise-linear truth
    const = fit_wind(t, vned, phi, theta, psi, V)
    # a constant wind cannot follow the drift: it lands near the mean and leaves it in the residuals,
    # and the varying wind takes its noise model from there (on the safe side)
    assert const.knots_s.size == 1 and abs(const.coef[0, 0] - W[0].mean()) < 0.2
    assert const.gust_std > 0.03 and est.gust_std == pytest.approx(const.gust_std)
    # rows: one pair per knot, named by the knot time
    names = [r["parameter"] for r in est.rows()]
    assert names[:2] == ["wind_n@0s", "wind_e@0s"] and len(names) == 10


def test_knots_merge_where_the_heading_hardly_changes():
    from fdtool.kinematics.airdata import fit_wind

    t, vned, phi, theta, psi, V, W = _circling(n=1800)
    # straight flight for the second half: its knots cannot tell the wind from the ground speed
    psi = np.where(t < 90.0, 0.06 * t, 0.06 * 90.0)
    vned = np.stack([25.0 * np.cos(psi), 25.0 * np.sin(psi), np.zeros(t.size)]) + W
    est = fit_wind(t, vned, phi, theta, psi, V, model="piecewise_linear", knot_s=20.0)
    assert est.determined and "merged" in est.note
    assert est.knots_s.size < 10 and est.knots_s[-1] == pytest.approx(t[-1])
    np.testing.assert_allclose(est.coef, np.tile(W[:2, 0], (est.knots_s.size, 1)), atol=1e-5)


def test_gauss_markov_noise_model_recovers_its_parameters():
    from fdtool.kinematics.covariance import GaussMarkovNoise, gauss_markov_cov, gauss_markov_noise

    rng = np.random.default_rng(3)
    n, rho, sg, sw = 6000, 0.98, 1.0, 0.3
    g = np.zeros(n)
    eta = rng.standard_normal(n) * sg * np.sqrt(1 - rho ** 2)
    g[0] = sg * rng.standard_normal()
    for i in range(1, n):
        g[i] = rho * g[i - 1] + eta[i]
    X = np.column_stack([np.ones(n), np.sin(np.arange(n) / 300.0)])
    y = X @ np.array([2.0, -1.0]) + g + sw * rng.standard_normal(n)
    fit = gauss_markov_noise(X, y)
    assert fit.rho == pytest.approx(rho, abs=0.01)
    assert np.sqrt(fit.gust_var) == pytest.approx(sg, rel=0.2) and np.sqrt(fit.white_var) == pytest.approx(sw, rel=0.15)
    # the O(n) covariance product equals the dense Toeplitz one
    m = GaussMarkovNoise(0.9, 2.0, 0.5)
    Xs = X[:200]
    k = np.arange(200)
    S = 2.0 * 0.9 ** np.abs(k[:, None] - k[None, :]) + 0.5 * np.eye(200)
    np.testing.assert_allclose(m.times(Xs), S @ Xs, rtol=1e-10, atol=1e-10)
    A = np.linalg.inv(Xs.T @ Xs)
    np.testing.assert_allclose(gauss_markov_cov(Xs, m), A @ Xs.T @ S @ Xs @ A, rtol=1e-9)


def test_no_vane_air_data_follows_the_aircraft_config():
    from fdtool.aircraft import AircraftConfig
    from fdtool.errors import ConfigError
    from fdtool.kinematics import air_data_required, needs_air_data, no_vane_air_data

    fl, tr = make_flight(44, channels=INERTIAL + ("V", "alpha", "beta"), wind_ned=WIND, duration_s=30.0)
    base = {"aircraft": {"name": "uav"}, "geometry": {"wing_area_m2": 1.0, "span_m": 2.0, "chord_m": 0.5},
            "mass": {"mass_kg": 5.0, "Ixx_kgm2": 1.0, "Iyy_kgm2": 1.0, "Izz_kgm2": 1.0}}
    pitot = AircraftConfig.from_dict({**base, "sensors": {"air_data": "pitot"}})
    assert pitot.air_data == "pitot" and pitot.to_dict()["sensors"]["air_data"] == "pitot"
    with pytest.raises(ConfigError, match="sensors.air_data = 'probe'"):
        AircraftConfig.from_dict({**base, "sensors": {"air_data": "probe"}})
    vanes = AircraftConfig.from_dict(base)
    assert vanes.air_data == "auto" and not needs_air_data(fl, vanes) and needs_air_data(fl, pitot)
    # what the pipeline asks of the log: alpha (and V without a pitot) replaced by the inertial channels
    req = ("p", "q", "r", "ax", "ay", "az", "V", "alpha")
    assert air_data_required(req, vanes) == req
    assert air_data_required(req, pitot) == req[:7] + ("vn", "ve", "vd", "phi", "theta", "psi")
    assert air_data_required(req, pitot.replace(air_data="none")) == req[:6] + ("vn", "ve", "vd", "phi", "theta", "psi")
    # a logged alpha/beta of an aircraft without vanes is not used: both are reconstructed
    ad = no_vane_air_data(fl, pitot)
    c = ad.flight
    for name in ("alpha", "beta"):
        assert c[name].meta["reconstructed"] and c[name].source.startswith("vn ve vd phi theta psi V")
        assert ad.sigma[name].shape == c.time.shape and np.all(ad.sigma[name] > 0)
    assert not c["V"].meta.get("reconstructed")  # the pitot's airspeed is kept
    assert np.sqrt(np.mean((c.values("alpha") - tr["alpha"]) ** 2)) < 1.0 * DEG
    none = no_vane_air_data(fl, pitot.replace(air_data="none"))
    assert none.flight["V"].meta["reconstructed"] and none.method == "zero sideslip"
    # compat does not calibrate reconstructed channels as if a vane had measured them
    res = reconstruct(c, pitot)
    assert not any(p.startswith(("alpha", "beta")) for p in res.table["parameter"])
    assert any(k == "alpha as a measurement" for k, _ in res.skipped)
