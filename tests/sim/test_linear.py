"""Linear model: ZOH propagation, agreement with the nonlinear 6-DOF for small inputs, B-747 lateral model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from fdtool.errors import DataQualityWarning
from fdtool.sim.linear import build_state_space, discretize, simulate_linear_states
from fdtool.sim.models import reference_config
from fdtool.sim.simulate import simulate_flight

STATES = ("alpha", "V", "q", "theta", "beta", "p", "r", "phi")


def test_zoh_discretisation_is_exact_for_held_inputs() -> None:
    A = np.array([[-0.5, 1.0], [-2.0, -0.3]])
    B = np.array([[0.0], [1.0]])
    Phi, Gam = discretize(A, B, 0.1)
    assert np.allclose(Phi, expm(0.1 * A))
    # a held unit input converges to the static gain -A^-1 B
    x, _ = simulate_linear_states(A, B, np.ones((2000, 1)), 0.1)
    assert np.allclose(x[-1], -np.linalg.solve(A, B).ravel(), atol=1e-9)


def test_f4_longitudinal_modes_short_period_and_transonic_tuck() -> None:
    ss = build_state_space(reference_config("f4"))
    ev = ss.eigenvalues("longitudinal")
    sp = ev[np.abs(ev) > 1.0]
    slow = ev[np.abs(ev) < 0.2]
    assert sp.size == 2 and np.all(sp.real < 0) and 2.0 < np.abs(sp[0]) < 4.0  # short period ~2.8 rad/s
    # at M 0.9 Cm_u = -0.117 (Mach tuck) splits the phugoid into two real roots, one slowly divergent
    assert slow.size == 2 and np.all(np.abs(slow.imag) < 1e-12) and 0.0 < slow.real.max() < 0.1
    assert ss.coefficients["M_u"] < 0
    A4, B4 = ss.longitudinal_matrices()
    assert A4.shape == (4, 4) and B4[2, 0] == pytest.approx(ss.coefficients["M_de"])
    lat = ss.eigenvalues("lateral")
    assert np.all(lat.real < 0.02)


@pytest.mark.parametrize("name,spec,states", [
    ("f4", "de:doublet@1,width=1,amp=1", ("alpha", "V", "q", "theta")),
    ("f4", "da:doublet@1,width=1,amp=1;dr:doublet@6,width=1,amp=1", ("beta", "p", "r", "phi")),
    ("aerosonde", "de:doublet@1,width=0.5,amp=1", ("alpha", "V", "q", "theta")),
    ("aerosonde", "da:doublet@1,width=0.5,amp=1;dr:doublet@5,width=0.5,amp=1", ("beta", "p", "r", "phi")),
])
def test_linear_and_nonlinear_agree_for_small_inputs(name: str, spec: str, states: tuple[str, ...]) -> None:
    """1 deg doublets: the excited axis' state histories within 2 % of their response peak.

    V within 4 %: the nonlinear model's density follows the altitude it gains or loses
    (a few tens of metres for the F-4), which the linear model (no altitude state) lacks.
    """
    kw = dict(duration_s=10.0, dt=0.02, noise=0.0, seed=0)
    nl = simulate_flight(name, spec, fidelity="nonlinear", **kw).true_flight
    li = simulate_flight(name, spec, fidelity="linear", **kw).true_flight
    for s in states:
        a, b = nl.values(s), li.values(s)
        peak = np.max(np.abs(a - a[0]))
        assert peak > 0, s
        assert np.max(np.abs(a - b)) < (0.04 if s == "V" else 0.02) * peak, s
    accel = ("ax", "az", "qdot") if "alpha" in states else ("ay", "pdot", "rdot")
    for s in accel:
        a, b = nl.values(s), li.values(s)
        assert np.max(np.abs(a - b)) < 0.03 * np.max(np.abs(a - a[0])), s


def test_large_inputs_show_the_nonlinearity() -> None:
    """A 10 deg aileron doublet: the nonlinear kinematics depart from the linear model (the test can fail)."""
    kw = dict(duration_s=8.0, dt=0.02, noise=0.0, seed=0)
    spec = "da:doublet@1,width=2,amp=10"
    with pytest.warns(DataQualityWarning, match="bank angle"):  # it also rolls past the envelope's 60 deg
        nl = simulate_flight("aerosonde", spec, fidelity="nonlinear", **kw).true_flight
    with pytest.warns(DataQualityWarning, match="bank angle"):
        li = simulate_flight("aerosonde", spec, fidelity="linear", **kw).true_flight
    a, b = nl.values("theta"), li.values("theta")
    assert np.max(np.abs(a - b)) > 0.02 * np.max(np.abs(nl.values("phi")))


def test_b747_lateral_simulation_follows_the_printed_model() -> None:
    res = simulate_flight("b747", "da:doublet@1,width=2,amp=2;dr:doublet@15,width=2,amp=2", 40.0,
                          fidelity="linear", noise=0.0, seed=0)
    f = res.true_flight
    assert {"p", "r", "phi", "beta", "ay", "da", "dr"} <= set(f.names)
    assert "de" not in f.names and "thrust" not in f.names  # no longitudinal model in the source
    # the state derivatives logged are A x + B u of the printed model
    ac = reference_config("b747")
    ss = build_state_space(ac)
    A4 = ss.A[4:8, 4:8]
    x = np.column_stack([f.values(n) for n in ("beta", "p", "r", "phi")])
    u = np.column_stack([f.values("da"), f.values("dr")])
    pdot = x @ A4[1] + u @ ss.B[5, 2:4]
    assert np.allclose(f.values("pdot"), pdot, atol=1e-12)
    assert res.truth["dimensional"]["L_p"] == pytest.approx(-0.804)
    assert res.truth["dimensional"]["N_beta"] == pytest.approx(0.0045 * 205.0)
    assert np.allclose(f.values("V"), 205.0, rtol=1e-12) and np.ptp(f.values("alpha")) < 1e-12


def test_gust_matrix_matches_the_angle_of_attack_derivatives() -> None:
    from fdtool.sim.linear import gust_matrix
    from fdtool.sim.nonlinear import trim

    ac = reference_config("f4")
    tr = trim(ac)
    ss = build_state_space(ac, trim_result=tr)
    G = gust_matrix(ac, ss, None, tr)
    V, a0 = ss.condition.V_mps, ss.condition.alpha_rad
    # a vertical gust w_g changes the air-relative α by −w_g cos α₀ / V: pitch and lift respond as to α
    assert G[2, 2] == pytest.approx(-ss.A[2, 0] * math.cos(a0) / V, rel=0.03)
    assert G[5, 1] == pytest.approx(-ss.A[5, 4] / V, rel=0.03)  # side gust acts as sideslip on L
    assert G[5, 3] == pytest.approx(-ss.A[5, 5], rel=0.01)  # gust roll rate against roll damping
    assert np.all(G[7:, :] == pytest.approx(0.0, abs=1e-9))  # no gust in the kinematics


@pytest.mark.parametrize("name,tol", [("f4", 0.02), ("aerosonde", 0.15)])
def test_linear_gust_response_follows_the_6dof(name: str, tol: float) -> None:
    """Light Dryden turbulence: the F-4 (gusts ≪ V) within 2 %; the 25 m/s UAV within 15 %
    (light turbulence already gives it gust angles of several degrees: nonlinear)."""
    kw = dict(duration_s=10.0, dt=0.02, noise=0.0, seed=1, turbulence="light")
    nl = simulate_flight(name, None, fidelity="nonlinear", **kw).true_flight
    li = simulate_flight(name, None, fidelity="linear", **kw).true_flight
    assert {"wind_n", "wind_e", "wind_d"} <= set(li.names)
    for s in ("alpha", "V", "theta", "beta", "p", "phi", "az", "ay"):
        a, b = nl.values(s), li.values(s)
        assert np.max(np.abs(a - b)) < tol * np.max(np.abs(a - a[0])), s
