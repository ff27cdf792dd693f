#!/usr/bin/env python
"""Regenerate the sample flights in ``sample_data/`` (deterministic: same bytes every run).

    python scripts/make_sample_data.py            # all flights
    python scripts/make_sample_data.py b747_lateral --out /tmp/x

Each flight is written with ``fdtool.sim.simulate_to_file`` (the library call behind
``fdtool simulate``) together with its ``.truth.json``; the aircraft configs are the
ones in ``configs/``.  The flights together must stay under 5 MB.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
MAX_TOTAL_BYTES = 5 * 1024 * 1024

#: name -> (file name, simulate_flight arguments).  Times in s, amplitudes in deg.
FLIGHTS: dict[str, tuple[str, dict[str, Any]]] = {
    # F-4 at M 0.9 / 35,000 ft: elevator doublets and 3-2-1-1s, then aileron and rudder
    # doublets, separated by several seconds of trim; 5 % noise (seed 000 convention).
    "f4_doublets": ("f4_doublets.mcap", dict(
        aircraft="f4",
        inputs=("de:doublet@3,width=1,amp=0.5;de:3211@12,dt=0.5,amp=0.5;de:doublet@24,width=0.7,amp=0.5;"
                "de:3211@33,dt=0.4,amp=0.5;da:doublet@45,width=1,amp=1.5;dr:doublet@54,width=1,amp=1.5;"
                "da:doublet@63,width=0.8,amp=1.5;dr:doublet@72,width=0.8,amp=1.5"),
        duration_s=82.0, dt=0.02, fidelity="nonlinear", noise=0.05, seed=1,
    )),
    # Seed 000 study C3: a nominal doublet on both stabilators, the left stabilator sticks at
    # 2 deg with 67 % effectiveness loss at 15 s, a post-failure maneuver on the healthy right
    # side 1.5 s later (the seed's detection time) and a second one at 25 s.
    "f4_failure": ("f4_failure.mcap", dict(
        aircraft="f4",
        inputs="de:doublet@3,width=1,amp=0.5;de_right:doublet@16.5,width=1,amp=1;de_right:3211@25,dt=0.5,amp=0.8",
        duration_s=40.0, dt=0.02, fidelity="nonlinear", noise=0.05, seed=2,
        failures="de_left:stuck@15,pos=2,eff=0.333",
    )),
    # Aerosonde UAV: orthogonal multisine on elevator, aileron and rudder (seed 001 design:
    # shared harmonics, Schroeder phases), two periods, light Dryden turbulence, 2 % noise.
    "uav_multisine": ("uav_multisine.parquet", dict(
        aircraft="aerosonde",
        inputs="de,da,dr:multisine@5,T=20,fmax=2.5,amp=1.5/2/1.5;de,da,dr:multisine@25,T=20,fmax=2.5,amp=1.5/2/1.5",
        duration_s=50.0, dt=0.02, fidelity="nonlinear", noise=0.02, seed=3, turbulence="light",
    )),
    # B-747 lateral-directional (seed 003 model, linear): aileron and rudder doublets, 3 % noise, 20 Hz.
    "b747_lateral": ("b747_lateral.csv", dict(
        aircraft="b747",
        inputs="da:doublet@3,width=2,amp=3;dr:doublet@20,width=2,amp=3;da:3211@38,dt=1,amp=2",
        duration_s=60.0, dt=0.05, fidelity="linear", noise=0.03, seed=4,
    )),
}


def simulation_args(name: str) -> tuple[Path, str, float, dict[str, Any]]:
    """``simulate_flight``'s arguments of sample flight ``name``: aircraft config, inputs, duration (s)
    and the keyword options (``benchmarks/coverage.py`` re-simulates the designs with other seeds)."""
    from fdtool.sim.sensors import SensorSpec

    _, kw = FLIGHTS[name]
    args = dict(kw)
    # The sample flights keep seed 000's noise convention (sigma = level x range / 3 over the
    # record, as sample_data/README.md says): the simulator's default became the trim-relative
    # excitation, and these short flights stay near trim, so both give similar noise, but the
    # bundled files, their baselines and the studies made on them stay the same bytes.
    args["noise"] = SensorSpec(noise_level=args["noise"], noise_scale="range")
    aircraft = REPO / "configs" / f"{args.pop('aircraft')}.toml"
    inputs = args.pop("inputs")
    duration = args.pop("duration_s")
    return aircraft, inputs, duration, args


def make(name: str, out_dir: Path = REPO / "sample_data") -> tuple[Path, Path]:
    """Write sample flight ``name`` (and its truth file) into ``out_dir``; return both paths."""
    from fdtool.sim.simulate import simulate_to_file

    aircraft, inputs, duration, args = simulation_args(name)
    _, log, truth = simulate_to_file(out_dir / FLIGHTS[name][0], aircraft, inputs, duration, overwrite=True, **args)
    return log, truth


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", metavar="NAME", help=f"flights to make: {', '.join(FLIGHTS)} (default: all)")
    ap.add_argument("--out", type=Path, default=REPO / "sample_data", help="output folder")
    a = ap.parse_args(argv)
    unknown = [n for n in a.names if n not in FLIGHTS]
    if unknown:
        ap.error(f"unknown flight {unknown[0]!r} (known: {', '.join(FLIGHTS)})")
    names = a.names or list(FLIGHTS)
    total = 0
    for name in names:
        log, truth = make(name, a.out)
        size = log.stat().st_size + truth.stat().st_size
        total += size
        print(f"{log}  {size / 1024:7.0f} KiB")
    print(f"total {total / 1024 / 1024:.2f} MiB")
    if not a.names and total > MAX_TOTAL_BYTES:
        print(f"error: sample flights exceed {MAX_TOTAL_BYTES / 1024 / 1024:.0f} MiB", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
