"""The results of an accommodation analysis (frozen dataclasses) and their one-line formats."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from .failures import StuckEffector
from .limits import LimitCheck
from .model import LinearModel, unit_of
from .response import Responses
from .uncertainty import Propagated


@dataclass(frozen=True)
class Quantity:
    """A number with its uncertainty.

    Attributes
    ----------
    name : str
        What it is (``dstab``, ``phi``, ``residual_ratio``...).
    value : float
        At the parameter estimates, SI (``unit``).
    stderr : float
        Linearised standard error.
    unit : str
        SI unit.
    low, high : float
        Interval at the analysis' confidence (value ± z σ, linearised).
    sample_std, sample_low, sample_high : float
        Sampling check: standard deviation and percentile interval (NaN without sampling).
    """

    name: str
    value: float
    stderr: float
    unit: str
    low: float
    high: float
    sample_std: float = float("nan")
    sample_low: float = float("nan")
    sample_high: float = float("nan")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (degrees added for angles)."""
        d = {k: getattr(self, k) for k in ("name", "value", "stderr", "unit", "low", "high", "sample_std",
                                            "sample_low", "sample_high")}
        if self.unit in ("rad", "rad/s"):
            for k in ("value", "stderr", "low", "high", "sample_std", "sample_low", "sample_high"):
                d[f"{k}_deg"] = math.degrees(d[k])
        return d


@dataclass(frozen=True)
class MethodAnswer:
    """One method's accommodation.

    Attributes
    ----------
    method : str
        ``"mixer"`` or ``"pi"``.
    commands : tuple of Quantity
        Slow-effector commands, changes from trim.
    trim : tuple of Quantity
        State changes at the steady state the commands give (the new trim for Method 2).
    checks : tuple of LimitCheck
        Absolute commands and trim states against the limits.
    feasible, feasible_confident : bool or None
        Every check passes (by the estimate / by its interval); None without limits.
    accepted : bool
        The method accommodates the failure: mixer residual small and steady state
        within the state limits; PI regulator stable; both feasible where limits exist.
    verdict : str
        One line saying why.
    extra : mapping
        Method-specific numbers: the mixer's ``residual_ratio`` (Quantity) and
        ``residual`` (vector); the regulator's ``K1``, ``K2``, ``eigenvalues``, ``tracked``.
    """

    method: str
    commands: tuple[Quantity, ...]
    trim: tuple[Quantity, ...]
    checks: tuple[LimitCheck, ...]
    feasible: bool | None
    feasible_confident: bool | None
    accepted: bool
    verdict: str
    extra: Mapping[str, Any] = field(default_factory=dict)

    def command(self, name: str) -> Quantity:
        """The command of slow effector ``name``."""
        return next(q for q in self.commands if q.name == name)

    def state(self, name: str) -> Quantity:
        """The steady-state change of state ``name``."""
        return next(q for q in self.trim if q.name == name)


@dataclass(frozen=True)
class ThrustAnswer:
    """The thrust-only check with uncertainties.

    Attributes
    ----------
    inputs, outputs : tuple of str
        Thrust inputs and steering outputs.
    margin : Quantity
        Scaled distance-to-uncontrollability estimate (min over modes).
    mode_margins : tuple of (complex, float)
        Eigenvalue and scaled PBH margin of each mode (estimates).
    controllable, steerable : bool
        See :class:`fdtool.accommodation.thrust.ThrustCheck`.
    gains : tuple of Quantity
        Steady output per unit input, ``<output>/<input>``.
    trim : tuple of Quantity
        Thrust commands that hold the outputs against the failure.
    checks : tuple of LimitCheck
        Those commands against the limits.
    ranges : mapping
        output -> (low Quantity, high Quantity): steady range reachable within the limits.
    can_trim, can_steer : bool or None
        The verdicts (None where the limits needed are missing).
    verdict : str
        One line.
    """

    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    margin: Quantity
    mode_margins: tuple[tuple[complex, float], ...]
    controllable: bool
    steerable: bool
    gains: tuple[Quantity, ...]
    trim: tuple[Quantity, ...]
    checks: tuple[LimitCheck, ...]
    ranges: Mapping[str, tuple[Quantity, Quantity]]
    can_trim: bool | None
    can_steer: bool | None
    verdict: str


