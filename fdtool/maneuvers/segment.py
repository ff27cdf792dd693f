"""The :class:`Segment`: one maneuver (a time range of a flight) with its rating.

Detection (:func:`fdtool.maneuvers.detect_maneuvers`) and manual ranges
(:func:`fdtool.maneuvers.manual_segments`) both end in Segments; estimation and
data compatibility take them as the time ranges to fit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

AXES = ("longitudinal", "lateral")
KINDS = ("doublet", "3-2-1-1", "multisine", "sweep", "pulse", "other", "manual")
RATINGS = ("good", "usable", "poor")


def _json_number(v: Any) -> Any:
    """JSON has no inf/nan: non-finite numbers become None, numpy scalars plain numbers."""
    if v is None or isinstance(v, (bool, str, int)):
        return v
    if hasattr(v, "__float__"):
        f = float(v)
        return f if math.isfinite(f) else None
    return v


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, (int, float)):
        return _jsonable(obj.tolist())
    return _json_number(obj)


@dataclass(frozen=True)
class Segment:
    """One maneuver of a flight.

    Attributes
    ----------
    t_start, t_end : float
        Time range, s from the flight start (the flight's time base).
    axis : {"longitudinal", "lateral"}
        Axis that was excited (lateral means lateral-directional).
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
        if self.axis not in AXES:
            raise ValueError(f"segment axis must be one of {AXES}, got {self.axis!r}")
        if self.kind not in KINDS:
            raise ValueError(f"segment kind must be one of {KINDS}, got {self.kind!r}")
        if self.rating not in RATINGS:
            raise ValueError(f"segment rating must be one of {RATINGS}, got {self.rating!r}")
        object.__setattr__(self, "controls", tuple(self.controls))
        object.__setattr__(self, "t_start", float(self.t_start))
        object.__setattr__(self, "t_end", float(self.t_end))

    @property
    def duration(self) -> float:
        """``t_end - t_start``, s."""
        return self.t_end - self.t_start

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (non-finite numbers become ``None``)."""
        return _jsonable({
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
            t_start=float(d["t_start"]), t_end=float(d["t_end"]), axis=str(d["axis"]), kind=str(d["kind"]),
            controls=tuple(d.get("controls", ())), rating=str(d.get("rating", "poor")),
            snr=num("snr", 0.0), max_corr=num("max_corr", 0.0), dominant_freq_hz=num("dominant_freq_hz", 0.0),
            condition_number=num("condition_number", math.inf), evidence=dict(d.get("evidence", {})),
            predicted_stderr={k: (math.inf if v is None else float(v))
                              for k, v in dict(d.get("predicted_stderr", {})).items()},
        )
