"""Built-in rigid-body models against fdtool's own 6-DOF simulator (independent code, same physics)."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.aircraft import load_aircraft
from fdtool.dynamics import build_model, load_model, simulate
from fdtool.errors import ConfigError
from fdtool.sim import simulate_flight
from fdtool.sim.models import aero_derivatives


@pytest.fixture(scope="module")
def f4(configs_dir):
    return load_aircraft(configs_dir / "f4.toml")


def test_longitudinal_model_reproduces_the_nonlinear_simulator(f4, configs_dir):
    """The simulator's aerodynamics (with the alpha-dot terms, solved implicitly) integrated by RK4."""
    sim = simulate_flight(f4, "de:3211@1,dt=0.5,amp=1.5", 8.0, dt=0.01, fidelity="nonlinear", seed=0)
    fl = sim.true_flight
    m = load_model(configs_dir / "f4_models.toml", "f4_lon", aircraft=f4)
    tr = sim.truth["derivatives"]
    p = np.array([tr[n] for n in m.parameter_names])
    u = np.column_stack([fl.values(c) for c in m.inputs])
    x0 = [fl.values(s)[0] for s in m.states]
    Y = simulate(m, p, x0, u, 0.01, interpolation="hold")[0]
    for j, o in enumerate(m.outputs):
        z = fl.values(o)
        assert np.max(np.abs(Y[:, j] - z)) < 2e-4 * np.ptp(z), o


def _six_dof(f4):
    a = aero_derivatives(f4)
    coeff = {
        "CL": "CL_0 + CL_alpha*alpha + CL_q*qhat + CL_alphadot*alphadot*c/(2*V) + CL_u*(V - V0)/V0 + CL_de*de",
        "CD": "CD_0 + CD_alpha*alpha + CD_u*(V - V0)/V0 + CD_de*de",
        "CY": "CY_beta*beta + CY_p*phat + CY_r*rhat + CY_da*da + CY_dr*dr",
        "Cl": "Cl_beta*beta + Cl_p*phat + Cl_r*rhat + Cl_da*da + Cl_dr*dr",
        "Cm": "Cm_0 + Cm_alpha*alpha + Cm_q*qhat + Cm_alphadot*alphadot*c/(2*V) + Cm_u*(V - V0)/V0 + Cm_de*de",
        "Cn": "Cn_beta*beta + Cn_p*phat + Cn_r*rhat + Cn_da*da + Cn_dr*dr",
    }
    names = sorted({w for e in coeff.values() for w in e.replace("*", " ").replace("+", " ").replace("(", " ")
                    .replace(")", " ").replace("-", " ").replace("/", " ").split() if w in a})
    return build_model("f4_6dof", {
        "kind": "six_dof", "inputs": ["de", "da", "dr", "thrust", "rho"],
        "outputs": ["V", "alpha", "beta", "p", "q", "r", "phi", "theta", "psi", "ax", "ay", "az"],
        "interpolation": "hold", "coefficients": coeff, "parameters": {n: a[n] for n in names}}, aircraft=f4)


def test_six_dof_model_reproduces_the_simulator_in_a_lateral_maneuver(f4):
    # Ixz = 0: fdtool.sim.nonlinear.evaluate writes the angular momentum as Ixx p - I[0,2] r with
    # I[0,2] = -Ixz, i.e. Ixx p + Ixz r, the opposite sign of the Ixz terms of H = I w (reported);
    # with Ixz = 0 the two codes must agree to integration accuracy
    ac = f4.replace(Ixz_kgm2=0.0)
    sim = simulate_flight(ac, "da:doublet@1,width=0.5,amp=3;dr:doublet@3,width=0.5,amp=2", 6.0, dt=0.01,
                          fidelity="nonlinear", seed=0)
    fl = sim.true_flight
    m = _six_dof(ac)
    u = np.column_stack([fl.values(c) for c in m.inputs])
    x0 = [fl.values(s)[0] for s in m.states]
    Y = simulate(m, m.values(), x0, u, 0.01, interpolation="hold")[0]
    for j, o in enumerate(m.outputs):
        z = fl.values(o)
        assert np.max(np.abs(Y[:, j] - z)) < 1e-4 * np.ptp(z), o


