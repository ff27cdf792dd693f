"""Has a simulated flight left its flight condition?  Bounds on airspeed, altitude and attitude.

The derivatives in a truth file hold at one flight condition (the trim airspeed
and altitude: dynamic pressure, Mach number, density).  A flight that wanders far
from it (an open-loop aircraft with a divergent mode, a failure, too large an
input) no longer obeys them, and a flight that rolls past 60° or pitches 30°
from its trim attitude has left the small-perturbation world its model
describes.  :func:`find_departure` finds the first sample beyond
:class:`Envelope`'s bounds; the simulator records it in the truth file
(``departure``) and warns (:class:`~fdtool.errors.DataQualityWarning`).

Default bounds (stated, and checked on the reference aircraft): airspeed within
10 % of trim (dynamic pressure within about 20 %); altitude within 1000 m of trim
(ISA density within about 10 % at the reference aircraft's altitudes) and above
0 m (the atmosphere's sea level: below it the aircraft has crashed); bank angle
within 60°; pitch attitude within 30° of trim.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Mapping

import numpy as np

from ..errors import ConfigError


@dataclass(frozen=True)
class Envelope:
    """Bounds of the flight condition of a simulated flight.

    Attributes
    ----------
    airspeed_frac : float
        Largest |V − V₀| / V₀ (fraction).
    altitude_m : float
        Largest |h − h₀|, m; the altitude must also stay above 0 m.
    bank_deg : float
        Largest |φ|, deg.
    pitch_deg : float
        Largest |θ − θ₀|, deg.
    """

    airspeed_frac: float = 0.10
    altitude_m: float = 1000.0
    bank_deg: float = 60.0
    pitch_deg: float = 30.0

    def __post_init__(self) -> None:
        for k, v in asdict(self).items():
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise ConfigError(f"envelope: {k} must be a positive number, got {v!r}")

    @classmethod
    def from_value(cls, value: "Envelope | Mapping[str, float] | None") -> "Envelope":
        """An envelope from itself, a mapping of its fields (``{"altitude_m": 300}``) or None (defaults).

        Raises
        ------
        ConfigError
            For an unknown key or a bound that is not a positive number.
        """
        if value is None:
            return cls()
        if isinstance(value, cls):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"envelope must be a mapping of bounds or an Envelope, got {type(value).__name__}")
        fields = set(cls.__dataclass_fields__)
        unknown = sorted(set(value) - fields)
        if unknown:
            raise ConfigError(f"envelope: unknown bound {unknown[0]!r} (known: {', '.join(sorted(fields))})")
        return cls(**{k: value[k] for k in value})

    def to_dict(self) -> dict[str, float]:
        """JSON-ready form (the truth file's ``envelope``)."""
        return {k: float(v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class Departure:
    """The first time a flight was outside its :class:`Envelope`.

    Attributes
    ----------
    t_s : float
        Time of the first sample outside the bounds, s.
    channel : str
        ``"V"``, ``"h"``, ``"phi"`` or ``"theta"``.
    value, trim, bound : float
        The channel's value then, its trim value and the bound crossed (SI: m/s, m, rad).
    """

    t_s: float
    channel: str
    value: float
    trim: float
    bound: float

    def message(self, flight_id: str) -> str:
        """One line for the warning and the truth file."""
        what = {
            "V": lambda: f"airspeed {self.value:.1f} m/s, more than {self.bound:.1f} m/s from trim {self.trim:.1f} m/s",
            "h": lambda: (f"altitude {self.value:.0f} m, more than {self.bound:.0f} m from trim {self.trim:.0f} m"
                          if self.value >= 0 else f"altitude {self.value:.0f} m, below 0 m"),
            "phi": lambda: f"bank angle {math.degrees(self.value):.1f} deg, beyond ±{math.degrees(self.bound):.0f} deg",
            "theta": lambda: (f"pitch attitude {math.degrees(self.value):.1f} deg, more than "
                              f"{math.degrees(self.bound):.0f} deg from trim {math.degrees(self.trim):.1f} deg"),
        }[self.channel]()
        return f"{flight_id}: simulated flight left its flight condition at t = {self.t_s:.2f} s ({what})"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the truth file's ``departure``)."""
        return {"t_s": self.t_s, "channel": self.channel, "value": self.value, "trim": self.trim,
                "bound": self.bound}


def find_departure(
    t: np.ndarray, V: np.ndarray, h: np.ndarray, phi: np.ndarray, theta: np.ndarray,
    V0: float, h0: float, theta0: float, envelope: Envelope,
) -> Departure | None:
    """The first sample outside ``envelope`` (None when the flight stays inside).

    Parameters
    ----------
    t : numpy.ndarray
        Time, s.
    V, h, phi, theta : numpy.ndarray
        True airspeed (m/s), altitude (m), bank angle and pitch attitude (rad).
    V0, h0, theta0 : float
        Trim airspeed (m/s), altitude (m) and pitch attitude (rad).
    envelope : Envelope
        The bounds.

    Returns
    -------
    Departure or None
        A non-finite value (a diverged state) counts as outside.
    """
    checks = (
        ("V", V, V0, envelope.airspeed_frac * V0),
        ("h", h, h0, envelope.altitude_m),
        ("phi", phi, 0.0, math.radians(envelope.bank_deg)),
        ("theta", theta, theta0, math.radians(envelope.pitch_deg)),
    )
    first: Departure | None = None
    for name, x, x0, bound in checks:
        x = np.asarray(x, dtype=float)
        out = ~(np.abs(x - x0) <= bound)  # NaN counts as outside
        if name == "h":
            out |= x < 0.0
        if np.any(out):
            i = int(np.argmax(out))
            if first is None or t[i] < first.t_s:
                first = Departure(float(t[i]), name, float(x[i]), float(x0), float(bound))
    return first
