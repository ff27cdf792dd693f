"""Models for the model-based estimators (output error, frequency-domain output error, filters).

* :class:`DynamicModel` — the interface: ẋ = f(x, u, θ), y = g(x, u, θ), batched
  over parameter sets, with Jacobians;
* :class:`LinearModel` — A, B, C, D with named (dimensional or nondimensional)
  parameters, fixed and free entries, state and output biases, exact sensitivities;
* :class:`RigidBodyModel` — longitudinal, lateral and six-degree-of-freedom
  rigid-body equations whose aerodynamic coefficients are config expressions;
* :class:`UserModel` — a Python function referenced as ``module:function``;
* :class:`TransferFunctionModel` — low-order equivalent systems with a time delay;
* :func:`simulate` — RK4 or Adams–Bashforth 3 at the data rate; :func:`simulate_sensitivities`;
* :func:`load_model` / :func:`resolve_model` — from ``[dynamics.<name>]`` TOML tables.
"""

from __future__ import annotations

from .config import KINDS, aircraft_constants, build_model, load_model, resolve_model
from .expressions import Expression, parse_expression
from .integrate import SimulationDiverged, simulate, simulate_sensitivities
from .linear import LinearModel
from .model import DynamicModel, Parameter
from .rigid_body import RigidBodyModel
from .transfer import TransferFunctionModel
from .user import UserModel

__all__ = [
    "DynamicModel", "Parameter", "LinearModel", "RigidBodyModel", "UserModel", "TransferFunctionModel",
    "Expression", "parse_expression", "simulate", "simulate_sensitivities", "SimulationDiverged",
    "KINDS", "build_model", "load_model", "resolve_model", "aircraft_constants",
]