@dataclass(frozen=True)
class AccommodationResult:
    """Everything :func:`accommodate` found.

    Attributes
    ----------
    model : LinearModel
        The model at the estimates (with its parameters and covariance).
    failures : tuple of StuckEffector
    slow : tuple of str
        Slow effectors.
    tracked : tuple of str
        Outputs the PI regulator holds.
    Q, R : numpy.ndarray
        Its weights.
    disturbance : tuple of Quantity
        ``B₁u₁`` per state derivative.
    methods : mapping
        ``"mixer"`` / ``"pi"`` -> MethodAnswer (those computed).
    thrust : ThrustAnswer or None
        None when the model has no engine input (``thrust_note`` says so).
    propagated : Propagated
        Every output with its linearised and sampled uncertainty.
    responses : Responses
        Time responses at the estimates.
    settings : mapping
        The analysis options (confidence, samples, seed, estimates, duration...).
    warnings : tuple of str
        "This result may be wrong" messages (nonlinear propagation, failed draws...).
    notes : tuple of str
        What the model builder did (parameters taken from the config...).
    thrust_note : str
    """

    model: LinearModel
    failures: tuple[StuckEffector, ...]
    slow: tuple[str, ...]
    tracked: tuple[str, ...]
    Q: np.ndarray
    R: np.ndarray
    disturbance: tuple[Quantity, ...]
    methods: Mapping[str, MethodAnswer]
    thrust: ThrustAnswer | None
    propagated: Propagated
    responses: Responses
    settings: Mapping[str, Any]
    warnings: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    thrust_note: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: the content of ``accommodation.json`` (:func:`.report.accommodation_dict`)."""
        from .report import accommodation_dict

        return accommodation_dict(self)

    def summary(self) -> str:
        """A few lines for the terminal."""
        lines = [f"model: {self.model.source}",
                 "failure: " + ", ".join(_fmt_pos(f.name, f.position) for f in self.failures)
                 + f"; slow effectors: {', '.join(self.slow)}"]
        for m in self.methods.values():
            cmds = ", ".join(f"{q.name} {_fmt_q(q)}" for q in m.commands)
            lines.append(f"{_LABEL[m.method]}: {cmds} -> {'accepted' if m.accepted else 'NOT accepted'}: {m.verdict}")
        if self.thrust is not None:
            lines.append(f"thrust only ({', '.join(self.thrust.inputs)}): {self.thrust.verdict}")
        elif self.thrust_note:
            lines.append(f"thrust only: {self.thrust_note}")
        lines.extend(f"warning: {w}" for w in self.warnings)
        return "\n".join(lines)


_LABEL = {"mixer": "Method 1 (mixer)", "pi": "Method 2 (PI regulator)"}


def _fmt_pos(name: str, v: float) -> str:
    return f"{name} {math.degrees(v):.4g} deg" if unit_of(name) == "rad" else f"{name} {v:.4g} {unit_of(name) or ''}".rstrip()


def _fmt_q(q: Quantity) -> str:
    if q.unit in ("rad", "rad/s"):
        u = "deg" if q.unit == "rad" else "deg/s"
        return f"{math.degrees(q.value):.4g} ± {math.degrees(q.stderr):.2g} {u}"
    return f"{q.value:.4g} ± {q.stderr:.2g} {'' if q.unit == '1' else q.unit}".rstrip()


def fmt_eigenvalue(e: complex) -> str:
    """An eigenvalue, 1/s, three significant figures (``-0.0918+1.07j``)."""
    e = complex(e)
    return f"{e.real:.3g}{e.imag:+.3g}j" if abs(e.imag) > 1e-12 else f"{e.real:.3g}"
