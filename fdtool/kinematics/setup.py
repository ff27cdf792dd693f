"""The set-up of the output-error problem: outputs, parameters, segments and initial states.

One job: from a flight and the (resolved) settings, decide what the kinematic
reconstruction fits — the outputs, the instrument-error parameters (the default set
for the channels present, or the requested ones), the fitted time segments and the
initial states (free parameters or fixed data values) — and say what it had to
leave out and why (:class:`Problem`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import EstimationError
from ..flight import FlightData
from ..settings import CompatSettings
from .initial import initial_state
from .parameters import (AIR, ATT, DEG, INPUTS, STATES, VEL, Parameter, initial_state_parameter, parameter_spec,
                         split_segment)

#: smallest excursion (5th to 95th percentile, SI) for which a scale factor is part of the default set
SCALE_MIN_RANGE = {"alpha": 2.0 * DEG, "beta": 2.0 * DEG, "phi": 5.0 * DEG, "theta": 3.0 * DEG}
#: the channels a measured state is formed from
STATE_SOURCES = {"u": AIR, "v": AIR, "w": AIR, "phi": ("phi",), "theta": ("theta",), "psi": ("psi",)}
#: a segment needs at least this many samples
MIN_SEGMENT_SAMPLES = 20


@dataclass(frozen=True)
class FitRange:
    """A fitted time range: samples ``[i0, i1)`` of the uniform flight, from ``t_start`` to ``t_end`` (s).

    Sample indices of one fit, not a maneuver (that is :class:`fdtool.vocabulary.Segment`).
    """

    i0: int
    i1: int
    t_start: float
    t_end: float


@dataclass(frozen=True)
class Problem:
    """What the reconstruction fits.

    Attributes
    ----------
    outputs : tuple of str
        Output channels fitted.
    mode : str
        ``"air data"`` (air-data outputs) or ``"inertial"`` (inertial velocity only).
    params : tuple of Parameter
        Instrument-error parameters, then initial states (free or fixed).
    segments : tuple of FitRange
        Fitted time ranges.
    x0 : tuple of dict
        Initial states from the data, per segment (SI).
    measured_states : tuple of str
        States taken from the measurements.
    fixed : tuple of int
        Indices into ``params`` held at their value (fixed initial states).
    skipped : tuple of (str, str)
        What could not be included, with the reason.
    """

    outputs: tuple[str, ...]
    mode: str
    params: tuple[Parameter, ...]
    segments: tuple[FitRange, ...]
    x0: tuple[dict[str, float], ...]
    measured_states: tuple[str, ...] = ()
    fixed: tuple[int, ...] = ()
    skipped: tuple[tuple[str, str], ...] = field(default_factory=tuple)


def segment_ranges(flight: FlightData, segments: Any) -> list[FitRange]:
    """The fitted segments: the whole flight, or the given ``(t_start, t_end)`` ranges (s) or objects with them."""
    t = flight.time
    if segments is None or (hasattr(segments, "__len__") and len(segments) == 0):
        ranges = [(float(t[0]), float(t[-1]))]
    else:
        ranges = []
        for s in segments:
            if hasattr(s, "t_start"):
                ranges.append((float(s.t_start), float(s.t_end)))
            else:
                a, b = s
                ranges.append((float(a), float(b)))
    out = []
    for a, b in ranges:
        i0 = int(np.searchsorted(t, a - 1e-9))
        i1 = int(np.searchsorted(t, b + 1e-9))
        if i1 - i0 < MIN_SEGMENT_SAMPLES:
            raise EstimationError(
                f"compat: segment {a:g}:{b:g} s of flight {flight.flight_id!r} holds {i1 - i0} samples "
                f"(flight spans {t[0]:g}..{t[-1]:g} s); need at least {MIN_SEGMENT_SAMPLES}")
        out.append(FitRange(i0, i1, float(t[i0]), float(t[i1 - 1])))
    return out


def choose_outputs(flight: FlightData, settings: CompatSettings,
                   skipped: list[tuple[str, str]]) -> tuple[list[str], str]:
    """The outputs fitted and the mode (``"air data"`` or ``"inertial"``)."""
    air = [c for c in AIR if c in flight]
    mode = "air data" if air else "inertial"
    if settings.outputs:
        missing = [c for c in settings.outputs if c not in flight]
        if missing:
            raise EstimationError(f"compat.outputs: flight {flight.flight_id!r} has no channel(s) "
                                  f"{', '.join(missing)}")
        outs = list(settings.outputs)
        if not any(c in AIR for c in outs):
            mode = "inertial" if any(c in VEL for c in outs) else "air data"
        return outs, mode
    # a state taken from its measurement would only reproduce it: not an output then
    measured = [c for c in ATT if c in settings.measured_states and c in flight]
    for c in measured:
        skipped.append((f"{c} output", f"{c} is taken from the measurements (compat.measured_states)"))
    outs = air + [c for c in ATT + ("h",) if c in flight and c not in measured]
    if not air:
        if all(c in flight for c in VEL):
            outs = outs + list(VEL)
        else:
            raise EstimationError(
                f"compat: flight {flight.flight_id!r} has neither air data (V, alpha, beta) nor inertial "
                f"velocity (vn, ve, vd); nothing to reconstruct")
    elif all(c in flight for c in VEL):
        # inertial velocity differs from the air-relative one by the wind: fit it only with the
        # wind, which is estimated when asked for or when a vane is missing (the no-vane case
        # needs it: V, α, β then come from the inertial velocity)
        if settings.wind or any(c not in flight for c in AIR):
            outs = outs + list(VEL)
        else:
            skipped.append(("inertial velocity (vn, ve, vd) fit", "compat.wind = false; with air data the "
                            "inertial velocity is fitted only together with a constant wind"))
    return outs, mode


def default_parameters(outputs: list[str], mode: str, settings: CompatSettings, flight: FlightData,
                       skipped: list[tuple[str, str]]) -> list[str]:
    """The default instrument-error set for the outputs present (IMU biases, air-data errors, excited scales)."""
    names = [f"{c}_bias" for c in INPUTS]
    if "V" in outputs:
        names += ["V_bias"]

    def excited(c: str) -> bool:
        # a scale factor is told apart from a bias and the initial state only by the signal's
        # excursions; without them it is nearly confounded and its estimate is meaningless
        x = flight.values(c)
        x = x[np.isfinite(x)]
        rng = float(np.percentile(x, 95) - np.percentile(x, 5)) if x.size else 0.0
        if rng < SCALE_MIN_RANGE[c]:
            skipped.append((f"{c}_scale", f"{c} varies by {np.degrees(rng):.2g} deg (5-95 %), less than "
                                          f"{np.degrees(SCALE_MIN_RANGE[c]):.2g} deg needed for a scale factor"))
            return False
        return True

    for c in ("alpha", "beta"):
        if c in outputs:
            names += ([f"{c}_scale"] if excited(c) else []) + [f"{c}_bias"]
    # attitude biases are confounded with the initial attitude; scale factors are not (SIDPAC's choice)
    names += [f"{c}_scale" for c in ("phi", "theta") if c in outputs and excited(c)]
    if settings.delays:
        names += [f"{c}_delay" for c in AIR if c in outputs]
    if mode == "air data" and all(c in outputs for c in VEL):
        # the vertical wind is separable from the vertical air velocity only with an α vane
        names += ["wind_n", "wind_e"] + (["wind_d"] if "alpha" in outputs else [])
    return names


def requested_parameters(outputs: list[str], mode: str, settings: CompatSettings,
                         skipped: list[tuple[str, str]], flight: FlightData) -> list[str]:
    """The instrument-error parameters to fit: ``settings.estimate`` (checked against the outputs) or the defaults."""
    if not settings.estimate:
        wanted = default_parameters(outputs, mode, settings, flight, skipped)
        # say what the defaults could not include
        for c in AIR + ("phi", "theta"):
            if c not in outputs:
                skipped.append((f"{c} scale/bias", f"no channel {c!r} in the flight" if c not in flight
                                else f"{c} is not among compat.outputs"))
        if settings.delays:
            for c in AIR:
                if c not in outputs:
                    skipped.append((f"{c}_delay", f"no channel {c!r} in the flight"))
        if settings.wind and "wind_n" not in wanted:
            skipped.append(("wind", "constant wind needs both air data (V, alpha, beta) and inertial velocity "
                                    "(vn, ve, vd) in the output-error fit" if mode == "air data"
                            else "estimated from inertial velocity by fdtool.kinematics.airdata instead"))
        return wanted
    wanted = list(dict.fromkeys(split_segment(n)[0] for n in settings.estimate))
    for n in wanted:
        parameter_spec(n, 100.0)  # validates the name
    if settings.delays:
        wanted += [f"{c}_delay" for c in AIR if f"{c}_delay" not in wanted]
    if settings.wind:
        wanted += [w for w in ("wind_n", "wind_e", "wind_d") if w not in wanted]
    out = []
    for n in wanted:
        sp = parameter_spec(n, 100.0)
        if sp.kind in ("out_scale", "out_bias", "delay") and sp.channel not in outputs:
            skipped.append((n, f"no channel {sp.channel!r} in the flight" if sp.channel not in flight
                            else f"{sp.channel} is not among compat.outputs"))
        elif sp.kind == "wind" and not (mode == "air data" and all(c in outputs for c in VEL)):
            skipped.append((n, "constant wind needs both air data (V, alpha, beta) and inertial velocity "
                               "(vn, ve, vd) in the output-error fit"))
        else:
            out.append(n)
    return out


def _check_measured_states(flight: FlightData, states: tuple[str, ...]) -> None:
    for st in states:
        missing = [c for c in STATE_SOURCES[st] if c not in flight]
        if missing:
            raise EstimationError(f"compat.measured_states: state {st!r} is formed from {', '.join(STATE_SOURCES[st])}; "
                                  f"flight {flight.flight_id!r} lacks {', '.join(missing)}")


def _affects_outputs(state: str, outputs: list[str], mode: str) -> bool:
    """Whether a state's initial value changes any output (heading only reaches ψ and the NED velocity)."""
    if state == "h":
        return "h" in outputs
    if state == "psi":
        return "psi" in outputs or mode == "inertial" or any(c in outputs for c in VEL)
    return True


