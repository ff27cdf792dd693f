"""Planning study (issue 23): are the predicted σ of a plan the ones its flight achieves, and does it beat doublets?

For each seed:

1. fly *today's flight* in fdtool's simulator (F-4, Mach 0.9 / 35,000 ft, nonlinear,
   aileron and rudder doublets, white sensor noise of fixed size: the noise of a 5 %
   flight) and identify it (``fdtool.identify``);
2. plan from that result: targets ``Cn_r`` and ``CY_beta``, 60 s, D-optimal
   (``fdtool.planning.plan``);
3. fly the plan (the plan's ``plan.csv`` sequence) and, separately, the default
   doublet set repeated to at least the plan's length, with the same sensors and a new seed;
4. identify each new flight *together with today's* (``fdtool.io.read_records``
   lays the two logs end to end as the records of one analysis) and compare the
   achieved σ of the targets with the plan's predictions.

    python benchmarks/planning.py --seeds 20 --jobs 1 --json planning.json

Prints per seed and target the predicted and achieved σ (plan and doublets) and,
over the seeds, the mean ratio achieved / predicted with its spread, and how often
the plan's achieved σ beat the doublets'.  ``--quick`` (2 seeds, shorter runs) is
what the smoke test runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

#: today's flight: aileron and rudder doublets (what a first flight usually holds)
TODAY = ("da:doublet@3,width=0.6,amp=1.5;dr:doublet@13,width=0.6,amp=1.5;"
         "da:doublet@23,width=0.6,amp=1.5;dr:doublet@33,width=0.6,amp=1.5")
TODAY_S = 43.0
TARGETS = ("Cn_r", "CY_beta")


def sensor_spec(aircraft: Any) -> Any:
    """White sensor noise of fixed size per channel (that of a 5 % flight of today's maneuvers), no lever arms.

    The simulator's noise conventions scale the noise with each flight's own range (seed
    000) or excitation, which would give a bigger new maneuver more noise; real sensors
    have a fixed noise.  The sizes are taken once, from today's maneuvers under seed 000's
    range convention (the figures in benchmarks/README.md were measured with them).
    """
    from fdtool.sim import simulate_flight
    from fdtool.sim.sensors import SensorSpec

    ref = simulate_flight(aircraft, TODAY, TODAY_S, noise=SensorSpec(noise_level=0.05, noise_scale="range"),
                          seed=10_000)
    sig = ref.truth["instrument_errors"]["noise_sigma"]
    return SensorSpec(noise_level=0.0, lever_arms=False, colored={k: (float(v), 1e-5) for k, v in sig.items() if v > 0})


def _settings() -> Any:
    import fdtool

    return fdtool.Settings.from_dict({"estimation": {"methods": ["ee"]}, "report": {"figures": False}})


def _achieved(outcome: Any) -> dict[str, float]:
    out = {}
    for r in outcome.results:
        for t in TARGETS:
            if t in r.table.names:
                out[t] = r.table.se(t)
    return out


def _fly(ac: Any, maneuver: Any, repeats: int, spec: Any, seed: int, path: Path) -> Path:
    from fdtool.sim import simulate_flight
    from fdtool.sim.simulate import write_simulation

    sig, _ = maneuver.repeated(repeats)
    # one quiet second after the last maneuver, then the sample that closes the time base
    pad = int(round(1.0 / maneuver.dt))
    arrays = {c: np.concatenate([sig[:, j], np.zeros(pad + 1)]) for j, c in enumerate(maneuver.controls)}
    T = (sig.shape[0] + pad) * maneuver.dt
    sim = simulate_flight(ac, arrays, T, dt=maneuver.dt, fidelity="nonlinear", noise=spec, seed=seed)
    write_simulation(sim, path, overwrite=True)
    return path


def run_seed(seed: int, quick: bool = False, folder: Path | None = None) -> dict[str, Any]:
    """One seed of the study (see the module docstring); its logs go to ``folder`` (a temporary one by default)."""
    if folder is None:
        with tempfile.TemporaryDirectory(prefix="fdtool-plan-") as tmp:
            return run_seed(seed, quick, Path(tmp))
    import fdtool
    from fdtool.aircraft import load_aircraft
    from fdtool.io import read_records, write
    from fdtool.planning import PlanSettings, plan
    from fdtool.sim import simulate_flight
    from fdtool.sim.simulate import write_simulation

    ac = dataclasses.replace(load_aircraft(REPO / "configs" / "f4.toml"), sensors={})
    spec = sensor_spec(ac)
    tmp = Path(folder)
    tmp.mkdir(parents=True, exist_ok=True)
    settings = _settings()
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        today = tmp / f"today_{seed}.parquet"
        write_simulation(simulate_flight(ac, TODAY, TODAY_S, noise=spec, seed=seed), today, overwrite=True)
        old = fdtool.identify(today, ac, settings)
        ps = PlanSettings(realizations=1 if quick else 2, record_lengths_s=(10.0, 20.0) if quick else
                          PlanSettings().record_lengths_s)
        p = plan(old, ac, targets=TARGETS, sigma_goal="5%", max_duration_s=30.0 if quick else 60.0, settings=ps)
        t_plan = time.perf_counter()
        rows = {}
        for which, man, reps, pred in (("plan", p.maneuver, p.repeats, {t: p.prediction(t).planned for t in TARGETS}),
                                       ("doublets", p.reference_maneuver, p.reference.repeats,
                                        {t: p.prediction(t).reference for t in TARGETS})):
            new = _fly(ac, man, reps, spec, seed + 1000, tmp / f"{which}_{seed}.parquet")
            joint = tmp / f"joint_{which}_{seed}.parquet"
            write(read_records([today, new]), joint, overwrite=True)
            got = _achieved(fdtool.identify(joint, ac, settings))
            rows[which] = {"predicted": pred, "achieved": got, "duration_s": man.duration_s * reps}
    return {"seed": seed, "today": {t: p.prediction(t).today for t in TARGETS}, "label": p.best.label,
            "repeats": p.repeats, **rows, "plan_s": t_plan - t0, "total_s": time.perf_counter() - t0}


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean ratio achieved / predicted (and its spread) per target and design; plan-beats-doublets counts."""
    out: dict[str, Any] = {"seeds": len(runs)}
    for which in ("plan", "doublets"):
        for t in TARGETS:
            r = np.array([x[which]["achieved"][t] / x[which]["predicted"][t] for x in runs])
            out[f"{which}:{t}"] = {"mean_ratio": float(r.mean()), "sd_ratio": float(r.std(ddof=1)) if r.size > 1 else 0.0,
                                   "min_ratio": float(r.min()), "max_ratio": float(r.max()),
                                   "within_25pct": int(np.sum(np.abs(r - 1.0) <= 0.25)),
                                   "mean_predicted": float(np.mean([x[which]["predicted"][t] for x in runs])),
                                   "mean_achieved": float(np.mean([x[which]["achieved"][t] for x in runs]))}
    for t in TARGETS:
        out[f"beats:{t}"] = {
            "predicted": int(sum(x["plan"]["predicted"][t] < x["doublets"]["predicted"][t] for x in runs)),
            "achieved": int(sum(x["plan"]["achieved"][t] < x["doublets"]["achieved"][t] for x in runs))}
    return out


def _print_run(x: dict[str, Any]) -> None:
    cells = [f"seed {x['seed']:3d} {x['repeats']} x {x['label']:<28}"]
    for t in TARGETS:
        cells.append(f"{t}: today {x['today'][t]:.3g} plan {x['plan']['predicted'][t]:.3g}/{x['plan']['achieved'][t]:.3g} "
                     f"doublets {x['doublets']['predicted'][t]:.3g}/{x['doublets']['achieved'][t]:.3g}")
    print("  ".join(cells) + f"  ({x['plan_s']:.0f} s plan, {x['total_s']:.0f} s all)", flush=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="number of seeds (0, 1, ...)")
    ap.add_argument("--first", type=int, default=0, help="first seed")
    ap.add_argument("--jobs", type=int, default=1, help="processes")
    ap.add_argument("--quick", action="store_true", help="shorter plans (30 s, two periods) and one noise draw")
    ap.add_argument("--json", type=Path, default=None, help="write every run and the summary here")
    a = ap.parse_args(argv)
    seeds = list(range(a.first, a.first + a.seeds))
    from fdtool.parallel import fork_map

    fn = (lambda s: run_seed(s, a.quick))
    t0 = time.perf_counter()
    if a.jobs > 1:
        runs = fork_map(fn, seeds, processes=a.jobs)
        for x in runs:
            _print_run(x)
    else:
        # one at a time: each seed printed (and the JSON rewritten) as soon as it is done
        runs = []
        for sd in seeds:
            runs.append(fn(sd))
            _print_run(runs[-1])
            if a.json:
                a.json.write_text(json.dumps({"runs": runs}, indent=1, default=float) + "\n")
    s = summarise(runs)
    print(f"\n{s['seeds']} seeds in {time.perf_counter() - t0:.0f} s; ratio achieved / predicted σ (mean ± sd, range):")
    for which in ("plan", "doublets"):
        for t in TARGETS:
            d = s[f"{which}:{t}"]
            print(f"  {which:<9}{t:<9}{d['mean_ratio']:.3f} ± {d['sd_ratio']:.3f}  [{d['min_ratio']:.3f}, {d['max_ratio']:.3f}]"
                  f"  within 25 % in {d['within_25pct']}/{s['seeds']}  mean σ predicted {d['mean_predicted']:.4g}, achieved {d['mean_achieved']:.4g}")
    for t in TARGETS:
        b = s[f"beats:{t}"]
        print(f"  plan beats doublets on {t}: predicted in {b['predicted']}/{s['seeds']}, achieved in {b['achieved']}/{s['seeds']}")
    if a.json:
        a.json.write_text(json.dumps({"runs": runs, "summary": s}, indent=1, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
