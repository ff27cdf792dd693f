"""Nonlinear 6-DOF: trim, steady flight, exact agreement of its Jacobian with the seed 000 Table 4 formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fdtool.errors import ConfigError
from fdtool.sim.linear import build_state_space
from fdtool.sim.models import aero_derivatives, reference_config
from fdtool.sim.nonlinear import airframe, evaluate, simulate_nonlinear, trim


@pytest.mark.parametrize("name", ["f4", "aerosonde"])
def test_trim_state_derivatives_vanish(name: str) -> None:
    ac = reference_config(name)
    tr = trim(ac)
    af = airframe(ac)
    ev = evaluate(af, aero_derivatives(ac), tr.x0, tr.controls, tr.thrust_N, tr.throttle)
    assert np.max(np.abs(ev.xdot[:9])) < 1e-9  # velocities, rates, Euler angles steady
    assert ev.xdot[11] == pytest.approx(0.0, abs=1e-9)  # level: no climb
    assert ev.aux["az"] == pytest.approx(-af.g * math.cos(tr.alpha_rad), rel=1e-9)
    assert tr.Cm == pytest.approx(0.0, abs=1e-12)
    # lift and thrust carry the weight
    qS = ev.aux["qbar"] * af.S
    assert qS * tr.CL + tr.thrust_N * math.sin(tr.alpha_rad) == pytest.approx(af.m * af.g, rel=1e-9)


def test_f4_trim_close_to_published() -> None:
    tr = trim(reference_config("f4"))
    # published CL_0, Cm_0 put the trim at 2.33 deg (Table 1 says 2.63 deg; the tables are not exactly
    # consistent), with CL close to the published 0.26 and CD close to 0.03
    assert 2.0 < math.degrees(tr.alpha_rad) < 2.7
    assert tr.CL == pytest.approx(0.26, rel=0.01)
    assert tr.CD == pytest.approx(0.03, rel=0.06)


def test_held_trim_stays_steady() -> None:
    ac = reference_config("f4")
    tr = trim(ac)
    t_int = np.arange(201) * 0.01
    ctrl = {k: np.full(t_int.size, v) for k, v in tr.controls.items()}
    out = simulate_nonlinear(ac, t_int[::2], ctrl, t_int, trim_result=tr)
    assert np.ptp(out["alpha"]) < 1e-9 and np.ptp(out["V"]) < 1e-7 and np.max(np.abs(out["q"])) < 1e-9
    assert out["pos_n"][-1] == pytest.approx(ac.flight_condition["V_mps"] * 2.0, rel=1e-9)
    assert np.max(np.abs(out["vd"])) < 1e-7


def _jacobian(ac, tr):
    """Numerical Jacobian of the 6-DOF at trim on the linear model's states and inputs."""
    af = airframe(ac)
    a = aero_derivatives(ac)
    c0 = tr.condition

    def f(z, u):
        da_, dV, q, dth, beta, p, r, phi = z
        al, V = c0.alpha_rad + da_, c0.V_mps + dV
        x = np.zeros(12)
        x[0:3] = V * math.cos(al) * math.cos(beta), V * math.sin(beta), V * math.sin(al) * math.cos(beta)
        x[3:6] = p, q, r
        x[6], x[7] = phi, c0.theta_rad + dth
        ctrl = {k: tr.controls[k] + u[i] for i, k in enumerate(("de_left", "de_right", "da", "dr", "throttle"))}
        ev = evaluate(af, a, x, ctrl, tr.thrust_N, tr.throttle)
        xd = ev.xdot
        Vd = (x[0] * xd[0] + x[1] * xd[1] + x[2] * xd[2]) / V
        bd = (xd[1] * V - x[1] * Vd) / (V * V * math.cos(beta))
        return np.array([ev.aux["alphadot"], Vd, xd[4], xd[7], bd, xd[3], xd[5], xd[6]])

    z0, u0 = np.zeros(8), np.zeros(5)
    hz = np.array([1e-5, 1e-3, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5])
    J = np.column_stack([(f(z0 + h * e, u0) - f(z0 - h * e, u0)) / (2 * h) for h, e in zip(hz, np.eye(8))])
    Ju = np.column_stack([(f(z0, u0 + 1e-5 * e) - f(z0, u0 - 1e-5 * e)) / 2e-5 for e in np.eye(5)])
    return J, Ju


