"""Exact kinematic truth for the compatibility tests.

The air-relative body velocity and the Euler angles are chosen as smooth analytic
histories (sums of sinusoids); the body rates and specific forces that make them
consistent follow from inverting the kinematic equations.  That gives measured
inputs and outputs that satisfy the rigid-body kinematics exactly (only sampling
remains), so the estimator's integration error is part of what the tests see.
Instrument errors and white noise are then injected with an explicit seed.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import cumulative_simpson

from fdtool.flight import Channel, FlightData
from fdtool.kinematics import equations as eq

DEG = np.pi / 180.0

# (mean, [(amplitude, omega rad/s, phase rad), ...])
_HIST = {
    "u": (100.0, [(3.0, 0.3, 0.0), (1.5, 1.1, 0.4)]),
    "v": (0.5, [(2.0, 0.7, 1.0), (1.5, 1.9, 0.0)]),
    "w": (5.0, [(4.0, 0.9, 0.3), (2.0, 2.1, 0.0)]),
    "phi": (0.0, [(0.30, 0.4, 0.0), (0.10, 1.3, 0.5)]),
    "theta": (0.05, [(0.12, 0.6, 0.2), (0.04, 1.7, 0.0)]),
    "psi": (1.0, [(0.30, 0.25, 0.0), (0.05, 1.1, 0.7)]),
}


def _sig(name: str, t: np.ndarray, amp: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    mean, comps = _HIST[name]
    x = np.full_like(t, mean)
    dx = np.zeros_like(t)
    ddx = np.zeros_like(t)
    for a, om, ph in comps:
        a = a * amp
        x += a * np.sin(om * t + ph)
        dx += a * om * np.cos(om * t + ph)
        ddx -= a * om * om * np.sin(om * t + ph)
    return x, dx, ddx


def truth(duration_s: float = 30.0, rate_hz: float = 50.0, amp: float = 1.0, h0: float = 1000.0,
          wind_ned=(0.0, 0.0, 0.0), accel_pos=(0.0, 0.0, 0.0)) -> dict[str, np.ndarray]:
    """Exact consistent signals (SI) at ``rate_hz``; ``amp`` scales the excitation."""
    over = 10
    tf = np.arange(int(round(duration_s * rate_hz * over)) + 1) / (rate_hz * over)
    s = {k: _sig(k, tf, amp) for k in _HIST}
    uvw = np.stack([s["u"][0], s["v"][0], s["w"][0]])
    duvw = np.stack([s["u"][1], s["v"][1], s["w"][1]])
    ang = np.stack([s["phi"][0], s["theta"][0], s["psi"][0]])
    dang = np.stack([s["phi"][1], s["theta"][1], s["psi"][1]])
    ddang = np.stack([s["phi"][2], s["theta"][2], s["psi"][2]])
    pqr = eq.body_rates_from_euler(ang, dang)
    # angular acceleration by the chain rule of body_rates_from_euler (exact)
    phi, theta = ang[0], ang[1]
    dphi, dtheta, dpsi = dang
    sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    pdot = ddang[0] - ddang[2] * st - dpsi * ct * dtheta
    qdot = (ddang[1] * cp - dtheta * sp * dphi + ddang[2] * ct * sp - dpsi * st * dtheta * sp
            + dpsi * ct * cp * dphi)
    rdot = (-ddang[1] * sp - dtheta * cp * dphi + ddang[2] * ct * cp - dpsi * st * dtheta * cp
            - dpsi * ct * sp * dphi)
    pqr_dot = np.stack([pdot, qdot, rdot])
    g = eq.G0
    p, q, r = pqr
    u, v, w = uvw
    acc = np.stack([
        duvw[0] - (r * v - q * w - g * st),
        duvw[1] - (p * w - r * u + g * ct * sp),
        duvw[2] - (q * u - p * v + g * ct * cp),
    ])
    hdot = eq.climb_rate(uvw, phi, theta) - wind_ned[2]
    h = h0 + cumulative_simpson(hdot, x=tf, initial=0.0)
    C = eq.dcm_body_to_ned(ang[0], ang[1], ang[2])
    vned = np.einsum("ijn,jn->in", C, uvw) + np.asarray(wind_ned, float)[:, None]
    acc_meas = eq.accel_at_sensor(acc, pqr, pqr_dot, np.asarray(accel_pos, float))
    sl = slice(None, None, over)
    Vab = eq.air_data(uvw)
    out = {"t": tf[sl], "u": u[sl], "v": v[sl], "w": w[sl], "p": p[sl], "q": q[sl], "r": r[sl],
           "pdot": pdot[sl], "qdot": qdot[sl], "rdot": rdot[sl],
           "ax": acc_meas[0][sl], "ay": acc_meas[1][sl], "az": acc_meas[2][sl],
           "ax_cg": acc[0][sl], "ay_cg": acc[1][sl], "az_cg": acc[2][sl],
           "phi": ang[0][sl], "theta": ang[1][sl], "psi": ang[2][sl], "h": h[sl],
           "V": Vab[0][sl], "alpha": Vab[1][sl], "beta": Vab[2][sl],
           "vn": vned[0][sl], "ve": vned[1][sl], "vd": vned[2][sl]}
    return out


UNITS = {"p": "rad/s", "q": "rad/s", "r": "rad/s", "ax": "m/s^2", "ay": "m/s^2", "az": "m/s^2",
         "phi": "rad", "theta": "rad", "psi": "rad", "V": "m/s", "alpha": "rad", "beta": "rad",
         "h": "m", "vn": "m/s", "ve": "m/s", "vd": "m/s", "pdot": "rad/s^2", "qdot": "rad/s^2", "rdot": "rad/s^2"}

#: white-noise standard deviations (SI) typical of a flight-test instrumentation system
NOISE = {"p": 0.1 * DEG, "q": 0.1 * DEG, "r": 0.1 * DEG, "ax": 0.02, "ay": 0.02, "az": 0.03,
         "phi": 0.1 * DEG, "theta": 0.1 * DEG, "psi": 0.2 * DEG, "V": 0.3, "alpha": 0.1 * DEG,
         "beta": 0.1 * DEG, "h": 0.5, "vn": 0.1, "ve": 0.1, "vd": 0.1}

#: injected instrument errors (measured = scale * true + bias; inputs measured = true + bias)
ERRORS = {"q_bias": 0.5 * DEG, "p_bias": -0.3 * DEG, "r_bias": 0.2 * DEG, "ax_bias": 0.1, "az_bias": -0.15,
          "ay_bias": 0.05, "alpha_scale": 1.08, "alpha_bias": 1.0 * DEG, "beta_bias": -0.5 * DEG,
          "V_bias": 1.0, "theta_bias": 0.0, "phi_bias": 0.0}


def make_flight(seed: int, errors: dict | None = None, duration_s: float = 30.0, rate_hz: float = 50.0,
                channels=("p", "q", "r", "ax", "ay", "az", "phi", "theta", "psi", "V", "alpha", "beta"),
                vane_alpha=(0.0, 0.0, 0.0), vane_beta=(0.0, 0.0, 0.0), pitot=(0.0, 0.0, 0.0),
                accel_pos=(0.0, 0.0, 0.0), wind_ned=(0.0, 0.0, 0.0), noise: dict | None = None,
                amp: float = 1.0) -> tuple[FlightData, dict]:
    """A measured flight with instrument errors and white noise; returns (flight, truth signals)."""
    tr = truth(duration_s, rate_hz, amp=amp, wind_ned=wind_ned, accel_pos=accel_pos)
    errors = dict(ERRORS if errors is None else errors)
    noise = dict(NOISE if noise is None else noise)
    rng = np.random.default_rng(seed)
    uvw = np.stack([tr["u"], tr["v"], tr["w"]])
    pqr = np.stack([tr["p"], tr["q"], tr["r"]])
    sensed = eq.vane_angles(uvw, pqr, np.asarray(vane_alpha, float), np.asarray(vane_beta, float),
                            np.asarray(pitot, float))
    clean = dict(tr)
    clean["V"], clean["alpha"], clean["beta"] = sensed
    chans = []
    for name in channels:
        x = clean[name].copy()
        if name in ("V", "alpha", "beta", "phi", "theta", "psi"):
            x = errors.get(f"{name}_scale", 1.0) * x + errors.get(f"{name}_bias", 0.0)
        elif name in ("p", "q", "r", "ax", "ay", "az"):
            x = errors.get(f"{name}_scale", 1.0) * x + errors.get(f"{name}_bias", 0.0)
        x = x + noise.get(name, 0.0) * rng.standard_normal(x.size)
        chans.append(Channel(name, tr["t"], x, UNITS[name]))
    return FlightData(chans, {"flight_id": f"kintruth{seed}"}), tr
