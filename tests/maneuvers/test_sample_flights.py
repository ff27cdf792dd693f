"""The bundled sample flights (sample_data/, made by fdtool.sim) against their truth files."""

from __future__ import annotations

import json

import pytest

import fdtool
from fdtool.maneuvers import detect_maneuvers
from fdtool.pipeline import prepare_flight
from fdtool.settings import Settings

CASES = [("f4_doublets.mcap", "f4"), ("f4_failure.mcap", "f4"), ("b747_lateral.csv", "b747"),
         ("uav_multisine.parquet", "aerosonde")]


@pytest.mark.parametrize("log,ac", CASES)
def test_sample_flight_truth(repo_dir, configs_dir, log, ac):
    path = repo_dir / "sample_data" / log
    if not path.exists():
        pytest.skip(f"{path} not built")
    truth = json.loads(path.with_name(log + ".truth.json").read_text())["maneuvers"]
    aircraft = fdtool.load_aircraft(configs_dir / f"{ac}.toml")
    segs = detect_maneuvers(prepare_flight(fdtool.read(path), aircraft, Settings(), path)[0], aircraft)
    found = 0
    for m in truth:
        axes = ("longitudinal", "lateral") if m["axis"] == "both" else (m["axis"],)
        hits = [[s for s in segs if s.axis == a and abs(s.t_start - m["t_start"]) <= 1.0
                 and abs(s.t_end - m["t_end"]) <= 1.0] for a in axes]
        if all(hits):
            found += 1
            if m["kind"] in ("doublet", "3-2-1-1", "multisine"):
                assert all(h[0].kind == m["kind"] for h in hits), (m, [h[0].kind for h in hits])
    assert found / len(truth) >= 0.95
    # nothing but the truth's maneuvers
    assert len(segs) == sum(2 if m["axis"] == "both" else 1 for m in truth)
