"""Seed 001's payload drop in the simulator: mass, inertia and CG change in flight."""

import math

import numpy as np
import pytest

from fdtool.errors import ConfigError
from fdtool.sim.failures import PayloadDrop, apparent_derivatives, failed_derivatives, parse_failure_spec


def test_payload_spec():
    (f,) = parse_failure_spec("payload:drop@25,mass=0.15,inertia=0.1,dx=0.03")
    assert f == PayloadDrop(25.0, 0.15, 0.1, 0.03)
    assert f.to_dict()["surface"] == "payload" and f.sides == ()
    with pytest.raises(ConfigError, match="can only 'drop'"):
        parse_failure_spec("payload:stuck@3")
    with pytest.raises(ConfigError, match="unknown parameter 'eff=0.5'"):
        parse_failure_spec("payload:drop@3,eff=0.5")
    with pytest.raises(ConfigError, match="mass fraction"):
        PayloadDrop(3.0, 0.95)


def test_cg_shift_moves_the_pitching_moment_by_the_normal_force():
    a = {"CL_0": 0.1, "CL_alpha": 3.75, "CL_q": 1.8, "CL_alphadot": 0.86, "CL_u": 0.27, "CL_de_left": 0.2,
         "CL_de_right": 0.2, "CD_0": 0.02, "CD_alpha": 0.3, "CD_q": 0.0, "CD_u": 0.027, "CD_de_left": -0.05,
         "CD_de_right": -0.05, "Cm_0": 0.025, "Cm_alpha": -0.4, "Cm_q": -2.7, "Cm_alphadot": -1.3, "Cm_u": -0.1,
         "Cm_de_left": -0.29, "Cm_de_right": -0.29}
    alpha0 = math.radians(2.6)
    post = failed_derivatives(a, [PayloadDrop(10.0, 0.1, 0.1, 0.04)], None, {"alpha": alpha0})
    cz_alpha = -(3.75 * math.cos(alpha0) + 0.3 * math.sin(alpha0))
    assert post["Cm_alpha"] == pytest.approx(-0.4 + 0.04 * cz_alpha, rel=1e-12)  # forward CG: more stable
    assert post["Cm_de"] == pytest.approx(post["Cm_de_left"] + post["Cm_de_right"])
    assert post["CL_alpha"] == 3.75  # forces unchanged
    app = apparent_derivatives(post, 1 / 0.9, 1 / 0.9)
    assert app["CL_alpha"] == pytest.approx(3.75 / 0.9) and app["Cm_alpha"] == pytest.approx(post["Cm_alpha"] / 0.9)


def test_simulated_drop_lightens_the_aircraft():
    from fdtool.sim import simulate_flight

    drop = PayloadDrop(5.0, 0.15, 0.15, 0.0)
    r = simulate_flight("f4", "de:doublet@12,width=1,amp=0.5", 16.0, noise=0.0, failures=[drop])
    t = r.flight.time
    az = r.flight.values("az")
    g = 9.80665
    # at the release the lift (the same state) acts on 85 % of the mass
    k0, k1 = int(np.searchsorted(t, 4.98 - 1e-9)), int(np.searchsorted(t, 5.0 - 1e-9))
    assert az[k1] == pytest.approx(az[k0] / 0.85, rel=1e-3)
    assert abs(az[k0] + g) < 0.05 * g
    f = r.truth["failures"][0]
    assert f["mass_kg_post"] == pytest.approx(0.85 * 17690.1, rel=1e-9)
    assert f["derivatives_apparent_post"]["CL_alpha"] == pytest.approx(f["derivatives_post"]["CL_alpha"] / 0.85)
    with pytest.raises(ConfigError, match="nonlinear"):
        simulate_flight("f4", "de:doublet@2,width=1,amp=0.5", 6.0, fidelity="linear", failures=[drop])
