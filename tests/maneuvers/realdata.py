"""FlightData from the Jategaonkar flight-test files in ../shared/flight-data (read in place, never copied)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from fdtool.aircraft import AircraftConfig
from fdtool.flight import Channel, FlightData

DEG = math.pi / 180.0

# ATTAS (VFW-614) and HFB-320 geometry and mass: approximate values from
# Jategaonkar's book; they only scale the predicted standard errors.
ATTAS = AircraftConfig(name="ATTAS", wing_area_m2=64.0, span_m=21.5, chord_m=3.16, mass_kg=17000.0,
                       Ixx_kgm2=1.3e5, Iyy_kgm2=3.0e5, Izz_kgm2=4.0e5, Ixz_kgm2=1.0e4)
HFB320 = AircraftConfig(name="HFB-320", wing_area_m2=30.1, span_m=14.4, chord_m=2.43, mass_kg=7472.0,
                        Ixx_kgm2=4.5e4, Iyy_kgm2=6.5e4, Izz_kgm2=1.0e5, Ixz_kgm2=0.0)


def _uniform(cols: dict[str, np.ndarray], t: np.ndarray, units: dict[str, str], fid: str) -> FlightData:
    t = np.asarray(t, dtype=np.float64)
    t = t - t[0]
    f = FlightData([Channel(k, t, v, units.get(k, "rad")) for k, v in cols.items()], {"flight_id": fid})
    if not f.is_uniform:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the documented time jump of the AilRud files
            dt = float(np.median(np.diff(t)))
            f = f.resample(1.0 / dt)
    return f


def attas(path: Path) -> FlightData:
    """An ATTAS ``fAttas*.mat`` file as a uniform canonical flight (SI, rad)."""
    from scipy.io import loadmat

    m = loadmat(str(path))
    a = m[path.stem]
    c = lambda k: a[:, k - 1]  # noqa: E731 - 1-based columns as in the README
    cols = {
        "ax": c(2), "ay": c(3), "az": c(4),
        "p": c(7) * DEG, "q": c(8) * DEG, "r": c(9) * DEG,
        "phi": c(10) * DEG, "theta": c(11) * DEG,
        "alpha": c(13) * DEG, "beta": c(14) * DEG, "V": c(15),
        "pdot": c(17) * DEG, "qdot": c(18) * DEG, "rdot": c(19) * DEG,
        "de": c(22) * DEG, "da": 0.5 * (c(29) - c(28)) * DEG, "dr": c(30) * DEG, "rho": c(34),
    }
    units = {"ax": "m/s^2", "ay": "m/s^2", "az": "m/s^2", "V": "m/s", "rho": "kg/m^3"}
    return _uniform(cols, c(1), units, path.stem)


def hfb320(path: Path) -> FlightData:
    """The HFB-320 ``hfb320_1_10.asc`` file as a uniform canonical flight (SI, rad)."""
    a = np.loadtxt(path)
    c = lambda k: a[:, k - 1]  # noqa: E731
    cols = {
        "de": c(2), "qbar": c(3), "V": c(5), "alpha": c(6), "theta": c(7), "q": c(8), "qdot": c(9),
        "ax": c(10), "az": c(11), "ay": c(12), "p": c(13), "r": c(14), "pdot": c(15), "rdot": c(16),
        "beta": c(17), "phi": c(18), "da": c(19), "dr": c(20),
    }
    units = {"ax": "m/s^2", "ay": "m/s^2", "az": "m/s^2", "V": "m/s", "qbar": "Pa"}
    return _uniform(cols, c(1), units, path.stem)
