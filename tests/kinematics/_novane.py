"""Simulated no-vane flights: fdtool's UAV model (configs/aerosonde.toml) with wind and turbulence.

The simulator flies in still air plus Dryden turbulence (body-axis gusts).  A steady
wind is added afterwards to the inertial velocity: in a uniform constant wind the
air-relative motion is the same as in still air (Galilean invariance), so the
air-relative truth (V, α, β) is unchanged and only the ground-relative velocity
moves by the wind.  The maneuvers (a bank to one side and back, elevator 3-2-1-1,
rudder doublet) turn the aircraft through about 160° of heading.

Sensors: white noise of a small UAV's GNSS/INS and pitot (σ below), no vanes.
"""

from __future__ import annotations

import numpy as np

from fdtool.flight import FlightData

DEG = np.pi / 180.0
#: the excitation: bank right, elevator 3-2-1-1, rudder doublet, bank back; then the same to the left
INPUTS = ("da:pulse@2,width=1,amp=4;de:3211@10,amp=2;dr:doublet@25,amp=3;da:pulse@40,width=1,amp=-4;"
          "da:pulse@60,width=1,amp=-4;de:doublet@75,amp=2;dr:doublet@85,amp=3;da:pulse@100,width=1,amp=4")
#: white-noise σ of the logged channels, SI
NOISE = {"vn": 0.1, "ve": 0.1, "vd": 0.15, "phi": 0.2 * DEG, "theta": 0.2 * DEG, "psi": 0.5 * DEG, "V": 0.3,
         "p": 0.2 * DEG, "q": 0.2 * DEG, "r": 0.2 * DEG, "ax": 0.05, "ay": 0.05, "az": 0.05}
CHANNELS = ("p", "q", "r", "ax", "ay", "az", "phi", "theta", "psi", "vn", "ve", "vd", "V")


def wind_of(seed: int) -> np.ndarray:
    """The steady wind of seed ``seed``: 3–8 m/s from a uniformly drawn direction (north, east, down), m/s."""
    rng = np.random.default_rng(10_000 + seed)
    speed = rng.uniform(3.0, 8.0)
    to = rng.uniform(0.0, 2 * np.pi)
    return np.array([speed * np.cos(to), speed * np.sin(to), 0.0])


def simulate_no_vane(seed: int, duration_s: float = 120.0, turbulence: str | float | None = "light",
                     dt: float = 0.05, ramp: tuple[float, float] = (0.0, 0.0)) -> tuple[FlightData, dict[str, np.ndarray]]:
    """A measured no-vane flight (with a pitot ``V``) and its truth.

    Parameters
    ----------
    seed : int
        Seed of the turbulence, the wind and the sensor noise.
    duration_s, dt : float
        Length and sample interval, s.
    turbulence : str or float, optional
        Dryden intensity (``fdtool.sim.simulate_flight``).
    ramp : (float, float)
        A slowly varying wind: north and east components grow by this much per second
        (m/s²; the change is slow enough for the air-relative motion to stay that of a
        constant wind to well within the sensor noise).

    Returns
    -------
    flight : FlightData
        ``p q r ax ay az phi theta psi vn ve vd V`` (SI), white noise added.
    truth : dict
        ``t``, air-relative ``V alpha beta`` (gusts included), ``wind`` (3,) the steady
        wind at t = 0 (m/s), ``wind_t`` (3, n) the steady wind over time, ``gust`` (3, n)
        the turbulence in NED axes (m/s).
    """
    from fdtool.sim import simulate_flight
    from fdtool.sim.sensors import SensorSpec

    sim = simulate_flight("aerosonde", INPUTS, duration_s, dt=dt, noise=SensorSpec(noise_level=0.0), seed=seed,
                          turbulence=turbulence, flight_id=f"novane{seed}")
    tf = sim.true_flight
    W = wind_of(seed)
    Wt = W[:, None] + np.outer([ramp[0], ramp[1], 0.0], tf.time)
    rng = np.random.default_rng(20_000 + seed)
    chans = []
    for c in CHANNELS:
        x = np.array(tf.values(c), dtype=float)
        if c in ("vn", "ve", "vd"):
            x = x + Wt["ned".index(c[1])]
        chans.append(tf[c].replace(values=x + NOISE[c] * rng.standard_normal(x.size)))
    fl = FlightData(chans, {"flight_id": f"novane{seed}"})
    gust = np.stack([tf.values(c) for c in ("wind_n", "wind_e", "wind_d")]) if "wind_n" in tf else \
        np.zeros((3, tf.time.size))
    truth = {"t": tf.time, "V": tf.values("V"), "alpha": tf.values("alpha"), "beta": tf.values("beta"),
             "wind": W, "wind_t": Wt, "gust": gust}
    return fl, truth


def coverage(est, truth: dict[str, np.ndarray], rng: np.random.Generator, z: float = 1.959964) -> dict[str, float]:
    """Which reconstructed quantities of one flight lie inside their 95 % intervals.

    ``wind_n``, ``wind_e``: the estimated steady wind against the true one (1 or 0; for a
    piecewise-linear wind the share of knots inside).
    ``alpha``, ``beta`` (and ``V`` without a pitot): the reconstruction against the truth at one
    randomly drawn sample (1 or 0), and ``<name>_samples`` the share of all samples inside.
    """
    out: dict[str, float] = {}
    fit = est.estimate
    if fit is not None and fit.model == "piecewise_linear":
        # each knot's wind against the true wind at the knot time (share of knots inside)
        se = np.sqrt(np.maximum(np.diag(fit.cov), 0.0)).reshape(-1, 2)
        true_k = np.stack([np.interp(fit.knots_s, truth["t"], truth["wind_t"][k]) for k in range(2)], axis=1)
        inside = np.abs(fit.coef - true_k) <= z * se
        out["wind_n"], out["wind_e"] = (float(np.mean(inside[:, k])) if fit.determined else 0.0 for k in range(2))
    else:
        for k, name in enumerate(("wind_n", "wind_e")):
            true_mean = float(np.mean(truth["wind_t"][k]))
            out[name] = float(abs(est.wind[k] - true_mean) <= z * est.stderr[k]) if est.determined else 0.0
    i = int(rng.integers(0, truth["t"].size))
    for name in ("alpha", "beta", "V"):
        if name not in est.sigma or not est.flight[name].meta.get("reconstructed"):
            continue
        err = est.flight.values(name) - truth[name]
        inside = np.abs(err) <= z * est.sigma[name]
        out[name] = float(inside[i])
        out[f"{name}_samples"] = float(np.mean(inside))
    return out
