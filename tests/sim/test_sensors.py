"""Sensor models: noise statistics, instrument errors exactly as stated, lever arms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fdtool.aircraft import AircraftConfig, Sensor
from fdtool.errors import ConfigError, MappingError
from fdtool.flight import Channel, FlightData
from fdtool.sim.sensors import SensorSpec, apply_sensors, gauss_markov

UNITS = {"p": "rad/s", "q": "rad/s", "r": "rad/s", "pdot": "rad/s^2", "qdot": "rad/s^2", "rdot": "rad/s^2",
         "V": "m/s", "alpha": "rad", "beta": "rad", "ax": "m/s^2", "ay": "m/s^2", "az": "m/s^2",
         "theta": "rad", "phi": "rad", "de": "rad", "da": "rad", "dr": "rad"}


def true_flight(n: int = 20001, dt: float = 0.01, constant: dict | None = None) -> FlightData:
    """A smooth 'true' flight with analytic rates and their derivatives."""
    t = np.arange(n) * dt
    w1, w2 = 2 * np.pi * 0.3, 2 * np.pi * 0.7
    sig = {
        "p": 0.2 * np.sin(w2 * t), "q": 0.1 * np.sin(w1 * t), "r": 0.05 * np.cos(w1 * t),
        "pdot": 0.2 * w2 * np.cos(w2 * t), "qdot": 0.1 * w1 * np.cos(w1 * t), "rdot": -0.05 * w1 * np.sin(w1 * t),
        "V": 100 + 2 * np.sin(0.1 * t), "alpha": 0.05 + 0.02 * np.sin(w1 * t), "beta": 0.01 * np.sin(w2 * t),
        "ax": 0.5 * np.sin(w1 * t), "ay": 0.3 * np.cos(w2 * t), "az": -9.81 + np.sin(w1 * t),
        "theta": 0.05 + 0.03 * np.sin(w1 * t), "phi": 0.1 * np.sin(0.2 * t),
        "de": 0.02 * np.sign(np.sin(w1 * t)), "da": 0.01 * np.sin(w2 * t), "dr": np.zeros(n),
    }
    if constant:
        sig = {k: np.full(n, float(v)) for k, v in constant.items()}
    return FlightData([Channel(k, t, v, UNITS[k]) for k, v in sig.items()], {"flight_id": "truth"})


def aircraft(**sensors) -> AircraftConfig:
    return AircraftConfig("test", 20.0, 10.0, 2.0, 1000.0, 1000.0, 2000.0, 2500.0, 50.0,
                          cg_m=(0.5, 0.0, 0.1),
                          sensors={k: Sensor(tuple(v)) for k, v in sensors.items()})


def test_white_noise_sigma_follows_seed000_convention_with_range_scale():
    f = true_flight()
    meas, err = apply_sensors(f, SensorSpec(noise_level=0.05, noise_scale="range"), None, np.random.default_rng(3))
    n = f.time.size
    assert err["noise_scale"] == "range"
    assert set(err["noise_sigma"]) == {"p", "q", "r", "pdot", "qdot", "rdot", "V", "alpha", "beta", "ax", "ay", "az",
                                       "theta", "phi"}
    for name, sig in err["noise_sigma"].items():
        x = f.values(name)
        assert sig == pytest.approx(0.05 * (x.max() - x.min()) / 3.0, rel=1e-12)
        e = meas.values(name) - x
        se = sig / math.sqrt(2 * (n - 1))  # standard error of a sample σ of Gaussian noise
        assert abs(e.std(ddof=1) - sig) < 3 * se, name
        assert abs(e.mean()) < 4 * sig / math.sqrt(n), name
    for c in ("de", "da", "dr"):  # none on control deflections
        np.testing.assert_array_equal(meas.values(c), f.values(c))
        assert c not in err["noise_sigma"]


def test_excitation_scale_is_rms_excursion_from_trim_over_the_windows():
    f = true_flight()
    t = f.time
    ref = {"V": np.full(t.size, 100.0), "alpha": np.full(t.size, 0.05)}
    windows = [(10.0, 40.0), (120.0, 150.0)]
    meas, err = apply_sensors(f, SensorSpec(noise_level=0.05), None, np.random.default_rng(3), reference=ref,
                              windows=windows)
    assert err["noise_scale"] == "excitation"
    inside = ((t >= 10) & (t <= 40)) | ((t >= 120) & (t <= 150))
    for name, sig in err["noise_sigma"].items():
        x = f.values(name)
        x0 = ref[name] if name in ref else x[0]  # no reference: the first sample (a flight starts in trim)
        assert sig == pytest.approx(0.05 * np.sqrt(np.mean((x - x0)[inside] ** 2)), rel=1e-12), name
        e = meas.values(name) - x
        assert abs(e.std(ddof=1) - sig) < 3 * sig / math.sqrt(2 * (t.size - 1)), name
    # a sinusoid about its trim: RMS = amplitude / sqrt(2), whatever happens outside the windows
    assert err["noise_sigma"]["alpha"] == pytest.approx(0.05 * 0.02 / math.sqrt(2), rel=0.01)
    # outside the windows nothing counts: a large excursion there leaves sigma as it was
    g = true_flight()
    v = np.array(g.values("V"))
    v[(t > 60) & (t < 100)] += 80.0  # a "departure" between the windows
    g2 = FlightData([Channel(c.name, t, v if c.name == "V" else c.values, c.unit) for c in g], g.meta)
    _, err2 = apply_sensors(g2, SensorSpec(noise_level=0.05), None, np.random.default_rng(3), reference=ref,
                            windows=windows)
    assert err2["noise_sigma"]["V"] == err["noise_sigma"]["V"]
    _, err3 = apply_sensors(g2, SensorSpec(noise_level=0.05, noise_scale="range"), None, np.random.default_rng(3))
    assert err3["noise_sigma"]["V"] > 10 * err["noise_sigma"]["V"]


def test_excitation_scale_without_windows_uses_the_whole_record():
    f = true_flight(2001)
    _, err = apply_sensors(f, SensorSpec(noise_level=0.1), None, np.random.default_rng(1), windows=[(5.0, 5.001)])
    q = f.values("q")
    assert err["noise_sigma"]["q"] == pytest.approx(0.1 * np.sqrt(np.mean((q - q[0]) ** 2)), rel=1e-12)
    with pytest.raises(ConfigError, match="noise_scale"):
        SensorSpec.from_dict({"noise_scale": "peak"})
    with pytest.raises(ConfigError, match="noise_scale"):
        apply_sensors(f, SensorSpec(noise_level=0.1, noise_scale="peak"), None, 1)
    assert SensorSpec.from_dict({"noise_scale": "range"}).to_dict()["noise_scale"] == "range"


def test_same_seed_same_output_and_streams_are_per_channel():
    f = true_flight(2001)
    s = SensorSpec(noise_level=0.1, colored={"q": (0.01, 0.5)})
    a, ea = apply_sensors(f, s, None, np.random.default_rng(7))
    b, eb = apply_sensors(f, s, None, np.random.default_rng(7))
    for c in f.names:
        np.testing.assert_array_equal(a.values(c), b.values(c))
    assert ea == eb
    c, _ = apply_sensors(f, SensorSpec(noise_level=0.1, colored={"q": (0.01, 0.5)}, seed_offset=1), None,
                         np.random.default_rng(7))
    assert not np.array_equal(a.values("q"), c.values("q"))
    # noise on fewer channels leaves the noise of the others unchanged
    d, _ = apply_sensors(f, SensorSpec(noise_level=0.1, channels=("q", "alpha")), None, np.random.default_rng(7))
    e_, _ = apply_sensors(f, SensorSpec(noise_level=0.1, channels=("q",)), None, np.random.default_rng(7))
    np.testing.assert_array_equal(d.values("q"), e_.values("q"))
    np.testing.assert_array_equal(e_.values("alpha"), f.values("alpha"))


def test_biases_scale_factors_delays_appear_exactly_as_stated():
    f = true_flight(3001)
    spec = SensorSpec(biases={"q": 0.01, "alpha": -0.002, "az": 0.3}, scale_factors={"alpha": 1.05, "V": 0.98},
                      delays_s={"alpha": 0.05, "V": 0.123})
    meas, err = apply_sensors(f, spec, None, np.random.default_rng(1))
    assert err["biases"] == {"q": 0.01, "alpha": -0.002, "az": 0.3}
    assert err["scale_factors"] == {"alpha": 1.05, "V": 0.98}
    assert err["delays_s"] == {"alpha": 0.05, "V": 0.123}
    t = f.time
    np.testing.assert_allclose(meas.values("q"), f.values("q") + err["biases"]["q"], atol=1e-15)
    np.testing.assert_allclose(meas.values("az"), f.values("az") + 0.3, atol=1e-14)
    # a delay of five samples is an exact shift (first value held before the start)
    a = f.values("alpha")
    want = 1.05 * np.r_[np.full(5, a[0]), a[:-5]] - 0.002
    np.testing.assert_allclose(meas.values("alpha"), want, atol=1e-14)
    # a delay between samples is a linear interpolation at t - τ
    want_V = 0.98 * np.interp(t - 0.123, t, f.values("V"))
    np.testing.assert_allclose(meas.values("V"), want_V, atol=1e-12)
    # and the delay is recovered from the data by cross-correlation to the sample
    x, y = f.values("V")[1000:2000], meas.values("V")[1000:2000] / 0.98
    lags = np.arange(0, 30)
    err_l = [np.sum((np.interp(t[1000:2000] - k * 0.01, t, f.values("V")) - y) ** 2) for k in lags]
    assert lags[int(np.argmin(err_l))] == 12
    assert x.size == y.size


def test_quantisation_on_grid_and_bounded():
    f = true_flight(2001)
    meas, err = apply_sensors(f, SensorSpec(quantization={"q": 0.001, "V": 0.25}), None, np.random.default_rng(1))
    for c, lsb in (("q", 0.001), ("V", 0.25)):
        v = meas.values(c)
        np.testing.assert_allclose(v / lsb, np.round(v / lsb), atol=1e-9)
        assert np.max(np.abs(v - f.values(c))) <= lsb / 2 + 1e-12
    assert err["quantization"] == {"q": 0.001, "V": 0.25}


def test_colored_noise_sigma_and_correlation_time():
    n, dt, sig, tau = 200000, 0.01, 0.02, 0.5
    x = gauss_markov(n, dt, sig, tau, np.random.default_rng(11))
    a = math.exp(-dt / tau)
    a_hat = float(np.dot(x[:-1], x[1:]) / np.dot(x[:-1], x[:-1]))
    assert abs(a_hat - a) < 4 * math.sqrt((1 - a * a) / n)  # AR(1) coefficient: the correlation time
    # variance of a correlated record: effective number of samples n (1 - a²)/(1 + a²)
    n_eff = n * (1 - a * a) / (1 + a * a)
    assert abs(x.var() / sig**2 - 1) < 4 * math.sqrt(2 / n_eff)
    # stationary from the first sample: the variance at k = 0 over many realisations
    x0 = np.array([gauss_markov(3, dt, sig, tau, np.random.default_rng(s))[0] for s in range(2000)])
    assert abs(x0.var() / sig**2 - 1) < 4 * math.sqrt(2 / 2000)


def test_colored_noise_in_apply_sensors_recorded():
    f = true_flight(5001)
    meas, err = apply_sensors(f, SensorSpec(colored={"p": (0.005, 2.0)}), None, np.random.default_rng(2))
    assert err["colored"] == {"p": {"sigma": 0.005, "tau_s": 2.0}}
    e = meas.values("p") - f.values("p")
    assert 0.001 < e.std() < 0.02 and np.corrcoef(e[:-1], e[1:])[0, 1] > 0.99


def test_lever_arms_hand_computed_constant_rates():
    # constant motion: V = 100 m/s, α = 0.05, β = 0, p q r = 0.1 0.2 0.05 rad/s, ω̇ = (0.5, -0.3, 0.2) rad/s²
    c = dict(p=0.1, q=0.2, r=0.05, pdot=0.5, qdot=-0.3, rdot=0.2, V=100.0, alpha=0.05, beta=0.0,
             ax=1.0, ay=0.0, az=-9.8, theta=0.05, phi=0.0, de=0.0, da=0.0, dr=0.0)
    f = true_flight(11, 0.1, constant=c)
    # positions in the config are relative to the reference point; the CG is at (0.5, 0, 0.1)
    ac = aircraft(alpha_vane=(5.5, 0.0, 0.1), beta_vane=(5.5, 1.0, 0.1), accelerometer=(1.5, 0.5, -0.1))
    meas, err = apply_sensors(f, SensorSpec(), ac, np.random.default_rng(0))
    # alpha vane at r = (5, 0, 0): ω × r = (q z - r y, r x - p z, p y - q x) = (0, 0.25, -1.0)
    u, w = 100 * math.cos(0.05), 100 * math.sin(0.05)
    assert meas.values("alpha")[0] == pytest.approx(math.atan2(w - 1.0, u), abs=1e-14)
    # first-order form α_v ≈ α - x q / V
    assert meas.values("alpha")[0] == pytest.approx(0.05 - 5 * 0.2 / 100, abs=1e-3)
    # beta vane at r = (5, 1, 0): ω × r = (-0.05, 0.25, 0.1 - 1.0)
    vs = np.array([u - 0.05, 0.25, w - 0.9])
    assert meas.values("beta")[0] == pytest.approx(math.asin(vs[1] / np.linalg.norm(vs)), abs=1e-14)
    # accelerometer at r = (1, 0.5, -0.2), textbook component form
    p, q, r, pd, qd, rd = 0.1, 0.2, 0.05, 0.5, -0.3, 0.2
    x, y, z = 1.0, 0.5, -0.2
    ax_s = 1.0 - (q * q + r * r) * x + (p * q - rd) * y + (p * r + qd) * z
    ay_s = 0.0 + (p * q + rd) * x - (p * p + r * r) * y + (q * r - pd) * z
    az_s = -9.8 + (p * r - qd) * x + (q * r + pd) * y - (p * p + q * q) * z
    np.testing.assert_allclose([meas.values(k)[0] for k in ("ax", "ay", "az")], [ax_s, ay_s, az_s], atol=1e-14)
    assert err["lever_arms"]["alpha_vane"]["position_m"] == pytest.approx([5.0, 0.0, 0.0])
    assert err["lever_arms"]["accelerometer"]["position_m"] == pytest.approx([1.0, 0.5, -0.2])
    assert err["angular_acceleration"] == "channels pdot qdot rdot"
    # V at the CG untouched without a pitot position
    np.testing.assert_array_equal(meas.values("V"), f.values("V"))


def test_lever_arm_without_angular_acceleration_channels_differentiates():
    f = true_flight(4001, 0.005).drop(["pdot", "qdot", "rdot"])
    ref = true_flight(4001, 0.005)
    ac = aircraft(accelerometer=(2.5, 0.0, 0.1))
    a, err = apply_sensors(f, SensorSpec(), ac, 0)
    b, _ = apply_sensors(ref, SensorSpec(), ac, 0)
    assert err["angular_acceleration"] == "differentiated p q r"
    # second-order differences: error h² ω̇''/3 r, about 1e-5 m/s² at the ends here
    np.testing.assert_allclose(a.values("az"), b.values("az"), atol=5e-5)


def test_logger_rate_resamples_and_keeps_sigma():
    f = true_flight(20001, 0.01)
    meas, err = apply_sensors(f, SensorSpec(noise_level=0.02, rate_hz=50.0), None, np.random.default_rng(5))
    assert meas.is_uniform and meas.dt == pytest.approx(0.02) and err["rate_hz"] == pytest.approx(50.0)
    e = meas.values("q") - f.values("q")[::2]
    sig = err["noise_sigma"]["q"]
    assert abs(e.std(ddof=1) - sig) < 3 * sig / math.sqrt(2 * (e.size - 1))


@pytest.mark.parametrize(
    "spec,match",
    [
        (SensorSpec(biases={"qq": 0.1}), "bias given for channel 'qq'"),
        (SensorSpec(delays_s={"q": -0.1}), "delay of 'q' must be non-negative"),
        (SensorSpec(quantization={"q": 0.0}), "quantization of 'q' must be positive"),
        (SensorSpec(colored={"q": (0.1, 0.0)}), "correlation time of 'q' must be positive"),
        (SensorSpec(colored={"q": 0.1}), "colored noise of 'q' must be"),
        (SensorSpec(noise_level=-0.1), "noise level"),
        (SensorSpec(scale_factors={"V": float("nan")}), "scale factor of 'V'"),
        (SensorSpec(channels=("h",)), "noise given for channel 'h'"),
        (SensorSpec(rate_hz=0.0), "rate_hz"),
        (SensorSpec(seed_offset=-1), "seed_offset"),
    ],
)
def test_bad_sensor_specs(spec, match):
    with pytest.raises(ConfigError, match=match):
        apply_sensors(true_flight(101), spec, None, np.random.default_rng(0))


def test_non_uniform_flight_and_bad_rng():
    f = true_flight(101)
    odd = f.with_channels([Channel("h", np.arange(50) * 0.3, np.zeros(50), "m")])
    with pytest.raises(MappingError, match="uniform"):
        apply_sensors(odd, SensorSpec(), None, 0)
    with pytest.raises(ConfigError, match="rng must be"):
        apply_sensors(f, SensorSpec(), None, "seed")


def _cockpit_lever_arm(path):
    """Least-squares position of ATTAS's cockpit accelerometer from the lever-arm model."""
    import scipy.io as sio

    from fdtool.sim.sensors import accelerometer_at

    d = sio.loadmat(path)[path.stem]
    D = math.pi / 180.0
    om = d[:, 6:9] * D
    omd = d[:, 16:19] * D
    zero = np.zeros((d.shape[0], 3))
    # a_s − a_cg is linear in r: one column per unit position
    M = np.stack([accelerometer_at(zero, om, omd, e) for e in np.eye(3)], axis=2)
    n = d.shape[0]
    y = np.r_[d[:, 4] - d[:, 2], d[:, 5] - d[:, 3]]  # AYCKP − AYCG, AZCKP − AZCG
    X = np.column_stack([np.r_[M[:, 1, :], M[:, 2, :]], np.r_[np.ones(n), np.zeros(n)], np.r_[np.zeros(n), np.ones(n)]])
    c = np.linalg.lstsq(X, y, rcond=None)[0]
    res = y - X @ c
    y0 = y - X[:, 3:] @ c[3:]  # the difference without the lever-arm terms (biases removed)
    return c[:3], float(res.std()), float(y0.std())


