"""Calibration of the 95 % intervals: do they cover the truth 95 % of the time?

Monte-Carlo over seeded simulated flights whose equation-error residuals are
coloured, for both methods (``ee`` time domain, ``fd`` frequency domain):

* ``sim`` study: :func:`fdtool.sim.simulate_flight` (nonlinear F-4 of
  ``configs/f4.toml``, Dryden turbulence), lateral-directional maneuver
  (aileron 3-2-1-1, rudder doublet), models CY, Cl, Cn.  The vanes and the
  accelerometer are off the CG (fdtool moves them); the residuals are the
  unmeasured rotational gusts (coloured by the Dryden filters) and first-order
  Gauss–Markov noise (0.3 s) on the logged ``ay pdot rdot``.
* ``exact`` study: the small simulator of ``tests/estimation/helpers.py``
  (F-4 derivatives, exactly linear aerodynamics, both axes) with first-order
  Gauss–Markov noise (correlation time 0.3 s) on the logged accelerations and
  angular accelerations, plus gust forcing of α̇ and β̇; models CZ, CX, Cm,
  CY, Cl, Cn.

Printed per method and parameter: the truth, the mean and scatter of the
estimates, the RMS corrected and conventional standard errors, and the coverage
of the corrected (``stderr``) and conventional intervals.  Run::

    python benchmarks/calibration.py --runs 200            # both studies
    python benchmarks/calibration.py --runs 200 --study sim

The target (issue 6): corrected coverage 90–98 % per parameter; the
conventional coverage is expected to be lower.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from fdtool.estimation import estimate  # noqa: E402
from fdtool.settings import EstimationSettings  # noqa: E402

SIM_INPUTS = "da:3211@2,dt=0.6,amp=4;dr:doublet@12,width=1,amp=3"


def _flights_sim(runs: int, seed0: int, duration: float):
    from fdtool.aircraft import load_aircraft
    from fdtool.sim import simulate_flight
    from fdtool.sim.sensors import SensorSpec

    ac = load_aircraft(REPO / "configs" / "f4.toml")
    # coloured (Gauss-Markov, 0.3 s) noise on the outputs' sensors: accelerometer, angular accelerations
    noise = SensorSpec(colored={"ay": (0.03, 0.3), "pdot": (0.01, 0.3), "rdot": (0.01, 0.3)})
    for k in range(runs):
        r = simulate_flight(ac, SIM_INPUTS, duration, dt=0.02, seed=seed0 + k, turbulence="light", noise=noise)
        truth = dict(r.truth["derivatives"])
        yield r.flight, ac, truth, ("CY", "Cl", "Cn")


def _flights_exact(runs: int, seed0: int, duration: float):
    from tests.estimation.helpers import simulate

    for k in range(runs):
        fl, ac, th = simulate(seed0 + k, duration=duration, coloured_noise=0.01, tau=0.3, turbulence=0.005)
        yield fl, ac, th, ("CZ", "CX", "Cm", "CY", "Cl", "Cn")


def run(study: str, runs: int, seed0: int = 10_000, duration: float = 30.0) -> dict:
    """Coverage statistics of one study: {(method, parameter): dict of arrays}."""
    gen = _flights_sim if study == "sim" else _flights_exact
    acc: dict = {}
    for fl, ac, truth, models in gen(runs, seed0, duration):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = estimate(fl, ac, [(fl.t_start, fl.t_end)], EstimationSettings(methods=("ee", "fd"), models=models))
        for r in res:
            t = r.table
            ci = t.conf_int()
            hc = t.t_quantile * t.stderr_conventional
            for i, name in enumerate(t.names):
                if name not in truth or name.endswith("_0"):
                    continue
                d = acc.setdefault((r.method, name), {"truth": truth[name], "est": [], "se": [], "sec": [],
                                                      "cov": [], "covc": []})
                d["est"].append(t.values[i])
                d["se"].append(t.stderr[i])
                d["sec"].append(t.stderr_conventional[i])
                d["cov"].append(ci[i, 0] <= truth[name] <= ci[i, 1])
                d["covc"].append(abs(t.values[i] - truth[name]) <= hc[i])
    return acc


def table(acc: dict) -> str:
    """Fixed-width table of :func:`run`'s statistics."""
    lines = [f"{'method':<6} {'parameter':<12} {'truth':>9} {'mean':>9} {'sd':>9} {'rms se':>9} "
             f"{'rms conv':>9} {'cover':>6} {'conv':>6}"]
    for (method, name), d in sorted(acc.items()):
        e = np.asarray(d["est"])
        lines.append(f"{method:<6} {name:<12} {d['truth']:>9.4g} {e.mean():>9.4g} {e.std(ddof=1):>9.3g} "
                     f"{np.sqrt(np.mean(np.square(d['se']))):>9.3g} {np.sqrt(np.mean(np.square(d['sec']))):>9.3g} "
                     f"{np.mean(d['cov']):>6.1%} {np.mean(d['covc']):>6.1%}")
    for method in sorted({m for m, _ in acc}):
        cov = [np.mean(d["cov"]) for (m, _), d in acc.items() if m == method]
        covc = [np.mean(d["covc"]) for (m, _), d in acc.items() if m == method]
        inside = sum(0.90 <= c <= 0.98 for c in cov)
        lines.append(f"{method}: corrected coverage {min(cov):.1%}..{max(cov):.1%} (mean {np.mean(cov):.1%}), "
                     f"{inside}/{len(cov)} parameters in 90-98 %; conventional mean {np.mean(covc):.1%}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--study", choices=("sim", "exact", "both"), default="both")
    ap.add_argument("--seed0", type=int, default=10_000)
    ap.add_argument("--duration", type=float, default=30.0, help="flight length, s")
    a = ap.parse_args(argv)
    for study in (("exact", "sim") if a.study == "both" else (a.study,)):
        t0 = time.perf_counter()
        acc = run(study, a.runs, a.seed0, a.duration)
        print(f"== study {study}: {a.runs} flights of {a.duration:g} s, seeds {a.seed0}..{a.seed0 + a.runs - 1} "
              f"({time.perf_counter() - t0:.0f} s)")
        print(table(acc))
        print()


if __name__ == "__main__":
    main()
