"""Cost of ``fdtool identify`` on a one-hour 100 Hz flight against reading the file alone.

    python benchmarks/identify.py [--minutes 60] [--rate 100] [--format mcap] [--repeat 3]

Simulates a long flight (F-4, linear model: 60 s blocks of elevator doublet and
3-2-1-1, aileron and rudder doublets, then trim; 3 % noise; see :func:`long_flight`),
writes it in the chosen format, then times

* ``fdtool.read`` of the file (the reference: what looking at the data costs), and
* ``process_flight`` (read, map, resample, compat, maneuver detection on the whole
  flight, estimation on every maneuver, tables, figures, report),

and prints the stage times and the ratio identify / read of each pair (``--repeat``,
alternated, each identify right after its read) and their median.  The target of
issue 7 is that the analysis costs no more than reading the file once more (ratio ≤ 2).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import fdtool
from fdtool.flight import Channel, FlightData
from fdtool.io import write
from fdtool.pipeline import process_flight
from fdtool.settings import Settings
from fdtool.sim.simulate import simulate_flight

CFG = Path(__file__).resolve().parents[1] / "configs" / "f4.toml"


BLOCK_S = 60.0
BLOCK_SPEC = "de:doublet@5,width=1,amp=2;de:3211@15,dt=0.5,amp=1.5;da:doublet@30,width=1,amp=3;dr:doublet@42,width=1,amp=3"


def long_flight(minutes: float, rate_hz: float, n_distinct: int = 4) -> FlightData:
    """A long flight made of 60 s blocks (maneuvers, then trim), each simulated from trim.

    The linear model's slow modes (spiral, phugoid) drift over tens of minutes, so
    one hour-long simulation leaves the linear range; blocks that each start from
    trim keep every maneuver realistic.  ``n_distinct`` blocks (different noise
    seeds) are simulated and repeated; the joins are at trim, where the state is
    back near its starting point.
    """
    blocks = [simulate_flight(CFG, BLOCK_SPEC, BLOCK_S, dt=1.0 / rate_hz, fidelity="linear", noise=0.03,
                              seed=i).flight for i in range(n_distinct)]
    n_blocks = int(round(minutes * 60 / BLOCK_S))
    n = blocks[0].time.size - 1  # drop each block's last sample: it is the next block's first
    t = np.arange(n_blocks * n) / rate_hz
    chans = []
    for c in blocks[0]:
        v = np.concatenate([blocks[k % n_distinct][c.name].values[:n] for k in range(n_blocks)])
        chans.append(Channel(c.name, t, v, c.unit))
    return FlightData(chans, {"flight_id": "long"})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--format", default="mcap", choices=["mcap", "parquet", "csv"])
    ap.add_argument("--repeat", type=int, default=3,
                    help="read / identify pairs, alternated; the ratio is their median")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="fdtool-bench-identify-") as tmp:
        root = Path(tmp)
        t0 = time.perf_counter()
        flight = long_flight(args.minutes, args.rate)
        log = write(flight, root / f"long.{args.format}")
        n_channels = len(flight)
        del flight
        print(f"simulated and wrote {args.minutes:g} min at {args.rate:g} Hz ({n_channels} channels, "
              f"{log.stat().st_size / 1e6:.1f} MB {args.format}) in {time.perf_counter() - t0:.1f} s")
        # The machine's speed drifts by 20-30 % between minutes (a shared virtual machine):
        # each identify is timed right after its own read, and the pairs' median ratio reported.
        pairs = []
        for k in range(max(1, args.repeat)):
            t0 = time.perf_counter()
            fdtool.read(log)
            t_read = time.perf_counter() - t0
            t0 = time.perf_counter()
            o = process_flight(log, CFG, Settings(), root / f"out{k}")
            t_id = time.perf_counter() - t0
            if o.status != "ok":
                raise SystemExit(f"identify failed: {o.error}")
            pairs.append((t_read, t_id, o))
            print(f"pair {k + 1}: read alone {t_read:6.2f} s, identify {t_id:6.2f} s, ratio {t_id / t_read:.2f}; "
                  + ", ".join(f"{n} {v:.2f}" for n, v in o.timings.items() if n != "total" and v >= 0.05))
        t_read, t_id, o = sorted(pairs, key=lambda p: p[1] / p[0])[len(pairs) // 2]
        print(f"median pair:    read alone {t_read:.2f} s, identify {t_id:.2f} s "
              f"({len(o.segments)} maneuvers, {len(o.results)} model fits)")
        print(f"identify / read = {t_id / t_read:.2f} (target <= 2: the analysis costs no more than a second read)")


if __name__ == "__main__":
    main()
