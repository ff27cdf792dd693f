#!/usr/bin/env python
"""Edge error of every smoother + differentiator pair: ṗ, q̇, ṙ at the ends and in the middle of segments.

Two kinds of data:

* **simulated flights with known truth**: the input designs of the bundled sample flights
  (``scripts/make_sample_data.py``: F-4 doublets, Aerosonde multisine in turbulence,
  B-747 lateral), re-flown with other seeds; the simulator gives the exact ṗ, q̇, ṙ.
  The segments are the ones the estimator fits (detected maneuvers with their free
  response, :func:`fdtool.estimation.api.estimation_ranges`), each smoothed and
  differentiated on its own.  The error is the RMS over the first and last 0.5 s of
  every segment ("edge") and over the rest ("mid"), divided by the RMS of the true
  derivative over the flight, averaged over p, q, r (the excited ones) and seeds.
  "glitch ×10", "×50" and "×100" repeat the edge error with ATTAS-like glitches put on
  the rates: the first three and last two samples of each segment moved by (1, −0.85, 0.45)
  and (−0.9, 0.85) times 10, 50 or 100 times the rate's noise σ (the ATTAS glitches are
  ~0.5 °/s on rates whose noise is ~0.003 °/s: over 100 σ).
* **the ATTAS records** ``fAttasAil1``, ``fAttasElv1``, ``fAttasRud1`` (real flight,
  ../shared/flight-data): RMS difference from the logged ṗ, q̇, ṙ (rad/s²) over the first
  and the last 0.5 s and the middle, worst channel, and q̇ at the Ail1 start (logged 0.020).

    python benchmarks/differentiation.py                 # 3 seeds per design
    python benchmarks/differentiation.py --seeds 1 --flights b747_lateral --json
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path
from typing import Callable

import numpy as np

from fdtool.aircraft import load_aircraft
from fdtool.dsp.differentiate import smooth_differentiate
from fdtool.estimation.api import estimation_ranges
from fdtool.maneuvers import detect_maneuvers
from fdtool.sim.simulate import simulate_flight

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "scripts"))
from make_sample_data import FLIGHTS  # noqa: E402  (the sample flights' input designs)

#: (label, smoothing, differentiation, Fourier end rule)
METHODS: tuple[tuple[str, str, str, str], ...] = (
    ("fourier (default)", "fourier", "fourier", "robust"),
    ("fourier, raw ends (before)", "fourier", "fourier", "raw"),
    ("sidpac + fourier", "sidpac", "fourier", "robust"),
    ("spencer + central17 (ATTAS)", "spencer", "central17", "robust"),
    ("spencer + central5", "spencer", "central5", "robust"),
    ("savgol derivative", "none", "savgol", "robust"),
    ("fourier + central17", "fourier", "central17", "robust"),
    ("central5, unsmoothed", "none", "central5", "robust"),
)
DESIGNS = ("f4_doublets", "uav_multisine", "b747_lateral")
EDGE_S = 0.5
GLITCH = (np.array([1.0, -0.85, 0.45]), np.array([-0.9, 0.85]))
GLITCH_SIZES = (10.0, 50.0, 100.0)


def _differentiator(smoothing: str, differentiation: str, ends: str) -> Callable[[np.ndarray, float], np.ndarray]:
    return lambda X, dt: smooth_differentiate(X, dt, smoothing, differentiation, ends=ends)[1]


def simulated_segments(design: str, seed: int) -> list[tuple[float, float, np.ndarray, np.ndarray, np.ndarray]]:
    """(dt, scale, rates, true derivatives, noise σ) per fitted segment of one re-flown sample design."""
    kw = dict(FLIGHTS[design][1])
    ac = REPO / "configs" / f"{kw.pop('aircraft')}.toml"
    inputs, duration = kw.pop("inputs"), kw.pop("duration_s")
    kw["seed"] = seed
    res = simulate_flight(ac, inputs, duration, **kw)
    fl, tf = res.flight, res.true_flight
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        windows = estimation_ranges(fl, detect_maneuvers(fl, load_aircraft(ac)))
    names = ("p", "q", "r")
    scale = np.array([np.sqrt(np.mean(tf.values(k + "dot") ** 2)) for k in names])
    sigma = np.array([float(res.truth["instrument_errors"]["noise_sigma"].get(k, 0.0)) for k in names])
    dt = float(kw.get("dt", 0.02))
    return [(dt, scale, fl.slice(lo, hi).matrix(list(names)), tf.slice(lo, hi).matrix([k + "dot" for k in names]),
             sigma) for lo, hi in windows]


def _rms(a: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(a**2, axis=0))


def simulated_errors(designs: tuple[str, ...], seeds: int) -> dict[str, dict[str, dict[str, float]]]:
    """``{design: {method: {"edge", "mid", "glitch10", "glitch50", "glitch100"}}}``, relative errors (module notes)."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    for design in designs:
        keys = ["edge", "mid"] + [f"glitch{g:.0f}" for g in GLITCH_SIZES]
        acc: dict[str, dict[str, list[float]]] = {m[0]: {k: [] for k in keys} for m in METHODS}
        for seed in range(100, 100 + seeds):
            segs = simulated_segments(design, seed)
            scale = segs[0][1]
            used = scale > 0
            for label, sm, df, ends in METHODS:
                f = _differentiator(sm, df, ends)
                parts: dict[str, list[np.ndarray]] = {k: [] for k in keys}
                for dt, _, W, Wd, sigma in segs:
                    ne = int(round(EDGE_S / dt))
                    edge = np.r_[np.arange(ne), np.arange(W.shape[0] - ne, W.shape[0])]
                    err = f(W, dt) - Wd
                    parts["edge"].append(err[edge])
                    parts["mid"].append(err[ne:-ne])
                    for size in GLITCH_SIZES:
                        Wg = W.copy()
                        Wg[:3] += size * GLITCH[0][:, None] * sigma
                        Wg[-2:] += size * GLITCH[1][:, None] * sigma
                        parts[f"glitch{size:.0f}"].append((f(Wg, dt) - Wd)[edge])
                for key, part in parts.items():
                    rel = _rms(np.vstack(part))[used] / scale[used]
                    acc[label][key].append(float(np.mean(rel)))
        out[design] = {k: {q: float(np.mean(v)) for q, v in d.items()} for k, d in acc.items()}
    return out


