"""The simulator's trim-holding autopilot, the departure warning and excitation-scaled noise on long flights."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from fdtool.errors import ConfigError, DataQualityWarning
from fdtool.sim import build_state_space, reference_config
from fdtool.sim.autopilot import LONG_FLIGHT_S, design_autopilot, engagement, maneuver_windows
from fdtool.sim.envelope import Envelope, find_departure
from fdtool.sim.inputs import build_inputs, parse_input_spec
from fdtool.sim.simulate import simulate_flight

#: the issue's departed flight: an F-4 with three doublets, open loop, 400 s
THREE_DOUBLETS = "de:doublet@5,width=1,amp=0.5;da:doublet@20,width=1,amp=1.5;dr:doublet@35,width=1,amp=1.5"


def every_minute(duration_s: float) -> str:
    """A maneuver every minute, cycling elevator, aileron and rudder doublets and 3-2-1-1s (deg)."""
    amp = {"de": 0.5, "da": 1.5, "dr": 1.5}
    items = []
    for i, t0 in enumerate(np.arange(10.0, duration_s - 10.0, 60.0)):
        ch = ("de", "da", "dr")[i % 3]
        shape = "doublet@{:g},width=1" if (i // 3) % 2 == 0 else "3211@{:g},dt=0.5"
        items.append(f"{ch}:{shape.format(t0)},amp={amp[ch]}")
    return ";".join(items)


@pytest.mark.parametrize("name", ["f4", "aerosonde", "b747"])
def test_design_is_stable_and_closes_the_stated_loops(name) -> None:
    ss = build_state_space(reference_config(name))
    loops = design_autopilot(ss, name)
    axes = {lp.axis: lp for lp in loops}
    assert set(axes) == ({"lateral"} if name == "b747" else {"longitudinal", "lateral"})
    for lp in loops:
        assert all(e.real < 0 for e in lp.eigenvalues)
        assert lp.gain.shape == (len(lp.controls), len(lp.states) + len(lp.holds))
        d = lp.to_dict()
        assert set(d["gain"]) == set(lp.controls) and d["feedback"] == list(lp.states)
    if name != "b747":
        lon = axes["longitudinal"]
        assert lon.controls == ("de", "throttle") and lon.holds == ("V", "h")
    if name == "f4":  # its divergent longitudinal mode (+0.040 1/s open loop) is stabilised
        assert max(np.linalg.eigvals(ss.A[:4, :4]).real) > 0.03
    assert axes["lateral"].controls == ("da", "dr") and axes["lateral"].holds == ("psi",)


def test_windows_and_engagement() -> None:
    t = np.arange(0, 30.001, 0.01)
    ev = parse_input_spec("de:doublet@2,width=1,amp=1;da:doublet@5,width=1,amp=1;dr:doublet@20,width=1,amp=1")
    win = maneuver_windows(t, ev, free_response_s=3.0)
    assert win == [(2.0, 10.0), (20.0, 25.0)]  # 2-4 and 5-7 (+3 s) merge; 20-22 (+3 s)
    raw = build_inputs(ev, t)
    from_raw = maneuver_windows(t, perturbations=raw, free_response_s=3.0)
    assert np.ravel(from_raw) == pytest.approx([2.0, 10.0, 20.0, 25.0], abs=0.011)
    w = engagement(t, win, fade_s=2.0)
    assert np.all(w[(t >= 2) & (t < 10)] == 0) and np.all(w[t < 2] == 1) and np.all(w[(t >= 12) & (t < 20)] == 1)
    fade = w[(t >= 10) & (t < 12)]
    assert np.all(np.diff(fade) > 0) and fade[0] == 0 and w[np.searchsorted(t, 11.0)] == pytest.approx(0.5)


def test_between_maneuvers_only_the_maneuver_moves_the_controls() -> None:
    """Disengaged during the maneuvers: the logged deflection is trim + input + a constant (open loop)."""
    spec = every_minute(200.0)
    r = simulate_flight("f4", spec, 200.0, dt=0.02, fidelity="linear", autopilot="between")
    f = r.true_flight
    ap = r.truth["autopilot"]
    assert ap["mode"] == "between" and ap["requested"] == "between"
    assert {lp["axis"] for lp in ap["loops"]} == {"longitudinal", "lateral"}
    pert = build_inputs(parse_input_spec(spec), f.time)
    trim = r.truth["flight_condition"]["trim"]
    t = f.time
    moved = False
    for a, b in ap["disengaged_s"]:
        m = (t >= a) & (t < b - 1e-9)
        for ch, x0 in (("de", trim["de_rad"]), ("da", 0.0), ("dr", 0.0), ("throttle", trim["throttle"])):
            ap_part = f.values(ch)[m] - x0 - pert.get(ch, np.zeros(t.size))[m]
            assert np.ptp(ap_part) < 1e-12, (ch, a)  # frozen: constant over the window
            moved |= abs(ap_part[0]) > 1e-6
    assert moved  # the autopilot had done something before the windows
    # between the windows it works: the controls move away from trim + input
    on = np.zeros(t.size, dtype=bool)
    for a, b in ap["engaged_s"]:
        on |= (t >= a) & (t < b)
    assert np.ptp(f.values("de")[on]) > 1e-4


def test_engaged_throughout_closes_the_loop_during_maneuvers() -> None:
    spec = "de:doublet@5,width=1,amp=0.5"
    r = simulate_flight("f4", spec, 20.0, dt=0.02, fidelity="linear", autopilot="on")
    f = r.true_flight
    pert = build_inputs(parse_input_spec(spec), f.time)["de"]
    m = (f.time >= 5) & (f.time < 7)
    ap_part = f.values("de")[m] - r.truth["flight_condition"]["trim"]["de_rad"] - pert[m]
    assert np.ptp(ap_part) > 1e-4  # the feedback answers the maneuver: closed-loop data
    assert r.truth["autopilot"]["disengaged_s"] == [] and r.truth["autopilot"]["mode"] == "on"


def test_auto_mode_engages_only_for_long_flights() -> None:
    short = simulate_flight("f4", "de:doublet@2,amp=0.5", 20.0, fidelity="linear")
    assert short.truth["autopilot"]["mode"] == "off" and short.truth["autopilot"]["loops"] == []
    assert str(int(LONG_FLIGHT_S)) in short.truth["autopilot"]["note"]
    long = simulate_flight("f4", "de:doublet@2,amp=0.5", LONG_FLIGHT_S + 1.0, dt=0.1, fidelity="linear")
    assert long.truth["autopilot"]["mode"] == "between" and long.truth["autopilot"]["requested"] == "auto"
    with pytest.raises(ConfigError, match="autopilot must be one of"):
        simulate_flight("f4", None, 5.0, autopilot="yes")


def test_departed_flight_warns_with_the_time_and_noise_stays_trim_relative() -> None:
    """Open loop the F-4 departs (divergent mode); the warning names the time, the noise ignores it."""
    with pytest.warns(DataQualityWarning, match=r"left its flight condition at t = \d+\.\d+ s \(airspeed"):
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", category=RuntimeWarning)  # the diverged linear states overflow
            dep = simulate_flight("f4", THREE_DOUBLETS, 400.0, dt=0.05, fidelity="linear", autopilot="off",
                                  noise=0.05, seed=3)
    d = dep.truth["departure"]
    assert d["channel"] == "V" and 100.0 < d["t_s"] < 300.0 and abs(d["value"] - d["trim"]) > d["bound"]
    assert dep.truth["warnings"] == [d["message"]] and "t = " in d["message"]
    V = dep.true_flight.values("V")
    k = int(np.searchsorted(dep.true_flight.time, d["t_s"]))
    assert abs(V[k] - d["trim"]) > d["bound"] >= np.max(np.abs(V[:k] - d["trim"]))  # the first sample out
    # noise from the maneuvers flown before the departure: the same as on a 60 s flight of those maneuvers
    short = simulate_flight("f4", THREE_DOUBLETS, 60.0, dt=0.05, fidelity="linear", autopilot="off",
                            noise=0.05, seed=3)
    for n in ("V", "q", "alpha", "h", "p"):
        assert dep.truth["instrument_errors"]["noise_sigma"][n] == pytest.approx(
            short.truth["instrument_errors"]["noise_sigma"][n], rel=1e-9), n
    assert short.truth["departure"] is None and short.truth["warnings"] == []
    # with the autopilot (auto: the flight is long) the same flight stays in its condition
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataQualityWarning)
        held = simulate_flight("f4", THREE_DOUBLETS, 400.0, dt=0.05, fidelity="linear", noise=0.05, seed=3)
    assert held.truth["departure"] is None and held.truth["autopilot"]["mode"] == "between"


def test_envelope_bounds_and_errors() -> None:
    t = np.arange(5.0)
    V = np.array([100.0, 101, 105, 111, 90])
    flat = np.zeros(5)
    d = find_departure(t, V, flat + 1000, flat, flat, 100.0, 1000.0, 0.0, Envelope())
    assert d is not None and d.channel == "V" and d.t_s == 3.0
    h = np.array([1000.0, 900, 500, -20, 0])
    d = find_departure(t, flat + 100, h, flat, flat, 100.0, 600.0, 0.0, Envelope())
    assert d.channel == "h" and d.t_s == 3.0 and "below 0 m" in d.message("x")
    d = find_departure(t, flat + 100, h, flat, flat, 100.0, 1000.0, 0.0, Envelope.from_value({"altitude_m": 300}))
    assert d.t_s == 2.0 and "more than 300 m" in d.message("x")
    phi = np.radians([0, 10, 61, 0, 0])
    assert find_departure(t, flat + 100, flat + 1000, phi, flat, 100.0, 1000.0, 0.0, Envelope()).channel == "phi"
    nan = np.array([0, 0, np.nan, 0, 0])
    assert find_departure(t, flat + 100, flat + 1000, flat, nan, 100.0, 1000.0, 0.0, Envelope()).t_s == 2.0
    assert find_departure(t, flat + 100, flat + 1000, flat, flat, 100.0, 1000.0, 0.0, Envelope()) is None
    with pytest.raises(ConfigError, match="unknown bound 'speed'"):
        Envelope.from_value({"speed": 0.1})
    with pytest.raises(ConfigError, match="bank_deg must be a positive number"):
        Envelope(bank_deg=-5.0)
    with pytest.raises(ConfigError, match="envelope"):
        simulate_flight("f4", None, 5.0, envelope={"altitude": 10})


def test_stuck_surface_with_the_autopilot() -> None:
    """A stabilator side sticks: the autopilot holds the condition with the other side; truth follows."""
    r = simulate_flight("f4", "de_right:doublet@60,width=1,amp=0.5", 200.0, dt=0.05, fidelity="linear",
                        autopilot="between", failures="de_left:stuck@30")
    f = r.true_flight
    left = f.values("de_left")[f.time >= 30]
    stuck = r.truth["failures"][0]["stuck_position_rad"]["de_left"]
    assert np.ptp(left) == 0 and left[0] == pytest.approx(stuck, abs=0)
    assert r.truth["departure"] is None
    V0 = r.truth["flight_condition"]["V_mps"]
    assert np.max(np.abs(f.values("V") - V0)) < 0.05 * V0


@pytest.mark.slow
def test_sixty_minute_flight_stays_near_trim() -> None:
    """Issue 17's check: 60 minutes with a maneuver every minute, within 5 % of trim airspeed and 300 m.

    Linear F-4 at 10 Hz (internal 100 Hz, about 15 s on one free core); the nonlinear F-4 is checked
    by ``benchmarks/autopilot.py``."""
    spec = every_minute(3600.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataQualityWarning)
        r = simulate_flight("f4", spec, 3600.0, dt=0.1, fidelity="linear", noise=0.05, seed=5)
    f = r.true_flight
    c = r.truth["flight_condition"]
    assert len(r.truth["maneuvers"]) == 60 and r.truth["autopilot"]["mode"] == "between"
    assert np.max(np.abs(f.values("V") - c["V_mps"])) < 0.05 * c["V_mps"]
    assert np.max(np.abs(f.values("h") - c["altitude_m"])) < 300.0
    assert np.max(np.abs(f.values("phi"))) < math.radians(30.0)
    assert r.truth["departure"] is None and len(r.truth["autopilot"]["disengaged_s"]) == 60