def test_lever_arm_model_explains_real_cockpit_accelerometer(flight_data_dir):
    # DLR ATTAS (real flights): accelerometers at the CG and in the cockpit.  The model
    # a_s = a_cg + ω̇×r + ω×(ω×r) must explain their difference with one fixed position.
    folder = flight_data_dir / "jategaonkar"
    paths = [folder / "fAttasElv1.mat", folder / "fAttasAilRud1.mat"]
    if not all(p.exists() for p in paths):
        pytest.skip("ATTAS files not found")
    (r1, res1, raw1), (r2, res2, raw2) = (_cockpit_lever_arm(p) for p in paths)
    assert 5.0 < r1[0] < 10.0  # the cockpit is several metres ahead of the CG
    assert abs(r1[0] - r2[0]) < 0.5  # the same position from an elevator and an aileron/rudder flight
    assert res1 < raw1 / 4 and res2 < raw2 / 3


def test_spec_from_dict_round_trip_and_errors():
    s = SensorSpec(noise_level=0.05, rate_hz=50.0, biases={"q": 0.01}, colored={"p": (0.01, 0.5)},
                   channels=("q", "p"), seed_offset=3)
    assert SensorSpec.from_dict(s.to_dict()) == s
    with pytest.raises(ConfigError, match="unknown key.*nois_level"):
        SensorSpec.from_dict({"nois_level": 0.1})
    with pytest.raises(ConfigError, match="biases must be a table"):
        SensorSpec.from_dict({"biases": 0.1})
    with pytest.raises(ConfigError, match="noise_level must be a number"):
        SensorSpec.from_dict({"noise_level": "high"})


def test_config_sensor_delays_are_applied_on_request():
    f = true_flight(1001)
    ac = AircraftConfig("test", 20.0, 10.0, 2.0, 1000.0, 1000.0, 2000.0, 2500.0,
                        sensors={"alpha_vane": Sensor((0.0, 0.0, 0.0), 0.03), "gyro": Sensor((0.0, 0.0, 0.0), 0.01)})
    off, e_off = apply_sensors(f, SensorSpec(delays_s={"alpha": 0.02}), ac, 0)
    on, e_on = apply_sensors(f, SensorSpec(delays_s={"alpha": 0.02}, config_delays=True), ac, 0)
    assert e_off["delays_s"] == {"alpha": 0.02}
    assert e_on["delays_s"] == pytest.approx({"alpha": 0.05, "p": 0.01, "q": 0.01, "r": 0.01})
    a = f.values("alpha")
    np.testing.assert_allclose(on.values("alpha"), np.r_[np.full(5, a[0]), a[:-5]], atol=1e-15)
    q = f.values("q")
    np.testing.assert_allclose(on.values("q"), np.r_[q[0], q[:-1]], atol=1e-15)
