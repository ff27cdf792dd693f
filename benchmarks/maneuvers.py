"""Maneuver-scan benchmark: how fast ``detect_maneuvers`` goes through a long flight.

Builds a flight (default one hour at 100 Hz) with a maneuver every minute,
alternating elevator doublets / 3-2-1-1s / multisines and aileron / rudder
inputs, through a linear short-period (F-4) and lateral-directional (B-747)
model with white sensor noise, then times in one run (best of ``--repeat``):

* the window scan of both axes (``fdtool.maneuvers.detect.scan_axis``);
* the whole ``detect_maneuvers`` (scan, merging, recognition, rating, predicted σ);

and prints samples per second (time steps of the flight per second of CPU, on
one thread: BLAS threading is switched off) and how many of the maneuvers were
found.  Target: at least one million samples per second per core.  Usage::

    python benchmarks/maneuvers.py                     # 3600 s at 100 Hz
    python benchmarks/maneuvers.py --duration-s 600 --json
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")  # one core: the target is per core

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy import signal  # noqa: E402

DEG = math.pi / 180.0
KINDS = ("de:doublet@{t},width=1,amp=2", "da:doublet@{t},width=1.5,amp=8", "de:3211@{t},dt=0.5,amp=2",
         "dr:3211@{t},dt=0.7,amp=3", "de:multisine@{t},T=12,fmax=2,amp=1.5", "da,dr:multisine@{t},T=15,fmax=2,amp=8/3")


def build_flight(duration_s: float, rate_hz: float, seed: int = 0, every_s: float = 60.0):
    """A long flight with one maneuver every ``every_s``; returns (FlightData, truth maneuvers)."""
    from fdtool.flight import Channel, FlightData
    from fdtool.sim.inputs import build_inputs, events_to_maneuvers, parse_input_spec

    rng = np.random.default_rng(seed)
    n = int(round(duration_s * rate_hz))
    t = np.arange(n) / rate_hz
    count = int((duration_s - 40) // every_s) + 1
    spec = ";".join(KINDS[k % len(KINDS)].format(t=20 + every_s * k) for k in range(count))
    events = parse_input_spec(spec)
    u = build_inputs(events, t)
    de, da, dr = (np.asarray(u.get(c, np.zeros(n))) for c in ("de", "da", "dr"))
    A_lon = np.array([[-0.534, 0.99], [-7.74, -0.7173]])
    B_lon = np.array([[-0.056], [-11.3853]])
    lon = signal.lsim((A_lon, B_lon, np.eye(2), np.zeros((2, 1))), de, t)[2]
    A_lat = np.array([[-0.104, 8.94, -205.0, 9.79], [-0.0144, -0.804, 0.317, 0.0],
                      [0.00450, -0.0531, -0.193, 0.0], [0.0, 1.0, 0.0437, 0.0]])
    B_lat = np.array([[0.0, 2.91], [0.210, 0.211], [0.0199, -0.610], [0.0, 0.0]])
    lat = signal.lsim((A_lat, B_lat, np.eye(4), np.zeros((4, 2))), np.column_stack([da, dr]), t)[2]
    sig = {"alpha": 0.046 + lon[:, 0], "q": lon[:, 1], "az": -9.81 + 267 * (-0.534 * lon[:, 0] - 0.056 * de),
           "beta": lat[:, 0] / 205.0, "p": lat[:, 1], "r": lat[:, 2], "phi": lat[:, 3],
           "ay": -0.104 * lat[:, 0] + 2.91 * dr, "de": -DEG + de, "da": da, "dr": dr, "V": np.full(n, 267.0)}
    noise = {"alpha": 0.05 * DEG, "q": 0.1 * DEG, "az": 0.05, "beta": 0.05 * DEG, "p": 0.1 * DEG, "r": 0.05 * DEG,
             "phi": 0.05 * DEG, "ay": 0.05, "de": 0.01 * DEG, "da": 0.01 * DEG, "dr": 0.01 * DEG}
    chans = [Channel(k, t, v + noise.get(k, 0.0) * rng.standard_normal(n)) for k, v in sig.items()]
    return FlightData(chans, {"flight_id": "bench"}), events_to_maneuvers(events)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration-s", type=float, default=3600.0)
    ap.add_argument("--rate-hz", type=float, default=100.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--every-s", type=float, default=60.0, help="one maneuver every this many seconds")
    ap.add_argument("--json", action="store_true", help="print one JSON document")
    a = ap.parse_args()

    from fdtool.aircraft import AircraftConfig
    from fdtool.maneuvers import detect_maneuvers
    from fdtool.maneuvers.detect import AXIS_SPECS, FlightView, scan_axis
    from fdtool.settings import ManeuverSettings

    flight, truth = build_flight(a.duration_s, a.rate_hz, every_s=a.every_s)
    ac = AircraftConfig(name="bench", wing_area_m2=49.24, span_m=11.8, chord_m=4.88, mass_kg=17690.0,
                        Ixx_kgm2=33895.0, Iyy_kgm2=165681.0, Izz_kgm2=189543.0, Ixz_kgm2=2983.0,
                        flight_condition={"V_mps": 267.0, "rho_kgm3": 0.38})
    n = flight.time.size
    s = ManeuverSettings()

    def best(fn):
        times = []
        out = None
        for _ in range(max(1, a.repeat)):
            t0 = time.process_time()
            out = fn()
            times.append(time.process_time() - t0)
        return min(times), out

    def scan():
        view = FlightView(flight, s.band_hz)
        return [scan_axis(view, spec, s) for spec in AXIS_SPECS]

    t_scan, _ = best(scan)
    t_all, segs = best(lambda: detect_maneuvers(flight, ac, s))
    found = sum(1 for m in truth if any(g.axis == m["axis"] and abs(g.t_start - m["t_start"]) <= 1
                                        and abs(g.t_end - m["t_end"]) <= 1 for g in segs))
    res = {
        "duration_s": a.duration_s, "rate_hz": a.rate_hz, "samples": n, "channels": len(flight),
        "scan_s": t_scan, "detect_s": t_all,
        "scan_samples_per_s": n / t_scan, "detect_samples_per_s": n / t_all,
        "maneuvers": len(truth), "found": found, "segments": len(segs),
        "target_samples_per_s": 1e6, "meets_target": n / t_all >= 1e6,
    }
    if a.json:
        print(json.dumps(res, indent=2))
        return
    print(f"flight: {a.duration_s:g} s at {a.rate_hz:g} Hz = {n} samples x {len(flight)} channels, "
          f"{len(truth)} maneuvers")
    print(f"window scan (both axes): {t_scan:.3f} s CPU -> {n / t_scan / 1e6:.2f} M samples/s")
    print(f"detect_maneuvers (all):  {t_all:.3f} s CPU -> {n / t_all / 1e6:.2f} M samples/s "
          f"(target 1.00; {'met' if res['meets_target'] else 'NOT met'})")
    print(f"found {found}/{len(truth)} maneuvers (boundaries within 1 s), {len(segs)} segments")


if __name__ == "__main__":
    main()
