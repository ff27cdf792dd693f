"""No-vane air data on simulated flights: are α, β and the wind inside their 95 % intervals?

Monte-Carlo over seeded flights of fdtool's UAV model (``configs/aerosonde.toml``,
nonlinear 6-DOF, light Dryden turbulence at 100 m), 120 s each with banks to both
sides (heading changes of 300-600°), elevator and rudder inputs, a steady wind of
3-8 m/s from a random direction added to the inertial velocity, and white sensor noise
(``tests/kinematics/_novane.py``).  For each flight :func:`fdtool.kinematics.no_vane_air_data`
reconstructs V, α, β and the wind from GNSS velocity and attitude, in three cases:

* ``pitot``: with the pitot airspeed (wind triangle), constant wind;
* ``none``: without it (zero mean sideslip), constant wind;
* ``ramp``: with the pitot, a wind that drifts by 0.02 m/s per second north and
  −0.01 m/s per second east (2.4 and 1.2 m/s over the flight), fitted piecewise linear
  (knots every 60 s, the default).

Counted per flight whose wind is determined (the share of those is ``determined``): each
wind component inside its interval (for the ramp, the share of knots), and α, β (and V
without a pitot) inside their per-sample interval at one sample drawn at random (seeded);
also the share of all samples inside.  Target (issue 16): ≥ 90 % of 40 seeds.  Run::

    python benchmarks/novane.py --seeds 40
    python benchmarks/novane.py --seeds 40 --cases ramp
    python benchmarks/novane.py --seeds 4 --json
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
sys.path.insert(0, str(REPO / "tests"))

from fdtool.aircraft import load_aircraft  # noqa: E402
from fdtool.kinematics import no_vane_air_data  # noqa: E402
from fdtool.settings import CompatSettings  # noqa: E402
from kinematics._novane import coverage, simulate_no_vane  # noqa: E402

CASES = {"pitot": ("pitot", "constant", (0.0, 0.0)), "none": ("none", "constant", (0.0, 0.0)),
         "ramp": ("pitot", "piecewise_linear", (0.02, -0.01))}


def run(seeds: int, first: int = 0, cases: tuple[str, ...] = tuple(CASES)) -> dict:
    ac = load_aircraft(REPO / "configs" / "aerosonde.toml")
    acc: dict[str, dict[str, list[float]]] = {c: {} for c in cases}
    t0 = time.time()
    for seed in range(first, first + seeds):
        sims = {}
        for case in cases:
            kind, model, ramp = CASES[case]
            if ramp not in sims:
                sims[ramp] = simulate_no_vane(seed, ramp=ramp)
            fl, tr = sims[ramp]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ad = no_vane_air_data(fl, ac.replace(air_data=kind), CompatSettings(wind_model=model))
            acc[case].setdefault("determined", []).append(float(ad.determined))
            if not ad.determined:
                continue
            for k, v in coverage(ad, tr, np.random.default_rng(seed)).items():
                acc[case].setdefault(k, []).append(v)
        print(f"seed {seed} done ({time.time() - t0:.0f} s)", file=sys.stderr)
    return {case: {k: float(np.mean(v)) for k, v in d.items()} for case, d in acc.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--cases", nargs="+", choices=list(CASES), default=list(CASES))
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    res = run(a.seeds, a.first, tuple(a.cases))
    if a.json:
        print(json.dumps(res, indent=1))
        return
    keys = ["determined", "wind_n", "wind_e", "alpha", "beta", "V", "alpha_samples", "beta_samples", "V_samples"]
    print("| case | " + " | ".join(keys) + " |")
    print("|---|" + "---|" * len(keys))
    for case, d in res.items():
        print(f"| {case} | " + " | ".join(f"{100 * d[k]:.0f} %" if k in d else "-" for k in keys) + " |")


if __name__ == "__main__":
    main()
