"""The vocabulary of the kinematic reconstruction: channel groups, states and the parameter catalogue.

One job: say which channels are inputs, outputs and states, and what each
instrument-error parameter is (its kind, nominal value, finite-difference step,
the standard error above which it counts as undetermined, and its unit).

Sign conventions (fdtool's, used in every table): an input or output bias is what
the sensor reads too high (``measured = scale · true + bias``); a scale factor is
the gain of the sensor, nominal 1.  SIDPAC's biases are corrections added to the
measurement (the opposite sign) and its scale factors are fractions (``scale − 1``).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from ..channels import CANONICAL
from ..errors import ConfigError

#: measured inputs that drive the kinematic equations
INPUTS = ("p", "q", "r", "ax", "ay", "az")
#: air-data outputs
AIR = ("V", "alpha", "beta")
#: attitude outputs
ATT = ("phi", "theta", "psi")
#: inertial-velocity outputs
VEL = ("vn", "ve", "vd")
#: every output the model can fit
OUTPUTS = AIR + ATT + ("h",) + VEL
#: states of the kinematic model (body velocity, Euler angles, altitude)
STATES = ("u", "v", "w", "phi", "theta", "psi", "h")
#: states that may be taken from the measurements instead of integrated
MEASURABLE_STATES = ("u", "v", "w", "phi", "theta", "psi")
#: SI units of the states and outputs, from the canonical vocabulary (one source of truth)
STATE_UNIT = {c: CANONICAL[c][0] for c in STATES}
OUTPUT_UNIT = {c: CANONICAL[c][0] for c in OUTPUTS}
#: one degree, rad
DEG = math.pi / 180.0

#: parameter kinds: ``in_bias`` enters the integration (input biases and scale factors), ``out_scale`` and
#: ``out_bias`` the output equations, ``delay`` shifts an air-data output, ``wind`` adds a constant wind,
#: ``x0`` is an initial state
KINDS = ("in_bias", "out_scale", "out_bias", "delay", "wind", "x0")

_SEGMENT = re.compile(r"^(?P<base>.+)\[(?P<seg>\d+)\]$")


@dataclass(frozen=True)
class Parameter:
    """One parameter of the output-error problem.

    Attributes
    ----------
    name : str
        Name in the table (``q_bias``; ``q_bias[1]`` for a per-segment error; ``theta0[0]``
        for an initial state).
    kind : str
        One of :data:`KINDS`.
    channel : str
        Input or output channel, or state, it belongs to.
    nominal : float
        Value meaning "no error" (1 for scale factors, 0 otherwise; the data value for
        initial states), SI.
    step : float
        Finite-difference step, SI.
    limit : float
        A standard error above this means "not determined", SI.
    unit : str
        SI unit (``"1"`` for scale factors).
    segment : int
        Segment it belongs to; -1 when shared by every segment.
    base : str
        Name without the segment suffix (``q_bias`` for ``q_bias[1]``).
    """

    name: str
    kind: str
    channel: str
    nominal: float
    step: float
    limit: float
    unit: str
    segment: int = -1
    base: str = ""

    def applies_to(self, segment: int) -> bool:
        """Whether the parameter acts on ``segment`` (shared ones act on every segment)."""
        return self.segment < 0 or self.segment == segment


def known_parameters() -> tuple[str, ...]:
    """Names of the selectable instrument-error parameters (``CompatSettings.estimate``)."""
    names = [f"{c}_bias" for c in INPUTS] + [f"{c}_scale" for c in INPUTS]
    for c in AIR + ATT:
        names += [f"{c}_scale", f"{c}_bias"]
    names += [f"{c}_delay" for c in AIR]
    names += ["wind_n", "wind_e", "wind_d"]
    return tuple(names)


def split_segment(name: str) -> tuple[str, int]:
    """``("q_bias", 1)`` for ``"q_bias[1]"``; ``(name, -1)`` without a segment suffix."""
    m = _SEGMENT.match(name)
    return (m.group("base"), int(m.group("seg"))) if m else (name, -1)


def parameter_spec(name: str, V_ref: float, segment: int = -1) -> Parameter:
    """The :class:`Parameter` of instrument-error parameter ``name``.

    Parameters
    ----------
    name : str
        A name of :func:`known_parameters`.
    V_ref : float
        Typical airspeed, m/s (scales the limits of airspeed biases and winds).
    segment : int
        Segment of a per-segment parameter (the name gets the suffix ``[segment]``);
        -1 for a shared one.

    Raises
    ------
    ConfigError
        Unknown name (the message lists the known ones).
    """
    full = f"{name}[{segment}]" if segment >= 0 else name

    def make(kind: str, chan: str, nominal: float, step: float, limit: float, unit: str) -> Parameter:
        return Parameter(full, kind, chan, nominal, step, limit, unit, segment, name)

    if name.startswith("wind_") and name[5:] in ("n", "e", "d"):
        return make("wind", name, 0.0, 1e-4, 0.5 * V_ref, "m/s")
    chan, _, what = name.rpartition("_")
    if chan in INPUTS and what == "bias":
        if chan in ("p", "q", "r"):
            return make("in_bias", chan, 0.0, 1e-6, 5.0 * DEG, "rad/s")
        return make("in_bias", chan, 0.0, 1e-4, 2.0, "m/s^2")
    if chan in INPUTS and what == "scale":
        # gyro / accelerometer scale factors enter the integration like the biases
        return make("in_bias", chan, 1.0, 1e-6, 0.3, "1")
    if chan in AIR + ATT and what == "scale":
        return make("out_scale", chan, 1.0, 1e-6, 0.3, "1")
    if chan in AIR + ATT and what == "bias":
        if chan == "V":
            return make("out_bias", chan, 0.0, 1e-4, 0.2 * V_ref, "m/s")
        return make("out_bias", chan, 0.0, 1e-6, 10.0 * DEG, "rad")
    if what == "delay" and chan in AIR:
        return make("delay", chan, 0.0, 1e-4, 0.5, "s")
    raise ConfigError(f"compat.estimate: unknown parameter {name!r} (known: {', '.join(known_parameters())})")


def initial_state_parameter(state: str, segment: int, guess: float, V_ref: float) -> Parameter:
    """The :class:`Parameter` of the initial value of ``state`` in ``segment`` (named ``theta0[0]``)."""
    unit = STATE_UNIT[state]
    step = {"m/s": 1e-4, "rad": 1e-6, "m": 1e-3}[unit]
    limit = {"m/s": 0.5 * V_ref, "rad": 30 * DEG, "m": 1e4}[unit]
    return Parameter(f"{state}0[{segment}]", "x0", state, guess, step, limit, unit, segment, f"{state}0")
