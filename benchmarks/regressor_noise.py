#!/usr/bin/env python
"""Equation error with noisy regressors: the bias that smoothing the regressors removes.

Simulates F-4 lateral flights (``fdtool.sim``, nonlinear, vanes and accelerometer off
the CG, the seed-000 noise model at 5 % on every measured state, none on the controls),
detects the maneuvers and estimates CY, Cl, Cn by both methods, with and without
``estimation.smooth_regressors``.  Prints, per method and parameter, the mean and RMS of
z = (estimate − truth)/σ and the fraction of flights with |z| < 2.

    python benchmarks/regressor_noise.py --flights 20
"""

from __future__ import annotations

import argparse
import dataclasses
import warnings

import numpy as np

import fdtool
from fdtool.estimation import estimate
from fdtool.maneuvers import detect_maneuvers
from fdtool.settings import EstimationSettings
from fdtool.sim.sensors import SensorSpec
from fdtool.sim.simulate import simulate_flight

INPUTS = ("da:doublet@3,width=1,amp=1.5;dr:doublet@12,width=1,amp=1.5;"
          "da:doublet@21,width=0.8,amp=1.5;dr:doublet@30,width=0.8,amp=1.5")


def z_scores(flights: int, smooth: bool, noise: float = 0.05) -> dict[tuple[str, str], np.ndarray]:
    """z of every lateral derivative over ``flights`` seeded flights (seeds 100, 101, ...)."""
    ac = fdtool.load_aircraft("f4")
    st = dataclasses.replace(EstimationSettings(), smooth_regressors=smooth)
    z: dict[tuple[str, str], list[float]] = {}
    for seed in range(flights):
        res = simulate_flight(ac, INPUTS, 40.0, dt=0.02, noise=SensorSpec(noise_level=noise), seed=100 + seed)
        truth = res.truth["derivatives"]
        segs = [s for s in detect_maneuvers(res.flight, ac) if s.axis == "lateral"]
        for r in estimate(res.flight, ac, segs, st):
            for n, v, s in zip(r.table.names, r.table.values, r.table.stderr):
                if n in truth:
                    z.setdefault((r.method, n), []).append((v - truth[n]) / s)
    return {k: np.asarray(v) for k, v in z.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=20)
    ap.add_argument("--noise", type=float, default=0.05)
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    raw, smo = z_scores(args.flights, False, args.noise), z_scores(args.flights, True, args.noise)
    print(f"{'method':<7}{'parameter':<11}{'raw: mean z':>12}{'rms z':>7}{'|z|<2':>7}"
          f"{'smoothed: mean z':>18}{'rms z':>7}{'|z|<2':>7}")
    for k in sorted(raw):
        a, b = raw[k], smo[k]
        print(f"{k[0]:<7}{k[1]:<11}{a.mean():>12.2f}{np.sqrt(np.mean(a**2)):>7.2f}{np.mean(np.abs(a) < 2):>7.0%}"
              f"{b.mean():>18.2f}{np.sqrt(np.mean(b**2)):>7.2f}{np.mean(np.abs(b) < 2):>7.0%}")


if __name__ == "__main__":
    main()
