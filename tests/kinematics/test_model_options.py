"""The configurable kinematic model: integrators, measured states, outputs, initial states, conventions, presets."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fdtool.errors import ConfigError, EstimationError
from fdtool.flight import Channel, FlightData
from fdtool.kinematics import equations as eq
from fdtool.kinematics import reconstruct
from fdtool.kinematics.initial import endpoint_estimate
from fdtool.kinematics.presets import PRESETS, resolve_settings
from fdtool.settings import CompatSettings, Settings

from ._sidpac_reference import smoothed_start
from ._truth import DEG, ERRORS, NOISE, UNITS, make_flight, truth

STATES = ("u", "v", "w", "phi", "theta", "psi", "h")


def _quiet(fn, *a, **k):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*a, **k)


@pytest.mark.parametrize("rate", [25.0, 50.0])
def test_ab3_integration_is_third_order_and_measured_states_are_used(rate):
    tr = truth(10.0, rate)
    pqr = np.stack([tr[c] for c in "pqr"])
    acc = np.stack([tr["ax"], tr["ay"], tr["az"]])
    x0 = np.array([tr[c][0] for c in STATES])
    ref = np.stack([tr[c] for c in STATES])
    X = eq.integrate_euler(1.0 / rate, pqr, acc, x0)
    err = np.abs(X - ref).max(axis=1)
    # third order: about 7e-4 m/s at 25 Hz, 8x less at 50 Hz, over 10 s of exact kinematics
    assert err[3:6].max() < (2e-5 if rate == 25.0 else 2.5e-6)
    assert err[:3].max() < (1.5e-3 if rate == 25.0 else 2e-4)
    meas = {1: tr["v"], 3: tr["phi"], 5: tr["psi"]}
    Xm = eq.integrate_euler(1.0 / rate, pqr, acc, x0, meas)
    for k in meas:
        np.testing.assert_array_equal(Xm[k], ref[k])
    assert np.abs(Xm - ref).max(axis=1)[[0, 2, 4]].max() < 2e-3
    # batched columns give the same states as one at a time
    cols = np.stack([x0, x0 + 0.1], axis=1)
    Xb = eq.integrate_euler(1.0 / rate, pqr, acc, cols, meas)
    np.testing.assert_allclose(Xb[:, :, 0], Xm, rtol=0, atol=1e-12)


def test_endpoint_estimate_matches_sidpac_formula_and_smooths():
    rng = np.random.default_rng(5)
    t = np.arange(300) * 0.02
    x = np.column_stack([np.sin(0.7 * t) + 0.01 * rng.standard_normal(t.size), np.full(t.size, 4.2)])
    # the independent loop form of SIDPAC's xsmep agrees to rounding
    np.testing.assert_allclose(endpoint_estimate(x, 2.0, 0.02), smoothed_start(x, 2.0, 0.02), rtol=1e-12, atol=1e-14)
    # a constant is kept exactly (the weights sum to one)
    assert endpoint_estimate(x[:, 1], 2.0, 0.02) == pytest.approx(4.2, abs=1e-12)
    # white noise: the estimate is about half as noisy as the first sample (0.47 sigma measured)
    est = [endpoint_estimate(rng.standard_normal(300), 2.0, 0.02) for _ in range(200)]
    assert np.std(est) < 0.6


def _sidpac_lon_flight(seed: int, k_alpha: float = 1.08, k_theta: float = 1.03):
    """A flight whose α and θ sensors have scale errors on the deviation from the first sample (SIDPAC's model)."""
    tr = truth(20.0, 50.0, amp=1.0)
    rng = np.random.default_rng(seed)
    bias = {"ax": 0.1, "az": -0.15, "q": 0.5 * DEG}
    meas = {}
    for c in ("p", "q", "r", "ax", "ay", "az"):
        meas[c] = tr[c] + bias.get(c, 0.0) + NOISE[c] * rng.standard_normal(tr["t"].size)
    for c, k in (("alpha", k_alpha), ("theta", k_theta), ("V", 1.0), ("beta", 1.0), ("phi", 1.0), ("psi", 1.0)):
        x = tr[c]
        meas[c] = k * (x - x[0]) + x[0] + NOISE[c] * rng.standard_normal(x.size)
    fl = FlightData([Channel(c, tr["t"], v, UNITS[c]) for c, v in meas.items()], {"flight_id": f"sidpaclon{seed}"})
    return fl, {"ax_bias": 0.1, "az_bias": -0.15, "q_bias": 0.5 * DEG, "alpha_scale": k_alpha, "theta_scale": k_theta}


def test_sidpac_lon_set_up_recovers_truth_on_a_simulated_flight():
    """SIDPAC's longitudinal set-up (measured v, φ, ψ; outputs V, α, θ) finds the injected errors.

    With the preset's fixed initial states the record must start in steady flight: this
    one starts with ẇ ≈ 3.6 m/s², which the one-sided start smoother lags by 0.43 m/s in
    w₀, biasing the a_z and q biases by about 3.5 σ (the CRB knows nothing of a fixed
    initial state's error).  Free initial states remove that.
    """
    fl, truth_p = _sidpac_lon_flight(31)
    fixed = _quiet(reconstruct, fl, None, CompatSettings(preset="sidpac_lon"))
    assert fixed.info["converged"]
    assert fixed.info["model"] == {"preset": "sidpac_lon", "measured_states": ["v", "phi", "psi"],
                                   "integrator": "ab3", "initial_states": "fixed", "initial_values": "smoothed",
                                   "scale_convention": "first_sample", "instrument_errors": "shared"}
    assert list(fixed.table["parameter"]) == list(PRESETS["sidpac_lon"]["estimate"])
    assert fixed.info["outputs"] == ["V", "alpha", "theta"]
    x0 = fixed.initial_states
    assert x0["fixed"].all() and (x0["stderr"] == 0).all() and list(x0["state"]) == ["u", "w", "theta"]
    res = _quiet(reconstruct, fl, None, CompatSettings(preset="sidpac_lon", initial_states="free"))
    tb = res.table.set_index("parameter")
    for p, v in truth_p.items():
        assert abs(tb.loc[p, "value"] - v) < 3 * tb.loc[p, "stderr"], (p, tb.loc[p, "value"], v, tb.loc[p, "stderr"])
    assert not res.initial_states["fixed"].any()
    # with the measured v, φ, ψ the model fits the outputs to about the noise
    assert res.residuals["alpha"]["rms"] < 1.5 * NOISE["alpha"]
    assert res.residuals["theta"]["rms"] < 1.5 * NOISE["theta"]


def test_scale_conventions_differ_only_in_the_bias_when_a_bias_is_estimated():
    """With a bias fitted, k(x − ref) + ref + b is k x + b' with b' = b + (1 − k) ref: same k, shifted b."""
    fl, _ = make_flight(32, duration_s=12.0)
    est = ("p_bias", "q_bias", "r_bias", "ax_bias", "ay_bias", "az_bias", "alpha_scale", "alpha_bias", "V_bias")
    base = dict(estimate=est, initial_states="fixed", initial_values="first", outputs=("V", "alpha", "theta"),
                step_tol=1e-7)
    res = {c: _quiet(reconstruct, fl, None, CompatSettings(scale_convention=c, **base))
           for c in ("absolute", "first_sample", "trim")}
    k = res["absolute"].value("alpha_scale")
    for c in ("first_sample", "trim"):
        assert res[c].value("alpha_scale") == pytest.approx(k, rel=1e-6)
    a = fl.values("alpha")
    # the trim reference is the measured mean over the segment; the first-sample one the model's first value
    b_trim = res["absolute"].value("alpha_bias") - (1 - k) * np.mean(a)
    assert res["trim"].value("alpha_bias") == pytest.approx(b_trim, abs=1e-7)
    ref0 = res["first_sample"].reconstructed["alpha"][0] - res["first_sample"].value("alpha_bias")
    b_first = res["absolute"].value("alpha_bias") - (1 - k) * ref0
    assert res["first_sample"].value("alpha_bias") == pytest.approx(b_first, abs=1e-6)


def test_scale_convention_matters_without_a_bias():
    """Data made with SIDPAC's deviation scale: only that convention recovers the scale factor without a bias."""
    fl, tp = _sidpac_lon_flight(33, k_alpha=1.10)
    est = ("ax_bias", "az_bias", "q_bias", "alpha_scale", "theta_scale")
    common = dict(estimate=est, measured_states=("v", "phi", "psi"), outputs=("V", "alpha", "theta"),
                  initial_states="fixed", initial_values="smoothed")
    right = _quiet(reconstruct, fl, None, CompatSettings(scale_convention="first_sample", **common))
    wrong = _quiet(reconstruct, fl, None, CompatSettings(scale_convention="absolute", **common))
    z_right = (right.value("alpha_scale") - 1.10) / right.stderr("alpha_scale")
    z_wrong = (wrong.value("alpha_scale") - 1.10) / wrong.stderr("alpha_scale")
    assert abs(z_right) < 2 and abs(z_wrong) > 3  # measured: 0.03 and 3.6
    # the absolute convention puts the scale error's offset (k − 1)·α₀ into k: 1.013 instead of 1.10
    assert abs(wrong.value("alpha_scale") - 1.10) > 0.05 > abs(right.value("alpha_scale") - 1.10)


def test_per_segment_instrument_errors():
    """A q bias that changes between two maneuvers: per-segment errors find both, the corrected flight applies each."""
    fl, _ = make_flight(34, duration_s=24.0)
    t = fl.time
    step = np.where(t < 12.0, 0.0, -0.8 * DEG)  # q bias 0.5 deg/s, then -0.3 deg/s
    fl = fl.with_channels([fl["q"].replace(values=fl.values("q") + step)])
    segs = [(0.0, 11.0), (13.0, 24.0)]
    per = _quiet(reconstruct, fl, None, CompatSettings(instrument_errors="per_segment"), segments=segs)
    tb = per.table.set_index("parameter")
    assert {"q_bias[0]", "q_bias[1]", "alpha_scale[0]", "alpha_scale[1]"} <= set(tb.index)
    for name, v in (("q_bias[0]", 0.5 * DEG), ("q_bias[1]", -0.3 * DEG)):
        assert abs(tb.loc[name, "value"] - v) < 3 * tb.loc[name, "stderr"], name
    shared = _quiet(reconstruct, fl, None, CompatSettings(), segments=segs)
    assert "q_bias" in set(shared.table["parameter"])
    # the corrected q removes each segment's own bias inside it, the mean in the gap
    q = per.corrected.values("q")
    for name, sel in (("q_bias[0]", t < 11.0), ("q_bias[1]", t > 13.0)):
        np.testing.assert_allclose(q[sel], fl.values("q")[sel] - tb.loc[name, "value"])
    gap = (t > 11.05) & (t < 12.95)
    mean = 0.5 * (tb.loc["q_bias[0]", "value"] + tb.loc["q_bias[1]", "value"])
    np.testing.assert_allclose(q[gap], fl.values("q")[gap] - mean)


def test_outputs_setting_and_initial_values():
    fl, tr = make_flight(35, duration_s=10.0)
    res = _quiet(reconstruct, fl, None, CompatSettings(outputs=("alpha", "theta", "phi"), initial_values="first"))
    assert res.info["outputs"] == ["alpha", "theta", "phi"]
    assert not any(p.startswith("V_") or p.startswith("beta") for p in res.table["parameter"])
    assert ("beta scale/bias", "beta is not among compat.outputs") in res.skipped
    fixed = _quiet(reconstruct, fl, None, CompatSettings(initial_states="fixed", initial_values="first"))
    x0 = fixed.initial_states.set_index("state")["value"]
    uvw = eq.body_velocity(fl.values("V")[0], fl.values("alpha")[0], fl.values("beta")[0])
    assert x0["u"] == pytest.approx(uvw[0]) and x0["theta"] == pytest.approx(fl.values("theta")[0])
    assert ("initial states", "fixed at the data values (first) by compat.initial_states = 'fixed'") in fixed.skipped


def test_bad_model_settings_are_one_line_config_errors():
    fl, _ = make_flight(36, duration_s=5.0)
    bad = [(dict(preset="sidpac"), "compat.preset = 'sidpac'"),
           (dict(measured_states=("v",), integrator="quaternion"), "needs compat.integrator = 'ab3'"),
           (dict(outputs=("theta",), measured_states=("theta",)), "cannot also be compat.measured_states"),
           (dict(outputs=("gamma",)), "compat.outputs: unknown name"),
           (dict(measured_states=("q",)), "compat.measured_states: unknown name"),
           (dict(scale_convention="relative"), "compat.scale_convention = 'relative'"),
           (dict(initial_values="median"), "compat.initial_values = 'median'"),
           (dict(step_tol=-1.0), "compat.step_tol"),
           (dict(recipe_names=(("gamma_bias", "x"),)), "compat.recipe_names: unknown parameter"),
           (dict(measured_states=("u", "v", "w"), outputs=("V", "theta")), "leave no air-data output")]
    for kw, msg in bad:
        with pytest.raises(ConfigError, match=msg.replace("(", r"\(").replace(")", r"\)")):
            reconstruct(fl, None, CompatSettings(**kw))
    with pytest.raises(EstimationError, match="compat.outputs: flight .* has no channel.*vn"):
        reconstruct(fl, None, CompatSettings(outputs=("V", "vn")))
    with pytest.raises(EstimationError, match="state 'psi'.*lacks psi"):
        reconstruct(fl.drop(["psi"]), None, CompatSettings(measured_states=("psi",)))


def test_preset_fills_only_what_is_left_at_default():
    s = resolve_settings(CompatSettings(preset="sidpac_lat", outputs=("beta", "phi")))
    assert s.outputs == ("beta", "phi") and s.measured_states == ("u", "w", "theta") and s.integrator == "ab3"
    assert resolve_settings(CompatSettings()).integrator == "quaternion"
    assert resolve_settings(CompatSettings(measured_states=("phi",))).integrator == "ab3"
    full = resolve_settings(CompatSettings(preset="full"))
    assert (full.measured_states, full.outputs, full.initial_states, full.scale_convention) == ((), (), "free",
                                                                                                "absolute")
    # recipe names come through the settings file as a TOML table
    st = Settings.from_dict({"compat": {"recipe_names": {"q_bias": "q bias"}}})
    fl, _ = make_flight(37, duration_s=6.0)
    res = _quiet(reconstruct, fl, None, st.compat)
    tb = res.table.set_index("parameter")
    assert tb.loc["q_bias", "recipe_name"] == "q bias" and tb.loc["p_bias", "recipe_name"] == ""


def test_default_model_is_the_full_preset():
    fl, _ = make_flight(38, duration_s=8.0)
    a = _quiet(reconstruct, fl, None, CompatSettings())
    b = _quiet(reconstruct, fl, None, CompatSettings(preset="full"))
    assert a.table.equals(b.table)
    z = (a.table["value"] - [ERRORS.get(p, 1.0 if p.endswith("_scale") else 0.0) for p in a.table["parameter"]]) \
        / a.table["stderr"]
    assert np.all(np.abs(z) < 3)
