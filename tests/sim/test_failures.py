"""Failures: specs, stuck surfaces, loss of effectiveness, split stabilators (seed 000 C1-C3)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fdtool.errors import ConfigError
from fdtool.sim.failures import SurfaceFailure, apply_to_controls, failed_derivatives, parse_failure_spec
from fdtool.sim.models import aero_derivatives, reference_config
from fdtool.sim.simulate import simulate_flight


def test_parse_failure_spec() -> None:
    fs = parse_failure_spec("de_left:stuck@30,pos=2,eff=0.33; da:loss@20,eff=0.5 ;dr:stuck@5")
    assert fs[0] == SurfaceFailure("de_left", 30.0, "stuck", math.radians(2.0), 0.33)
    assert fs[1] == SurfaceFailure("da", 20.0, "loss", None, 0.5)
    assert fs[2].position_rad is None and fs[2].effectiveness == 1.0
    assert fs[0].splits and not fs[1].splits
    assert SurfaceFailure("de", 1.0).sides == ("de_left", "de_right")


@pytest.mark.parametrize("spec,match", [
    ("aileron:stuck@3", "unknown surface"),
    ("de_left:jammed@3", "kind"),
    ("de_left:stuck@soon", "not a number"),
    ("de_left:stuck@3,eff=1.5", "eff"),
    ("de_left:stuck@3,gain=2", "unknown parameter"),
    ("da:loss@3,pos=2", "no stuck position"),
    ("de_left stuck 3", "expected"),
    ("de_left:stuck@-1", ">= 0"),
    (" ; ", "no items"),
])
def test_bad_failure_specs(spec: str, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        parse_failure_spec(spec)


def test_stuck_surface_holds_its_position() -> None:
    t = np.arange(0, 2.0, 0.1)
    cmd = {"de_left": np.sin(t), "de_right": np.sin(t), "da": np.zeros_like(t), "dr": np.zeros_like(t)}
    out = apply_to_controls(cmd, t, [SurfaceFailure("de_left", 1.0)])
    k = int(np.searchsorted(t, 1.0 - 1e-12))
    assert np.all(out["de_left"][k:] == cmd["de_left"][k])
    assert np.array_equal(out["de_left"][:k], cmd["de_left"][:k])
    assert np.array_equal(out["de_right"], cmd["de_right"])
    out = apply_to_controls(cmd, t, [SurfaceFailure("dr", 0.5, position_rad=0.1)])
    assert np.all(out["dr"][t >= 0.5] == 0.1) and np.all(out["dr"][t < 0.5] == 0.0)
    assert np.array_equal(cmd["dr"], np.zeros_like(t))  # the commands are not changed in place


def test_loss_of_effectiveness_scales_the_surface_derivatives() -> None:
    a = aero_derivatives(reference_config("f4"))
    post = failed_derivatives(a, [SurfaceFailure("da", 0.0, "loss", None, 0.5)])
    for c in ("CY", "Cl", "Cn"):
        assert post[f"{c}_da"] == pytest.approx(0.5 * a[f"{c}_da"])
    assert post["Cm_de"] == a["Cm_de"] and post["Cl_dr"] == a["Cl_dr"]


def test_tail_model_about_trim_keeps_the_trim_moment() -> None:
    ac = reference_config("f4")
    a = aero_derivatives(ac)
    alpha0 = 0.04
    post = failed_derivatives(a, [SurfaceFailure("de_left", 0.0, "stuck", None, 1 / 3)],
                              ac.extra["sim"]["tail_model"], {"alpha": alpha0})
    # seed 000 Table 3: Cm_alpha = 0.07 - 1.17 (CL_de,R + CL_de,L), applied as a change
    assert post["Cm_alpha"] - a["Cm_alpha"] == pytest.approx(-1.17 * (post["CL_de"] - a["CL_de"]))
    assert post["Cm_0"] + post["Cm_alpha"] * alpha0 == pytest.approx(a["Cm_0"] + a["Cm_alpha"] * alpha0)
    assert post["Cm_de_left"] == pytest.approx(a["Cm_de_left"] / 3)


def test_aileron_loss_halves_the_roll_response() -> None:
    kw = dict(duration_s=6.0, dt=0.02, noise=0.0, seed=0, fidelity="linear")
    spec = "da:doublet@1,width=1,amp=1"
    p0 = simulate_flight("f4", spec, **kw).true_flight.values("p")
    p1 = simulate_flight("f4", spec, failures="da:loss@0,eff=0.5", **kw).true_flight.values("p")
    assert np.max(np.abs(p1)) == pytest.approx(0.5 * np.max(np.abs(p0)), rel=0.02)


def test_split_stabilator_failure_c1() -> None:
    """Seed 000 C1/C3: left stabilator stuck, 67 % loss, then a maneuver on the healthy right side."""
    spec = "de:doublet@1,width=1,amp=0.5;de_right:doublet@6,width=1,amp=1"
    res = simulate_flight("f4", spec, 10.0, dt=0.02, noise=0.0, seed=0,
                          failures="de_left:stuck@4,pos=2,eff=0.333")
    f = res.true_flight
    t = f.time
    assert {"de_left", "de_right", "de"} <= set(f.names)
    after = t >= 4.0
    assert np.all(f.values("de_left")[after] == pytest.approx(math.radians(2.0)))
    assert np.ptp(f.values("de_right")[t >= 6.0]) > math.radians(1.5)
    assert np.allclose(f.values("de"), 0.5 * (f.values("de_left") + f.values("de_right")))
    # symmetric before the failure: no roll; the asymmetric stabilators roll the aircraft after it
    assert np.max(np.abs(f.values("p")[t < 4.0])) < 1e-12
    assert np.max(np.abs(f.values("p")[after])) > math.radians(0.2)
    (fl,) = res.truth["failures"]
    assert fl["surface"] == "de_left" and fl["effectiveness"] == 0.333
    assert fl["stuck_position_rad"]["de_left"] == pytest.approx(math.radians(2.0))
    post = fl["dimensional_post"]
    assert post["L_de_right"] == pytest.approx(-1.07, rel=0.01)
    assert post["L_de_left"] == pytest.approx(0.357, rel=0.01)
    assert post["M_de_left"] == pytest.approx(post["M_de_right"] * 0.333, rel=0.01)
    assert fl["dimensional_post_seed000"]["M_alpha"] == pytest.approx(-4.72, rel=0.01)


def test_failures_need_a_full_model() -> None:
    with pytest.raises(ConfigError, match="lateral-only"):
        simulate_flight("b747", "da:doublet@1,amp=1", 5.0, fidelity="linear", failures="da:loss@1,eff=0.5")


def test_linear_and_nonlinear_agree_after_a_split_failure() -> None:
    """The linear model rebuilt with the post-failure derivatives follows the 6-DOF (small inputs)."""
    kw = dict(duration_s=8.0, dt=0.02, noise=0.0, seed=0, failures="de_left:stuck@2,pos=1.2,eff=0.333")
    spec = "de_right:doublet@3,width=1,amp=0.5"
    nl = simulate_flight("f4", spec, fidelity="nonlinear", **kw).true_flight
    li = simulate_flight("f4", spec, fidelity="linear", **kw).true_flight
    # longitudinal states within 2 % of their peak; the roll the failure causes is small
    # (0.5 deg/s) next to the pitch motion, so second-order inertial and kinematic coupling
    # of the 6-DOF shows in p (stuck surface without effectiveness loss: 7 % as well)
    for s, tol in (("q", 0.02), ("alpha", 0.02), ("theta", 0.02), ("V", 0.02), ("phi", 0.03), ("p", 0.12)):
        a, b = nl.values(s), li.values(s)
        assert np.max(np.abs(a - b)) < tol * np.max(np.abs(a - a[0])), s
    # without the constant force/moment change at the trim deflection (c = (B_post - B_mixed) u0)
    # the linear model would miss the failure transient: q would be off by about 50 % of its peak


def test_stuck_position_outside_the_surface_travel() -> None:
    with pytest.raises(ConfigError, match="de_limits_deg"):
        simulate_flight("f4", None, 2.0, fidelity="linear", failures="de_left:stuck@1,pos=40")
