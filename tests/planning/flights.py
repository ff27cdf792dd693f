"""Today's flight of the planning tests: F-4 lateral doublets, simulated and identified (shared with tests/cli)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
AIRCRAFT = REPO / "configs" / "f4.toml"
#: aileron and rudder doublets: Cn_r and CY_beta come out poorly determined (the plan's targets)
TODAY = "da:doublet@2,width=0.6,amp=1.5;dr:doublet@10,width=0.6,amp=1.5;da:doublet@18,width=0.6,amp=1.5"
TODAY_S = 26.0


def aircraft() -> Any:
    """The F-4 config without sensor offsets (the analysed flight is at the CG)."""
    from fdtool.aircraft import load_aircraft

    return dataclasses.replace(load_aircraft(AIRCRAFT), sensors={})


def fly_today(folder: Path, seed: int = 3, out_dir: Path | None = None) -> Any:
    """Simulate today's flight into ``folder`` and identify it (equation error, no figures); the outcome."""
    from fdtool.pipeline import identify
    from fdtool.settings import Settings
    from fdtool.sim import simulate_flight
    from fdtool.sim.simulate import write_simulation

    ac = aircraft()
    log = folder / f"today_{seed}.parquet"
    write_simulation(simulate_flight(ac, TODAY, TODAY_S, noise=0.05, seed=seed), log, overwrite=True)
    settings = Settings.from_dict({"estimation": {"methods": ["ee"]}, "report": {"figures": False}})
    return identify(log, ac, settings, out_dir)
