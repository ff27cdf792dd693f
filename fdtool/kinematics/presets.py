"""Kinematic-model presets and the check of the compatibility settings.

One job: turn ``CompatSettings`` (with an optional ``preset``) into the settings the
reconstruction runs with, and reject bad values with a one-line error naming the key.

Presets (``compat.preset``):

``full``
    fdtool's default model: all six states (body velocity, Euler angles; altitude
    when ``h`` is logged) integrated, every output the flight has fitted, initial
    states free per segment, scale factors on the absolute value, quaternion
    integration.
``sidpac_lon``
    SIDPAC ``compat_lon_demo``: v, φ, ψ from the measurements, outputs V, α, θ;
    a_x, a_z and q biases, α and θ scale factors; initial states fixed at SIDPAC's
    smoothed start values (2 Hz); scale factors on the deviation from the first
    sample; Euler-angle equations integrated by third-order Adams–Bashforth; the
    search runs until its steps are below 1e-6 standard errors.
``sidpac_lat``
    SIDPAC ``compat_lat_demo``: u, w, θ from the measurements, outputs β, φ, ψ;
    a_y, p and r biases, β, φ and ψ scale factors; otherwise as ``sidpac_lon``.

A preset fills each model key that is left empty (``""``, ``()`` or 0); a key the
user sets keeps the user's value.  Without a preset the empty keys take
:data:`DEFAULTS` (the ``full`` model).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

from ..errors import ConfigError
from ..settings import CompatSettings
from .initial import INITIAL_VALUES
from .parameters import MEASURABLE_STATES, OUTPUTS, known_parameters, split_segment

# SIDPAC iterates until the parameter steps are below 1e-4 in absolute terms; a step below 1e-6
# standard errors makes the estimates independent of where the search stopped
_SIDPAC_COMMON: dict[str, Any] = {"initial_states": "fixed", "initial_values": "smoothed", "smooth_hz": 2.0,
                                  "scale_convention": "first_sample", "integrator": "ab3", "step_tol": 1e-6}

#: preset name -> the CompatSettings values it sets
PRESETS: dict[str, dict[str, Any]] = {
    "full": {"measured_states": (), "outputs": (), "initial_states": "free", "initial_values": "mean",
             "scale_convention": "absolute", "integrator": "quaternion"},
    "sidpac_lon": {**_SIDPAC_COMMON, "measured_states": ("v", "phi", "psi"), "outputs": ("V", "alpha", "theta"),
                   "estimate": ("ax_bias", "az_bias", "q_bias", "alpha_scale", "theta_scale")},
    "sidpac_lat": {**_SIDPAC_COMMON, "measured_states": ("u", "w", "theta"), "outputs": ("beta", "phi", "psi"),
                   "estimate": ("ay_bias", "p_bias", "r_bias", "beta_scale", "phi_scale", "psi_scale")},
}

#: values of the model keys that are left empty and not set by a preset
DEFAULTS: dict[str, Any] = {"initial_states": "free", "initial_values": "mean", "smooth_hz": 2.0,
                            "scale_convention": "absolute", "integrator": "auto", "step_tol": 0.01}
#: keys a preset may fill (left empty by the user)
PRESET_KEYS = ("estimate", "outputs", "measured_states") + tuple(DEFAULTS)

#: allowed values of the string-valued keys
CHOICES: dict[str, tuple[str, ...]] = {
    "cov_type": ("colored", "conventional"),
    "initial_states": ("free", "fixed"),
    "initial_values": INITIAL_VALUES,
    "scale_convention": ("absolute", "first_sample", "trim"),
    "instrument_errors": ("shared", "per_segment"),
    "integrator": ("auto", "quaternion", "ab3"),
    "wind_model": ("constant", "piecewise_linear"),
}


def resolve_settings(settings: CompatSettings | None) -> CompatSettings:
    """The settings the reconstruction runs with: the preset applied, every value checked.

    Parameters
    ----------
    settings : CompatSettings, optional
        As given (defaults when None).

    Returns
    -------
    CompatSettings
        With the preset's values (else :data:`DEFAULTS`) in the keys left empty, and
        ``integrator = "auto"`` resolved to ``quaternion`` or ``ab3``.

    Raises
    ------
    ConfigError
        Unknown preset, a value outside its choices, an unknown output, state or
        parameter name, an output that is also a measured state.
    """
    s = settings or CompatSettings()
    if s.preset and s.preset not in PRESETS:
        raise ConfigError(f"compat.preset = {s.preset!r}: use one of {', '.join(PRESETS)}")
    preset = PRESETS.get(s.preset, {})
    fill = {}
    for k in PRESET_KEYS:
        if getattr(s, k) in ("", (), 0.0):  # left empty by the user
            if k in preset:
                fill[k] = preset[k]
            elif k in DEFAULTS:
                fill[k] = DEFAULTS[k]
    s = dataclasses.replace(s, **fill)
    check_settings(s)
    if s.integrator == "auto":
        s = dataclasses.replace(s, integrator="ab3" if s.measured_states else "quaternion")
    return s


def check_settings(s: CompatSettings) -> None:
    """Raise :class:`ConfigError` naming the first bad ``compat.*`` value."""
    for key, allowed in CHOICES.items():
        v = getattr(s, key)
        if v not in allowed:
            raise ConfigError(f"compat.{key} = {v!r}: use one of {', '.join(allowed)}")
    if not 0.5 <= s.confidence < 1.0:
        raise ConfigError(f"compat.confidence = {s.confidence!r}: must be in [0.5, 1)")
    for key, lo in (("smooth_hz", 0.0), ("step_tol", 0.0), ("wind_knot_s", 0.0), ("tol", 0.0)):
        v = getattr(s, key)
        if not (math.isfinite(v) and v > lo):
            raise ConfigError(f"compat.{key} = {v!r}: must be a positive number")
    if s.max_iter < 1:
        raise ConfigError(f"compat.max_iter = {s.max_iter!r}: must be at least 1")
    _names_in("outputs", s.outputs, OUTPUTS)
    _names_in("measured_states", s.measured_states, MEASURABLE_STATES)
    both = [c for c in s.outputs if c in s.measured_states]
    if both:
        raise ConfigError(f"compat.outputs {', '.join(both)} cannot also be compat.measured_states "
                          f"(a measured state reproduces its own measurement)")
    if s.measured_states and s.integrator == "quaternion":
        raise ConfigError("compat.measured_states needs compat.integrator = 'ab3' (or 'auto'): the quaternion "
                          "integrator integrates every state")
    if all(c in s.measured_states for c in ("u", "v", "w")) and any(c in s.outputs for c in ("V", "alpha", "beta")):
        raise ConfigError("compat.measured_states u, v, w leave no air-data output to fit (V, alpha, beta)")
    known = set(known_parameters())
    for n in s.estimate:
        if split_segment(n)[0] not in known:
            raise ConfigError(f"compat.estimate: unknown parameter {n!r} (known: {', '.join(sorted(known))})")
    names = recipe_names(s)
    bad = [k for k in names if split_segment(k)[0] not in known]
    if bad:
        raise ConfigError(f"compat.recipe_names: unknown parameter(s) {', '.join(bad)}")


def recipe_names(s: CompatSettings) -> Mapping[str, str]:
    """``compat.recipe_names`` as a dict (fdtool name → the recipe's name)."""
    out: dict[str, str] = {}
    for item in s.recipe_names:
        if len(item) != 2:
            raise ConfigError(f"compat.recipe_names: {item!r} is not a (parameter, name) pair")
        out[str(item[0])] = str(item[1])
    return out


def _names_in(key: str, names: tuple[str, ...], allowed: tuple[str, ...]) -> None:
    bad = [c for c in names if c not in allowed]
    if bad:
        raise ConfigError(f"compat.{key}: unknown name(s) {', '.join(bad)} (known: {', '.join(allowed)})")
