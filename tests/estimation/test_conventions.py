"""Conventions of an analysis (issue 15 items 1-5), each against a closed form: intercepts per model
(per segment, shared, none) in both methods, the use of every segment listed, the moment reference
point, the rate and lateral normalisation, engines with differential thrust, sensor biases."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from fdtool.errors import ConfigError
from fdtool.estimation import compute_coefficients, estimate, fit_equation_error
from fdtool.estimation.api import segment_use
from fdtool.estimation.coefficients import CoefficientData, engine_thrust, transfer_moments
from fdtool.estimation.frequency import fit_frequency_domain
from fdtool.estimation.models import ModelSpec, configured_models
from fdtool.flight import Channel, FlightData
from fdtool.report.tables import derivatives_json, derivatives_markdown
from fdtool.settings import EstimationSettings
from fdtool.vocabulary import Segment

from .helpers import simulate


def _segments(levels, n=200, seed=0):
    """Three segments of z = 2 x − 0.5 y + level_k + small noise, x and y at different mean levels."""
    rng = np.random.default_rng(seed)
    out = []
    for k, c in enumerate(levels):
        t = 10.0 * k + 0.05 * np.arange(n)
        x = 0.3 * k + np.sin(0.7 * t + k) + 0.1 * rng.standard_normal(n)
        y = -0.2 * k + np.cos(1.3 * t) + 0.1 * rng.standard_normal(n)
        z = 2.0 * x - 0.5 * y + c + 1e-3 * rng.standard_normal(n)
        out.append(CoefficientData(t, 0.05, {"Cm": z, "alpha": x, "de": y}, (t[0], t[-1])))
    return out


def _lstsq(datas, cols):
    X = np.vstack([np.column_stack([f(d) for f in cols]) for d in datas])
    z = np.concatenate([d["Cm"] for d in datas])
    th, *_ = np.linalg.lstsq(X, z, rcond=None)
    r = z - X @ th
    se = np.sqrt(np.diag(r @ r / (z.size - X.shape[1]) * np.linalg.inv(X.T @ X)))
    return th, se


SPEC = ModelSpec("Cm", "Cm", ("alpha", "de"))
CONV = dict(cov_type="conventional", methods=("ee",))


def test_shared_intercept_is_one_column_for_all_segments() -> None:
    datas = _segments([0.1, 0.1, 0.1])
    res = fit_equation_error(SPEC, datas, EstimationSettings(bias="shared", **CONV))
    assert res.table.names == ("Cm_alpha", "Cm_de", "Cm_0")
    th, se = _lstsq(datas, [lambda d: d["alpha"], lambda d: d["de"], lambda d: np.ones(len(d))])
    np.testing.assert_allclose(res.table.values, th, rtol=1e-10)
    np.testing.assert_allclose(res.table.stderr_conventional, se, rtol=1e-10)
    assert res.extra["bias"] == "shared"


def test_no_intercept_and_per_segment_intercepts() -> None:
    datas = _segments([0.0, 0.0, 0.0])
    res = fit_equation_error(SPEC, datas, EstimationSettings(bias="none", **CONV))
    assert res.table.names == ("Cm_alpha", "Cm_de")
    th, se = _lstsq(datas, [lambda d: d["alpha"], lambda d: d["de"]])
    np.testing.assert_allclose(res.table.values, th, rtol=1e-10)
    np.testing.assert_allclose(res.table.stderr_conventional, se, rtol=1e-10)
    per = fit_equation_error(SPEC, _segments([0.1, -0.2, 0.3]), EstimationSettings(**CONV))
    assert per.table.names[2:] == ("Cm_0_s1", "Cm_0_s2", "Cm_0_s3")
    np.testing.assert_allclose(per.table.values[2:], [0.1, -0.2, 0.3], atol=1e-3)
    # a model's own bias key wins over the setting; intercept = false is "none"
    spec = configured_models({"models": {"Cm": {"output": "Cm", "regressors": ["alpha", "de"], "bias": "shared"}}})
    assert spec["Cm"].bias_mode("per_segment") == "shared"
    assert ModelSpec("Cm", "Cm", ("alpha",), intercept=False).bias_mode("shared") == "none"
    with pytest.raises(ConfigError, match="bias"):
        configured_models({"models": {"Cm": {"output": "Cm", "regressors": ["alpha"], "bias": "one"}}})


@pytest.mark.parametrize("bias, levels", [("per_segment", [0.4, -0.3, 0.2]), ("shared", [0.25] * 3),
                                          ("none", [0.0] * 3)])
def test_frequency_domain_honours_the_intercept(bias, levels) -> None:
    """Noise-free z = 2x − 0.5y + c: the frequency domain recovers θ exactly when its bias treatment
    matches the data, and is off when it does not (a shared level taken as none)."""
    datas = _segments(levels)
    X = [np.column_stack([d["alpha"], d["de"]]) for d in datas]
    y = [2.0 * d["alpha"] - 0.5 * d["de"] + c for d, c in zip(datas, levels)]
    f = np.arange(0.1, 2.0, 0.05)
    res = fit_frequency_domain(X, y, 0.05, f, ["Cm_alpha", "Cm_de"], bias=bias, emit_warnings=False)
    np.testing.assert_allclose(res.table.values, [2.0, -0.5], rtol=1e-9)
    if bias == "shared":
        wrong = fit_frequency_domain(X, y, 0.05, f, ["Cm_alpha", "Cm_de"], bias="none", emit_warnings=False)
        assert abs(wrong.table.values[0] - 2.0) > 1e-3


def _flight(n=400, dt=0.02):
    t = dt * np.arange(n)
    s, c = np.sin(1.1 * t), np.cos(0.7 * t)
    ch = {"p": 0.05 * s, "q": 0.03 * c, "r": -0.02 * s * c, "ax": 1.0 + 0.2 * s, "ay": 0.3 * c,
          "az": -9.5 + 0.5 * s, "V": 100.0 + c, "alpha": 0.05 + 0.01 * s, "beta": 0.01 * c, "qbar": 6000.0 + 50 * s,
          "de": 0.01 * s, "da": 0.01 * c, "dr": 0.005 * s, "thrust_left": 20000.0 + 500 * s,
          "thrust_right": 18000.0 - 300 * c}
    units = {"p": "rad/s", "q": "rad/s", "r": "rad/s", "V": "m/s", "qbar": "Pa", "thrust_left": "N",
             "thrust_right": "N"}
    return FlightData([Channel(k, t, v, units.get(k, "m/s^2" if k[0] == "a" and len(k) == 2 else "rad"))
                       for k, v in ch.items()], {"flight_id": "conv"})


def _ac(**kw):
    _, ac, _ = simulate(0, duration=2.0)
    return ac.replace(**kw)


OPTS = dict(smoothing="none", differentiation="central5")


def test_moment_reference_point_transfers_with_the_force_coefficients() -> None:
    fl, ac = _flight(), _ac()
    arm = np.array([0.4, -0.1, 0.3])
    a = compute_coefficients(fl, ac, **OPTS)
    b = compute_coefficients(fl, ac.replace(moment_reference_m=tuple(arm + np.asarray(ac.cg_m))), **OPTS)
    x, y, z = arm
    bb, c = ac.span_m, ac.chord_m
    np.testing.assert_allclose(b["Cm"], a["Cm"] - a["CX"] * z / c + a["CZ"] * x / c, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(b["Cl"], a["Cl"] - a["CZ"] * y / bb + a["CY"] * z / bb, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(b["Cn"], a["Cn"] - a["CY"] * x / bb + a["CX"] * y / bb, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(b["CX"], a["CX"])
    # the kernel: a pure force on the reference point's lever arm
    t = transfer_moments({"Cl": np.zeros(1), "Cm": np.zeros(1), "Cn": np.zeros(1)},
                         {"CX": np.ones(1), "CY": np.zeros(1), "CZ": np.zeros(1)}, [0, 2.0, 1.0], 4.0, 2.0)
    assert t["Cm"][0] == pytest.approx(-0.5) and t["Cn"][0] == pytest.approx(0.5) and t["Cl"][0] == 0
    assert "m from the CG" in b.sources["moments"]


def test_rate_normalisation_and_half_span() -> None:
    fl, ac = _flight(), _ac()
    a = compute_coefficients(fl, ac, **OPTS)
    b = compute_coefficients(fl, ac.replace(rate_normalization="V", lateral_reference="half_span"), **OPTS)
    np.testing.assert_allclose(b["qhat"], 2 * a["qhat"], rtol=1e-13)      # c/V against c/2V
    np.testing.assert_allclose(b["phat"], a["phat"], rtol=1e-13)          # (b/2)/V = b/2V
    np.testing.assert_allclose(b["Cl"], 2 * a["Cl"], rtol=1e-12)          # moment over half the length
    np.testing.assert_allclose(b["Cn"], 2 * a["Cn"], rtol=1e-12)
    np.testing.assert_allclose(b["Cm"], a["Cm"], rtol=1e-13)
    conv = ac.replace(rate_normalization="V", lateral_reference="half_span").conventions()
    assert conv["rate_normalization"] == "p̂ = p·(b/2)/V, q̂ = q·c̄/V, r̂ = r·(b/2)/V"
    assert conv["lateral_length_m"] == pytest.approx(ac.span_m / 2)


def test_engines_differential_thrust_removed() -> None:
    fl, ac = _flight(), _ac()
    eng = [{"name": "L", "position_m": [-1.0, -3.0, -0.6], "incidence_deg": 4.0, "thrust_channel": "thrust_left"},
           {"name": "R", "position_m": [-1.0, 3.0, -0.6], "incidence_deg": 4.0, "thrust_channel": "thrust_right"}]
    a = compute_coefficients(fl, ac, **OPTS)
    b = compute_coefficients(fl, ac.replace(propulsion={"engines": eng}), **OPTS)
    TL, TR = fl.values("thrust_left"), fl.values("thrust_right")
    e = np.radians(4.0)
    qS = fl.values("qbar") * ac.wing_area_m2
    np.testing.assert_allclose(b["CX"], a["CX"] - (TL + TR) * np.cos(e) / qS, rtol=1e-12)
    np.testing.assert_allclose(b["CZ"], a["CZ"] + (TL + TR) * np.sin(e) / qS, rtol=1e-12)
    My = (-0.6 * np.cos(e) + -1.0 * np.sin(e)) * (TL + TR)       # z T cos e + x T sin e
    Mz = 3.0 * np.cos(e) * (TL - TR)                               # -y T cos e, summed: the differential thrust
    Mx = 3.0 * np.sin(e) * (TL - TR)                               # y F_z with F_z = -T sin e
    np.testing.assert_allclose(b["Cm"], a["Cm"] - My / (qS * ac.chord_m), rtol=1e-12)
    np.testing.assert_allclose(b["Cn"], a["Cn"] - Mz / (qS * ac.span_m), rtol=1e-12)
    np.testing.assert_allclose(b["Cl"], a["Cl"] - Mx / (qS * ac.span_m), rtol=1e-12, atol=1e-15)
    F, M = engine_thrust([np.ones(1)], [[0.0, 2.0, 0.0]], [0.0])
    np.testing.assert_allclose(M, [[0.0, 0.0, -2.0]])
    with pytest.raises(Exception, match="thrust_channel"):
        compute_coefficients(fl, ac.replace(propulsion={"engines": [{**eng[0], "thrust_channel": "thrust"}]}), **OPTS)


def test_sensor_biases_and_the_rates_of_the_rate_regressors() -> None:
    from fdtool.aircraft import Sensor

    fl, ac = _flight(), _ac()
    bias = (1e-3, 2e-3, -1e-3)
    acb = ac.replace(sensors={"rate_gyro": Sensor(bias=bias), "accelerometer": Sensor(bias=(0.1, 0.0, -0.2))})
    a = compute_coefficients(fl, ac, **OPTS, smooth_regressors=False)
    m = compute_coefficients(fl, acb, **OPTS, smooth_regressors=False, rate_source="measured")
    u = compute_coefficients(fl, acb, **OPTS, smooth_regressors=False, rate_source="uncorrected")
    V = fl.values("V")
    np.testing.assert_allclose(m["qhat"], a["qhat"] - 2e-3 * ac.chord_m / (2 * V), rtol=1e-12)
    np.testing.assert_allclose(u["qhat"], a["qhat"], rtol=1e-13)
    np.testing.assert_allclose(m["CX"], a["CX"] - ac.mass_kg * 0.1 / (fl.values("qbar") * ac.wing_area_m2),
                               rtol=1e-12)


def _three_segment_flight():
    """A flight of both axes (0-20 s) followed by one of the longitudinal axis alone (20.02-40.02 s)."""
    a, ac, _ = simulate(3, duration=20.0)
    b, _, _ = simulate(4, duration=20.0, axes="longitudinal")
    shift = a.t_end + 0.02
    chans = [Channel(n, np.concatenate([a[n].time, b[n].time + shift]), np.concatenate([a[n].values, b[n].values]),
                     a[n].unit) for n in a.names if n in b]
    return FlightData(chans, {"flight_id": "three"}), ac, [(0.0, 10.0), (10.0, 20.0), (shift + 1.0, shift + 12.0)]


def test_three_segments_one_without_lateral_motion_listed_per_model() -> None:
    fl, ac, segs = _three_segment_flight()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = estimate(fl, ac, segs, EstimationSettings(methods=("ee",)))
    by = {r.model: r for r in res}
    assert {"Cm", "Cl", "Cn"} <= set(by)
    for model in ("Cl", "Cn", "Cm"):
        use = by[model].extra["segment_use"]
        assert [u["used"] for u in use] == [True, True, True]  # user segments: every model uses all
        assert by[model].fit["n_segments"] == 3
    lat = by["Cl"].extra["segment_use"]
    assert "does not excite the lateral axis" in lat[2]["reason"]
    assert "does not excite" not in lat[0]["reason"]
    # assigned to an axis: the lateral models list it as not used, with the reason
    assigned = [Segment.from_range(*s) for s in segs]
    assigned[2] = Segment(segs[2][0], segs[2][1], "longitudinal", "manual", rating="usable",
                          evidence={"assigned_axes": ["longitudinal"]})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res2 = estimate(fl, ac, assigned, EstimationSettings(methods=("ee",)))
    cl = next(r for r in res2 if r.model == "Cl")
    assert [u["used"] for u in cl.extra["segment_use"]] == [True, True, False]
    assert cl.extra["segment_use"][2]["reason"] == "assigned to longitudinal by the user: the model is lateral"
    assert cl.fit["n_segments"] == 2
    cm = next(r for r in res2 if r.model == "Cm")
    assert [u["used"] for u in cm.extra["segment_use"]] == [True, True, True]
    # the listing is in derivatives.json and derivatives.md
    j = json.loads(derivatives_json(res2))
    cl_j = next(m for m in j["models"] if m["model"] == "Cl")
    assert [u["used"] for u in cl_j["segment_use"]] == [True, True, False]
    assert cl_j["conventions"]["moment_reference"] == "CG"
    md = derivatives_markdown(res2)
    assert "| segment (s) | used | reason |" in md and "assigned to longitudinal by the user" in md


def test_detected_segments_keep_their_axis() -> None:
    segs = [Segment(0.0, 5.0, "longitudinal", "doublet"), Segment(5.0, 9.0, "lateral", "doublet")]
    use = segment_use(ModelSpec("Cl", "Cl", ("beta",), axis="lateral"), segs, [("longitudinal",), ("lateral",)])
    assert [u["used"] for u in use] == [False, True]
    assert use[0]["reason"] == "detected longitudinal maneuver: the model is lateral"


def test_segment_axis_on_the_command_line() -> None:
    from fdtool.cli.options import build_settings, parse_segment

    assert parse_segment("1:2") == (1.0, 2.0)
    assert parse_segment("1:2:lat") == (1.0, 2.0, "lateral")
    with pytest.raises(ConfigError, match="lon or lat"):
        parse_segment("1:2:x")
    s = build_settings(None, None, [(1.0, 2.0), (3.0, 4.0, "longitudinal")])
    assert s.maneuvers.segments == ((1.0, 2.0), (3.0, 4.0))
    assert s.maneuvers.segment_axes == ("", "longitudinal")
    with pytest.raises(ConfigError, match="segment_axes"):
        build_settings(None, None, [(1.0, 2.0)], ["maneuvers.segment_axes=['lateral', 'lateral']"])
