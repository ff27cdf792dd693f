"""benchmarks/differentiation.py end to end on one simulated flight and the ATTAS records."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest


def _bench(repo_dir: Path):
    spec = importlib.util.spec_from_file_location("differentiation_bench", repo_dir / "benchmarks" / "differentiation.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_simulated_flight(repo_dir: Path) -> None:
    mod = _bench(repo_dir)
    sim = mod.simulated_errors(("b747_lateral",), 1)["b747_lateral"]
    default, before = sim["fourier (default)"], sim["fourier, raw ends (before)"]
    # clean segments are untouched by the end treatment, glitches of 50 σ are taken out
    assert default["edge"] == before["edge"] and default["mid"] == before["mid"]
    assert default["glitch50"] < 0.2 * before["glitch50"]
    # mid-segment, the adaptive Fourier derivative beats the fixed filters (measured 0.13 against 0.23
    # and 0.24 on 3 seeds)
    assert default["mid"] < 0.8 * sim["spencer + central17 (ATTAS)"]["mid"]
    assert default["mid"] < 0.8 * sim["savgol derivative"]["mid"]


@pytest.mark.realdata
def test_attas_records(repo_dir: Path, flight_data_dir: Path) -> None:
    mod = _bench(repo_dir)
    attas = mod.attas_errors(flight_data_dir)
    assert attas is not None
    assert attas["fourier, raw ends (before)"]["q0"] == pytest.approx(-0.83, abs=0.01)
    assert abs(attas["fourier (default)"]["q0"] - 0.020) < 0.02
    assert attas["spencer + central17 (ATTAS)"]["q0"] == pytest.approx(0.19, abs=0.01)