def test_six_dof_euler_equations_with_a_product_of_inertia(f4):
    """I w-dot = M - w x (I w) with I = [[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]], written out."""
    m = _six_dof(f4)
    zero = m.with_values({n: 0.0 for n in m.parameter_names})  # no aerodynamic moments
    p, q, r = 0.3, -0.2, 0.1
    x = [250.0, 0.0, 10.0, p, q, r, 0.0, 0.0, 0.0]
    xd, _ = zero.evaluate(x, [0.0, 0.0, 0.0, 0.0, 0.38], zero.values())
    Ixx, Iyy, Izz, Ixz = f4.Ixx_kgm2, f4.Iyy_kgm2, f4.Izz_kgm2, f4.Ixz_kgm2
    I = f4.inertia
    w = np.array([p, q, r])
    np.testing.assert_allclose(xd[0, 3:6], np.linalg.solve(I, -np.cross(w, I @ w)), rtol=1e-12)
    assert xd[0, 4] == pytest.approx(-((Ixx - Izz) * p * r + Ixz * (p * p - r * r)) / Iyy, rel=1e-12)


def test_lateral_model_agrees_with_the_six_dof_equations(f4):
    """Given V, alpha, theta, q (the inputs of the lateral model), p-dot, r-dot and phi-dot are the 6-DOF ones."""
    six = _six_dof(f4)
    a = aero_derivatives(f4)
    lat = build_model("lat", {
        "kind": "lateral", "inputs": ["da", "dr", "V", "alpha", "theta", "q", "rho"],
        "outputs": ["beta", "p", "r", "phi", "pdot", "rdot", "ay"],
        "coefficients": {k: six.coefficients[k].text for k in ("CY", "Cl", "Cn")},
        "parameters": {n: a[n] for n in six.parameter_names if n[:2] in ("CY", "Cl", "Cn")}}, aircraft=f4)
    rng = np.random.default_rng(1)
    for _ in range(5):
        V, al, be = 260 + 5 * rng.random(), 0.05 * rng.random(), 0.05 * rng.standard_normal()
        p, q, r, phi, th = 0.2 * rng.standard_normal(5)
        x6 = [V * np.cos(al) * np.cos(be), V * np.sin(be), V * np.sin(al) * np.cos(be), p, q, r, phi, th, 0.0]
        u6 = [0.01, 0.02, -0.01, 20000.0, 0.38]
        xd6, y6 = six.evaluate(x6, u6, six.values())
        xl, yl = lat.evaluate([be, p, r, phi], [0.02, -0.01, V, al, th, q, 0.38], lat.values())
        np.testing.assert_allclose(xl[0, 1:4], xd6[0, [3, 5, 6]], rtol=1e-10, atol=1e-12)  # p-dot, r-dot, phi-dot
        np.testing.assert_allclose(yl[0, 6], y6[0, 10], rtol=1e-10)  # a_y


@pytest.mark.parametrize("change,match", [
    ({"coefficients": {"CL": "CL_0", "CD": "CD_0"}}, "must define"),
    ({"coefficients": {"CL": "CL_0", "CD": "CD_0", "Cm": "Cm_x*alpha"}}, "unknown name"),
    ({"outputs": ["V", "nz"]}, "unknown output"),
    ({"constants": {"Iyy": 1.0}, "aircraft": None}, "missing constant"),
])
def test_bad_rigid_body_models(f4, change, match):
    d = {"kind": "longitudinal", "inputs": ["de"], "outputs": ["V", "alpha"],
         "coefficients": {"CL": "CL_0", "CD": "CD_0", "Cm": "Cm_0"},
         "parameters": {"CL_0": 0.1, "CD_0": 0.02, "Cm_0": 0.0}}
    ac = change.pop("aircraft", f4) if "aircraft" in change else f4
    d.update(change)
    with pytest.raises(ConfigError, match=match):
        build_model("m", d, aircraft=ac)


def test_output_expressions(f4):
    """An output defined from built-in ones: an alpha vane 6 m ahead of the CG."""
    m = build_model("m", {"kind": "longitudinal", "inputs": ["de", "rho"], "outputs": ["alpha_vane", "qdot"],
                          "coefficients": {"CL": "CL_0 + 4*alpha", "CD": "0.03", "Cm": "-0.5*alpha - 3*qhat"},
                          "output_expressions": {"alpha_vane": "alpha - 6.0*q/V"},
                          "parameters": {"CL_0": 0.1}}, aircraft=f4)
    xd, y = m.evaluate([260.0, 0.05, 0.05, 0.1], [0.0, 0.38], m.values())
    assert y[0, 0] == pytest.approx(0.05 - 6.0 * 0.1 / 260.0)
    assert y[0, 1] == pytest.approx(xd[0, 3])
