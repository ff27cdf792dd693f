"""From identification: a simulated B-747 rudder-jam flight, identified after the failure, accommodated.

The flight and its analysis are the ones ``configs/b747_failure.toml`` documents: the rudder jams at
-1 deg at 10 s, the pilot holds the roll rate with the aileron, the aileron and the differential
stabilizer are excited; ``fdtool identify`` analyses the flight after the failure with dstab as a
regressor.  The commands computed from the identified derivatives must lie within their propagated
intervals of the commands computed from the true (simulated) model.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fdtool.accommodation import accommodate

INPUT = ("da:pulse@10,width=50,amp=-6.4;dstab:3211@13,dt=1.5,amp=2;da:3211@24,dt=1.5,amp=2;"
         "dstab:doublet@37,width=2,amp=2;da:doublet@45,width=2,amp=2")
FAILURE = "dr:stuck=-1deg"
#: a single simulated flight: 3 σ (the intervals' coverage is what the propagation promises)
K_SIGMA = 3.0


@pytest.fixture(scope="module")
def identified(tmp_path_factory: pytest.TempPathFactory, configs_dir: Path) -> tuple[Path, object]:
    from fdtool.io import write
    from fdtool.pipeline import process_flight
    from fdtool.settings import Settings
    from fdtool.sim import simulate_flight

    d = tmp_path_factory.mktemp("b747_failure")
    sim = simulate_flight("b747", INPUT, 60.0, dt=0.05, fidelity="linear", noise=0.03, seed=1,
                          failures="dr:stuck@10,pos=-1", flight_id="b747_failure")
    log = write(sim.flight, d / "b747_failure.csv")
    settings = Settings.from_toml(configs_dir / "b747_failure.toml", {"report.figures": False, "report.html": False})
    outcome = process_flight(log, configs_dir / "b747.toml", settings, d / "res")
    assert outcome.ok, outcome.error
    return d / "res" / "b747_failure", outcome


def _pairs(ident: object, true: object) -> list[tuple[str, object, object]]:
    out = []
    for m in ident.methods:
        a, b = ident.methods[m], true.methods[m]
        out += [(f"{m} {q.name}", q, t) for q, t in zip(a.commands + a.trim, b.commands + b.trim)]
    return out


@pytest.mark.slow
@pytest.mark.parametrize("estimates", ["ee", "fd"])
def test_identified_commands_within_their_intervals_of_the_true_ones(identified, configs_dir: Path,
                                                                     estimates: str) -> None:
    folder, _ = identified
    ac = configs_dir / "b747.toml"
    r = accommodate(folder, FAILURE, slow="dstab", aircraft=ac, estimates=estimates, samples=300, seed=2)
    true = accommodate(ac, FAILURE, slow="dstab", samples=0)
    p = r.model.parameters
    assert {"Cl_dstab", "Cn_dstab", "Cl_p", "Cn_beta"} <= set(p.names)
    assert "Cl_dr" in p.fixed and "Cl_dr" not in p.names  # the jammed rudder is not excited after the failure
    checked = 0
    for name, q, t in _pairs(r, true):
        if abs(t.value) < 1e-12:  # p and r: held at zero by the regulator (round-off only)
            assert abs(q.value) < 1e-12, name
            continue
        assert q.stderr > 0, name
        assert abs(q.value - t.value) <= K_SIGMA * q.stderr, (name, q.value, t.value, q.stderr)
        # the sampled σ agrees with the linearised one (the propagation is linear here)
        assert q.sample_std == pytest.approx(q.stderr, rel=0.25), name
        checked += 1
    assert checked >= 8
    assert r.methods["pi"].accepted and not r.methods["mixer"].accepted


@pytest.mark.slow
def test_in_memory_outcome_gives_the_folders_numbers(identified, configs_dir: Path) -> None:
    folder, outcome = identified
    ac = configs_dir / "b747.toml"
    a = accommodate(folder, FAILURE, slow="dstab", aircraft=ac, samples=0)
    b = accommodate(outcome, FAILURE, slow="dstab", aircraft=ac, samples=0)
    assert a.model.parameters.names == b.model.parameters.names
    assert np.allclose(a.model.parameters.cov, b.model.parameters.cov, rtol=1e-12, atol=0)
    assert a.methods["pi"].command("dstab").value == pytest.approx(b.methods["pi"].command("dstab").value, rel=1e-12)
