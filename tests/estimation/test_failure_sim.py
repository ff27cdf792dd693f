"""Seed 000 C1 with fdtool.sim: left stabilator failed (67 % effectiveness loss), sides as separate regressors."""

from __future__ import annotations

import warnings

import pytest

from fdtool.estimation import estimate
from fdtool.settings import EstimationSettings

sim = pytest.importorskip("fdtool.sim")

INPUTS = ("de_right:3211@2,dt=0.4,amp=2;de_left:doublet@8,width=0.6,amp=2.5;"
          "da:3211@14,dt=0.6,amp=3;dr:doublet@20,width=1,amp=2")
MODELS = ("Cm ~ alpha + q + de_left + de_right", "Cl ~ beta + p + r + da + dr + de_left + de_right")


def _run(configs_dir, failure: str, seed: int):
    from fdtool.aircraft import load_aircraft
    from fdtool.sim.sensors import SensorSpec

    ac = load_aircraft(configs_dir / "f4.toml")
    noise = SensorSpec(colored={"ay": (0.03, 0.3), "pdot": (0.01, 0.3), "qdot": (0.01, 0.3), "rdot": (0.01, 0.3)})
    r = sim.simulate_flight(ac, INPUTS, 30.0, dt=0.02, seed=seed, failures=failure, noise=noise)
    post = r.truth["failures"][0]["derivatives_post"]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = estimate(r.flight, ac, [(1.5, 30.0)], EstimationSettings(models=MODELS))
    return res, post, [str(w.message) for w in caught]


def _get(res, model, method):
    return next(x for x in res if x.model == model and x.method == method).table


def test_left_surface_moving_with_67_percent_loss(configs_dir) -> None:
    res, post, _ = _run(configs_dir, "de_left:loss@0,eff=0.33", seed=0)
    for method in ("ee", "fd"):
        cl, cm = _get(res, "Cl", method), _get(res, "Cm", method)
        for t, names in ((cl, ("Cl_de_left", "Cl_de_right", "Cl_p", "Cl_beta")), (cm, ("Cm_de_left", "Cm_de_right"))):
            for n in names:
                assert abs(t.value(n) - post[n]) < 4 * t.se(n), (method, n, t.value(n), post[n], t.se(n))
        # the failure-induced rolling moment: the sides no longer cancel
        d = cl.value("Cl_de_left") + cl.value("Cl_de_right")
        sig = (cl.se("Cl_de_left") ** 2 + cl.se("Cl_de_right") ** 2) ** 0.5
        assert abs(d) > 3 * sig and cl.value("Cl_de_right") < 0 < cl.value("Cl_de_left")


def test_left_surface_stuck(configs_dir) -> None:
    """Stuck: the left side cannot be identified (flagged); the right side's rolling moment appears."""
    res, post, msgs = _run(configs_dir, "de_left:stuck@1,eff=0.33", seed=1)
    assert any("Cl_de_left is not excited" in m for m in msgs)
    for method in ("ee", "fd"):
        cl, cm = _get(res, "Cl", method), _get(res, "Cm", method)
        assert "Cl_de_left" not in cl.names
        assert abs(cl.value("Cl_de_right") - post["Cl_de_right"]) < 4 * cl.se("Cl_de_right")
        assert abs(cl.value("Cl_de_right")) > 4 * cl.se("Cl_de_right")
        assert abs(cm.value("Cm_de_right") - post["Cm_de_right"]) < 4 * cm.se("Cm_de_right")
