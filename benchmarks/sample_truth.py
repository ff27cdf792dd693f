"""Truth coverage of the bundled sample flights (``sample_data/``), as the pipeline tests judge it.

Each sample flight goes through ``fdtool identify`` with the default settings (a failure
flight with its own analysis settings ``configs/<flight id>.toml`` against the post-failure
truth, as ``tests/pipeline/test_end_to_end.py`` does).  For every nondimensional derivative
the truth file holds and the pipeline did not call poorly determined (nor list as a known
disagreement), the script counts whether the 95 % interval covers the truth and whether the
estimate is within 4 standard errors of it (the test's criterion), and prints the RMS
z-score.  Usage::

    python benchmarks/sample_truth.py                 # sample_data/ of this checkout
    python benchmarks/sample_truth.py --samples DIR   # another folder of sample flights
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import tests.pipeline.conftest as sample_conf  # noqa: E402
from fdtool.report.truth import comparable_truth  # noqa: E402
from tests.pipeline.test_end_to_end import (  # noqa: E402
    _NONDIM, KNOWN, _chord, _poorly_determined, _truth_after_failure,
)


def coverage(results: Path, truth: dict, fid: str) -> dict:
    """Counts for one identified flight: checked, inside the 95 % interval, within 4σ, RMS z."""
    tab = pd.read_csv(results / "derivatives.csv")
    chord = None if truth.get("failures") else _chord(fid)
    if truth.get("failures"):
        truth = _truth_after_failure(truth)
    true = comparable_truth(truth, tab["parameter"], chord)
    poor, known = _poorly_determined(results), KNOWN.get(fid, {})
    z, inside = [], 0
    for rec in tab.to_dict(orient="records"):
        p = rec["parameter"]
        if not _NONDIM.match(p) or true.get(p) is None or p in poor or p in known:
            continue
        t = float(true[p])
        inside += rec["ci_low"] <= t <= rec["ci_high"]
        z.append((rec["value"] - t) / rec["stderr"])
    za = np.abs(np.array(z))
    return {"checked": len(z), "inside_95": int(inside), "within_4sigma": int(np.sum(za <= 4)),
            "rms_z": float(np.sqrt(np.mean(za**2))) if z else float("nan"),
            "max_abs_z": float(za.max()) if z else float("nan")}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=Path, default=sample_conf.SAMPLES, help="folder of sample flights")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args(argv)
    sample_conf.SAMPLES = a.samples
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for log, cfg, truth in sample_conf.sample_flights():
            fid = log.name.split(".")[0]
            args = ["identify", str(log), "--aircraft", str(cfg), "--out", str(Path(tmp) / "r"), "-q"]
            st = sample_conf.analysis_settings(log)
            if truth.get("failures") and st is not None:
                args += ["--settings", str(st)]
            with contextlib.redirect_stdout(io.StringIO()):  # the CLI's per-flight summary
                code = sample_conf._identify(args)
            out[fid] = {"exit": code, **coverage(Path(tmp) / "r" / fid, truth, fid)}
    if a.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"{'flight':<16} {'checked':>7} {'in 95%':>7} {'<=4 sig':>7} {'RMS z':>6} {'max|z|':>7}")
    tot = np.zeros(3, dtype=int)
    for fid, r in out.items():
        tot += [r["checked"], r["inside_95"], r["within_4sigma"]]
        print(f"{fid:<16} {r['checked']:>7} {r['inside_95']:>7} {r['within_4sigma']:>7} {r['rms_z']:>6.2f} "
              f"{r['max_abs_z']:>7.2f}")
    print(f"{'total':<16} {tot[0]:>7} {tot[1]:>7} {tot[2]:>7}   ({tot[1] / max(tot[0], 1):.0%} covered)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
