"""Fuzz benchmark: mutated files through every reader, with bounded time and memory.

Writes the fuzzer's seed files (small valid CSV, Parquet, MCAP JSON and ROS 2
CDR with zstd / lz4 / no compression, an MCAP without summary, ULog, DataFlash
and a folder of topic CSVs; ``tests/io/fuzzing.py``) into a temporary folder,
runs ``--cases`` seeded mutations of them through ``fdtool.read`` in ``--jobs``
worker processes (each read limited to 10 s and 1 GiB above the worker's own
size) and prints per seed: cases, FdtoolErrors, valid reads, failures (with the
case to replay), the slowest read and the largest peak RSS.  The exit status is
1 when any case failed.  Usage::

    python benchmarks/fuzz_readers.py                        # 20,000 cases, seed 1, 2 jobs
    python benchmarks/fuzz_readers.py --cases 2000 --seed 7 --jobs 1
    python benchmarks/fuzz_readers.py --replay dataflash:13444677   # one case, in this process
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from tests.io import fuzzing  # noqa: E402  (the repository root is on the path from here on)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=20_000, help="number of mutated files (default 20000)")
    ap.add_argument("--seed", type=int, default=1, help="run seed: the same seed gives the same cases")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes")
    ap.add_argument("--seeds", default=",".join(fuzzing.SEEDS), help="comma-separated seed files to mutate")
    ap.add_argument("--replay", help="re-run one case 'seed:case_seed' in this process and print its outcome")
    ap.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="fdtool-fuzz-seeds-") as tmp:
        seed_dir = Path(tmp) / "seeds"
        fuzzing.make_seeds(seed_dir)
        if args.replay:
            path, res = fuzzing.replay(seed_dir, args.replay, Path(tmp))
            print(f"{args.replay}: {path.name}: {json.dumps(res)}")
            return 0 if res["outcome"] != "failure" else 1
        names = [s for s in args.seeds.split(",") if s]
        unknown = sorted(set(names) - set(fuzzing.SEEDS))
        if unknown:
            ap.error(f"unknown seed(s) {', '.join(unknown)} (known: {', '.join(fuzzing.SEEDS)})")
        cases = fuzzing.plan(names, args.cases, args.seed)
        t = time.perf_counter()
        results = fuzzing.run_cases(seed_dir, cases, jobs=args.jobs)
        wall = time.perf_counter() - t
    summary = fuzzing.summarise(results)
    n_fail = sum(len(s.failures) for s in summary.values())
    if args.json:
        print(json.dumps({"cases": len(results), "seed": args.seed, "jobs": args.jobs, "wall_s": round(wall, 1),
                          "per_seed": {k: {"cases": s.cases, "errors": s.errors, "valid": s.valid,
                                           "failures": [f.replay for f in s.failures],
                                           "unclear": [u.replay for u in s.unclear],
                                           "max_read_s": round(s.max_seconds, 3), "max_rss_mb": s.max_rss >> 20}
                                       for k, s in summary.items()}}))
        return 1 if n_fail else 0
    print(f"{len(results)} cases, seed {args.seed}, {args.jobs} job(s), {wall:.1f} s wall")
    print(f"{'seed':<17}{'cases':>7}{'FdtoolError':>13}{'valid':>7}{'failures':>10}{'unclear':>9}"
          f"{'max read s':>12}{'max RSS MB':>12}")
    for name, s in summary.items():
        print(f"{name:<17}{s.cases:>7}{s.errors:>13}{s.valid:>7}{len(s.failures):>10}{len(s.unclear):>9}"
              f"{s.max_seconds:>12.3f}{s.max_rss >> 20:>12}")
    tot = fuzzing.Summary()
    for s in summary.values():
        tot.cases += s.cases
        tot.errors += s.errors
        tot.valid += s.valid
        tot.failures += s.failures
        tot.unclear += s.unclear
        tot.max_seconds = max(tot.max_seconds, s.max_seconds)
        tot.max_rss = max(tot.max_rss, s.max_rss)
    print(f"{'all':<17}{tot.cases:>7}{tot.errors:>13}{tot.valid:>7}{len(tot.failures):>10}{len(tot.unclear):>9}"
          f"{tot.max_seconds:>12.3f}{tot.max_rss >> 20:>12}")
    for f in tot.failures:
        print(f"FAILURE {f.replay}: {f.kind}: {f.message}")
    for u in tot.unclear:
        print(f"UNCLEAR {u.replay}: {u.kind}: {u.message}")
    return 1 if n_fail else 0


if __name__ == "__main__":
    sys.exit(main())