def build_problem(flight: FlightData, settings: CompatSettings, segments: Any) -> Problem:
    """Set up the output-error problem for a uniform canonical flight.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight (SI) holding only the channels that are measurements.
    settings : CompatSettings
        Resolved settings (:func:`fdtool.kinematics.presets.resolve_settings`).
    segments : sequence or None
        Time ranges (s) fitted with their own initial states; the whole flight when None.

    Returns
    -------
    Problem

    Raises
    ------
    EstimationError
        No outputs, a requested output or measured state without its channels, short segments.
    """
    skipped: list[tuple[str, str]] = []
    outputs, mode = choose_outputs(flight, settings, skipped)
    _check_measured_states(flight, settings.measured_states)
    segs = segment_ranges(flight, segments)
    V_ref = float(np.nanmedian(flight.values("V"))) if "V" in flight else 50.0
    wanted = requested_parameters(outputs, mode, settings, skipped, flight)
    params: list[Parameter] = []
    for n in wanted:
        if settings.instrument_errors == "per_segment":
            params += [parameter_spec(n, V_ref, s) for s in range(len(segs))]
        else:
            params.append(parameter_spec(n, V_ref))
    x0 = tuple(initial_state(flight, sg.i0, sg.i1, mode, settings.initial_values, settings.smooth_hz)
               for sg in segs)
    fixed: list[int] = []
    for s, guess in enumerate(x0):
        for st in STATES:
            if st in settings.measured_states or not _affects_outputs(st, outputs, mode):
                continue
            if settings.initial_states == "fixed":
                fixed.append(len(params))
            params.append(initial_state_parameter(st, s, guess[st], V_ref))
    if settings.initial_states == "fixed":
        skipped.append(("initial states", f"fixed at the data values ({settings.initial_values}) by "
                                          f"compat.initial_states = 'fixed'"))
    return Problem(tuple(outputs), mode, tuple(params), tuple(segs), x0, tuple(settings.measured_states),
                   tuple(fixed), tuple(skipped))
