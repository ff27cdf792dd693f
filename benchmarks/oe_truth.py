"""Output error on fdtool's simulator: bias and interval coverage over many seeds (issue 19).

For each seed the F-4 (``configs/f4.toml``) is flown by the linear or the nonlinear
simulator with a stabilator 3-2-1-1 and doublet, 5 % sensor noise (seed 000's
convention, no lever arms, no turbulence), 20 Hz; output error fits

* nonlinear: ``[dynamics.f4_lon]`` of ``configs/f4_models.toml`` — the simulator's
  own nondimensional model (α̇ derivatives held at their a-priori values), outputs
  V α θ q a_x a_z, the measured density as an input;
* linear: ``[dynamics.f4_lon_linear]`` — the dimensional derivatives of seed 000's
  states α V q θ, with one lumped bias per equation,

each maneuver's initial states estimated.  The truth is the config's ``[aero]``
(nonlinear) or the simulator's ``dimensional`` truth (linear).  Reported per
parameter: mean − truth in units of the sample standard deviation of the estimates
(unbiased: below 0.2 with 100 seeds, whose mean has a standard error of 0.1 sd)
and the share of 95 % intervals that hold the truth (90–98 %).

Run from the repository root::

    python benchmarks/oe_truth.py --seeds 100 --fidelity both --out benchmarks/oe_truth.json

It takes about 20 minutes for the nonlinear model on one core (the linear one, with
exact sensitivities, a few seconds).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from fdtool.aircraft import load_aircraft  # noqa: E402
from fdtool.dynamics import load_model  # noqa: E402
from fdtool.estimation.output_error import OutputErrorSettings, fit_output_error, maneuvers_from_flight  # noqa: E402
from fdtool.sim import simulate_flight  # noqa: E402
from fdtool.sim.sensors import SensorSpec  # noqa: E402

#: the excitation; every switch time is a multiple of the 0.05 s sample interval, so the
#: model's held inputs switch exactly where the simulator's do
INPUTS = "de:3211@2,dt=0.5,amp=1.5;de:doublet@12,width=0.5,amp=-1.5"
DURATION_S = 20.0
DT_S = 0.05
MODELS = {"nonlinear": "f4_lon", "linear": "f4_lon_linear"}


def run_seed(fidelity: str, seed: int, noise: float = 0.05) -> dict:
    """One simulated flight and its output-error fit: estimates, standard errors, truth, intervals."""
    ac = load_aircraft(REPO / "configs" / "f4.toml")
    sim = simulate_flight(ac, INPUTS, DURATION_S, dt=DT_S, fidelity=fidelity,
                          noise=SensorSpec(noise_level=noise, lever_arms=False), seed=seed)
    model = load_model(REPO / "configs" / "f4_models.toml", MODELS[fidelity], aircraft=ac)
    mans = maneuvers_from_flight(sim.flight, model, [(0.0, DURATION_S)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit_output_error(model, mans, OutputErrorSettings())
    truth = sim.truth["derivatives"] if fidelity == "nonlinear" else sim.truth["dimensional"]
    t = res.table
    ci = t.conf_int()
    out = {"seed": seed, "iterations": res.fit["iterations"], "converged": res.fit["converged"], "parameters": {}}
    for i, n in enumerate(t.names):
        if n not in truth:
            continue  # initial states and biases have no truth
        out["parameters"][n] = {"value": float(t.values[i]), "stderr": float(t.stderr[i]),
                                "stderr_crb": float(t.stderr_conventional[i]), "truth": float(truth[n]),
                                "covered": bool(ci[i, 0] <= truth[n] <= ci[i, 1])}
    return out


def summarise(runs: list[dict]) -> dict:
    """Per parameter: truth, mean, sd, (mean − truth)/sd, mean σ reported, coverage."""
    names = list(runs[0]["parameters"])
    summary = {}
    for n in names:
        v = np.array([r["parameters"][n]["value"] for r in runs])
        se = np.array([r["parameters"][n]["stderr"] for r in runs])
        cov = np.array([r["parameters"][n]["covered"] for r in runs])
        tr = runs[0]["parameters"][n]["truth"]
        sd = float(np.std(v, ddof=1))
        summary[n] = {"truth": tr, "mean": float(v.mean()), "sd": sd,
                      "bias_in_sd": float((v.mean() - tr) / sd) if sd > 0 else float("nan"),
                      "mean_stderr": float(se.mean()), "stderr_over_sd": float(se.mean() / sd) if sd > 0 else float("nan"),
                      "coverage": float(cov.mean())}
    return summary


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--fidelity", choices=("linear", "nonlinear", "both"), default="both")
    ap.add_argument("--out", type=Path, default=None, help="JSON file for the runs and the summary")
    args = ap.parse_args(argv)
    fids = ("linear", "nonlinear") if args.fidelity == "both" else (args.fidelity,)
    doc: dict = {"inputs": INPUTS, "duration_s": DURATION_S, "dt_s": DT_S, "noise": 0.05, "results": {}}
    for fid in fids:
        t0 = time.time()
        runs = []
        for s in range(args.first_seed, args.first_seed + args.seeds):
            runs.append(run_seed(fid, s))
            print(f"{fid} seed {s}: {runs[-1]['iterations']} iterations, {time.time() - t0:.0f} s", file=sys.stderr,
                  flush=True)
        summ = summarise(runs)
        doc["results"][fid] = {"seconds": time.time() - t0, "summary": summ, "runs": runs}
        print(f"\n{fid}: {len(runs)} seeds in {time.time() - t0:.0f} s, "
              f"{sum(r['converged'] for r in runs)} converged")
        print(f"{'parameter':<12}{'truth':>12}{'mean':>12}{'sd':>10}{'bias/sd':>9}{'se/sd':>7}{'cover':>7}")
        for n, s in summ.items():
            print(f"{n:<12}{s['truth']:>12.5g}{s['mean']:>12.5g}{s['sd']:>10.3g}{s['bias_in_sd']:>9.2f}"
                  f"{s['stderr_over_sd']:>7.2f}{s['coverage']:>7.0%}")
    if args.out:
        args.out.write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
