"""fdtool's one vocabulary: axes, controls, default models, thresholds and the :class:`Segment`.

Every stage takes these names from here, so that "the lateral controls", "the
collinearity limit" or "a maneuver" mean the same thing in maneuver detection,
data compatibility, estimation, the report and the plots.  Channel names are the
canonical ones of :mod:`fdtool.channels` (SI units, radians; body axes x forward,
y right, z down).

A maneuver is always a :class:`Segment`.  Where a time range arrives in another
form (a ``(t_start, t_end)`` pair from ``--segment`` or a settings file, a mapping
from ``maneuvers.json``) it is converted once, at that edge, by :func:`as_segment`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from ._json import jsonable

#: the two axes of a rigid aircraft's small-perturbation motion ("lateral" is lateral-directional)
AXES: tuple[str, ...] = ("longitudinal", "lateral")

#: control surfaces of each axis (split surfaces count for their axis: a failed aircraft is flown
#: on the healthy side), rad
AXIS_CONTROLS: dict[str, tuple[str, ...]] = {
    "longitudinal": ("de", "de_left", "de_right"),
    "lateral": ("da", "dr", "da_left", "da_right", "dstab"),
}
#: every control channel an analysis can use; at least one must be mapped
CONTROLS: tuple[str, ...] = AXIS_CONTROLS["longitudinal"] + AXIS_CONTROLS["lateral"]

#: body rates whose motion shows that an axis was excited, rad/s
AXIS_RATES: dict[str, tuple[str, ...]] = {"longitudinal": ("q",), "lateral": ("p", "r")}
#: response channels of each axis (signal-to-noise and spectra of maneuver detection)
AXIS_RESPONSES: dict[str, tuple[str, ...]] = {"longitudinal": ("alpha", "q", "az"), "lateral": ("beta", "p", "r", "ay")}
#: attitude angle of each axis, rad (evidence and plots)
AXIS_ATTITUDE: dict[str, tuple[str, ...]] = {"longitudinal": ("theta",), "lateral": ("phi",)}
#: regressors of each axis's default coefficient models (besides the bias ``_0``)
AXIS_REGRESSORS: dict[str, tuple[str, ...]] = {"longitudinal": ("alpha", "q", "de"),
                                               "lateral": ("beta", "p", "r", "da", "dr")}
#: nondimensional force and moment coefficients of each axis
AXIS_COEFFICIENTS: dict[str, tuple[str, ...]] = {"longitudinal": ("CX", "CZ", "CL", "CD", "Cm"),
                                                 "lateral": ("CY", "Cl", "Cn")}
#: coefficient models fitted when none is named, per excited axis (``estimation.models = []``)
DEFAULT_MODELS: dict[str, tuple[str, ...]] = {"longitudinal": ("CZ", "CX", "Cm"), "lateral": ("CY", "Cl", "Cn")}
#: coefficient models whose reachable standard errors maneuver detection predicts per segment
RATED_MODELS: dict[str, tuple[str, ...]] = {"longitudinal": ("Cm", "CZ"), "lateral": ("Cl", "Cn")}

#: canonical channels every identification needs (rates, specific forces, air data); the controls
#: are checked apart (any one of :data:`CONTROLS` will do)
REQUIRED_CHANNELS: tuple[str, ...] = ("p", "q", "r", "ax", "ay", "az", "V", "alpha")

#: |r| between two regressors at or above which they are collinear (seed 002; Klein & Morelli):
#: a maneuver is rated poor, a fit warns that the two derivatives may be poorly separated
COLLINEAR_R = 0.9
#: R² below which a fit is reported as poor
POOR_R2 = 0.5

#: SI unit of the states, inputs and outputs of the dynamic models (accommodation, plots)
QUANTITY_UNITS: dict[str, str] = {
    "v": "m/s", "u": "m/s", "V": "m/s", "p": "rad/s", "q": "rad/s", "r": "rad/s",
    "phi": "rad", "theta": "rad", "psi": "rad", "alpha": "rad", "beta": "rad", "gamma": "rad",
    "da": "rad", "dr": "rad", "de": "rad", "de_left": "rad", "de_right": "rad", "dstab": "rad",
    "da_left": "rad", "da_right": "rad", "df": "rad", "throttle": "1", "thrust": "N", "thrust_diff": "N",
    "thrust_left": "N", "thrust_right": "N",
}


def unit_of(name: str) -> str:
    """SI unit of a state, input or output name (:data:`QUANTITY_UNITS`; "" when the vocabulary does not know it)."""
    return QUANTITY_UNITS.get(name, "")


#: input types a maneuver is recognised as; ``"manual"`` for ranges the user gave
KINDS: tuple[str, ...] = ("doublet", "3-2-1-1", "multisine", "sweep", "pulse", "other", "manual")
#: maneuver ratings, best first
RATINGS: tuple[str, ...] = ("good", "usable", "poor")


@dataclass(frozen=True)
class Segment:
    """One maneuver of a flight: a time range, the axis it excites and its rating.

    Attributes
    ----------
    t_start, t_end : float
        Time range, s from the flight start (the flight's time base).
    axis : {"longitudinal", "lateral", ""}
        Axis that was excited (lateral means lateral-directional).  ``""`` only for a
        manual range whose axis nobody has looked at yet (:meth:`from_range`): the
        estimator then fits the axes its data excite.
    kind : {"doublet", "3-2-1-1", "multisine", "sweep", "pulse", "other", "manual"}
        Input type recognised from the shape of the main control signal;
        ``"manual"`` for ranges given by the user.
    controls : tuple of str
        Canonical names of the controls that were moved (``"de"``, ``"da"``, ``"dr"``).
    rating : {"good", "usable", "poor"}
        How much the segment can tell an estimator; the numbers behind it are in
        ``evidence``.
    snr : float
        Signal-to-noise ratio of the response (largest over the axis's response
        channels, RMS of the excursion from trim over the noise standard deviation).
    max_corr : float
        Largest |r| between two regressors of the axis's default models.
    dominant_freq_hz : float
        Frequency of the largest excess power of the response, Hz (0 when no
        frequency rises above the noise).
    condition_number : float
        Condition number of the regressors' correlation matrix (1 = orthogonal).
    evidence : mapping
        The numbers behind the rating: per-channel SNR, correlation sum, band
        power fraction, the criteria passed and failed, etc.
    predicted_stderr : mapping of str to float
        Parameter name → standard error an equation-error fit of the default
        model could reach on this segment (``inf`` when the regressor was not
        excited; empty when the aircraft geometry or air data are missing).
    """

    t_start: float
    t_end: float
    axis: str
    kind: str
    controls: tuple[str, ...] = ()
    rating: str = "poor"
    snr: float = 0.0
    max_corr: float = 0.0
    dominant_freq_hz: float = 0.0
    condition_number: float = math.inf
    evidence: Mapping[str, Any] = field(default_factory=dict)
    predicted_stderr: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.t_end > self.t_start:
            raise ValueError(f"segment t_end ({self.t_end}) must be after t_start ({self.t_start})")
        if self.axis not in AXES and not (self.axis == "" and self.kind == "manual"):
            raise ValueError(f"segment axis must be one of {AXES}, got {self.axis!r}")
        if self.kind not in KINDS:
            raise ValueError(f"segment kind must be one of {KINDS}, got {self.kind!r}")
        if self.rating not in RATINGS:
            raise ValueError(f"segment rating must be one of {RATINGS}, got {self.rating!r}")
        object.__setattr__(self, "controls", tuple(self.controls))
        object.__setattr__(self, "t_start", float(self.t_start))
        object.__setattr__(self, "t_end", float(self.t_end))

    @classmethod
    def from_range(cls, t_start: float, t_end: float) -> "Segment":
        """A manual range not yet looked at: ``kind="manual"``, ``axis=""``, rated usable (s)."""
        return cls(float(t_start), float(t_end), axis="", kind="manual", rating="usable")

    @property
    def duration(self) -> float:
        """``t_end - t_start``, s."""
        return self.t_end - self.t_start

    @property
    def range(self) -> tuple[float, float]:
        """``(t_start, t_end)``, s."""
        return self.t_start, self.t_end

    @property
    def detected(self) -> bool:
        """Found by maneuver detection (its estimation window may take in the free response)."""
        return self.kind != "manual"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (non-finite numbers become ``None``)."""
        return jsonable({
            "t_start": self.t_start,
            "t_end": self.t_end,
            "axis": self.axis,
            "kind": self.kind,
            "controls": list(self.controls),
            "rating": self.rating,
            "snr": self.snr,
            "max_corr": self.max_corr,
            "dominant_freq_hz": self.dominant_freq_hz,
            "condition_number": self.condition_number,
            "evidence": dict(self.evidence),
            "predicted_stderr": dict(self.predicted_stderr),
        })

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Segment":
        """Inverse of :meth:`to_dict` (``None`` numbers come back as ``inf`` or 0)."""
        def num(key: str, default: float) -> float:
            v = d.get(key)
            return default if v is None else float(v)

        return cls(
            t_start=float(d["t_start"]), t_end=float(d["t_end"]), axis=str(d.get("axis", "")),
            kind=str(d.get("kind", "manual")), controls=tuple(d.get("controls", ())),
            rating=str(d.get("rating", "poor")), snr=num("snr", 0.0), max_corr=num("max_corr", 0.0),
            dominant_freq_hz=num("dominant_freq_hz", 0.0), condition_number=num("condition_number", math.inf),
            evidence=dict(d.get("evidence", {})),
            predicted_stderr={k: (math.inf if v is None else float(v))
                              for k, v in dict(d.get("predicted_stderr", {})).items()},
        )


def as_segment(x: Any) -> Segment:
    """The one conversion of a time range to a :class:`Segment` (at the edges: CLI, settings, JSON).

    Parameters
    ----------
    x : Segment, mapping or (float, float)
        A Segment (returned as is), a :meth:`Segment.to_dict` mapping, or a
        ``(t_start, t_end)`` pair in s (a manual range, :meth:`Segment.from_range`).

    Raises
    ------
    ValueError
        Not a time range, or an empty one (end not after start).
    """
    if isinstance(x, Segment):
        return x
    if isinstance(x, Mapping):
        return Segment.from_dict(x)
    try:
        a, b = (float(v) for v in x)
    except (TypeError, ValueError):
        raise ValueError(f"segment {x!r} is not a (t_start, t_end) pair") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise ValueError(f"segment {a:g}:{b:g} s must have finite times")
    if not b > a:
        raise ValueError(f"segment {a:g}:{b:g} s is empty (end must be after start)")
    return Segment.from_range(a, b)


__all__ = ["AXES", "AXIS_ATTITUDE", "AXIS_COEFFICIENTS", "AXIS_CONTROLS", "AXIS_RATES", "AXIS_REGRESSORS",
           "AXIS_RESPONSES", "COLLINEAR_R", "CONTROLS", "DEFAULT_MODELS", "KINDS", "POOR_R2", "QUANTITY_UNITS",
           "RATED_MODELS", "RATINGS", "REQUIRED_CHANNELS", "Segment", "as_segment", "unit_of"]
