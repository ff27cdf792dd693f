"""Reference simulator: aircraft models, inputs, sensors, failures, simulated flights with truth.

Public API (imported lazily, so ``import fdtool.sim`` stays cheap):

- :func:`simulate_flight` → :class:`SimResult` (``.flight``, ``.truth``), :func:`write_simulation`
- :func:`reference_config` (``"f4"``, ``"b747"``, ``"aerosonde"``), :func:`dimensional_derivatives`
- :func:`build_state_space` (linear model), :func:`trim` (nonlinear 6-DOF trim)
- :class:`SurfaceFailure`, :func:`parse_failure_spec`
- inputs (:mod:`fdtool.sim.inputs`), sensors (:mod:`fdtool.sim.sensors`),
  turbulence (:mod:`fdtool.sim.turbulence`)
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "simulate_flight": "simulate", "SimResult": "simulate", "write_simulation": "simulate",
    "reference_config": "models", "dimensional_derivatives": "dimensional", "flight_condition": "models",
    "aero_derivatives": "models", "build_state_space": "linear", "StateSpace": "linear",
    "trim": "nonlinear", "TrimResult": "nonlinear", "simulate_nonlinear": "nonlinear",
    "simulate_linear": "linear", "SurfaceFailure": "failures", "parse_failure_spec": "failures",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'fdtool.sim' has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{mod}"), name)
