"""Truth coverage on the bundled sample flights' input designs (issue 15 item 9).

Each bundled sample flight (``scripts/make_sample_data.py`` ``FLIGHTS``) is simulated again
with ``fdtool.sim.simulate_flight`` under the same settings (aircraft, inputs, duration,
rate, fidelity, noise, turbulence, failures) but another seed, and analysed as
``fdtool identify`` analyses it (mapping, resampling, maneuver detection, data
compatibility with its corrections applied, equation error and frequency domain; a flight
with its own analysis settings ``configs/<flight id>.toml`` is analysed with them).  Every
95 % interval is compared with the truth *as the fitted model sees it*
(:func:`fdtool.report.truth.comparable_truth`: α̇ folded into the derivatives of a model
without an α̇ term, the post-failure derivatives of a failure flight) and, where the
aircraft config has an ``[aero]`` value, with that prior.

Printed: per sample, model, method and parameter, the coverage of the truth, the mean and
sd of z = (estimate − truth)/σ, and the mean z against the prior; then the coverage per
sample and overall.  The target: at least 90 % of the 95 % intervals cover the truth.
Parameters the pipeline itself flags (``poorly determined``, ``collinear`` warnings) are
counted separately, as the end-to-end tests treat them.  Run::

    python benchmarks/coverage.py --seeds 20 --jobs 2           # all four samples, ~10 min on 2 cores
    python benchmarks/coverage.py --seeds 3 --sample f4_doublets
    python benchmarks/coverage.py --seeds 20 --json out.json    # the rows, for plots
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
import warnings
from pathlib import Path
from typing import Any, Sequence

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "scripts"))

#: first seed of the study (the samples themselves use seeds 1..4)
SEED0 = 1000

#: nondimensional derivatives compared with the truth (intercepts are not)
_NONDIM = re.compile(r"^(CX|CY|CZ|CL|CD|Cl|Cm|Cn)_(alpha|beta|p|q|r|de|da|dr|de_left|de_right|u|alphadot)$")


def designs() -> dict[str, tuple[str, dict[str, Any]]]:
    """The sample flights' simulation settings, by flight id (``scripts/make_sample_data.py``)."""
    from make_sample_data import FLIGHTS

    return {k: (v[0], dict(v[1])) for k, v in FLIGHTS.items()}


def _truth_for_models(truth: dict[str, Any]) -> dict[str, Any]:
    """A failure flight is analysed after its failure: its post-failure derivatives are the truth."""
    if not truth.get("failures"):
        return truth
    post = dict(truth)
    post["derivatives"] = dict(truth["failures"][-1]["derivatives_post"])
    post["failures"] = []
    post["dimensional"] = truth["failures"][-1].get("dimensional_post", truth.get("dimensional"))
    return post


