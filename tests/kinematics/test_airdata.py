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
