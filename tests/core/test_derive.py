"""Derived kinematic channels (body rates, velocity, specific force) from pose-only flights."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fdtool.derive import derivable, derivative_noise, derive_kinematics
from fdtool.dsp.smoothing import fourier_smoothing
from fdtool.errors import DataQualityWarning, MappingError
from fdtool.flight import Channel, FlightData

G0 = 9.80665


def _flight(t, **cols):
    units = {"pos_n": "m", "pos_e": "m", "pos_d": "m", "phi": "rad", "theta": "rad", "psi": "rad",
             "vn": "m/s", "ve": "m/s", "vd": "m/s", "p": "rad/s"}
    return FlightData([Channel(k, t, v, units[k]) for k, v in cols.items()], {"flight_id": "pose"})


def test_closed_form_roll_and_turn():
    """A steady roll at 0.3 rad/s over a coordinated circle: rates, velocity, specific force exact."""
    dt = 0.01
    t = np.arange(0, 20, dt)
    R, w = 50.0, 0.2  # circle radius (m) and turn rate (rad/s), level
    pos_n, pos_e = R * np.sin(w * t), R * (1 - np.cos(w * t))
    phi = 0.3 * t - 3.0
    fl = _flight(t, pos_n=pos_n, pos_e=pos_e, pos_d=np.full(t.size, -100.0), phi=phi,
                 theta=np.zeros(t.size), psi=np.zeros(t.size))
    with pytest.warns(DataQualityWarning) as caught:
        out, done = derive_kinematics(fl)
    notes = [str(w.message) for w in caught]
    assert len(notes) == 3 and any("derived from phi, theta, psi by smoothed differentiation" in n for n in notes)
    assert [d.group for d in done] == ["velocity", "rates", "specific_force"]
    inner = slice(50, -50)
    np.testing.assert_allclose(out.values("p")[inner], 0.3, atol=1e-6)
    np.testing.assert_allclose(out.values("q")[inner], 0.0, atol=1e-6)
    np.testing.assert_allclose(out.values("vn")[inner], (R * w * np.cos(w * t))[inner], atol=1e-4)
    # inertial acceleration of the circle (toward its centre) minus gravity, in body axes
    a_n, a_e = -R * w**2 * np.sin(w * t), R * w**2 * np.cos(w * t)
    f_n, f_e, f_d = a_n, a_e, np.full(t.size, -G0)
    # body axes: psi = theta = 0, roll phi about x
    ax = f_n
    ay = np.cos(phi) * f_e + np.sin(phi) * f_d
    az = -np.sin(phi) * f_e + np.cos(phi) * f_d
    # the second derivative of a noise-free, non-periodic record: 1 % of the 2 m/s² turn acceleration
    for name, ref in (("ax", ax), ("ay", ay), ("az", az)):
        np.testing.assert_allclose(out.values(name)[inner], ref[inner], atol=0.02)
    assert out["p"].source == "derived(phi,theta,psi)"
    assert out["ax"].source == "derived(pos_n,pos_e,pos_d,phi,theta,psi)"
    step = [s for s in out.history if s.name == "derive"]
    assert len(step) == 3 and step[2].params["cutoff_hz"]


def test_logged_channels_are_never_replaced_and_derivable():
    t = np.arange(0, 5, 0.01)
    fl = _flight(t, phi=0.1 * t, theta=0 * t, psi=0 * t, p=np.full(t.size, 9.0))
    assert derivable(fl.names) == set()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out, done = derive_kinematics(fl)
    assert done == () and np.all(out.values("p") == 9.0)
    assert derivable(["pos_n", "pos_e", "pos_d", "phi", "theta", "psi"]) == {
        "vn", "ve", "vd", "p", "q", "r", "ax", "ay", "az"}
    assert derivable(["vn", "ve", "vd"]) == set()


def test_errors():
    t = np.array([0.0, 0.1, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7])
    fl = _flight(t, phi=t, theta=t, psi=t)
    with pytest.raises(MappingError, match="uniformly sampled"):
        derive_kinematics(fl)
    with pytest.raises(MappingError, match="unknown derivation"):
        derive_kinematics(fl, groups=["nope"])


def test_derivative_noise_formula_matches_simulation():
    """White noise through the Fourier derivative: the formula's σ within 15 % of the measured one."""
    rng = np.random.default_rng(5)
    dt, n, sigma, fc = 0.01, 4000, 0.01, 3.0
    from fdtool.dsp.differentiate import fourier_derivative_columns

    x = rng.normal(0, sigma, (n, 8))
    d = fourier_derivative_columns(x, dt, cutoff_hz=fc)[1][200:-200]
    # the Wiener gain of pure noise is about 0 (the estimated floor is the signal), so impose a
    # brick-wall pass band by a noise-free check instead: the formula is for an ideal filter
    f = np.fft.rfftfreq(n, dt)
    X = np.fft.rfft(x, axis=0)
    X[f > fc] = 0
    ideal = np.fft.irfft(X * (2j * np.pi * f)[:, None], n=n, axis=0)
    assert np.std(ideal) == pytest.approx(derivative_noise(sigma, dt, fc), rel=0.15)
    assert np.all(np.isfinite(d))


@pytest.mark.slow
def test_pose_only_simulated_flight_within_stated_accuracy():
    """fdtool's simulator writing only pose: derived rates, velocity and specific force against the truth.

    Within the derived bandwidth (the truth low-passed at the same cut-off) the RMS error is
    within 1.5x the stated noise for rates and velocity, 2x for the specific force (its stated
    noise leaves out the lag between rotating and low-passing); the bandwidth statement is the
    rest of the accuracy: above it the derived channel holds nothing.
    """
    from fdtool.sim.simulate import simulate_flight

    r = simulate_flight("aerosonde", "de:doublet@2,width=1,amp=2;da:doublet@6,width=1,amp=3;dr:doublet@10,width=1,amp=3",
                        16.0, dt=0.01, noise=0.0, seed=1)
    tf = r.true_flight
    t = tf.time
    rng = np.random.default_rng(3)
    noise = {"pos_n": 1e-3, "pos_e": 1e-3, "pos_d": 1e-3,
             "phi": np.radians(0.1), "theta": np.radians(0.1), "psi": np.radians(0.1)}  # mocap-like
    fl = FlightData([Channel(n, t, tf.values(n) + rng.normal(0, s, t.size), tf[n].unit) for n, s in noise.items()],
                    {"flight_id": "pose"})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataQualityWarning)
        out, _ = derive_kinematics(fl)
    inner = slice(100, -100)
    for name, k in (("p", 1.5), ("q", 1.5), ("r", 1.5), ("vn", 1.5), ("ve", 1.5), ("vd", 1.5),
                    ("ax", 2.0), ("ay", 2.0), ("az", 2.0)):
        c = out[name]
        in_band = fourier_smoothing(tf.values(name), 0.01, cutoff_hz=c.meta["cutoff_hz"])[0]
        err = np.sqrt(np.mean((c.values - in_band)[inner] ** 2))
        assert err <= k * c.meta["noise_std"], (name, err, c.meta["noise_std"])
        # and the derived channel carries the motion: far smaller error than the signal
        assert np.sqrt(np.mean((c.values - tf.values(name))[inner] ** 2)) < 0.25 * np.std(tf.values(name)), name
