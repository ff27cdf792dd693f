"""Batch throughput: speed-up of ``--jobs 2`` over ``--jobs 1``, and the Dask backend's overhead.

    python benchmarks/batch.py [--flights 12] [--duration 30]

Simulates the flights once (F-4, linear model, elevator/aileron/rudder doublets,
3 % noise, different seeds), then times ``run_batch`` on them with the local
executor at 1 and 2 jobs and, when ``distributed`` is installed, with a local
Dask cluster of 2 workers.  Every run starts from an empty results folder and
uses the default analysis (compat, both methods, figures, report).  Prints the
wall times and the ratios measured in this one run.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from fdtool.io import write
from fdtool.batch import run_batch
from fdtool.settings import Settings
from fdtool.sim.simulate import simulate_flight

CFG = Path(__file__).resolve().parents[1] / "configs" / "f4.toml"
SPEC = "de:doublet@3,width=1,amp=2;de:3211@9,dt=0.5,amp=1.5;da:doublet@17,width=1,amp=3;dr:doublet@23,width=1,amp=3"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=12)
    ap.add_argument("--duration", type=float, default=30.0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="fdtool-bench-batch-") as tmp:
        root = Path(tmp)
        logs = []
        for i in range(args.flights):
            r = simulate_flight(CFG, SPEC, args.duration, dt=0.02, fidelity="linear", noise=0.03, seed=i,
                                flight_id=f"b{i:02d}")
            logs.append(write(r.flight, root / f"b{i:02d}.mcap"))
        settings = Settings()
        times: dict[str, float] = {}
        runs = [("local, --jobs 1", "local", 1), ("local, --jobs 2", "local", 2)]
        try:
            import distributed  # noqa: F401

            runs.append(("dask local cluster, 2 workers", "dask", 2))
        except ImportError:
            print("distributed not installed: no Dask timing (pip install 'fdtool[dask]')")
        for label, ex, jobs in runs:
            out = root / f"out_{ex}_{jobs}"
            t0 = time.perf_counter()
            res = run_batch(logs, CFG, settings, out, jobs=jobs, executor=ex)
            times[label] = time.perf_counter() - t0
            assert res.n_ok == len(logs), [o.error for o in res.outcomes if o.status == "failed"]
            print(f"{label:<32} {times[label]:8.2f} s  ({times[label] / len(logs):.2f} s per flight)")
        t1, t2 = times["local, --jobs 1"], times["local, --jobs 2"]
        print(f"speed-up --jobs 2 over --jobs 1: {t1 / t2:.2f}x (target >= 1.7x on 2 cores)")
        if "dask local cluster, 2 workers" in times:
            td = times["dask local cluster, 2 workers"]
            print(f"Dask overhead against the local pool (2 workers): {td - t2:+.2f} s ({td / t2 - 1:+.1%}), "
                  f"cluster start-up included")


if __name__ == "__main__":
    main()
