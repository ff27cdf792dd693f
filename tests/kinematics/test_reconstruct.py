"""Output-error instrument-error estimation against exact kinematic truth."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fdtool.aircraft import AircraftConfig, Sensor
from fdtool.errors import ConfigError, EstimationError, IdentifiabilityWarning
from fdtool.flight import FlightData
from fdtool.kinematics import CompatibilityResult, reconstruct
from fdtool.settings import CompatSettings

from ._truth import DEG, ERRORS, make_flight

VANE_A = (5.0, 0.4, 0.3)
VANE_B = (5.0, 0.0, -0.4)
ACCEL = (1.0, 0.2, 0.3)


def _aircraft(**sensors) -> AircraftConfig:
    return AircraftConfig(name="testbed", wing_area_m2=20.0, span_m=10.0, chord_m=2.0, mass_kg=3000.0,
                          Ixx_kgm2=5000.0, Iyy_kgm2=8000.0, Izz_kgm2=12000.0,
                          sensors={k: Sensor(tuple(v)) for k, v in sensors.items()})


def _truth_of(res: CompatibilityResult, errors: dict) -> np.ndarray:
    return np.array([errors.get(p, 1.0 if p.endswith("_scale") else 0.0) for p in res.table["parameter"]])


def _z(res: CompatibilityResult, errors: dict) -> np.ndarray:
    tb = res.table
    return (tb["value"].to_numpy() - _truth_of(res, errors)) / tb["stderr"].to_numpy()


def test_recovers_injected_errors_with_lever_arms():
    ac = _aircraft(alpha_vane=VANE_A, beta_vane=VANE_B, accelerometer=ACCEL)
    fl, tr = make_flight(7, vane_alpha=VANE_A, vane_beta=VANE_B, accel_pos=ACCEL, duration_s=30.0)
    res = reconstruct(fl, ac)
    assert res.info["converged"]
    assert res.table["determined"].all()
    z = _z(res, ERRORS)
    assert np.all(np.abs(z) < 3.0), dict(zip(res.table["parameter"], np.round(z, 2)))
    # the injected errors are found significant; the scale factors without error are not far from 1
    sig = dict(zip(res.table["parameter"], res.table["significant"]))
    for p in ("q_bias", "alpha_scale", "alpha_bias", "beta_bias", "V_bias", "az_bias"):
        assert sig[p], p
    # residuals at the noise level (0.1 deg on alpha, 0.3 m/s on V)
    assert res.residuals["alpha"]["rms"] < 1.2 * 0.1 * DEG
    assert res.residuals["V"]["rms"] < 1.2 * 0.3
    # the corrected flight: alpha at the CG, rates without bias
    c = res.corrected
    assert c.names == fl.names
    assert np.sqrt(np.mean((c.values("alpha") - tr["alpha"]) ** 2)) < 0.15 * DEG
    assert np.sqrt(np.mean((c.values("q") - tr["q"]) ** 2)) < 0.12 * DEG
    assert np.sqrt(np.mean((c.values("az") - tr["az_cg"]) ** 2)) < 0.05
    assert c.history[-1].name == "compat"
    d = res.to_dict()
    assert {r["parameter"] for r in d["parameters"]} == set(res.table["parameter"])


def test_lever_arms_matter():
    """Ignoring a 5 m vane lever arm leaves alpha residuals well above the noise."""
    fl, _ = make_flight(8, vane_alpha=(12.0, 0.0, 0.0), duration_s=20.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        blind = reconstruct(fl, None)
    seeing = reconstruct(fl, _aircraft(alpha_vane=(12.0, 0.0, 0.0)))
    assert seeing.residuals["alpha"]["rms"] < 1.15 * 0.1 * DEG
    assert blind.residuals["alpha"]["rms"] > 1.3 * seeing.residuals["alpha"]["rms"]
    assert ("sensor lever arms", "no aircraft config; all sensors taken at the CG") in blind.skipped


def test_standard_errors_are_realistic_over_seeds():
    """Over 40 seeds the 95 % intervals cover the truth about 95 % of the time."""
    Z = []
    for seed in range(40):
        fl, _ = make_flight(1000 + seed, duration_s=8.0, rate_hz=25.0, amp=1.5)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = reconstruct(fl, None)
        Z.append(_z(res, ERRORS))
    Z = np.array(Z)
    cover = float(np.mean(np.abs(Z) < 1.96))
    assert 0.90 <= cover <= 0.99, cover
    # no parameter's σ is badly off: the z spread of each stays near 1
    rmsz = np.sqrt(np.mean(Z ** 2, axis=0))
    assert np.all(rmsz < 1.6) and np.all(rmsz > 0.5), rmsz


def test_clean_flights_show_no_errors_beyond_chance():
    n_sig = n_all = 0
    for seed in range(8):
        fl, _ = make_flight(2000 + seed, errors={}, duration_s=10.0, rate_hz=25.0)
        res = reconstruct(fl, None)
        n_sig += int(res.table["significant"].sum())
        n_all += len(res.table)
    # 5 % false alarms expected (about 5 of 104); 14 or more has probability < 0.1 %
    assert n_sig <= 13, (n_sig, n_all)


def test_missing_channels_run_what_they_can():
    fl, _ = make_flight(9, duration_s=15.0, channels=("p", "q", "r", "ax", "ay", "az", "phi", "theta", "V", "alpha"))
    res = reconstruct(fl, None)
    params = set(res.table["parameter"])
    assert "alpha_scale" in params and "q_bias" in params
    assert not any(p.startswith("beta") for p in params)
    checks = {c for c, _ in res.skipped}
    assert "beta scale/bias" in checks and "psi reconstruction" in checks
    z = _z(res, ERRORS)
    assert np.all(np.abs(z[res.table["determined"].to_numpy()]) < 3.0)
    # explicitly requested parameters of absent channels are reported as skipped, not as numbers
    res2 = reconstruct(fl, None, CompatSettings(estimate=("q_bias", "alpha_bias", "beta_bias")))
    assert list(res2.table["parameter"]) == ["q_bias", "alpha_bias"]
    assert ("beta_bias", "no channel 'beta' in the flight") in res2.skipped


def test_missing_inputs_and_outputs_are_errors():
    fl, _ = make_flight(1, duration_s=5.0)
    with pytest.raises(EstimationError, match="lacks input channel.*q"):
        reconstruct(fl.drop(["q"]), None)
    with pytest.raises(EstimationError, match="neither air data"):
        reconstruct(fl.drop(["V", "alpha", "beta"]), None)
    with pytest.raises(ConfigError, match="compat.estimate.*'gamma_bias'"):
        reconstruct(fl, None, CompatSettings(estimate=("gamma_bias",)))
    with pytest.raises(ConfigError, match="compat.cov_type"):
        reconstruct(fl, None, CompatSettings(cov_type="robust"))
    with pytest.raises(EstimationError, match="segment 100:120"):
        reconstruct(fl, None, segments=[(100.0, 120.0)])
    bad = fl.with_channels([fl["p"].replace(values=np.where(np.arange(len(fl["p"])) == 3, np.nan, fl.values("p")))])
    with pytest.raises(EstimationError, match="'p'.*NaN"):
        reconstruct(bad, None)
    uneven = FlightData([c.replace(time=c.time * (1 + 0.01 * (c.name == "q"))) for c in fl])
    with pytest.raises(EstimationError, match="uniform"):
        reconstruct(uneven, None)


def test_confounded_parameter_is_reported_undetermined():
    """Without inertial velocity, heading enters only the psi output: psi_bias and psi0 are one."""
    fl, _ = make_flight(11, duration_s=10.0)
    with pytest.warns(IdentifiabilityWarning, match="psi_bias"):
        res = reconstruct(fl, None, CompatSettings(estimate=("q_bias", "r_bias", "psi_bias", "alpha_bias", "V_bias")))
    row = res.table.set_index("parameter").loc["psi_bias"]
    assert not row["determined"] and np.isnan(row["value"]) and not row["significant"]
    assert "psi0[0]" in row["note"]
    others = res.table.set_index("parameter").drop("psi_bias")
    assert others["determined"].all() and np.isfinite(others["value"]).all()


def test_segments_and_determinism():
    fl, _ = make_flight(12, duration_s=20.0)
    segs = [(0.0, 9.0), (11.0, 20.0)]
    a = reconstruct(fl, None, segments=segs)
    b = reconstruct(fl, None, segments=segs)
    assert a.table.equals(b.table)
    assert sorted(set(a.initial_states["segment"])) == [0, 1]
    assert len(a.time) < len(fl.time)
    z = _z(a, ERRORS)
    assert np.all(np.abs(z) < 3.0)


def test_wind_and_delay_estimation():
    wind = (6.0, -4.0, 0.5)
    ch = ("p", "q", "r", "ax", "ay", "az", "phi", "theta", "psi", "V", "alpha", "beta", "vn", "ve", "vd")
    fl, tr = make_flight(13, duration_s=20.0, channels=ch, wind_ned=wind)
    tau = 0.08
    t = fl.time
    # the alpha sensor reports the value of tau seconds ago
    a = fl.values("alpha")
    fl = fl.with_channels([fl["alpha"].replace(values=np.interp(t - tau, t, a))])
    res = reconstruct(fl, None, CompatSettings(wind=True, delays=True))
    assert {"wind_n", "wind_e", "wind_d", "alpha_delay", "V_delay", "beta_delay"} <= set(res.table["parameter"])
    tb = res.table.set_index("parameter")
    truth = dict(ERRORS, wind_n=wind[0], wind_e=wind[1], wind_d=wind[2], alpha_delay=tau)
    for p, row in tb.iterrows():
        assert row["determined"], p
        assert abs(row["value"] - truth.get(p, 1.0 if p.endswith("_scale") else 0.0)) < 3 * row["stderr"], p


def test_corrected_flight_records_lever_arm_corrections():
    """Later stages read the compat step so that lever arms are not corrected twice."""
    ac = _aircraft(alpha_vane=VANE_A, accelerometer=ACCEL)
    fl, tr = make_flight(14, vane_alpha=VANE_A, accel_pos=ACCEL, duration_s=10.0,
                         channels=("p", "q", "r", "ax", "ay", "az", "phi", "theta", "V", "alpha"))
    res = reconstruct(fl, ac)
    step = res.corrected.history[-1]
    assert step.name == "compat"
    assert step.params["accelerometer_to_cg"] and step.params["vanes_to_cg"]
    # the significant corrections are applied, the others listed as not applied
    # (compat.apply_significant_only)
    tb = res.table.set_index("parameter")
    assert set(step.params["applied"]) == set(tb.index[tb["significant"]])
    assert set(step.params["not_applied"]) == set(tb.index[~tb["significant"]])
    assert all(tb.loc[p, "note"].startswith("not applied") for p in step.params["not_applied"])
    # alpha moved to the CG although there is no beta channel: the time-varying lever-arm
    # effect (q x / V, about ±0.5 deg here) is gone; the offset is the alpha_bias uncertainty
    err = res.corrected.values("alpha") - tr["alpha"]
    assert np.std(err) < 0.15 * DEG
    assert abs(np.mean(err)) < 3 * res.stderr("alpha_bias") + 0.05 * DEG
    plain = reconstruct(fl, None).corrected.history[-1]
    assert not plain.params["accelerometer_to_cg"] and not plain.params["vanes_to_cg"]


def test_output_dropouts_are_masked():
    """Samples missing from an output (NaN, e.g. vane dropouts) are left out of the fit."""
    fl, _ = make_flight(15, duration_s=15.0)
    a = fl.values("alpha").copy()
    rng = np.random.default_rng(0)
    a[:5] = np.nan  # also at the start, where the initial state is taken
    a[rng.choice(a.size, a.size // 10, replace=False)] = np.nan
    res = reconstruct(fl.with_channels([fl["alpha"].replace(values=a)]), None)
    assert res.residuals["alpha"]["n"] == int(np.isfinite(a).sum())
    z = _z(res, ERRORS)
    assert np.all(np.abs(z) < 3.0), dict(zip(res.table["parameter"], np.round(z, 2)))
    import matplotlib.pyplot as plt

    fig = res.plot()  # the one-line hand-off to fdtool.plotting.compat
    assert len(fig.axes) == len(res.measured)
    plt.close(fig)


def test_gyro_scale_factors_on_request():
    """Rate-gyro scale factors (not in the default set) enter the integration like the biases."""
    errors = dict(ERRORS, p_scale=0.95, q_scale=0.96, r_scale=1.03)
    fl, _ = make_flight(16, errors=errors, duration_s=20.0)
    names = ("p_bias", "q_bias", "r_bias", "ax_bias", "ay_bias", "az_bias", "V_bias", "alpha_scale",
             "alpha_bias", "beta_bias", "p_scale", "q_scale", "r_scale")
    res = reconstruct(fl, None, CompatSettings(estimate=names, apply_significant_only=False))
    assert res.table["determined"].all()
    z = _z(res, errors)
    assert np.all(np.abs(z) < 3.0), dict(zip(res.table["parameter"], np.round(z, 2)))
    tb = res.table.set_index("parameter")
    assert tb.loc["p_scale", "significant"] and tb.loc["q_scale", "stderr"] < 0.01
    np.testing.assert_allclose(res.corrected.values("q"), (fl.values("q") - tb.loc["q_bias", "value"])
                               / tb.loc["q_scale", "value"])
