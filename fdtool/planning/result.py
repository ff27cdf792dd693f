"""What a plan says: :class:`Plan` and its parts (frozen), with a JSON-ready form and a text summary."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from .maneuvers import Maneuver
from .settings import PlanSettings


def _num(x: Any) -> Any:
    """A float for JSON: None for NaN or infinite."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


@dataclass(frozen=True)
class Prediction:
    """One derivative: today's standard error and the predicted ones.

    Attributes
    ----------
    name : str
        Derivative (``Cn_r``).
    model : str
        Model it belongs to.
    unit : str
        Its unit.
    value : float
        Today's estimate.
    today : float
        Today's standard error (inf: not determined yet).
    planned : float
        Predicted after the planned maneuvers, fitted with the flights flown.
    reference : float
        Predicted after the default doublet set repeated to at least the plan's length instead.
    goal : float
        The σ goal (NaN when the derivative is not a target).
    target : bool
    """

    name: str
    model: str
    unit: str
    value: float
    today: float
    planned: float
    reference: float
    goal: float = math.nan
    target: bool = False

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {"parameter": self.name, "model": self.model, "unit": self.unit, "value": _num(self.value),
                "stderr_today": _num(self.today), "stderr_planned": _num(self.planned),
                "stderr_reference": _num(self.reference), "goal": _num(self.goal), "target": self.target}


