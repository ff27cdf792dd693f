"""International Standard Atmosphere (troposphere and lower stratosphere), SI units."""

from __future__ import annotations

import numpy as np

R_AIR = 287.05287  # J/(kg K)
GAMMA = 1.4
T0 = 288.15  # K
P0 = 101325.0  # Pa
RHO0 = 1.225  # kg/m^3
LAPSE = 0.0065  # K/m
H_TROP = 11000.0  # m
G0 = 9.80665


def isa(h_m: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Temperature (K), pressure (Pa) and density (kg/m^3) at geopotential altitude ``h_m`` (m).

    Valid from sea level to 20 km (isothermal above 11 km).
    """
    h = np.asarray(h_m, dtype=np.float64)
    t_trop = T0 - LAPSE * np.minimum(h, H_TROP)
    p_trop = P0 * (t_trop / T0) ** (G0 / (LAPSE * R_AIR))
    p = np.where(h <= H_TROP, p_trop, p_trop * np.exp(-G0 * (h - H_TROP) / (R_AIR * t_trop)))
    rho = p / (R_AIR * t_trop)
    return t_trop, p, rho


def density(h_m: np.ndarray | float) -> np.ndarray:
    """Air density, kg/m^3, at altitude ``h_m`` (m)."""
    return isa(h_m)[2]


def speed_of_sound(h_m: np.ndarray | float) -> np.ndarray:
    """Speed of sound, m/s, at altitude ``h_m`` (m)."""
    return np.sqrt(GAMMA * R_AIR * isa(h_m)[0])
