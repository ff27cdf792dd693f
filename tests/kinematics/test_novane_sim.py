"""No-vane air data on fdtool's simulated UAV (configs/aerosonde.toml) with wind and Dryden turbulence.

A small sample of the Monte-Carlo study in ``benchmarks/novane.py`` (40 seeds there,
figures in ``benchmarks/README.md``): two flights of 120 s, with and without a pitot,
and one with a drifting wind.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fdtool.aircraft import load_aircraft
from fdtool.kinematics import no_vane_air_data
from fdtool.settings import CompatSettings

from ._novane import coverage, simulate_no_vane


@pytest.mark.slow
def test_reconstructed_wind_alpha_beta_lie_in_their_intervals(configs_dir):
    ac = load_aircraft(configs_dir / "aerosonde.toml")
    inside: dict[str, list[float]] = {}
    sims = {}
    for seed in (0, 1):
        fl, tr = sims[seed] = simulate_no_vane(seed)
        for kind in ("pitot", "none"):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ad = no_vane_air_data(fl, ac.replace(air_data=kind), CompatSettings())
            assert ad.determined and ad.method == ("airspeed" if kind == "pitot" else "zero sideslip")
            # the wind within 99 % intervals on every flight (the 95 % rate is the benchmark's)
            z = (ad.wind[:2] - tr["wind"][:2]) / ad.stderr[:2]
            assert np.all(np.abs(z) < 2.58), (seed, kind, z)
            # the intervals are not vacuous: with a pitot the wind is known to well under 1 m/s
            if kind == "pitot":
                assert np.all(ad.stderr[:2] < 0.8)
            for k, v in coverage(ad, tr, np.random.default_rng(seed)).items():
                inside.setdefault(f"{kind}:{k}", []).append(v)
    for key in ("pitot:alpha_samples", "pitot:beta_samples", "none:alpha_samples", "none:beta_samples"):
        assert np.mean(inside[key]) >= 0.9, (key, inside[key])
    # with a pitot the per-sample sigma is the turbulence level, not a blanket bound: alpha errors
    # of a degree or two against sigma of the same order
    fl, tr = sims[1]
    ad = no_vane_air_data(fl, ac.replace(air_data="pitot"))
    err = np.degrees(np.std(ad.flight.values("alpha") - tr["alpha"]))
    assert 0.3 * err < np.degrees(np.median(ad.sigma["alpha"])) < 3.0 * err


@pytest.mark.slow
def test_slowly_varying_wind_is_followed(configs_dir):
    ac = load_aircraft(configs_dir / "aerosonde.toml").replace(air_data="pitot")
    fl, tr = simulate_no_vane(2, ramp=(0.02, -0.01))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        var = no_vane_air_data(fl, ac, CompatSettings(wind_model="piecewise_linear", wind_knot_s=60.0))
    est = var.estimate
    assert est.model == "piecewise_linear" and list(est.knots_s) == [0.0, 60.0, 120.0]
    truth = np.stack([np.interp(est.knots_s, tr["t"], tr["wind_t"][k]) for k in range(2)], axis=1)
    se = np.sqrt(np.diag(est.cov)).reshape(-1, 2)
    assert np.mean(np.abs(est.coef - truth) < 2.58 * se) >= 0.8
    # the 2.4 m/s northward drift over the flight, within its own interval
    a = np.zeros(est.coef.size)
    a[0], a[-2] = -1.0, 1.0  # last north minus first north (coefficients knot by knot: n, e, n, e...)
    drift, s_drift = est.coef[-1, 0] - est.coef[0, 0], float(np.sqrt(a @ est.cov @ a))
    assert abs(drift - (tr["wind_t"][0, -1] - tr["wind_t"][0, 0])) < 2.58 * s_drift
