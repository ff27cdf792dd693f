"""benchmarks/coverage.py on a few seeds: the sample design's intervals cover the truth the model sees."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest


def _bench(repo_dir: Path):
    spec = importlib.util.spec_from_file_location("coverage_bench", repo_dir / "benchmarks" / "coverage.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_f4_design_covers_its_truth(repo_dir: Path) -> None:
    """Three seeds of the F-4 sample design (the 20-seed study: benchmarks/README.md, coverage)."""
    mod = _bench(repo_dir)
    rows = mod.study(["f4_doublets"], [1000, 1001, 1002])
    s = mod.summarise(rows)
    o = s["overall"]
    # 36 compared intervals a flight (Cm, CY, Cl, Cn by ee and fd; CX, CZ have no truth)
    assert o["n_all"] == 3 * 36
    assert o["coverage_all"] >= 0.88, o
    # every row with a prior carries it (the F-4's [aero] values) and the z against it is reported
    assert all(p["z_prior_mean"] is not None for p in s["parameters"] if not p["parameter"].startswith("CX"))
    # seed 1002: the compatibility fit's airspeed bias (14 +- 8 m/s, not significant) is not applied;
    # applied, it rescaled p-hat by 5 % and put Cl_p 2.5 sigma off
    clp = [r for r in rows if r["seed"] == 1002 and r["parameter"] == "Cl_p" and r["method"] == "ee"][0]
    assert abs(clp["value"] - clp["truth"]) < 2.0 * clp["stderr"], clp
