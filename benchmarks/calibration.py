"""Calibration of the 95 % intervals: do they cover the truth 95 % of the time?

Monte-Carlo over seeded simulated flights whose equation-error residuals are
coloured, for both methods (``ee`` time domain, ``fd`` frequency domain), three
studies:

* ``sim_lat``: :func:`fdtool.sim.simulate_flight` (nonlinear F-4 of
  ``configs/f4.toml``, light Dryden turbulence), lateral-directional maneuver
  (aileron 3-2-1-1, rudder doublet), models CY, Cl, Cn.  The vanes and the
  accelerometer are off the CG (fdtool moves them); the residuals are the
  unmeasured rotational gusts (coloured by the Dryden filters) and first-order
  Gauss–Markov noise (0.3 s) on the logged ``ay pdot rdot``.
* ``sim_lon``: the same simulator and turbulence with
  ``configs/f4_calibration.toml`` (the F-4 with the α̇ and airspeed derivatives
  set to zero, so that the simulated aerodynamics have exactly the structure
  ``C ~ α + q + δe`` of the default longitudinal models; the study tests the
  error bars, not the model structure), stabilator 3-2-1-1 and doublet, models
  CL, CD, Cm, Gauss–Markov noise (0.3 s) on the logged ``ax az qdot``.  The
  lift and drag are fitted in wind axes because that is where the simulated
  aerodynamics are linear: the body-axis CX = −CD cos α + CL sin α carries
  products ΔCL·Δα whose size, for the few-degree α excursions of a maneuver, is
  comparable with CX's first-order signal, so a linear CX (and, less so, CZ)
  model has no unambiguous truth: noise-free, the CX estimates miss the
  linearised truth by amounts proportional to the input amplitude (CX_de by
  +0.113 against 0.116 at these inputs; see benchmarks/README.md ``## calibration``).
* ``exact``: the small simulator of ``tests/estimation/helpers.py`` (F-4
  derivatives, exactly linear aerodynamics in body axes, both axes) with
  first-order Gauss–Markov noise (correlation time 0.3 s) on the logged
  accelerations and angular accelerations, plus gust forcing of α̇ and β̇;
  models CZ, CX, Cm, CY, Cl, Cn.

One table over all studies: study, model, parameter, method, truth, mean and
scatter (sd) of the estimates, the mean corrected standard error over that
scatter (1 = honest error bars), and the coverage of the corrected (``stderr``)
and conventional 95 % intervals.  Run::

    python benchmarks/calibration.py --runs 200                  # all three studies
    python benchmarks/calibration.py --runs 200 --study sim_lon --jobs 2

The target (issue 6): corrected coverage 90–98 % per parameter; the
conventional coverage is expected to be lower.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from fdtool.estimation import estimate  # noqa: E402
from fdtool.settings import EstimationSettings  # noqa: E402

#: lateral maneuver of ``sim_lat`` (deg, s)
SIM_LAT_INPUTS = "da:3211@2,dt=0.6,amp=4;dr:doublet@12,width=1,amp=3"
#: longitudinal maneuver of ``sim_lon``: α varies by about 8 deg peak to peak over the flight
SIM_LON_INPUTS = "de:3211@2,dt=0.4,amp=1.5;de:doublet@12,width=0.5,amp=-1.5"
STUDIES = ("exact", "sim_lat", "sim_lon")
SEED0 = 10_000


def flight(study: str, seed: int, duration: float = 30.0) -> tuple[Any, Any, dict[str, float], tuple[str, ...]]:
    """One seeded flight of ``study``: (FlightData, AircraftConfig, truth, models).

    Parameters
    ----------
    study : {"exact", "sim_lat", "sim_lon"}
        See the module docstring.
    seed : int
        Seed of every random draw of the flight.
    duration : float
        Flight length, s.
    """
    if study == "exact":
        from tests.estimation.helpers import simulate

        fl, ac, th = simulate(seed, duration=duration, coloured_noise=0.01, tau=0.3, turbulence=0.005)
        return fl, ac, th, ("CZ", "CX", "Cm", "CY", "Cl", "Cn")
    from fdtool.aircraft import load_aircraft
    from fdtool.sim import simulate_flight
    from fdtool.sim.sensors import SensorSpec

    if study == "sim_lat":
        ac = load_aircraft(REPO / "configs" / "f4.toml")
        # coloured (Gauss-Markov, 0.3 s) noise on the outputs' sensors: accelerometer, angular accelerations
        noise = SensorSpec(colored={"ay": (0.03, 0.3), "pdot": (0.01, 0.3), "rdot": (0.01, 0.3)})
        r = simulate_flight(ac, SIM_LAT_INPUTS, duration, dt=0.02, seed=seed, turbulence="light", noise=noise)
        return r.flight, ac, dict(r.truth["derivatives"]), ("CY", "Cl", "Cn")
    if study == "sim_lon":
        ac = load_aircraft(REPO / "configs" / "f4_calibration.toml")
        # qdot noise 0.003 rad/s^2 is about 0.01 in Cm (qbar S c / Iyy = 20 rad/s^2): as in sim_lat
        noise = SensorSpec(colored={"ax": (0.03, 0.3), "az": (0.03, 0.3), "qdot": (0.003, 0.3)})
        r = simulate_flight(ac, SIM_LON_INPUTS, duration, dt=0.02, seed=seed, turbulence="light", noise=noise)
        return r.flight, ac, dict(r.truth["derivatives"]), ("CL", "CD", "Cm")
    raise ValueError(f"unknown study {study!r} (known: {', '.join(STUDIES)})")


def flight_records(study: str, seed: int, duration: float = 30.0) -> list[tuple]:
    """Estimate one flight of ``study`` with both methods.

    Returns
    -------
    list of tuple
        ``(model, parameter, method, truth, estimate, stderr, stderr_conventional,
        covered, covered_conventional)`` per estimated parameter that has a truth
        (biases ``*_0`` excluded: they absorb the trim and are not derivatives).
    """
    fl, ac, truth, models = flight(study, seed, duration)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = estimate(fl, ac, [(fl.t_start, fl.t_end)], EstimationSettings(methods=("ee", "fd"), models=models))
    out = []
    for r in res:
        t = r.table
        ci = t.conf_int()
        # the conventional interval as a white-residual analysis would give it: t with N − n dof
        dof_conv = max(int(r.fit.get("n", 0)) - len(t.names), 1)
        hc = stats.t.ppf(0.5 + 0.5 * t.confidence, dof_conv) * t.stderr_conventional
        for i, name in enumerate(t.names):
            if name not in truth or name.endswith("_0"):
                continue
            out.append((r.model, name, r.method, truth[name], float(t.values[i]), float(t.stderr[i]),
                        float(t.stderr_conventional[i]), bool(ci[i, 0] <= truth[name] <= ci[i, 1]),
                        bool(abs(t.values[i] - truth[name]) <= hc[i])))
    return out


def _job(args: tuple[str, int, float]) -> list[tuple]:
    return flight_records(*args)


def run(study: str, runs: int, seed0: int = SEED0, duration: float = 30.0, jobs: int = 1) -> dict:
    """Coverage statistics of one study over ``runs`` flights (seeds ``seed0 …``).

    Returns
    -------
    dict
        ``{(model, parameter, method): {"truth", "est", "se", "sec", "cov", "covc"}}``
        with lists over the flights.
    """
    tasks = [(study, seed0 + k, duration) for k in range(runs)]
    if jobs > 1:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(jobs) as pool:
            per_flight = pool.map(_job, tasks, chunksize=4)
    else:
        per_flight = [flight_records(*t) for t in tasks]
    acc: dict = {}
    for recs in per_flight:
        for model, name, method, tr, est, se, sec, cov, covc in recs:
            d = acc.setdefault((model, name, method), {"truth": tr, "est": [], "se": [], "sec": [],
                                                       "cov": [], "covc": []})
            d["est"].append(est)
            d["se"].append(se)
            d["sec"].append(sec)
            d["cov"].append(cov)
            d["covc"].append(covc)
    return acc


def rows(study: str, acc: dict) -> list[dict]:
    """One row per (model, parameter, method) of :func:`run`'s statistics."""
    out = []
    for (model, name, method), d in sorted(acc.items()):
        e = np.asarray(d["est"])
        sd = float(e.std(ddof=1)) if e.size > 1 else float("nan")
        out.append({"study": study, "model": model, "parameter": name, "method": method, "n": int(e.size),
                    "truth": d["truth"], "mean": float(e.mean()), "sd": sd,
                    "se_over_sd": float(np.mean(d["se"]) / sd) if sd > 0 else float("nan"),
                    "conv_over_sd": float(np.mean(d["sec"]) / sd) if sd > 0 else float("nan"),
                    "coverage": float(np.mean(d["cov"])), "coverage_conventional": float(np.mean(d["covc"]))})
    return out


