"""Linear state-space models: simulation against the exact solution, exact sensitivities, frequency response."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from fdtool.dynamics import LinearModel, Parameter, build_model, simulate, simulate_sensitivities
from fdtool.errors import ConfigError

SP = {
    "kind": "linear", "states": ["alpha", "q"], "inputs": ["de"], "outputs": ["alpha", "q", "az"],
    "A": [["Z_alpha", "1 + Z_q_star"], ["M_alpha", "M_q"]], "B": [["Z_de"], ["M_de"]],
    "C": [[1, 0], [0, 1], ["-V0*Z_alpha", 0]], "D": [[0], [0], ["-V0*Z_de"]],
    "state_biases": ["Z_0", "M_0"], "output_biases": {"az": "az_0"}, "constants": {"V0": 100.0},
    "parameters": {"Z_alpha": -0.8, "Z_q_star": -0.03, "M_alpha": -4.0, "M_q": -1.5, "Z_de": -0.1,
                   "M_de": -6.0, "Z_0": 0.01, "M_0": -0.02, "az_0": -9.81},
}


def model(**kw) -> LinearModel:
    return build_model("sp", {**SP, **kw})


def inputs(n: int = 300, dt: float = 0.02) -> np.ndarray:
    t = np.arange(n) * dt
    return (0.02 * np.sin(1.3 * t) + 0.01 * (t > 1.0))[:, None]


def test_matrices_biases_and_exact_jacobians():
    m = model()
    A, B, C, D, bx, by = m.matrices(m.values())
    np.testing.assert_allclose(A, [[-0.8, 0.97], [-4.0, -1.5]])
    np.testing.assert_allclose(C[2], [80.0, 0.0])
    np.testing.assert_allclose(by, [0, 0, -9.81])
    np.testing.assert_allclose(bx, [0.01, -0.02])
    jac = m.jacobians([0.05, 0.01], [0.02], m.values())
    num = super(LinearModel, m).jacobians([0.05, 0.01], [0.02], m.values())  # central differences
    for k in ("fx", "fp", "gx", "gp"):
        np.testing.assert_allclose(jac[k], num[k], rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("interp", ["hold", "linear"])
def test_rk4_simulation_converges_to_the_exact_solution(interp):
    m = model()
    dt, n = 0.02, 200
    u = np.full((n, 1), 0.02) if interp == "hold" else (np.arange(n) * dt * 0.01)[:, None]
    p = m.values()
    A, B, C, D, bx, by = m.matrices(p)
    Y = simulate(m, p, [0.0, 0.0], u, dt, interpolation=interp)[0]
    # exact solution of x' = A x + B u + bx with u piecewise constant (hold) or a ramp (linear)
    M = np.zeros((5, 5))
    M[:2, :2] = A
    M[:2, 2] = B[:, 0] * (u[0, 0] if interp == "hold" else 0.0) + bx
    M[:2, 3] = B[:, 0] * (0.0 if interp == "hold" else 0.01)
    M[3, 4] = 1.0  # the ramp's time
    z0 = np.array([0.0, 0.0, 1.0, 0.0, 1.0])
    for k in (50, 199):
        zk = expm(M * k * dt) @ z0
        x = zk[:2]
        y = C @ x + D[:, 0] * u[k, 0] + by
        np.testing.assert_allclose(Y[k], y, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("method,interp", [("rk4", "linear"), ("rk4", "hold"), ("ab3", "linear")])
def test_fast_linear_path_equals_stepping_the_equations(method, interp):
    m = model()
    u = inputs()
    P = np.stack([m.values(), m.values() * 1.01])
    fast = simulate(m, P, [0.03, 0.0], u, 0.02, method=method, interpolation=interp)
    # the generic integrator steps f four times per sample (return_states takes that path)
    slow, _ = simulate(m, P, [0.03, 0.0], u, 0.02, method=method, interpolation=interp, return_states=True)
    np.testing.assert_allclose(fast, slow, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("method,interp", [("rk4", "linear"), ("rk4", "hold"), ("ab3", "linear")])
def test_sensitivities_are_the_derivatives_of_the_discrete_simulation(method, interp):
    m = model()
    u = inputs()
    p = m.values()
    x0 = np.array([0.03, -0.01])
    free = list(range(m.n_parameters))
    Y, dY = simulate_sensitivities(m, p, x0, u, 0.02, free, [0, 1], method=method, interpolation=interp)
    np.testing.assert_allclose(Y, simulate(m, p, x0, u, 0.02, method=method, interpolation=interp)[0],
                               rtol=1e-12, atol=1e-14)
    for j in range(m.n_parameters + 2):
        h = 1e-6
        if j < m.n_parameters:
            pp, pm = p.copy(), p.copy()
            pp[j] += h
            pm[j] -= h
            yp = simulate(m, pp, x0, u, 0.02, method=method, interpolation=interp)[0]
            ym = simulate(m, pm, x0, u, 0.02, method=method, interpolation=interp)[0]
        else:
            xp, xm = x0.copy(), x0.copy()
            xp[j - m.n_parameters] += h
            xm[j - m.n_parameters] -= h
            yp = simulate(m, p, xp, u, 0.02, method=method, interpolation=interp)[0]
            ym = simulate(m, p, xm, u, 0.02, method=method, interpolation=interp)[0]
        np.testing.assert_allclose(dY[:, :, j], (yp - ym) / (2 * h), rtol=1e-6, atol=1e-8)


def test_frequency_response_and_its_derivatives():
    m = model()
    p = m.values()
    w = np.array([0.3, 1.0, 4.0])
    H, dH = m.frequency_response(p, w, free=[0, 5])
    A, B, C, D, _, _ = m.matrices(p)
    for k, wk in enumerate(w):
        np.testing.assert_allclose(H[k], C @ np.linalg.solve(1j * wk * np.eye(2) - A, B) + D, rtol=1e-12)
    for c, j in enumerate([0, 5]):
        pp, pm = p.copy(), p.copy()
        pp[j] += 1e-6
        pm[j] -= 1e-6
        num = (m.frequency_response(pp, w)[0] - m.frequency_response(pm, w)[0]) / 2e-6
        np.testing.assert_allclose(dH[..., c], num, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("change,match", [
    ({"A": [["Z_alpha"], ["M_alpha", "M_q"]]}, "A must be 2 x 2"),
    ({"A": [["Z_alpha*alpha", 1], ["M_alpha", "M_q"]]}, "not parameters or constants"),
    ({"outputs": ["alpha", "q", "az"], "C": None}, "give C"),
    ({"state_biases": ["Z_0"]}, "state_biases must list 2"),
    ({"integrator": "euler"}, "integrator"),
    ({"output_biases": {"nz": "az_0"}}, "not an output"),
])
def test_bad_linear_models_are_config_errors(change, match):
    d = {**SP, **change}
    if d.get("C", 0) is None:
        del d["C"]
        del d["D"]
    with pytest.raises(ConfigError, match=match):
        build_model("sp", d)


def test_parameter_validation():
    with pytest.raises(ConfigError, match="outside its bounds"):
        Parameter("x", 2.0, lower=0.0, upper=1.0)
    with pytest.raises(ConfigError, match="bounds"):
        Parameter("x", 0.5, lower=1.0, upper=0.0)
    m = model().with_values({"M_q": -2.0}).with_free({"Z_0": False})
    assert m.parameter("M_q").value == -2.0 and not m.parameter("Z_0").free
    with pytest.raises(ConfigError, match="no parameter"):
        m.parameter("M_x")
