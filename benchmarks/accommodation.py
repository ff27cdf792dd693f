"""Coverage of the accommodation commands' propagated intervals over simulated failure flights.

Each run simulates the B-747 rudder-jam flight of ``configs/b747_failure.toml`` (seed 003's linear
lateral model; the rudder jams at -1 deg at 10 s; aileron and differential-stabilizer inputs
after it; 3 % noise) with its own seed, identifies it with those settings (``fdtool.pipeline
.process_flight``, nothing written but the log), and runs ``fdtool.accommodation.accommodate``
on the identified derivatives (slow effector dstab, linearised propagation, ``--samples`` draws
as the check).  The same analysis on the true model gives the truth.

Per output (the mixer's and the regulator's dstab command and steady states) and estimation
method: the mean and scatter of z = (identified − true) / σ over the runs (honest intervals:
mean ≈ 0, sd ≈ 1), the coverage of the 95 % intervals (target 90–98 %), and the mean ratio of
the sampled to the linearised σ.  Run::

    python benchmarks/accommodation.py --runs 50
    python benchmarks/accommodation.py --runs 10 --samples 0   # quick look
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from fdtool.accommodation import accommodate  # noqa: E402
from fdtool.io import write  # noqa: E402
from fdtool.pipeline import process_flight  # noqa: E402
from fdtool.settings import Settings  # noqa: E402
from fdtool.sim import simulate_flight  # noqa: E402

INPUT = ("da:pulse@10,width=50,amp=-6.4;dstab:3211@13,dt=1.5,amp=2;da:3211@24,dt=1.5,amp=2;"
         "dstab:doublet@37,width=2,amp=2;da:doublet@45,width=2,amp=2")
FAILURE = "dr:stuck=-1deg"
OUTPUTS = ("mixer dstab", "mixer v", "mixer phi", "pi dstab", "pi v", "pi phi")


def one_run(seed: int, samples: int, folder: Path) -> dict[str, dict[str, tuple[float, float, float]]]:
    """{method: {output: (identified − true, σ, sampled σ)}} of one simulated flight."""
    sim = simulate_flight("b747", INPUT, 60.0, dt=0.05, fidelity="linear", noise=0.03, seed=seed,
                          failures="dr:stuck@10,pos=-1", flight_id=f"b747_failure_{seed}")
    log = write(sim.flight, folder / f"b747_failure_{seed}.csv", overwrite=True)
    settings = Settings.from_toml(REPO / "configs" / "b747_failure.toml")
    ac = REPO / "configs" / "b747.toml"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        outcome = process_flight(log, ac, settings)
    if not outcome.ok:
        raise RuntimeError(f"seed {seed}: {outcome.error}")
    true = accommodate(ac, FAILURE, slow="dstab", samples=0)
    out: dict[str, dict[str, tuple[float, float, float]]] = {}
    for est in ("ee", "fd"):
        r = accommodate(outcome, FAILURE, slow="dstab", aircraft=ac, estimates=est, samples=samples, seed=seed)
        row = {}
        for m in ("mixer", "pi"):
            a, b = r.methods[m], true.methods[m]
            for q, t in zip(a.commands + a.trim, b.commands + b.trim):
                key = f"{m} {q.name}"
                if key in OUTPUTS:
                    row[key] = (q.value - t.value, q.stderr, q.sample_std)
        out[est] = row
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--samples", type=int, default=200, help="draws of the sampling check per run")
    ap.add_argument("--first-seed", type=int, default=100)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    runs = []
    with tempfile.TemporaryDirectory() as d:
        for k in range(args.runs):
            runs.append(one_run(args.first_seed + k, args.samples, Path(d)))
            print(f"run {k + 1}/{args.runs} done ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    print(f"{args.runs} flights, seeds {args.first_seed}..{args.first_seed + args.runs - 1}, "
          f"{args.samples} draws each, {time.perf_counter() - t0:.0f} s")
    print("| method | output | mean z | sd z | 95 % coverage | sampled σ / linearised σ |")
    print("|---|---|---:|---:|---:|---:|")
    for est in ("ee", "fd"):
        for key in OUTPUTS:
            e = np.array([r[est][key] for r in runs])
            z = e[:, 0] / e[:, 1]
            cover = np.mean(np.abs(z) <= 1.959964)
            ratio = np.nanmean(e[:, 2] / e[:, 1]) if args.samples else float("nan")
            sd = z.std(ddof=1) if z.size > 1 else float("nan")
            print(f"| {est} | {key} | {z.mean():+.2f} | {sd:.2f} | {100 * cover:.0f} % | {ratio:.3f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
