"""Test flights with known maneuvers: a linear short-period + lateral-directional model.

Until ``fdtool.sim`` is in main the maneuver tests drive a small linear model
(F-4 short period, seed 000 Table 5; B-747 lateral-directional, seed 003 §3)
with the standard input shapes, light Dryden-like turbulence (first-order
filtered gusts in α and β) and white sensor noise, through scipy.signal.lsim.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from fdtool.aircraft import AircraftConfig
from fdtool.flight import Channel, FlightData

DEG = math.pi / 180.0
G = 9.80665
V0 = 267.0  # m/s (876 ft/s)

# short period, states [alpha, q, theta], inputs [de, alpha_gust]
Za, Zq, Zd, Ma, Mq, Md = -0.534, 0.99, -0.056, -7.74, -0.7173, -11.3853
A_LON = np.array([[Za, Zq, 0.0], [Ma, Mq, 0.0], [0.0, 1.0, 0.0]])
B_LON = np.array([[Zd, Za], [Md, Ma], [0.0, 0.0]])
# B-747 lateral, states [v, p, r, phi], inputs [da, dr, beta_gust]
VL = 205.0
A_LAT = np.array([[-0.104, 8.94, -205.0, 9.79], [-0.0144, -0.804, 0.317, 0.0],
                  [0.00450, -0.0531, -0.193, 0.0], [0.0, 1.0, 0.0437, 0.0]])
B_LAT = np.array([[0.0, 2.91], [0.210, 0.211], [0.0199, -0.610], [0.0, 0.0]])

NOISE = {"alpha": 0.05 * DEG, "q": 0.1 * DEG, "theta": 0.05 * DEG, "az": 0.05,
         "beta": 0.05 * DEG, "p": 0.1 * DEG, "r": 0.05 * DEG, "phi": 0.05 * DEG, "ay": 0.05,
         "de": 0.01 * DEG, "da": 0.01 * DEG, "dr": 0.01 * DEG}



def aircraft() -> AircraftConfig:
    """F-4 geometry, mass and inertia in SI (reference-models.md)."""
    ft, slugft2 = 0.3048, 1.35581795
    return AircraftConfig(
        name="test-f4", wing_area_m2=530 * ft**2, span_m=38.7 * ft, chord_m=16 * ft, mass_kg=39000 * 0.45359237,
        Ixx_kgm2=25000 * slugft2, Iyy_kgm2=122200 * slugft2, Izz_kgm2=139800 * slugft2, Ixz_kgm2=2200 * slugft2,
        flight_condition={"V_mps": V0, "rho_kgm3": 0.38},
    )


@dataclass
class SimFlight:
    flight: FlightData
    maneuvers: list[dict] = field(default_factory=list)


def make_flight(spec: str, duration: float, fs: float = 50.0, seed: int = 0,
                noise_scale: float = 1.0, gust_deg: float = 0.1, noise: dict | None = None,
                extra: dict[str, np.ndarray] | None = None) -> SimFlight:
    """Simulate a flight driven by an ``fdtool.sim.inputs`` spec string.

    Parameters
    ----------
    spec : str
        Input specification (``"de:doublet@5,width=1,amp=2;..."``), or "" for trim.
    duration : float
        s.
    fs : float
        Sample rate, Hz.
    noise_scale : float
        Factor on the sensor noise standard deviations of ``NOISE``.
    gust_deg : float
        Standard deviation of the α and β gusts, deg (turbulence).
    extra : dict, optional
        Control perturbations (rad) added to the spec's, e.g. a slow sine.

    Returns
    -------
    SimFlight
        The flight (canonical channels) and the truth maneuvers.
    """
    from fdtool.sim.inputs import build_inputs, events_to_maneuvers, parse_input_spec

    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration * fs))) / fs
    events = parse_input_spec(spec) if spec else []
    built = build_inputs(events, t) if events else {}
    u = {c: np.asarray(built.get(c, np.zeros_like(t)), dtype=np.float64) for c in ("de", "da", "dr")}
    for c, v in (extra or {}).items():
        u[c] = u[c] + v
    truth = events_to_maneuvers(events) if events else []

    def gust() -> np.ndarray:
        # first-order (Dryden-like) gust, time constant 1 s, unit variance
        w = rng.standard_normal(t.size)
        a = math.exp(-1.0 / fs)
        return signal.lfilter([math.sqrt(1 - a * a)], [1, -a], w) * gust_deg * DEG

    ag, bg = gust(), gust()
    lon = signal.lsim((A_LON, B_LON, np.eye(3), np.zeros((3, 2))), np.column_stack([u["de"], ag]), t)[2]
    B_lat = np.column_stack([B_LAT, A_LAT[:, 0] * VL])
    lat = signal.lsim((A_LAT, B_lat, np.eye(4), np.zeros((4, 3))), np.column_stack([u["da"], u["dr"], bg]), t)[2]
    alpha_t = 2.63 * DEG
    sig = {
        "alpha": alpha_t + lon[:, 0] + ag, "q": lon[:, 1], "theta": alpha_t + lon[:, 2],
        "az": -G + V0 * (Za * (lon[:, 0] + ag) + Zd * u["de"]),
        "beta": lat[:, 0] / VL + bg, "p": lat[:, 1], "r": lat[:, 2], "phi": lat[:, 3],
        "ay": A_LAT[0, 0] * (lat[:, 0] + VL * bg) + B_LAT[0, 1] * u["dr"],
        "de": -1.0 * DEG + u["de"], "da": u["da"], "dr": u["dr"],
        "V": np.full_like(t, V0),
    }
    nz = dict(NOISE, **(noise or {}))
    units = {"az": "m/s^2", "ay": "m/s^2", "V": "m/s", "q": "rad/s", "p": "rad/s", "r": "rad/s"}
    chans = []
    for k, v in sig.items():
        v = v + noise_scale * nz.get(k, 0.0) * rng.standard_normal(t.size)
        chans.append(Channel(k, t, v, units.get(k, "rad")))
    return SimFlight(FlightData(chans, {"flight_id": f"sim{seed}"}), truth)
