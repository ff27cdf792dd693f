"""Compatibility on flights of fdtool's own 6-DOF simulator (F-4, sensors with lever arms and errors)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fdtool.aircraft import load_aircraft
from fdtool.kinematics import reconstruct

DEG = np.pi / 180.0
BIASES = {"q": 0.5 * DEG, "alpha": 1.0 * DEG, "beta": -0.5 * DEG, "V": 1.0, "az": -0.1}
SCALES = {"alpha": 1.08}
#: white noise added after the simulator's sensor model, SI
SIGMA = {"p": 0.05 * DEG, "q": 0.05 * DEG, "r": 0.05 * DEG, "ax": 0.02, "ay": 0.02, "az": 0.03,
         "phi": 0.1 * DEG, "theta": 0.1 * DEG, "psi": 0.2 * DEG, "V": 0.3, "alpha": 0.1 * DEG,
         "beta": 0.1 * DEG, "h": 0.5}
CHANNELS = ("p", "q", "r", "pdot", "qdot", "rdot", "ax", "ay", "az", "phi", "theta", "psi", "V", "alpha",
            "beta", "h")


def _sim_flight(configs_dir, seed: int, duration: float = 24.0):
    from fdtool.sim import simulate_flight
    from fdtool.sim.sensors import SensorSpec

    ac = load_aircraft(configs_dir / "f4.toml")
    spec = SensorSpec(noise_level=0.0, biases=BIASES, scale_factors=SCALES, lever_arms=True)
    sim = simulate_flight(ac, "de:3211@2,amp=2;da:doublet@11,amp=4;dr:doublet@16,amp=3", duration, dt=0.02,
                          noise=spec, seed=seed)
    fl = sim.flight.select([c for c in CHANNELS if c in sim.flight])
    rng = np.random.default_rng(seed)
    fl = fl.with_channels([fl[c].replace(values=fl.values(c) + s * rng.standard_normal(len(fl.time)))
                           for c, s in SIGMA.items()])
    truth = {f"{c}_bias": v for c, v in sim.truth["instrument_errors"]["biases"].items()}
    truth.update({f"{c}_scale": v for c, v in sim.truth["instrument_errors"]["scale_factors"].items()})
    return fl, ac, truth


def _z(res, truth):
    tb = res.table
    tr = np.array([truth.get(p, 1.0 if p.endswith("_scale") else 0.0) for p in tb["parameter"]])
    return (tb["value"].to_numpy() - tr) / tb["stderr"].to_numpy()


def test_simulated_f4_errors_recovered(configs_dir):
    fl, ac, truth = _sim_flight(configs_dir, seed=3)
    assert truth["alpha_scale"] == 1.08 and truth["q_bias"] == pytest.approx(0.5 * DEG)
    res = reconstruct(fl, ac)
    assert res.info["converged"] and res.table["determined"].all()
    z = _z(res, truth)
    assert np.all(np.abs(z) < 3.0), dict(zip(res.table["parameter"], np.round(z, 2)))
    # the vane and accelerometer lever arms of configs/f4.toml were used
    assert res.info["lever_arms_m"]["alpha_vane"] != [0.0, 0.0, 0.0]
    assert res.residuals["alpha"]["rms"] < 1.15 * SIGMA["alpha"]


@pytest.mark.slow
def test_simulated_f4_coverage_over_seeds(configs_dir):
    Z = []
    for seed in range(8):
        fl, ac, truth = _sim_flight(configs_dir, seed=100 + seed, duration=14.0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            Z.append(_z(reconstruct(fl, ac), truth))
    # 8 x 13 intervals: 95 % coverage gives 0.91-0.99 nineteen times in twenty
    cover = float(np.mean(np.abs(np.array(Z)) < 1.96))
    assert 0.87 <= cover <= 1.0, cover