def run_one(name: str, seed: int, overrides: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """Simulate sample ``name`` with ``seed``, analyse it, and compare every interval with the truth.

    Parameters
    ----------
    name : str
        Sample flight id (``f4_doublets``, ``f4_failure``, ``uav_multisine``, ``b747_lateral``).
    seed : int
        Simulation seed (turbulence and sensor noise).
    overrides : dict, optional
        Analysis-settings overrides (``{"estimation.smoothing": "sidpac"}``).

    Returns
    -------
    list of dict
        One row per fitted nondimensional derivative: ``sample seed model method parameter
        value stderr ci_low ci_high truth prior flagged`` (``truth``/``prior`` None when there is none).
    """
    from fdtool.aircraft import AircraftConfig
    from fdtool.estimation import estimate
    from fdtool.pipeline import check_compatibility, find_maneuvers, prepare_flight
    from fdtool.report.truth import comparable_truth
    from fdtool.settings import Settings
    from fdtool.sim.simulate import simulate_flight

    from make_sample_data import simulation_args

    cfg, inputs, duration, kw = simulation_args(name)
    kw["seed"] = int(seed)
    sim = simulate_flight(cfg, inputs, duration, **kw)
    ac = AircraftConfig.from_toml(cfg)
    own = REPO / "configs" / f"{name}.toml"
    settings_path = own if own.is_file() and _is_settings(own) else None
    st = Settings.from_toml(settings_path, dict(overrides or {}))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fl, _ = prepare_flight(sim.flight, ac, st, name)
        _, usable = find_maneuvers(fl, ac, st)
        if st.compat.enabled:
            _, fl = check_compatibility(fl, ac, usable, st)
        results = estimate(fl, ac, usable, st.estimation)
    notes = [str(w.message) for w in caught] + [w for r in results for w in r.warnings]
    flagged = {m for w in notes for m in re.findall(r"\b([A-Z][A-Za-z]*_[A-Za-z_]+)\b", w)
               if re.search(r"poorly determined|collinear|not determined|no content", w)}
    truth = _truth_for_models(sim.truth)
    rows = []
    for r in results:
        tab = r.table
        true = comparable_truth(truth, tab.names, ac.chord_m)
        ci = tab.conf_int()
        for p, v, s, (lo, hi) in zip(tab.names, tab.values, tab.stderr, ci):
            if not _NONDIM.match(p):
                continue
            rows.append({"sample": name, "seed": int(seed), "model": r.model, "method": r.method, "parameter": p,
                         "value": float(v), "stderr": float(s), "ci_low": float(lo), "ci_high": float(hi),
                         "truth": true.get(p), "prior": ac.aero.get(p), "flagged": p in flagged})
    return rows


def _is_settings(path: Path) -> bool:
    from fdtool.settings import Settings

    try:
        Settings.from_toml(path)
    except Exception:  # an aircraft config named like the flight
        return False
    return True


def _job(args: tuple[str, int, dict[str, Any]]) -> list[dict[str, Any]]:
    return run_one(*args)


def study(samples: Sequence[str], seeds: Sequence[int], overrides: dict[str, Any] | None = None,
          jobs: int = 1) -> list[dict[str, Any]]:
    """:func:`run_one` for every sample and seed (``jobs`` worker processes); all rows."""
    tasks = [(s, int(k), dict(overrides or {})) for s in samples for k in seeds]
    if jobs <= 1:
        return [row for t in tasks for row in _job(t)]
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(jobs, mp_context=mp.get_context("fork")) as ex:
        return [row for rows in ex.map(_job, tasks) for row in rows]


def summarise(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Coverage of the truth per (sample, model, method, parameter), per sample and overall.

    Returns
    -------
    dict
        ``parameters``: list of dicts (``n``, ``coverage``, ``z_mean``, ``z_sd``, ``z_prior_mean``,
        ``flagged`` count); ``samples``: per sample ``inside``, ``n``, ``coverage`` over the intervals
        with a truth and not flagged (and the same with the flagged ones, ``*_all``); ``overall``.
    """
    groups: dict[tuple[str, str, str, str], list[dict[str, Any]]] = {}
    for r in rows:
        if r["truth"] is None:
            continue
        groups.setdefault((r["sample"], r["model"], r["method"], r["parameter"]), []).append(r)
    params = []
    for key, rs in sorted(groups.items()):
        z = np.array([(r["value"] - r["truth"]) / r["stderr"] for r in rs])
        inside = np.array([r["ci_low"] <= r["truth"] <= r["ci_high"] for r in rs])
        zp = [(r["value"] - r["prior"]) / r["stderr"] for r in rs if r["prior"] is not None]
        params.append({"sample": key[0], "model": key[1], "method": key[2], "parameter": key[3], "n": len(rs),
                       "truth": float(np.mean([r["truth"] for r in rs])),
                       "coverage": float(inside.mean()), "z_mean": float(z.mean()),
                       "z_sd": float(z.std(ddof=1)) if z.size > 1 else float("nan"),
                       "z_prior_mean": float(np.mean(zp)) if zp else None,
                       "flagged": int(sum(r["flagged"] for r in rs))})
    per: dict[str, dict[str, int]] = {}
    for r in rows:
        if r["truth"] is None:
            continue
        d = per.setdefault(r["sample"], {"inside": 0, "n": 0, "inside_all": 0, "n_all": 0})
        ok = r["ci_low"] <= r["truth"] <= r["ci_high"]
        d["inside_all"] += ok
        d["n_all"] += 1
        if not r["flagged"]:
            d["inside"] += ok
            d["n"] += 1
    for d in per.values():
        d["coverage"] = d["inside"] / d["n"] if d["n"] else float("nan")
        d["coverage_all"] = d["inside_all"] / d["n_all"] if d["n_all"] else float("nan")
    tot = {k: sum(d[k] for d in per.values()) for k in ("inside", "n", "inside_all", "n_all")}
    tot["coverage"] = tot["inside"] / tot["n"] if tot["n"] else float("nan")
    tot["coverage_all"] = tot["inside_all"] / tot["n_all"] if tot["n_all"] else float("nan")
    return {"parameters": params, "samples": per, "overall": tot}


def _print(summary: dict[str, Any]) -> None:
    print(f"{'sample':14s} {'model':5s} {'meth':4s} {'parameter':12s} {'truth':>9s} {'n':>3s} {'cover':>6s} "
          f"{'z mean':>7s} {'z sd':>5s} {'z prior':>7s} {'flag':>4s}")
    for p in summary["parameters"]:
        zp = "" if p["z_prior_mean"] is None else f"{p['z_prior_mean']:7.2f}"
        print(f"{p['sample']:14s} {p['model']:5s} {p['method']:4s} {p['parameter']:12s} {p['truth']:9.4f} "
              f"{p['n']:3d} {100 * p['coverage']:5.0f}% {p['z_mean']:7.2f} {p['z_sd']:5.2f} {zp:>7s} "
              f"{p['flagged']:4d}")
    print()
    for s, d in summary["samples"].items():
        print(f"{s:14s} inside {d['inside']}/{d['n']} = {100 * d['coverage']:.1f} %   "
              f"(flagged included: {d['inside_all']}/{d['n_all']} = {100 * d['coverage_all']:.1f} %)")
    o = summary["overall"]
    print(f"{'all':14s} inside {o['inside']}/{o['n']} = {100 * o['coverage']:.1f} %   "
          f"(flagged included: {o['inside_all']}/{o['n_all']} = {100 * o['coverage_all']:.1f} %)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="seeds per sample (from --seed0)")
    ap.add_argument("--seed0", type=int, default=SEED0)
    ap.add_argument("--sample", action="append", help="sample flight id (default: all bundled samples)")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="analysis-settings override (JSON value), e.g. estimation.smoothing='\"sidpac\"'")
    ap.add_argument("--json", type=Path, help="write the rows and the summary to this file")
    a = ap.parse_args(argv)
    samples = a.sample or list(designs())
    overrides = {}
    for s in a.set:
        k, _, v = s.partition("=")
        try:
            overrides[k] = json.loads(v)
        except ValueError:
            overrides[k] = v
    t0 = time.perf_counter()
    rows = study(samples, range(a.seed0, a.seed0 + a.seeds), overrides, a.jobs)
    summary = summarise(rows)
    _print(summary)
    print(f"\n{len(samples)} sample(s) x {a.seeds} seeds in {time.perf_counter() - t0:.0f} s")
    if a.json:
        a.json.write_text(json.dumps({"rows": rows, "summary": summary}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
