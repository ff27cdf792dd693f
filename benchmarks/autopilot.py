"""The simulator's trim-holding autopilot: long flights near trim, and what closed-loop maneuvers do to estimates.

Two studies (``--study``):

``hold``
    A 60-minute flight (``--duration``) with a maneuver every minute (elevator, aileron and
    rudder doublets and 3-2-1-1s in turn) of each aircraft, with the autopilot (mode ``auto``:
    engaged between maneuvers) and without it (``off``).  Printed: the largest excursion from
    trim of airspeed (fraction), altitude (m) and bank (deg), the departure time when the
    flight left its envelope, the maneuvers maneuver detection found (flown / found / extra
    segments: the autopilot's corrections must not look like inputs) and the simulation time.
    Issue 17's check: within 5 % of trim airspeed and 300 m of altitude.
``estimates``
    The F-4 sample flight's maneuvers (``sample_data/f4_doublets.mcap``: elevator doublets and
    3-2-1-1s, aileron and rudder doublets, 82 s, 5 % noise, sensors at the CG) over ``--seeds`` seeds, with the
    autopilot off (open loop), engaged between the maneuvers, and engaged throughout (closed-loop
    maneuvers).  Each maneuver plus 3 s of free response is fitted by equation error; printed per
    mode: the RMS of (estimate − truth)/σ over every derivative with a truth, the share of 95 %
    intervals that cover the truth, the worst parameters, and the mean |correlation| between each
    control and the state it drives inside the maneuvers (the feedback correlates them).

Usage::

    python benchmarks/autopilot.py --study hold                          # linear, the three aircraft
    python benchmarks/autopilot.py --study hold --aircraft f4 --fidelity nonlinear --dt 0.02
    python benchmarks/autopilot.py --study estimates --seeds 20
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fdtool.aircraft import load_aircraft  # noqa: E402
from fdtool.errors import DataQualityWarning  # noqa: E402
from fdtool.sim.simulate import simulate_flight  # noqa: E402

# Input amplitudes (deg).  The Aerosonde's elevator is 1.5 deg: a 2 deg 3-2-1-1 alone takes the 25 m/s
# UAV 5.1 % off its trim airspeed inside the maneuver, with or without the autopilot (which is disengaged
# during maneuvers by design), i.e. out of the small-perturbation range a flight-test card keeps to.
AMPLITUDE_DEG = {"f4": {"de": 0.5, "da": 1.5, "dr": 1.5}, "aerosonde": {"de": 1.5, "da": 3.0, "dr": 3.0},
                 "b747": {"da": 2.0, "dr": 3.0}}
#: the f4_doublets sample flight (scripts/make_sample_data.py)
F4_DOUBLETS = ("de:doublet@3,width=1,amp=0.5;de:3211@12,dt=0.5,amp=0.5;de:doublet@24,width=0.7,amp=0.5;"
               "de:3211@33,dt=0.4,amp=0.5;da:doublet@45,width=1,amp=1.5;dr:doublet@54,width=1,amp=1.5;"
               "da:doublet@63,width=0.8,amp=1.5;dr:doublet@72,width=0.8,amp=1.5")
#: control → the state it drives most directly (for the correlation inside the maneuvers)
PAIRS = (("de", "q"), ("de", "alpha"), ("da", "p"), ("dr", "r"), ("dr", "beta"))


def every_minute(aircraft: str, duration_s: float) -> str:
    """A maneuver every minute from 10 s on, cycling the aircraft's controls, doublets then 3-2-1-1s."""
    amp = AMPLITUDE_DEG[aircraft]
    chans = tuple(amp)
    items = []
    for i, t0 in enumerate(np.arange(10.0, duration_s - 10.0, 60.0)):
        ch = chans[i % len(chans)]
        shape = "doublet@{:g},width=1" if (i // len(chans)) % 2 == 0 else "3211@{:g},dt=0.5"
        items.append(f"{ch}:{shape.format(t0)},amp={amp[ch]}")
    return ";".join(items)


def hold(aircraft: str, fidelity: str, duration_s: float, dt: float, mode: str) -> dict:
    """One long flight: excursions from trim, departure, maneuvers detected, simulation time."""
    from fdtool.maneuvers import detect_maneuvers

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the departure is in the truth; diverged linear states overflow
        r = simulate_flight(aircraft, every_minute(aircraft, duration_s), duration_s, dt=dt, fidelity=fidelity,
                            noise=0.05, seed=1, autopilot=mode)
    elapsed = time.perf_counter() - t0
    f, c = r.true_flight, r.truth["flight_condition"]
    dep = r.truth["departure"]
    end = int(np.searchsorted(f.time, dep["t_s"])) if dep else f.time.size  # excursions while in the envelope
    out = {"aircraft": aircraft, "fidelity": fidelity, "mode": r.truth["autopilot"]["mode"], "sim_s": elapsed,
           "dV": float(np.max(np.abs(f.values("V")[:end] - c["V_mps"])) / c["V_mps"]),
           "dh": float(np.max(np.abs(f.values("h")[:end] - c["altitude_m"]))),
           "phi": float(np.degrees(np.max(np.abs(f.values("phi")[:end])))),
           "departure_s": dep["t_s"] if dep else None, "flown": len(r.truth["maneuvers"])}
    if dep is None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DataQualityWarning)
            segs = detect_maneuvers(r.flight, load_aircraft(aircraft))
        truth = r.truth["maneuvers"]

        def match(s, m):
            return s.axis == m["axis"] and abs(s.t_start - m["t_start"]) <= 1 and abs(s.t_end - m["t_end"]) <= 1

        out["found"] = sum(any(match(s, m) for s in segs) for m in truth)
        out["extra"] = sum(not any(match(s, m) for m in truth) for s in segs)
    return out


