"""The accommodation coverage benchmark runs end to end on one flight."""

from __future__ import annotations

import importlib.util

import pytest


@pytest.mark.slow
def test_accommodation_benchmark_one_flight(repo_dir, capsys) -> None:
    spec = importlib.util.spec_from_file_location("accom_bench", repo_dir / "benchmarks" / "accommodation.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["--runs", "1", "--samples", "0"]) == 0
    out = capsys.readouterr().out
    assert "| ee | pi dstab |" in out and "| fd | mixer phi |" in out
