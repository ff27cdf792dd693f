"""Change-detection study (issue 21): simulated F-4 flights with a failure at a random time.

Every flight has the same design: elevator, aileron and rudder inputs in turn, three
rounds over 74 s (5 % sensor noise; fdtool's linear simulator, the nonlinear 6-DOF one for
the payload drop, whose mass change only it flies).  A failure flight has
one failure at a time drawn uniformly in [24, 44] s (unknown to the analysis; after the
first round, so that every axis has a maneuver before the failure to compare with, and
before the last, so that it has one after):

* ``de_loss`` / ``da_loss`` / ``dr_loss``: effectiveness loss of 30-70 % (drawn) of the
  stabilator (both sides), the ailerons or the rudder;
* ``de_left_stuck``: the left stabilator stuck where it is at the failure, the sides
  logged separately (seed 000's failure);
* ``payload``: seed 001's payload drop: 10-20 % of the mass released (drawn), the moments
  of inertia falling with it and the CG moving 2-5 % of the chord forward.

Each flight goes through compatibility (``fdtool.kinematics.reconstruct``), maneuver
detection and :func:`fdtool.changes.analyse_changes` with default settings.  Counted:

* detected: a change whose alarm comes after the failure and no later than 3 s after the
  end of the first maneuver on the failed axis that starts after it;
* named: the first change after the failure names the failed surface (``mass`` for the
  payload);
* covered: the post-change control power (``Cm_de``, ``Cl_da``, ``Cn_dr``,
  ``Cm_de_right``; ``Cm_de`` for the payload) of the *after* equation-error model holds
  the truth in its 95 % interval;
* healthy flights of the same design: no change reported.

Usage::

    python benchmarks/changes.py                       # 50 seeds of every kind + 50 healthy
    python benchmarks/changes.py --seeds 10 --kinds de_loss healthy --json
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

INPUTS = ("de:doublet@3,width=1,amp=0.5;da:doublet@9,width=1.5,amp=2.5;dr:doublet@17,width=1.5,amp=2.5;"
          "de:3211@26,dt=0.5,amp=0.5;da:doublet@33,width=1.5,amp=2.5;dr:doublet@41,width=1.5,amp=2.5;"
          "de:doublet@50,width=0.7,amp=0.5;da:doublet@56,width=1.5,amp=2.5;dr:doublet@64,width=1.5,amp=2.5")
DURATION_S = 74.0
FAIL_WINDOW_S = (24.0, 44.0)
KINDS = ("de_loss", "da_loss", "dr_loss", "de_left_stuck", "payload")
#: simulator fidelity per kind: the linear model (same derivatives, five times faster) except
#: for the payload drop, whose mass and inertia change only the nonlinear simulator flies
FIDELITY = {"payload": "nonlinear"}
#: failed surface named, control power checked, the input channel of the failed axis
EXPECT = {"de_loss": ("de", "Cm_de", "de"), "da_loss": ("da", "Cl_da", "da"), "dr_loss": ("dr", "Cn_dr", "dr"),
          "de_left_stuck": ("de_left", "Cm_de_right", "de"), "payload": ("mass", "Cm_de", "de")}


def failure_of(kind: str, seed: int) -> list[Any]:
    """The failure of a study flight (drawn from ``seed``)."""
    from fdtool.sim.failures import PayloadDrop, SurfaceFailure

    rng = np.random.default_rng([seed, KINDS.index(kind)])
    t = float(rng.uniform(*FAIL_WINDOW_S))
    if kind.endswith("_loss"):
        return [SurfaceFailure(kind.split("_")[0], t, "loss", None, float(rng.uniform(0.3, 0.7)))]
    if kind == "de_left_stuck":
        return [SurfaceFailure("de_left", t, "stuck", None, 1.0)]
    if kind == "payload":
        frac = float(rng.uniform(0.10, 0.20))
        return [PayloadDrop(t, mass_fraction=frac, inertia_fraction=frac, dx_cg_chord=float(rng.uniform(0.02, 0.05)))]
    raise ValueError(kind)


def run_flight(kind: str, seed: int) -> dict[str, Any]:
    """Simulate and analyse one study flight; the counted outcomes as a dict."""
    from fdtool.changes import analyse_changes
    from fdtool.kinematics import reconstruct
    from fdtool.maneuvers import detect_maneuvers
    from fdtool.pipeline import compat_segments, merge_ranges
    from fdtool.settings import CompatSettings, Settings
    from fdtool.sim import simulate_flight

    ac = _f4()
    fails = [] if kind == "healthy" else failure_of(kind, seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = simulate_flight(ac, INPUTS, DURATION_S, dt=0.02, noise=0.05, seed=seed, failures=fails,
                              fidelity=FIDELITY.get(kind, "linear"))
        flight = sim.flight
        segs = [s for s in detect_maneuvers(flight, ac) if s.rating != "poor"]
        cs = CompatSettings()
        comp = reconstruct(flight, ac, cs, segments=merge_ranges(compat_segments(segs, cs.max_segments)))
        if comp.corrected is not None:
            flight = comp.corrected
        a = analyse_changes(flight, ac, segs, Settings())
    out: dict[str, Any] = {"kind": kind, "seed": seed, "n_changes": len(a.changes), "verdict": a.verdict,
                           "n_tests": a.n_tests}
    if kind == "healthy":
        out["ok"] = not a.changes
        return out
    f = sim.truth["failures"][0]
    t_fail = float(f["t_s"])
    surface, power, axis_ch = EXPECT[kind]
    later = [m for m in sim.truth["maneuvers"] if m["t_start"] >= t_fail and axis_ch in m["channels"]]
    deadline = (min(m["t_end"] for m in later) if later else DURATION_S) + 3.0
    after = [c for c in a.changes if c.t_alarm >= t_fail]
    first = after[0] if after else None
    out.update(t_fail=t_fail, deadline=deadline, t_alarm=first.t_alarm if first else None,
               t_est=first.time.t if first else None, surface=first.surface if first else None,
               false_before=any(c.t_alarm < t_fail for c in a.changes))
    out["detected"] = bool(first) and first.t_alarm <= deadline + 1e-9 and not out["false_before"]
    out["named"] = bool(first) and first.surface == surface
    truth = f["derivatives_post"].get(power) if kind != "payload" else f["derivatives_apparent_post"].get(power)
    out["truth"] = truth
    covered = None
    for r in a.after:
        if r.method == "ee" and power in r.table.names:
            i = list(r.table.names).index(power)
            lo, hi = r.table.conf_int()[i]
            out["after_value"], out["after_stderr"] = float(r.table.values[i]), float(r.table.stderr[i])
            covered = bool(lo <= truth <= hi)
    out["covered"] = covered
    return out


def _f4() -> Any:
    """``configs/f4.toml`` without its ``[sim.tail_model]``.

    The tail model (seed 000 Table 3) makes a stabilator effectiveness loss also take the
    tail's share of Cm_α and Cm_q: beyond about 50 % loss the F-4 is statically unstable,
    and without a pilot in the loop the simulated flight diverges.  The study's losses are
    plain effectiveness losses (every control derivative of the surface scaled).
    """
    import dataclasses
    from pathlib import Path

    from fdtool.aircraft import load_aircraft

    ac = load_aircraft(Path(__file__).resolve().parent.parent / "configs" / "f4.toml")
    extra = dict(ac.extra)
    extra["sim"] = {k: v for k, v in dict(extra.get("sim", {})).items() if k != "tail_model"}
    return dataclasses.replace(ac, extra=extra)


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Rates per kind."""
    out: dict[str, Any] = {}
    for kind in sorted({r["kind"] for r in rows}):
        rs = [r for r in rows if r["kind"] == kind]
        if kind == "healthy":
            out[kind] = {"n": len(rs), "no_change": sum(r["ok"] for r in rs) / len(rs)}
            continue
        cov = [r["covered"] for r in rs if r["covered"] is not None]
        out[kind] = {"n": len(rs), "detected": sum(r["detected"] for r in rs) / len(rs),
                     "named": sum(r["named"] for r in rs) / len(rs),
                     "covered": (sum(cov) / len(cov)) if cov else None, "n_covered_checked": len(cov),
                     "median_delay_s": float(np.median([r["t_alarm"] - r["t_fail"] for r in rs
                                                        if r["t_alarm"] is not None] or [math.nan]))}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--kinds", nargs="+", default=list(KINDS) + ["healthy"])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--rows", action="store_true", help="print every flight's outcome")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    rows = []
    # seeds outer, kinds inner: a run stopped early has every kind at the same number of seeds
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        for kind in args.kinds:
            r = run_flight(kind, seed)
            rows.append(r)
            if args.rows:
                print(json.dumps(r), file=sys.stderr, flush=True)
    summary = summarise(rows)
    summary["wall_s"] = time.perf_counter() - t0
    if args.json:
        print(json.dumps({"summary": summary, "rows": rows}, default=float))
    else:
        for k, v in summary.items():
            print(k, v)
    return 0


if __name__ == "__main__":
    sys.exit(main())
