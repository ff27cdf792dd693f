"""The ingest benchmark runs end to end on a tiny flight and finds identical values."""

from __future__ import annotations

import importlib.util

import pytest


def test_ingest_benchmark_tiny(repo_dir, tmp_path):
    pytest.importorskip("mcap_ros2")
    spec = importlib.util.spec_from_file_location("ingest_bench", repo_dir / "benchmarks" / "ingest.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    r = mod.run(duration_s=2.0, rate_hz=50.0, out_dir=str(tmp_path))
    assert r["ros2"]["identical"] and r["json"]["identical"]
    assert r["ros2"]["messages"] == 100
    assert r["json"]["messages"] == 100 + 50 + 10
    assert r["ros2"]["fdtool_path"] == "columnar-cdr"
    assert mod.main(["--duration-s", "1", "--rate-hz", "20", "--out-dir", str(tmp_path)]) == 0