def estimates(seeds: int, fidelity: str = "nonlinear") -> None:
    """Equation-error estimates on the f4_doublets maneuvers, open loop and closed loop."""
    from fdtool.estimation import estimate
    from fdtool.report.truth import comparable_truth
    from fdtool.settings import EstimationSettings
    from fdtool.sim.sensors import SensorSpec

    ac = load_aircraft("f4").replace(sensors={})  # every sensor at the CG, as simulated below
    st = EstimationSettings(methods=("ee",))
    print(f"F-4, f4_doublets maneuvers, 82 s, {fidelity}, 5 % noise, {seeds} seeds; equation error on each "
          "maneuver + 3 s")
    print(f"{'autopilot':<10} {'RMS z':>6} {'in 95%':>7} {'n':>5}  {'|r| de-q de-a da-p dr-r dr-b':<30} worst mean z")
    for mode in ("off", "between", "on"):
        z: dict[str, list[float]] = {}
        cover, corr = [], []
        for seed in range(seeds):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                # sensors at the CG: the fit takes the data as logged (no compatibility stage to move vanes)
                r = simulate_flight(ac, F4_DOUBLETS, 82.0, dt=0.02, fidelity=fidelity, seed=seed, autopilot=mode,
                                    noise=SensorSpec(noise_level=0.05, lever_arms=False))
                segs = [(m["t_start"], min(m["t_end"] + 3.0, 82.0)) for m in r.truth["maneuvers"]]
                res = estimate(r.flight, ac, segs, st)
            f, t = r.flight, r.flight.time
            inside = np.zeros(t.size, dtype=bool)
            for a, b in segs:
                inside |= (t >= a) & (t <= b)
            corr.append([abs(np.corrcoef(f.values(u)[inside], f.values(x)[inside])[0, 1]) for u, x in PAIRS])
            for fit in res:
                true = comparable_truth(r.truth, fit.table.names, ac.chord_m)
                ci = fit.table.conf_int()
                for i, n in enumerate(fit.table.names):
                    if true.get(n) is None:
                        continue
                    z.setdefault(n, []).append((fit.table.values[i] - true[n]) / fit.table.stderr[i])
                    cover.append(ci[i, 0] <= true[n] <= ci[i, 1])
        allz = np.concatenate([np.asarray(v) for v in z.values()])
        worst = sorted(z, key=lambda n: -abs(np.mean(z[n])))[:3]
        c = np.mean(corr, axis=0)
        print(f"{mode:<10} {np.sqrt(np.mean(allz ** 2)):>6.2f} {np.mean(cover):>7.1%} {allz.size:>5}  "
              f"{' '.join(f'{x:.2f}' for x in c):<30} " + ", ".join(f"{n} {np.mean(z[n]):+.1f}" for n in worst))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", choices=("hold", "estimates"), default="hold")
    ap.add_argument("--aircraft", nargs="*", default=["f4", "aerosonde", "b747"])
    ap.add_argument("--fidelity", choices=("linear", "nonlinear"), default="linear")
    ap.add_argument("--duration", type=float, default=3600.0, help="flight length, s (hold)")
    ap.add_argument("--dt", type=float, default=0.1, help="log interval, s (hold; the dynamics run at >= 100 Hz)")
    ap.add_argument("--seeds", type=int, default=20, help="seeds (estimates)")
    ap.add_argument("--estimates-fidelity", dest="est_fidelity", choices=("linear", "nonlinear"), default="nonlinear",
                    help="dynamics of the estimates study (the linear model has no inertia coupling, which the "
                         "equation-error model of a turning open-loop flight does have)")
    a = ap.parse_args(argv)
    if a.study == "estimates":
        estimates(a.seeds, a.est_fidelity)
        return 0
    ok = True
    print(f"{a.duration:g} s flights, a maneuver every minute, 5 % noise, log every {a.dt:g} s")
    print(f"{'aircraft':<10} {'fidelity':<9} {'autopilot':<9} {'max dV/V0':>9} {'max dh m':>9} {'max phi':>8} "
          f"{'departed':>9} {'flown/found/extra':>18} {'sim s':>7}")
    for name in a.aircraft:
        for mode in ("auto", "off"):
            r = hold(name, a.fidelity, a.duration, a.dt, mode)
            dep = "-" if r["departure_s"] is None else f"{r['departure_s']:.0f} s"
            det = f"{r['flown']}/{r.get('found', '-')}/{r.get('extra', '-')}"
            print(f"{name:<10} {a.fidelity:<9} {r['mode']:<9} {r['dV']:>9.4f} {r['dh']:>9.1f} {r['phi']:>8.1f} "
                  f"{dep:>9} {det:>18} {r['sim_s']:>7.1f}")
            if mode == "auto":
                ok &= r["dV"] < 0.05 and r["dh"] < 300.0 and r["departure_s"] is None
    print("check (autopilot: within 5 % of trim airspeed and 300 m of altitude):", "pass" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
