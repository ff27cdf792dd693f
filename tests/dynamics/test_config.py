"""Model tables in TOML: schema, error messages, user functions, transfer functions, lookup."""

from __future__ import annotations

import pickle
import textwrap

import numpy as np
import pytest

from fdtool.aircraft import load_aircraft
from fdtool.dynamics import build_model, load_model, resolve_model, simulate
from fdtool.errors import ConfigError

SHORT_PERIOD = {"kind": "linear", "states": ["alpha", "q"], "inputs": ["de"],
                "A": [["Z_alpha", 1], ["M_alpha", "M_q"]], "B": [["Z_de"], ["M_de"]],
                "parameters": {"Z_alpha": -0.8, "M_alpha": -4.0, "M_q": -1.5, "Z_de": -0.1, "M_de": -6.0}}


@pytest.mark.parametrize("table,match", [
    ({**SHORT_PERIOD, "kind": "nonlinear"}, "kind = 'nonlinear'"),
    ({**SHORT_PERIOD, "Amatrix": []}, "unknown key"),
    ({**SHORT_PERIOD, "parameters": {"M_q": {"value": -1.0, "bnds": [0, 1]}}}, "unknown key"),
    ({**SHORT_PERIOD, "parameters": {"M_q": {"free": True}}}, "no value"),
    ({**SHORT_PERIOD, "parameters": {"M_q": "fast"}}, "must be a number"),
    ({**SHORT_PERIOD, "constants": {"k": "2*j"}}, "not defined before"),
    ({**SHORT_PERIOD, "states": "alpha"}, "list of names"),
    ({**SHORT_PERIOD, "fit": "fast"}, "must be a table"),
    ({"kind": "user", "states": ["x"], "outputs": ["x"]}, "needs function"),
    ({"kind": "transfer_function", "input": "de"}, "needs output"),
    ({"kind": "transfer_function", "input": "de", "output": "q", "numerator": [1, 2, 3], "denominator": [1, 1]},
     "improper"),
])
def test_bad_tables_name_the_problem(table, match):
    with pytest.raises(ConfigError, match=match) as e:
        build_model("m", table, where="cfg.toml: [dynamics.m]")
    assert "\n" not in str(e.value)


def test_aircraft_constants_and_fit_options(configs_dir):
    ac = load_aircraft(configs_dir / "f4.toml")
    m = load_model(configs_dir / "f4_models.toml", "f4_lon", aircraft=ac)
    assert m.constants["S"] == ac.wing_area_m2 and m.constants["V0"] == ac.flight_condition["V_mps"]
    sp = build_model("sp", {**SHORT_PERIOD, "fit": {"initial_states": "fixed"}})
    assert sp.fit_options == {"initial_states": "fixed"}
    assert pickle.loads(pickle.dumps(m)).coefficients["CL"].text == m.coefficients["CL"].text


def test_lookup_in_aircraft_config_and_model_files(tmp_path, configs_dir):
    f = tmp_path / "models.toml"
    f.write_text(textwrap.dedent("""
        [model]
        name = "sp"
        kind = "linear"
        states = ["alpha", "q"]
        inputs = ["de"]
        A = [["Z_alpha", 1], ["M_alpha", "M_q"]]
        B = [["Z_de"], ["M_de"]]
        [model.parameters]
        Z_alpha = -0.8
        M_alpha = -4.0
        M_q = -1.5
        Z_de = -0.1
        M_de = -6.0
    """))
    assert load_model(f).name == "sp"
    assert resolve_model(str(f)).name == "sp" and resolve_model(f"{f}:sp").name == "sp"
    with pytest.raises(ConfigError, match="no model 'x'"):
        resolve_model(f"{f}:x")
    ac = load_aircraft(configs_dir / "recipes" / "attas.toml")
    assert resolve_model("attas_sp_oem", ac).kind == "linear"
    with pytest.raises(ConfigError, match="several models"):
        load_model(ac)
    with pytest.raises(ConfigError, match="no model 'nope'"):
        resolve_model("nope", ac)
    with pytest.raises(ConfigError, match="not found"):
        resolve_model(str(tmp_path / "missing.toml"))


def test_user_function_model_matches_the_linear_one(tmp_path):
    (tmp_path / "mymodels.py").write_text(textwrap.dedent("""
        def short_period(x, u, p, c):
            a, q = x["alpha"], x["q"]
            xdot = {"alpha": p["Z_alpha"] * a + q + p["Z_de"] * u["de"],
                    "q": p["M_alpha"] * a + p["M_q"] * q + p["M_de"] * u["de"]}
            return xdot, {"alpha": a, "q": q}
    """))
    params = SHORT_PERIOD["parameters"]
    user = build_model("u", {"kind": "user", "function": "mymodels.py:short_period", "states": ["alpha", "q"],
                             "inputs": ["de"], "outputs": ["alpha", "q"], "parameters": params},
                       base_dir=tmp_path)
    lin = build_model("l", SHORT_PERIOD)
    u = (0.02 * np.sin(np.arange(200) * 0.05))[:, None]
    np.testing.assert_allclose(simulate(user, user.values(), [0.01, 0], u, 0.02),
                               simulate(lin, lin.values(), [0.01, 0], u, 0.02), rtol=1e-12, atol=1e-15)
    assert pickle.loads(pickle.dumps(user)).reference == "mymodels.py:short_period"
    for ref, match in (("nofile.py:f", "no file"), ("mymodels.py:nope", "no function"), ("justaname", "must be")):
        with pytest.raises(ConfigError, match=match):
            build_model("u", {"kind": "user", "function": ref, "states": ["x"], "outputs": ["x"]}, base_dir=tmp_path)


def test_transfer_function_model(tmp_path):
    m = build_model("roll", {"kind": "transfer_function", "input": "da", "output": "p", "numerator": ["L_da"],
                             "denominator": [1, "-L_p"], "delay": "tau",
                             "parameters": {"L_da": -0.7, "L_p": -3.5, "tau": {"value": 0.05, "bounds": [0, 1]}}})
    w = np.array([0.5, 2.0, 8.0])
    H, dH = m.response(m.values(), w, free=[0, 1, 2])
    s = 1j * w
    np.testing.assert_allclose(H, -0.7 / (s + 3.5) * np.exp(-0.05 * s), rtol=1e-13)
    for j in range(3):
        pp, pm = m.values(), m.values()
        pp[j] += 1e-7
        pm[j] -= 1e-7
        np.testing.assert_allclose(dH[:, j], (m.response(pp, w)[0] - m.response(pm, w)[0]) / 2e-7, rtol=1e-6)
    # time response: a step from rest approaches the DC gain L_da/(-L_p), delayed by tau
    u = np.r_[np.zeros(10), np.ones(990)]
    y = m.simulate(m.values(), u, 0.01)
    assert y[-1] == pytest.approx(-0.7 / 3.5, rel=1e-6) and abs(y[14]) < 1e-12
    d = build_model("lo", {"kind": "transfer_function", "input": "de", "output": "q", "numerator_order": 1,
                           "denominator_order": 2, "delay": True})
    assert d.parameter_names == ("b_1", "b_0", "a_1", "a_0", "tau")
    np.testing.assert_allclose(d.poles(d.values()), [-1.0, -1.0])
