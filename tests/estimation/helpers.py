"""Test helpers of the estimation tests: a small simulator with known truth and real-data loaders.

``simulate`` flies a rigid aircraft at constant airspeed (F-4 subsonic cruise of
seed 000; nondimensional derivatives of reference-models.md) with aerodynamic
coefficients linear in the states, so that the truth *is* the nondimensional
derivative.  The logged accelerations and angular accelerations are the exact
ones implied by those coefficients (plus optional coloured noise), so the
coefficients fdtool computes from them equal the model's to rounding error.

``load_twin_otter`` / ``load_attas`` build canonical FlightData from the SIDPAC
and Jategaonkar ``.mat`` files in ../shared/flight-data (not copied).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fdtool.aircraft import AircraftConfig
from fdtool.flight import Channel, FlightData

G = 9.80665
FT = 0.3048
SLUG = 14.593903
DEG = np.pi / 180

#: F-4 at Mach 0.9, 35 000 ft (seed 000 Tables 1-2; reference-models.md), SI
F4 = AircraftConfig(
    name="F-4 (test)", wing_area_m2=530 * FT**2, span_m=38.7 * FT, chord_m=16 * FT,
    mass_kg=39000 * 0.45359237, Ixx_kgm2=25000 * SLUG * FT**2, Iyy_kgm2=122200 * SLUG * FT**2,
    Izz_kgm2=139800 * SLUG * FT**2, Ixz_kgm2=2200 * SLUG * FT**2,
)
V0 = 876 * FT
QBAR0 = 283.2 * 4.4482216 / FT**2
ALPHA0 = 2.63 * DEG

#: nondimensional truth (per rad; rates per rad of p̂ q̂ r̂)
TRUTH = {
    "CZ_alpha": -3.77, "CZ_q": -1.8, "CZ_de": -0.4,
    "CX_alpha": 0.15, "CX_q": 0.0, "CX_de": -0.05,
    "Cm_alpha": -0.4, "Cm_q": -2.7, "Cm_de": -0.58,
    "CY_beta": -0.68, "CY_p": 0.0, "CY_r": 0.0, "CY_da": -0.016, "CY_dr": 0.095,
    "Cl_beta": -0.08, "Cl_p": -0.24, "Cl_r": 0.07, "Cl_da": 0.042, "Cl_dr": 0.006,
    "Cn_beta": 0.125, "Cn_p": -0.036, "Cn_r": -0.27, "Cn_da": -0.001, "Cn_dr": -0.066,
}


def _doublet(t: np.ndarray, t0: float, width: float, amp: float) -> np.ndarray:
    return amp * (((t >= t0) & (t < t0 + width)).astype(float) - ((t >= t0 + width) & (t < t0 + 2 * width)))


def _3211(t: np.ndarray, t0: float, dt: float, amp: float) -> np.ndarray:
    out = np.zeros_like(t)
    edge = t0
    for w, s in ((3, 1), (2, -1), (1, 1), (1, -1)):
        out += s * amp * ((t >= edge) & (t < edge + w * dt))
        edge += w * dt
    return out


def _ar1(rng: np.random.Generator, n: int, dt: float, tau: float, sigma: float) -> np.ndarray:
    """Stationary first-order Gauss-Markov noise, correlation time tau (s), std sigma."""
    a = np.exp(-dt / tau)
    w = rng.standard_normal(n) * sigma * np.sqrt(1 - a * a)
    out = np.empty(n)
    out[0] = sigma * rng.standard_normal()
    for k in range(1, n):
        out[k] = a * out[k - 1] + w[k]
    return out


def simulate(
    seed: int = 0,
    duration: float = 20.0,
    dt: float = 0.02,
    axes: str = "both",
    coloured_noise: float = 0.0,
    tau: float = 0.3,
    turbulence: float = 0.0,
    failure: bool = False,
    log_accels: bool = True,
    truth: dict[str, float] | None = None,
) -> tuple[FlightData, AircraftConfig, dict[str, float]]:
    """A flight with known nondimensional derivatives.

    Parameters
    ----------
    seed : int
        Seed of every random draw (turbulence, noise, input timing jitter).
    duration, dt : float
        Length and sample interval, s.
    axes : {"both", "longitudinal", "lateral"}
        Which controls are excited.
    coloured_noise : float
        Std of the first-order Gauss-Markov noise added to the logged ``pdot qdot rdot``
        (rad/s², times 1 for q, 3 for p and r) and ``ax ay az`` (m/s²): coloured residuals.
    tau : float
        Correlation time of that noise, s.
    turbulence : float
        Std of the gust forcing of α̇ and β̇ (rad/s); excites the aircraft, does not
        enter the residuals (the vanes measure the air-relative angles).
    failure : bool
        Seed 000 C1: separate left / right stabilators, the left with 67 % loss of
        effectiveness, so unequal moments give a rolling moment.
    log_accels : bool
        Log ``pdot qdot rdot`` (else fdtool differentiates the rates).
    """
    rng = np.random.default_rng(seed)
    th = dict(TRUTH if truth is None else truth)
    if failure:
        # each side carries half the symmetric control power; the left keeps 33 %
        for c in ("CZ", "CX", "Cm"):
            full = th.pop(f"{c}_de")
            th[f"{c}_de_right"] = full / 2
            th[f"{c}_de_left"] = 0.33 * full / 2
        # rolling moment of the asymmetric stabilator (seed 000 Table 6: L_dR = -1.07, L_dL = 0.357 1/s²)
        ixx_qsb = F4.Ixx_kgm2 / (QBAR0 * F4.wing_area_m2 * F4.span_m)
        th["Cl_de_right"] = -1.07 * ixx_qsb
        th["Cl_de_left"] = 0.357 * ixx_qsb
    m, S, b, c = F4.mass_kg, F4.wing_area_m2, F4.span_m, F4.chord_m
    J = F4.inertia
    Jinv = np.linalg.inv(J)
    qS = QBAR0 * S
    # trim: lift balances weight, no pitching moment at alpha0, de0 = 0
    CZ0 = -m * G / qS - th["CZ_alpha"] * ALPHA0
    Cm0 = -th["Cm_alpha"] * ALPHA0
    CX0 = -th["CX_alpha"] * ALPHA0
    th.update(CZ_0=CZ0, Cm_0=Cm0, CX_0=CX0, CY_0=0.0, Cl_0=0.0, Cn_0=0.0)
    t = np.arange(0.0, duration + 0.5 * dt, dt)
    n = t.size
    jit = rng.uniform(-0.2, 0.2, 4)
    u = {k: np.zeros(n) for k in ("de", "da", "dr", "de_left", "de_right")}
    if axes in ("both", "longitudinal"):
        if failure:
            u["de_right"] = _3211(t, 1.0 + jit[0], 0.4, 2 * DEG) + _doublet(t, 11.0, 0.5, -1.5 * DEG)
            u["de_left"] = _doublet(t, 5.0 + jit[1], 0.6, 2.5 * DEG) + _3211(t, 14.0, 0.3, 1.5 * DEG)
        else:
            u["de"] = _3211(t, 1.0 + jit[0], 0.4, 2 * DEG) + _doublet(t, 10.0 + jit[1], 0.5, -1.5 * DEG)
    if axes in ("both", "lateral"):
        u["da"] = _3211(t, 2.0 + jit[2], 0.6, 4 * DEG)
        u["dr"] = _doublet(t, 9.0 + jit[3], 1.0, 3 * DEG)
    # first-order actuators (time constant 0.1 s): deflections, and so the angular
    # accelerations, are continuous, as on a real aircraft
    a_act = np.exp(-dt / 0.1)
    for key, cmd in u.items():
        pos = np.empty(n)
        pos[0] = cmd[0]
        for k in range(1, n):
            pos[k] = a_act * pos[k - 1] + (1 - a_act) * cmd[k]
        u[key] = pos
    gust = (_ar1(rng, n, dt, 0.5, turbulence) if turbulence else np.zeros(n),
            _ar1(rng, n, dt, 0.5, turbulence) if turbulence else np.zeros(n))

    def coeffs(x: np.ndarray, k: float) -> dict[str, float]:
        al, be, p, q, r = x[0], x[1], x[2], x[3], x[4]
        ph, qh, rh = p * b / (2 * V0), q * c / (2 * V0), r * b / (2 * V0)
        reg = {"alpha": al, "beta": be, "p": ph, "q": qh, "r": rh, **{kk: _at(v, k) for kk, v in u.items()}}
        out = {}
        for co in ("CX", "CY", "CZ", "Cl", "Cm", "Cn"):
            out[co] = th[f"{co}_0"] + sum(val * reg[name.split("_", 1)[1]] for name, val in th.items()
                                         if name.startswith(co + "_") and name != f"{co}_0")
        return out

    def _at(v: np.ndarray, k: float) -> float:
        # inputs and gusts interpolated linearly between samples: continuous deflections
        i = min(int(k), n - 1)
        f = k - i
        return float(v[i] if f == 0 or i + 1 >= n else (1 - f) * v[i] + f * v[i + 1])

    def deriv(x: np.ndarray, k: float) -> tuple[np.ndarray, dict[str, float], np.ndarray, np.ndarray]:
        al, be, p, q, r, phi, tht = x
        C = coeffs(x, k)
        a = np.array([C["CX"], C["CY"], C["CZ"]]) * qS / m  # specific force
        Mom = np.array([C["Cl"] * qS * b, C["Cm"] * qS * c, C["Cn"] * qS * b])
        w = np.array([p, q, r])
        wdot = Jinv @ (Mom - np.cross(w, J @ w))
        ald = q - (p * np.cos(al) + r * np.sin(al)) * np.tan(be) + (a[2] + G * np.cos(tht) * np.cos(phi)) / V0 + _at(gust[0], k)
        bed = (a[1] + G * np.cos(tht) * np.sin(phi)) / V0 + p * np.sin(al) - r * np.cos(al) + _at(gust[1], k)
        phid = p + np.tan(tht) * (q * np.sin(phi) + r * np.cos(phi))
        thd = q * np.cos(phi) - r * np.sin(phi)
        return np.array([ald, bed, *wdot, phid, thd]), C, a, wdot

    X = np.zeros((n, 7))
    X[0] = [ALPHA0, 0, 0, 0, 0, 0, ALPHA0]
    A = np.zeros((n, 3))
    WD = np.zeros((n, 3))
    for k in range(n):
        f, C, a, wd = deriv(X[k], k)
        A[k], WD[k] = a, wd
        if k + 1 < n:
            k2 = deriv(X[k] + 0.5 * dt * f, k + 0.5)[0]
            k3 = deriv(X[k] + 0.5 * dt * k2, k + 0.5)[0]
            k4 = deriv(X[k] + dt * k3, k + 1)[0]
            X[k + 1] = X[k] + dt / 6 * (f + 2 * k2 + 2 * k3 + k4)
    if coloured_noise:
        for i, scale in enumerate((3.0, 1.0, 3.0)):
            WD[:, i] += _ar1(rng, n, dt, tau, coloured_noise * scale)
        for i in range(3):
            A[:, i] += _ar1(rng, n, dt, tau, coloured_noise * 10.0)
    rho = 0.3796
    ch = {
        "alpha": X[:, 0], "beta": X[:, 1], "p": X[:, 2], "q": X[:, 3], "r": X[:, 4], "phi": X[:, 5],
        "theta": X[:, 6], "ax": A[:, 0], "ay": A[:, 1], "az": A[:, 2], "V": np.full(n, V0),
        "qbar": np.full(n, QBAR0), "rho": np.full(n, rho),
    }
    if log_accels:
        ch.update(pdot=WD[:, 0], qdot=WD[:, 1], rdot=WD[:, 2])
    ch.update({k: v for k, v in u.items() if k in (("da", "dr") + (("de_left", "de_right") if failure else ("de",)))})
    units = {"alpha": "rad", "beta": "rad", "phi": "rad", "theta": "rad", "p": "rad/s", "q": "rad/s", "r": "rad/s",
             "ax": "m/s^2", "ay": "m/s^2", "az": "m/s^2", "V": "m/s", "qbar": "Pa", "rho": "kg/m^3",
             "pdot": "rad/s^2", "qdot": "rad/s^2", "rdot": "rad/s^2"}
    fl = FlightData([Channel(k, t, v, units.get(k, "rad")) for k, v in ch.items()], {"flight_id": f"sim{seed}"})
    return fl, F4, th


# -- real data ----------------------------------------------------------------------

def _flight(t: np.ndarray, cols: dict[str, tuple[np.ndarray, str]], fid: str) -> FlightData:
    return FlightData([Channel(k, t, np.asarray(v, dtype=float), u) for k, (v, u) in cols.items()], {"flight_id": fid})


def load_twin_otter(path: Path, raw_accel: bool = False) -> tuple[FlightData, AircraftConfig, np.ndarray]:
    """SIDPAC Twin Otter file (``fdata`` layout of flight-data/README.md) in canonical SI.

    Returns the flight, an aircraft config from the file's mass properties and
    geometry, and SIDPAC's own pre-computed coefficients (columns 61-70:
    CX CY CZ Cl Cm Cn CD CYw CL CT) for cross-checking.  ``raw_accel`` takes the
    accelerometers from columns 53-55 ("meas ax/ay/az") instead of 11-13.
    """
    from scipy.io import loadmat

    d = loadmat(path)
    f = d["fdata"]
    col = lambda i: f[:, i - 1]  # noqa: E731 (1-based as the README lists them)
    t = col(1) - col(1)[0]
    cols = {
        "V": (col(2) * FT, "m/s"), "beta": (col(3) * DEG, "rad"), "alpha": (col(4) * DEG, "rad"),
        "p": (col(5) * DEG, "rad/s"), "q": (col(6) * DEG, "rad/s"), "r": (col(7) * DEG, "rad/s"),
        "phi": (col(8) * DEG, "rad"), "theta": (col(9) * DEG, "rad"), "psi": (col(10) * DEG, "rad"),
        "ax": (col(53 if raw_accel else 11) * G, "m/s^2"), "ay": (col(54 if raw_accel else 12) * G, "m/s^2"),
        "az": (col(55 if raw_accel else 13) * G, "m/s^2"),
        "de": (col(14) * DEG, "rad"), "da": (col(15) * DEG, "rad"), "dr": (col(16) * DEG, "rad"),
        "qbar": (col(27) * 4.4482216 / FT**2, "Pa"), "mach": (col(28), "1"),
        "rho": (col(29) * SLUG / FT**3, "kg/m^3"), "h": (col(30) * FT, "m"),
        "thrust": ((col(38) + col(39)) * 4.4482216, "N"),
        "pdot": (col(42) * DEG, "rad/s^2"), "qdot": (col(43) * DEG, "rad/s^2"), "rdot": (col(44) * DEG, "rad/s^2"),
    }
    ac = AircraftConfig(
        name="DHC-6 Twin Otter", wing_area_m2=float(col(77)[0]) * FT**2, span_m=float(col(78)[0]) * FT,
        chord_m=float(col(79)[0]) * FT, mass_kg=float(col(48)[0]) * SLUG,
        Ixx_kgm2=float(col(49)[0]) * SLUG * FT**2, Iyy_kgm2=float(col(50)[0]) * SLUG * FT**2,
        Izz_kgm2=float(col(51)[0]) * SLUG * FT**2, Ixz_kgm2=float(col(52)[0]) * SLUG * FT**2,
    )
    return _flight(t, cols, path.stem), ac, f[:, 60:70]


#: ATTAS (VFW-614): S 64 m², b 21.5 m, c̄ 3.159 m (VFW-614 geometry).  The mass and inertia
#: are *approximate* (the data files do not carry them; VFW-614 class values): they scale
#: the coefficients but cannot change the signs the plausibility checks look at.
ATTAS = AircraftConfig(
    name="DLR ATTAS (VFW-614)", wing_area_m2=64.0, span_m=21.5, chord_m=3.159, mass_kg=16950.0,
    Ixx_kgm2=2.5e5, Iyy_kgm2=6.05e5, Izz_kgm2=8.43e5, Ixz_kgm2=3.9e4,
)


def load_attas(path: Path) -> FlightData:
    """Jategaonkar ATTAS ``.mat`` file (45 columns of flight-data/README.md) in canonical SI.

    Aileron δa = (DAIL_R − DAIL_L)/2 as in the book; the time gap of the combined
    aileron + rudder files is kept (segments must not span it).
    """
    from scipy.io import loadmat

    key = path.stem
    f = loadmat(path)[key]
    col = lambda i: f[:, i - 1]  # noqa: E731
    t = col(1) - col(1)[0]
    cols = {
        "ax": (col(2), "m/s^2"), "ay": (col(3), "m/s^2"), "az": (col(4), "m/s^2"),
        "p": (col(7) * DEG, "rad/s"), "q": (col(8) * DEG, "rad/s"), "r": (col(9) * DEG, "rad/s"),
        "phi": (col(10) * DEG, "rad"), "theta": (col(11) * DEG, "rad"), "psi": (col(12) * DEG, "rad"),
        "alpha": (col(13) * DEG, "rad"), "beta": (col(14) * DEG, "rad"), "V": (col(15), "m/s"),
        "h": (col(16) * FT, "m"),
        "pdot": (col(17) * DEG, "rad/s^2"), "qdot": (col(18) * DEG, "rad/s^2"), "rdot": (col(19) * DEG, "rad/s^2"),
        "de": (col(22) * DEG, "rad"), "da": ((col(29) - col(28)) / 2 * DEG, "rad"), "dr": (col(30) * DEG, "rad"),
        "mach": (col(31), "1"), "rho": (col(34), "kg/m^3"), "thrust": (col(37) + col(38), "N"),
    }
    cols["qbar"] = (0.5 * cols["rho"][0] * cols["V"][0] ** 2, "Pa")
    return _flight(t, cols, key)