@pytest.mark.parametrize("name", ["f4", "aerosonde"])
def test_linear_model_is_the_jacobian_of_the_nonlinear_model(name: str) -> None:
    ac = reference_config(name)
    tr = trim(ac)
    ss = build_state_space(ac, trim_result=tr)
    J, Ju = _jacobian(ac, tr)
    A, B = ss.A[:8, :8], ss.B[:8, :]
    scale_A = np.maximum(np.abs(A).max(axis=1, keepdims=True), 1e-3)
    scale_B = np.maximum(np.abs(B).max(axis=1, keepdims=True), 1e-3)
    assert np.max(np.abs(J - A) / scale_A) < 1e-4
    assert np.max(np.abs(Ju - B) / scale_B) < 1e-4


def test_updraft_raises_alpha_and_gust_roll_rate_acts_as_roll_damping() -> None:
    ac = reference_config("aerosonde")
    tr = trim(ac)
    af = airframe(ac)
    a = aero_derivatives(ac)
    base = evaluate(af, a, tr.x0, tr.controls, tr.thrust_N, tr.throttle)
    up = evaluate(af, a, tr.x0, tr.controls, tr.thrust_N, tr.throttle, wind_b=(0.0, 0.0, -1.0))
    assert up.aux["alpha"] - base.aux["alpha"] == pytest.approx(1.0 / 25.0, rel=0.02)
    pg = evaluate(af, a, tr.x0, tr.controls, tr.thrust_N, tr.throttle, p_gust=0.1)
    assert pg.xdot[3] > 0  # Cl_p < 0: a gust roll rate of the air rolls the aircraft with it


def test_lateral_only_model_cannot_trim() -> None:
    with pytest.raises(ConfigError, match="fidelity 'linear'"):
        trim(reference_config("b747"))


def test_logged_channels_obey_the_rigid_body_kinematics() -> None:
    """What compatibility checks rely on: u̇ = rv − qw + ax − g sinθ etc., Euler rates, NED velocity."""
    from fdtool.sim.simulate import simulate_flight

    r = simulate_flight("aerosonde", "de:doublet@1,width=0.5,amp=2;da:doublet@3,width=0.5,amp=3", 6.0,
                        dt=0.01, fidelity="nonlinear")
    f = r.true_flight
    t = f.time
    g = airframe(reference_config("aerosonde")).g
    v = {n: f.values(n) for n in f.names}
    dt = t[1] - t[0]

    def integral(x: np.ndarray) -> np.ndarray:  # trapezoid ∫ x dt from 0 (robust to the input steps)
        return np.concatenate([[0.0], np.cumsum(0.5 * (x[1:] + x[:-1]) * dt)])

    udot = v["r"] * v["v"] - v["q"] * v["w"] + v["ax"] - g * np.sin(v["theta"])
    wdot = v["q"] * v["u"] - v["p"] * v["v"] + v["az"] + g * np.cos(v["theta"]) * np.cos(v["phi"])
    vdot = v["p"] * v["w"] - v["r"] * v["u"] + v["ay"] + g * np.cos(v["theta"]) * np.sin(v["phi"])
    thdot = v["q"] * np.cos(v["phi"]) - v["r"] * np.sin(v["phi"])
    for name, rate in (("u", udot), ("v", vdot), ("w", wdot), ("theta", thdot), ("pos_d", v["vd"])):
        x = v[name] - v[name][0]
        assert np.max(np.abs(integral(rate) - x)) < 2e-3 * np.max(np.abs(x)), name
    # angular accelerations jump with each input step (control moments act at once), which the
    # trapezoid smears over one sample: a looser bound
    for name, rate in (("q", v["qdot"]), ("p", v["pdot"])):
        x = v[name] - v[name][0]
        assert np.max(np.abs(integral(rate) - x)) < 0.06 * np.max(np.abs(x)), name
    assert np.allclose(v["V"], np.sqrt(v["u"] ** 2 + v["v"] ** 2 + v["w"] ** 2))
    assert np.allclose(v["alpha"], np.arctan2(v["w"], v["u"]))
    assert np.allclose(v["qbar"], 0.5 * v["rho"] * v["V"] ** 2)
