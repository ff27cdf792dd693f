"""The thrust-only (propulsion-controlled aircraft) check."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fdtool.accommodation import accommodate, thrust_only_check
from fdtool.accommodation.thrust import steer_range
from fdtool.aircraft import load_aircraft

from . import seed003 as s3


def test_f4_throttle_steers_the_flight_path_as_thrust_over_weight() -> None:
    """Steady state with the thrust through the CG: the flight path rises by ΔT cos α0 / W, speed unchanged."""
    from fdtool.sim.models import sim_table
    from fdtool.sim.nonlinear import trim

    ac = load_aircraft("f4")
    r = accommodate(ac, "de:stuck=1deg", slow="throttle", samples=0)
    t = r.thrust
    assert t.inputs == ("throttle",) and t.outputs == ("gamma",)
    gain = next(q for q in t.gains if q.name == "gamma/throttle").value
    alpha0 = trim(ac).alpha_rad
    want = float(sim_table(ac)["thrust_per_throttle_N"]) * math.cos(alpha0) / (ac.mass_kg * 9.80665)
    assert gain == pytest.approx(want, rel=2e-3)
    assert t.controllable and t.steerable
    # the thrust that holds the flight path against the stuck stabilator, inside 0..1 from the 0.6 trim
    (cmd,) = t.trim
    assert t.checks[0].feasible and 0.0 < 0.6 + cmd.value < 1.0
    lo, hi = t.ranges["gamma"]
    assert lo.value < 0.0 < hi.value and t.can_steer and t.can_trim


def test_uncontrollable_when_thrust_reaches_one_block_only() -> None:
    A = np.block([[np.array([[-1.0, 2.0], [-2.0, -1.0]]), np.zeros((2, 2))],
                  [np.zeros((2, 2)), np.array([[-0.5, 1.0], [0.0, -0.3]])]])
    B = np.array([[0.0], [1.0], [0.0], [0.0]])
    chk = thrust_only_check(A, B, np.array([[0.0, 0.0, 1.0, 0.0]]), np.zeros(4))
    assert not chk.controllable
    assert chk.margin < 1e-12
    # the modes of the first block are reached, those of the second are not
    reached = chk.mode_margins[np.isin(np.round(chk.eigenvalues, 9), np.round(np.linalg.eigvals(A[:2, :2]), 9))]
    assert np.all(reached > 0.1)
    assert not chk.steerable  # the output is in the unreached block: zero gain


def test_scalar_closed_form() -> None:
    """x' = -a x + b u: PBH margin σmin([0, b·auth/scale]) = |b| auth / scale, gain b/a."""
    chk = thrust_only_check(np.array([[-2.0]]), np.array([[3.0]]), np.array([[1.0]]), np.array([1.2]),
                            state_scale=np.array([0.5]), authority=np.array([0.1]))
    assert chk.margin == pytest.approx(3.0 * 0.1 / 0.5)
    assert chk.dc_gain[0, 0] == pytest.approx(1.5)
    assert chk.trim.u2[0] == pytest.approx(-0.4)  # holds x = 0 against d = 1.2
    lo, hi = steer_range(chk.dc_gain, np.array([0.0]), np.array([-0.2]), np.array([0.5]))
    assert lo[0] == pytest.approx(-0.3) and hi[0] == pytest.approx(0.75)


def test_b747_with_differential_thrust(tmp_path: Path) -> None:
    """A model file with engines: seed 003's lateral B-747 plus a differential-thrust column.

    thrust_diff = (T_left - T_right)/2 yaws the nose right with 2 y_e ΔT (y_e = 16.5 m, an assumed
    mean engine arm; Ixz coupling left out).  Alone it holds the roll rate against a stuck aileron
    and turns the aircraft both ways.
    """
    Izz = 67384152.0
    col = np.array([0.0, 0.0, 2 * 16.5 / Izz, 0.0])
    B = np.column_stack([s3.B, col])
    f = tmp_path / "pca.toml"
    rows = lambda M: "[" + ", ".join("[" + ", ".join(repr(float(v)) for v in r) + "]" for r in M) + "]"
    f.write_text(f"""[model]
states = ["v", "p", "r", "phi"]
inputs = ["da", "dr", "dstab", "thrust_diff"]
A = {rows(s3.A)}
B = {rows(B)}
V_mps = 205.0
[limits]
thrust_diff_N = [-2.0e5, 2.0e5]
phi_deg = [-30.0, 30.0]
""")
    r = accommodate(f, "da:stuck=0.5deg;dr:stuck=0deg;dstab:stuck=0deg", slow="thrust_diff", samples=0)
    t = r.thrust
    assert t.inputs == ("thrust_diff",) and t.controllable and t.steerable
    gain = t.gains[0].value
    want = -(np.array([0, 0, 0, 1.0]) @ np.linalg.solve(s3.A, col))
    assert gain == pytest.approx(want, rel=1e-12)
    lo, hi = t.ranges["phi"]
    assert lo.value < 0.0 < hi.value and t.can_steer
    # Method 2 with the engines as the slow effector is the thrust check's trim
    assert r.methods["pi"].command("thrust_diff").value == pytest.approx(t.trim[0].value, rel=1e-9)


def test_no_engine_no_check() -> None:
    r = accommodate("b747", "da:stuck=0.1rad", slow="dstab", samples=0)
    assert r.thrust is None and "no engine input" in r.thrust_note
