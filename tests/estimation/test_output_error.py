"""Time-domain output error: simulated truth, several maneuvers, sensitivities, algorithms, bounds, errors."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fdtool.aircraft import load_aircraft
from fdtool.dynamics import build_model, load_model, simulate
from fdtool.errors import ConfigError, EstimationError
from fdtool.estimation.model_results import ModelDerivativeTable
from fdtool.estimation.output_error import Maneuver, OutputErrorSettings, fit_output_error, maneuvers_from_flight
from fdtool.sim import simulate_flight
from fdtool.sim.sensors import SensorSpec

#: every switch on the 0.05 s grid (the model holds its inputs where the simulator does)
F4_INPUTS = "de:3211@2,dt=0.5,amp=1.5;de:doublet@12,width=0.5,amp=-1.5"

SP = {"kind": "linear", "states": ["alpha", "q"], "inputs": ["de"], "outputs": ["alpha", "q"],
      "A": [["Z_alpha", "Z_q"], ["M_alpha", "M_q"]], "B": [["Z_de"], ["M_de"]], "state_biases": ["Z_0", "M_0"],
      "parameters": {"Z_alpha": {"value": -0.6, "recipe_name": "Za"}, "Z_q": 1.0, "M_alpha": -3.5, "M_q": -1.2,
                     "Z_de": -0.05, "M_de": -5.0, "Z_0": {"value": 0.0, "bias": True},
                     "M_0": {"value": 0.0, "bias": True}}}
TRUE = {"Z_alpha": -0.8, "Z_q": 0.97, "M_alpha": -4.0, "M_q": -1.5, "Z_de": -0.1, "M_de": -6.0}


def sp_maneuvers(n_man=2, seed=0, noise=(0.002, 0.004), trims=((0.05, 0.0), (0.08, 0.0))):
    """Short-period maneuvers from the exact model, each at its own trim (own biases and x0)."""
    rng = np.random.default_rng(seed)
    m = build_model("sp", SP)
    out = []
    for k in range(n_man):
        a0, q0 = trims[k]
        n = 300
        t = np.arange(n) * 0.02
        de = 0.02 * (((t > 1) & (t < 1.6)).astype(float) - ((t >= 1.6) & (t < 2.2))) + 0.01 * k
        p = dict(TRUE)
        # the bias holds the trim: 0 = A x_trim + B de_trim + b
        A = np.array([[p["Z_alpha"], p["Z_q"]], [p["M_alpha"], p["M_q"]]])
        b = -(A @ [a0, q0] + np.array([p["Z_de"], p["M_de"]]) * de[0])
        p.update({"Z_0": b[0], "M_0": b[1]})
        th = np.array([p[nm] for nm in m.parameter_names])
        Y = simulate(m, th, [a0, q0], de[:, None], 0.02)[0]
        Z = Y + rng.normal(size=Y.shape) * np.array(noise)
        out.append(Maneuver(t, de[:, None], Z, name=f"m{k + 1}"))
    return m, out


def test_linear_model_recovers_truth_with_own_biases_and_initial_states():
    m, mans = sp_maneuvers()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit_output_error(m, mans)
    t = res.table
    assert isinstance(t, ModelDerivativeTable) and res.method == "oe"
    assert t.names == ("Z_alpha", "Z_q", "M_alpha", "M_q", "Z_de", "M_de", "Z_0_s1", "Z_0_s2", "M_0_s1", "M_0_s2",
                       "x0_alpha_s1", "x0_alpha_s2", "x0_q_s1", "x0_q_s2")
    for n, v in TRUE.items():
        assert abs(t.value(n) - v) < 4 * t.se(n), n
    df = res.to_frame()
    assert list(df.columns[:3]) == ["model", "parameter", "recipe_name"] and df.recipe_name[0] == "Za"
    fit = res.extra["model_fit"]
    assert fit.converged and len(fit.whiteness) == 2 and fit.R.shape == (2, 2)
    assert np.asarray(res.measured).shape == (600, 2) and res.segment_slices == ((0, 300), (300, 600))


def test_scopes_of_biases_and_initial_states():
    m, mans = sp_maneuvers(trims=((0.05, 0.0), (0.05, 0.0)))
    st = OutputErrorSettings(biases="shared", initial_states="fixed")
    res = fit_output_error(m, mans, st)
    assert res.table.names == ("Z_alpha", "Z_q", "M_alpha", "M_q", "Z_de", "M_de", "Z_0", "M_0")
    # fixed initial states are the first measured samples (outputs named as the states)
    assert res.extra["model_fit"].initial_states[1]["alpha"] == mans[1].outputs[0, 0]
    # naming only (held biases cannot absorb the trims of these maneuvers: a few iterations suffice)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res2 = fit_output_error(m, [Maneuver(mm.time, mm.inputs, mm.outputs, {"alpha": 0.05, "q": 0.0})
                                    for mm in mans],
                                OutputErrorSettings(biases="fixed", initial_states="shared", free=("Z_0",),
                                                    fixed=("Z_q",), max_iter=2))
    assert res2.table.names == ("Z_alpha", "M_alpha", "M_q", "Z_de", "M_de", "Z_0_s1", "Z_0_s2", "x0_alpha", "x0_q")
    assert res2.extra["model_fit"].fixed["Z_q"] == 1.0


def test_analytic_and_finite_difference_sensitivities_and_algorithms_agree():
    m, mans = sp_maneuvers(n_man=1)
    ref = fit_output_error(m, mans, OutputErrorSettings(sensitivities="analytic"))
    for st in (OutputErrorSettings(sensitivities="central"), OutputErrorSettings(sensitivities="forward", rel_step=1e-7),
               OutputErrorSettings(algorithm="levenberg-marquardt"), OutputErrorSettings(noise="full")):
        r = fit_output_error(m, mans, st)
        tol = 1e-3 if st.noise == "full" else 1e-6
        np.testing.assert_allclose(r.table.values[:6], ref.table.values[:6], rtol=tol if st.noise != "full" else 0.2,
                                   atol=tol * 0.1)
        if st.noise != "full":
            np.testing.assert_allclose(r.table.stderr_conventional, ref.table.stderr_conventional, rtol=1e-4)


def test_bounds_and_start_values():
    m, mans = sp_maneuvers(n_man=1)
    mb = build_model("sp", {**SP, "parameters": {**SP["parameters"], "M_q": {"value": -1.2, "bounds": [-1.3, 0.0]}}})
    with pytest.warns(UserWarning):
        res = fit_output_error(mb, mans)
    assert res.table.value("M_q") == -1.3 and res.extra["model_fit"].at_bounds == ("M_q",)
    assert np.isnan(res.table.se("M_q"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r0 = fit_output_error(m, mans, OutputErrorSettings(max_iter=0), start={"M_q": -1.45})
    assert r0.table.value("M_q") == -1.45 and r0.fit["iterations"] == 0


def test_maneuver_from_named_signals():
    m, mans = sp_maneuvers(n_man=1)
    man = mans[0]
    sig = {"de": man.inputs[:, 0], "alpha": man.outputs[:, 0], "q": man.outputs[:, 1], "theta": 0 * man.time}
    again = Maneuver.from_signals(m, man.time, sig, x0={"alpha": 0.05}, name="m1")
    np.testing.assert_array_equal(again.outputs, man.outputs)
    assert again.x0 == {"alpha": 0.05} and again.dt == pytest.approx(0.02)
    with pytest.raises(EstimationError, match="no channel"):
        Maneuver.from_signals(m, man.time, {"de": man.inputs[:, 0]})


def test_bad_input_is_a_one_line_error():
    m, mans = sp_maneuvers(n_man=1)
    man = mans[0]
    with pytest.raises(EstimationError, match="not uniform"):
        Maneuver(np.r_[man.time[:-1], man.time[-1] + 0.5], man.inputs, man.outputs)
    with pytest.raises(EstimationError, match="NaN"):
        Maneuver(man.time, man.inputs, np.where(np.arange(300)[:, None] == 5, np.nan, man.outputs))
    with pytest.raises(EstimationError, match="2 outputs"):
        fit_output_error(build_model("sp", {**SP, "outputs": ["alpha"], "C": [[1, 0]]}), mans)
    with pytest.raises(ConfigError, match="not parameters"):
        fit_output_error(m, mans, OutputErrorSettings(free=("X_u",)))
    with pytest.raises(ConfigError, match="initial_states"):
        OutputErrorSettings(initial_states="estimated")
    with pytest.raises(ConfigError, match="unknown key"):
        OutputErrorSettings.from_mapping({"algorithmus": "gn"})
    with pytest.raises(EstimationError, match="nothing to estimate"):
        fit_output_error(m.with_free({n: False for n in m.parameter_names}), mans,
                         OutputErrorSettings(initial_states="fixed"))
    with pytest.raises(EstimationError, match="no maneuvers"):
        fit_output_error(m, [])


def _f4_run(fidelity: str, seed: int):
    ac = load_aircraft("configs/f4.toml")
    sim = simulate_flight(ac, F4_INPUTS, 20.0, dt=0.05, fidelity=fidelity,
                          noise=SensorSpec(noise_level=0.05, lever_arms=False), seed=seed)
    model = load_model("configs/f4_models.toml", "f4_lon" if fidelity == "nonlinear" else "f4_lon_linear",
                       aircraft=ac)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit_output_error(model, maneuvers_from_flight(sim.flight, model, [(0.0, 20.0)]))
    truth = sim.truth["derivatives"] if fidelity == "nonlinear" else sim.truth["dimensional"]
    return res, truth


def _check_truth(runs):
    covered, n = 0, 0
    for res, truth in runs:
        t = res.table
        ci = t.conf_int()
        for i, name in enumerate(t.names):
            if name in truth:
                assert abs(t.values[i] - truth[name]) < 4 * t.stderr[i], (name, t.values[i], truth[name])
                covered += ci[i, 0] <= truth[name] <= ci[i, 1]
                n += 1
    return covered / n


def test_linear_f4_truth_small_sample(repo_dir, monkeypatch):
    """The simulator's linear F-4, 5 % noise: every estimate within 4 sigma, intervals cover about 95 %.

    The 100-seed study is benchmarks/oe_truth.py (bias below 0.2 sd, coverage 90-98 %).
    """
    monkeypatch.chdir(repo_dir)
    assert _check_truth([_f4_run("linear", s) for s in range(8)]) >= 0.85


@pytest.mark.slow
def test_nonlinear_f4_truth_small_sample(repo_dir, monkeypatch):
    """The simulator's 6-DOF F-4 fitted by the longitudinal model with its own aerodynamics."""
    monkeypatch.chdir(repo_dir)
    assert _check_truth([_f4_run("nonlinear", s) for s in range(2)]) >= 0.75