@dataclass(frozen=True)
class Candidate:
    """A maneuver considered, repeated to fill the plan's length.

    Attributes
    ----------
    label, kind : str
        Description and kind (``multisine``, ``doublet``, ``3-2-1-1``, ``sweep``).
    controls : tuple of str
    unit_duration_s : float
        One maneuver from trim to trim, s.
    repeats : int
        How many are flown.
    criterion : float
        The criterion with the design weights (the flights' own coloured-residual ratios).
    criterion_final : float
        With the simulated analysis' ratios (NaN when not analysed).
    target_stderr : mapping
        Predicted σ of each target (the final ones when analysed).
    peaks : mapping
        Largest control perturbation, rad.
    response_peaks : mapping
        Largest predicted state perturbation (rad, rad/s).
    scale : float
        Factor applied to meet the response limits (1: the amplitude limits bind).
    reference : bool
        The default doublet set compared with.
    """

    label: str
    kind: str
    controls: tuple[str, ...]
    unit_duration_s: float
    repeats: int
    criterion: float
    criterion_final: float = math.nan
    target_stderr: Mapping[str, float] = field(default_factory=dict)
    peaks: Mapping[str, float] = field(default_factory=dict)
    response_peaks: Mapping[str, float] = field(default_factory=dict)
    scale: float = 1.0
    reference: bool = False

    @property
    def duration_s(self) -> float:
        """Flight time of the repeats, s."""
        return self.unit_duration_s * self.repeats

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (angles in rad)."""
        return {"label": self.label, "kind": self.kind, "controls": list(self.controls),
                "unit_duration_s": self.unit_duration_s, "repeats": self.repeats, "duration_s": self.duration_s,
                "criterion": _num(self.criterion), "criterion_final": _num(self.criterion_final),
                "target_stderr": {k: _num(v) for k, v in self.target_stderr.items()},
                "peaks_rad": {k: _num(v) for k, v in self.peaks.items()},
                "response_peaks": {k: _num(v) for k, v in self.response_peaks.items()},
                "scale": _num(self.scale), "reference": self.reference}


@dataclass(frozen=True)
class Plan:
    """What to fly next, and what it is predicted to give.

    Attributes
    ----------
    targets : tuple of str
        The derivatives the design minimises the standard errors of.
    goals : mapping of str to float
        σ goal of each target (its unit).
    goal_text : str
        The goal as given (``"10 %"`` of each estimate, or an absolute σ).
    criterion : str
        ``"D"`` or ``"A"``.
    max_duration_s : float
        Longest flight time of the planned maneuvers, s.
    maneuver : Maneuver
        The best maneuver (one unit, trim to trim).
    repeats : int
        How many of it are planned (within ``max_duration_s``).
    predictions : tuple of Prediction
        Every derivative of the planned axes' models.
    goal_repeats : int or None
        Repeats of the maneuver that reach every target's goal (with the flights
        flown; 0 when met today; None when the maneuver cannot).
    reference : Candidate
        The default doublet set repeated to at least the plan's length, as predicted.
    reference_maneuver : Maneuver
        Its unit.
    candidates : tuple of Candidate
        Every maneuver considered, best first.
    amplitudes : mapping
        Peak excitation per control, rad, and where it came from (``amplitude_sources``).
    amplitude_sources : mapping
    response_limits : mapping
        State limits in force (rad, rad/s).
    response_source : str
        Where they come from (``"settings"``, ``"largest perturbation flown"``, ``"none"``).
    colour : str
        How the predicted σ were corrected for coloured residuals.
    identified : tuple of str
        Derivatives of the design model taken from the results.
    from_config : tuple of str
        Derivatives of the planned axes taken from the aircraft config.
    sources : tuple of str
        The results planned from.
    aircraft : str
        Aircraft config.
    condition : mapping
        Flight condition the model holds at (config).
    notes, warnings : tuple of str
        What a reader should know; what may make the prediction wrong.
    settings : PlanSettings
    """

    targets: tuple[str, ...]
    goals: Mapping[str, float]
    goal_text: str
    criterion: str
    max_duration_s: float
    maneuver: Maneuver
    repeats: int
    predictions: tuple[Prediction, ...]
    goal_repeats: int | None
    reference: Candidate
    reference_maneuver: Maneuver
    candidates: tuple[Candidate, ...]
    amplitudes: Mapping[str, float]
    amplitude_sources: Mapping[str, str]
    response_limits: Mapping[str, float]
    response_source: str
    colour: str
    identified: tuple[str, ...]
    from_config: tuple[str, ...]
    sources: tuple[str, ...]
    aircraft: str
    condition: Mapping[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    settings: PlanSettings = field(default_factory=PlanSettings)

    @property
    def duration_s(self) -> float:
        """Flight time of the planned maneuvers, s."""
        return self.maneuver.duration_s * self.repeats

    @property
    def goal_time_s(self) -> float | None:
        """Flight time that reaches the goal, s (None: not reachable with this maneuver)."""
        return None if self.goal_repeats is None else self.goal_repeats * self.maneuver.duration_s

    @property
    def best(self) -> Candidate:
        """The chosen candidate."""
        return self.candidates[0]

    def prediction(self, name: str) -> Prediction:
        """The prediction of derivative ``name``."""
        for p in self.predictions:
            if p.name == name:
                return p
        raise KeyError(name)

    def summary(self) -> str:
        """A few lines for the terminal."""
        b = self.best
        lines = [f"plan: {self.repeats} x {b.label} on {', '.join(self.maneuver.controls)} "
                 f"({self.maneuver.duration_s:.1f} s each, {self.duration_s:.0f} s in all; "
                 f"{self.criterion}-optimal for {', '.join(self.targets)})"]
        lines.append(f"{'parameter':<12}{'value':>11}{'σ today':>11}{'σ planned':>11}{'σ doublets':>11}{'goal':>10}")
        for p in self.predictions:
            if not p.target:
                continue
            lines.append(f"{p.name:<12}{p.value:>11.4g}{p.today:>11.3g}{p.planned:>11.3g}{p.reference:>11.3g}"
                         f"{p.goal:>10.3g}")
        if self.goal_repeats is None:
            lines.append("goal: not reachable by repeating this maneuver (a target gets no information from it)")
        elif self.goal_repeats == 0:
            lines.append("goal: already met by the flights flown")
        else:
            lines.append(f"goal ({self.goal_text}): {self.goal_repeats} x this maneuver, "
                         f"{self.goal_time_s:.0f} s of flight")
        lines.append(f"default doublets, at least as long ({self.reference.repeats} x {self.reference.label}): "
                     f"criterion {self.reference.criterion_final if math.isfinite(self.reference.criterion_final) else self.reference.criterion:.4g}"
                     f" vs {b.criterion_final if math.isfinite(b.criterion_final) else b.criterion:.4g}")
        lines.extend(f"warning: {w}" for w in self.warnings)
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form of everything but the signals (SI units, rad)."""
        from ..version import __version__

        m = self.maneuver
        return {
            "fdtool_version": __version__,
            "targets": list(self.targets),
            "goals": {k: _num(v) for k, v in self.goals.items()},
            "goal_text": self.goal_text,
            "criterion": self.criterion,
            "max_duration_s": self.max_duration_s,
            "maneuver": {"label": m.label, "kind": m.kind, "controls": list(m.controls), "dt_s": m.dt,
                         "duration_s": m.duration_s, "params": {k: _num(v) for k, v in m.params.items()},
                         "peaks_rad": {k: _num(v) for k, v in m.peaks.items()},
                         "inputs": [{"t_start": a, "t_end": b, "controls": list(c)} for a, b, c in m.inputs],
                         "frequencies_hz": {k: [float(x) for x in np.asarray(v)] for k, v in m.frequencies_hz.items()}},
            "repeats": self.repeats,
            "duration_s": self.duration_s,
            "goal_repeats": self.goal_repeats,
            "goal_time_s": self.goal_time_s,
            "predictions": [p.to_dict() for p in self.predictions],
            "reference": self.reference.to_dict(),
            "candidates": [c.to_dict() for c in self.candidates],
            "amplitudes_rad": {k: _num(v) for k, v in self.amplitudes.items()},
            "amplitude_sources": dict(self.amplitude_sources),
            "response_limits": {k: _num(v) for k, v in self.response_limits.items()},
            "response_source": self.response_source,
            "colour": self.colour,
            "identified": list(self.identified),
            "from_config": list(self.from_config),
            "sources": list(self.sources),
            "aircraft": self.aircraft,
            "condition": {k: _num(v) for k, v in self.condition.items()},
            "notes": list(self.notes),
            "warnings": list(self.warnings),
            "settings": {"f_max_hz": self.settings.band_top_hz, "f_min_hz": _num(self.settings.f_min_hz),
                         "lead_s": self.settings.lead_s, "free_response_s": self.settings.free_response_s,
                         "record_lengths_s": list(self.settings.record_lengths_s), "spread": self.settings.spread,
                         "realizations": self.settings.realizations, "seed": self.settings.seed,
                         "fidelity": self.settings.fidelity, "dt_s": self.settings.dt_s},
        }
