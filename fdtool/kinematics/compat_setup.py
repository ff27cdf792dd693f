"""What the kinematic reconstruction fits: outputs, instrument-error parameters, segments, initial states.

One job: the set-up of the output-error problem of :func:`fdtool.kinematics.reconstruct`:
channel groups and units, the parameter catalogue (:func:`known_parameters`), the
outputs and default parameter set a flight supports (with the reasons for what is
left out), the fitted time segments and the initial-state guesses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..channels import CANONICAL
from ..errors import ConfigError, EstimationError
from ..flight import FlightData
from ..settings import CompatSettings
from . import equations as eq

INPUTS = ("p", "q", "r", "ax", "ay", "az")
AIR = ("V", "alpha", "beta")
ATT = ("phi", "theta", "psi")
VEL = ("vn", "ve", "vd")
STATES = ("u", "v", "w", "phi", "theta", "psi", "h")
# SI units of the states and outputs, from the canonical vocabulary (one source of truth)
_STATE_UNIT = {c: CANONICAL[c][0] for c in STATES}
_OUT_UNIT = {c: CANONICAL[c][0] for c in AIR + ATT + ("h",) + VEL}
_DEG = math.pi / 180.0


@dataclass(frozen=True)
class _Param:
    name: str
    kind: str          # "in_bias" (any input parameter), "out_scale", "out_bias", "delay", "wind", "x0"
    channel: str       # input/output channel or state name
    nominal: float
    step: float        # finite-difference step, SI
    limit: float       # a standard error above this means "not determined", SI
    unit: str
    segment: int = -1


def known_parameters() -> tuple[str, ...]:
    """Names of the selectable instrument-error parameters (``CompatSettings.estimate``)."""
    names = [f"{c}_bias" for c in INPUTS] + [f"{c}_scale" for c in INPUTS]
    for c in AIR + ATT:
        names += [f"{c}_scale", f"{c}_bias"]
    names += [f"{c}_delay" for c in AIR]
    names += ["wind_n", "wind_e", "wind_d"]
    return tuple(names)


def _spec(name: str, V_ref: float) -> _Param:
    """Kind, nominal, finite-difference step and 'undetermined' limit of a parameter."""
    if name.startswith("wind_"):
        return _Param(name, "wind", name, 0.0, 1e-4, 0.5 * V_ref, "m/s")
    chan, _, what = name.rpartition("_")
    if chan in INPUTS and what == "bias":
        if chan in ("p", "q", "r"):
            return _Param(name, "in_bias", chan, 0.0, 1e-6, 5.0 * _DEG, "rad/s")
        return _Param(name, "in_bias", chan, 0.0, 1e-4, 2.0, "m/s^2")
    if chan in INPUTS and what == "scale":
        # gyro / accelerometer scale factors enter the integration like the biases
        return _Param(name, "in_bias", chan, 1.0, 1e-6, 0.3, "1")
    if chan in AIR + ATT and what == "scale":
        return _Param(name, "out_scale", chan, 1.0, 1e-6, 0.3, "1")
    if chan in AIR + ATT and what == "bias":
        if chan == "V":
            return _Param(name, "out_bias", chan, 0.0, 1e-4, 0.2 * V_ref, "m/s")
        return _Param(name, "out_bias", chan, 0.0, 1e-6, 10.0 * _DEG, "rad")
    if what == "delay" and chan in AIR:
        return _Param(name, "delay", chan, 0.0, 1e-4, 0.5, "s")
    raise ConfigError(f"compat.estimate: unknown parameter {name!r} (known: {', '.join(known_parameters())})")


def _segments(flight: FlightData, segments: Any) -> list[tuple[int, int, float, float]]:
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
        if i1 - i0 < 20:
            raise EstimationError(
                f"compat: segment {a:g}:{b:g} s of flight {flight.flight_id!r} holds {i1 - i0} samples "
                f"(flight spans {t[0]:g}..{t[-1]:g} s); need at least 20")
        out.append((i0, i1, float(t[i0]), float(t[i1 - 1])))
    return out


def _choose_outputs(flight: FlightData, settings: CompatSettings,
                    skipped: list[tuple[str, str]]) -> tuple[list[str], str]:
    air = [c for c in AIR if c in flight]
    outs = air + [c for c in ATT + ("h",) if c in flight]
    mode = "air data"
    if not air:
        if all(c in flight for c in VEL):
            mode = "inertial"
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


#: smallest excursion (5th to 95th percentile, SI) for which a scale factor is part of the default set
SCALE_MIN_RANGE = {"alpha": 2.0 * _DEG, "beta": 2.0 * _DEG, "phi": 5.0 * _DEG, "theta": 3.0 * _DEG}


def _default_set(outputs: list[str], mode: str, settings: CompatSettings, flight: FlightData,
                 skipped: list[tuple[str, str]]) -> list[str]:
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


def _requested(outputs: list[str], mode: str, settings: CompatSettings,
               skipped: list[tuple[str, str]], flight: FlightData) -> list[str]:
    if settings.estimate:
        wanted = list(dict.fromkeys(settings.estimate))
        for n in wanted:
            _spec(n, 100.0)  # validates the name
        if settings.delays:
            wanted += [f"{c}_delay" for c in AIR if f"{c}_delay" not in wanted]
        if settings.wind:
            wanted += [w for w in ("wind_n", "wind_e", "wind_d") if w not in wanted]
    else:
        wanted = _default_set(outputs, mode, settings, flight, skipped)
        # say what the defaults could not include
        for c in AIR + ("phi", "theta"):
            if c not in outputs:
                skipped.append((f"{c} scale/bias", f"no channel {c!r} in the flight"))
        if settings.delays:
            for c in AIR:
                if c not in outputs:
                    skipped.append((f"{c}_delay", f"no channel {c!r} in the flight"))
        if settings.wind and "wind_n" not in wanted:
            skipped.append(("wind", "constant wind needs both air data (V, alpha, beta) and inertial velocity "
                                    "(vn, ve, vd) in the output-error fit" if mode == "air data"
                            else "estimated from inertial velocity by fdtool.kinematics.airdata instead"))
        return wanted
    out = []
    for n in wanted:
        sp = _spec(n, 100.0)
        if sp.kind in ("out_scale", "out_bias", "delay") and sp.channel not in outputs:
            skipped.append((n, f"no channel {sp.channel!r} in the flight"))
        elif sp.kind == "delay" and sp.channel not in AIR:
            skipped.append((n, "delays are estimated for air-data channels only"))
        elif sp.kind == "wind" and not (mode == "air data" and all(c in outputs for c in VEL)):
            skipped.append((n, "constant wind needs both air data (V, alpha, beta) and inertial velocity "
                               "(vn, ve, vd) in the output-error fit"))
        else:
            out.append(n)
    return out


def _initial_state(flight: FlightData, i0: int, mode: str) -> dict[str, float]:
    """Initial states from the measurements averaged over the first 0.1 s of a segment."""
    k = max(1, int(round(0.1 / flight.dt)))
    sl = slice(i0, i0 + k)

    def m(c: str, default: float = 0.0) -> float:
        if c not in flight:
            return default
        x = flight.values(c)[sl]
        x = x[np.isfinite(x)]
        return float(np.mean(x)) if x.size else default

    phi, theta, psi = m("phi"), m("theta"), m("psi")
    if "psi" in flight:
        psi = float(flight.values("psi")[i0])
    if mode == "air data":
        V = m("V", float("nan"))
        if not np.isfinite(V):
            if all(c in flight for c in VEL):
                vb = eq.dcm_body_to_ned(phi, theta, psi).T @ np.array([m(c) for c in VEL])
                V = float(np.linalg.norm(vb))
            else:
                V = 50.0
        uvw = eq.body_velocity(V, m("alpha"), m("beta"))
    else:
        uvw = eq.dcm_body_to_ned(phi, theta, psi).T @ np.array([m(c) for c in VEL])
    return {"u": float(uvw[0]), "v": float(uvw[1]), "w": float(uvw[2]), "phi": phi, "theta": theta,
            "psi": psi, "h": m("h")}
