"""Truth recovery on flights from fdtool.sim (the project's simulator) with their truth files."""

from __future__ import annotations

import pytest

from fdtool.aircraft import load_aircraft
from fdtool.maneuvers import detect_maneuvers

SPEC = ("de:doublet@5,width=1,amp=1;de:3211@25,dt=0.5,amp=1;da:doublet@45,width=1.5,amp=2;"
        "de:multisine@65,T=12,fmax=2,amp=1;dr:3211@90,dt=0.7,amp=1")


def _check(result, ac, kinds=("doublet", "3-2-1-1", "multisine")):
    segs = detect_maneuvers(result.flight, ac)
    truth = result.truth["maneuvers"]
    found = 0
    for m in truth:
        hit = [s for s in segs if s.axis == m["axis"] and abs(s.t_start - m["t_start"]) <= 1.0
               and abs(s.t_end - m["t_end"]) <= 1.0]
        if hit:
            found += 1
            if m["kind"] in kinds:
                assert hit[0].kind == m["kind"], (m, hit[0].evidence["input"])
            assert set(hit[0].controls) == set(m["channels"])
    assert found / len(truth) >= 0.95
    assert len(segs) == len(truth)
    return segs


def test_f4_linear_truth(configs_dir):
    from fdtool.sim.simulate import simulate_flight

    ac = load_aircraft(configs_dir / "f4.toml")
    r = simulate_flight(ac, SPEC, 110.0, dt=0.02, noise=0.05, seed=2, fidelity="linear")
    segs = _check(r, ac)
    assert all(s.rating in ("usable", "good") for s in segs)


def test_aerosonde_linear_truth_sweep_and_multisine(configs_dir):
    from fdtool.sim.simulate import simulate_flight

    ac = load_aircraft(configs_dir / "aerosonde.toml")
    spec = ("de:doublet@5,width=0.5,amp=3;da,dr:multisine@15,T=15,fmax=3,amp=4/3;"
            "de:sweep@40,T=20,f0=0.2,f1=3,amp=2;dr:pulse@70,width=1,amp=3")
    r = simulate_flight(ac, spec, 85.0, dt=0.02, noise=0.05, seed=4, fidelity="linear")
    segs = _check(r, ac, kinds=("doublet", "multisine", "sweep", "pulse"))
    assert {s.kind for s in segs} == {"doublet", "multisine", "sweep", "pulse"}


@pytest.mark.slow
def test_f4_nonlinear_with_turbulence_truth(configs_dir):
    from fdtool.sim.simulate import simulate_flight

    ac = load_aircraft(configs_dir / "f4.toml")
    r = simulate_flight(ac, SPEC, 110.0, dt=0.02, noise=0.05, seed=2, turbulence="light")
    _check(r, ac)


@pytest.mark.slow
def test_trim_with_moderate_turbulence_has_no_usable_segment(configs_dir):
    from fdtool.sim.simulate import simulate_flight

    ac = load_aircraft(configs_dir / "aerosonde.toml")
    r = simulate_flight(ac, {}, 60.0, dt=0.02, noise=0.05, seed=3, turbulence="moderate")
    assert all(s.rating == "poor" for s in detect_maneuvers(r.flight, ac))
