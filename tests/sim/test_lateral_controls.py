"""The lateral-only (printed state-space) B-747: its differential stabilizer as a control, stuck surfaces."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fdtool.errors import ConfigError
from fdtool.sim import simulate_flight
from fdtool.sim.linear import build_state_space
from fdtool.sim.models import reference_config, state_space_lateral_from_config


def test_dstab_is_an_input_of_the_linear_b747() -> None:
    ac = reference_config("b747")
    ss = build_state_space(ac)
    A4, B4, names = state_space_lateral_from_config(ac)
    j = ss.inputs.index("dstab")
    assert ss.B.shape == (9, len(ss.inputs)) and ss.inputs[:5] == ("de_left", "de_right", "da", "dr", "throttle")
    V = ss.condition.V_mps
    assert np.allclose(ss.B[5:8, j], B4[1:4, 2]) and ss.B[4, j] == pytest.approx(B4[0, 2] / V)


def test_dstab_input_moves_the_aircraft_as_the_printed_model() -> None:
    """A dstab doublet: p and r follow ẋ = A x + B_dstab u (the printed seed 003 model), logged as dstab."""
    r = simulate_flight("b747", "dstab:doublet@1,width=1,amp=2", 6.0, dt=0.01, fidelity="linear", noise=0.0)
    f = r.true_flight
    assert "dstab" in f.names and "dstab" in r.flight.names
    assert np.max(np.abs(f.values("dstab"))) == pytest.approx(math.radians(2.0))
    A4, B4, _ = state_space_lateral_from_config(reference_config("b747"))
    x = np.column_stack([f.values("beta") * 205.0, f.values("p"), f.values("r"), f.values("phi")])
    xdot = x @ A4.T + np.outer(f.values("dstab"), B4[:, 2])
    assert np.allclose(f.values("pdot"), xdot[:, 1], atol=1e-9)
    assert np.allclose(f.values("rdot"), xdot[:, 2], atol=1e-9)
    assert np.max(np.abs(f.values("p"))) > math.radians(0.2)
    # no measurement noise on a control (seed 000's convention)
    n = simulate_flight("b747", "dstab:doublet@1,width=1,amp=2", 6.0, dt=0.01, fidelity="linear", noise=0.05)
    assert np.array_equal(n.flight.values("dstab"), f.values("dstab"))


def test_flight_without_dstab_does_not_log_it() -> None:
    r = simulate_flight("b747", "da:doublet@1,amp=1", 4.0, fidelity="linear")
    assert "dstab" not in r.flight.names


def test_stuck_rudder_on_the_lateral_only_model() -> None:
    r = simulate_flight("b747", "dr:doublet@1,width=1,amp=3;da:doublet@5,amp=2", 10.0, dt=0.02, fidelity="linear",
                        failures="dr:stuck@2,pos=-1")
    f = r.true_flight
    t = f.time
    assert np.all(f.values("dr")[t >= 2.0] == pytest.approx(math.radians(-1.0)))
    assert np.max(np.abs(f.values("dr")[t < 2.0])) == pytest.approx(math.radians(3.0))
    (fl,) = r.truth["failures"]
    assert fl["stuck_position_rad"] == {"dr": pytest.approx(math.radians(-1.0))}
    assert fl["derivatives_post"]["Cn_dr"] == pytest.approx(r.truth["derivatives"]["Cn_dr"])
    with pytest.raises(ConfigError, match="no surface 'de_left'"):
        simulate_flight("b747", "da:doublet@1,amp=1", 5.0, fidelity="linear", failures="de_left:stuck@1,pos=1")
    with pytest.raises(ConfigError, match="lateral-only model has inputs da, dr, dstab"):
        simulate_flight("b747", "de:doublet@1,amp=1", 5.0, fidelity="linear")