def table(all_rows: list[dict]) -> str:
    """Fixed-width table of :func:`rows` over all studies, then a summary per study and method."""
    head = (f"{'study':<8} {'model':<5} {'parameter':<10} {'method':<6} {'truth':>9} {'mean':>9} {'sd':>9} "
            f"{'se/sd':>6} {'cover':>6} {'conv':>6}")
    lines = [head, "-" * len(head)]
    for r in all_rows:
        lines.append(f"{r['study']:<8} {r['model']:<5} {r['parameter']:<10} {r['method']:<6} {r['truth']:>9.4g} "
                     f"{r['mean']:>9.4g} {r['sd']:>9.3g} {r['se_over_sd']:>6.2f} {r['coverage']:>6.1%} "
                     f"{r['coverage_conventional']:>6.1%}")
    lines.append("")
    for study in dict.fromkeys(r["study"] for r in all_rows):
        for method in ("ee", "fd"):
            sel = [r for r in all_rows if r["study"] == study and r["method"] == method]
            if not sel:
                continue
            cov = [r["coverage"] for r in sel]
            covc = [r["coverage_conventional"] for r in sel]
            inside = sum(0.90 <= c <= 0.98 for c in cov)
            lines.append(f"{study} {method}: corrected coverage {min(cov):.1%}..{max(cov):.1%} "
                         f"(mean {np.mean(cov):.1%}), {inside}/{len(cov)} parameters in 90-98 %; "
                         f"conventional {min(covc):.1%}..{max(covc):.1%} (mean {np.mean(covc):.1%})")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Command line: ``--runs --study --seed0 --duration --jobs``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--study", choices=STUDIES + ("all",), default="all")
    ap.add_argument("--seed0", type=int, default=SEED0)
    ap.add_argument("--duration", type=float, default=30.0, help="flight length, s")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (flights are independent)")
    a = ap.parse_args(argv)
    all_rows = []
    for study in (STUDIES if a.study == "all" else (a.study,)):
        t0 = time.perf_counter()
        all_rows += rows(study, run(study, a.runs, a.seed0, a.duration, a.jobs))
        print(f"# study {study}: {a.runs} flights of {a.duration:g} s, seeds {a.seed0}..{a.seed0 + a.runs - 1} "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
    print(table(all_rows))


if __name__ == "__main__":
    main()