def attas_errors(data_dir: Path) -> dict[str, dict[str, float]] | None:
    """``{method: {"start", "end", "mid", "q0"}}`` on the ATTAS records (rad/s²), or None without the data."""
    from scipy.io import loadmat

    files = [data_dir / "jategaonkar" / f"{n}.mat" for n in ("fAttasAil1", "fAttasElv1", "fAttasRud1")]
    if not all(f.is_file() for f in files):
        return None
    recs = []
    for f in files:
        d = loadmat(f)[f.stem]
        recs.append((np.radians(d[:, 6:9]), np.radians(d[:, 16:19])))
    dt, ne = 0.04, int(round(EDGE_S / 0.04))
    out = {}
    for label, sm, df, ends in METHODS:
        fn = _differentiator(sm, df, ends)
        st, en, mi = [], [], []
        q0 = 0.0
        for i, (W, Wd) in enumerate(recs):
            err = fn(W, dt) - Wd
            st.append(_rms(err[:ne]))
            en.append(_rms(err[-ne:]))
            mi.append(_rms(err[ne:-ne]))
            if i == 0:
                q0 = float(fn(W, dt)[0, 1])
        out[label] = {"start": float(np.max(st)), "end": float(np.max(en)), "mid": float(np.max(mi)), "q0": q0}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3, help="re-flown seeds per design (100, 101, ...)")
    ap.add_argument("--flights", nargs="*", default=list(DESIGNS), choices=list(FLIGHTS), help="sample designs")
    ap.add_argument("--data", type=Path, default=REPO.parent / "shared" / "flight-data", help="real flight data")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args(argv)
    sim = simulated_errors(tuple(a.flights), a.seeds)
    attas = attas_errors(a.data)
    if a.json:
        print(json.dumps({"simulated": sim, "attas": attas, "seeds": a.seeds}, indent=1))
        return 0
    print(f"Simulated flights ({a.seeds} seeds each): RMS error / RMS of the true derivative, "
          f"first and last {EDGE_S} s (edge), the rest (mid), edge with end glitches of 10, 50, 100 σ\n")
    print("| method | " + " | ".join(f"{d} edge / mid / glitch ×10 / ×50 / ×100" for d in a.flights) + " |")
    print("|---|" + "---|" * len(a.flights))
    for label, *_ in METHODS:
        cells = [" / ".join(f"{sim[d][label][k]:.3f}" for k in ("edge", "mid", "glitch10", "glitch50", "glitch100"))
                 for d in a.flights]
        print(f"| {label} | " + " | ".join(cells) + " |")
    if attas is None:
        print(f"\nATTAS records not found under {a.data}")
        return 0
    print("\nATTAS Ail1, Elv1, Rud1 against the logged ṗ q̇ ṙ: worst channel RMS, rad/s² "
          "(first / last 0.5 s, middle), and q̇ at the Ail1 start (logged 0.020)\n")
    print("| method | start | end | mid | Ail1 q̇(0) |")
    print("|---|---|---|---|---|")
    for label, *_ in METHODS:
        r = attas[label]
        print(f"| {label} | {r['start']:.3f} | {r['end']:.3f} | {r['mid']:.3f} | {r['q0']:+.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
