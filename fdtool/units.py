"""Unit parsing and conversion to SI.

fdtool works in SI units and radians inside.  Units are written as strings as
logs and configs spell them (``"deg/s"``, ``"ft"``, ``"kt"``, ``"g"``, ``"psf"``,
``"m/s^2"``); :func:`parse_unit` turns such a string into an affine map
``si = scale * value + offset`` and the SI unit it lands in.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError

G0 = 9.80665  # standard gravity, m/s^2
FT = 0.3048  # m
LBF = 4.4482216152605  # N
SLUG = 14.593902937  # kg
KT = 1852.0 / 3600.0  # m/s


@dataclass(frozen=True)
class Unit:
    """An affine conversion ``si = scale * value + offset``.

    Attributes
    ----------
    name : str
        The unit as written in the source.
    si : str
        The SI unit the values land in (``"rad"``, ``"m/s"``, ``"1"``, ...).
    scale, offset : float
        Conversion coefficients.
    """

    name: str
    si: str
    scale: float = 1.0
    offset: float = 0.0

    def to_si(self, values: np.ndarray) -> np.ndarray:
        """Convert ``values`` (in this unit) to SI, as float64."""
        v = np.asarray(values, dtype=np.float64)
        if self.scale == 1.0 and self.offset == 0.0:
            return v
        return v * self.scale + self.offset

    def from_si(self, values: np.ndarray) -> np.ndarray:
        """Convert SI ``values`` back to this unit."""
        return (np.asarray(values, dtype=np.float64) - self.offset) / self.scale


_DEG = np.pi / 180.0

# name -> (si unit, scale, offset).  Keys are in normalised spelling (see _normalise).
_UNITS: dict[str, tuple[str, float, float]] = {
    # dimensionless
    "1": ("1", 1.0, 0.0),
    "": ("1", 1.0, 0.0),
    "-": ("1", 1.0, 0.0),
    "%": ("1", 0.01, 0.0),
    "percent": ("1", 0.01, 0.0),
    "frac": ("1", 1.0, 0.0),
    "count": ("1", 1.0, 0.0),
    "bool": ("1", 1.0, 0.0),
    "pwm": ("us", 1.0, 0.0),
    # time
    "s": ("s", 1.0, 0.0),
    "sec": ("s", 1.0, 0.0),
    "ms": ("s", 1e-3, 0.0),
    "us": ("s", 1e-6, 0.0),
    "ns": ("s", 1e-9, 0.0),
    "min": ("s", 60.0, 0.0),
    "h": ("s", 3600.0, 0.0),
    # angle
    "rad": ("rad", 1.0, 0.0),
    "deg": ("rad", _DEG, 0.0),
    "crad": ("rad", 0.01, 0.0),
    "cdeg": ("rad", 0.01 * _DEG, 0.0),
    # angular rate
    "rad/s": ("rad/s", 1.0, 0.0),
    "deg/s": ("rad/s", _DEG, 0.0),
    "rpm": ("rad/s", 2.0 * np.pi / 60.0, 0.0),
    "hz": ("1/s", 1.0, 0.0),
    "1/s": ("1/s", 1.0, 0.0),
    # angular acceleration
    "rad/s^2": ("rad/s^2", 1.0, 0.0),
    "deg/s^2": ("rad/s^2", _DEG, 0.0),
    # length
    "m": ("m", 1.0, 0.0),
    "km": ("m", 1000.0, 0.0),
    "cm": ("m", 0.01, 0.0),
    "mm": ("m", 1e-3, 0.0),
    "ft": ("m", FT, 0.0),
    "in": ("m", 0.0254, 0.0),
    "nmi": ("m", 1852.0, 0.0),
    # speed
    "m/s": ("m/s", 1.0, 0.0),
    "km/h": ("m/s", 1.0 / 3.6, 0.0),
    "ft/s": ("m/s", FT, 0.0),
    "ft/min": ("m/s", FT / 60.0, 0.0),
    "kt": ("m/s", KT, 0.0),
    "mph": ("m/s", 1609.344 / 3600.0, 0.0),
    # acceleration
    "m/s^2": ("m/s^2", 1.0, 0.0),
    "ft/s^2": ("m/s^2", FT, 0.0),
    "g": ("m/s^2", G0, 0.0),
    # pressure
    "pa": ("Pa", 1.0, 0.0),
    "hpa": ("Pa", 100.0, 0.0),
    "kpa": ("Pa", 1000.0, 0.0),
    "mbar": ("Pa", 100.0, 0.0),
    "bar": ("Pa", 1e5, 0.0),
    "psf": ("Pa", LBF / FT**2, 0.0),
    "lbf/ft^2": ("Pa", LBF / FT**2, 0.0),
    "psi": ("Pa", LBF / 0.0254**2, 0.0),
    "inhg": ("Pa", 3386.389, 0.0),
    # mass, force, density, inertia
    "kg": ("kg", 1.0, 0.0),
    "g_mass": ("kg", 1e-3, 0.0),
    "lb": ("kg", 0.45359237, 0.0),
    "lbm": ("kg", 0.45359237, 0.0),
    "slug": ("kg", SLUG, 0.0),
    "n": ("N", 1.0, 0.0),
    "kn": ("N", 1000.0, 0.0),
    "lbf": ("N", LBF, 0.0),
    "kg/m^3": ("kg/m^3", 1.0, 0.0),
    "slug/ft^3": ("kg/m^3", SLUG / FT**3, 0.0),
    "kg*m^2": ("kg*m^2", 1.0, 0.0),
    "slug*ft^2": ("kg*m^2", SLUG * FT**2, 0.0),
    "m^2": ("m^2", 1.0, 0.0),
    "ft^2": ("m^2", FT**2, 0.0),
    # temperature
    "k": ("K", 1.0, 0.0),
    "degc": ("K", 1.0, 273.15),
    "c": ("K", 1.0, 273.15),
    "degf": ("K", 5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0),
    # electrical (for completeness of UAV logs)
    "v": ("V", 1.0, 0.0),
    "a": ("A", 1.0, 0.0),
    "mah": ("C", 3.6, 0.0),
    "w": ("W", 1.0, 0.0),
    "tesla": ("T", 1.0, 0.0),
    "gauss": ("T", 1e-4, 0.0),
}

_ALIASES = {
    "radians": "rad", "radian": "rad", "degree": "deg", "degrees": "deg", "°": "deg",
    "rad/sec": "rad/s", "rps": "rad/s", "deg/sec": "deg/s", "dps": "deg/s", "°/s": "deg/s",
    "rad/s2": "rad/s^2", "rad/s**2": "rad/s^2", "rad/sec^2": "rad/s^2", "rad/sec2": "rad/s^2",
    "deg/s2": "deg/s^2", "deg/s**2": "deg/s^2", "deg/sec^2": "deg/s^2", "deg/sec2": "deg/s^2",
    "m/s2": "m/s^2", "m/s**2": "m/s^2", "m/sec^2": "m/s^2", "mps2": "m/s^2", "m/sec2": "m/s^2",
    "ft/s2": "ft/s^2", "ft/s**2": "ft/s^2", "ft/sec^2": "ft/s^2", "ft/sec2": "ft/s^2",
    "mps": "m/s", "m/sec": "m/s", "fps": "ft/s", "ft/sec": "ft/s", "kts": "kt", "knot": "kt",
    "knots": "kt", "kn_speed": "kt", "kph": "km/h", "kmh": "km/h",
    "feet": "ft", "foot": "ft", "meter": "m", "meters": "m", "metre": "m", "metres": "m",
    "second": "s", "seconds": "s", "secs": "s", "µs": "us", "usec": "us", "msec": "ms", "nsec": "ns",
    "lb/ft^2": "psf", "lbf/ft2": "psf", "lb/ft2": "psf", "pascal": "pa",
    "kg/m3": "kg/m^3", "kg/m**3": "kg/m^3", "slug/ft3": "slug/ft^3", "slugs/ft^3": "slug/ft^3",
    "kgm^2": "kg*m^2", "kg.m^2": "kg*m^2", "kg m^2": "kg*m^2", "kgm2": "kg*m^2",
    "slug ft^2": "slug*ft^2", "slug.ft^2": "slug*ft^2", "slugft2": "slug*ft^2", "slug*ft2": "slug*ft^2",
    "m2": "m^2", "ft2": "ft^2", "°c": "degc", "°k": "k", "°f": "degf", "celsius": "degc",
    "kelvin": "k", "newton": "n", "newtons": "n", "slugs": "slug", "lbs": "lb",
    "g's": "g", "gs": "g", "gee": "g", "nd": "1", "none": "1", "unitless": "1", "dimensionless": "1",
    "ratio": "1", "norm": "1", "normalized": "1",
}


def _normalise(name: str) -> str:
    s = name.strip().lower().replace(" ", "").replace("**", "^")
    s = s.replace("sec^2", "s^2")
    return s


def parse_unit(name: str | None) -> Unit:
    """Parse a unit string.

    Parameters
    ----------
    name : str or None
        The unit as written (case-insensitive; ``None`` and ``""`` mean dimensionless).

    Returns
    -------
    Unit
        The conversion to SI.

    Raises
    ------
    ConfigError
        If the unit is not known; the message names it.
    """
    if name is None:
        return Unit("", "1")
    raw = str(name)
    key = _normalise(raw)
    key = _ALIASES.get(key, _ALIASES.get(raw.strip().lower(), key))
    if key not in _UNITS:
        # 'g' as a mass is never what a flight log means; try a plain 'X^2' spelling like m/s2 handled above.
        m = re.fullmatch(r"(.+?)(\d)$", key)
        if m and f"{m.group(1)}^{m.group(2)}" in _UNITS:
            key = f"{m.group(1)}^{m.group(2)}"
        else:
            raise ConfigError(f"unknown unit {raw!r}")
    si, scale, offset = _UNITS[key]
    return Unit(raw, si, scale, offset)


def is_known_unit(name: str | None) -> bool:
    """True when :func:`parse_unit` understands ``name``."""
    try:
        parse_unit(name)
    except ConfigError:
        return False
    return True


def to_si(values: np.ndarray, unit: str | None) -> tuple[np.ndarray, str]:
    """Convert ``values`` in ``unit`` to SI; return ``(values_si, si_unit)``."""
    u = parse_unit(unit)
    return u.to_si(values), u.si


def human_unit(unit: str) -> tuple[float, str]:
    """Factor and unit to show an SI quantity to a person: degrees for rad and rad/s, else as it is."""
    if unit == "rad":
        return 180.0 / np.pi, "deg"
    if unit == "rad/s":
        return 180.0 / np.pi, "deg/s"
    return 1.0, unit


def convert(values: np.ndarray, from_unit: str, to_unit: str) -> np.ndarray:
    """Convert between two units of the same SI dimension.

    Raises
    ------
    ConfigError
        If the units are of different dimensions.
    """
    a, b = parse_unit(from_unit), parse_unit(to_unit)
    if a.si != b.si:
        raise ConfigError(f"cannot convert {from_unit!r} ({a.si}) to {to_unit!r} ({b.si})")
    return b.from_si(a.to_si(values))
